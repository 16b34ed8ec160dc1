// Estimating a whole tactile log in one of cradle's modes: what
// `cradle estimate --mode` runs.
#ifndef CRADLE_LOG_ESTIMATOR_H_
#define CRADLE_LOG_ESTIMATOR_H_

#include <functional>
#include <string>

#include "cradle/chain_state_file.h"
#include "cradle/direct_estimator.h"
#include "cradle/estimation_report.h"
#include "cradle/estimator_options.h"
#include "cradle/export.h"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"

namespace cradle {

enum class EstimationMode {
  kDirect,    // the paper's per-sample solve (direct_estimator.h)
  kOnline,    // each row: the newest-sample estimate when that row arrived
  kFixedLag,  // each row: the estimate of that sample when it left the window
  kBatch,     // the whole log as one least-squares problem
};

// "direct", "online", "fixed-lag", "batch".
CRADLE_EXPORT const char* EstimationModeName(EstimationMode mode);
CRADLE_EXPORT bool ParseEstimationMode(const std::string& name, EstimationMode* mode);

// Estimates every row of `log`. The offline modes (fixed-lag, batch) choose
// the motion prior from the whole log and online the running maximum-likelihood choice over
// the readings so far. Fails, naming the
// sensor, when a sensor gives no reading in the whole log: eq. 11 needs
// both angles, and a sensor that never reads leaves the configuration
// unobserved.
//
// `observer` (optional) gets every row's state and full covariance (see
// RowStateObserver in state.h); unset, nothing extra is computed. What each
// mode gives it:
//   online, fixed-lag  the SampleEstimate each row's StateRow comes from;
//   batch              the smoother's marginal of the segment that keeps the
//                      row (rows solved on several threads; a re-solve with
//                      a longer overlap calls again, and the last call holds
//                      the estimate). The slip entries d of a later
//                      segment's row lack the origin the join adds: use the
//                      estimate's d columns for d;
//   direct             the first-order propagation of the readings' noise
//                      that gives its _std columns, with the cross terms
//                      (l = f(theta) by eq. 11: Sigma_l = J Sigma_theta J^T
//                      and Cov(theta, l) = Sigma_theta J^T); a singular row
//                      gets its held values and a diagonal covariance of its
//                      std.
CRADLE_EXPORT bool EstimateLog(const Model& model, const TactileLog& log, EstimationMode mode,
                               const EstimatorOptions& options, StateTrajectory* estimate,
                               LogEstimationReport* report, std::string* error,
                               const ProgressCallback& progress = ProgressCallback(),
                               const RowStateObserver& observer = RowStateObserver());

// The online mode on a log that arrives row by row: `next` gives the samples
// (*end at the end of the input; false with an error), `row` receives each
// row's newest-sample estimate as soon as it is computed (false with an
// error stops). What EstimateLog's online mode runs, so the rows are the
// same; the check that both sensors read happens at the end of the input.
// `observer` (optional) gets each row's state and covariance just before
// `row` gets the row, on the calling thread.
using SampleSource = std::function<bool(TactileSample* sample, bool* end, std::string* error)>;
using RowSink = std::function<bool(const StateRow& row, std::string* error)>;
CRADLE_EXPORT bool EstimateOnlineStream(const Model& model, const EstimatorOptions& options,
                                        const SampleSource& next, const RowSink& row,
                                        LogEstimationReport* report, std::string* error,
                                        const RowStateObserver& observer = RowStateObserver());

// An object of N links on M arms (a model with `contacts:`) in `mode`:
// direct by EstimateChainDirect (any layout). On a layout whose contacted
// part is the paper's object (two adjacent links, contact 1 on the nearer
// one with side +1, contact 2 with side -1, both arms of one radius: the
// bundled person) every mode estimates that part as the paper's object is
// (EstimateLog with arm 2's offset and the two contacted links' lengths):
// its twelve columns and flags are that estimate's, and the joints and the
// hanging links' angles (from statics, chain_statics.h) follow from its
// theta and l, their std from the row's full covariance; `observer` gets
// each row's state and covariance of that part, as EstimateLog's does (what
// ComputeChainForceRow, force_file.h, takes). On any other layout (three
// or four arms, two contacts on one link) batch is the M-contact smoother
// (every contact's columns from one solve) and online and fixed-lag its
// window smoother (docs/design.md, "Other layouts of N links"); no
// observer calls, no calibration tolerances or arm offset columns yet.
// The log's theta columns: M.
CRADLE_EXPORT bool EstimateChainLog(const Model& model, const TactileLog& log,
                                    EstimationMode mode, const EstimatorOptions& options,
                                    ChainStateTrajectory* estimate, LogEstimationReport* report,
                                    std::string* error,
                                    const ProgressCallback& progress = ProgressCallback(),
                                    const RowStateObserver& observer = RowStateObserver());

// The online mode of EstimateChainLog on a log that arrives row by row, as
// EstimateOnlineStream: `row` gets each row as soon as it is computed;
// `layout` (optional) is set before the first row.
using ChainRowSink = std::function<bool(const ChainStateRow& row, std::string* error)>;
CRADLE_EXPORT bool EstimateChainOnlineStream(const Model& model, const EstimatorOptions& options,
                                             const SampleSource& next, const ChainRowSink& row,
                                             StateLayout* layout, LogEstimationReport* report,
                                             std::string* error,
                                             const RowStateObserver& observer = RowStateObserver());

}  // namespace cradle

#endif  // CRADLE_LOG_ESTIMATOR_H_
