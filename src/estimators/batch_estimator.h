// Internal: the batch mode, the whole log as one least-squares problem,
// solved in overlapping segments on every core so that its memory does not
// grow with the log.
//
// Why segments give the whole-log solution: the chain's residuals couple
// only neighbouring samples, and the influence of a segment's ends on its
// estimates decays geometrically with the distance to them (the smoother's
// gain). A segment solved with `overlap` extra samples on each side then
// estimates its kept rows as the whole log does, to within what has not
// decayed. That remainder is measured, not assumed: every join row is
// estimated by both neighbouring segments, and the overlap doubles until
// the two agree to within kSegmentJoinTolerance of their std (up to twice;
// the report gives how close they came).
//
// The cumulative slip d is the exception: it is counted from the log's
// first sample (eq. 12). It enters no residual but the slip increments, so
// it is fixed by l and theta:
//
//   d_k = d_0 + Slip(l_k - l_0, theta_k - theta_0) + (k + 1) model-error terms
//
// A later segment's rows carry Slip(l_k, theta_k) and its variance, and the
// join subtracts row 0's Slip(l_0, theta_0) and adds its variance (the
// first segment's). Their cross-covariance is dropped: after the first
// segment it has decayed like any boundary effect, and the join check of
// the first two segments, which compares the exact d of the first with the
// joined d of the second, measures what is left.
#ifndef CRADLE_SRC_BATCH_ESTIMATOR_H_
#define CRADLE_SRC_BATCH_ESTIMATOR_H_

#include <cstdint>
#include <string>

#include "cradle/estimation_report.h"
#include "cradle/estimator_options.h"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"
#include "estimators/model_mixture.h"

namespace cradle {
namespace internal {

// Two segments' estimates of their join row must agree to this many of
// their std (every column, values and stds).
inline constexpr double kSegmentJoinTolerance = 0.01;
// The shortest overlap (samples on each side of a segment's kept rows);
// the prior's bandwidth sets a longer one where it needs it, and a join
// further apart than the tolerance doubles it, up to twice.
inline constexpr std::size_t kInitialSegmentOverlap = 500;
inline constexpr int kMaxOverlapDoublings = 2;

// The batch estimate of every row of `log` (non-empty, both sensors read)
// with the motion prior `prior`, as the mixture `mixture` (optional) over
// the angles' models has it; `psd_flags` are added to every row's flags.
// `progress` (optional) is called on the calling thread; `observer`
// (optional) from the segments' threads, as EstimateLog documents.
bool EstimateBatch(const Model& model, const TactileLog& log, const EstimatorOptions& options,
                   const MotionPrior& prior, const ModelMixture* mixture, std::uint32_t psd_flags,
                   StateTrajectory* estimate, LogEstimationReport* report, std::string* error,
                   const ProgressCallback& progress,
                   const RowStateObserver& observer = RowStateObserver());

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_BATCH_ESTIMATOR_H_
