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

#include "cradle/chain_state_file.h"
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

// The same baseline for an object of N links on M arms (a model with
// `contacts:`; the log read with its M theta columns, ReadTactileLog's
// `contacts`), per row:
//   theta, theta_dot  per arm, as above;
//   l                 the closures of every pair of consecutive contacts
//                     (eq. 11 per pair, chain_geometry.h) solved for the M
//                     lengths by least squares: exact for consistent
//                     angles, and where arms over-determine the object (a
//                     link with two contacts, three links on three arms)
//                     the readings' angles are taken as read;
//   l_dot             the closures' rates (eq. 17 per pair), the same way;
//   d, d_dot          eqs. 12 and 18 per contact (d_k = Delta l_k +
//                     side_k r_k Delta theta_k), d from the first solvable row;
//   joints            from contact 1's joint (eq. 7) along the links;
//   hanging links     along gravity from a frictionless joint, where a stiff
//                     joint's moment balances the weight beyond it otherwise
//                     (their derivatives by central differences).
// Every _std is the first-order propagation of the readings' noise
// (each skin's stated std) as above. A row whose closures do not fix the lengths
// (smallest singular value of their matrix in l below min_abs_sin: links
// near parallel), or whose hanging links' statics have no regular solution,
// holds everything but the angles and their rates from the last solved row
// (the first, before there is one) and is flagged singular; no row solved
// is an error. A log in the wrong time unit is refused as EstimateLog
// refuses it. On two arms the log's arm offset columns are arm 2's centre
// (held and differenced as EstimateDirect does: the latest logged value,
// the backward difference of the two latest); on more they are refused, as
// are the calibration tolerances (for now).
CRADLE_EXPORT bool EstimateChainDirect(const Model& model, const TactileLog& log,
                                       ChainStateTrajectory* estimate, std::string* error);

}  // namespace cradle

#endif  // CRADLE_DIRECT_ESTIMATOR_H_
