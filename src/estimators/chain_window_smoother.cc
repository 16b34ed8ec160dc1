#include "estimators/chain_window_smoother.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <deque>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "Eigen/Cholesky"
#include "Eigen/Core"
#include "Eigen/Eigenvalues"
#include "ceres/ceres.h"
#include "cradle/direct_estimator.h"
#include "cradle/state.h"
#include "cradle/window_estimator.h"
#include "estimators/chain_terms.h"
#include "estimators/motion_prior_tuner.h"
#include "estimators/offline_prior.h"
#include "model/chain_geometry.h"
#include "model/time_unit.h"
#include "solver/chain_inputs.h"
#include "solver/chain_problem.h"
#include "util/csv.h"

namespace cradle {
namespace internal {
namespace {

// The eliminated samples' information on the oldest sample in the window:
//
//   r = R (x - x_lin) + e,   R^T R = H',  R^T e = g'
//
// (the header's H', g'; R has a row per direction H' informs).
class EliminatedSamplesTerm : public ceres::CostFunction {
 public:
  EliminatedSamplesTerm(Eigen::MatrixXd sqrt_information, Eigen::VectorXd offset,
                        Eigen::VectorXd linearization_point)
      : sqrt_information_(std::move(sqrt_information)),
        offset_(std::move(offset)),
        linearization_point_(std::move(linearization_point)) {
    set_num_residuals(static_cast<int>(sqrt_information_.rows()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(sqrt_information_.cols()));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Index n = sqrt_information_.cols();
    const Eigen::Map<const Eigen::VectorXd> x(parameters[0], n);
    Eigen::Map<Eigen::VectorXd>(residuals, sqrt_information_.rows()) =
        sqrt_information_ * (x - linearization_point_) + offset_;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], sqrt_information_.rows(), n) = sqrt_information_;
    }
    return true;
  }

 private:
  Eigen::MatrixXd sqrt_information_;
  Eigen::VectorXd offset_, linearization_point_;
};

// R and e of the eliminated samples' term from H' and g'. The entries no
// eliminated term reaches (a constant-velocity angle's acceleration: held
// by the sample's own term) have zero rows; over the others, where H' is
// positive definite, its Cholesky factor: H' = L L^T, R = L^T, e = L^-1 g'
// (exact to rounding in every direction; an eigendecomposition loses the
// small eigenvalues' relative accuracy, about eps times the largest, which
// made the lengths' std 0.1 % off the batch's). Otherwise H' = V L V^T,
// R = L^(1/2) V^T and e = L^(-1/2) V^T g' over the directions with
// eigenvalue above kInformedShare of the largest (the others carry no
// information: the term has fewer rows).
constexpr double kInformedShare = 1e-14;
bool SquareRootOf(const Eigen::MatrixXd& information, const Eigen::VectorXd& gradient,
                  Eigen::MatrixXd* sqrt_information, Eigen::VectorXd* offset) {
  const Eigen::MatrixXd symmetric = 0.5 * (information + information.transpose());
  const Eigen::Index n = symmetric.rows();
  std::vector<Eigen::Index> reached;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (symmetric.row(i).cwiseAbs().maxCoeff() > 0.0) reached.push_back(i);
  }
  const Eigen::Index m = static_cast<Eigen::Index>(reached.size());
  Eigen::MatrixXd part(m, m);
  Eigen::VectorXd part_gradient(m);
  for (Eigen::Index a = 0; a < m; ++a) {
    part_gradient(a) = gradient(reached[a]);
    for (Eigen::Index b = 0; b < m; ++b) part(a, b) = symmetric(reached[a], reached[b]);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(part);
  if (m > 0 && llt.info() == Eigen::Success) {
    const Eigen::MatrixXd upper = llt.matrixU();
    sqrt_information->setZero(m, n);
    for (Eigen::Index b = 0; b < m; ++b) sqrt_information->col(reached[b]) = upper.col(b);
    *offset = llt.matrixL().solve(part_gradient);
    if (sqrt_information->allFinite() && offset->allFinite()) return true;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(symmetric);
  if (eigen.info() != Eigen::Success) return false;
  const Eigen::VectorXd& value = eigen.eigenvalues();
  const double largest = value.maxCoeff();
  if (!(largest > 0.0) || !std::isfinite(largest)) return false;
  std::vector<Eigen::Index> kept;
  for (Eigen::Index i = 0; i < value.size(); ++i) {
    if (value(i) > kInformedShare * largest) kept.push_back(i);
  }
  sqrt_information->resize(static_cast<Eigen::Index>(kept.size()), information.cols());
  offset->resize(static_cast<Eigen::Index>(kept.size()));
  for (std::size_t r = 0; r < kept.size(); ++r) {
    const Eigen::Index i = kept[r];
    const Eigen::Index row = static_cast<Eigen::Index>(r);
    const double root = std::sqrt(value(i));
    sqrt_information->row(row) = root * eigen.eigenvectors().col(i).transpose();
    (*offset)(row) = eigen.eigenvectors().col(i).dot(gradient) / root;
  }
  return true;
}

// The prior of each skin chosen from its readings so far: a bank of filters
// per two skins (MotionPriorTuner, as the paper's online estimator's).
class CausalChainPrior {
 public:
  CausalChainPrior(const Model& model, const EstimatorOptions& options) : options_(options) {
    const int m = model.chain.contact_count();
    for (int first = 0; first < m; first += 2) {
      const ModelContact& a = model.chain.contacts[first];
      const ModelContact& b = model.chain.contacts[first + 1 < m ? first + 1 : first];
      Model pair = model;
      pair.chain = ModelChain();
      pair.arm_theta_std = Eigen::Vector2d(a.theta_std, b.theta_std);
      Group group{pair, StartingMotionPrior(pair, options),
                  MotionPriorTuner({pair.skin_theta_std(0), pair.skin_theta_std(1)},
                                   TunedModels(options),
                                   options.prior.estimate_theta_std,
                                   model.taxel_pitch / std::sqrt(12.0)),
                  {}};
      group.tuner.set_psd_upper_margin(MotionPriorTuner::kCausalPsdMarginNats);
      groups_.push_back(std::move(group));
    }
    prior_.model.resize(m);
    prior_.psd.resize(m);
    prior_.reading_std.resize(m);
    prior_.psd_at_limit.assign(m, false);
    for (std::size_t g = 0; g < groups_.size(); ++g) Put(g, groups_[g].start, {}, &prior_);
  }

  const ChainMotionPrior& prior() const { return prior_; }

  // Whether the prior is chosen from the readings (not fixed by options).
  bool tuned() const {
    return options_.prior.motion_psd <= 0.0 || options_.prior.estimate_theta_std;
  }

  // The choice revisited every kCheckInterval accepted samples (from the
  // readings before this one), the prior in use otherwise; set by
  // Commit once the update it is for has succeeded.
  ChainMotionPrior Chosen(long accepted) const {
    ChainMotionPrior out = prior_;
    if (!tuned() || accepted % kCheckInterval != 0) return out;
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      std::array<bool, 2> at_edge{};
      const MotionPrior best =
          groups_[g].tuner.Choose(groups_[g].start, options_.prior.motion_psd > 0.0,
                                  kOnlinePsdMinReadings, &at_edge);
      Put(g, best, at_edge, &out);
    }
    return out;
  }

  // An accepted sample: its prior kept, its readings taken.
  void Commit(const ChainMotionPrior& prior, const TactileSample& sample) {
    prior_ = prior;
    const int m = static_cast<int>(prior_.model.size());
    for (int c = 0; c < m; ++c) {
      if (sample.has_theta(c)) groups_[c / 2].tuner.Add(c % 2, sample.t, sample.theta(c));
    }
  }

  // The prior with each skin's reading-std warning (ThetaStdWarnings).
  ChainMotionPrior WithWarnings() const {
    ChainMotionPrior out = prior_;
    out.theta_std_warnings.clear();
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      MotionPrior prior = groups_[g].start;
      const int first = static_cast<int>(2 * g);
      for (int j = 0; j < 2 && first + j < static_cast<int>(prior_.model.size()); ++j) {
        prior.model[j] = prior_.model[first + j];
        prior.psd(j) = prior_.psd[first + j];
        prior.reading_std(j) = prior_.reading_std[first + j];
      }
      if (first + 1 >= static_cast<int>(prior_.model.size())) {
        prior.reading_std(1) = groups_[g].pair.skin_theta_std(1);  // no warning
      }
      for (std::string& warning : ThetaStdWarnings(groups_[g].pair, options_, prior, first)) {
        out.theta_std_warnings.push_back(std::move(warning));
      }
    }
    return out;
  }

