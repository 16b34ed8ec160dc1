// Internal: the terms of the M-contact problem, each defined once, and what
// both of its solvers (the batch smoother, chain_batch_estimator.h; the
// window smoother, chain_window_smoother.h) do with them: the Gauss-Newton
// information of a block, its marginal covariances, a state file row from a
// sample's state.
#ifndef CRADLE_SRC_ESTIMATORS_CHAIN_TERMS_H_
#define CRADLE_SRC_ESTIMATORS_CHAIN_TERMS_H_

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "Eigen/Cholesky"
#include "Eigen/Core"
#include "ceres/ceres.h"
#include "ceres/jet.h"
#include "cradle/chain_state_file.h"
#include "cradle/estimator_options.h"
#include "cradle/model.h"
#include "cradle/state.h"
#include "cradle/tactile_log.h"
#include "estimators/chain_batch_estimator.h"
#include "model/chain_geometry.h"
#include "model/chain_statics.h"
#include "solver/residuals.h"

namespace cradle {
namespace internal {

// Jets over a sample's configuration (theta_1..M, l_1..M), for the joints
// and hanging links: M is at most 4.
constexpr int kMaxConfiguration = 2 * ObjectTopology::kMaxContacts;
using ConfigurationJet = ceres::Jet<double, kMaxConfiguration>;

template <int M>
constexpr int Entry(StateQuantity q, int k) {
  return StateEntryFor(q, k, M);
}

// The terms of one sample's state (6 M entries) and of a pair of them.

// r = (theta_k - z_k) / sigma_k: skin k's reading (Huber, in the problem).
template <int M>
struct ReadingTerm {
  int k;
  double reading, inverse_std;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = (x[Entry<M>(StateQuantity::kTheta, k)] - T(reading)) * T(inverse_std);
    return true;
  }
};

// r = theta_ddot_k / sigma_hold: a constant-velocity angle's acceleration
// held at zero (AccelerationHoldResidual).
template <int M>
struct HeldAccelerationTerm {
  int k;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = x[Entry<M>(StateQuantity::kThetaDdot, k)] * T(1.0 / kHeldAccelerationStd);
    return true;
  }
};

// The closure between contacts k and k + 1 and its rate (chain_geometry.h:
// (5), or C_0..C_2 on one link; eqs. 11 and 17 for the paper's object),
//
//   r[0..3) = C(theta, l) / sigma_p,   r[3..6) = C'(theta, theta_dot, l, l_dot) / sigma_v,
//
// adjacent links' two rows each padded with a zero row. C_0 (unitless, the
// link's direction read twice) takes sigma_p as if over a metre.
template <int M>
struct ClosureTerm {
  static constexpr int kRows = 2 * kMaxClosureRows;
  const ChainGeometry* geometry;
  int k;
  double inverse_position_std, inverse_velocity_std;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    T theta[M], l[M];
    for (int c = 0; c < M; ++c) {
      theta[c] = x[Entry<M>(StateQuantity::kTheta, c)];
      l[c] = x[Entry<M>(StateQuantity::kL, c)];
    }
    for (int row = 0; row < kRows; ++row) r[row] = T(0.0);
    const int rows = ClosureResidual<T>(*geometry, k, theta, l, nullptr, r);
    ContactMotion<T> here, next;
    here.theta = theta[k];
    here.l = l[k];
    here.theta_dot = x[Entry<M>(StateQuantity::kThetaDot, k)];
    here.l_dot = x[Entry<M>(StateQuantity::kLDot, k)];
    next.theta = theta[k + 1];
    next.l = l[k + 1];
    next.theta_dot = x[Entry<M>(StateQuantity::kThetaDot, k + 1)];
    next.l_dot = x[Entry<M>(StateQuantity::kLDot, k + 1)];
    ClosureRateResidual<T>(*geometry, k, here, next, r + kMaxClosureRows);
    for (int row = 0; row < rows; ++row) {
      r[row] *= T(inverse_position_std);
      r[kMaxClosureRows + row] *= T(inverse_velocity_std);
    }
    return true;
  }
};

