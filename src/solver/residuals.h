// The residuals of cradle's least-squares problem, each defined once: its
// functor (templated, for Ceres' automatic differentiation: the tests' and
// the pair blocks' source), its Jacobian (written out where autodiff would
// cost, held to the functor's autodiff by residuals_test.cc), its whitening
// (square-root information, so that a residual of 1 is a 1-sigma deviation)
// and its loss, the model being GTSAM's NoiseModelFactor and Ceres'
// SizedCostFunction with its Corrector. The residuals a sample has, and
// those of a pair of consecutive samples, are listed once, at the end of
// this file (VisitUnaryResiduals, VisitPairResiduals): the batch solver, the
// incremental smoother, the marginalization and the tests' Ceres problem
// all loop over these lists.
//
// A unary residual (on one sample's state) provides
//   kRows                      its rows,
//   Linearize(x)               r and J at x over the state entries it
//                              touches (a Linearization: a fixed-size block
//                              of contiguous entries),
//   huber_width()              its loss: Huber of that width (in sigmas) when
//                              > 0, else none,
//   outlier_flag()             which of the sample's outlier flags the loss
//                              sets (-1: none),
//   MakeCostFunction()         the Ceres cost function of its functor;
// a pair residual (on two consecutive samples) is linear and homogeneous,
// r = J_a x_a + J_b x_b, and provides kRows and MakeCostFunction(): its
// constant Jacobians are taken from that (ChainProblem's pair blocks).
//
// Internal: the state layout is in cradle/state.h.
#ifndef CRADLE_SRC_RESIDUALS_H_
#define CRADLE_SRC_RESIDUALS_H_

#include <array>
#include <cmath>
#include <memory>

#include "Eigen/Cholesky"
#include "Eigen/Core"
#include "Eigen/LU"
#include "ceres/autodiff_cost_function.h"
#include "cradle/estimator_options.h"
#include "cradle/kinematics.h"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "cradle/state.h"
#include "solver/white_noise.h"

namespace cradle {

template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;

// The loss of a whitened residual of squared norm s, and its
// iteratively-reweighted Gauss-Newton weight, as ceres::HuberLoss(width):
// rho(s) = s inside, 2 width sqrt(s) - width^2 outside, weight = rho'(s).
// `outside` is the outlier flag of the state file: the one place it is
// decided, beside the weight it goes with.
struct RobustLoss {
  double weight = 1.0;
  double rho = 0.0;
  bool outside = false;
};
inline RobustLoss Huber(double s, double width) {
  if (width <= 0.0 || s <= width * width) return {1.0, s, false};
  const double norm = std::sqrt(s);
  return {width / norm, 2.0 * width * norm - width * width, true};
}

// A residual of Rows rows linearized at a state: r and its Jacobian over
// the Span contiguous state entries [first, first + Span) (the others'
// columns are zero). Fixed sizes: the blocks are small, and products of
// dynamic size cost several times these.
template <int Rows, int Span, int Options = (Rows == 1 && Span != 1) ? Eigen::RowMajor
                                                                     : Eigen::ColMajor>
struct Linearization {
  static constexpr int kRows = Rows;
  static constexpr int kSpan = Span;
  Eigen::Matrix<double, Rows, 1> residual;
  Eigen::Matrix<double, Rows, Span, Options> jacobian;
  int first = 0;
};

// Adds a linearized residual's Gauss-Newton terms under its loss,
//   h += w J^T J,  g += w J^T r  (w: the loss' weight),
// and returns its cost 1/2 rho; `outside` receives the loss' outlier flag.
// A one-row, one-entry residual (a reading, a held acceleration) adds its
// two numbers; a block, its products over its span.
template <int Rows, int Span, int Options>
double AddToNormalEquations(const Linearization<Rows, Span, Options>& l, double huber_width,
                            StateMatrix* h, StateVector* g, bool* outside) {
  if constexpr (Rows == 1 && Span == 1) {
    const double r = l.residual(0), j = l.jacobian(0, 0);
    const RobustLoss loss = Huber(r * r, huber_width);
    *outside = loss.outside;
    (*h)(l.first, l.first) += loss.weight * j * j;
    (*g)(l.first) += loss.weight * j * r;
    return 0.5 * loss.rho;
  } else {
    const RobustLoss loss = Huber(l.residual.squaredNorm(), huber_width);
    *outside = loss.outside;
    const auto add = [&](auto&& h_span, auto&& g_span) {
      const auto j_transpose = l.jacobian.transpose();
      if (loss.weight == 1.0) {
        h_span.noalias() += j_transpose.lazyProduct(l.jacobian);
        g_span.noalias() += j_transpose.lazyProduct(l.residual);
      } else {
        h_span.noalias() += loss.weight * j_transpose.lazyProduct(l.jacobian);
        g_span.noalias() += loss.weight * j_transpose.lazyProduct(l.residual);
      }
    };
    if constexpr (Span == kStateSize) {
      add(*h, *g);
    } else {
      add(h->template block<Span, Span>(l.first, l.first), g->template segment<Span>(l.first));
    }
    return 0.5 * loss.rho;
  }
}

// The Ceres cost function of a residual's functor (Derived), with Rows
// residuals over parameter blocks of the given sizes.
template <typename Derived, int Rows, int... BlockSizes>
struct AutoDiffResidual {
  static constexpr int kRows = Rows;
  std::unique_ptr<ceres::CostFunction> MakeCostFunction() const {
    return std::make_unique<ceres::AutoDiffCostFunction<Derived, Rows, BlockSizes...>>(
        new Derived(static_cast<const Derived&>(*this)));
  }
};

// A residual on one sample's state, with no loss and no outlier flag
// unless Derived says otherwise.
template <typename Derived, int Rows>
struct UnaryResidual : AutoDiffResidual<Derived, Rows, kStateSize> {
  double huber_width() const { return 0.0; }
  int outlier_flag() const { return -1; }
};

// A residual on two consecutive samples' states (x_a the earlier).
template <typename Derived, int Rows>
struct LinearPairResidual : AutoDiffResidual<Derived, Rows, kStateSize, kStateSize> {};

// ---------------------------------------------------------------------------
// The unary residuals.

// A contact-angle reading of one sensor, under the Huber loss (the outlier
// flag of that sensor):
//
//   r = (theta_j - z_j) / sigma
//
// One nonzero Jacobian entry, 1 / sigma: no autodiff needed.
class AngleMeasurementResidual : public UnaryResidual<AngleMeasurementResidual, 1> {
 public:
  AngleMeasurementResidual(int sensor, double reading, double sigma, double huber_width = 0.0)
      : sensor_(sensor),
        reading_(reading),
        inverse_sigma_(1.0 / sigma),
        huber_width_(huber_width) {}

  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    residual[0] = (x[StateIndex::kTheta + sensor_] - T(reading_)) * inverse_sigma_;
    return true;
  }

