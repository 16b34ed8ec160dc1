// The residuals of cradle's least-squares problem, one functor each, each
// whitened by its square-root information so that a residual of 1 is a
// 1-sigma deviation. All are templated for Ceres' automatic differentiation;
// the solver linearizes eqs. 11 and 17 with LinearizeConstraints below (and
// the readings and the acceleration hold in chain_problem.cc), with the
// Jacobians written out, which tests hold to these functors' autodiff.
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
#include "cradle/motion_prior.h"
#include "cradle/state.h"
#include "white_noise.h"

namespace cradle {

template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;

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

// Eqs. 11 and 17 whitened, as PositionConstraintResidual and
// VelocityConstraintResidual compute them, with their Jacobians written out
// for the solver's linearization (autodiff over 12-entry jets was a seventh
// of an online update; a test holds the two forms together). Both depend
// on theta, theta_dot, l and l_dot only: the state's first 8 entries. Arm
// i's terms, with rho = +r_a for arm 1 and -r_a for arm 2:
//
//   eq. 11:  [ s l - rho c ]      d/d theta = a = [ l c + rho s ],   d/d l = [ s ]
//            [-c l - rho s ]                      [ l s - rho c ]            [-c ]
//   eq. 17:  [ s ] l_dot + a theta_dot,  d/d theta_dot = a,  d/d l_dot = [ s, -c ]^T,
//            [-c ]
//            d/d l = [ c, s ]^T theta_dot,  d/d theta = [ c, s ]^T l_dot + [ -a_y, a_x ]^T theta_dot
struct ConstraintLinearization {
  static constexpr int kStates = 8;
  Eigen::Matrix<double, 4, 1> residual;        // eq. 11 (2), eq. 17 (2)
  Eigen::Matrix<double, 4, kStates> jacobian;  // over x[0..8)
};

inline void LinearizeConstraints(const StateVector& x, double arm_radius,
                                 const Eigen::Vector2d& arm_offset,
                                 const Eigen::Vector2d& arm_offset_dot, double position_std,
                                 double velocity_std, ConstraintLinearization* out) {
  static_assert(StateIndex::kTheta == 0 && StateIndex::kThetaDot == 2 && StateIndex::kL == 4 &&
                    StateIndex::kLDot == 6,
                "the constraints' Jacobian spans the state's first 8 entries");
  const double inverse_position_std = 1.0 / position_std;
  const double inverse_velocity_std = 1.0 / velocity_std;
  out->jacobian.setZero();
  double p[2] = {arm_offset(0), arm_offset(1)};
  double v[2] = {arm_offset_dot(0), arm_offset_dot(1)};
  for (int i = 0; i < 2; ++i) {
    // Arm i's term of eqs. 11 and 17; r_a enters with + for arm 1, - for 2.
    const double r_a = i == 0 ? arm_radius : -arm_radius;
    const double theta = x(StateIndex::kTheta + i), l = x(StateIndex::kL + i);
    const double theta_dot = x(StateIndex::kThetaDot + i), l_dot = x(StateIndex::kLDot + i);
    const double s = std::sin(theta), c = std::cos(theta);
    // d(eq. 11)/d theta_i, which is also eq. 17's coefficient of theta_dot_i.
    const double a_x = l * c + r_a * s, a_y = l * s - r_a * c;
    p[0] += s * l - r_a * c;
    p[1] += -c * l - r_a * s;
    v[0] += s * l_dot + a_x * theta_dot;
    v[1] += -c * l_dot + a_y * theta_dot;
    const int e_theta = StateIndex::kTheta + i, e_l = StateIndex::kL + i;
    const int e_theta_dot = StateIndex::kThetaDot + i, e_l_dot = StateIndex::kLDot + i;
    out->jacobian(0, e_theta) = a_x * inverse_position_std;
    out->jacobian(1, e_theta) = a_y * inverse_position_std;
    out->jacobian(0, e_l) = s * inverse_position_std;
    out->jacobian(1, e_l) = -c * inverse_position_std;
    // d a_x / d theta = -l s + r_a c = -a_y, d a_y / d theta = l c + r_a s = a_x.
    out->jacobian(2, e_theta) = (c * l_dot - a_y * theta_dot) * inverse_velocity_std;
    out->jacobian(3, e_theta) = (s * l_dot + a_x * theta_dot) * inverse_velocity_std;
    out->jacobian(2, e_l) = c * theta_dot * inverse_velocity_std;
    out->jacobian(3, e_l) = s * theta_dot * inverse_velocity_std;
    out->jacobian(2, e_theta_dot) = a_x * inverse_velocity_std;
    out->jacobian(3, e_theta_dot) = a_y * inverse_velocity_std;
    out->jacobian(2, e_l_dot) = s * inverse_velocity_std;
    out->jacobian(3, e_l_dot) = -c * inverse_velocity_std;
  }
  out->residual << p[0] * inverse_position_std, p[1] * inverse_position_std,
      v[0] * inverse_velocity_std, v[1] * inverse_velocity_std;
}

// Square-root information W (W^T W = Q^-1) of one angle's motion model over
// dt with PSD q, with the exact discrete covariance Q of white_noise.h
// (white-noise acceleration or jerk), plus a floor on the position, Q_yy += eps^2, eps = kMotionNoiseFloor
// times the reading std: a position jitter far below the readings' noise
// (its effect on a rate over n samples, eps / (sqrt(n) dt), is far below
// any rate's std) that keeps the prior's information within about 1e8 times
// the readings'. Without it a stiff prior over a short dt (the jerk model
// at 1 kHz, q ~ 0.01: 1 / (q dt^5 / 720) ~ 1e20) leaves the normal
// equations' Schur complements, which subtract such terms from each other,
// with no correct digit at the level of the data.
inline constexpr double kMotionNoiseFloor = 1e-4;

inline Eigen::Matrix2d WhiteNoiseAccelerationSqrtInformation(double dt, double q,
                                                             double floor_std = 0.0) {
  Eigen::Matrix2d covariance = q * internal::WhiteNoiseAccelerationCovariance(dt);
  covariance(0, 0) += floor_std * floor_std;
  const Eigen::Matrix2d lower = covariance.llt().matrixL();
  return lower.inverse();
}

inline Eigen::Matrix3d WhiteNoiseJerkSqrtInformation(double dt, double q,
                                                     double floor_std = 0.0) {
  Eigen::Matrix3d covariance = q * internal::WhiteNoiseJerkCovariance(dt);
  covariance(0, 0) += floor_std * floor_std;
  const Eigen::Matrix3d lower = covariance.llt().matrixL();
  return lower.inverse();
}

// Motion prior between consecutive samples a and b, dt = t_b - t_a > 0,
// three rows per angle and two per link length:
//
//   angle j, constant acceleration (PSD q_j):
//     r = W3(dt, q_j) ( [th_b    ]   [1 dt dt^2/2] [th_a    ] )
//                     ( [th_dot_b] - [0  1 dt    ] [th_dot_a] )
//                     ( [th_ddb  ]   [0  0  1    ] [th_dda  ] )
//   angle j, constant velocity (PSD q_j):
//     r = [ W2(dt, q_j) ( [th_b; th_dot_b] - [1 dt; 0 1] [th_a; th_dot_a] ) ; 0 ]
//     (the acceleration state is held at zero by AccelerationHoldResidual)
//   link length i, constant velocity (PSD q_l, m^2/s^3), as the angle.
class MotionPriorResidual {
 public:
  static constexpr int kRows = 10;
  // `reading_std`: per angle, for the noise floor.
  MotionPriorResidual(double dt, const std::array<MotionModel, 2>& model,
                      const Eigen::Vector2d& q_theta, double q_l,
                      const Eigen::Vector2d& reading_std)
      : model_(model),
        velocity_transition_(internal::ConstantVelocityTransition(dt)),
        acceleration_transition_(internal::ConstantAccelerationTransition(dt)),
        link_sqrt_information_(WhiteNoiseAccelerationSqrtInformation(dt, q_l)) {
    for (int j = 0; j < 2; ++j) {
      angle_sqrt_information_[j].setZero();
      if (model[j] == MotionModel::kConstantAcceleration) {
        angle_sqrt_information_[j] =
            WhiteNoiseJerkSqrtInformation(dt, q_theta(j), kMotionNoiseFloor * reading_std(j));
      } else {
        angle_sqrt_information_[j].topLeftCorner<2, 2>() = WhiteNoiseAccelerationSqrtInformation(
            dt, q_theta(j), kMotionNoiseFloor * reading_std(j));
      }
    }
  }

