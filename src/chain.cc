#include "chain.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace cradle {
namespace internal {
ChainFaults& ChainFaultsForTesting() {
  thread_local ChainFaults faults;
  return faults;
}

namespace {

// Counts a test hook down; true when it fires.
bool FaultFires(int* counter) {
  if (*counter <= 0) return false;
  return --*counter == 0;
}

// The fail_factorization_in hook, at a factorization inside a solve.
bool FactorizationFailureForced(std::string* error) {
  if (!FaultFires(&ChainFaultsForTesting().fail_factorization_in)) return false;
  *error = "normal equations not positive definite (forced by a test)";
  return true;
}

}  // namespace

Chain::Chain(const Model& model, const EstimatorOptions& options) : problem_(model, options) {}

void Chain::RemoveNewest() {
  problem_.RemoveNewest();
  if (unary_.size() > samples().size()) unary_.resize(samples().size());
  delta_from_ = kNoExactSteps;
}

std::vector<StateVector> Chain::states() const {
  std::vector<StateVector> x;
  x.reserve(samples().size());
  for (const ChainSample& s : samples()) x.push_back(s.x);
  return x;
}

void Chain::SetMotionPrior(const MotionPrior& prior) {
  // Every sample's reading terms (their std) or acceleration hold (the
  // model) changed: the stored unary terms are stale, so the next solve
  // relinearizes in full.
  if (problem_.SetMotionPrior(prior)) unary_valid_ = false;
}

double Chain::Linearize(BlockTridiagonalSystem* system) {
  return problem_.Linearize(system, incremental_ ? &work_unary_ : nullptr);
}

void Chain::set_incremental(bool incremental) {
  incremental_ = incremental;
  if (!incremental_) unary_ = RingDeque<UnaryTerms>();  // its storage too
  unary_valid_ = false;
}

void Chain::SaveUndo(std::size_t from) {
  // The undo buffers keep their capacity from update to update: a window's
  // worth of 12 x 12 blocks freed and allocated again at every update cost
  // more in page faults than the update itself.
  IncrementalUndo& u = undo_;
  const std::size_t old_size = u.old_size;
  if (u.active && from >= u.from) return;
  const std::size_t to = u.active ? u.from : old_size;
  const auto at = [](auto& container, std::size_t k) {
    return container.begin() + static_cast<long>(k);
  };
  const std::size_t upper_to = std::max(from, std::min(to, old_size > 0 ? old_size - 1 : 0));
  u.diag.insert(u.diag.begin(), at(system_.diagonal, from), at(system_.diagonal, to));
  u.grad.insert(u.grad.begin(), at(system_.gradient, from), at(system_.gradient, to));
  u.upper.insert(u.upper.begin(), at(system_.upper, from), at(system_.upper, upper_to));
  u.unary.insert(u.unary.begin(), at(unary_, from), at(unary_, to));
  u.x.insert(u.x.begin(), to - from, StateVector::Zero());
  u.outlier.insert(u.outlier.begin(), to - from, std::array<bool, 2>{});
  for (std::size_t k = from; k < to; ++k) {
    u.x[k - from] = samples()[k].x;
    u.outlier[k - from] = samples()[k].outlier;
  }
  // The factorization's tail is saved whole from the new start: blocks
  // [from, to) were not modified yet, and from `to` on the saved ones are
  // the originals.
  if (!u.active) {
    factorization_.SaveTail(from, &u.factorization);
  } else {
    factorization_.ExtendTail(from, &u.factorization);
  }
  u.from = from;
  u.active = true;
}

void Chain::IncrementalUndo::Clear() {
  active = false;
  from = 0;
  old_size = 0;
  diag.clear();
  upper.clear();
  grad.clear();
  x.clear();
  unary.clear();
  outlier.clear();
  factorization.first = factorization.size = 0;
  factorization.factor.clear();
  factorization.coupling.clear();
  factorization.forward.clear();
}

void Chain::RestoreUndo() {
  IncrementalUndo& u = undo_;
  if (!u.active) return;
  const std::size_t old_size = u.old_size;
  system_.diagonal.resize(old_size);
  system_.gradient.resize(old_size);
  system_.upper.resize(old_size > 0 ? old_size - 1 : 0);
  for (std::size_t i = 0; i < u.diag.size(); ++i) {
    const std::size_t k = u.from + i;
    system_.diagonal[k] = u.diag[i];
    system_.gradient[k] = u.grad[i];
    if (i < u.upper.size()) system_.upper[k] = u.upper[i];
    samples()[k].x = u.x[i];
    unary_[k] = u.unary[i];
    samples()[k].outlier = u.outlier[i];
  }
  factorization_.RestoreTail(u.factorization);
  u.Clear();
}

bool Chain::SolveIncremental(int max_iterations, double relinearize_threshold,
                             int relinearize_skip, ChainSolveResult* result, std::string* error) {
  const std::size_t n = samples().size();
  // The incremental path extends a factorization of every sample but the
  // newest, with no length at a bound (the active set needs the full solve).
  bool can = incremental_ && unary_valid_ && factorized_ && n >= 2 &&
             factorization_.size() + 1 == n && system_.diagonal.size() + 1 == n &&
             unary_.size() + 1 == n;
  for (auto s = samples().begin(); can && s != samples().end(); ++s) {
    can = InIncrementalRegion(*s, s->x);
  }
  if (!can) {
    const bool ok = Solve(max_iterations, result, error);
    if (ok && incremental_) unary_valid_ = true;
    return ok;
  }
  *result = ChainSolveResult();
  revert_.available = false;
  undo_.Clear();
  undo_.old_size = n - 1;
  const bool undo_factorized = factorized_;
  const bool undo_cache_valid = covariance_cache_valid_;
  const bool undo_pending = pending_steps_;
  RingDeque<StateMatrix> undo_cache;
  std::swap(undo_cache, covariance_cache_);
  covariance_cache_valid_ = false;
  delta_from_ = kNoExactSteps;
  // Everything back to before the call.
  const auto undo = [&]() {
    RestoreUndo();
    unary_.resize(n - 1);
    factorized_ = undo_factorized;
    covariance_cache_valid_ = undo_cache_valid;
    std::swap(covariance_cache_, undo_cache);
  };
  const auto fail = [&]() {
    undo();
    return false;
  };
  // Where the update leaves the region it is built for, the full solve
  // decides (and leaves the chain as it was if it fails).
  const auto full_solve = [&]() {
    undo();
    return Solve(max_iterations, result, error);
  };
  // The new sample: its unary terms, its pair with the previous one; and
  // the samples whose eq. 17 was rebuilt with a new arm offset rate. A new
  // motion PSD changes every pair block (constant ones: no relinearization,
  // but forward elimination from the start).
  std::size_t first = system_motion_version_ == problem_.motion_version() ? n - 2 : 0;
  {
    auto s = samples().begin();
    auto u = unary_.begin();
    for (std::size_t k = 0; k < first; ++k, ++s, ++u) {
      if (u->arm_offset_dot != s->arm_offset_dot) {
        first = k;
        break;
      }
    }
  }
  SaveUndo(first);
  unary_.resize(n);
  for (std::size_t k = first; k < n; ++k) {
    if (k + 1 == n || unary_[k].arm_offset_dot != samples()[k].arm_offset_dot) {
      problem_.LinearizeUnary(&samples()[k], &unary_[k]);
    }
  }
  system_.diagonal.resize(n);
  system_.gradient.resize(n);
  system_.upper.resize(n - 1);
  ChainProblem::PairResidual pair;
  for (std::size_t k = first; k < n; ++k) AssembleBlock(k, &pair);
  if (FactorizationFailureForced(error)) return fail();
  if (!factorization_.FactorizeFrom(system_, first, error)) return fail();
  result->termination = SolveTermination::kIterationLimit;
  std::vector<StateVector> delta(n, StateVector::Zero());
  // Every relinearize_skip-th update checks every sample; the others the
  // newest kRecentSamples, which move most and whose steps need a short
  // back substitution only.
  constexpr std::size_t kRecentSamples = 8;
  const bool check_all = relinearize_skip <= 1 || updates_ % relinearize_skip == 0;
  const std::size_t checked = check_all ? n : std::min(n, kRecentSamples);
  bool delta_current = false;  // delta is the current factorization's
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    factorization_.SolveTail(checked, &delta);
    delta_current = true;
    ++result->iterations;
    // Relinearize, from the oldest on, the samples whose estimate moved
    // more than the threshold (in sigmas of the newest sample) from their
    // linearization point: their unary terms were built at the wrong point.
    // Only the entries that a nonlinear term depends on count (theta,
    // theta_dot, l, l_dot: eqs. 11 and 17, and the readings' Huber weights);
    // in the slips and the accelerations every term is linear, so a step
    // there is exact without relinearizing.
    constexpr int kNonlinear = ConstraintLinearization::kStates;
    const StateVector newest_variances = factorization_.LastVariances();
    const Eigen::Matrix<double, kNonlinear, 1> threshold =
        relinearize_threshold * newest_variances.head<kNonlinear>().cwiseMax(0.0).cwiseSqrt();
    std::vector<std::size_t> moved;
    for (std::size_t k = n - checked; k < n; ++k) {
      if (((delta[k].head<kNonlinear>().cwiseAbs() - threshold).array() > 0.0).any()) {
        moved.push_back(k);
      }
    }
    if (moved.empty()) {
      result->termination = SolveTermination::kConverged;
      break;
    }
    const std::size_t oldest = moved.front();
    SaveUndo(oldest == 0 ? 0 : oldest - 1);
    std::size_t first_new_block = n;
    std::vector<bool> assemble(n, false);
    for (const std::size_t k : moved) {
      samples()[k].x += delta[k];
      if (!InIncrementalRegion(samples()[k], samples()[k].x)) return full_solve();
      problem_.LinearizeUnary(&samples()[k], &unary_[k]);
      first_new_block = std::min(first_new_block, k);
      ++result->relinearized;
      for (std::size_t b = k == 0 ? 0 : k - 1; b <= k + 1 && b < n; ++b) assemble[b] = true;
    }
    pair = ChainProblem::PairResidual();  // the states have moved; they stay so meanwhile
    for (std::size_t k = oldest == 0 ? 0 : oldest - 1; k < n; ++k) {
      if (assemble[k]) AssembleBlock(k, &pair);
    }
    if (FactorizationFailureForced(error)) return fail();
    factorization_.ForwardFrom(system_, oldest == 0 ? 0 : oldest - 1);
    if (first_new_block < n && !factorization_.FactorizeFrom(system_, first_new_block, error)) {
      return fail();
    }
    delta_current = false;
  }
  // The estimates (linearization point plus pending step) must stay in the
  // incremental region (away from the bounds and the singularity); where one
  // does not, the active set of the full solve decides. Checked for the
  // samples whose steps this update computes (the newest, or all of them
  // every relinearize_skip-th update): with the factorization redone only
  // over those, an older sample's step moves by less than the
  // relinearization threshold between checks, far less than the region's
  // margins. The other steps are back-substituted when an estimate is asked
  // for (Estimate).
  // Where the factorization was redone from before the checked samples (a
  // new motion PSD or arm offset rate), every step may have moved: all are
  // checked against the region then.
  const std::size_t in_region = first + kRecentSamples < n ? n : checked;
  if (!delta_current || in_region > checked) factorization_.SolveTail(in_region, &delta);
  for (std::size_t k = n - in_region; k < n; ++k) {
    if (!InIncrementalRegion(samples()[k], samples()[k].x + delta[k])) return full_solve();
  }
  delta_.assign(delta.begin(), delta.end());
  delta_from_ = n - in_region;
  double cost = 0.0;
  for (const UnaryTerms& u : unary_) cost += u.block_cost;
  result->initial_cost = result->final_cost = cost;
  result->incremental = true;
  revert_.available = true;
  revert_.incremental = true;
  revert_.factorized = undo_factorized;
  revert_.covariance_cache_valid = undo_cache_valid;
  revert_.pending_steps = undo_pending;
  revert_.updates = updates_;
  std::swap(revert_.covariance_cache, undo_cache);
  revert_.system_motion_version = system_motion_version_;
  system_motion_version_ = problem_.motion_version();
  factorized_ = true;
  pending_steps_ = true;
  ++updates_;
  return true;
}

