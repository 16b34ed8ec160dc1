// Internal: the arm offset's rate at a sample, which eq. 17 needs and the
// log does not give.
//
// Both rules are applied in one place, InputBuilder (chain_inputs.h).
// Batch and the online / fixed-lag window take the difference quotient of
// the offsets held at the sample's neighbours, (r_(k+1) - r_(k-1)) /
// (t_(k+1) - t_(k-1)), one-sided where a neighbour is missing: at the log's
// ends, and online at the newest sample until the next one arrives, when
// it becomes central (online, the log's first sample keeps a rate of zero).
//
// Direct deliberately takes the backward difference of the two latest
// logged offsets instead: like the paper's per-sample solve, a row uses
// only the readings up to it. Both are this one quotient.
#ifndef CRADLE_SRC_ARM_OFFSET_RATE_H_
#define CRADLE_SRC_ARM_OFFSET_RATE_H_

#include "Eigen/Core"

namespace cradle {
namespace internal {

// (offset_after - offset_before) / (t_after - t_before).
inline Eigen::Vector2d ArmOffsetRate(double t_before, const Eigen::Vector2d& offset_before,
                                     double t_after, const Eigen::Vector2d& offset_after) {
  return (offset_after - offset_before) / (t_after - t_before);
}

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_ARM_OFFSET_RATE_H_