 private:
  // As the paper's online estimator's kPriorCheckInterval.
  static constexpr long kCheckInterval = 8;

  struct Group {
    Model pair;
    MotionPrior start;
    MotionPriorTuner tuner;
    std::array<bool, 2> at_edge;
  };

  static void Put(std::size_t g, const MotionPrior& prior, const std::array<bool, 2>& at_edge,
                  ChainMotionPrior* out) {
    const int first = static_cast<int>(2 * g);
    for (int j = 0; j < 2 && first + j < static_cast<int>(out->model.size()); ++j) {
      out->model[first + j] = prior.model[j];
      out->psd[first + j] = prior.psd(j);
      out->reading_std[first + j] = prior.reading_std(j);
      out->psd_at_limit[first + j] = at_edge[j];
    }
  }

  const EstimatorOptions& options_;
  std::vector<Group> groups_;
  ChainMotionPrior prior_;
};

}  // namespace

class ChainWindowSmoother::Impl {
 public:
  virtual ~Impl() = default;
  virtual bool Update(const TactileSample& sample, std::string* error) = 0;
  virtual bool TakeRows(std::vector<ChainStateRow>* rows, std::string* error) = 0;
  virtual bool TakeRemainingRows(std::vector<ChainStateRow>* rows, std::string* error) = 0;
  virtual const ChainMotionPrior& motion_prior() const = 0;
  virtual ChainMotionPrior ReportedMotionPrior() const = 0;
  virtual std::size_t window_samples() const = 0;
  virtual std::string ShortTimeUnitError() const = 0;

  int iterations = 0;
  bool iteration_limit = false;
  bool no_descent = false;
};

namespace {

template <int M>
class WindowSmoother : public ChainWindowSmoother::Impl {
 public:
  static constexpr int kSize = StateSizeFor(M);
  using State = Eigen::Matrix<double, kSize, 1>;
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, kSize, Eigen::RowMajor>;

  WindowSmoother(const Model& model, const EstimatorOptions& options, int window_samples,
                 ChainWindowSmoother::Output output, const ChainMotionPrior* fixed_prior,
                 const std::vector<double>* first_angle_guess, const StateLayout& layout)
      : model_(model),
        options_(options),
        window_samples_(static_cast<std::size_t>(window_samples)),
        output_(output),
        geometry_(ChainGeometryOfModel(model)),
        layout_(layout),
        causal_(model_, options_),
        writer_(model_, geometry_, layout_, options.residuals.huber_width) {
    if (fixed_prior != nullptr) fixed_prior_ = std::make_unique<ChainMotionPrior>(*fixed_prior);
    if (first_angle_guess != nullptr) first_angle_guess_ = *first_angle_guess;
    ceres::Problem::Options problem_options;
    problem_options.enable_fast_removal = true;
    problem_ = std::make_unique<ceres::Problem>(problem_options);
  }

  const ChainMotionPrior& motion_prior() const override {
    return fixed_prior_ != nullptr ? *fixed_prior_ : causal_.prior();
  }

  std::size_t window_samples() const override { return window_.size(); }

  std::string ShortTimeUnitError() const override {
    return first_steps_s_.size() < kTimeUnitSteps ? TimeUnitError(first_steps_s_) : "";
  }

  ChainMotionPrior ReportedMotionPrior() const override {
    return fixed_prior_ != nullptr ? *fixed_prior_ : causal_.WithWarnings();
  }