bool Chain::InIncrementalRegion(const ChainSample& s, const StateVector& x) const {
  // Away from the link ends (the active set) and from the singular
  // configuration (strongly nonlinear: there the checked steps of the full
  // solve keep the estimate in its basin).
  constexpr double kLinkEndMargin = 0.01;   // of the link length
  constexpr double kSingularMargin = 10.0;  // times min_abs_sin
  for (int i = 0; i < 2; ++i) {
    const double l = x(StateIndex::kL + i), a = model().link_lengths(i);
    if (s.at_bound[i] || !(l > kLinkEndMargin * a && l < (1.0 - kLinkEndMargin) * a)) return false;
  }
  return std::abs(ConstraintDeterminant(x(StateIndex::kTheta), x(StateIndex::kTheta + 1))) >=
         kSingularMargin * model().min_abs_sin;
}

StateVector Chain::Estimate(std::size_t i) const {
  if (!pending_steps()) return samples()[i].x;
  if (i < delta_from_) {
    std::vector<StateVector> delta;
    factorization_.Solve(&delta);
    delta_.assign(delta.begin(), delta.end());
    delta_from_ = 0;
  }
  return samples()[i].x + delta_[i];
}

void Chain::ApplyActiveBounds(BlockTridiagonalSystem* system) const {
  const std::size_t n = samples().size();
  for (std::size_t k = 0; k < n; ++k) {
    const ChainSample& s = samples()[k];
    for (int i = 0; i < 2; ++i) {
      const int e = StateIndex::kL + i;
      if (!s.at_bound[i]) continue;
      system->diagonal[k].row(e).setZero();
      system->diagonal[k].col(e).setZero();
      system->diagonal[k](e, e) = 1.0;
      system->gradient[k](e) = 0.0;
      if (k + 1 < n) system->upper[k].row(e).setZero();
      if (k > 0) system->upper[k - 1].col(e).setZero();
    }
  }
}

