#include "solver/incremental_smoother.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "cradle/kinematics.h"
#include "solver/solver_faults.h"

namespace cradle {
namespace internal {
namespace {

// The newest samples, checked at every update; the others every
// relinearize_skip-th. They move most, and their steps need a short back
// substitution only.
constexpr std::size_t kRecentSamples = 8;

// One incremental update (UpdateIncrementally), in its steps.
class IncrementalUpdate {
 public:
  IncrementalUpdate(const IncrementalSettings& settings, ChainProblem* problem,
                    ChainSolution* solution, UpdateTransaction* undo, ChainSolveResult* result,
                    std::string* error)
      : settings_(settings),
        problem_(*problem),
        solution_(*solution),
        linear_(solution->linear),
        undo_(*undo),
        result_(*result),
        error_(error),
        n_(problem->size()),
        delta_(solution->step_scratch) {
    // Only the entries SolveTail writes are read.
    delta_.resize(n_);
  }

  IncrementalOutcome Run() {
    const std::size_t first = FirstChangedBlock();
    if (!Extend(first)) return IncrementalOutcome::kFailed;
    result_.termination = SolveTermination::kIterationLimit;
    // Every relinearize_skip-th update checks the deeper samples, or the
    // next one where that one re-eliminates retuned pairs already: the two
    // together would be the slowest update.
    const bool due = settings_.relinearize_skip <= 1 ||
                     (solution_.incremental_updates - solution_.deferred_checks) %
                             settings_.relinearize_skip == 0;
    const bool retuned = first_pair_block_ + 2 < n_;
    const bool check_all = due && !retuned;
    if (due && retuned) ++solution_.deferred_checks;
    const std::size_t reachable =
        settings_.max_relinearized_depth > 0
            ? std::min(n_, static_cast<std::size_t>(settings_.max_relinearized_depth))
            : n_;
    const std::size_t checked = std::min(reachable, check_all ? n_ : kRecentSamples);
    bool delta_current = false;  // delta_ is the current factorization's
    for (int iteration = 0; iteration < settings_.max_iterations; ++iteration) {
      linear_.factorization.SolveTail(checked, &delta_);
      delta_current = true;
      ++result_.iterations;
      const std::vector<std::size_t> moved = MovedSamples(checked);
      // The oldest sample it may relinearize has moved: older ones may have
      // too, and keep their point (reported).
      if (check_all && checked < n_ && !moved.empty() && moved.front() == n_ - checked) {
        result_.depth_limited = true;
      }
      if (moved.empty()) {
        result_.termination = SolveTermination::kConverged;
        break;
      }
      const IncrementalOutcome outcome = Relinearize(moved);
      if (outcome != IncrementalOutcome::kSolved) return outcome;
      delta_current = false;
    }
    return Finish(first, checked, delta_current);
  }

 private:
  // The first block the update changes: the new sample's pair with the
  // previous one, an older sample whose eq. 17 was rebuilt with a new arm
  // offset rate, or the first of the pairs a new motion PSD rebuilt
  // (constant blocks: no relinearization, but forward elimination from
  // there; the online window's retunes reach the newest samples only).
  std::size_t FirstChangedBlock() {
    std::size_t first = n_ - 2;
    if (solution_.motion_version != problem_.motion_version()) {
      const double t_from = problem_.PairsChangedSince(solution_.motion_version);
      std::size_t k = n_ - 1;  // the oldest sample whose pair changed
      while (k > 0 && problem_.sample(k - 1).t >= t_from) --k;
      first = std::min(first, k == 0 ? std::size_t{0} : k - 1);
    }
    first_pair_block_ = first;
    auto s = problem_.samples().begin();
    auto u = linear_.unary.begin();
    for (std::size_t k = 0; k < first; ++k, ++s, ++u) {
      if (u->arm_offset_dot != s->arm_offset_dot) return k;
    }
    return first;
  }

  // Block k of the normal equations from the stored unary terms.
  void AssembleBlock(std::size_t k, ChainProblem::PairResidual* pair) {
    linear_.unary[k].block_cost =
        problem_.AssembleBlock(k, linear_.unary, &linear_.system, pair);
  }