  bool Update(const TactileSample& sample, std::string* error) override {
    if (!std::isfinite(sample.t)) {
      *error = "t = " + FormatNumber(sample.t) + " s is not a finite time";
      return false;
    }
    if (!window_.empty() && !(sample.t > last_t_)) {
      *error = "t = " + FormatNumber(sample.t) + " s " +
               (sample.t == last_t_ ? "repeats" : "is before") + " the previous sample's " +
               FormatNumber(last_t_) + " s; times must increase";
      return false;
    }
    for (int c = 0; c < kMaxLogContacts; ++c) {
      const double theta = sample.theta(c);
      if (c < M && !std::isnan(theta) && !(std::abs(theta) <= kMaxAbsTheta)) {
        *error = "theta" + std::to_string(c + 1) + " = " + FormatNumber(theta) +
                 " rad is not finite or beyond two turns (degrees written as radians?)";
        return false;
      }
      if (c >= M && sample.has_theta(c)) {
        *error = "a reading of theta" + std::to_string(c + 1) + ": the object rests on " +
                 std::to_string(M) + " arms";
        return false;
      }
    }
    if (!std::isnan(sample.arm_offset(0)) || !std::isnan(sample.arm_offset(1))) {
      *error = "an arm offset (x_rl, y_rl): the arms of this layout are the model's (moving "
               "arms are not taken for it yet)";
      return false;
    }
    // The time unit, judged by the first steps (internal::TimeUnitError),
    // as the paper's online estimator judges it: refused at the sample that
    // completes them.
    std::vector<double> steps_s = first_steps_s_;
    if (!window_.empty() && steps_s.size() < kTimeUnitSteps) {
      steps_s.push_back(sample.t - last_t_);
      if (steps_s.size() == kTimeUnitSteps) {
        *error = TimeUnitError(steps_s);
        if (!error->empty()) return false;
      }
    }
    const ChainMotionPrior prior =
        fixed_prior_ != nullptr ? *fixed_prior_ : causal_.Chosen(accepted_);
    // Every state before the solve, to undo a failed update.
    std::vector<State> before;
    before.reserve(window_.size());
    for (const Sample& s : window_) before.push_back(s.x);
    // And the last update's summary (Solve sets it anew).
    const int last_iterations = iterations;
    const bool last_iteration_limit = iteration_limit, last_no_descent = no_descent;
    Append(sample, prior);
    if (!Solve(error) || !Eliminate(error)) {
      Undo(before);
      iterations = last_iterations;
      iteration_limit = last_iteration_limit;
      no_descent = last_no_descent;
      return false;
    }
    ++accepted_;
    last_t_ = sample.t;
    first_steps_s_ = std::move(steps_s);
    if (fixed_prior_ == nullptr) causal_.Commit(prior, sample);
    return true;
  }

  bool TakeRows(std::vector<ChainStateRow>* rows, std::string* error) override {
    rows->clear();
    if (output_ == ChainWindowSmoother::Output::kNewest) {
      if (window_.empty()) {
        *error = "no estimate yet: no sample has been accepted";
        return false;
      }
      ChainStateRow row;
      if (!Write(window_.back(), newest_covariance_, &row, error)) return false;
      rows->push_back(std::move(row));
      return true;
    }
    for (std::size_t i = 0; i < leaving_.size(); ++i) {
      ChainStateRow row;
      if (!Write(leaving_[i], leaving_covariance_[i], &row, error)) return false;
      rows->push_back(std::move(row));
    }
    leaving_.clear();
    leaving_covariance_.clear();
    return true;
  }

  bool TakeRemainingRows(std::vector<ChainStateRow>* rows, std::string* error) override {
    if (!TakeRows(rows, error)) return false;
    if (output_ != ChainWindowSmoother::Output::kLeaving || window_.empty() || finished_) {
      return true;
    }
    finished_ = true;
    std::vector<Eigen::MatrixXd> covariance;
    if (!Covariances(&covariance)) {
      *error = "the window's information is singular: no covariance";
      return false;
    }
    for (std::size_t i = 0; i < window_.size(); ++i) {
      ChainStateRow row;
      if (!Write(window_[i], covariance[i], &row, error)) return false;
      rows->push_back(std::move(row));
    }
    return true;
  }

 private:
  // A term of the window: its block in the Ceres problem (which evaluates
  // it, the readings' Huber loss applied) and, for a linear term (all but
  // the closures and the readings), its residual and Jacobians once
  // evaluated: r(x) = r_lin + J_a (x_a - x_a,lin) + J_b (x_b - x_b,lin)
  // exactly, so later evaluations cost a product, not an autodiff pass.
  struct Term {
    ceres::ResidualBlockId id = nullptr;
    bool linear = false;
    bool cached = false;
    Eigen::MatrixXd j_a, j_b;
    Eigen::VectorXd r_lin;
    State x_a_lin, x_b_lin;
    // A linear term's constant information J^T J and gradient at x_lin.
    Eigen::MatrixXd h_aa, h_bb, h_ab;
    Eigen::VectorXd g_a_lin, g_b_lin;
  };

  struct Sample {
    TactileSample sample;
    State x;
    std::vector<Term> unary;    // its readings, holds, closures, prior
    std::vector<Term> to_next;  // motion and slip to the next sample
    std::vector<double> reading_std;  // the prior's when it was added
    bool psd_at_limit = false;
  };

  static constexpr double kHalfPi = 1.57079632679489661923;

  // The first sample's angle prior's means.
  std::vector<double> FirstAngleGuess(const TactileSample& s) const {
    if (!first_angle_guess_.empty()) return first_angle_guess_;
    std::vector<double> guess(M, kHalfPi);
    for (int c = 0; c < M; ++c) {
      if (s.has_theta(c)) {
        guess[c] = s.theta(c);
        continue;
      }
      for (int distance = 1; distance < M; ++distance) {
        if (c - distance >= 0 && s.has_theta(c - distance)) {
          guess[c] = s.theta(c - distance);
          break;
        }
        if (c + distance < M && s.has_theta(c + distance)) {
          guess[c] = s.theta(c + distance);
          break;
        }
      }
    }
    return guess;
  }

  // The lengths the closures give at x's angles (clamped to the links), x's
  // own where they do not.
  void CloseLengths(State* x) const {
    double theta[M], lengths[M];
    for (int c = 0; c < M; ++c) theta[c] = (*x)(Entry<M>(StateQuantity::kTheta, c));
    std::string problem;
    if (!SolveContactLengths(geometry_, theta, model_.min_abs_sin, lengths, &problem)) return;
    for (int c = 0; c < M; ++c) {
      const double a = geometry_.link_lengths_m[geometry_.contacts[c].link];
      (*x)(Entry<M>(StateQuantity::kL, c)) = std::min(std::max(lengths[c], 0.0), a);
    }
  }