bool Chain::Factorize(const BlockTridiagonalSystem& system,
                      BlockTridiagonalFactorization* factorization, std::string* error) const {
  if (FactorizationFailureForced(error)) return false;
  return factorization->Factorize(system, error);
}

bool Chain::FactorizeWithBounds(BlockTridiagonalSystem* system,
                                BlockTridiagonalFactorization* factorization,
                                std::vector<StateVector>* step, std::string* error) {
  for (ChainSample& s : samples()) s.at_bound = {false, false};
  const bool any_at_bound = AnyLengthAtBound();
  if (!Factorize(*system, factorization, error)) return false;
  factorization->Solve(step);
  if (!any_at_bound) return true;
  // A length at a bound is held there when the unconstrained step would
  // take it out of [0, a] (the sign of the step, not of the gradient: in
  // this coupled problem the other states' moves decide where l goes).
  bool any_held = false;
  for (std::size_t k = 0; k < samples().size(); ++k) {
    ChainSample& s = samples()[k];
    for (int i = 0; i < 2; ++i) {
      const int e = StateIndex::kL + i;
      const double l = s.x(e), dl = (*step)[k](e);
      s.at_bound[i] = (l <= 0.0 && dl < 0.0) || (l >= model().link_lengths(i) && dl > 0.0);
      any_held = any_held || s.at_bound[i];
    }
  }
  if (!any_held) return true;
  ApplyActiveBounds(system);
  if (!Factorize(*system, factorization, error)) return false;
  factorization->Solve(step);
  return true;
}

