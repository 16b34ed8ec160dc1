#include "solver/estimate_row.h"

#include <algorithm>
#include <cmath>

#include "cradle/kinematics.h"

namespace cradle {
namespace internal {

std::uint32_t SampleFlags(const ChainSample& s, const Model& model) {
  return SampleFlags(s, s.x, model);
}

std::uint32_t SampleFlags(const ChainSample& s, const StateVector& x, const Model& model) {
  std::uint32_t flags = 0;
  if (std::isnan(s.reading[0])) flags |= StateFlag::kTheta1Missing;
  if (std::isnan(s.reading[1])) flags |= StateFlag::kTheta2Missing;
  if (std::abs(ConstraintDeterminant(x(StateIndex::kTheta), x(StateIndex::kTheta + 1))) <
      model.min_abs_sin) {
    flags |= StateFlag::kSingular;
  }
  for (int i = 0; i < 2; ++i) {
    // The bounds hold l in [0, a]; at a bound the contact is at a link end.
    const double l = x(StateIndex::kL + i);
    if (l <= 0.0 || l >= model.link_lengths(i)) flags |= StateFlag::kLinkEnd;
  }
  if (s.stuck) flags |= StateFlag::kSensorStuck;
  if (s.outlier[0]) flags |= StateFlag::kOutlierTheta1;
  if (s.outlier[1]) flags |= StateFlag::kOutlierTheta2;
  return flags;
}

StateRowJacobian StateRowJacobianAt(const StateVector& x, double arm_radius) {
  StateRowJacobian jacobian;
  jacobian.setZero();
  for (int c = 0; c < kNumStateColumns; ++c) {
    if (kStateIndexOfColumn[c] >= 0) jacobian(c, kStateIndexOfColumn[c]) = 1.0;
  }
  // Eq. 18.
  jacobian(StateColumn::kD1Dot, StateIndex::kLDot) = 1.0;
  jacobian(StateColumn::kD1Dot, StateIndex::kThetaDot) = arm_radius;
  jacobian(StateColumn::kD2Dot, StateIndex::kLDot + 1) = 1.0;
  jacobian(StateColumn::kD2Dot, StateIndex::kThetaDot + 1) = -arm_radius;
  // Eq. 7: p3 = r_a (c1, s1) + l1 (-s1, c1).
  const double theta1 = x(StateIndex::kTheta), l1 = x(StateIndex::kL);
  const double s1 = std::sin(theta1), c1 = std::cos(theta1);
  jacobian(StateColumn::kP3x, StateIndex::kTheta) = -arm_radius * s1 - l1 * c1;
  jacobian(StateColumn::kP3y, StateIndex::kTheta) = arm_radius * c1 - l1 * s1;
  jacobian(StateColumn::kP3x, StateIndex::kL) = -s1;
  jacobian(StateColumn::kP3y, StateIndex::kL) = c1;
  return jacobian;
}

StateVector StateOfRow(const StateRow& row) {
  StateVector x = StateVector::Zero();
  for (int c = 0; c < kNumStateColumns; ++c) {
    if (kStateIndexOfColumn[c] >= 0) x(kStateIndexOfColumn[c]) = row.value[c];
  }
  return x;
}

StateRow MakeStateRow(double t, const StateVector& x, const StateMatrix& covariance,
                      double arm_radius) {
  // Outputs as a linear(ized) function of the state: out = J x (+ p3's
  // nonlinearity), so Cov(out) = J Sigma J^T.
  const StateRowJacobian jacobian = StateRowJacobianAt(x, arm_radius);
  const double theta1 = x(StateIndex::kTheta), l1 = x(StateIndex::kL);

  StateRow row;
  row.t = t;
  const Eigen::Matrix<double, kNumStateColumns, 1> linear = jacobian.lazyProduct(x);
  for (int c = 0; c < kNumStateColumns; ++c) row.value[c] = linear(c);
  const Eigen::Vector2d p3 = JointFromRightArm(theta1, l1, arm_radius);
  row.value[StateColumn::kP3x] = p3(0);
  row.value[StateColumn::kP3y] = p3(1);
  // Only the diagonal of J Sigma J^T: (J Sigma)_c . J_c for each output c
  // (the whole 14x14 product took Eigen's general matrix product, several
  // times the work, at every output row).
  const Eigen::Matrix<double, kNumStateColumns, kStateSize> jacobian_covariance =
      jacobian.lazyProduct(covariance);
  for (int c = 0; c < kNumStateColumns; ++c) {
    const double variance = jacobian_covariance.row(c).dot(jacobian.row(c));
    row.std[c] = std::sqrt(std::max(variance, 0.0));
  }
  return row;
}

}  // namespace internal
}  // namespace cradle
