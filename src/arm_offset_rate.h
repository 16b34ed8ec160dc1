// Internal: the arm offset's rate at a sample, which eq. 17 needs and the
// log does not give.
#ifndef CRADLE_SRC_ARM_OFFSET_RATE_H_
#define CRADLE_SRC_ARM_OFFSET_RATE_H_

#include "Eigen/Core"

namespace cradle {
namespace internal {

// The difference quotient of the offsets of a sample's neighbours,
// (r_(k+1) - r_(k-1)) / (t_(k+1) - t_(k-1)), one-sided where a neighbour is
// missing (the log's ends; online, the newest sample until the next one
// arrives).
inline Eigen::Vector2d ArmOffsetRate(double t_before, const Eigen::Vector2d& offset_before,
                                     double t_after, const Eigen::Vector2d& offset_after) {
  return (offset_after - offset_before) / (t_after - t_before);
}

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_ARM_OFFSET_RATE_H_
