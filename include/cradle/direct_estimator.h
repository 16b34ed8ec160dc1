// The paper's per-step solution, kept as the baseline every estimator is
// measured against.
//
// Per log row k:
//   theta_k      each sensor's latest reading at or before t_k (a missing
//                reading holds the last one; its first reading before any);
//   l_k          eq. 11 solved at theta_k;
//   theta_dot_k  per sensor, the backward difference of its two latest
//                readings (the first two, before the second arrives);
//   l_dot_k      eq. 17 solved with theta_k, l_k, theta_dot_k and the arm
//                offset's rate (the same difference of the logged offsets);
//   d_k, d_dot_k eqs. 12 and 18, d from the first solvable row;
//   p3_k         eq. 7.
// The _std columns are the first-order propagation of the sensor noise
// (model.theta_std, independent per reading) through these formulas.
// At a singular row (|sin(theta2 - theta1)| < model.min_abs_sin) everything
// but theta and theta_dot is held from the nearest earlier solvable row (the
// first solvable row, before there is one) and the row is flagged.
#ifndef CRADLE_DIRECT_ESTIMATOR_H_
#define CRADLE_DIRECT_ESTIMATOR_H_

#include <string>

#include "cradle/export.h"
#include "cradle/model.h"
#include "cradle/state.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"

namespace cradle {

// Fails (with a message) when a sensor has fewer than two readings or no row
// is solvable. The rows are solved on `threads` threads (0: one per core);
// the result does not depend on it. Without `threads`, the model file's
// estimator.batch_threads.
//
// `observer` (optional) gets each row's state and the covariance of the
// same propagation, cross terms included: every output is a function of the
// row's readings (current, previous and the reference row's), so with G the
// outputs' derivatives by the independent readings, Cov = theta_std^2 G G^T
// (l = f(theta) by eq. 11 gives Sigma_l = J Sigma_theta J^T and
// Cov(theta, l) = Sigma_theta J^T). theta_ddot is zero. Solved rows are
// observed from the solving threads; singular rows afterwards, with their
// held values and the diagonal covariance of their std.
CRADLE_EXPORT bool EstimateDirect(const Model& model, const TactileLog& log, int threads,
                                  StateTrajectory* estimate, std::string* error,
                                  const RowStateObserver& observer = RowStateObserver());
CRADLE_EXPORT bool EstimateDirect(const Model& model, const TactileLog& log,
                                  StateTrajectory* estimate, std::string* error);

}  // namespace cradle

#endif  // CRADLE_DIRECT_ESTIMATOR_H_