  // The new sample's start: the first from its readings, a later one
  // predicted from the newest estimate (constant velocity, the lengths
  // closed, eq. 12 for the slip), a reading replacing its predicted angle.
  State Start(const TactileSample& s) const {
    State x = State::Zero();
    if (window_.empty()) {
      const std::vector<double> guess = FirstAngleGuess(s);
      for (int c = 0; c < M; ++c) {
        x(Entry<M>(StateQuantity::kTheta, c)) = guess[c];
        x(Entry<M>(StateQuantity::kL, c)) =
            0.5 * geometry_.link_lengths_m[geometry_.contacts[c].link];
      }
      CloseLengths(&x);
      return x;
    }
    const State& previous = window_.back().x;
    const double dt = s.t - window_.back().sample.t;
    x = previous;
    for (int c = 0; c < M; ++c) {
      const int th = Entry<M>(StateQuantity::kTheta, c), rate = Entry<M>(StateQuantity::kThetaDot, c),
                acc = Entry<M>(StateQuantity::kThetaDdot, c), l = Entry<M>(StateQuantity::kL, c),
                l_dot = Entry<M>(StateQuantity::kLDot, c);
      x(th) += dt * previous(rate) + 0.5 * dt * dt * previous(acc);
      x(rate) += dt * previous(acc);
      if (s.has_theta(c)) x(th) = s.theta(c);
      const double a = geometry_.link_lengths_m[geometry_.contacts[c].link];
      x(l) = std::min(std::max(previous(l) + dt * previous(l_dot), 0.0), a);
    }
    CloseLengths(&x);
    for (int c = 0; c < M; ++c) {
      const int th = Entry<M>(StateQuantity::kTheta, c), l = Entry<M>(StateQuantity::kL, c),
                d = Entry<M>(StateQuantity::kSlip, c);
      x(d) = previous(d) +
             ContactSlip(geometry_.contacts[c], x(l) - previous(l), x(th) - previous(th));
    }
    return x;
  }

  // The sample and its terms (chain_terms.h, as the batch smoother's).
  void Append(const TactileSample& s, const ChainMotionPrior& prior) {
    const EstimatorOptions::Residuals& residuals = options_.residuals;
    const State start = Start(s);
    linearized_ = false;
    window_.emplace_back();
    Sample& added = window_.back();
    added.sample = s;
    added.x = start;
    added.reading_std = prior.reading_std;
    for (bool at_limit : prior.psd_at_limit) added.psd_at_limit = added.psd_at_limit || at_limit;
    double* x = added.x.data();
    problem_->AddParameterBlock(x, kSize);
    for (int c = 0; c < M; ++c) {
      const double a = geometry_.link_lengths_m[geometry_.contacts[c].link];
      problem_->SetParameterLowerBound(x, Entry<M>(StateQuantity::kL, c), 0.0);
      problem_->SetParameterUpperBound(x, Entry<M>(StateQuantity::kL, c), a);
    }
    for (int c = 0; c < M; ++c) {
      if (!s.has_theta(c)) continue;
      ceres::LossFunction* loss =
          residuals.huber_width > 0.0 ? new ceres::HuberLoss(residuals.huber_width) : nullptr;
      added.unary.push_back(NewTerm(
          false, problem_->AddResidualBlock(
                     new ceres::AutoDiffCostFunction<ReadingTerm<M>, 1, kSize>(
                         new ReadingTerm<M>{c, s.theta(c), 1.0 / prior.reading_std[c]}),
                     loss, x)));
    }
    for (int c = 0; c < M; ++c) {
      if (prior.model[c] != MotionModel::kConstantVelocity) continue;
      added.unary.push_back(NewTerm(
          true, problem_->AddResidualBlock(
                    new ceres::AutoDiffCostFunction<HeldAccelerationTerm<M>, 1, kSize>(
                        new HeldAccelerationTerm<M>{c}),
                    nullptr, x)));
    }
    for (int k = 0; k + 1 < M; ++k) {
      added.unary.push_back(NewTerm(
          false,
          problem_->AddResidualBlock(
              new ceres::AutoDiffCostFunction<ClosureTerm<M>, ClosureTerm<M>::kRows, kSize>(
                  new ClosureTerm<M>{&geometry_, k, 1.0 / residuals.position_constraint_std,
                                     1.0 / residuals.velocity_constraint_std}),
              nullptr, x)));
    }
    if (window_.size() == 1 && !started_) {
      const std::vector<double> guess = FirstAngleGuess(s);
      added.unary.push_back(NewTerm(
          true, problem_->AddResidualBlock(
                    new ceres::AutoDiffCostFunction<FirstSampleTerm<M>, FirstSampleTerm<M>::kRows,
                                                    kSize>(
                        NewFirstSampleTerm<M>(geometry_, options_, guess.data())),
                    nullptr, x)));
      return;
    }
    Sample& previous = window_[window_.size() - 2];
    const double dt = s.t - previous.sample.t;
    previous.to_next.push_back(NewTerm(
        true, problem_->AddResidualBlock(
                  new ceres::AutoDiffCostFunction<MotionTerm<M>, MotionTerm<M>::kRows, kSize,
                                                  kSize>(NewMotionTerm<M>(dt, prior, options_)),
                  nullptr, previous.x.data(), x)));
    previous.to_next.push_back(NewTerm(
        true, problem_->AddResidualBlock(
                  new ceres::AutoDiffCostFunction<SlipTerm<M>, M, kSize, kSize>(
                      new SlipTerm<M>{&geometry_, 1.0 / residuals.slip_increment_std}),
                  nullptr, previous.x.data(), x)));
  }

  static Term NewTerm(bool linear, ceres::ResidualBlockId id) {
    Term term;
    term.id = id;
    term.linear = linear;
    return term;
  }

  // The newest sample and its terms removed, every state as before.
  void Undo(const std::vector<State>& before) {
    linearized_ = false;
    problem_->RemoveParameterBlock(window_.back().x.data());
    window_.pop_back();
    if (!window_.empty()) window_.back().to_next.clear();
    for (std::size_t i = 0; i < before.size(); ++i) window_[i].x = before[i];
  }

  // A term's residual and (with `jacobians`) Jacobians at the states'
  // current values: a linear term's from its cache (filled at its first
  // evaluation), any other's by Ceres. Its cost 0.5 rho(|r|^2) in `cost`.
  bool EvaluateTerm(Term* term, const State& x_a, const State* x_b, Eigen::VectorXd* residual,
                    bool jacobians, double* cost) const {
    if (term->linear && term->cached) {
      *residual = term->r_lin + term->j_a * (x_a - term->x_a_lin);
      if (x_b != nullptr) *residual += term->j_b * (*x_b - term->x_b_lin);
      *cost = 0.5 * residual->squaredNorm();
      return true;
    }
    const int rows = problem_->GetCostFunctionForResidualBlock(term->id)->num_residuals();
    residual->resize(rows);
    const bool fill = jacobians || term->linear;
    RowMajor j_a(fill ? rows : 0, kSize), j_b(fill && x_b != nullptr ? rows : 0, kSize);
    double* pointers[] = {j_a.data(), j_b.data()};
    if (!problem_->EvaluateResidualBlock(term->id, true, cost, residual->data(),
                                         fill ? pointers : nullptr)) {
      return false;
    }
    if (fill) {
      term->j_a = j_a;
      if (x_b != nullptr) term->j_b = j_b;
    }
    if (term->linear) {
      term->r_lin = *residual;
      term->x_a_lin = x_a;
      if (x_b != nullptr) term->x_b_lin = *x_b;
      term->cached = true;
    }
    return true;
  }

