#include "solver/chain.h"

#include <utility>

#include "solver/marginalization.h"
#include "solver/sample_start.h"
#include "solver/solver_faults.h"

namespace cradle {
namespace internal {
namespace {

// The covariance of the constrained problem: a length held at its bound is
// known exactly (its unit row and column decouple it).
void ZeroHeldEntries(const ChainSample& s, StateMatrix* covariance) {
  for (int i = 0; i < 2; ++i) {
    if (s.at_bound[i]) (*covariance)(StateIndex::kL + i, StateIndex::kL + i) = 0.0;
  }
}

}  // namespace

bool SolveInTransaction(int max_iterations, bool with_unary, bool keep_normal_equations,
                        ChainProblem* problem, ChainSolution* solution,
                        GaussNewtonWorkspace* workspace, UpdateTransaction* transaction,
                        ChainSolveResult* result, std::string* error) {
  transaction->BeginFullSolve(*problem, solution);
  GaussNewtonSolver solver(problem, workspace, with_unary, keep_normal_equations);
  if (!solver.Solve(max_iterations, result, error)) {
    transaction->Rollback(problem, solution);
    return false;
  }
  CommitFullSolve(*problem, solver.factorized_as_linearized(), with_unary, workspace, solution,
                  transaction);
  return true;
}

IncrementalOutcome UpdateInTransaction(const IncrementalSettings& settings, ChainProblem* problem,
                                       ChainSolution* solution, UpdateTransaction* transaction,
                                       ChainSolveResult* result, std::string* error) {
  transaction->BeginIncremental(*problem, solution);
  const IncrementalOutcome outcome =
      UpdateIncrementally(settings, problem, solution, transaction, result, error);
  if (outcome == IncrementalOutcome::kSolved) {
    transaction->CommitIncremental();
  } else {
    transaction->Rollback(problem, solution);
  }
  return outcome;
}

Chain::Chain(const Model& model, const EstimatorOptions& options) : problem_(model, options) {}

std::vector<StateVector> Chain::states() const {
  std::vector<StateVector> x;
  x.reserve(problem_.size());
  for (const ChainSample& s : problem_.samples()) x.push_back(s.x);
  return x;
}

void Chain::SetMotionPrior(const MotionPrior& prior) {
  // Every sample's reading terms (their std) or acceleration hold (the
  // model) changed: the stored unary terms are stale, so the next solve
  // relinearizes in full.
  transaction_.BeforeMotionPriorChange(problem_, prior);
  if (problem_.SetMotionPrior(prior)) solution_.unary_state = UnaryTermsState::kStale;
}

void Chain::RestartAngle(int j, double reading) {
  const std::size_t n = problem_.size();
  if (n == 0) return;
  transaction_.BeforeRestart(problem_);
  const double shift = reading - Estimate(n - 1)(StateIndex::kTheta + j);
  std::vector<StateVector> x(n);
  for (std::size_t k = 0; k < n; ++k) x[k] = Estimate(k);  // with the pending steps
  for (std::size_t k = 0; k < n; ++k) {
    ChainSample& s = problem_.sample(k);
    x[k](StateIndex::kTheta + j) += shift;
    s.x = WithClosedLinkLengths(problem_.model(), x[k], s.arm_offset);
    problem_.ClampToBounds(&s.x);
  }
  // The states now hold the pending steps: none is left to add (a rollback
  // recomputes them from the factorization it puts back).
  if (pending_steps()) {
    solution_.pending_step.assign(n, StateVector::Zero());
    solution_.pending_exact_from = 0;
  }
  problem_.RestartAngle(j);
  solution_.unary_state = UnaryTermsState::kStale;
}

void Chain::set_incremental(bool incremental) {
  incremental_ = incremental;
  if (!incremental_) solution_.linear.unary = RingDeque<UnaryTerms>();  // its storage too
  solution_.unary_state = UnaryTermsState::kStale;
}

bool Chain::Solve(ChainSolveResult* result, std::string* error) {
  return Solve(problem_.options().solver.max_iterations, result, error);
}

bool Chain::Solve(int max_iterations, ChainSolveResult* result, std::string* error) {
  return SolveInTransaction(max_iterations, incremental_, keep_normal_equations_, &problem_,
                            &solution_, &workspace_, &transaction_, result, error);
}

void Chain::RevertSolve() { transaction_.Revert(&problem_, &solution_, &workspace_); }

bool Chain::SolveIncremental(const IncrementalSettings& settings, ChainSolveResult* result,
                             std::string* error) {
  const int max_iterations = settings.max_iterations;
  if (!incremental_ || !CanUpdateIncrementally(problem_, solution_)) {
    return Solve(max_iterations, result, error);
  }
  *result = ChainSolveResult();
  switch (UpdateInTransaction(settings, &problem_, &solution_, &transaction_, result, error)) {
    case IncrementalOutcome::kSolved:
      return true;
    case IncrementalOutcome::kFailed:
      return false;
    case IncrementalOutcome::kNeedsFullSolve:
      // Outside the region the update is built for, the full solve decides
      // (and leaves the chain as it was if it fails).
      return Solve(max_iterations, result, error);
  }
  return false;
}

StateVector Chain::Estimate(std::size_t i) const {
  if (!pending_steps()) return problem_.sample(i).x;
  return EstimateWithPendingStep(problem_, solution_, i);
}

StateMatrix Chain::NewestCovariance() const {
  StateMatrix covariance = solution_.linear.factorization.LastCovariance();
  ZeroHeldEntries(problem_.samples().back(), &covariance);
  return covariance;
}

StateMatrix Chain::Covariance(std::size_t i) const {
  if (i + 1 == problem_.size()) return NewestCovariance();
  if (!solution_.covariance_cache_valid) {
    std::vector<StateMatrix> all;
    solution_.linear.factorization.MarginalCovariances(&all);
    solution_.covariance_cache.assign(all.begin(), all.end());
    solution_.covariance_cache_valid = true;
  }
  StateMatrix covariance = solution_.covariance_cache[i];
  ZeroHeldEntries(problem_.sample(i), &covariance);
  return covariance;
}

void Chain::VisitCovariances(const std::function<void(std::size_t, const StateMatrix&)>& visit,
                             std::size_t first) const {
  solution_.linear.factorization.VisitMarginalCovariances(
      [&](std::size_t k, const StateMatrix& sigma) {
        StateMatrix held = sigma;
        ZeroHeldEntries(problem_.sample(k), &held);
        visit(k, held);
      },
      first);
}

void Chain::AllCovariances(std::vector<StateMatrix>* covariances) const {
  solution_.linear.factorization.MarginalCovariances(covariances);
  for (std::size_t k = 0; k < covariances->size(); ++k) {
    ZeroHeldEntries(problem_.sample(k), &(*covariances)[k]);
  }
}

void Chain::ReleaseSolveMemory() {
  solution_.linear.system = BlockTridiagonalSystem();
  workspace_ = GaussNewtonWorkspace();
  transaction_ = UpdateTransaction();
  solution_.covariance_cache = RingDeque<StateMatrix>();
  solution_.covariance_cache_valid = false;
  // The chain can still report covariances; a new solve rebuilds the rest.
  solution_.unary_state = UnaryTermsState::kStale;
}

bool Chain::MarginalizeOldest(std::string* error) {
  if (problem_.size() < 2) {
    *error = "cannot marginalize the only sample of the window";
    return false;
  }
  if (!factorized()) {
    *error = "cannot marginalize before the window is solved";
    return false;
  }
  if (solution_.linear.system.diagonal.size() != problem_.size()) {
    *error = "cannot marginalize: the chain keeps no normal equations";
    return false;
  }
  if (FaultFires(&ChainFaultsForTesting().fail_marginalization_in)) {
    *error = "cannot marginalize (forced by a test)";
    return false;
  }
  LinearPrior prior;
  StateMatrix pair_information_b;
  StateVector pair_gradient_b;
  if (!OldestSamplePrior(problem_, solution_.linear.system, &prior, &pair_information_b,
                         &pair_gradient_b, error)) {
    return false;
  }
  // With the next sample's lengths free, the factorization of what remains
  // is the old one without its first block; with one held, its coupling to
  // the oldest was cut in the factorization but not in the prior, so
  // factorize afresh.
  const ChainSample& next = problem_.sample(1);
  if (next.at_bound[0] || next.at_bound[1]) {
    if (!DropOldestRefactorizing(prior, error)) return false;
  } else {
    DropOldestKeepingFactorization(prior, pair_information_b, pair_gradient_b);
  }
  problem_.DropFirstPair();
  transaction_.Clear();
  return true;
}

bool Chain::DropOldestRefactorizing(const LinearPrior& prior, std::string* error) {
  // The factorization below sets the flags of the samples that stay; the
  // unary terms go to a buffer of their own: the workspace holds what
  // RevertSolve needs if the caller undoes the solve.
  transaction_.BeginMarginalization(prior, &problem_);
  LinearizedChain refactored;
  problem_.Linearize(&refactored.system, incremental_ ? &refactored.unary : nullptr);
  std::vector<StateVector> step;
  if (!FactorizeWithBounds(&problem_, &refactored.system, &refactored.factorization, &step,
                           error)) {
    transaction_.RollbackMarginalization(&problem_);
    return false;
  }
  std::swap(solution_.linear.system, refactored.system);
  std::swap(solution_.linear.factorization, refactored.factorization);
  if (incremental_) std::swap(solution_.linear.unary, refactored.unary);
  solution_.covariance_cache_valid = false;
  solution_.pending_exact_from = ChainSolution::kNoExactSteps;
  return true;
}

void Chain::DropOldestKeepingFactorization(const LinearPrior& prior,
                                           const StateMatrix& pair_information_b,
                                           const StateVector& pair_gradient_b) {
  problem_.SetPrior(prior);
  problem_.PopOldest();
  RingDeque<UnaryTerms>& unary = solution_.linear.unary;
  if (!unary.empty()) unary.pop_front();
  // The new first block's cost: its pair left with the sample, the prior came.
  if (!unary.empty()) unary[0].block_cost = problem_.BlockCost(0, unary);
  if (solution_.pending_exact_from != ChainSolution::kNoExactSteps) {
    solution_.pending_step.pop_front();
    if (solution_.pending_exact_from > 0) --solution_.pending_exact_from;
  }
  solution_.linear.factorization.DropFirst();
  BlockTridiagonalSystem& system = solution_.linear.system;
  system.diagonal.pop_front();
  system.gradient.pop_front();
  if (!system.upper.empty()) system.upper.pop_front();
  // The new first block: the pair with the sample that left is now inside
  // the prior (what the factorization's S_1 already was).
  system.diagonal[0] += prior.information - pair_information_b;
  system.gradient[0] += prior.gradient - pair_gradient_b;
  if (solution_.covariance_cache_valid) solution_.covariance_cache.pop_front();
}

}  // namespace internal
}  // namespace cradle
