#include "cradle/kinematics.h"

#include <cmath>
#include <sstream>

namespace cradle {

ObjectPose ComputeObjectPose(double theta1, double theta2, double l1,
                             double l2, double arm_radius,
                             const Eigen::Vector2d& arm_offset,
                             const Eigen::Vector2d& link_lengths) {
  ObjectPose pose;
  pose.contact1 = ContactPoint1(theta1, arm_radius);
  pose.contact2 = ContactPoint2(theta2, arm_radius, arm_offset);
  pose.joint = JointFromRightArm(theta1, l1, arm_radius);
  pose.free_end1 =
      pose.contact1 - (link_lengths(0) - l1) * Link1Direction(theta1);
  pose.free_end2 =
      pose.contact2 - (link_lengths(1) - l2) * Link2Direction(theta2);
  return pose;
}

bool SolveLinkLengths(double theta1, double theta2, double arm_radius,
                      const Eigen::Vector2d& arm_offset, double min_abs_sin,
                      Eigen::Vector2d* l, std::string* error) {
  if (!std::isfinite(theta1) || !std::isfinite(theta2)) {
    if (error != nullptr) *error = "contact angles are not finite";
    return false;
  }
  if (SolveLinkLengths<double>(theta1, theta2, arm_radius, arm_offset,
                               min_abs_sin, l)) {
    return true;
  }
  if (error != nullptr) {
    std::ostringstream why;
    why << "singular geometry: |sin(theta2 - theta1)| = "
        << std::abs(ConstraintDeterminant(theta1, theta2)) << " < "
        << min_abs_sin << " (links nearly parallel, eq. 11 has no unique solution)";
    *error = why.str();
  }
  return false;
}

}  // namespace cradle