  // Adds a term's Gauss-Newton information and gradient to its samples'
  // blocks (AddBlockInformation's, from EvaluateTerm), its cost to `cost`.
  bool AddTerm(Term* term, const State& x_a, const State* x_b, Eigen::MatrixXd* d_a,
               Eigen::VectorXd* g_a, Eigen::MatrixXd* d_b, Eigen::MatrixXd* b_ab,
               Eigen::VectorXd* g_b, double* cost) const {
    Eigen::VectorXd residual;
    double term_cost = 0.0;
    const bool was_cached = term->cached;
    if (!EvaluateTerm(term, x_a, x_b, &residual, true, &term_cost)) return false;
    *cost += term_cost;
    if (!term->linear) {
      *d_a += term->j_a.transpose() * term->j_a;
      if (g_a != nullptr) *g_a += term->j_a.transpose() * residual;
      if (x_b != nullptr) {
        *d_b += term->j_b.transpose() * term->j_b;
        *b_ab += term->j_a.transpose() * term->j_b;
        if (g_b != nullptr) *g_b += term->j_b.transpose() * residual;
      }
      return true;
    }
    // A linear term: its information once, its gradient J^T r(x) =
    // J^T r_lin + J^T J (x - x_lin).
    if (!was_cached) {
      term->h_aa = term->j_a.transpose() * term->j_a;
      term->g_a_lin = term->j_a.transpose() * term->r_lin;
      if (x_b != nullptr) {
        term->h_bb = term->j_b.transpose() * term->j_b;
        term->h_ab = term->j_a.transpose() * term->j_b;
        term->g_b_lin = term->j_b.transpose() * term->r_lin;
      }
    }
    const State dx_a = x_a - term->x_a_lin;
    *d_a += term->h_aa;
    if (x_b == nullptr) {
      if (g_a != nullptr) *g_a += term->g_a_lin + term->h_aa * dx_a;
      return true;
    }
    const State dx_b = *x_b - term->x_b_lin;
    *d_b += term->h_bb;
    *b_ab += term->h_ab;
    if (g_a != nullptr) *g_a += term->g_a_lin + term->h_aa * dx_a + term->h_ab * dx_b;
    if (g_b != nullptr) *g_b += term->g_b_lin + term->h_ab.transpose() * dx_a + term->h_bb * dx_b;
    return true;
  }

  // The window's Gauss-Newton system at the current states: diagonal
  // blocks d, couplings b (H(i, i + 1)), gradient g, cost.
  bool Linearize(std::vector<Eigen::MatrixXd>* d, std::vector<Eigen::MatrixXd>* b,
                 std::vector<Eigen::VectorXd>* g, double* cost) {
    const std::size_t n = window_.size();
    d->assign(n, Eigen::MatrixXd::Zero(kSize, kSize));
    b->assign(n > 0 ? n - 1 : 0, Eigen::MatrixXd::Zero(kSize, kSize));
    g->assign(n, Eigen::VectorXd::Zero(kSize));
    *cost = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      Sample& s = window_[i];
      for (Term& term : s.unary) {
        if (!AddTerm(&term, s.x, nullptr, &(*d)[i], &(*g)[i], nullptr, nullptr, nullptr, cost)) {
          return false;
        }
      }
      for (Term& term : s.to_next) {
        if (!AddTerm(&term, s.x, &window_[i + 1].x, &(*d)[i], &(*g)[i], &(*d)[i + 1], &(*b)[i],
                     &(*g)[i + 1], cost)) {
          return false;
        }
      }
    }
    return true;
  }

  // The window's cost at the states' current values.
  bool Cost(double* cost) {
    *cost = 0.0;
    Eigen::VectorXd residual;
    for (std::size_t i = 0; i < window_.size(); ++i) {
      Sample& s = window_[i];
      for (Term& term : s.unary) {
        double c = 0.0;
        if (!EvaluateTerm(&term, s.x, nullptr, &residual, false, &c)) return false;
        *cost += c;
      }
      for (Term& term : s.to_next) {
        double c = 0.0;
        if (!EvaluateTerm(&term, s.x, &window_[i + 1].x, &residual, false, &c)) return false;
        *cost += c;
      }
    }
    return std::isfinite(*cost);
  }

  double LinkLength(int c) const { return geometry_.link_lengths_m[geometry_.contacts[c].link]; }