// The log's first sample, per contact (InitialPriorResidual):
//   [ d / sigma_d ; theta_dot / sigma_rate ; (theta - guess) / sigma_angle ;
//     (l - a / 2) / (a / 2) ; l_dot / (sigma_rate a) ; theta_ddot / sigma_acc ]
template <int M>
struct FirstSampleTerm {
  static constexpr int kRows = 6 * M;
  double inverse_slip_std, inverse_rate_std, inverse_angle_std, inverse_acceleration_std;
  double angle_guess[M], half_link[M];
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int c = 0; c < M; ++c) {
      r[c] = x[Entry<M>(StateQuantity::kSlip, c)] * T(inverse_slip_std);
      r[M + c] = x[Entry<M>(StateQuantity::kThetaDot, c)] * T(inverse_rate_std);
      r[2 * M + c] = (x[Entry<M>(StateQuantity::kTheta, c)] - T(angle_guess[c])) *
                     T(inverse_angle_std);
      r[3 * M + c] = (x[Entry<M>(StateQuantity::kL, c)] - T(half_link[c])) / T(half_link[c]);
      r[4 * M + c] =
          x[Entry<M>(StateQuantity::kLDot, c)] * T(inverse_rate_std) / T(2.0 * half_link[c]);
      r[5 * M + c] = x[Entry<M>(StateQuantity::kThetaDdot, c)] * T(inverse_acceleration_std);
    }
    return true;
  }
};

// The motion prior between samples a and b, dt apart, as
// MotionPriorResidual: per angle three rows (W3 on constant acceleration,
// W2 and a zero row on constant velocity), per length two (W2, q_l).
template <int M>
struct MotionTerm {
  static constexpr int kRows = 5 * M;
  bool acceleration[M];
  Eigen::Matrix3d angle_sqrt_information[M];  // 2x2 top-left for CV
  Eigen::Matrix2d link_sqrt_information, velocity_transition;
  Eigen::Matrix3d acceleration_transition;
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    for (int c = 0; c < M; ++c) {
      const int th = Entry<M>(StateQuantity::kTheta, c), rate = Entry<M>(StateQuantity::kThetaDot, c),
                acc = Entry<M>(StateQuantity::kThetaDdot, c);
      Eigen::Map<Vector3<T>> out(r + 3 * c);
      if (acceleration[c]) {
        const Vector3<T> y_a(a[th], a[rate], a[acc]), y_b(b[th], b[rate], b[acc]);
        out = angle_sqrt_information[c].template cast<T>() *
              (y_b - acceleration_transition.template cast<T>() * y_a);
      } else {
        const Vector2<T> y_a(a[th], a[rate]), y_b(b[th], b[rate]);
        out.template head<2>() = angle_sqrt_information[c].template topLeftCorner<2, 2>().template cast<T>() *
                                 (y_b - velocity_transition.template cast<T>() * y_a);
        out(2) = T(0.0);
      }
    }
    for (int c = 0; c < M; ++c) {
      const int l = Entry<M>(StateQuantity::kL, c), rate = Entry<M>(StateQuantity::kLDot, c);
      const Vector2<T> y_a(a[l], a[rate]), y_b(b[l], b[rate]);
      Eigen::Map<Vector2<T>> out(r + 3 * M + 2 * c);
      out = link_sqrt_information.template cast<T>() * (y_b - velocity_transition.template cast<T>() * y_a);
    }
    return true;
  }
};

// Eq. 12 per contact: r = (d_b - d_a - (Delta l + side r Delta theta)) / sigma.
template <int M>
struct SlipTerm {
  const ChainGeometry* geometry;
  double inverse_std;
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    for (int c = 0; c < M; ++c) {
      const int th = Entry<M>(StateQuantity::kTheta, c), l = Entry<M>(StateQuantity::kL, c),
                d = Entry<M>(StateQuantity::kSlip, c);
      r[c] = (b[d] - a[d] - ContactSlip(geometry->contacts[c], b[l] - a[l], b[th] - a[th])) *
             T(inverse_std);
    }
    return true;
  }
};