  Linearization<1, 1> Linearize(const StateVector& x) const {
    Linearization<1, 1> l;
    l.first = StateIndex::kTheta + sensor_;
    l.residual(0) = (x(l.first) - reading_) * inverse_sigma_;
    l.jacobian(0, 0) = inverse_sigma_;
    return l;
  }
  double huber_width() const { return huber_width_; }
  int outlier_flag() const { return sensor_; }

 private:
  int sensor_;
  double reading_;
  double inverse_sigma_;
  double huber_width_;
};

// Under the constant-velocity model an angle's acceleration state is not
// part of the motion: it is held at zero, on every sample,
//
//   r_j = theta_ddot_j / sigma_hold   for each angle j so held,
//
// with a small sigma_hold. The row involves no other state, so on its own
// it changes no other estimate or covariance (the marginalization prior
// forgets an angle's acceleration when its model changes: Chain).
inline constexpr double kHeldAccelerationStd = 1e-2;  // rad/s^2
class AccelerationHoldResidual : public UnaryResidual<AccelerationHoldResidual, 1> {
 public:
  explicit AccelerationHoldResidual(int angle) : angle_(angle) {}

  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    residual[0] = x[StateIndex::kThetaDdot + angle_] * kInverseHoldStd;
    return true;
  }

  Linearization<1, 1> Linearize(const StateVector& x) const {
    Linearization<1, 1> l;
    l.first = StateIndex::kThetaDdot + angle_;
    l.residual(0) = x(l.first) * kInverseHoldStd;
    l.jacobian(0, 0) = kInverseHoldStd;
    return l;
  }

 private:
  static constexpr double kInverseHoldStd = 1.0 / kHeldAccelerationStd;
  int angle_;
};