  // Gauss-Newton on the window from its current states: each step solves
  // the block-tridiagonal system (forward elimination, back substitution),
  // a length held at its link's end while the gradient pushes it outwards,
  // the step halved until the cost falls (at most kHalvings times), the
  // lengths kept on their links. Stops when the step would lower the cost
  // by less than kRelativeDecrease of it (Gauss-Newton's own prediction),
  // when no step lowers it, or at kMaxChainWindowIterations.
  bool Solve(std::string* error) {
    constexpr int kHalvings = 10;
    constexpr double kRelativeDecrease = 1e-10;
    const std::size_t n = window_.size();
    std::vector<Eigen::MatrixXd> d, b;
    std::vector<Eigen::VectorXd> g;
    double cost = 0.0;
    iterations = 0;
    iteration_limit = false;
    no_descent = false;
    if (!Linearize(&d, &b, &g, &cost) || !std::isfinite(cost)) {
      *error = "the window's terms cannot be evaluated at the start";
      return false;
    }
    for (int iteration = 0; iteration < kMaxChainWindowIterations; ++iteration) {
      // The system at the current states, for the covariances when it is
      // the last (bounds are removed there as for the batch's).
      linearized_d_ = d;
      linearized_b_ = b;
      linearized_ = true;
      // A length at its link's end is held there while the gradient, or
      // the step, would move it outwards (an active set, grown until the
      // step keeps every free length on its link).
      const auto hold = [&](std::size_t i, int e) {
        d[i].row(e).setZero();
        d[i].col(e).setZero();
        d[i](e, e) = 1.0;
        g[i](e) = 0.0;
        if (i > 0) b[i - 1].col(e).setZero();
        if (i + 1 < n) b[i].row(e).setZero();
      };
      std::vector<std::array<bool, M>> held(n);
      for (std::size_t i = 0; i < n; ++i) {
        for (int c = 0; c < M; ++c) {
          const int e = Entry<M>(StateQuantity::kL, c);
          const double l = window_[i].x(e);
          held[i][c] = (l <= 0.0 && g[i](e) > 0.0) || (l >= LinkLength(c) && g[i](e) < 0.0);
          if (held[i][c]) hold(i, e);
        }
      }
      std::vector<Eigen::VectorXd> step;
      for (bool grown = true; grown;) {
        if (!SolveBlockTridiagonal(d, b, g, &step)) {
          *error = "the window's information is singular: no Gauss-Newton step";
          return false;
        }
        grown = false;
        for (std::size_t i = 0; i < n; ++i) {
          for (int c = 0; c < M; ++c) {
            const int e = Entry<M>(StateQuantity::kL, c);
            const double l = window_[i].x(e);
            // The step is subtracted: l - step.
            const bool outwards =
                (l <= 0.0 && step[i](e) > 0.0) || (l >= LinkLength(c) && step[i](e) < 0.0);
            if (held[i][c] || !outwards) continue;
            held[i][c] = true;
            hold(i, e);
            grown = true;
          }
        }
      }
      // Converged where the step's predicted decrease, g^T H^-1 g / 2, is
      // below kRelativeDecrease of the cost: the states stay, and so does
      // their linearization.
      double predicted = 0.0;
      for (std::size_t i = 0; i < n; ++i) predicted += 0.5 * g[i].dot(step[i]);
      if (predicted <= kRelativeDecrease * cost) return true;
      std::vector<State> before(n);
      for (std::size_t i = 0; i < n; ++i) before[i] = window_[i].x;
      linearized_ = false;
      double scale = 1.0, trial = cost;
      bool descended = false;
      for (int halving = 0; halving <= kHalvings && !descended; ++halving, scale *= 0.5) {
        for (std::size_t i = 0; i < n; ++i) {
          window_[i].x = before[i] - scale * step[i];
          for (int c = 0; c < M; ++c) {
            double& l = window_[i].x(Entry<M>(StateQuantity::kL, c));
            l = std::min(std::max(l, 0.0), LinkLength(c));
          }
        }
        descended = Cost(&trial) && trial <= cost;
      }
      if (!descended) {
        for (std::size_t i = 0; i < n; ++i) window_[i].x = before[i];
        linearized_ = true;  // back at the states of linearized_d_, _b_
        no_descent = true;
        return true;  // no step lowers the cost: at the minimum to rounding
      }
      ++iterations;
      if (!Linearize(&d, &b, &g, &cost)) {
        *error = "the window's terms cannot be evaluated";
        return false;
      }
    }
    linearized_d_ = d;
    linearized_b_ = b;
    linearized_ = true;
    iteration_limit = true;
    return true;
  }

  // x = H^-1 g for the block-tridiagonal H (diagonal d, couplings b): the
  // forward elimination of MarginalCovariances, then back substitution.
  static bool SolveBlockTridiagonal(const std::vector<Eigen::MatrixXd>& d,
                                    const std::vector<Eigen::MatrixXd>& b,
                                    const std::vector<Eigen::VectorXd>& g,
                                    std::vector<Eigen::VectorXd>* x) {
    const std::size_t n = d.size();
    std::vector<Eigen::LLT<Eigen::MatrixXd>> s(n);
    std::vector<Eigen::MatrixXd> gain(n);
    std::vector<Eigen::VectorXd> y(n);
    for (std::size_t k = 0; k < n; ++k) {
      Eigen::MatrixXd block = d[k];
      y[k] = g[k];
      if (k > 0) {
        block -= b[k - 1].transpose() * gain[k - 1];
        y[k] -= b[k - 1].transpose() * s[k - 1].solve(y[k - 1]);
      }
      s[k].compute(block);
      if (s[k].info() != Eigen::Success) return false;
      if (k + 1 < n) gain[k] = s[k].solve(b[k]);
    }
    x->assign(n, Eigen::VectorXd());
    (*x)[n - 1] = s[n - 1].solve(y[n - 1]);
    for (std::size_t k = n - 1; k-- > 0;) (*x)[k] = s[k].solve(y[k]) - gain[k] * (*x)[k + 1];
    for (const Eigen::VectorXd& v : *x) {
      if (!v.allFinite()) return false;
    }
    return true;
  }

  // The Gauss-Newton information of the window (block tridiagonal, an entry
  // at its bound removed) and its marginal blocks, as the batch's.
  bool Covariances(std::vector<Eigen::MatrixXd>* covariance) {
    std::vector<Eigen::MatrixXd> d, b;
    if (linearized_) {
      d = linearized_d_;
      b = linearized_b_;
    } else {
      std::vector<Eigen::VectorXd> g;
      double cost = 0.0;
      if (!Linearize(&d, &b, &g, &cost)) return false;
    }
    std::vector<const double*> x(window_.size());
    for (std::size_t i = 0; i < window_.size(); ++i) x[i] = window_[i].x.data();
    return BoundedMarginalCovariances<M>(geometry_, x, std::move(d), std::move(b), covariance);
  }