bool Chain::AnyLengthAtBound() const {
  for (const ChainSample& s : samples()) {
    for (int i = 0; i < 2; ++i) {
      const double l = s.x(StateIndex::kL + i);
      if (l <= 0.0 || l >= model().link_lengths(i)) return true;
    }
  }
  return false;
}

double Chain::LinearizeForSolve() {
  factorized_as_linearized_ = !keep_normal_equations_ && !incremental_ && !AnyLengthAtBound();
  if (!factorized_as_linearized_) return Linearize(&work_system_);
  const std::size_t n = samples().size();
  work_factorization_.Resize(n);
  linearized_gradient_.resize(n);
  linearized_factorization_ok_ = true;
  return problem_.LinearizeBlocks([this](std::size_t k, const StateMatrix& diagonal,
                                         const StateMatrix* upper, const StateVector& gradient) {
    linearized_gradient_[k] = gradient;
    // After a failed block the cost is still wanted (the line search may
    // reject this point); the factorization is not.
    if (!linearized_factorization_ok_) return;
    linearized_factorization_ok_ = work_factorization_.FactorizeBlock(
        k, diagonal, upper, gradient, &linearized_factorization_error_);
  });
}

bool Chain::StepForSolve(std::vector<StateVector>* step, std::string* error) {
  if (!factorized_as_linearized_) {
    return FactorizeWithBounds(&work_system_, &work_factorization_, step, error);
  }
  if (FactorizationFailureForced(error)) return false;
  if (!linearized_factorization_ok_) {
    *error = linearized_factorization_error_;
    return false;
  }
  // No length is at a bound (LinearizeForSolve checked): no active set.
  for (ChainSample& s : samples()) s.at_bound = {false, false};
  work_factorization_.Solve(step);
  return true;
}

void Chain::SaveSolveStates(std::vector<SampleSolveState>* saved) const {
  saved->resize(samples().size());
  for (std::size_t k = 0; k < samples().size(); ++k) {
    (*saved)[k] = {samples()[k].x, samples()[k].outlier, samples()[k].at_bound};
  }
}

void Chain::RestoreSolveStates(const std::vector<SampleSolveState>& saved) {
  for (std::size_t k = 0; k < samples().size() && k < saved.size(); ++k) {
    samples()[k].x = saved[k].x;
    samples()[k].outlier = saved[k].outlier;
    samples()[k].at_bound = saved[k].at_bound;
  }
}

bool Chain::Solve(ChainSolveResult* result, std::string* error) {
  return Solve(options().max_iterations, result, error);
}

