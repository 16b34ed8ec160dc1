// The residuals of cradle's least-squares problem, one functor each, each
// whitened by its square-root information so that a residual of 1 is a
// 1-sigma deviation. All are templated for Ceres' automatic differentiation.
//
// Internal: the state layout is in cradle/state.h.
#ifndef CRADLE_SRC_RESIDUALS_H_
#define CRADLE_SRC_RESIDUALS_H_

#include <array>
#include <cmath>

#include "Eigen/Core"
#include "Eigen/Cholesky"
#include "Eigen/LU"
#include "ceres/autodiff_cost_function.h"
#include "cradle/kinematics.h"
#include "cradle/state.h"

namespace cradle {

// A contact-angle reading of one sensor:
//
//   r = (theta_j - z_j) / sigma
//
// (the robust loss is applied by the solver, not here).
class AngleMeasurementResidual {
 public:
  AngleMeasurementResidual(int sensor, double reading, double sigma)
      : sensor_(sensor), reading_(reading), inverse_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    residual[0] = (x[StateIndex::kTheta + sensor_] - T(reading_)) * inverse_sigma_;
    return true;
  }

  static ceres::CostFunction* Create(int sensor, double reading, double sigma) {
    return new ceres::AutoDiffCostFunction<AngleMeasurementResidual, 1, kStateSize>(
        new AngleMeasurementResidual(sensor, reading, sigma));
  }

 private:
  int sensor_;
  double reading_;
  double inverse_sigma_;
};

// Eq. 11, the position constraint, with a model-error std (m):
//
//   r = [ s1 l1 + s2 l2 + x_rl - r_a (c1 - c2) ] / sigma
//       [-c1 l1 - c2 l2 + y_rl - r_a (s1 - s2) ]
class PositionConstraintResidual {
 public:
  PositionConstraintResidual(double arm_radius, const Eigen::Vector2d& arm_offset, double sigma)
      : arm_radius_(arm_radius), arm_offset_(arm_offset), inverse_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    Eigen::Map<Vector2<T>> r(residual);
    r = PositionConstraint(x[StateIndex::kTheta], x[StateIndex::kTheta + 1], x[StateIndex::kL], x[StateIndex::kL + 1],
                           arm_radius_, Vector2<T>(arm_offset_.cast<T>())) *
        T(inverse_sigma_);
    return true;
  }

  static ceres::CostFunction* Create(double arm_radius, const Eigen::Vector2d& arm_offset,
                                     double sigma) {
    return new ceres::AutoDiffCostFunction<PositionConstraintResidual, 2, kStateSize>(
        new PositionConstraintResidual(arm_radius, arm_offset, sigma));
  }

 private:
  double arm_radius_;
  Eigen::Vector2d arm_offset_;
  double inverse_sigma_;
};

// Eq. 17, the velocity constraint, with a model-error std (m/s):
//
//   r = ( A(theta) l_dot + B(theta, l) theta_dot + r_rl_dot ) / sigma
class VelocityConstraintResidual {
 public:
  VelocityConstraintResidual(double arm_radius, const Eigen::Vector2d& arm_offset_dot,
                             double sigma)
      : arm_radius_(arm_radius), arm_offset_dot_(arm_offset_dot), inverse_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    Eigen::Map<Vector2<T>> r(residual);
    r = VelocityConstraint(x[StateIndex::kTheta], x[StateIndex::kTheta + 1], x[StateIndex::kL], x[StateIndex::kL + 1],
                           x[StateIndex::kThetaDot], x[StateIndex::kThetaDot + 1], x[StateIndex::kLDot],
                           x[StateIndex::kLDot + 1], arm_radius_,
                           Vector2<T>(arm_offset_dot_.cast<T>())) *
        T(inverse_sigma_);
    return true;
  }

  static ceres::CostFunction* Create(double arm_radius, const Eigen::Vector2d& arm_offset_dot,
                                     double sigma) {
    return new ceres::AutoDiffCostFunction<VelocityConstraintResidual, 2, kStateSize>(
        new VelocityConstraintResidual(arm_radius, arm_offset_dot, sigma));
  }

 private:
  double arm_radius_;
  Eigen::Vector2d arm_offset_dot_;
  double inverse_sigma_;
};

// Square-root information of the white-noise-acceleration (constant
// velocity) model over dt with acceleration PSD q:
//
//   Q = q [dt^3/3  dt^2/2]      W = chol(Q)^-1, so that W^T W = Q^-1.
//         [dt^2/2  dt    ]
inline Eigen::Matrix2d WhiteNoiseAccelerationSqrtInformation(double dt, double q) {
  Eigen::Matrix2d covariance;
  covariance << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
  covariance *= q;
  const Eigen::Matrix2d lower = covariance.llt().matrixL();
  return lower.inverse();
}

// Motion prior between consecutive samples a and b, dt = t_b - t_a > 0: a
// white-noise-acceleration model for each angle (PSD q_theta(j), rad^2/s^3)
// and each link length (PSD q_l, m^2/s^3), with the exact discrete covariance:
//
//   r_y = W(dt, q) ( [y_b    ] - [1 dt] [y_a    ] )   for y in theta1, theta2, l1, l2
//                  ( [y_dot_b]   [0  1] [y_dot_a] )
class MotionPriorResidual {
 public:
  MotionPriorResidual(double dt, const Eigen::Vector2d& q_theta, double q_l)
      : dt_(dt),
        sqrt_information_{WhiteNoiseAccelerationSqrtInformation(dt, q_theta(0)),
                          WhiteNoiseAccelerationSqrtInformation(dt, q_theta(1)),
                          WhiteNoiseAccelerationSqrtInformation(dt, q_l),
                          WhiteNoiseAccelerationSqrtInformation(dt, q_l)} {}