// The marginal covariances of a block-tridiagonal information matrix
// (diagonal blocks d[k], b[k] = H(k, k + 1)), by the forward elimination
// S_k = D_k - B_(k-1)^T S_(k-1)^-1 B_(k-1) and the backward recursion
// Sigma_k = S_k^-1 + G_k Sigma_(k+1) G_k^T, G_k = S_k^-1 B_k. False where
// a block is not positive definite.
inline bool MarginalCovariances(const std::vector<Eigen::MatrixXd>& d,
                                const std::vector<Eigen::MatrixXd>& b,
                                std::vector<Eigen::MatrixXd>* covariance) {
  const std::size_t n = d.size();
  std::vector<Eigen::MatrixXd> s_inverse(n), gain(n);
  Eigen::MatrixXd s = d[0];
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) s = d[k] - b[k - 1].transpose() * gain[k - 1];
    const Eigen::LLT<Eigen::MatrixXd> llt(s);
    if (llt.info() != Eigen::Success) return false;
    s_inverse[k] = llt.solve(Eigen::MatrixXd::Identity(s.rows(), s.cols()));
    if (k + 1 < n) gain[k] = llt.solve(b[k]);
  }
  covariance->assign(n, Eigen::MatrixXd());
  (*covariance)[n - 1] = s_inverse[n - 1];
  for (std::size_t k = n - 1; k-- > 0;) {
    (*covariance)[k] = s_inverse[k] + gain[k] * (*covariance)[k + 1] * gain[k].transpose();
  }
  return true;
}

// The motion prior's term between two samples dt apart, each angle at its
// model, q and reading std (the floor on its position noise), each length
// at options.prior.link_motion_psd.
template <int M>
MotionTerm<M>* NewMotionTerm(double dt, const ChainMotionPrior& prior,
                             const EstimatorOptions& options) {
  auto* motion = new MotionTerm<M>();
  motion->velocity_transition = ConstantVelocityTransition(dt);
  motion->acceleration_transition = ConstantAccelerationTransition(dt);
  motion->link_sqrt_information =
      WhiteNoiseAccelerationSqrtInformation(dt, options.prior.link_motion_psd);
  for (int c = 0; c < M; ++c) {
    const double floor = kMotionNoiseFloor * prior.reading_std[c];
    motion->acceleration[c] = prior.model[c] == MotionModel::kConstantAcceleration;
    motion->angle_sqrt_information[c].setZero();
    if (motion->acceleration[c]) {
      motion->angle_sqrt_information[c] = WhiteNoiseJerkSqrtInformation(dt, prior.psd[c], floor);
    } else {
      motion->angle_sqrt_information[c].template topLeftCorner<2, 2>() =
          WhiteNoiseAccelerationSqrtInformation(dt, prior.psd[c], floor);
    }
  }
  return motion;
}

// The first sample's prior, each angle about `angle_guess` (M values).
template <int M>
FirstSampleTerm<M>* NewFirstSampleTerm(const ChainGeometry& geometry,
                                       const EstimatorOptions& options,
                                       const double* angle_guess) {
  auto* first = new FirstSampleTerm<M>();
  first->inverse_slip_std = 1.0 / options.residuals.slip_increment_std;
  first->inverse_rate_std = 1.0 / options.prior.initial_rate_std;
  first->inverse_angle_std = 1.0 / options.prior.initial_angle_std;
  first->inverse_acceleration_std = 1.0 / options.prior.initial_acceleration_std;
  for (int c = 0; c < M; ++c) {
    first->angle_guess[c] = angle_guess[c];
    first->half_link[c] = 0.5 * geometry.link_lengths_m[geometry.contacts[c].link];
  }
  return first;
}