bool Chain::Solve(int max_iterations, ChainSolveResult* result, std::string* error) {
  *result = ChainSolveResult();
  revert_.available = false;
  std::vector<SampleSolveState> before;
  SaveSolveStates(&before);
  const auto fail = [&]() {
    RestoreSolveStates(before);
    return false;
  };
  double cost = LinearizeForSolve();
  result->initial_cost = cost;
  result->termination = SolveTermination::kIterationLimit;
  bool factorized_here = false;
  std::vector<StateVector> step;
  std::vector<StateVector> accepted(samples().size());
  for (int iteration = 0; iteration < max_iterations && !samples().empty(); ++iteration) {
    if (!StepForSolve(&step, error)) return fail();
    factorized_here = true;
    ++result->iterations;
    const RingDeque<StateVector>& gradient =
        factorized_as_linearized_ ? linearized_gradient_ : work_system_.gradient;
    double max_step = 0.0, predicted_decrease = 0.0;
    for (std::size_t k = 0; k < samples().size(); ++k) {
      max_step = std::max(max_step, step[k].cwiseAbs().maxCoeff());
      // Gauss-Newton model: with H dx = -g the decrease is -1/2 g . dx.
      predicted_decrease -= 0.5 * gradient[k].dot(step[k]);
    }
    if (!std::isfinite(max_step)) {
      *error = "the Gauss-Newton step is not finite";
      return fail();
    }
    if (max_step < options().step_tolerance ||
        predicted_decrease <= options().function_tolerance * std::max(cost, 1e-300)) {
      // Nothing worth taking: the factorization at hand is the solution's.
      result->termination = SolveTermination::kConverged;
      break;
    }
    for (std::size_t k = 0; k < samples().size(); ++k) accepted[k] = samples()[k].x;
    // Step halving: take the largest fraction of the step that does not
    // raise the cost, projected onto 0 <= l <= a.
    bool descended = false;
    // Whether a trial point was factorized as it was linearized, over the
    // factorization at hand.
    bool trial_factorized = false;
    const bool reject_every_step = FaultFires(&ChainFaultsForTesting().reject_every_step_in);
    for (double fraction = 1.0; fraction > 1.0 / 4096.0; fraction *= 0.5) {
      for (std::size_t k = 0; k < samples().size(); ++k) {
        samples()[k].x = accepted[k] + fraction * step[k];
        problem_.ClampToBounds(&samples()[k].x);
      }
      const double new_cost = LinearizeForSolve();
      trial_factorized = trial_factorized || factorized_as_linearized_;
      if (new_cost <= cost && !reject_every_step) {
        cost = new_cost;
        descended = true;
        break;
      }
    }
    if (descended) {
      factorized_here = false;
      continue;
    }
    // Back to the states this iteration started from, whose normal
    // equations the factorization at hand still is, or is again: factorized
    // as linearized, or (where a length at a bound that the step left made
    // the iteration store them, but a trial inside the bounds did not) from
    // the same system with the same active set. The same arithmetic on the
    // same states: a factorization that succeeded, to the bit.
    for (std::size_t k = 0; k < samples().size(); ++k) samples()[k].x = accepted[k];
    LinearizeForSolve();
    if (!factorized_as_linearized_) {
      ApplyActiveBounds(&work_system_);
      if (trial_factorized && !work_factorization_.Factorize(work_system_, error)) return fail();
    }
    result->termination = SolveTermination::kNoDescent;
    break;
  }
  if (!factorized_here && !StepForSolve(&step, error)) return fail();
  result->final_cost = cost;
  for (const ChainSample& s : samples()) result->bounds_active += s.at_bound[0] + s.at_bound[1];
  // Commit; keep what was replaced for RevertSolve.
  std::swap(system_, work_system_);
  std::swap(factorization_, work_factorization_);
  // Factorized as linearized, the system at hand is not these states'.
  if (factorized_as_linearized_) system_ = BlockTridiagonalSystem();
  if (incremental_) {
    std::swap(unary_, work_unary_);
    revert_.unary_valid = unary_valid_;
    revert_.system_motion_version = system_motion_version_;
    unary_valid_ = true;
    system_motion_version_ = problem_.motion_version();
  }
  revert_.pending_steps = pending_steps_;
  pending_steps_ = false;
  delta_from_ = kNoExactSteps;
  revert_.incremental = false;
  revert_.available = true;
  revert_.factorized = factorized_;
  revert_.covariance_cache_valid = covariance_cache_valid_;
  std::swap(revert_.covariance_cache, covariance_cache_);
  revert_.states = std::move(before);
  factorized_ = true;
  covariance_cache_valid_ = false;
  return true;
}

void Chain::RevertSolve() {
  if (!revert_.available) return;
  revert_.available = false;
  if (revert_.incremental) {
    RestoreUndo();
    updates_ = revert_.updates;
    system_motion_version_ = revert_.system_motion_version;
  } else {
    std::swap(system_, work_system_);
    std::swap(factorization_, work_factorization_);
    if (incremental_) {
      std::swap(unary_, work_unary_);
      unary_valid_ = revert_.unary_valid;
      system_motion_version_ = revert_.system_motion_version;
    }
    RestoreSolveStates(revert_.states);
  }
  std::swap(covariance_cache_, revert_.covariance_cache);
  factorized_ = revert_.factorized;
  covariance_cache_valid_ = revert_.covariance_cache_valid;
  pending_steps_ = revert_.pending_steps;
  delta_from_ = kNoExactSteps;
}

