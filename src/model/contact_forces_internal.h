// Internal: the two-link statics of contact_forces.h (eqs. 1-4 there),
// templated for forward-mode differentiation, and what a force estimate
// derives from the forces' covariance. Shared with the forces of an object
// of N links whose contacted part is the paper's object (chain_forces.cc).
#ifndef CRADLE_SRC_MODEL_CONTACT_FORCES_INTERNAL_H_
#define CRADLE_SRC_MODEL_CONTACT_FORCES_INTERNAL_H_

#include <cmath>

#include "Eigen/Core"
#include "cradle/contact_forces.h"
#include "cradle/kinematics.h"

namespace cradle {
namespace internal {

// Eqs. (1)-(4) of contact_forces.h. Returns N (2), F (2), J (2) in *y. The
// caller has checked the singularity.
template <typename T>
void ForcesT(const T& theta1, const T& theta2, const T& l1, const T& l2, const T& q1,
             const T& q2, const Vector2<T>& f1, const Vector2<T>& f2, const T& tau1,
             const T& tau2, Eigen::Matrix<T, 6, 1>* y) {
  using std::cos;
  using std::sin;
  const Vector2<T> n1(cos(theta1), sin(theta1));
  const Vector2<T> n2(cos(theta2), sin(theta2));
  const Vector2<T> u1 = Link1Direction(theta1);
  // (1), (2): moment balances about joint 3.
  const T normal1 = -(q1 * n1.dot(f1) + tau1) / l1;
  const T normal2 = (tau2 - q2 * n2.dot(f2)) / l2;
  // (3): the summed force balance, projected on n2 and n1.
  const Vector2<T> b = -(normal1 * n1 + normal2 * n2 + f1 + f2);
  const T s = sin(theta2 - theta1);
  const T friction1 = n2.dot(b) / s;
  const T friction2 = n1.dot(b) / s;
  // (4): link 1's force balance.
  const Vector2<T> joint = -(normal1 * n1 + friction1 * u1 + f1);
  (*y) << normal1, normal2, friction1, friction2, joint(0), joint(1);
}

// From estimate->forces and estimate->covariance (set): the stds, the
// required friction's std, P(N_i <= 0) and, where friction_coefficients
// gives the available friction, P(slip).
void FillForceUncertainty(const Eigen::Vector2d& friction_coefficients,
                          ContactForceEstimate* estimate);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_MODEL_CONTACT_FORCES_INTERNAL_H_