  template <typename T>
  bool operator()(const T* const x_a, const T* const x_b, T* residual) const {
    for (int group = 0; group < 2; ++group) {  // 0: angles, 1: link lengths
      const int value = group == 0 ? StateIndex::kTheta : StateIndex::kL;
      const int rate = group == 0 ? StateIndex::kThetaDot : StateIndex::kLDot;
      for (int i = 0; i < 2; ++i) {
        const Eigen::Matrix2d& w = sqrt_information_[2 * group + i];
        const Vector2<T> error(x_b[value + i] - x_a[value + i] - T(dt_) * x_a[rate + i],
                               x_b[rate + i] - x_a[rate + i]);
        Eigen::Map<Vector2<T>> r(residual + 4 * group + 2 * i);
        r = w.cast<T>() * error;
      }
    }
    return true;
  }

  static ceres::CostFunction* Create(double dt, const Eigen::Vector2d& q_theta, double q_l) {
    return new ceres::AutoDiffCostFunction<MotionPriorResidual, 8, kStateSize, kStateSize>(
        new MotionPriorResidual(dt, q_theta, q_l));
  }

 private:
  double dt_;
  // theta1, theta2, l1, l2
  std::array<Eigen::Matrix2d, 4> sqrt_information_;
};

// Eq. 12 between consecutive samples ties the cumulative slip states:
//
//   r = ( d_b - d_a - (l_b - l_a) - [+r_a; -r_a] .* (theta_b - theta_a) ) / sigma
//
// sigma (m) is a small model-error std; over n samples it adds sqrt(n) sigma
// to the slip's uncertainty.
class SlipIncrementResidual {
 public:
  SlipIncrementResidual(double arm_radius, double sigma)
      : arm_radius_(arm_radius), inverse_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* const x_a, const T* const x_b, T* residual) const {
    const Vector2<T> delta_l(x_b[StateIndex::kL] - x_a[StateIndex::kL], x_b[StateIndex::kL + 1] - x_a[StateIndex::kL + 1]);
    const Vector2<T> delta_theta(x_b[StateIndex::kTheta] - x_a[StateIndex::kTheta],
                                 x_b[StateIndex::kTheta + 1] - x_a[StateIndex::kTheta + 1]);
    const Vector2<T> slip = Slip(delta_l, delta_theta, arm_radius_);
    residual[0] = (x_b[StateIndex::kSlip] - x_a[StateIndex::kSlip] - slip(0)) * T(inverse_sigma_);
    residual[1] = (x_b[StateIndex::kSlip + 1] - x_a[StateIndex::kSlip + 1] - slip(1)) * T(inverse_sigma_);
    return true;
  }

  static ceres::CostFunction* Create(double arm_radius, double sigma) {
    return new ceres::AutoDiffCostFunction<SlipIncrementResidual, 2, kStateSize, kStateSize>(
        new SlipIncrementResidual(arm_radius, sigma));
  }

 private:
  double arm_radius_;
  double inverse_sigma_;
};

// The prior on the log's first sample: the slip starts at zero, and the
// rolling rates, the angles and the link lengths are weakly bounded (a
// sensor that has not read yet, a rate before a second reading, l at a
// singular configuration are otherwise unobserved):
//
//   r = [ d / sigma_d ; theta_dot / sigma_rate ; (theta - theta_guess) / sigma_angle ;
//         (l - a / 2) / (a / 2) ; l_dot / (sigma_rate a) ]
class InitialPriorResidual {
 public:
  InitialPriorResidual(double slip_sigma, double rate_sigma, const Eigen::Vector2d& angle_guess,
                       double angle_sigma, const Eigen::Vector2d& link_lengths)
      : inverse_slip_sigma_(1.0 / slip_sigma),
        inverse_rate_sigma_(1.0 / rate_sigma),
        angle_guess_(angle_guess),
        inverse_angle_sigma_(1.0 / angle_sigma),
        half_link_(0.5 * link_lengths) {}

  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    for (int i = 0; i < 2; ++i) {
      residual[i] = x[StateIndex::kSlip + i] * T(inverse_slip_sigma_);
      residual[2 + i] = x[StateIndex::kThetaDot + i] * T(inverse_rate_sigma_);
      residual[4 + i] = (x[StateIndex::kTheta + i] - T(angle_guess_(i))) * T(inverse_angle_sigma_);
      residual[6 + i] = (x[StateIndex::kL + i] - T(half_link_(i))) / T(half_link_(i));
      residual[8 + i] = x[StateIndex::kLDot + i] * T(inverse_rate_sigma_) / T(2.0 * half_link_(i));
    }
    return true;
  }

  static ceres::CostFunction* Create(double slip_sigma, double rate_sigma,
                                     const Eigen::Vector2d& angle_guess, double angle_sigma,
                                     const Eigen::Vector2d& link_lengths) {
    return new ceres::AutoDiffCostFunction<InitialPriorResidual, 10, kStateSize>(
        new InitialPriorResidual(slip_sigma, rate_sigma, angle_guess, angle_sigma, link_lengths));
  }

 private:
  double inverse_slip_sigma_;
  double inverse_rate_sigma_;
  Eigen::Vector2d angle_guess_;
  double inverse_angle_sigma_;
  Eigen::Vector2d half_link_;
};

}  // namespace cradle

#endif  // CRADLE_SRC_RESIDUALS_H_
