#include "solver/chain_problem.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include "glog/logging.h"

namespace cradle {
namespace internal {

MotionPrior StartingMotionPrior(const Model& model, const EstimatorOptions& options) {
  MotionPrior prior;
  const MotionModel start = options.prior.motion_model == MotionModelChoice::kConstantAcceleration
                                ? MotionModel::kConstantAcceleration
                                : MotionModel::kConstantVelocity;
  prior.model = {start, start};
  prior.psd.setConstant(options.prior.motion_psd > 0.0 ? options.prior.motion_psd
                                                 : options.prior.initial_motion_psd);
  for (int j = 0; j < 2; ++j) prior.reading_std(j) = std::max(model.skin_theta_std(j), 1e-9);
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
  sample.motion_model = motion_.model;
  if (!samples_.empty()) {
    sample.motion_dt = t - samples_.back().t;
    BuildMotionResidual(&sample);
  }
  samples_.push_back(std::move(sample));
}

SampleResiduals ChainProblem::Residuals(std::size_t k) const {
  const ChainSample& s = samples_[k];
  SampleResiduals residuals;
  VisitUnaryResiduals(residual_context(), s, [&residuals](const auto& residual) {
    residuals.push_back({residual.MakeCostFunction(), residual.huber_width(), false});
  });
  if (s.pair) {
    VisitPairResiduals(residual_context(), s.motion_dt, [&residuals](const auto& residual) {
      residuals.push_back({residual.MakeCostFunction(), 0.0, true});
    });
  }
  return residuals;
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

bool ChainProblem::RestartAngle(int j) {
  if (!has_prior_ || samples_.empty()) return false;
  const int forgotten[] = {StateIndex::kTheta + j, StateIndex::kThetaDot + j,
                           StateIndex::kThetaDdot + j, StateIndex::kL,
                           StateIndex::kL + 1, StateIndex::kLDot,
                           StateIndex::kLDot + 1};
  // Once dropped, an entry has no row in the prior: its linearization
  // point may move to the first sample's (restarted) state.
  const StateVector& x0 = samples_.front().x;
  for (const int e : forgotten) {
    DropFromPrior(e);
    prior_.linearization_point(e) = x0(e);
  }
  // The start prior's terms, sigma^-2 (e - centre)^2 / 2, linear: their
  // gradient at that point.
  const auto add = [&](int e, double centre, double sigma) {
    const double information = 1.0 / (sigma * sigma);
    prior_.information(e, e) += information;
    prior_.gradient(e) += information * (x0(e) - centre);
  };
  const EstimatorOptions::Prior& start = options_.prior;
  add(StateIndex::kTheta + j, x0(StateIndex::kTheta + j), start.initial_angle_std);
  add(StateIndex::kThetaDot + j, 0.0, start.initial_rate_std);
  if (samples_.front().motion_model[j] == MotionModel::kConstantAcceleration) {
    add(StateIndex::kThetaDdot + j, 0.0, start.initial_acceleration_std);
  }
  for (int i = 0; i < 2; ++i) {
    const double half = 0.5 * model_.link_lengths(i);
    add(StateIndex::kL + i, half, half);
    add(StateIndex::kLDot + i, 0.0, start.initial_rate_std * 2.0 * half);
  }
  return true;
}

bool ChainProblem::SetMotionPrior(const MotionPrior& prior) {
  // (the reading std sets the motion prior's noise floor)
  if (prior == motion_) return false;
  const bool unary_change =
      prior.model != motion_.model || prior.reading_std != motion_.reading_std;
  const bool every_sample = ReachesEverySample(prior);
  const std::size_t first_rebuilt = FirstRebuiltBy(prior);
  // The marginalization prior is on the first sample, whose model is its
  // own (it may predate the current prior's).
  if (has_prior_ && every_sample && !samples_.empty()) {
    for (int j = 0; j < 2; ++j) {
      if (prior.model[j] != samples_.front().motion_model[j]) {
        DropFromPrior(StateIndex::kThetaDdot + j);
      }
    }
  }
  motion_ = prior;
  pair_cache_.clear();  // of the prior before
  if (first_rebuilt >= samples_.size()) return false;
  if (every_sample) {
    for (std::size_t i = 0; i < samples_.size(); ++i) {
      samples_[i].motion_model = motion_.model;
      if (i > 0) BuildMotionResidual(&samples_[i]);
    }
    NoteRebuild(-std::numeric_limits<double>::infinity());
    return unary_change;
  }
  // A new PSD: the reached pairs of samples appended under these models (an
  // older model's keep theirs, as its samples keep their held
  // accelerations).
  for (std::size_t i = std::max<std::size_t>(first_rebuilt, 1); i < samples_.size(); ++i) {
    if (samples_[i].motion_model == motion_.model) BuildMotionResidual(&samples_[i]);
  }
  NoteRebuild(first_rebuilt == 0 ? -std::numeric_limits<double>::infinity()
                                 : samples_[first_rebuilt].t);
  return false;
}

bool ChainProblem::ReachesEverySample(const MotionPrior& prior) const {
  // Every sample's reading terms carry the reading std: a new one reaches
  // every sample.
  return !new_prior_for_new_samples_ || prior.reading_std != motion_.reading_std;
}

std::size_t ChainProblem::FirstRebuiltBy(const MotionPrior& prior) const {
  const std::size_t n = samples_.size();
  if (prior == motion_) return n;
  if (ReachesEverySample(prior)) return 0;
  if (prior.model != motion_.model) return n;  // the samples to come
  return psd_reach_ == 0 || psd_reach_ >= n ? 0 : n - psd_reach_;
}

void ChainProblem::NoteRebuild(double t_from) {
  ++motion_version_;
  if (rebuilds_.size() == kKeptRebuilds) rebuilds_.erase(rebuilds_.begin());
  rebuilds_.push_back({motion_version_, t_from});
}

double ChainProblem::PairsChangedSince(std::uint64_t version) const {
  if (version == motion_version_) return std::numeric_limits<double>::infinity();
  // Every rebuild after `version` must be among those kept.
  if (rebuilds_.empty() || rebuilds_.front().version > version + 1) {
    return -std::numeric_limits<double>::infinity();
  }
  double t_from = std::numeric_limits<double>::infinity();
  for (const PairRebuild& r : rebuilds_) {
    if (r.version > version) t_from = std::min(t_from, r.t_from);
  }
  return t_from;
}

void ChainProblem::SaveMotionState(std::size_t from, MotionState* state) const {
  state->prior = motion_;
  state->version = motion_version_;
  state->rebuilds = rebuilds_;
  state->from = from;
  const std::size_t count = from < samples_.size() ? samples_.size() - from : 0;
  state->models.resize(count);
  state->pairs.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    state->models[i] = samples_[from + i].motion_model;
    state->pairs[i] = samples_[from + i].pair;
  }
}

void ChainProblem::RestoreMotionState(const MotionState& state) {
  motion_ = state.prior;
  motion_version_ = state.version;
  rebuilds_ = state.rebuilds;
  pair_cache_.clear();  // of the prior replaced
  for (std::size_t i = 0; i < state.models.size() && state.from + i < samples_.size(); ++i) {
    samples_[state.from + i].motion_model = state.models[i];
    samples_[state.from + i].pair = state.pairs[i];
  }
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
  VisitPairResiduals(residual_context(), sample->motion_dt, [&](const auto& residual) {
    constexpr int m = std::decay_t<decltype(residual)>::kRows;
    double r[m];
    Eigen::Matrix<double, m, kStateSize, Eigen::RowMajor> j_a, j_b;
    const double* parameters[] = {zero.data(), zero.data()};
    double* jacobians[] = {j_a.data(), j_b.data()};
    residual.MakeCostFunction()->Evaluate(parameters, r, jacobians);
    blocks->j_a.template middleRows<m>(row) = j_a;
    blocks->j_b.template middleRows<m>(row) = j_b;
    row += m;
  });
  CHECK_EQ(row, PairBlocks::kRows) << "kPairRows counts VisitPairResiduals' rows";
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
  // Block k - 1 is complete once sample k's unary terms and the pair
  // (k - 1, k) are in: assembled then (AssembleBlockTerms) and handed on.
  // Samples k - 1 and k take turns in two slots (k % 2). The cost is summed
  // in the order of the residuals: prior, unary_0, then per k unary_k and
  // pair (k - 1, k).
  std::array<UnaryTerms, 2> terms;
  std::array<PairBlocks::Residual, 2> pair_residuals;  // of (k - 1, k), in slot k
  StateMatrix diagonal, upper;
  StateVector gradient;
  double cost = AddPrior(nullptr, nullptr);
  const auto hand_on = [&](std::size_t b, bool last) {
    const std::size_t slot = b % 2;
    terms[slot].block_cost = AssembleBlockTerms(
        b, terms[slot], b > 0 ? &pair_residuals[slot] : nullptr,
        last ? nullptr : &pair_residuals[(b + 1) % 2], &diagonal, last ? nullptr : &upper,
        &gradient);
    block(b, diagonal, last ? nullptr : &upper, gradient);
    if (unary != nullptr) (*unary)[b] = terms[slot];
  };
  for (std::size_t k = 0; k < n; ++k) {
    UnaryTerms& t = terms[k % 2];
    LinearizeUnary(&samples_[k], &t);
    cost += t.cost;
    if (k > 0) {
      PairBlocks::Residual& r = pair_residuals[k % 2];
      r = PairResidualAt(k);
      cost += 0.5 * r.squaredNorm();
      hand_on(k - 1, false);
    }
  }
  hand_on(n - 1, true);
  return cost;
}

void ChainProblem::LinearizeUnary(ChainSample* sample, UnaryTerms* unary) const {
  ChainSample& s = *sample;
  unary->h.setZero();
  unary->g.setZero();
  unary->cost = 0.0;
  VisitUnaryResiduals(residual_context(), s, [&](const auto& residual) {
    bool outside = false;
    unary->cost += AddToNormalEquations(residual.Linearize(s.x), residual.huber_width(),
                                        &unary->h, &unary->g, &outside);
    if (residual.outlier_flag() >= 0) s.outlier[residual.outlier_flag()] = outside;
  });
  unary->arm_offset_dot = s.arm_offset_dot;
}

double ChainProblem::AssembleBlockTerms(std::size_t k, const UnaryTerms& unary,
                                        const PairBlocks::Residual* r_in,
                                        const PairBlocks::Residual* r_out, StateMatrix* diagonal,
                                        StateMatrix* upper, StateVector* gradient) const {
  double cost = unary.cost;
  if (diagonal != nullptr) {
    *diagonal = unary.h;
    *gradient = unary.g;
  }
  if (k == 0) cost += AddPrior(diagonal, diagonal != nullptr ? gradient : nullptr);
  if (r_in != nullptr) {
    const PairBlocks& p = *samples_[k].pair;
    if (diagonal != nullptr) {
      *diagonal += p.h_bb;
      gradient->noalias() += p.j_b.transpose().lazyProduct(*r_in);
    }
    cost += 0.5 * r_in->squaredNorm();  // the pair (k - 1, k) counts with k
  }
  if (r_out != nullptr && diagonal != nullptr) {
    const PairBlocks& p = *samples_[k + 1].pair;
    *diagonal += p.h_aa;
    gradient->noalias() += p.j_a.transpose().lazyProduct(*r_out);
    if (upper != nullptr) *upper = p.h_ab;
  }
  return cost;
}

double ChainProblem::AssembleBlock(std::size_t k, const RingDeque<UnaryTerms>& unary,
                                   BlockTridiagonalSystem* system, PairResidual* pair) const {
  const std::size_t n = samples_.size();
  PairBlocks::Residual r_in, r_out;
  if (k > 0) {
    r_in = pair != nullptr && pair->k == k ? pair->r : PairResidualAt(k);
  }
  const bool last = k + 1 == n;
  if (!last) {
    r_out = PairResidualAt(k + 1);
    if (pair != nullptr) *pair = {k + 1, r_out};
  }
  return AssembleBlockTerms(k, unary[k], k > 0 ? &r_in : nullptr, last ? nullptr : &r_out,
                            &system->diagonal[k], last ? nullptr : &system->upper[k],
                            &system->gradient[k]);
}

double ChainProblem::BlockCost(std::size_t k, const RingDeque<UnaryTerms>& unary) const {
  PairBlocks::Residual r_in;
  if (k > 0) r_in = PairResidualAt(k);
  return AssembleBlockTerms(k, unary[k], k > 0 ? &r_in : nullptr, nullptr, nullptr, nullptr,
                            nullptr);
}

}  // namespace internal
}  // namespace cradle
