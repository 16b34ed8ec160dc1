// Internal: the discrete white-noise motion models of one coordinate over a
// step dt, defined once for the estimator's motion prior (residuals.h) and
// the prior's tuner (motion_prior_tuner.cc). Eigen only.
//
//   constant velocity (white-noise acceleration, state y, y_dot):
//     F = [1 dt]      Q = q [dt^3/3  dt^2/2]
//         [0  1]            [dt^2/2  dt    ]
//   constant acceleration (white-noise jerk, state y, y_dot, y_ddot):
//     F = [1 dt dt^2/2]   Q = q [dt^5/20  dt^4/8  dt^3/6]
//         [0  1 dt    ]         [dt^4/8   dt^3/3  dt^2/2]
//         [0  0  1    ]         [dt^3/6   dt^2/2  dt    ]
//
// Q is the exact covariance of the white noise of PSD q integrated over dt
// (a test integrates it numerically); the functions return it for q = 1.
#ifndef CRADLE_SRC_WHITE_NOISE_H_
#define CRADLE_SRC_WHITE_NOISE_H_

#include "Eigen/Core"

namespace cradle {
namespace internal {

inline Eigen::Matrix2d ConstantVelocityTransition(double dt) {
  Eigen::Matrix2d f;
  f << 1.0, dt, 0.0, 1.0;
  return f;
}

inline Eigen::Matrix2d WhiteNoiseAccelerationCovariance(double dt) {
  Eigen::Matrix2d q;
  q << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
  return q;
}

inline Eigen::Matrix3d ConstantAccelerationTransition(double dt) {
  Eigen::Matrix3d f;
  f << 1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0;
  return f;
}

inline Eigen::Matrix3d WhiteNoiseJerkCovariance(double dt) {
  const double dt2 = dt * dt, dt3 = dt2 * dt;
  Eigen::Matrix3d q;
  q << dt2 * dt3 / 20.0, dt2 * dt2 / 8.0, dt3 / 6.0,  //
      dt2 * dt2 / 8.0, dt3 / 3.0, dt2 / 2.0,           //
      dt3 / 6.0, dt2 / 2.0, dt;
  return q;
}

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_WHITE_NOISE_H_