  template <typename T>
  bool operator()(const T* const x_a, const T* const x_b, T* residual) const {
    for (int j = 0; j < 2; ++j) {
      const int th = StateIndex::kTheta + j, rate = StateIndex::kThetaDot + j,
                acc = StateIndex::kThetaDdot + j;
      Eigen::Map<Vector3<T>> r(residual + 3 * j);
      if (model_[j] == MotionModel::kConstantAcceleration) {
        const Vector3<T> y_a(x_a[th], x_a[rate], x_a[acc]), y_b(x_b[th], x_b[rate], x_b[acc]);
        r = angle_sqrt_information_[j].cast<T>() *
            (y_b - acceleration_transition_.cast<T>() * y_a);
      } else {
        const Vector2<T> y_a(x_a[th], x_a[rate]), y_b(x_b[th], x_b[rate]);
        r.template head<2>() = angle_sqrt_information_[j].topLeftCorner<2, 2>().cast<T>() *
                               (y_b - velocity_transition_.cast<T>() * y_a);
        r(2) = T(0.0);
      }
    }
    for (int i = 0; i < 2; ++i) {
      const int l = StateIndex::kL + i, rate = StateIndex::kLDot + i;
      const Vector2<T> y_a(x_a[l], x_a[rate]), y_b(x_b[l], x_b[rate]);
      Eigen::Map<Vector2<T>> r(residual + 6 + 2 * i);
      r = link_sqrt_information_.cast<T>() * (y_b - velocity_transition_.cast<T>() * y_a);
    }
    return true;
  }

