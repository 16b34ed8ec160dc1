// The state of one sample in cradle's window estimators, and the Eigen types
// that hold it and its covariance. Eigen only: a user of the estimators needs
// no solver headers.
//
// The state of sample k (kStateSize = 12 entries):
//   x = [theta1, theta2, theta1_dot, theta2_dot, l1, l2, l1_dot, l2_dot, d1, d2,
//        theta1_ddot, theta2_ddot]
// rad, rad, rad/s, rad/s, m, m, m/s, m/s, m, m, rad/s^2, rad/s^2. d is the
// cumulative slip since the log's first sample (eq. 12), carried as a state
// so that its covariance stays correct after that sample has left the
// window. The angular accelerations belong to the white-noise-jerk
// (constant-acceleration) motion prior; under the white-noise-acceleration
// (constant-velocity) prior they are held at zero.
#ifndef CRADLE_STATE_H_
#define CRADLE_STATE_H_

#include <cstddef>
#include <functional>

#include "Eigen/Core"
#include "cradle/state_layout.h"

namespace cradle {

// The paper's object (two contacts); the layout for any object is in
// cradle/state_layout.h, whose rule these are.
inline constexpr int kStateSize = StateSizeFor(2);

// Offsets of the two-entry groups in the state: x[StateIndex::kL + i] is l_(i+1).
struct StateIndex {
  static constexpr int kTheta = StateEntryFor(StateQuantity::kTheta, 0, 2);
  static constexpr int kThetaDot = StateEntryFor(StateQuantity::kThetaDot, 0, 2);
  static constexpr int kL = StateEntryFor(StateQuantity::kL, 0, 2);
  static constexpr int kLDot = StateEntryFor(StateQuantity::kLDot, 0, 2);
  static constexpr int kSlip = StateEntryFor(StateQuantity::kSlip, 0, 2);
  static constexpr int kThetaDdot = StateEntryFor(StateQuantity::kThetaDdot, 0, 2);
};
static_assert(kStateSize == 12 && StateIndex::kThetaDdot == 10, "the paper's object's state");

using StateVector = Eigen::Matrix<double, kStateSize, 1>;
using StateMatrix = Eigen::Matrix<double, kStateSize, kStateSize>;

// Receives an estimate's rows as states with their full covariance, for what
// needs more than the state file's per-column std (the contact forces' std
// needs the theta-l correlation: contact_forces.h). `row` is the row's index
// in the log, t its time (s). Called once per row, in any order and, where
// an estimator solves rows on several threads, from those threads at once
// (each row from one thread, so writes to a slot per row need no lock).
using RowStateObserver = std::function<void(std::size_t row, double t, const StateVector& x,
                                            const StateMatrix& covariance)>;

}  // namespace cradle

#endif  // CRADLE_STATE_H_