// Eqs. 11 and 17, the position and velocity closure of the two arms'
// contacts, with model-error stds (m, m/s):
//
//   r[0..2) = [ s1 l1 + s2 l2 + x_rl - r_a (c1 - c2) ] / sigma_p        (eq. 11)
//             [-c1 l1 - c2 l2 + y_rl - r_a (s1 - s2) ]
//   r[2..4) = ( A(theta) l_dot + B(theta, l) theta_dot + r_rl_dot ) / sigma_v   (eq. 17)
//
// One residual of four rows: the solver adds their products in one sum.
// The Jacobian is written out (autodiff over 12-entry jets was a seventh of
// an online update). It spans theta, theta_dot, l and l_dot only, the
// state's first 8 entries. Arm i's terms, with rho = +r_a for arm 1 and
// -r_a for arm 2:
//
//   eq. 11:  [ s l - rho c ]      d/d theta = a = [ l c + rho s ],   d/d l = [ s ]
//            [-c l - rho s ]                      [ l s - rho c ]            [-c ]
//   eq. 17:  [ s ] l_dot + a theta_dot,  d/d theta_dot = a,  d/d l_dot = [ s, -c ]^T,
//            [-c ]
//            d/d l = [ c, s ]^T theta_dot,  d/d theta = [ c, s ]^T l_dot + [ -a_y, a_x ]^T theta_dot
class ClosureResidual : public UnaryResidual<ClosureResidual, 4> {
 public:
  // The state entries eqs. 11 and 17 depend on: [0, kSpan).
  static constexpr int kSpan = 8;
  static_assert(StateIndex::kTheta == 0 && StateIndex::kThetaDot == 2 && StateIndex::kL == 4 &&
                    StateIndex::kLDot == 6,
                "the closure's Jacobian spans the state's first 8 entries");

  ClosureResidual(double arm_radius, const Eigen::Vector2d& arm_offset,
                  const Eigen::Vector2d& arm_offset_dot, double position_std, double velocity_std)
      : arm_radius_(arm_radius),
        arm_offset_(arm_offset),
        arm_offset_dot_(arm_offset_dot),
        inverse_position_std_(1.0 / position_std),
        inverse_velocity_std_(1.0 / velocity_std) {}

  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    const T& theta1 = x[StateIndex::kTheta];
    const T& theta2 = x[StateIndex::kTheta + 1];
    const T& l1 = x[StateIndex::kL];
    const T& l2 = x[StateIndex::kL + 1];
    Eigen::Map<Vector2<T>> position(residual), velocity(residual + 2);
    position = PositionConstraint(theta1, theta2, l1, l2, arm_radius_,
                                  Vector2<T>(arm_offset_.cast<T>())) *
               T(inverse_position_std_);
    velocity = VelocityConstraint(theta1, theta2, l1, l2, x[StateIndex::kThetaDot],
                                  x[StateIndex::kThetaDot + 1], x[StateIndex::kLDot],
                                  x[StateIndex::kLDot + 1], arm_radius_,
                                  Vector2<T>(arm_offset_dot_.cast<T>())) *
               T(inverse_velocity_std_);
    return true;
  }

  Linearization<4, kSpan> Linearize(const StateVector& x) const {
    Linearization<4, kSpan> out;
    out.first = 0;
    out.jacobian.setZero();
    double p[2] = {arm_offset_(0), arm_offset_(1)};
    double v[2] = {arm_offset_dot_(0), arm_offset_dot_(1)};
    for (int i = 0; i < 2; ++i) {
      // Arm i's term of eqs. 11 and 17; r_a enters with + for arm 1, - for 2.
      const double r_a = i == 0 ? arm_radius_ : -arm_radius_;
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
      out.jacobian(0, e_theta) = a_x * inverse_position_std_;
      out.jacobian(1, e_theta) = a_y * inverse_position_std_;
      out.jacobian(0, e_l) = s * inverse_position_std_;
      out.jacobian(1, e_l) = -c * inverse_position_std_;
      // d a_x / d theta = -l s + r_a c = -a_y, d a_y / d theta = l c + r_a s = a_x.
      out.jacobian(2, e_theta) = (c * l_dot - a_y * theta_dot) * inverse_velocity_std_;
      out.jacobian(3, e_theta) = (s * l_dot + a_x * theta_dot) * inverse_velocity_std_;
      out.jacobian(2, e_l) = c * theta_dot * inverse_velocity_std_;
      out.jacobian(3, e_l) = s * theta_dot * inverse_velocity_std_;
      out.jacobian(2, e_theta_dot) = a_x * inverse_velocity_std_;
      out.jacobian(3, e_theta_dot) = a_y * inverse_velocity_std_;
      out.jacobian(2, e_l_dot) = s * inverse_velocity_std_;
      out.jacobian(3, e_l_dot) = -c * inverse_velocity_std_;
    }
    out.residual << p[0] * inverse_position_std_, p[1] * inverse_position_std_,
        v[0] * inverse_velocity_std_, v[1] * inverse_velocity_std_;
    return out;
  }

 private:
  double arm_radius_;
  Eigen::Vector2d arm_offset_;
  Eigen::Vector2d arm_offset_dot_;
  double inverse_position_std_;
  double inverse_velocity_std_;
};

