#include "solver/update_transaction.h"

#include <algorithm>
#include <utility>

namespace cradle {
namespace internal {

void SaveSampleStates(const ChainProblem& problem, std::vector<SampleSolveState>* saved) {
  saved->resize(problem.size());
  for (std::size_t k = 0; k < problem.size(); ++k) {
    const ChainSample& s = problem.sample(k);
    (*saved)[k] = {s.x, s.outlier, s.at_bound};
  }
}

void RestoreSampleStates(const std::vector<SampleSolveState>& saved, ChainProblem* problem) {
  for (std::size_t k = 0; k < problem->size() && k < saved.size(); ++k) {
    ChainSample& s = problem->sample(k);
    s.x = saved[k].x;
    s.outlier = saved[k].outlier;
    s.at_bound = saved[k].at_bound;
  }
}

void UpdateTransaction::BeginUpdate(const ChainProblem& problem, const ChainSolution& solution,
                                    const WindowOwnState& own) {
  own_ = own;
  rebuilt_motion_ = false;
  restarted_ = false;
  motion_prior_ = problem.motion_prior();
  marginal_prior_ = problem.prior();
  update_unary_state_ = solution.unary_state;
  linear_of_motion_prior_ = solution.motion_version == problem.motion_version();
  had_newest_ = problem.size() > 0;
  if (had_newest_) newest_arm_offset_rate_ = problem.sample(problem.size() - 1).arm_offset_dot;
  update_open_ = true;
  state_ = State::kUpdateOpen;
}

void UpdateTransaction::RollbackUpdate(ChainProblem* problem, ChainSolution* solution,
                                       GaussNewtonWorkspace* workspace, WindowOwnState* own) {
  if (!update_open_) return;
  // A solve that failed rolled itself back; a committed one (the step
  // after it failed) is undone here.
  Revert(problem, solution, workspace);
  // The sample the update appended (and the unary terms a solve of it may
  // have left).
  problem->RemoveNewest();
  RingDeque<UnaryTerms>& unary = solution->linear.unary;
  if (unary.size() > problem->size()) unary.resize(problem->size());
  solution->pending_exact_from = ChainSolution::kNoExactSteps;
  if (had_newest_) problem->SetArmOffsetRate(problem->size() - 1, newest_arm_offset_rate_);
  if (rebuilt_motion_ || problem->motion_prior() != motion_prior_) {
    // The samples' priors as they were (put back as saved where the update
    // rebuilt them all; else the prior alone, which reached only the sample
    // removed): what the solution held at BeginUpdate (the solve is undone)
    // is of them again, so the next incremental update goes on from it as
    // it would have.
    if (rebuilt_motion_) {
      problem->RestoreMotionState(motion_state_);
    } else {
      problem->SetMotionPrior(motion_prior_);
    }
    problem->RestorePrior(marginal_prior_, problem->has_prior());
    solution->unary_state = update_unary_state_;
    if (linear_of_motion_prior_) solution->motion_version = problem->motion_version();
  }
  if (restarted_) {
    RestoreSampleStates(restart_states_, problem);
    problem->RestorePrior(marginal_prior_, problem->has_prior());
    solution->unary_state = update_unary_state_;
  }
  *own = *own_;
  CommitUpdate();  // nothing left to undo
}

void UpdateTransaction::BeforeRestart(const ChainProblem& problem) {
  if (!update_open_ || restarted_) return;
  SaveSampleStates(problem, &restart_states_);
  restarted_ = true;
}

void UpdateTransaction::BeforeMotionPriorChange(const ChainProblem& problem,
                                                const MotionPrior& prior) {
  if (!update_open_ || rebuilt_motion_) return;
  const std::size_t from = problem.FirstRebuiltBy(prior);
  if (from >= problem.size()) return;
  problem.SaveMotionState(from, &motion_state_);
  rebuilt_motion_ = true;
}

void UpdateTransaction::BeginFullSolve(const ChainProblem& problem, ChainSolution* solution) {
  SaveSampleStates(problem, &states_);
  SaveBookkeeping(solution);
  state_ = State::kFullSolveOpen;
}

void UpdateTransaction::BeginIncremental(const ChainProblem& problem, ChainSolution* solution) {
  ClearTail();
  old_size_ = problem.size() - 1;
  SaveBookkeeping(solution);
  solution->pending_exact_from = ChainSolution::kNoExactSteps;
  state_ = State::kIncrementalOpen;
}

void UpdateTransaction::SaveFrom(std::size_t from, const ChainProblem& problem,
                         const ChainSolution& solution) {
  // The buffers keep their capacity from update to update: a window's worth
  // of 12 x 12 blocks freed and allocated again at every update cost more in
  // page faults than the update itself.
  if (tail_saved_ && from >= tail_from_) return;
  const BlockTridiagonalSystem& system = solution.linear.system;
  const std::size_t to = tail_saved_ ? tail_from_ : old_size_;
  const auto at = [](auto& container, std::size_t k) {
    return container.begin() + static_cast<long>(k);
  };
  const std::size_t upper_to = std::max(from, std::min(to, old_size_ > 0 ? old_size_ - 1 : 0));
  diag_.insert(diag_.begin(), at(system.diagonal, from), at(system.diagonal, to));
  grad_.insert(grad_.begin(), at(system.gradient, from), at(system.gradient, to));
  upper_.insert(upper_.begin(), at(system.upper, from), at(system.upper, upper_to));
  unary_.insert(unary_.begin(), at(solution.linear.unary, from), at(solution.linear.unary, to));
  x_.insert(x_.begin(), to - from, StateVector::Zero());
  outlier_.insert(outlier_.begin(), to - from, std::array<bool, 2>{});
  for (std::size_t k = from; k < to; ++k) {
    x_[k - from] = problem.sample(k).x;
    outlier_[k - from] = problem.sample(k).outlier;
  }
  // The factorization's tail is saved whole from the new start: blocks
  // [from, to) were not modified yet, and from `to` on the saved ones are
  // the originals.
  if (!tail_saved_) {
    solution.linear.factorization.SaveTail(from, &factorization_);
  } else {
    solution.linear.factorization.ExtendTail(from, &factorization_);
  }
  tail_from_ = from;
  tail_saved_ = true;
}

void UpdateTransaction::ClearTail() {
  tail_saved_ = false;
  tail_from_ = 0;
  old_size_ = 0;
  diag_.clear();
  upper_.clear();
  grad_.clear();
  x_.clear();
  unary_.clear();
  outlier_.clear();
  factorization_.first = factorization_.size = 0;
  factorization_.factor.clear();
  factorization_.coupling.clear();
  factorization_.forward.clear();
}

void UpdateTransaction::RestoreTail(ChainProblem* problem, ChainSolution* solution) {
  if (!tail_saved_) return;
  BlockTridiagonalSystem& system = solution->linear.system;
  system.diagonal.resize(old_size_);
  system.gradient.resize(old_size_);
  system.upper.resize(old_size_ > 0 ? old_size_ - 1 : 0);
  for (std::size_t i = 0; i < diag_.size(); ++i) {
    const std::size_t k = tail_from_ + i;
    system.diagonal[k] = diag_[i];
    system.gradient[k] = grad_[i];
    if (i < upper_.size()) system.upper[k] = upper_[i];
    problem->sample(k).x = x_[i];
    solution->linear.unary[k] = unary_[i];
    problem->sample(k).outlier = outlier_[i];
  }
  solution->linear.factorization.RestoreTail(factorization_);
  ClearTail();
}

void UpdateTransaction::SaveBookkeeping(ChainSolution* solution) {
  factorization_state_ = solution->factorization_state;
  unary_state_ = solution->unary_state;
  motion_version_ = solution->motion_version;
  incremental_updates_ = solution->incremental_updates;
  deferred_checks_ = solution->deferred_checks;
  covariance_cache_valid_ = solution->covariance_cache_valid;
  std::swap(covariance_cache_, solution->covariance_cache);
  solution->covariance_cache_valid = false;
}

void UpdateTransaction::RestoreBookkeeping(ChainSolution* solution) {
  solution->factorization_state = factorization_state_;
  solution->unary_state = unary_state_;
  solution->motion_version = motion_version_;
  solution->incremental_updates = incremental_updates_;
  solution->deferred_checks = deferred_checks_;
  solution->covariance_cache_valid = covariance_cache_valid_;
  std::swap(solution->covariance_cache, covariance_cache_);
}

void UpdateTransaction::Rollback(ChainProblem* problem, ChainSolution* solution) {
  switch (state_) {
    case State::kFullSolveOpen:
      // The solve worked in the workspace: only the states moved.
      RestoreSampleStates(states_, problem);
      RestoreBookkeeping(solution);
      break;
    case State::kIncrementalOpen:
      RestoreTail(problem, solution);
      solution->linear.unary.resize(problem->size() - 1);
      RestoreBookkeeping(solution);
      break;
    default:
      return;
  }
  state_ = AfterSolve();
}

void UpdateTransaction::Revert(ChainProblem* problem, ChainSolution* solution,
                       GaussNewtonWorkspace* workspace) {
  switch (state_) {
    case State::kFullSolveCommitted:
      std::swap(solution->linear.system, workspace->linear.system);
      std::swap(solution->linear.factorization, workspace->linear.factorization);
      if (swapped_unary_) std::swap(solution->linear.unary, workspace->linear.unary);
      RestoreSampleStates(states_, problem);
      break;
    case State::kIncrementalCommitted:
      RestoreTail(problem, solution);
      break;
    default:
      return;
  }
  RestoreBookkeeping(solution);
  solution->pending_exact_from = ChainSolution::kNoExactSteps;
  state_ = AfterSolve();
}

void UpdateTransaction::BeginMarginalization(const LinearPrior& prior, ChainProblem* problem) {
  old_prior_ = problem->prior();
  old_has_prior_ = problem->has_prior();
  leaving_ = problem->PopOldest();
  problem->SetPrior(prior);
  SaveSampleStates(*problem, &staying_flags_);
}

void UpdateTransaction::RollbackMarginalization(ChainProblem* problem) {
  RestoreSampleStates(staying_flags_, problem);
  problem->RestorePrior(old_prior_, old_has_prior_);
  problem->PushOldest(std::move(leaving_));
}

void CommitFullSolve(const ChainProblem& problem, bool factorized_as_linearized, bool with_unary,
                     GaussNewtonWorkspace* workspace, ChainSolution* solution,
                     UpdateTransaction* transaction) {
  std::swap(solution->linear.system, workspace->linear.system);
  std::swap(solution->linear.factorization, workspace->linear.factorization);
  // Factorized as linearized, the system at hand is not these states'.
  if (factorized_as_linearized) solution->linear.system = BlockTridiagonalSystem();
  if (with_unary) {
    std::swap(solution->linear.unary, workspace->linear.unary);
    solution->unary_state = UnaryTermsState::kCurrent;
    solution->motion_version = problem.motion_version();
  }
  solution->factorization_state = FactorizationState::kAtStates;
  solution->pending_exact_from = ChainSolution::kNoExactSteps;
  solution->covariance_cache_valid = false;
  transaction->CommitFullSolve(with_unary);
}

}  // namespace internal
}  // namespace cradle