namespace {

// The covariance of the constrained problem: a length held at its bound is
// known exactly (its unit row and column decouple it).
void ZeroHeldEntries(const ChainSample& s, StateMatrix* covariance) {
  for (int i = 0; i < 2; ++i) {
    if (s.at_bound[i]) (*covariance)(StateIndex::kL + i, StateIndex::kL + i) = 0.0;
  }
}

}  // namespace

StateMatrix Chain::NewestCovariance() const {
  StateMatrix covariance = factorization_.LastCovariance();
  ZeroHeldEntries(samples().back(), &covariance);
  return covariance;
}

StateMatrix Chain::Covariance(std::size_t i) const {
  if (i + 1 == samples().size()) return NewestCovariance();
  if (!covariance_cache_valid_) {
    std::vector<StateMatrix> all;
    factorization_.MarginalCovariances(&all);
    covariance_cache_.assign(all.begin(), all.end());
    covariance_cache_valid_ = true;
  }
  StateMatrix covariance = covariance_cache_[i];
  ZeroHeldEntries(samples()[i], &covariance);
  return covariance;
}

void Chain::VisitCovariances(const std::function<void(std::size_t, const StateMatrix&)>& visit,
                             std::size_t first) const {
  factorization_.VisitMarginalCovariances(
      [&](std::size_t k, const StateMatrix& sigma) {
        StateMatrix held = sigma;
        ZeroHeldEntries(samples()[k], &held);
        visit(k, held);
      },
      first);
}

void Chain::ReleaseSolveMemory() {
  system_ = BlockTridiagonalSystem();
  work_system_ = BlockTridiagonalSystem();
  work_factorization_ = BlockTridiagonalFactorization();
  revert_ = Revert();
  covariance_cache_ = RingDeque<StateMatrix>();
  covariance_cache_valid_ = false;
  linearized_gradient_ = RingDeque<StateVector>();
  // The chain can still report covariances; a new solve rebuilds the rest.
  unary_valid_ = false;
}

void Chain::AllCovariances(std::vector<StateMatrix>* covariances) const {
  factorization_.MarginalCovariances(covariances);
  for (std::size_t k = 0; k < covariances->size(); ++k) {
    ZeroHeldEntries(samples()[k], &(*covariances)[k]);
  }
}

bool Chain::MarginalizeOldest(std::string* error) {
  if (samples().size() < 2) {
    *error = "cannot marginalize the only sample of the window";
    return false;
  }
  if (!factorized()) {
    *error = "cannot marginalize before the window is solved";
    return false;
  }
  if (system_.diagonal.size() != samples().size()) {
    *error = "cannot marginalize: the chain keeps no normal equations";
    return false;
  }
  if (FaultFires(&ChainFaultsForTesting().fail_marginalization_in)) {
    *error = "cannot marginalize (forced by a test)";
    return false;
  }
  // The terms of sample a are all in the first block row of the normal
  // equations at the current states (its held bounds applied); only the
  // b-side of the pair (a, b) has to be added, from the pair's constant
  // blocks, so no residual can be left out here that the solve used.
  const ChainSample& a = samples()[0];
  const ChainSample& b = samples()[1];
  const PairBlocks& pair = *b.pair;
  StateMatrix h_ab = pair.h_ab;
  for (int i = 0; i < 2; ++i) {
    if (a.at_bound[i]) h_ab.row(StateIndex::kL + i).setZero();
  }
  const PairBlocks::Residual r = pair.j_a.lazyProduct(a.x) + pair.j_b.lazyProduct(b.x);
  const StateVector g_b = pair.j_b.transpose().lazyProduct(r);
  LinearPrior prior;
  if (!MarginalizeFirstState(system_.diagonal[0], h_ab, pair.h_bb, system_.gradient[0], g_b, b.x,
                             &prior, error)) {
    return false;
  }
  // With b's lengths free, the factorization of what remains is the old one
  // without its first block; with one held, b's coupling to a was cut in
  // the factorization but not in the prior, so factorize afresh.
  const bool b_held = b.at_bound[0] || b.at_bound[1];
  BlockTridiagonalSystem refactored_system;
  BlockTridiagonalFactorization refactored;
  if (b_held) {
    const LinearPrior old_prior = problem_.prior();
    const bool old_has_prior = problem_.has_prior();
    ChainSample leaving = problem_.PopOldest();
    problem_.SetPrior(prior);
    // The flags of the samples that stay (the factorization below sets
    // them); the unary terms go to a buffer of their own: work_unary_
    // holds what RevertSolve needs if the caller undoes the solve.
    std::vector<SampleSolveState> flags;
    SaveSolveStates(&flags);
    RingDeque<UnaryTerms> refactored_unary;
    problem_.Linearize(&refactored_system, incremental_ ? &refactored_unary : nullptr);
    std::vector<StateVector> step;
    const bool ok = FactorizeWithBounds(&refactored_system, &refactored, &step, error);
    if (!ok) {
      RestoreSolveStates(flags);
      problem_.RestorePrior(old_prior, old_has_prior);
      problem_.PushOldest(std::move(leaving));
      return false;
    }
    std::swap(system_, refactored_system);
    std::swap(factorization_, refactored);
    if (incremental_) std::swap(unary_, refactored_unary);
    covariance_cache_valid_ = false;
    delta_from_ = kNoExactSteps;
  } else {
    problem_.SetPrior(prior);
    problem_.PopOldest();
    if (!unary_.empty()) unary_.pop_front();
    // The new first block's cost: its pair left with the sample, the prior came.
    if (!unary_.empty()) unary_[0].block_cost = problem_.BlockCost(0, unary_);
    if (delta_from_ != kNoExactSteps) {
      delta_.pop_front();
      if (delta_from_ > 0) --delta_from_;
    }
    factorization_.DropFirst();
    system_.diagonal.pop_front();
    system_.gradient.pop_front();
    if (!system_.upper.empty()) system_.upper.pop_front();
    // The new first block: the pair with the sample that left is now inside
    // the prior (what the factorization's S_1 already was).
    system_.diagonal[0] += prior.information - pair.h_bb;
    system_.gradient[0] += prior.gradient - g_b;
    if (covariance_cache_valid_) covariance_cache_.pop_front();
  }
  problem_.DropFirstPair();
  revert_.available = false;
  return true;
}