// Whether contact c's length is at an end of its link (a bound of the solve).
template <int M>
bool LengthAtBound(const ChainGeometry& geometry, const double* x, int c) {
  const double a = geometry.link_lengths_m[geometry.contacts[c].link];
  const double l = x[Entry<M>(StateQuantity::kL, c)];
  return l <= 0.0 || l >= a;
}

// A residual block and the sample it belongs to (of a pair: the first).
struct SampleBlock {
  std::size_t sample;
  ceres::ResidualBlockId id;
};

// Adds one residual block's Gauss-Newton information J^T J (a Huber
// reading's Jacobian corrected by its loss, rho') and gradient J^T r to its
// samples' blocks: a unary block's to (d_a, g_a); a pair's also to d_b,
// b_ab = J_a^T J_b and g_b. g_a, g_b may be null. False where Ceres cannot
// evaluate it.
template <int kSize>
bool AddBlockInformation(const ceres::Problem& problem, ceres::ResidualBlockId id,
                         Eigen::MatrixXd* d_a, Eigen::VectorXd* g_a, Eigen::MatrixXd* d_b = nullptr,
                         Eigen::MatrixXd* b_ab = nullptr, Eigen::VectorXd* g_b = nullptr) {
  const int rows = problem.GetCostFunctionForResidualBlock(id)->num_residuals();
  Eigen::VectorXd residual(rows);
  Eigen::Matrix<double, Eigen::Dynamic, kSize, Eigen::RowMajor> j_a(rows, kSize), j_b;
  double cost = 0.0;
  if (d_b == nullptr) {
    double* jacobians[] = {j_a.data()};
    if (!problem.EvaluateResidualBlock(id, true, &cost, residual.data(), jacobians)) return false;
  } else {
    j_b.resize(rows, kSize);
    double* jacobians[] = {j_a.data(), j_b.data()};
    if (!problem.EvaluateResidualBlock(id, true, &cost, residual.data(), jacobians)) return false;
    *d_b += j_b.transpose() * j_b;
    *b_ab += j_a.transpose() * j_b;
    if (g_b != nullptr) *g_b += j_b.transpose() * residual;
  }
  *d_a += j_a.transpose() * j_a;
  if (g_a != nullptr) *g_a += j_a.transpose() * residual;
  return true;
}

// A length at its link's end has no variance (a bound of the solve): its
// row and column of the information replaced by a unit diagonal, of the
// coupling blocks b_before = H(k-1, k) and b_after = H(k, k+1) (may be
// null) removed.
template <int M>
void RemoveBoundEntries(const ChainGeometry& geometry, const double* x, Eigen::MatrixXd* d,
                        Eigen::MatrixXd* b_before, Eigen::MatrixXd* b_after) {
  for (int c = 0; c < M; ++c) {
    if (!LengthAtBound<M>(geometry, x, c)) continue;
    const int e = Entry<M>(StateQuantity::kL, c);
    d->row(e).setZero();
    d->col(e).setZero();
    (*d)(e, e) = 1.0;
    if (b_before != nullptr) b_before->col(e).setZero();
    if (b_after != nullptr) b_after->row(e).setZero();
  }
}

// The marginal covariances of samples whose states are x[0..n) from their
// block-tridiagonal information (d, b: taken by value, their bound
// entries removed here): a length at its link's end has zero variance.
// False where the information is not positive definite.
template <int M>
bool BoundedMarginalCovariances(const ChainGeometry& geometry, const std::vector<const double*>& x,
                                std::vector<Eigen::MatrixXd> d, std::vector<Eigen::MatrixXd> b,
                                std::vector<Eigen::MatrixXd>* covariance) {
  const std::size_t n = x.size();
  for (std::size_t i = 0; i < n; ++i) {
    RemoveBoundEntries<M>(geometry, x[i], &d[i], i > 0 ? &b[i - 1] : nullptr,
                          i + 1 < n ? &b[i] : nullptr);
  }
  if (!MarginalCovariances(d, b, covariance)) return false;
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < M; ++c) {
      if (!LengthAtBound<M>(geometry, x[i], c)) continue;
      const int e = Entry<M>(StateQuantity::kL, c);
      (*covariance)[i].row(e).setZero();
      (*covariance)[i].col(e).setZero();
    }
  }
  return true;
}

