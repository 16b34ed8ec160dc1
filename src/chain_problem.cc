#include "chain_problem.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

namespace cradle {
namespace internal {
namespace {

constexpr int kMaxResiduals = 12;

// Huber weight and cost of a whitened residual of squared norm s, as in
// ceres::HuberLoss(width): rho(s) = s inside, 2 width sqrt(s) - width^2 outside.
void Huber(double s, double width, double* weight, double* rho) {
  if (width <= 0.0 || s <= width * width) {
    *weight = 1.0;
    *rho = s;
    return;
  }
  const double norm = std::sqrt(s);
  *weight = width / norm;
  *rho = 2.0 * width * norm - width * width;
}

// Gauss-Newton terms of a residual block with M residuals, with fixed-size
// products (the blocks are small; dynamic-size products dominated the time).
template <int M>
double AccumulateUnary(const double* residual, const double* jacobian, double robust_width,
                       StateMatrix* h, StateVector* g, bool* down_weighted) {
  const Eigen::Map<const Eigen::Matrix<double, M, 1>> r(residual);
  const Eigen::Map<const Eigen::Matrix<double, M, kStateSize, Eigen::RowMajor>> j(jacobian);
  double weight = 1.0, rho = 0.0;
  Huber(r.squaredNorm(), robust_width, &weight, &rho);
  if (down_weighted != nullptr) *down_weighted = weight < 1.0;
  h->noalias() += weight * j.transpose().lazyProduct(j);
  g->noalias() += weight * j.transpose().lazyProduct(r);
  return 0.5 * rho;
}


// Adds a unary residual's Gauss-Newton terms; returns its cost 1/2 rho.
// `robust_width` > 0 applies the Huber loss by iteratively reweighting.
double AddUnary(const ceres::CostFunction& f, const StateVector& x, double robust_width,
                StateMatrix* h, StateVector* g, bool* down_weighted = nullptr) {
  double residual[kMaxResiduals];
  double jacobian[kMaxResiduals * kStateSize];
  const double* parameters[] = {x.data()};
  double* jacobians[] = {jacobian};
  f.Evaluate(parameters, residual, jacobians);
  switch (f.num_residuals()) {
    case 1:
      return AccumulateUnary<1>(residual, jacobian, robust_width, h, g, down_weighted);
    case 2:
      return AccumulateUnary<2>(residual, jacobian, robust_width, h, g, down_weighted);
    default:
      return AccumulateUnary<kMaxResiduals>(residual, jacobian, robust_width, h, g,
                                            down_weighted);
  }
}

// Adds the previous-to-this pair terms of `sample` (index k >= 1 holds the
// pair (k - 1, k)); returns their cost.
double AddPairTerms(const ChainSample& sample, const StateVector& x_a, StateMatrix* h_aa,
                   StateMatrix* h_ab, StateMatrix* h_bb, StateVector* g_a,
                   StateVector* g_b) {
  const StateVector& x_b = sample.x;
  const PairBlocks& p = *sample.pair;
  // The residual itself, not the quadratic form x^T H x: its terms are up to
  // 1e12 times larger than the residual (slip increment std 1e-6 m) and
  // would cancel to rounding noise far above a converged step's decrease.
  const PairBlocks::Residual r = p.At(x_a, x_b);
  *h_aa += p.h_aa;
  *h_ab += p.h_ab;
  *h_bb += p.h_bb;
  g_a->noalias() += p.j_a.transpose().lazyProduct(r);
  g_b->noalias() += p.j_b.transpose().lazyProduct(r);
  return 0.5 * r.squaredNorm();
}

}  // namespace

MotionPrior StartingMotionPrior(const Model& model, const EstimatorOptions& options) {
  MotionPrior prior;
  const MotionModel start = options.prior.motion_model == MotionModelChoice::kConstantAcceleration
                                ? MotionModel::kConstantAcceleration
                                : MotionModel::kConstantVelocity;
  prior.model = {start, start};
  prior.psd.setConstant(options.prior.motion_psd > 0.0 ? options.prior.motion_psd
                                                 : options.prior.initial_motion_psd);
  prior.reading_std.setConstant(std::max(model.theta_std, 1e-9));
  return prior;
}

MotionModelChoice TunedModels(const EstimatorOptions& options) {
  if (options.prior.motion_psd <= 0.0) return options.prior.motion_model;
  return options.prior.motion_model == MotionModelChoice::kConstantAcceleration
             ? MotionModelChoice::kConstantAcceleration
             : MotionModelChoice::kConstantVelocity;
}

ChainProblem::ChainProblem(const Model& model, const EstimatorOptions& options)
    : model_(model), options_(options), motion_(StartingMotionPrior(model, options)) {}

void ChainProblem::Append(double t, const std::array<double, 2>& reading,
                          const Eigen::Vector2d& arm_offset, bool first_of_log,
                          const Eigen::Vector2d& angle_guess, const StateVector& x, bool stuck) {
  ChainSample sample;
  sample.t = t;
  sample.stuck = stuck;
  sample.reading = reading;
  sample.arm_offset = arm_offset;
  sample.first_of_log = first_of_log;
  sample.angle_guess = angle_guess;
  sample.x = x;
  if (!samples_.empty()) {
    sample.motion_dt = t - samples_.back().t;
    BuildMotionResidual(&sample);
  }
  samples_.push_back(std::move(sample));
}

std::unique_ptr<ceres::CostFunction> ChainProblem::MotionResidual(double dt) const {
  return std::unique_ptr<ceres::CostFunction>(MotionPriorResidual::Create(
      dt, motion_.model, motion_.psd, options_.prior.link_motion_psd, motion_.reading_std));
}

std::unique_ptr<ceres::CostFunction> ChainProblem::SlipIncrement() const {
  return std::unique_ptr<ceres::CostFunction>(
      SlipIncrementResidual::Create(model_.arm_radius, options_.residuals.slip_increment_std));
}

std::unique_ptr<ceres::CostFunction> ChainProblem::InitialPrior(const ChainSample& s) const {
  return std::unique_ptr<ceres::CostFunction>(InitialPriorResidual::Create(
      options_.residuals.slip_increment_std, options_.prior.initial_rate_std, s.angle_guess,
      options_.prior.initial_angle_std, model_.link_lengths, options_.prior.initial_acceleration_std));
}

SampleResiduals ChainProblem::Residuals(std::size_t k) const {
  const ChainSample& s = samples_[k];
  SampleResiduals r;
  for (int j = 0; j < 2; ++j) {
    if (!std::isnan(s.reading[j])) {
      r.measurement[j].reset(AngleMeasurementResidual::Create(j, s.reading[j], motion_.reading_std(j)));
    }
  }
  r.position.reset(PositionConstraintResidual::Create(model_.arm_radius, s.arm_offset,
                                                      options_.residuals.position_constraint_std));
  r.velocity.reset(VelocityConstraintResidual::Create(model_.arm_radius, s.arm_offset_dot,
                                                      options_.residuals.velocity_constraint_std));
  if (s.first_of_log) r.initial_prior = InitialPrior(s);
  r.acceleration_hold.reset(
      AccelerationHoldResidual::Create({motion_.model[0] == MotionModel::kConstantVelocity,
                                        motion_.model[1] == MotionModel::kConstantVelocity}));
  if (s.pair) {
    r.motion = MotionResidual(s.motion_dt);
    r.slip_increment = SlipIncrement();
  }
  return r;
}

void ChainProblem::DropFromPrior(int e) {
  // Minimizing the prior's quadratic over entry e: its Schur complement on
  // the others, and no information on e.
  StateMatrix& h = prior_.information;
  StateVector& g = prior_.gradient;
  const double pivot = h(e, e);
  if (pivot > 0.0) {
    const StateVector column = h.col(e);
    h -= column * column.transpose() / pivot;
    g -= column * (g(e) / pivot);
  }
  h.row(e).setZero();
  h.col(e).setZero();
  g(e) = 0.0;
}

bool ChainProblem::SetMotionPrior(const MotionPrior& prior) {
  // (the reading std sets the motion prior's noise floor)
  const bool pairs_change = prior != motion_;
  const bool unary_change =
      prior.model != motion_.model || prior.reading_std != motion_.reading_std;
  if (has_prior_) {
    for (int j = 0; j < 2; ++j) {
      if (prior.model[j] != motion_.model[j]) DropFromPrior(StateIndex::kThetaDdot + j);
    }
  }
  motion_ = prior;
  if (pairs_change) {
    ++motion_version_;
    pair_cache_.clear();
    for (std::size_t i = 1; i < samples_.size(); ++i) BuildMotionResidual(&samples_[i]);
  }
  return unary_change;
}

ChainSample ChainProblem::PopOldest() {
  ChainSample leaving = std::move(samples_.front());
  samples_.pop_front();
  return leaving;
}

void ChainProblem::DropFirstPair() {
  samples_.front().pair.reset();
}

void ChainProblem::BuildMotionResidual(ChainSample* sample) {
  std::uint64_t key = 0;
  std::memcpy(&key, &sample->motion_dt, sizeof(key));
  const auto cached = pair_cache_.find(key);
  if (cached != pair_cache_.end()) {
    sample->pair = cached->second;
    return;
  }
  // Linear residuals: the Jacobians at any point are the Jacobians.
  auto blocks = std::make_shared<PairBlocks>();
  const StateVector zero = StateVector::Zero();
  int row = 0;
  const std::unique_ptr<ceres::CostFunction> motion = MotionResidual(sample->motion_dt);
  const std::unique_ptr<ceres::CostFunction> slip_increment = SlipIncrement();
  for (const ceres::CostFunction* f : {motion.get(), slip_increment.get()}) {
    const int m = f->num_residuals();
    double residual[kMaxResiduals];
    Eigen::Matrix<double, kMaxResiduals, kStateSize, Eigen::RowMajor> j_a, j_b;
    const double* parameters[] = {zero.data(), zero.data()};
    double* jacobians[] = {j_a.data(), j_b.data()};
    f->Evaluate(parameters, residual, jacobians);
    blocks->j_a.middleRows(row, m) = j_a.topRows(m);
    blocks->j_b.middleRows(row, m) = j_b.topRows(m);
    row += m;
  }
  blocks->h_aa = blocks->j_a.transpose() * blocks->j_a;
  blocks->h_ab = blocks->j_a.transpose() * blocks->j_b;
  blocks->h_bb = blocks->j_b.transpose() * blocks->j_b;
  constexpr std::size_t kMaxCachedPairs = 1024;
  if (pair_cache_.size() >= kMaxCachedPairs) pair_cache_.clear();
  pair_cache_.emplace(key, blocks);
  sample->pair = std::move(blocks);
}

void ChainProblem::ClampToBounds(StateVector* x) const {
  for (int i = 0; i < 2; ++i) {
    (*x)(StateIndex::kL + i) = std::clamp((*x)(StateIndex::kL + i), 0.0, model_.link_lengths(i));
  }
}

double ChainProblem::AddReading(const ChainSample& s, int j, StateMatrix* h,
                                StateVector* g) const {
  // The angle reading, AngleMeasurementResidual written out: a residual
  // with one nonzero Jacobian entry, 1 / sigma, needs no autodiff.
  const double inverse_sigma = 1.0 / motion_.reading_std(j);
  const double r = (s.x(StateIndex::kTheta + j) - s.reading[j]) * inverse_sigma;
  double weight = 1.0, rho = 0.0;
  Huber(r * r, options_.residuals.huber_width, &weight, &rho);
  (*h)(StateIndex::kTheta + j, StateIndex::kTheta + j) += weight * inverse_sigma * inverse_sigma;
  (*g)(StateIndex::kTheta + j) += weight * inverse_sigma * r;
  return 0.5 * rho;
}

double ChainProblem::AddPrior(StateMatrix* h, StateVector* g) const {
  if (!has_prior_) return 0.0;
  const StateVector delta = samples_.front().x - prior_.linearization_point;
  if (h != nullptr) *h += prior_.information;
  if (g != nullptr) *g += prior_.gradient + prior_.information * delta;
  return prior_.gradient.dot(delta) + 0.5 * delta.dot(prior_.information * delta);
}

double ChainProblem::Linearize(BlockTridiagonalSystem* system, RingDeque<UnaryTerms>* unary) {
  const std::size_t n = samples_.size();
  // Every entry is written below: no need to zero them first.
  system->diagonal.resize(n);
  system->upper.resize(n > 0 ? n - 1 : 0);
  system->gradient.resize(n);
  return LinearizeBlocks(
      [system](std::size_t k, const StateMatrix& diagonal, const StateMatrix* upper,
               const StateVector& gradient) {
        system->diagonal[k] = diagonal;
        if (upper != nullptr) system->upper[k] = *upper;
        system->gradient[k] = gradient;
      },
      unary);
}

double ChainProblem::LinearizeBlocks(const BlockSink& block, RingDeque<UnaryTerms>* unary) {
  const std::size_t n = samples_.size();
  if (unary != nullptr) unary->resize(n);
  if (n == 0) return 0.0;
  // Block k's sums, each term added in the order of the residuals:
  //   H_kk = prior (k = 0) + unary_k + pair (k - 1, k) + pair (k, k + 1),
  // so block k is complete, and handed on, once pair (k, k + 1) is in.
  // Blocks k - 1 and k in two buffers taking turns (slot k % 2).
  std::array<StateMatrix, 2> diagonals;
  std::array<StateVector, 2> gradients;
  StateMatrix upper;
  diagonals[0].setZero();
  gradients[0].setZero();
  const double prior_cost = AddPrior(&diagonals[0], &gradients[0]);
  double cost = prior_cost;
  for (std::size_t k = 0; k < n; ++k) {
    StateMatrix& diagonal = diagonals[k % 2];
    StateVector& gradient = gradients[k % 2];
    StateMatrix& previous_diagonal = diagonals[(k + 1) % 2];
    StateVector& previous_gradient = gradients[(k + 1) % 2];
    if (k > 0) {
      diagonal.setZero();
      gradient.setZero();
    }
    ChainSample& s = samples_[k];
    UnaryTerms terms;
    LinearizeUnary(&s, &terms);
    cost += terms.cost;
    diagonal += terms.h;
    gradient += terms.g;
    // Block k's cost as BlockCost counts it: its terms, the pair (k - 1, k),
    // the prior at k = 0.
    terms.block_cost = terms.cost + (k == 0 ? prior_cost : 0.0);
    if (k > 0) {
      upper.setZero();
      const double pair_cost = AddPairTerms(s, samples_[k - 1].x, &previous_diagonal, &upper,
                                            &diagonal, &previous_gradient, &gradient);
      cost += pair_cost;
      terms.block_cost += pair_cost;
      block(k - 1, previous_diagonal, &upper, previous_gradient);
    }
    if (unary != nullptr) (*unary)[k] = terms;
  }
  block(n - 1, diagonals[(n - 1) % 2], nullptr, gradients[(n - 1) % 2]);
  return cost;
}

void ChainProblem::LinearizeUnary(ChainSample* sample, UnaryTerms* unary) const {
  ChainSample& s = *sample;
  unary->h.setZero();
  unary->g.setZero();
  unary->cost = 0.0;
  for (int j = 0; j < 2; ++j) {
    if (std::isnan(s.reading[j])) continue;
    unary->cost += AddReading(s, j, &unary->h, &unary->g);
    s.outlier[j] = options_.residuals.huber_width > 0.0 &&
                   std::abs(s.x(StateIndex::kTheta + j) - s.reading[j]) >
                       options_.residuals.huber_width * motion_.reading_std(j);
  }
  // AccelerationHoldResidual written out (one entry per held angle).
  for (int j = 0; j < 2; ++j) {
    if (motion_.model[j] != MotionModel::kConstantVelocity) continue;
    const int e = StateIndex::kThetaDdot + j;
    constexpr double kInverseHoldStd = 1.0 / kHeldAccelerationStd;
    const double r = s.x(e) * kInverseHoldStd;
    unary->h(e, e) += kInverseHoldStd * kInverseHoldStd;
    unary->g(e) += kInverseHoldStd * r;
    unary->cost += 0.5 * r * r;
  }
  // Eqs. 11 and 17 (the position and velocity residuals) with their
  // Jacobians written out.
  ConstraintLinearization c;
  LinearizeConstraints(s.x, model_.arm_radius, s.arm_offset, s.arm_offset_dot,
                       options_.residuals.position_constraint_std, options_.residuals.velocity_constraint_std, &c);
  constexpr int kC = ConstraintLinearization::kStates;
  unary->h.topLeftCorner<kC, kC>().noalias() += c.jacobian.transpose().lazyProduct(c.jacobian);
  unary->g.head<kC>().noalias() += c.jacobian.transpose().lazyProduct(c.residual);
  unary->cost += 0.5 * c.residual.squaredNorm();
  if (s.first_of_log) unary->cost += AddUnary(*InitialPrior(s), s.x, 0.0, &unary->h, &unary->g);
  unary->arm_offset_dot = s.arm_offset_dot;
}

double ChainProblem::AssembleBlock(std::size_t k, const RingDeque<UnaryTerms>& unary,
                                   BlockTridiagonalSystem* system, PairResidual* pair) const {
  const std::size_t n = samples_.size();
  const auto residual = [&](std::size_t b) {  // of the pair (b - 1, b)
    return samples_[b].pair->At(samples_[b - 1].x, samples_[b].x);
  };
  StateMatrix& d = system->diagonal[k];
  StateVector& g = system->gradient[k];
  d = unary[k].h;
  g = unary[k].g;
  double cost = unary[k].cost;
  if (k == 0) cost += AddPrior(&d, &g);
  if (k > 0) {
    const PairBlocks& p = *samples_[k].pair;
    const PairBlocks::Residual r = pair != nullptr && pair->k == k ? pair->r : residual(k);
    d += p.h_bb;
    g.noalias() += p.j_b.transpose().lazyProduct(r);
    system->upper[k - 1] = p.h_ab;
    cost += 0.5 * r.squaredNorm();  // the pair (k - 1, k) counts with k
  }
  if (k + 1 < n) {
    const PairBlocks& p = *samples_[k + 1].pair;
    const PairBlocks::Residual r = residual(k + 1);
    d += p.h_aa;
    g.noalias() += p.j_a.transpose().lazyProduct(r);
    if (pair != nullptr) *pair = {k + 1, r};
  }
  return cost;
}

double ChainProblem::BlockCost(std::size_t k, const RingDeque<UnaryTerms>& unary) const {
  double cost = unary[k].cost;
  if (k == 0) cost += AddPrior(nullptr, nullptr);
  if (k > 0) {
    cost += 0.5 * samples_[k].pair->At(samples_[k - 1].x, samples_[k].x).squaredNorm();
  }
  return cost;
}

}  // namespace internal
}  // namespace cradle