  // The new sample's unary terms (and those of the samples whose eq. 17
  // changed), the blocks from `first` on, and their forward elimination.
  bool Extend(std::size_t first) {
    undo_.SaveFrom(first, problem_, solution_);
    linear_.unary.resize(n_);
    for (std::size_t k = first; k < n_; ++k) {
      if (k + 1 == n_ || linear_.unary[k].arm_offset_dot != problem_.sample(k).arm_offset_dot) {
        problem_.LinearizeUnary(&problem_.sample(k), &linear_.unary[k]);
      }
    }
    linear_.system.diagonal.resize(n_);
    linear_.system.gradient.resize(n_);
    linear_.system.upper.resize(n_ - 1);
    ChainProblem::PairResidual pair;
    for (std::size_t k = first; k < n_; ++k) AssembleBlock(k, &pair);
    if (FactorizationFailureForced(error_)) return false;
    return linear_.factorization.FactorizeFrom(linear_.system, first, error_);
  }

  // The checked samples whose estimate moved more than the threshold (in
  // sigmas of the newest sample) from their linearization point: their
  // unary terms were built at the wrong point. Only the entries that a
  // nonlinear term depends on count (theta, theta_dot, l, l_dot: eqs. 11 and
  // 17, and the readings' Huber weights); in the slips and the accelerations
  // every term is linear, so a step there is exact without relinearizing.
  std::vector<std::size_t> MovedSamples(std::size_t checked) const {
    constexpr int kNonlinear = ClosureResidual::kSpan;
    const StateVector newest_variances = linear_.factorization.LastVariances();
    const Eigen::Matrix<double, kNonlinear, 1> threshold =
        settings_.relinearize_threshold *
        newest_variances.head<kNonlinear>().cwiseMax(0.0).cwiseSqrt();
    std::vector<std::size_t> moved;
    for (std::size_t k = n_ - checked; k < n_; ++k) {
      if (((delta_[k].head<kNonlinear>().cwiseAbs() - threshold).array() > 0.0).any()) {
        moved.push_back(k);
      }
    }
    return moved;
  }

  // Moves the samples `moved` (oldest first) to their estimates,
  // relinearizes them and reruns forward elimination from the oldest.
  IncrementalOutcome Relinearize(const std::vector<std::size_t>& moved) {
    const std::size_t oldest = moved.front();
    const std::size_t from = oldest == 0 ? 0 : oldest - 1;
    undo_.SaveFrom(from, problem_, solution_);
    std::size_t first_new_block = n_;
    std::vector<bool> assemble(n_, false);
    for (const std::size_t k : moved) {
      ChainSample& s = problem_.sample(k);
      s.x += delta_[k];
      if (!InIncrementalRegion(problem_.model(), s, s.x)) {
        return IncrementalOutcome::kNeedsFullSolve;
      }
      problem_.LinearizeUnary(&s, &linear_.unary[k]);
      first_new_block = std::min(first_new_block, k);
      ++result_.relinearized;
      for (std::size_t b = k == 0 ? 0 : k - 1; b <= k + 1 && b < n_; ++b) assemble[b] = true;
    }
    ChainProblem::PairResidual pair;  // the states have moved; they stay so meanwhile
    for (std::size_t k = from; k < n_; ++k) {
      if (assemble[k]) AssembleBlock(k, &pair);
    }
    if (FactorizationFailureForced(error_)) return IncrementalOutcome::kFailed;
    linear_.factorization.ForwardFrom(linear_.system, from);
    if (first_new_block < n_ &&
        !linear_.factorization.FactorizeFrom(linear_.system, first_new_block, error_)) {
      return IncrementalOutcome::kFailed;
    }
    return IncrementalOutcome::kSolved;
  }