namespace {

// l from eq. 11 when solvable, clamped to the links; `fallback` otherwise.
Eigen::Vector2d LinkLengthsOr(const Model& model, const Eigen::Vector2d& theta,
                              const Eigen::Vector2d& arm_offset, const Eigen::Vector2d& fallback) {
  Eigen::Vector2d l;
  if (!SolveLinkLengths<double>(theta(0), theta(1), model.arm_radius, arm_offset,
                                model.min_abs_sin, &l)) {
    return fallback;
  }
  return l.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(model.link_lengths);
}

}  // namespace

StateVector InitialState(const Model& model, const Eigen::Vector2d& angles,
                         const Eigen::Vector2d& arm_offset) {
  StateVector x = StateVector::Zero();
  x.segment<2>(StateIndex::kTheta) = angles;
  x.segment<2>(StateIndex::kL) = LinkLengthsOr(model, angles, arm_offset, 0.5 * model.link_lengths);
  return x;
}

StateVector PredictState(const Model& model, const StateVector& previous, double dt,
                         const Eigen::Vector2d& arm_offset) {
  StateVector x = previous;
  const Eigen::Vector2d theta_dot = previous.segment<2>(StateIndex::kThetaDot);
  const Eigen::Vector2d theta_ddot = previous.segment<2>(StateIndex::kThetaDdot);
  const Eigen::Vector2d delta_theta = dt * theta_dot + 0.5 * dt * dt * theta_ddot;
  x.segment<2>(StateIndex::kTheta) += delta_theta;
  x.segment<2>(StateIndex::kThetaDot) += dt * theta_ddot;
  const Eigen::Vector2d l_predicted =
      previous.segment<2>(StateIndex::kL) + dt * previous.segment<2>(StateIndex::kLDot);
  x.segment<2>(StateIndex::kL) = LinkLengthsOr(model, x.segment<2>(StateIndex::kTheta), arm_offset,
                                        l_predicted.cwiseMax(Eigen::Vector2d::Zero())
                                            .cwiseMin(model.link_lengths));
  const Eigen::Vector2d delta_l = x.segment<2>(StateIndex::kL) - previous.segment<2>(StateIndex::kL);
  x.segment<2>(StateIndex::kSlip) += Slip<double>(delta_l, delta_theta, model.arm_radius);
  return x;
}

Eigen::Vector2d FirstAngleGuess(const std::array<double, 2>& reading) {
  constexpr double kHalfPi = 1.57079632679489661923;
  const bool has1 = !std::isnan(reading[0]), has2 = !std::isnan(reading[1]);
  if (has1 && has2) return Eigen::Vector2d(reading[0], reading[1]);
  if (has1) return Eigen::Vector2d(reading[0], reading[0] - kHalfPi);
  if (has2) return Eigen::Vector2d(reading[1] + kHalfPi, reading[1]);
  return Eigen::Vector2d(1.5 * kHalfPi, 0.5 * kHalfPi);
}