  static ceres::CostFunction* Create(double dt, const std::array<MotionModel, 2>& model,
                                     const Eigen::Vector2d& q_theta, double q_l,
                                     const Eigen::Vector2d& reading_std) {
    return new ceres::AutoDiffCostFunction<MotionPriorResidual, kRows, kStateSize, kStateSize>(
        new MotionPriorResidual(dt, model, q_theta, q_l, reading_std));
  }

 private:
  std::array<MotionModel, 2> model_;
  Eigen::Matrix2d velocity_transition_;
  Eigen::Matrix3d acceleration_transition_;
  std::array<Eigen::Matrix3d, 2> angle_sqrt_information_;  // 2x2 top-left for CV
  Eigen::Matrix2d link_sqrt_information_;
};

// Under the constant-velocity model an angle's acceleration state is not
// part of the motion: it is held at zero, on every sample,
//
//   r_j = theta_ddot_j / sigma_hold   for each angle j so held (else 0),
//
// with a small sigma_hold. The row involves no other state, so on its own
// it changes no other estimate or covariance (the marginalization prior
// forgets an angle's acceleration when its model changes: Chain).
inline constexpr double kHeldAccelerationStd = 1e-2;  // rad/s^2
class AccelerationHoldResidual {
 public:
  explicit AccelerationHoldResidual(const std::array<bool, 2>& held) : held_(held) {}

  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    for (int j = 0; j < 2; ++j) {
      residual[j] = held_[j] ? x[StateIndex::kThetaDdot + j] / T(kHeldAccelerationStd) : T(0.0);
    }
    return true;
  }

  static ceres::CostFunction* Create(const std::array<bool, 2>& held) {
    return new ceres::AutoDiffCostFunction<AccelerationHoldResidual, 2, kStateSize>(
        new AccelerationHoldResidual(held));
  }

 private:
  std::array<bool, 2> held_;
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
//         (l - a / 2) / (a / 2) ; l_dot / (sigma_rate a) ; theta_ddot / sigma_acc ]
class InitialPriorResidual {
 public:
  static constexpr int kRows = 12;
  InitialPriorResidual(double slip_sigma, double rate_sigma, const Eigen::Vector2d& angle_guess,
                       double angle_sigma, const Eigen::Vector2d& link_lengths,
                       double acceleration_sigma)
      : inverse_slip_sigma_(1.0 / slip_sigma),
        inverse_rate_sigma_(1.0 / rate_sigma),
        angle_guess_(angle_guess),
        inverse_angle_sigma_(1.0 / angle_sigma),
        half_link_(0.5 * link_lengths),
        inverse_acceleration_sigma_(1.0 / acceleration_sigma) {}

  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    for (int i = 0; i < 2; ++i) {
      residual[i] = x[StateIndex::kSlip + i] * T(inverse_slip_sigma_);
      residual[2 + i] = x[StateIndex::kThetaDot + i] * T(inverse_rate_sigma_);
      residual[4 + i] = (x[StateIndex::kTheta + i] - T(angle_guess_(i))) * T(inverse_angle_sigma_);
      residual[6 + i] = (x[StateIndex::kL + i] - T(half_link_(i))) / T(half_link_(i));
      residual[8 + i] = x[StateIndex::kLDot + i] * T(inverse_rate_sigma_) / T(2.0 * half_link_(i));
      residual[10 + i] = x[StateIndex::kThetaDdot + i] * T(inverse_acceleration_sigma_);
    }
    return true;
  }

  static ceres::CostFunction* Create(double slip_sigma, double rate_sigma,
                                     const Eigen::Vector2d& angle_guess, double angle_sigma,
                                     const Eigen::Vector2d& link_lengths,
                                     double acceleration_sigma) {
    return new ceres::AutoDiffCostFunction<InitialPriorResidual, kRows, kStateSize>(
        new InitialPriorResidual(slip_sigma, rate_sigma, angle_guess, angle_sigma, link_lengths,
                                 acceleration_sigma));
  }

 private:
  double inverse_slip_sigma_;
  double inverse_rate_sigma_;
  Eigen::Vector2d angle_guess_;
  double inverse_angle_sigma_;
  Eigen::Vector2d half_link_;
  double inverse_acceleration_sigma_;
};

}  // namespace cradle

#endif  // CRADLE_SRC_RESIDUALS_H_
