#include "calibration_tolerance.h"

#include <algorithm>
#include <cmath>

#include "ceres/jet.h"
#include "cradle/kinematics.h"
#include "estimate_row.h"

namespace cradle {
namespace internal {
namespace {

using Jet = ceres::Jet<double, kCalibrationParameterCount>;
enum Parameter { kArmRadius = 0, kOffsetX = 1, kOffsetY = 2, kBias1 = 3, kBias2 = 4 };

// The lengths and their rates that the readings behind x imply when the
// geometry and the skins' zero are off by p (the jets' parameters):
//   theta = theta^ - b, r_a = r_a^ + dr_a, r_rl = r_rl^ + (dx, dy),
// with r_rl^ and its rate those x^ satisfies (eqs. 11 and 17 at x^), so
// that p = 0 gives x^'s own l and l_dot.
bool ImpliedLengthsAndRates(const StateVector& x, double arm_radius, double min_abs_sin,
                            Vector2<Jet>* l, Vector2<Jet>* l_dot) {
  const double theta1_hat = x(StateIndex::kTheta), theta2_hat = x(StateIndex::kTheta + 1);
  if (!(std::abs(ConstraintDeterminant(theta1_hat, theta2_hat)) >= min_abs_sin)) return false;
  const Eigen::Vector2d l_hat = x.segment<2>(StateIndex::kL);
  const Eigen::Vector2d theta_dot = x.segment<2>(StateIndex::kThetaDot);
  const Eigen::Vector2d l_dot_hat = x.segment<2>(StateIndex::kLDot);
  // Eq. 11 is A l + b(r_rl) = 0 with b linear in r_rl: r_rl^ = -(A l^ + b(0)).
  const Eigen::Vector2d arm_offset_hat = -PositionConstraint(
      theta1_hat, theta2_hat, l_hat(0), l_hat(1), arm_radius, Eigen::Vector2d::Zero().eval());
  // Eq. 17 likewise for the arms' rate.
  const Eigen::Vector2d arm_offset_dot_hat =
      -VelocityConstraint(theta1_hat, theta2_hat, l_hat(0), l_hat(1), theta_dot(0),
                          theta_dot(1), l_dot_hat(0), l_dot_hat(1), arm_radius,
                          Eigen::Vector2d::Zero().eval());

  const Jet r_a(arm_radius, kArmRadius);
  const Jet theta1 = theta1_hat - Jet(0.0, kBias1);
  const Jet theta2 = theta2_hat - Jet(0.0, kBias2);
  const Vector2<Jet> arm_offset(arm_offset_hat(0) + Jet(0.0, kOffsetX),
                                arm_offset_hat(1) + Jet(0.0, kOffsetY));
  using std::cos;
  using std::sin;
  const Jet s1 = sin(theta1), c1 = cos(theta1), s2 = sin(theta2), c2 = cos(theta2);
  const Jet det = ConstraintDeterminant(theta1, theta2);
  // Eq. 11: A l = -b, A = [s1 s2; -c1 -c2], A^-1 = [-c2 -s2; c1 s1] / det.
  const Jet b0 = arm_offset(0) - r_a * (c1 - c2);
  const Jet b1 = arm_offset(1) - r_a * (s1 - s2);
  (*l)(0) = (c2 * b0 + s2 * b1) / det;
  (*l)(1) = -(c1 * b0 + s1 * b1) / det;
  // Eq. 17: A l_dot = -(B theta_dot + r_rl'), B as in VelocityConstraint.
  const Jet v0 = (r_a * s1 + (*l)(0) * c1) * theta_dot(0) +
                 (-r_a * s2 + (*l)(1) * c2) * theta_dot(1) + arm_offset_dot_hat(0);
  const Jet v1 = (-r_a * c1 + (*l)(0) * s1) * theta_dot(0) +
                 (r_a * c2 + (*l)(1) * s2) * theta_dot(1) + arm_offset_dot_hat(1);
  (*l_dot)(0) = (c2 * v0 + s2 * v1) / det;
  (*l_dot)(1) = -(c1 * v0 + s1 * v1) / det;
  return true;
}

}  // namespace

CalibrationTolerance::CalibrationTolerance(const Model& model)
    : enabled_(model.has_calibration_tolerance()),
      arm_radius_(model.arm_radius),
      min_abs_sin_(model.min_abs_sin) {
  variance_ << model.arm_radius_std * model.arm_radius_std,
      model.arm_offset_std(0) * model.arm_offset_std(0),
      model.arm_offset_std(1) * model.arm_offset_std(1),
      model.theta_bias_std * model.theta_bias_std, model.theta_bias_std * model.theta_bias_std;
  origin_l_sensitivity_.setZero();
}

void CalibrationTolerance::SetOrigin(const StateVector& x0) {
  Vector2<Jet> l, l_dot;
  origin_ = x0;
  has_origin_ = ImpliedLengthsAndRates(x0, arm_radius_, min_abs_sin_, &l, &l_dot);
  if (!has_origin_) return;
  origin_l_sensitivity_.row(0) = l(0).v.transpose();
  origin_l_sensitivity_.row(1) = l(1).v.transpose();
}

namespace {

StateVector StateOfRow(const StateRow& row) {
  StateVector x = StateVector::Zero();
  for (int c = 0; c < kNumStateColumns; ++c) {
    if (kStateIndexOfColumn[c] >= 0) x(kStateIndexOfColumn[c]) = row.value[c];
  }
  return x;
}

}  // namespace

void CalibrationTolerance::SetOrigin(const StateRow& row) { SetOrigin(StateOfRow(row)); }

void CalibrationTolerance::AddToRows(std::size_t origin_row, std::vector<StateRow>* rows) {
  if (!enabled_ || origin_row >= rows->size()) return;
  SetOrigin((*rows)[origin_row]);
  for (StateRow& row : *rows) AddToRow(&row);
}

bool CalibrationTolerance::Sensitivity(const StateVector& x,
                                       CalibrationSensitivity* sensitivity) const {
  Vector2<Jet> l, l_dot;
  if (!ImpliedLengthsAndRates(x, arm_radius_, min_abs_sin_, &l, &l_dot)) return false;
  CalibrationSensitivity& s = *sensitivity;
  s.setZero();
  s(StateIndex::kTheta, kBias1) = -1.0;
  s(StateIndex::kTheta + 1, kBias2) = -1.0;
  for (int i = 0; i < 2; ++i) {
    s.row(StateIndex::kL + i) = l(i).v.transpose();
    s.row(StateIndex::kLDot + i) = l_dot(i).v.transpose();
  }
  if (has_origin_) {
    // Eq. 12: d1 = dl1 + r_a dtheta1, d2 = dl2 - r_a dtheta2; the bias
    // cancels in dtheta, r_a's tolerance does not.
    for (int i = 0; i < 2; ++i) {
      const double sign = i == 0 ? 1.0 : -1.0;
      s.row(StateIndex::kSlip + i) = s.row(StateIndex::kL + i) - origin_l_sensitivity_.row(i);
      s(StateIndex::kSlip + i, kArmRadius) +=
          sign * (x(StateIndex::kTheta + i) - origin_(StateIndex::kTheta + i));
    }
  }
  return true;
}

bool CalibrationTolerance::AddToState(const StateVector& x, StateMatrix* covariance) const {
  if (!enabled_) return true;
  CalibrationSensitivity s;
  if (!Sensitivity(x, &s)) return false;
  *covariance += s * variance_.asDiagonal() * s.transpose();
  return true;
}

bool CalibrationTolerance::AddToRow(StateRow* row) const {
  if (!enabled_) return true;
  const StateVector x = StateOfRow(*row);
  CalibrationSensitivity s;
  if (!Sensitivity(x, &s)) return false;
  Eigen::Matrix<double, kNumStateColumns, kCalibrationParameterCount> s_row =
      StateRowJacobianAt(x, arm_radius_) * s;
  // The derived columns' own r_a: eq. 18's r_a theta_dot, eq. 7's r_a (c1, s1).
  const double theta1 = x(StateIndex::kTheta);
  s_row(StateColumn::kD1Dot, kArmRadius) += x(StateIndex::kThetaDot);
  s_row(StateColumn::kD2Dot, kArmRadius) -= x(StateIndex::kThetaDot + 1);
  s_row(StateColumn::kP3x, kArmRadius) += std::cos(theta1);
  s_row(StateColumn::kP3y, kArmRadius) += std::sin(theta1);
  for (int c = 0; c < kNumStateColumns; ++c) {
    const double added = s_row.row(c).cwiseAbs2().dot(variance_);
    row->std[c] = std::sqrt(row->std[c] * row->std[c] + added);
  }
  return true;
}

}  // namespace internal
}  // namespace cradle