std::uint32_t SampleFlags(const ChainSample& s, const Model& model) {
  return SampleFlags(s, s.x, model);
}

std::uint32_t SampleFlags(const ChainSample& s, const StateVector& x, const Model& model) {
  std::uint32_t flags = 0;
  if (std::isnan(s.reading[0])) flags |= StateFlag::kTheta1Missing;
  if (std::isnan(s.reading[1])) flags |= StateFlag::kTheta2Missing;
  if (std::abs(ConstraintDeterminant(x(StateIndex::kTheta), x(StateIndex::kTheta + 1))) <
      model.min_abs_sin) {
    flags |= StateFlag::kSingular;
  }
  for (int i = 0; i < 2; ++i) {
    // The bounds hold l in [0, a]; at a bound the contact is at a link end.
    const double l = x(StateIndex::kL + i);
    if (l <= 0.0 || l >= model.link_lengths(i)) flags |= StateFlag::kLinkEnd;
  }
  if (s.stuck) flags |= StateFlag::kSensorStuck;
  if (s.outlier[0]) flags |= StateFlag::kOutlierTheta1;
  if (s.outlier[1]) flags |= StateFlag::kOutlierTheta2;
  return flags;
}

StateRow MakeStateRow(double t, const StateVector& x, const StateMatrix& covariance,
                      double arm_radius) {
  // Outputs as a linear(ized) function of the state: out = J x (+ p3's
  // nonlinearity), so Cov(out) = J Sigma J^T.
  Eigen::Matrix<double, kNumStateColumns, kStateSize> jacobian;
  jacobian.setZero();
  const int direct[][2] = {{StateColumn::kTheta1, StateIndex::kTheta},       {StateColumn::kTheta2, StateIndex::kTheta + 1},
                           {StateColumn::kL1, StateIndex::kL},               {StateColumn::kL2, StateIndex::kL + 1},
                           {StateColumn::kTheta1Dot, StateIndex::kThetaDot}, {StateColumn::kTheta2Dot, StateIndex::kThetaDot + 1},
                           {StateColumn::kL1Dot, StateIndex::kLDot},         {StateColumn::kL2Dot, StateIndex::kLDot + 1},
                           {StateColumn::kD1, StateIndex::kSlip},            {StateColumn::kD2, StateIndex::kSlip + 1}};
  for (const auto& [column, entry] : direct) jacobian(column, entry) = 1.0;
  // Eq. 18.
  jacobian(StateColumn::kD1Dot, StateIndex::kLDot) = 1.0;
  jacobian(StateColumn::kD1Dot, StateIndex::kThetaDot) = arm_radius;
  jacobian(StateColumn::kD2Dot, StateIndex::kLDot + 1) = 1.0;
  jacobian(StateColumn::kD2Dot, StateIndex::kThetaDot + 1) = -arm_radius;
  // Eq. 7: p3 = r_a (c1, s1) + l1 (-s1, c1).
  const double theta1 = x(StateIndex::kTheta), l1 = x(StateIndex::kL);
  const double s1 = std::sin(theta1), c1 = std::cos(theta1);
  jacobian(StateColumn::kP3x, StateIndex::kTheta) = -arm_radius * s1 - l1 * c1;
  jacobian(StateColumn::kP3y, StateIndex::kTheta) = arm_radius * c1 - l1 * s1;
  jacobian(StateColumn::kP3x, StateIndex::kL) = -s1;
  jacobian(StateColumn::kP3y, StateIndex::kL) = c1;

  StateRow row;
  row.t = t;
  const Eigen::Matrix<double, kNumStateColumns, 1> linear = jacobian.lazyProduct(x);
  for (int c = 0; c < kNumStateColumns; ++c) row.value[c] = linear(c);
  const Eigen::Vector2d p3 = JointFromRightArm(theta1, l1, arm_radius);
  row.value[StateColumn::kP3x] = p3(0);
  row.value[StateColumn::kP3y] = p3(1);
  // Only the diagonal of J Sigma J^T: (J Sigma)_c . J_c for each output c
  // (the whole 14x14 product took Eigen's general matrix product, several
  // times the work, at every output row).
  const Eigen::Matrix<double, kNumStateColumns, kStateSize> jacobian_covariance =
      jacobian.lazyProduct(covariance);
  for (int c = 0; c < kNumStateColumns; ++c) {
    const double variance = jacobian_covariance.row(c).dot(jacobian.row(c));
    row.std[c] = std::sqrt(std::max(variance, 0.0));
  }
  return row;
}

}  // namespace internal
}  // namespace cradle