  // The estimates (linearization point plus pending step) must stay in the
  // incremental region; where one does not, the active set of the full
  // solve decides. Checked for the samples whose steps this update computes
  // (the newest, or all of them every relinearize_skip-th update): with the
  // factorization redone only over those, an older sample's step moves by
  // less than the relinearization threshold between checks, far less than
  // the region's margins. The other steps are back-substituted when an
  // estimate is asked for (EstimateWithPendingStep). Where the
  // factorization was redone from before the checked samples (a new motion
  // PSD or arm offset rate), every step may have moved: all are checked
  // against the region then; where only the newest pairs were rebuilt (a
  // retune online), the samples from the first of them.
  IncrementalOutcome Finish(std::size_t first, std::size_t checked, bool delta_current) {
    const bool arm_offset_rate_early = first < first_pair_block_ && first + kRecentSamples < n_;
    const std::size_t in_region = arm_offset_rate_early ? n_ : std::max(checked, n_ - first);
    if (!delta_current || in_region > checked) linear_.factorization.SolveTail(in_region, &delta_);
    for (std::size_t k = n_ - in_region; k < n_; ++k) {
      if (!InIncrementalRegion(problem_.model(), problem_.sample(k),
                               problem_.sample(k).x + delta_[k])) {
        return IncrementalOutcome::kNeedsFullSolve;
      }
    }
    // The exact steps only: the others are completed when asked for.
    solution_.pending_exact_from = n_ - in_region;
    solution_.pending_step.resize(n_);
    for (std::size_t k = solution_.pending_exact_from; k < n_; ++k) {
      solution_.pending_step[k] = delta_[k];
    }
    double cost = 0.0;
    for (const UnaryTerms& u : linear_.unary) cost += u.block_cost;
    result_.initial_cost = result_.final_cost = cost;
    result_.incremental = true;
    solution_.motion_version = problem_.motion_version();
    solution_.factorization_state = FactorizationState::kAtLinearizationPoints;
    ++solution_.incremental_updates;
    return IncrementalOutcome::kSolved;
  }

  const IncrementalSettings& settings_;
  ChainProblem& problem_;
  ChainSolution& solution_;
  LinearizedChain& linear_;
  UpdateTransaction& undo_;
  ChainSolveResult& result_;
  std::string* error_;
  const std::size_t n_;
  std::vector<StateVector>& delta_;  // the pending steps
  std::size_t first_pair_block_ = 0;  // the first block whose pairs changed
};

}  // namespace

bool CanUpdateIncrementally(const ChainProblem& problem, const ChainSolution& solution) {
  const std::size_t n = problem.size();
  const LinearizedChain& linear = solution.linear;
  const bool can = solution.unary_state == UnaryTermsState::kCurrent &&
                   solution.factorization_state != FactorizationState::kNone && n >= 2 &&
                   linear.factorization.size() + 1 == n &&
                   linear.system.diagonal.size() + 1 == n && linear.unary.size() + 1 == n;
  if (!can) return false;
  // After an incremental update every sample is in the region (it checks
  // each point it moves): only the new sample is to check then, so that the
  // check costs O(1), not O(window).
  const std::size_t from =
      solution.factorization_state == FactorizationState::kAtLinearizationPoints ? n - 1 : 0;
  for (std::size_t k = from; k < n; ++k) {
    if (!InIncrementalRegion(problem.model(), problem.sample(k), problem.sample(k).x)) {
      return false;
    }
  }
  return true;
}

IncrementalOutcome UpdateIncrementally(const IncrementalSettings& settings, ChainProblem* problem,
                                       ChainSolution* solution, UpdateTransaction* undo,
                                       ChainSolveResult* result, std::string* error) {
  return IncrementalUpdate(settings, problem, solution, undo, result, error).Run();
}

bool InIncrementalRegion(const Model& model, const ChainSample& s, const StateVector& x) {
  constexpr double kLinkEndMargin = 0.01;   // of the link length
  constexpr double kSingularMargin = 10.0;  // times min_abs_sin
  for (int i = 0; i < 2; ++i) {
    const double l = x(StateIndex::kL + i), a = model.link_lengths(i);
    if (s.at_bound[i] || !(l > kLinkEndMargin * a && l < (1.0 - kLinkEndMargin) * a)) return false;
  }
  return std::abs(ConstraintDeterminant(x(StateIndex::kTheta), x(StateIndex::kTheta + 1))) >=
         kSingularMargin * model.min_abs_sin;
}

StateVector EstimateWithPendingStep(const ChainProblem& problem, const ChainSolution& solution,
                                    std::size_t i) {
  if (i < solution.pending_exact_from) {
    std::vector<StateVector> delta;
    solution.linear.factorization.Solve(&delta);
    solution.pending_step.assign(delta.begin(), delta.end());
    solution.pending_exact_from = 0;
  }
  return problem.sample(i).x + solution.pending_step[i];
}

}  // namespace internal
}  // namespace cradle