  // The newest sample's covariance (and, when the window is full, the
  // oldest's, which leaves), then the oldest eliminated into a term on the
  // next (the header's H', g').
  bool Eliminate(std::string* error) {
    std::vector<Eigen::MatrixXd> covariance;
    if (!Covariances(&covariance)) {
      *error = "the window's information is singular: no covariance";
      return false;
    }
    const bool leaves = window_.size() > window_samples_;
    Eigen::MatrixXd sqrt_information;
    Eigen::VectorXd offset;
    if (leaves) {
      Sample& oldest = window_.front();
      Eigen::MatrixXd h00 = Eigen::MatrixXd::Zero(kSize, kSize), h11 = h00, h01 = h00;
      Eigen::VectorXd g0 = Eigen::VectorXd::Zero(kSize), g1 = g0;
      double cost = 0.0;
      bool evaluated = true;
      for (Term& term : oldest.unary) {
        evaluated = AddTerm(&term, oldest.x, nullptr, &h00, &g0, nullptr, nullptr, nullptr,
                            &cost) &&
                    evaluated;
      }
      for (Term& term : oldest.to_next) {
        evaluated =
            AddTerm(&term, oldest.x, &window_[1].x, &h00, &g0, &h11, &h01, &g1, &cost) &&
            evaluated;
      }
      // A length at its link's end stays there: it leaves no information.
      for (int c = 0; c < M; ++c) {
        if (LengthAtBound<M>(geometry_, oldest.x.data(), c)) {
          g0(Entry<M>(StateQuantity::kL, c)) = 0.0;
        }
      }
      RemoveBoundEntries<M>(geometry_, oldest.x.data(), &h00, nullptr, &h01);
      const Eigen::LLT<Eigen::MatrixXd> llt(h00);
      if (!evaluated || llt.info() != Eigen::Success) {
        *error = "the oldest sample's information is singular: it cannot leave the window";
        return false;
      }
      const Eigen::MatrixXd gain = llt.solve(h01);  // H_00^-1 H_01
      const Eigen::MatrixXd information = h11 - h01.transpose() * gain;
      const Eigen::VectorXd gradient = g1 - gain.transpose() * g0;
      if (!SquareRootOf(information, gradient, &sqrt_information, &offset)) {
        *error = "the eliminated samples' information is not finite";
        return false;
      }
    }
    newest_covariance_ = covariance.back();
    if (!leaves) return true;
    if (output_ == ChainWindowSmoother::Output::kLeaving) {
      leaving_.push_back(window_.front());
      leaving_covariance_.push_back(covariance.front());
    }
    problem_->RemoveParameterBlock(window_.front().x.data());
    window_.pop_front();
    linearized_ = false;
    started_ = true;
    Sample& oldest = window_.front();
    const Eigen::VectorXd linearization_point = oldest.x;
    oldest.unary.push_back(NewTerm(
        true, problem_->AddResidualBlock(
                  new EliminatedSamplesTerm(std::move(sqrt_information), std::move(offset),
                                            linearization_point),
                  nullptr, oldest.x.data())));
    return true;
  }

  bool Write(const Sample& s, const Eigen::MatrixXd& covariance, ChainStateRow* row,
             std::string* error) {
    std::string problem;
    if (!writer_.Write(s.x.data(), covariance, s.sample, s.reading_std, s.psd_at_limit, row,
                       &problem)) {
      *error = "t = " + std::to_string(s.sample.t) + " s: " + problem;
      return false;
    }
    return true;
  }

  const Model& model_;
  const EstimatorOptions& options_;
  std::size_t window_samples_;
  ChainWindowSmoother::Output output_;
  ChainGeometry geometry_;
  const StateLayout& layout_;
  std::unique_ptr<ChainMotionPrior> fixed_prior_;
  std::vector<double> first_angle_guess_;
  CausalChainPrior causal_;
  ChainRowWriter<M> writer_;
  std::unique_ptr<ceres::Problem> problem_;
  std::deque<Sample> window_;
  bool started_ = false;  // a sample has left: the first sample's prior is in the window's term
  long accepted_ = 0;
  bool finished_ = false;  // the remaining rows have been taken
  double last_t_ = 0.0;               // the newest accepted sample's time
  std::vector<double> first_steps_s_;  // the first steps, for the time unit
  Eigen::MatrixXd newest_covariance_;
  // The last Solve's system at the window's states (linearized_: still
  // theirs), which the covariances take.
  bool linearized_ = false;
  std::vector<Eigen::MatrixXd> linearized_d_, linearized_b_;
  std::vector<Sample> leaving_;
  std::vector<Eigen::MatrixXd> leaving_covariance_;
};

}  // namespace

// The model, options and layout the Impl refers to, owned here.
struct ChainWindowSmootherParts {
  Model model;
  EstimatorOptions options;
  StateLayout layout;
};

ChainWindowSmoother::ChainWindowSmoother() = default;
ChainWindowSmoother::~ChainWindowSmoother() = default;

bool ChainWindowSmoother::Create(const Model& model, const EstimatorOptions& options,
                                 int window_samples, Output output,
                                 const ChainMotionPrior* fixed_prior,
                                 const std::vector<double>* first_angle_guess,
                                 std::unique_ptr<ChainWindowSmoother>* smoother,
                                 std::string* error) {
  if (!model.is_chain()) {
    *error = "ChainWindowSmoother takes an object of N links on M arms (a model with 'contacts:')";
    return false;
  }
  std::string problem;
  if (!model.IsValid(&problem) || !options.IsValid(&problem)) {
    *error = "invalid settings: " + problem;
    return false;
  }
  if (model.has_calibration_tolerance()) {
    *error = model.chain.where +
             "the contacts' calibration tolerances (radius_std, offset_std, theta_bias_std) are "
             "not taken for this layout yet (leave them out, or 0)";
    return false;
  }
  if (window_samples < 2) {
    *error = "the window keeps " + std::to_string(window_samples) + " samples; it needs 2 or more";
    return false;
  }
  const int m = model.chain.contact_count();
  if ((fixed_prior != nullptr && static_cast<int>(fixed_prior->model.size()) != m) ||
      (first_angle_guess != nullptr && static_cast<int>(first_angle_guess->size()) != m)) {
    *error = "the motion prior or the first angles are not of " + std::to_string(m) + " skins";
    return false;
  }
  auto parts = std::make_shared<ChainWindowSmootherParts>();
  parts->model = model;
  parts->options = options;
  if (!StateLayout::Create(model.topology(), &parts->layout, error)) return false;
  std::unique_ptr<ChainWindowSmoother> out(new ChainWindowSmoother());
  out->parts_ = parts;
  switch (m) {
    case 2:
      out->impl_ = std::make_unique<WindowSmoother<2>>(parts->model, parts->options,
                                                       window_samples, output, fixed_prior,
                                                       first_angle_guess, parts->layout);
      break;
    case 3:
      out->impl_ = std::make_unique<WindowSmoother<3>>(parts->model, parts->options,
                                                       window_samples, output, fixed_prior,
                                                       first_angle_guess, parts->layout);
      break;
    case 4:
      out->impl_ = std::make_unique<WindowSmoother<4>>(parts->model, parts->options,
                                                       window_samples, output, fixed_prior,
                                                       first_angle_guess, parts->layout);
      break;
    default:
      *error = "an object on " + std::to_string(m) + " arms";
      return false;
  }
  *smoother = std::move(out);
  return true;
}

bool ChainWindowSmoother::Update(const TactileSample& sample, std::string* error) {
  return impl_->Update(sample, error);
}

bool ChainWindowSmoother::TakeRows(std::vector<ChainStateRow>* rows, std::string* error) {
  return impl_->TakeRows(rows, error);
}

bool ChainWindowSmoother::TakeRemainingRows(std::vector<ChainStateRow>* rows,
                                            std::string* error) {
  return impl_->TakeRemainingRows(rows, error);
}

