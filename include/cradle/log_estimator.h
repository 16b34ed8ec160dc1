// Estimating a whole tactile log in one of cradle's modes: what
// `cradle estimate --mode` runs.
#ifndef CRADLE_LOG_ESTIMATOR_H_
#define CRADLE_LOG_ESTIMATOR_H_

#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "cradle/estimator_options.h"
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
const char* EstimationModeName(EstimationMode mode);
bool ParseEstimationMode(const std::string& name, EstimationMode* mode);

struct LogEstimationReport {
  // The motion prior used (online: at the end): models, q and reading std.
  MotionPrior motion_prior;
  // Where the estimated reading std disagrees with the model's theta_std by
  // more than options.prior.theta_std_warning_factor: one sentence per sensor.
  std::vector<std::string> theta_std_warnings;
  // q of that angle at the edge of its search grid (rows flagged
  // StateFlag::kMotionPsdAtLimit).
  std::array<bool, 2> motion_psd_at_limit{};
  int solves = 0;
  int iterations = 0;        // Gauss-Newton steps, all solves together
  int max_iterations = 0;    // most Gauss-Newton steps of any solve
  int iteration_limit = 0;   // solves that stopped at their iteration limit (online and
                             // fixed-lag updates often do: see max_iterations_per_update)
  int no_descent = 0;        // solves that stopped because no step lowered the cost
  int bounds_active = 0;     // most link lengths held at a link end in any solve
  int incremental = 0;       // online / fixed-lag updates solved incrementally
  long relinearized = 0;     // samples they relinearized, all together
  // Other conditions a user should see (one sentence each): batch
  // segments whose joins stayed further apart than 0.01 of their std.
  std::vector<std::string> warnings;
  // Batch: the segments solved (1: the whole log at once), their kept
  // samples, the overlap on each side, and how far apart neighbouring
  // segments' estimates of a join row were (in their std; 0.01 or less
  // unless `warnings` says otherwise).
  int batch_segments = 0;
  std::size_t batch_segment_samples = 0;
  std::size_t batch_overlap = 0;
  double batch_join_sigmas = 0.0;
  std::array<int, 2> readings{};  // readings of theta1, theta2 in the log
  // Online and fixed-lag: the window's samples, and whether they were
  // derived (estimator.window_size 0) rather than given.
  int window_samples = 0;
  bool window_derived = false;
  double solve_seconds = 0.0;

  std::string BriefReport() const;
};

// Called now and then with the rows done so far, always on the thread that
// called EstimateLog.
using ProgressCallback = std::function<void(std::size_t done, std::size_t total)>;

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
bool EstimateLog(const Model& model, const TactileLog& log, EstimationMode mode,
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
bool EstimateOnlineStream(const Model& model, const EstimatorOptions& options,
                          const SampleSource& next, const RowSink& row,
                          LogEstimationReport* report, std::string* error,
                          const RowStateObserver& observer = RowStateObserver());

}  // namespace cradle

#endif  // CRADLE_LOG_ESTIMATOR_H_
