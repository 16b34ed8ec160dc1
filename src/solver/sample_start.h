// Internal: the states Gauss-Newton starts a sample from, before any solve.
#ifndef CRADLE_SRC_SAMPLE_START_H_
#define CRADLE_SRC_SAMPLE_START_H_

#include <array>

#include "Eigen/Core"
#include "cradle/model.h"
#include "cradle/state.h"

namespace cradle {
namespace internal {

// The log's first sample: angles from the readings (or the guess), rates
// zero, l from eq. 11 (clamped to the links), slip zero.
StateVector InitialState(const Model& model, const Eigen::Vector2d& angles,
                         const Eigen::Vector2d& arm_offset);
// The next, by constant-acceleration prediction from the previous state
// (constant velocity where the acceleration is held at zero), with l and
// l_dot re-solved from eqs. 11 and 17 where they are solvable and the slip
// advanced by eq. 12.
StateVector PredictState(const Model& model, const StateVector& previous, double dt,
                         const Eigen::Vector2d& arm_offset);

// x with its link lengths from eq. 11 at its angles (clamped to the links),
// where solvable; x unchanged otherwise.
StateVector WithClosedLinkLengths(const Model& model, StateVector x,
                                  const Eigen::Vector2d& arm_offset);

// The angle guess for the log's first sample: the readings that exist, and
// for a sensor that has none the other angle -+ pi/2 (the best-conditioned
// configuration, links perpendicular); (3 pi / 4, pi / 4) with no reading.
Eigen::Vector2d FirstAngleGuess(const std::array<double, 2>& reading);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_SAMPLE_START_H_