// The state file's rows from each sample's state (6 M entries) and its
// marginal covariance: each contact's columns, the joints and hanging
// links from its theta and l (each statics solve started from the row
// before's), every std from the covariance, and the flags.
template <int M>
class ChainRowWriter {
 public:
  static constexpr int kSize = StateSizeFor(M);
  using Gradient = Eigen::Matrix<double, kSize, 1>;

  ChainRowWriter(const Model& model, const ChainGeometry& geometry, const StateLayout& layout,
                 double huber_width)
      : model_(model), geometry_(geometry), layout_(layout), huber_width_(huber_width) {}

  // The row of sample `s` at state x (kSize entries) with covariance p,
  // each skin's reading std `reading_std` (its outlier test); false with
  // why where the hanging links' statics fail on the first row (on a later
  // row the joints and hanging links are held from the row before,
  // flagged kSingular).
  bool Write(const double* x, const Eigen::MatrixXd& p, const TactileSample& s,
             const std::vector<double>& reading_std, bool psd_at_limit, ChainStateRow* out,
             std::string* error) {
    out->t = s.t;
    out->value.assign(static_cast<std::size_t>(layout_.columns()), 0.0);
    out->std.assign(out->value.size(), 0.0);
    out->flags = 0u;
    // Each column as a linear function of the state (its gradient g): std^2 = g^T P g.
    const auto put = [&](int column, double value, const Gradient& g) {
      out->value[column] = value;
      out->std[column] = std::sqrt(std::max(0.0, g.dot(p * g)));
    };
    const auto unit = [](int e) {
      Gradient g = Gradient::Zero();
      g(e) = 1.0;
      return g;
    };
    std::vector<double> theta(M), l(M);
    for (int c = 0; c < M; ++c) {
      const ChainContact& contact = geometry_.contacts[c];
      const int e_theta = Entry<M>(StateQuantity::kTheta, c);
      const int e_theta_dot = Entry<M>(StateQuantity::kThetaDot, c);
      const int e_l = Entry<M>(StateQuantity::kL, c), e_l_dot = Entry<M>(StateQuantity::kLDot, c);
      theta[c] = x[e_theta];
      l[c] = x[e_l];
      put(layout_.theta_column(c), x[e_theta], unit(e_theta));
      put(layout_.theta_dot_column(c), x[e_theta_dot], unit(e_theta_dot));
      put(layout_.l_column(c), x[e_l], unit(e_l));
      put(layout_.l_dot_column(c), x[e_l_dot], unit(e_l_dot));
      const int e_d = Entry<M>(StateQuantity::kSlip, c);
      put(layout_.d_column(c), x[e_d], unit(e_d));
      // Eq. 18 per contact: d_dot = l_dot + side r theta_dot.
      const Gradient g_d_dot = unit(e_l_dot) + contact.side * contact.radius_m * unit(e_theta_dot);
      put(layout_.d_dot_column(c), ContactSlip(contact, x[e_l_dot], x[e_theta_dot]), g_d_dot);
      if (!s.has_theta(c)) {
        out->flags |= StateLayout::MissingFlag(c);
      } else if (huber_width_ > 0.0 &&
                 std::abs(x[e_theta] - s.theta(c)) > huber_width_ * reading_std[c]) {
        out->flags |= StateLayout::OutlierFlag(c);
      }
      if (LengthAtBound<M>(geometry_, x, c)) out->flags |= StateFlag::kLinkEnd;
    }
    if (psd_at_limit) out->flags |= StateFlag::kMotionPsdAtLimit;
    out->theta_covariance.resize(static_cast<std::size_t>(M * M));
    for (int i = 0; i < M; ++i) {
      for (int j = 0; j < M; ++j) {
        // Symmetric to the last bit (P is, up to rounding).
        const int a = Entry<M>(StateQuantity::kTheta, i), b = Entry<M>(StateQuantity::kTheta, j);
        out->theta_covariance[i * M + j] = 0.5 * (p(a, b) + p(b, a));
      }
    }
    std::string problem;
    // Singular as direct mode has it: the closures do not give the
    // lengths at these angles.
    std::vector<double> lengths(M);
    if (!SolveContactLengths(geometry_, theta.data(), model_.min_abs_sin, lengths.data(),
                             &problem)) {
      out->flags |= StateFlag::kSingular;
    }
    Eigen::MatrixXd by_theta, by_l;
    std::vector<double> hanging_angles = hanging_start_;
    if (!HangingAngles(model_, geometry_, layout_, theta, l, &hanging_angles, &problem) ||
        !HangingAngleDerivatives(model_, geometry_, layout_, theta, l, hanging_angles, &by_theta,
                                 &by_l, &problem)) {
      // The joints and hanging links held from the row before, as direct
      // mode holds a singular row.
      if (!has_previous_) {
        *error = problem;
        return false;
      }
      out->flags |= StateFlag::kSingular;
      for (int column = layout_.joint_x_column(0); column < layout_.columns(); ++column) {
        out->value[column] = previous_value_[column];
        out->std[column] = previous_std_[column];
      }
      Keep(*out);
      return true;
    }
    hanging_start_ = std::move(hanging_angles);
    // Jets over (theta_1..M, l_1..M).
    ConfigurationJet theta_jet[M], l_jet[M];
    for (int c = 0; c < M; ++c) {
      theta_jet[c] = ConfigurationJet(theta[c], c);
      l_jet[c] = ConfigurationJet(l[c], M + c);
    }
    std::vector<ConfigurationJet> hanging(hanging_start_.size());
    for (std::size_t h = 0; h < hanging.size(); ++h) {
      hanging[h] = ConfigurationJet(hanging_start_[h]);
      for (int c = 0; c < M; ++c) {
        const Eigen::Index row = static_cast<Eigen::Index>(h);
        hanging[h].v(c) = by_theta(row, c);
        hanging[h].v(M + c) = by_l(row, c);
      }
    }
    const std::vector<Vector2<ConfigurationJet>> joints =
        JointsFromState<ConfigurationJet>(geometry_, theta_jet, l_jet, hanging.data());
    const auto put_jet = [&](int column, const ConfigurationJet& value) {
      Gradient g = Gradient::Zero();
      for (int c = 0; c < M; ++c) {
        g(Entry<M>(StateQuantity::kTheta, c)) = value.v(c);
        g(Entry<M>(StateQuantity::kL, c)) = value.v(M + c);
      }
      put(column, value.a, g);
    };
    for (int j = 0; j + 1 < layout_.links(); ++j) {
      put_jet(layout_.joint_x_column(j), joints[j](0));
      put_jet(layout_.joint_y_column(j), joints[j](1));
    }
    for (std::size_t h = 0; h < hanging.size(); ++h) {
      put_jet(layout_.hanging_angle_column(static_cast<int>(h)), hanging[h]);
    }
    Keep(*out);
    return true;
  }

 private:
  void Keep(const ChainStateRow& row) {
    previous_value_ = row.value;
    previous_std_ = row.std;
    has_previous_ = true;
  }

  const Model& model_;
  const ChainGeometry& geometry_;
  const StateLayout& layout_;
  double huber_width_;
  std::vector<double> hanging_start_;  // the previous row's hanging angles
  std::vector<double> previous_value_, previous_std_;
  bool has_previous_ = false;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_ESTIMATORS_CHAIN_TERMS_H_
