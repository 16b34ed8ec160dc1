// Internal: what the model's calibration tolerances (arm_radius_std,
// arm_offset_std, sensor.theta_bias_std) add to an estimate's covariance.
//
// The estimators take the model's geometry and the skins' zero angle as
// exact. If the true values differ by
//
//   p = (dr_a, dx_rl, dy_rl, b1, b2)     (skin i reads theta_i + b_i)
//
// the same readings belong to another trajectory: angles theta - b and,
// through eqs. 11 and 17, other lengths and rates. Angles alone cannot tell
// the two apart (eq. 11 has no redundancy), so p's effect is a bias shared
// by every sample, which no amount of data averages out. To first order the
// error of an estimate x^ gains -S p, S = dx_true/dp at x^, and
//
//   Sigma_total = Sigma + S Sigma_p S^T,
//   Sigma_p = diag(s_ra^2, s_x^2, s_y^2, s_b^2, s_b^2)
//
// (a consider covariance: p is carried, not estimated). S per sample, with
// the readings' smoothed angles and rates held:
//
//   theta_true      = theta^ - b                         S = -[0 0 0 I]
//   theta_dot, theta_ddot unchanged                      S = 0
//   l_true          eq. 11 at (theta^ - b, r_a + dr_a, r_rl + dr_rl)
//   l_dot_true      eq. 17 at those, theta_dot^ and the arms' own rate
//   d_true(k)       l(k) - l(0) -/+ ... eq. 12 from the log's first sample:
//                   d1 = dl1 + (r_a + dr_a) dtheta1 (b cancels in dtheta)
//
// and for the state file's derived columns, beyond their state terms,
// d_dot = l_dot -/+ (r_a + dr_a) theta_dot (eq. 18) and
// p3 = (r_a + dr_a)(c1, s1) + l1 (-s1, c1) (eq. 7). The arm offset and its
// rate are those the estimate satisfies (eqs. 11 and 17 solved for them at
// x^), so no log column is needed.
//
// This is the normal equations' sensitivity -H^-1 J^T W dr/dp in the limit
// where eqs. 11 and 17 hold exactly (cradle's soft constraints are 1e-4 m
// stiff) and the motion prior acts on the angles: there the readings fix
// theta^ and the geometry maps it to l. Near the singular configuration the
// estimator leans on the lengths' weak prior instead, and S (which grows as
// 1 / sin(theta2 - theta1)) overstates the effect; at |sin| < min_abs_sin no
// term is added (the row is flagged singular).
#ifndef CRADLE_SRC_CALIBRATION_TOLERANCE_H_
#define CRADLE_SRC_CALIBRATION_TOLERANCE_H_

#include <cstddef>
#include <vector>

#include "Eigen/Core"
#include "cradle/model.h"
#include "cradle/state.h"
#include "cradle/state_file.h"

namespace cradle {
namespace internal {

inline constexpr int kCalibrationParameterCount = 5;  // dr_a, dx_rl, dy_rl, b1, b2
using CalibrationSensitivity = Eigen::Matrix<double, kStateSize, kCalibrationParameterCount>;

class CalibrationTolerance {
 public:
  explicit CalibrationTolerance(const Model& model);

  // Any tolerance > 0. When false, nothing below changes anything.
  bool enabled() const { return enabled_; }

  // The log's first sample, d's origin (eq. 12). Until it is set, d's
  // entries get no tolerance term.
  void SetOrigin(const StateVector& x0);
  bool has_origin() const { return has_origin_; }

  // The origin from a state-file row's values (the rates do not enter).
  void SetOrigin(const StateRow& row);

  // dx_true/dp at x (d's rows relative to the origin). false at a singular
  // configuration.
  bool Sensitivity(const StateVector& x, CalibrationSensitivity* sensitivity) const;

  // covariance += S Sigma_p S^T. false (nothing added) when singular.
  bool AddToState(const StateVector& x, StateMatrix* covariance) const;

  // row->std^2 += the diagonal of S_row Sigma_p S_row^T for every state-file
  // column, S_row from the row's own values. false (nothing added) when
  // singular.
  bool AddToRow(StateRow* row) const;

  // A whole estimate's rows, d's origin at origin_row (the row where d = 0).
  void AddToRows(std::size_t origin_row, std::vector<StateRow>* rows);

 private:
  bool enabled_ = false;
  double arm_radius_ = 0.0;
  double min_abs_sin_ = 0.0;
  Eigen::Matrix<double, kCalibrationParameterCount, 1> variance_;
  bool has_origin_ = false;
  StateVector origin_ = StateVector::Zero();
  Eigen::Matrix<double, 2, kCalibrationParameterCount> origin_l_sensitivity_;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_CALIBRATION_TOLERANCE_H_