// The prior on the log's first sample: the slip starts at zero, and the
// rolling rates, the angles and the link lengths are weakly bounded (a
// sensor that has not read yet, a rate before a second reading, l at a
// singular configuration are otherwise unobserved):
//
//   r = [ d / sigma_d ; theta_dot / sigma_rate ; (theta - theta_guess) / sigma_angle ;
//         (l - a / 2) / (a / 2) ; l_dot / (sigma_rate a) ; theta_ddot / sigma_acc ]
//
// On one sample of a log: its Jacobian is its functor's autodiff.
class InitialPriorResidual : public UnaryResidual<InitialPriorResidual, 12> {
 public:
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

  Linearization<kRows, kStateSize, Eigen::RowMajor> Linearize(const StateVector& x) const {
    Linearization<kRows, kStateSize, Eigen::RowMajor> l;
    const ceres::AutoDiffCostFunction<InitialPriorResidual, kRows, kStateSize> f(
        new InitialPriorResidual(*this));
    const double* parameters[] = {x.data()};
    double* jacobians[] = {l.jacobian.data()};
    f.Evaluate(parameters, l.residual.data(), jacobians);
    return l;
  }

 private:
  double inverse_slip_sigma_;
  double inverse_rate_sigma_;
  Eigen::Vector2d angle_guess_;
  double inverse_angle_sigma_;
  Eigen::Vector2d half_link_;
  double inverse_acceleration_sigma_;
};

// ---------------------------------------------------------------------------
// The pair residuals, and the motion prior's noise model.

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
class MotionPriorResidual : public LinearPairResidual<MotionPriorResidual, 10> {
 public:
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

 private:
  std::array<MotionModel, 2> model_;
  Eigen::Matrix2d velocity_transition_;
  Eigen::Matrix3d acceleration_transition_;
  std::array<Eigen::Matrix3d, 2> angle_sqrt_information_;  // 2x2 top-left for CV
  Eigen::Matrix2d link_sqrt_information_;
};

// Eq. 12 between consecutive samples ties the cumulative slip states:
//
//   r = ( d_b - d_a - (l_b - l_a) - [+r_a; -r_a] .* (theta_b - theta_a) ) / sigma
//
// sigma (m) is a small model-error std; over n samples it adds sqrt(n) sigma
// to the slip's uncertainty.
class SlipIncrementResidual : public LinearPairResidual<SlipIncrementResidual, 2> {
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

 private:
  double arm_radius_;
  double inverse_sigma_;
};

// ---------------------------------------------------------------------------
// The residuals a sample has, and those of a pair: the one list of each.
// Adding a residual to a sample is defining it above and visiting it here.

// What the residuals are built from beside the sample's own fields.
struct ResidualContext {
  const Model& model;
  const EstimatorOptions& options;
  const MotionPrior& motion;
};

// Calls visit(residual) for each unary residual of sample s, in the order
// their terms are summed into the normal equations:
//   readings (Huber) + held accelerations + eqs. 11 and 17 + the log's
//   initial prior (its first sample).
// Sample: ChainSample (chain_problem.h), from whose fields they are built
// (its motion_model holds its accelerations).
template <typename Sample, typename Visit>
void VisitUnaryResiduals(const ResidualContext& c, const Sample& s, Visit&& visit) {
  for (int j = 0; j < 2; ++j) {
    if (std::isnan(s.reading[j])) continue;
    visit(AngleMeasurementResidual(j, s.reading[j], c.motion.reading_std(j),
                                   c.options.residuals.huber_width));
  }
  for (int j = 0; j < 2; ++j) {
    if (s.motion_model[j] == MotionModel::kConstantVelocity) visit(AccelerationHoldResidual(j));
  }
  visit(ClosureResidual(c.model.arm_radius, s.arm_offset, s.arm_offset_dot,
                        c.options.residuals.position_constraint_std,
                        c.options.residuals.velocity_constraint_std));
  if (s.first_of_log) {
    visit(InitialPriorResidual(c.options.residuals.slip_increment_std,
                               c.options.prior.initial_rate_std, s.angle_guess,
                               c.options.prior.initial_angle_std, c.model.link_lengths,
                               c.options.prior.initial_acceleration_std));
  }
}

// Calls visit(residual) for each residual of a pair of samples dt apart, in
// the order of their rows in the pair blocks: the motion prior, eq. 12.
template <typename Visit>
void VisitPairResiduals(const ResidualContext& c, double dt, Visit&& visit) {
  visit(MotionPriorResidual(dt, c.motion.model, c.motion.psd, c.options.prior.link_motion_psd,
                            c.motion.reading_std));
  visit(SlipIncrementResidual(c.model.arm_radius, c.options.residuals.slip_increment_std));
}
// Their rows together.
inline constexpr int kPairRows = MotionPriorResidual::kRows + SlipIncrementResidual::kRows;

}  // namespace cradle

#endif  // CRADLE_SRC_RESIDUALS_H_
