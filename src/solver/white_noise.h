// Internal: the discrete white-noise motion models of one coordinate over a
// step dt, defined once for the estimator's motion prior (residuals.h), the
// prior's tuner (motion_prior_tuner.cc), the simulator's random rate
// (simulator.cc) and the accuracy benchmark's reference filters. Eigen only.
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

// Q from the powers dt^2 .. dt^5 as the caller computed them: products of
// dt in another order round differently, and the accuracy benchmark's
// reference filters keep their own (dt^4 = dt^3 dt, dt^5 = dt^4 dt).
inline Eigen::Matrix3d WhiteNoiseJerkCovariance(double dt, double dt2, double dt3, double dt4,
                                                double dt5) {
  Eigen::Matrix3d q;
  q << dt5 / 20.0, dt4 / 8.0, dt3 / 6.0,  //
      dt4 / 8.0, dt3 / 3.0, dt2 / 2.0,     //
      dt3 / 6.0, dt2 / 2.0, dt;
  return q;
}

inline Eigen::Matrix3d WhiteNoiseJerkCovariance(double dt) {
  const double dt2 = dt * dt, dt3 = dt2 * dt;
  return WhiteNoiseJerkCovariance(dt, dt2, dt3, dt2 * dt2, dt2 * dt3);
}

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_WHITE_NOISE_H_
