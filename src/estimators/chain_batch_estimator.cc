#include "estimators/chain_batch_estimator.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "Eigen/Cholesky"
#include "Eigen/Core"
#include "ceres/ceres.h"
#include "ceres/jet.h"
#include "cradle/direct_estimator.h"
#include "cradle/state.h"
#include "estimators/offline_prior.h"
#include "model/chain_geometry.h"
#include "model/chain_statics.h"
#include "solver/residuals.h"

namespace cradle {
namespace internal {

ChainMotionPrior ChooseChainMotionPrior(const Model& model, const TactileLog& log,
                                        const EstimatorOptions& options) {
  const int m = model.chain.contact_count();
  ChainMotionPrior out;
  out.model.resize(m);
  out.psd.resize(m);
  out.reading_std.resize(m);
  out.psd_at_limit.assign(m, false);
  // ChooseMotionPrior weighs each skin on its own readings (a bank of
  // filters per sensor): the paper's object's two skins at a time, each
  // pair's skins with their own std as the contacted pair's are
  // (ContactedPairModel). A third skin alone goes with a second that has no
  // reading (the starting prior, left out).
  for (int first = 0; first < m; first += 2) {
    const bool has_second = first + 1 < m;
    const ModelContact& a = model.chain.contacts[first];
    const ModelContact& b = model.chain.contacts[has_second ? first + 1 : first];
    Model pair = model;
    pair.chain = ModelChain();
    pair.arm_theta_std = Eigen::Vector2d(a.theta_std, b.theta_std);
    TactileLog two;
    two.samples.reserve(log.samples.size());
    for (const TactileSample& s : log.samples) {
      TactileSample row;
      row.t = s.t;
      row.theta1 = s.theta(first);
      row.theta2 = has_second ? s.theta(first + 1) : std::nan("");
      two.samples.push_back(row);
    }
    std::array<bool, 2> at_limit{};
    MotionPrior prior = ChooseMotionPrior(pair, two, options, &at_limit);
    if (!has_second) prior.reading_std(1) = pair.skin_theta_std(1);  // no warning
    for (int j = 0; j < 2 && first + j < m; ++j) {
      out.model[first + j] = prior.model[j];
      out.psd[first + j] = prior.psd(j);
      out.reading_std[first + j] = prior.reading_std(j);
      out.psd_at_limit[first + j] = at_limit[j];
    }
    for (std::string& warning : ThetaStdWarnings(pair, options, prior, first)) {
      out.theta_std_warnings.push_back(std::move(warning));
    }
  }
  return out;
}

namespace {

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
bool MarginalCovariances(const std::vector<Eigen::MatrixXd>& d,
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

template <int M>
class ChainSmoother {
 public:
  static constexpr int kSize = StateSizeFor(M);

  ChainSmoother(const Model& model, const TactileLog& log, const EstimatorOptions& options,
                const ChainMotionPrior& prior)
      : model_(model),
        log_(log),
        options_(options),
        prior_(prior),
        geometry_(ChainGeometryOfModel(model)) {}

  bool Run(const ChainStateTrajectory& start, ChainStateTrajectory* estimate,
           LogEstimationReport* report, std::string* error) {
    const std::size_t n = log_.samples.size();
    const StateLayout& layout = start.layout;
    states_.assign(n, Eigen::Matrix<double, kSize, 1>::Zero());
    for (std::size_t i = 0; i < n; ++i) {
      for (int c = 0; c < M; ++c) {
        states_[i](Entry<M>(StateQuantity::kTheta, c)) = start.value[i][layout.theta_column(c)];
        states_[i](Entry<M>(StateQuantity::kL, c)) = start.value[i][layout.l_column(c)];
        states_[i](Entry<M>(StateQuantity::kSlip, c)) = start.value[i][layout.d_column(c)];
      }
    }
    ceres::Problem problem;
    BuildProblem(&problem);
    ceres::Solver::Options solver_options;
    solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver_options.num_threads = 1;
    solver_options.max_num_iterations = kMaxChainBatchIterations;
    solver_options.function_tolerance = 1e-12;
    solver_options.gradient_tolerance = 1e-14;
    solver_options.parameter_tolerance = 1e-12;
    solver_options.logging_type = ceres::SILENT;
    solver_options.initial_trust_region_radius = 1e12;
    ceres::Solver::Summary summary;
    const auto begin = std::chrono::steady_clock::now();
    ceres::Solve(solver_options, &problem, &summary);
    if (!summary.IsSolutionUsable()) {
      *error = "the batch solve failed: " + summary.message;
      return false;
    }
    std::vector<Eigen::MatrixXd> covariance;
    if (!Covariances(&problem, &covariance)) {
      *error = "the batch solve's information is singular: no covariance";
      return false;
    }
    report->solve_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    report->solves = 1;
    report->iterations = report->max_iterations = static_cast<int>(summary.iterations.size()) - 1;
    report->iteration_limit = summary.termination_type == ceres::NO_CONVERGENCE ? 1 : 0;
    return Rows(layout, covariance, estimate, error);
  }

 private:
  using StateVectorM = Eigen::Matrix<double, kSize, 1>;

  void BuildProblem(ceres::Problem* problem) {
    const std::size_t n = log_.samples.size();
    const EstimatorOptions::Residuals& residuals = options_.residuals;
    for (std::size_t i = 0; i < n; ++i) {
      double* x = states_[i].data();
      problem->AddParameterBlock(x, kSize);
      for (int c = 0; c < M; ++c) {
        const double a = geometry_.link_lengths_m[geometry_.contacts[c].link];
        problem->SetParameterLowerBound(x, Entry<M>(StateQuantity::kL, c), 0.0);
        problem->SetParameterUpperBound(x, Entry<M>(StateQuantity::kL, c), a);
      }
      const TactileSample& s = log_.samples[i];
      for (int c = 0; c < M; ++c) {
        if (!s.has_theta(c)) continue;
        ceres::LossFunction* loss =
            residuals.huber_width > 0.0 ? new ceres::HuberLoss(residuals.huber_width) : nullptr;
        reading_blocks_.push_back({i, problem->AddResidualBlock(
                                             new ceres::AutoDiffCostFunction<ReadingTerm<M>, 1, kSize>(
                                                 new ReadingTerm<M>{c, s.theta(c),
                                                                    1.0 / prior_.reading_std[c]}),
                                             loss, x)});
      }
      for (int c = 0; c < M; ++c) {
        if (prior_.model[c] != MotionModel::kConstantVelocity) continue;
        Add(problem, i, new ceres::AutoDiffCostFunction<HeldAccelerationTerm<M>, 1, kSize>(
                            new HeldAccelerationTerm<M>{c}));
      }
      for (int k = 0; k + 1 < M; ++k) {
        Add(problem, i,
            new ceres::AutoDiffCostFunction<ClosureTerm<M>, ClosureTerm<M>::kRows, kSize>(
                new ClosureTerm<M>{&geometry_, k, 1.0 / residuals.position_constraint_std,
                                   1.0 / residuals.velocity_constraint_std}));
      }
      if (i == 0) {
        auto* first = new FirstSampleTerm<M>();
        first->inverse_slip_std = 1.0 / residuals.slip_increment_std;
        first->inverse_rate_std = 1.0 / options_.prior.initial_rate_std;
        first->inverse_angle_std = 1.0 / options_.prior.initial_angle_std;
        first->inverse_acceleration_std = 1.0 / options_.prior.initial_acceleration_std;
        for (int c = 0; c < M; ++c) {
          first->angle_guess[c] = FirstReading(c);
          first->half_link[c] = 0.5 * geometry_.link_lengths_m[geometry_.contacts[c].link];
        }
        Add(problem, i,
            new ceres::AutoDiffCostFunction<FirstSampleTerm<M>, FirstSampleTerm<M>::kRows, kSize>(
                first));
      }
      if (i + 1 < n) {
        const double dt = log_.samples[i + 1].t - s.t;
        double* next = states_[i + 1].data();
        auto* motion = new MotionTerm<M>();
        motion->velocity_transition = ConstantVelocityTransition(dt);
        motion->acceleration_transition = ConstantAccelerationTransition(dt);
        motion->link_sqrt_information =
            WhiteNoiseAccelerationSqrtInformation(dt, options_.prior.link_motion_psd);
        for (int c = 0; c < M; ++c) {
          const double floor = kMotionNoiseFloor * prior_.reading_std[c];
          motion->acceleration[c] = prior_.model[c] == MotionModel::kConstantAcceleration;
          motion->angle_sqrt_information[c].setZero();
          if (motion->acceleration[c]) {
            motion->angle_sqrt_information[c] =
                WhiteNoiseJerkSqrtInformation(dt, prior_.psd[c], floor);
          } else {
            motion->angle_sqrt_information[c].template topLeftCorner<2, 2>() =
                WhiteNoiseAccelerationSqrtInformation(dt, prior_.psd[c], floor);
          }
        }
        pair_blocks_.push_back(
            {i, problem->AddResidualBlock(
                    new ceres::AutoDiffCostFunction<MotionTerm<M>, MotionTerm<M>::kRows, kSize,
                                                    kSize>(motion),
                    nullptr, x, next)});
        pair_blocks_.push_back(
            {i, problem->AddResidualBlock(
                    new ceres::AutoDiffCostFunction<SlipTerm<M>, M, kSize, kSize>(
                        new SlipTerm<M>{&geometry_, 1.0 / residuals.slip_increment_std}),
                    nullptr, x, next)});
      }
    }
  }

  void Add(ceres::Problem* problem, std::size_t i, ceres::CostFunction* cost) {
    unary_blocks_.push_back({i, problem->AddResidualBlock(cost, nullptr, states_[i].data())});
  }

  // Skin c's first reading (the angle guess of the first sample).
  double FirstReading(int c) const {
    for (const TactileSample& s : log_.samples) {
      if (s.has_theta(c)) return s.theta(c);
    }
    return 0.0;
  }

  bool AtBound(std::size_t i, int c) const {
    const double a = geometry_.link_lengths_m[geometry_.contacts[c].link];
    const double l = states_[i](Entry<M>(StateQuantity::kL, c));
    return l <= 0.0 || l >= a;
  }

  // The Gauss-Newton information J^T J at the solution (the readings'
  // Jacobians corrected by their Huber loss: weight rho'), block
  // tridiagonal, an entry at its bound removed; its marginal blocks.
  bool Covariances(ceres::Problem* problem, std::vector<Eigen::MatrixXd>* covariance) const {
    const std::size_t n = states_.size();
    std::vector<Eigen::MatrixXd> d(n, Eigen::MatrixXd::Zero(kSize, kSize));
    std::vector<Eigen::MatrixXd> b(n > 0 ? n - 1 : 0, Eigen::MatrixXd::Zero(kSize, kSize));
    std::vector<double> residual;
    Eigen::Matrix<double, Eigen::Dynamic, kSize, Eigen::RowMajor> j_a, j_b;
    bool evaluated = true;
    const auto unary = [&](std::size_t i, ceres::ResidualBlockId id) {
      const int rows = problem->GetCostFunctionForResidualBlock(id)->num_residuals();
      residual.resize(rows);
      j_a.resize(rows, kSize);
      double* jacobians[] = {j_a.data()};
      double cost = 0.0;
      evaluated = problem->EvaluateResidualBlock(id, true, &cost, residual.data(), jacobians) &&
                  evaluated;
      d[i] += j_a.transpose() * j_a;
    };
    for (const UnaryBlock& block : unary_blocks_) unary(block.sample, block.id);
    for (const UnaryBlock& block : reading_blocks_) unary(block.sample, block.id);
    for (const PairBlock& block : pair_blocks_) {
      const int rows = problem->GetCostFunctionForResidualBlock(block.id)->num_residuals();
      residual.resize(rows);
      j_a.resize(rows, kSize);
      j_b.resize(rows, kSize);
      double* jacobians[] = {j_a.data(), j_b.data()};
      double cost = 0.0;
      evaluated =
          problem->EvaluateResidualBlock(block.id, true, &cost, residual.data(), jacobians) &&
          evaluated;
      d[block.first] += j_a.transpose() * j_a;
      d[block.first + 1] += j_b.transpose() * j_b;
      b[block.first] += j_a.transpose() * j_b;
    }
    for (std::size_t i = 0; i < n; ++i) {
      for (int c = 0; c < M; ++c) {
        if (!AtBound(i, c)) continue;
        const int e = Entry<M>(StateQuantity::kL, c);
        d[i].row(e).setZero();
        d[i].col(e).setZero();
        d[i](e, e) = 1.0;
        if (i > 0) b[i - 1].col(e).setZero();
        if (i + 1 < n) b[i].row(e).setZero();
      }
    }
    if (!evaluated || !MarginalCovariances(d, b, covariance)) return false;
    for (std::size_t i = 0; i < n; ++i) {
      for (int c = 0; c < M; ++c) {
        if (!AtBound(i, c)) continue;
        const int e = Entry<M>(StateQuantity::kL, c);
        (*covariance)[i].row(e).setZero();
        (*covariance)[i].col(e).setZero();
      }
    }
    return true;
  }

  // The state file's rows: each contact's columns from the state, the
  // joints and hanging links from its theta and l (each statics solve
  // started from the row before's), every std from the row's covariance.
  bool Rows(const StateLayout& layout, const std::vector<Eigen::MatrixXd>& covariance,
            ChainStateTrajectory* estimate, std::string* error) const {
    const std::size_t n = states_.size();
    ChainStateTrajectory out;
    out.layout = layout;
    out.has_std = out.has_flags = true;
    out.t.resize(n);
    out.value.assign(n, std::vector<double>(layout.columns(), 0.0));
    out.std.assign(n, std::vector<double>(layout.columns(), 0.0));
    out.flags.assign(n, 0u);
    const double width = options_.residuals.huber_width;
    bool psd_at_limit = false;
    for (bool at_limit : prior_.psd_at_limit) psd_at_limit = psd_at_limit || at_limit;
    std::vector<double> hanging_start, lengths(M);
    std::string problem;
    for (std::size_t i = 0; i < n; ++i) {
      const StateVectorM& x = states_[i];
      const Eigen::MatrixXd& p = covariance[i];
      const TactileSample& s = log_.samples[i];
      out.t[i] = s.t;
      // Each column as a linear function of the state (its gradient g): std^2 = g^T P g.
      const auto put = [&](int column, double value, const Eigen::Matrix<double, kSize, 1>& g) {
        out.value[i][column] = value;
        out.std[i][column] = std::sqrt(std::max(0.0, g.dot(p * g)));
      };
      const auto unit = [](int e) {
        Eigen::Matrix<double, kSize, 1> g = Eigen::Matrix<double, kSize, 1>::Zero();
        g(e) = 1.0;
        return g;
      };
      std::vector<double> theta(M), l(M);
      for (int c = 0; c < M; ++c) {
        const internal::ChainContact& contact = geometry_.contacts[c];
        const int e_theta = Entry<M>(StateQuantity::kTheta, c);
        const int e_theta_dot = Entry<M>(StateQuantity::kThetaDot, c);
        const int e_l = Entry<M>(StateQuantity::kL, c), e_l_dot = Entry<M>(StateQuantity::kLDot, c);
        theta[c] = x(e_theta);
        l[c] = x(e_l);
        put(layout.theta_column(c), x(e_theta), unit(e_theta));
        put(layout.theta_dot_column(c), x(e_theta_dot), unit(e_theta_dot));
        put(layout.l_column(c), x(e_l), unit(e_l));
        put(layout.l_dot_column(c), x(e_l_dot), unit(e_l_dot));
        const int e_d = Entry<M>(StateQuantity::kSlip, c);
        put(layout.d_column(c), x(e_d), unit(e_d));
        // Eq. 18 per contact: d_dot = l_dot + side r theta_dot.
        const Eigen::Matrix<double, kSize, 1> g_d_dot =
            unit(e_l_dot) + contact.side * contact.radius_m * unit(e_theta_dot);
        put(layout.d_dot_column(c), ContactSlip(contact, x(e_l_dot), x(e_theta_dot)), g_d_dot);
        if (!s.has_theta(c)) {
          out.flags[i] |= StateLayout::MissingFlag(c);
        } else if (width > 0.0 &&
                   std::abs(x(e_theta) - s.theta(c)) > width * prior_.reading_std[c]) {
          out.flags[i] |= StateLayout::OutlierFlag(c);
        }
        if (AtBound(i, c)) out.flags[i] |= StateFlag::kLinkEnd;
      }
      if (psd_at_limit) out.flags[i] |= StateFlag::kMotionPsdAtLimit;
      // Singular as direct mode has it: the closures do not give the
      // lengths at these angles.
      if (!SolveContactLengths(geometry_, theta.data(), model_.min_abs_sin, lengths.data(),
                               &problem)) {
        out.flags[i] |= StateFlag::kSingular;
      }
      Eigen::MatrixXd by_theta, by_l;
      std::vector<double> hanging_angles = hanging_start;
      if (!HangingAngles(model_, geometry_, layout, theta, l, &hanging_angles, &problem) ||
          !HangingAngleDerivatives(model_, geometry_, layout, theta, l, hanging_angles, &by_theta,
                                   &by_l, &problem)) {
        // The joints and hanging links held from the row before, as direct
        // mode holds a singular row.
        if (i == 0) {
          *error = "row 1 (t = " + std::to_string(s.t) + " s): " + problem;
          return false;
        }
        out.flags[i] |= StateFlag::kSingular;
        for (int column = layout.joint_x_column(0); column < layout.columns(); ++column) {
          out.value[i][column] = out.value[i - 1][column];
          out.std[i][column] = out.std[i - 1][column];
        }
        continue;
      }
      hanging_start = std::move(hanging_angles);
      // Jets over (theta_1..M, l_1..M).
      ConfigurationJet theta_jet[M], l_jet[M];
      for (int c = 0; c < M; ++c) {
        theta_jet[c] = ConfigurationJet(theta[c], c);
        l_jet[c] = ConfigurationJet(l[c], M + c);
      }
      std::vector<ConfigurationJet> hanging(hanging_start.size());
      for (std::size_t h = 0; h < hanging.size(); ++h) {
        hanging[h] = ConfigurationJet(hanging_start[h]);
        for (int c = 0; c < M; ++c) {
          const Eigen::Index row = static_cast<Eigen::Index>(h);
          hanging[h].v(c) = by_theta(row, c);
          hanging[h].v(M + c) = by_l(row, c);
        }
      }
      const std::vector<Vector2<ConfigurationJet>> joints =
          JointsFromState<ConfigurationJet>(geometry_, theta_jet, l_jet, hanging.data());
      const auto put_jet = [&](int column, const ConfigurationJet& value) {
        Eigen::Matrix<double, kSize, 1> g = Eigen::Matrix<double, kSize, 1>::Zero();
        for (int c = 0; c < M; ++c) {
          g(Entry<M>(StateQuantity::kTheta, c)) = value.v(c);
          g(Entry<M>(StateQuantity::kL, c)) = value.v(M + c);
        }
        put(column, value.a, g);
      };
      for (int j = 0; j + 1 < layout.links(); ++j) {
        put_jet(layout.joint_x_column(j), joints[j](0));
        put_jet(layout.joint_y_column(j), joints[j](1));
      }
      for (std::size_t h = 0; h < hanging.size(); ++h) {
        put_jet(layout.hanging_angle_column(static_cast<int>(h)), hanging[h]);
      }
    }
    *estimate = std::move(out);
    return true;
  }

  struct UnaryBlock {
    std::size_t sample;
    ceres::ResidualBlockId id;
  };
  struct PairBlock {
    std::size_t first;
    ceres::ResidualBlockId id;
  };

  const Model& model_;
  const TactileLog& log_;
  const EstimatorOptions& options_;
  const ChainMotionPrior& prior_;
  ChainGeometry geometry_;
  std::vector<StateVectorM, Eigen::aligned_allocator<StateVectorM>> states_;
  std::vector<UnaryBlock> unary_blocks_;
  std::vector<UnaryBlock> reading_blocks_;  // summed after the other unary terms
  std::vector<PairBlock> pair_blocks_;
};

}  // namespace

bool EstimateChainBatch(const Model& model, const TactileLog& log, const EstimatorOptions& options,
                        const ChainMotionPrior* prior, ChainStateTrajectory* estimate,
                        LogEstimationReport* report, std::string* error) {
  if (!model.is_chain()) {
    *error = "EstimateChainBatch takes an object of N links on M arms (a model with 'contacts:')";
    return false;
  }
  std::string problem;
  if (!options.IsValid(&problem)) {
    *error = "invalid settings: " + problem;
    return false;
  }
  if (model.has_calibration_tolerance()) {
    *error = model.chain.where +
             "the contacts' calibration tolerances (radius_std, offset_std, theta_bias_std) are "
             "not taken for this layout yet (leave them out, or 0)";
    return false;
  }
  if (log.has_arm_offset_columns) {
    *error = "the log has arm offset columns (x_rl, y_rl); batch mode for this layout takes "
             "the arms' centres from the model only, for now (on two arms --mode direct takes "
             "them)";
    return false;
  }
  if (log.samples.size() > kMaxChainBatchRows) {
    *error = "the log has " + std::to_string(log.samples.size()) +
             " rows; batch mode for this layout solves a log whole and takes at most " +
             std::to_string(kMaxChainBatchRows) + " rows for now (split the log, or use --mode "
             "direct)";
    return false;
  }
  for (std::size_t k = 0; k < log.samples.size(); ++k) {
    const double t = log.samples[k].t;
    if (!std::isfinite(t) || (k > 0 && !(t > log.samples[k - 1].t))) {
      *error = "row " + std::to_string(k + 1) + ": t = " + std::to_string(t) +
               " s is not finite or does not increase";
      return false;
    }
  }
  // The direct estimate is the solve's start (and checks the log's
  // readings, its time unit and a solvable row).
  ChainStateTrajectory start;
  if (!EstimateChainDirect(model, log, &start, error)) return false;
  const ChainMotionPrior chosen =
      prior != nullptr ? *prior : ChooseChainMotionPrior(model, log, options);
  *report = LogEstimationReport();
  for (int j = 0; j < 2; ++j) {
    report->motion_prior.model[j] = chosen.model[j];
    report->motion_prior.psd(j) = chosen.psd[j];
    report->motion_prior.reading_std(j) = chosen.reading_std[j];
    report->motion_psd_at_limit[j] = chosen.psd_at_limit.size() > static_cast<std::size_t>(j) &&
                                     chosen.psd_at_limit[j];
  }
  report->theta_std_warnings = chosen.theta_std_warnings;
  for (std::size_t j = 2; j < chosen.model.size(); ++j) {
    const bool acceleration = chosen.model[j] == MotionModel::kConstantAcceleration;
    char part[160];
    std::snprintf(part, sizeof(part), "%stheta%zu %s q = %.3g rad^2/s^%d, reading std %.3g rad",
                  j > 2 ? ", " : "", j + 1, MotionModelName(chosen.model[j]), chosen.psd[j],
                  acceleration ? 5 : 3, chosen.reading_std[j]);
    report->further_skins_prior += part;
  }
  switch (model.chain.contact_count()) {
    case 2:
      return ChainSmoother<2>(model, log, options, chosen).Run(start, estimate, report, error);
    case 3:
      return ChainSmoother<3>(model, log, options, chosen).Run(start, estimate, report, error);
    case 4:
      return ChainSmoother<4>(model, log, options, chosen).Run(start, estimate, report, error);
    default:
      *error = "an object on " + std::to_string(model.chain.contact_count()) + " arms";
      return false;
  }
}

}  // namespace internal
}  // namespace cradle
