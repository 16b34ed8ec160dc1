// Kinematics of the free-ended two-link object held by two cylindrical arms
// (Zyada 2009, eqs. 7-18). Everything here is templated on the scalar type so
// that the same expressions serve doubles and ceres::Jet (autodiff).
//
// Frames and symbols (see docs/design.md, "The model"):
//   base frame b = right-arm frame: origin at the right arm's centre.
//   theta_i      contact angle, from x_b to the outward normal at contact s_i,
//                counter-clockwise positive (rad).
//   l_i          distance along link i from its contact point to joint 3 (m).
//   arm_radius   r_a, radius of both arms (m).
//   arm_offset   r_rl = (x_rl, y_rl), left-arm centre minus right-arm centre (m).
#ifndef CRADLE_KINEMATICS_H_
#define CRADLE_KINEMATICS_H_

#include <cmath>
#include <string>

#include "Eigen/Core"
#include "cradle/export.h"

namespace cradle {

template <typename T>
using Vector2 = Eigen::Matrix<T, 2, 1>;

// Default for |sin(theta2 - theta1)| below which eq. 11 is treated as singular.
inline constexpr double kDefaultMinAbsSin = 0.01;

// Unit vector from contact s1 along link 1 towards joint 3: R(theta1) (0, 1).
template <typename T>
Vector2<T> Link1Direction(const T& theta1) {
  using std::cos;
  using std::sin;
  return Vector2<T>(-sin(theta1), cos(theta1));
}

// Unit vector from contact s2 along link 2 towards joint 3: R(theta2) (0, -1).
template <typename T>
Vector2<T> Link2Direction(const T& theta2) {
  using std::cos;
  using std::sin;
  return Vector2<T>(sin(theta2), -cos(theta2));
}

// Contact point s1 on the right arm, base frame.
template <typename T>
Vector2<T> ContactPoint1(const T& theta1, double arm_radius) {
  using std::cos;
  using std::sin;
  return Vector2<T>(arm_radius * cos(theta1), arm_radius * sin(theta1));
}

// Contact point s2 on the left arm, base frame.
template <typename T>
Vector2<T> ContactPoint2(const T& theta2, double arm_radius,
                         const Vector2<T>& arm_offset) {
  using std::cos;
  using std::sin;
  return arm_offset +
         Vector2<T>(arm_radius * cos(theta2), arm_radius * sin(theta2));
}

// Eq. 7: joint 3 through the right arm, p3 = r_a (c1, s1) + l1 (-s1, c1).
template <typename T>
Vector2<T> JointFromRightArm(const T& theta1, const T& l1, double arm_radius) {
  return ContactPoint1(theta1, arm_radius) + l1 * Link1Direction(theta1);
}

// Eq. 8: joint 3 through the left arm, p3 = r_rl + r_a (c2, s2) + l2 (s2, -c2).
template <typename T>
Vector2<T> JointFromLeftArm(const T& theta2, const T& l2, double arm_radius,
                            const Vector2<T>& arm_offset) {
  return ContactPoint2(theta2, arm_radius, arm_offset) +
         l2 * Link2Direction(theta2);
}

// Eq. 11, the position constraint (eq. 8 minus eq. 7 must vanish):
//
//   [ s1   s2 ] [l1]   [ x_rl - r_a (c1 - c2) ]   [0]
//   [-c1  -c2 ] [l2] + [ y_rl - r_a (s1 - s2) ] = [0]
template <typename T>
Vector2<T> PositionConstraint(const T& theta1, const T& theta2, const T& l1,
                              const T& l2, double arm_radius,
                              const Vector2<T>& arm_offset) {
  using std::cos;
  using std::sin;
  const T s1 = sin(theta1), c1 = cos(theta1);
  const T s2 = sin(theta2), c2 = cos(theta2);
  return Vector2<T>(s1 * l1 + s2 * l2 + arm_offset(0) - arm_radius * (c1 - c2),
                    -c1 * l1 - c2 * l2 + arm_offset(1) - arm_radius * (s1 - s2));
}

// Eq. 17, the velocity constraint (time derivative of eq. 11):
//
//   [ s1   s2 ] [l1']   [ r_a s1 + l1 c1   -r_a s2 + l2 c2 ] [theta1']   [x_rl']
//   [-c1  -c2 ] [l2'] + [-r_a c1 + l1 s1    r_a c2 + l2 s2 ] [theta2'] + [y_rl'] = 0
template <typename T>
Vector2<T> VelocityConstraint(const T& theta1, const T& theta2, const T& l1,
                              const T& l2, const T& theta1_dot,
                              const T& theta2_dot, const T& l1_dot,
                              const T& l2_dot, double arm_radius,
                              const Vector2<T>& arm_offset_dot) {
  using std::cos;
  using std::sin;
  const T s1 = sin(theta1), c1 = cos(theta1);
  const T s2 = sin(theta2), c2 = cos(theta2);
  return Vector2<T>(
      s1 * l1_dot + s2 * l2_dot + (arm_radius * s1 + l1 * c1) * theta1_dot +
          (-arm_radius * s2 + l2 * c2) * theta2_dot + arm_offset_dot(0),
      -c1 * l1_dot - c2 * l2_dot + (-arm_radius * c1 + l1 * s1) * theta1_dot +
          (arm_radius * c2 + l2 * s2) * theta2_dot + arm_offset_dot(1));
}

// Determinant of eq. 11's matrix: sin(theta2 - theta1). Zero when the links
// are parallel, where l1, l2 are undetermined.
template <typename T>
T ConstraintDeterminant(const T& theta1, const T& theta2) {
  using std::sin;
  return sin(theta2 - theta1);
}

// Solves eq. 11 for (l1, l2). Returns false, leaving *l untouched, when
// |sin(theta2 - theta1)| < min_abs_sin.
template <typename T>
bool SolveLinkLengths(const T& theta1, const T& theta2, double arm_radius,
                      const Vector2<T>& arm_offset, double min_abs_sin,
                      Vector2<T>* l) {
  using std::abs;
  using std::cos;
  using std::sin;
  const T det = ConstraintDeterminant(theta1, theta2);
  if (!(abs(det) >= T(min_abs_sin))) return false;
  const T s1 = sin(theta1), c1 = cos(theta1);
  const T s2 = sin(theta2), c2 = cos(theta2);
  // A l = -b with A = [s1 s2; -c1 -c2], A^-1 = [-c2 -s2; c1 s1] / det.
  const T b0 = arm_offset(0) - arm_radius * (c1 - c2);
  const T b1 = arm_offset(1) - arm_radius * (s1 - s2);
  (*l)(0) = (c2 * b0 + s2 * b1) / det;
  (*l)(1) = -(c1 * b0 + s1 * b1) / det;
  return true;
}

// Solves eq. 17 for (l1_dot, l2_dot) given the configuration and rolling rates.
// Returns false, leaving *l_dot untouched, when the geometry is singular.
template <typename T>
bool SolveLinkVelocities(const T& theta1, const T& theta2, const T& l1,
                         const T& l2, const T& theta1_dot, const T& theta2_dot,
                         double arm_radius, const Vector2<T>& arm_offset_dot,
                         double min_abs_sin, Vector2<T>* l_dot) {
  using std::abs;
  using std::cos;
  using std::sin;
  const T det = ConstraintDeterminant(theta1, theta2);
  if (!(abs(det) >= T(min_abs_sin))) return false;
  // Eq. 17 with l_dot = 0 gives the remaining terms b; then A l_dot = -b.
  const Vector2<T> b =
      VelocityConstraint(theta1, theta2, l1, l2, theta1_dot, theta2_dot, T(0),
                         T(0), arm_radius, arm_offset_dot);
  const T s1 = sin(theta1), c1 = cos(theta1);
  const T s2 = sin(theta2), c2 = cos(theta2);
  (*l_dot)(0) = (c2 * b(0) + s2 * b(1)) / det;
  (*l_dot)(1) = -(c1 * b(0) + s1 * b(1)) / det;
  return true;
}

// Eq. 12: slip since a reference instant, d1 = dl1 + r_a dtheta1,
// d2 = dl2 - r_a dtheta2.
template <typename T>
Vector2<T> Slip(const Vector2<T>& delta_l, const Vector2<T>& delta_theta,
                double arm_radius) {
  return Vector2<T>(delta_l(0) + arm_radius * delta_theta(0),
                    delta_l(1) - arm_radius * delta_theta(1));
}

// Eq. 18: slip rate, d1' = l1' + r_a theta1', d2' = l2' - r_a theta2'.
template <typename T>
Vector2<T> SlipRate(const Vector2<T>& l_dot, const Vector2<T>& theta_dot,
                    double arm_radius) {
  return Slip(l_dot, theta_dot, arm_radius);
}

// Everything needed to draw the object in the base frame.
struct ObjectPose {
  Eigen::Vector2d contact1;   // s1, on the right arm
  Eigen::Vector2d contact2;   // s2, on the left arm
  Eigen::Vector2d joint;      // p3 (eq. 7)
  Eigen::Vector2d free_end1;  // end of link 1 beyond s1, a1 - l1 from it
  Eigen::Vector2d free_end2;  // end of link 2 beyond s2, a2 - l2 from it
};

CRADLE_EXPORT ObjectPose ComputeObjectPose(double theta1, double theta2, double l1, double l2,
                                           double arm_radius, const Eigen::Vector2d& arm_offset,
                                           const Eigen::Vector2d& link_lengths);

// Double-precision solve of eq. 11 with a message naming the cause on failure.
CRADLE_EXPORT bool SolveLinkLengths(double theta1, double theta2, double arm_radius,
                                    const Eigen::Vector2d& arm_offset, double min_abs_sin,
                                    Eigen::Vector2d* l, std::string* error);

}  // namespace cradle

#endif  // CRADLE_KINEMATICS_H_