const ChainMotionPrior& ChainWindowSmoother::motion_prior() const { return impl_->motion_prior(); }
ChainMotionPrior ChainWindowSmoother::ReportedMotionPrior() const {
  return impl_->ReportedMotionPrior();
}
int ChainWindowSmoother::last_iterations() const { return impl_->iterations; }
std::size_t ChainWindowSmoother::window_samples() const { return impl_->window_samples(); }
std::string ChainWindowSmoother::ShortTimeUnitError() const {
  return impl_->ShortTimeUnitError();
}
bool ChainWindowSmoother::last_hit_iteration_limit() const { return impl_->iteration_limit; }
bool ChainWindowSmoother::last_without_descent() const { return impl_->no_descent; }

namespace {

std::string DataRow(std::size_t k, double t) {
  return "data row " + std::to_string(k + 1) + " (t = " + FormatNumber(t) + " s): ";
}

// One update (data row k), its error naming the row, its counts and time
// in the report.
bool TimedUpdate(ChainWindowSmoother* smoother, const TactileSample& sample, std::size_t k,
                 LogEstimationReport* report, std::string* error) {
  const auto begin = std::chrono::steady_clock::now();
  if (!smoother->Update(sample, error)) {
    *error = DataRow(k, sample.t) + *error;
    return false;
  }
  ++report->solves;
  report->iterations += smoother->last_iterations();
  report->max_iterations = std::max(report->max_iterations, smoother->last_iterations());
  report->iteration_limit += smoother->last_hit_iteration_limit() ? 1 : 0;
  report->no_descent += smoother->last_without_descent() ? 1 : 0;
  report->solve_seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return true;
}

// Each skin's prior as the paper's two skins' (MotionPrior), two at a time.
MotionPrior PairPrior(const ChainMotionPrior& prior, int first) {
  MotionPrior out;
  for (int j = 0; j < 2; ++j) {
    const int c = std::min(first + j, static_cast<int>(prior.model.size()) - 1);
    out.model[j] = prior.model[c];
    out.psd(j) = prior.psd[c];
    out.reading_std(j) = prior.reading_std[c];
  }
  return out;
}

}  // namespace

bool EstimateChainFixedLag(const Model& model, const TactileLog& log,
                           const EstimatorOptions& options, ChainStateTrajectory* estimate,
                           LogEstimationReport* report, std::string* error) {
  if (!CheckChainSmootherInput(model, log, options, "fixed-lag", error)) return false;
  // The direct estimate checks the log's readings, its time unit and a
  // solvable row, as batch's start does.
  ChainStateTrajectory direct;
  if (!EstimateChainDirect(model, log, &direct, error)) return false;
  const ChainMotionPrior prior = ChooseChainMotionPrior(model, log, options);
  *report = LogEstimationReport();
  ReportChainMotionPrior(prior, report);
  const int m = model.chain.contact_count();
  report->window_derived = options.window.size == 0;
  int window = options.window.size;
  if (report->window_derived) {
    const double dt = MeanSampleInterval(log);
    for (int first = 0; first < m; first += 2) {
      window = std::max(window, WindowForPrior(PairPrior(prior, first), dt));
    }
  }
  report->window_samples = window;
  // The first sample's angle prior about each skin's first reading, as batch's.
  std::vector<double> first_angle(m, 0.0);
  for (int c = 0; c < m; ++c) {
    for (const TactileSample& s : log.samples) {
      if (s.has_theta(c)) {
        first_angle[c] = s.theta(c);
        break;
      }
    }
  }
  std::unique_ptr<ChainWindowSmoother> smoother;
  if (!ChainWindowSmoother::Create(model, options, window, ChainWindowSmoother::Output::kLeaving,
                                   &prior, &first_angle, &smoother, error)) {
    return false;
  }
  ChainStateTrajectory out;
  if (!StateLayout::Create(model.topology(), &out.layout, error)) return false;
  out.has_std = out.has_flags = true;
  std::vector<ChainStateRow> rows;
  const auto add = [&]() {
    for (ChainStateRow& row : rows) {
      out.t.push_back(row.t);
      out.value.push_back(std::move(row.value));
      out.std.push_back(std::move(row.std));
      out.flags.push_back(row.flags);
      out.theta_covariance.push_back(std::move(row.theta_covariance));
    }
  };
  for (std::size_t k = 0; k < log.samples.size(); ++k) {
    if (!TimedUpdate(smoother.get(), log.samples[k], k, report, error) ||
        !smoother->TakeRows(&rows, error)) {
      return false;
    }
    add();
  }
  if (!smoother->TakeRemainingRows(&rows, error)) return false;
  add();
  *estimate = std::move(out);
  return true;
}

bool EstimateChainOnline(const Model& model, const EstimatorOptions& options,
                         const SampleSource& next, const ChainRowSink& sink,
                         LogEstimationReport* report, std::string* error) {
  *report = LogEstimationReport();
  report->window_default = options.window.size == 0;
  const int window =
      report->window_default ? EstimatorOptions::Window::kOnlineSamples : options.window.size;
  report->window_samples = window;
  std::unique_ptr<ChainWindowSmoother> smoother;
  if (!ChainWindowSmoother::Create(model, options, window, ChainWindowSmoother::Output::kNewest,
                                   nullptr, nullptr, &smoother, error)) {
    return false;
  }
  const int m = model.chain.contact_count();
  std::vector<std::size_t> readings(m, 0);
  std::vector<ChainStateRow> rows;
  std::size_t count = 0;
  while (true) {
    TactileSample sample;
    bool end = false;
    if (!next(&sample, &end, error)) return false;
    if (end) break;
    if (!TimedUpdate(smoother.get(), sample, count, report, error)) return false;
    for (int c = 0; c < m; ++c) readings[c] += sample.has_theta(c) ? 1 : 0;
    ++count;
    if (!smoother->TakeRows(&rows, error)) return false;
    for (const ChainStateRow& row : rows) {
      if (!sink(row, error)) return false;
    }
  }
  if (count == 0) {
    *error = "the log has no rows";
    return false;
  }
  // A stream that ended before the smoother judged its time unit.
  *error = smoother->ShortTimeUnitError();
  if (!error->empty()) return false;
  for (int c = 0; c < m; ++c) {
    if (readings[c] == 0) {
      *error = "sensor theta" + std::to_string(c + 1) + " gives no reading in any of the " +
               std::to_string(count) + " rows";
      return false;
    }
  }
  for (int j = 0; j < 2; ++j) report->readings[j] = static_cast<int>(readings[j]);
  ReportChainMotionPrior(smoother->ReportedMotionPrior(), report);
  return true;
}

}  // namespace internal
}  // namespace cradle
