#include "solver/gauss_newton.h"

#include <algorithm>
#include <cmath>

#include "solver/solver_faults.h"

namespace cradle {
namespace internal {
namespace {

bool Factorize(const BlockTridiagonalSystem& system, BlockTridiagonalFactorization* factorization,
               std::string* error) {
  if (FactorizationFailureForced(error)) return false;
  return factorization->Factorize(system, error);
}

}  // namespace

bool AnyLengthAtBound(const ChainProblem& problem) {
  for (const ChainSample& s : problem.samples()) {
    for (int i = 0; i < 2; ++i) {
      const double l = s.x(StateIndex::kL + i);
      if (l <= 0.0 || l >= problem.model().link_lengths(i)) return true;
    }
  }
  return false;
}

void ApplyActiveBounds(const ChainProblem& problem, BlockTridiagonalSystem* system) {
  const std::size_t n = problem.size();
  for (std::size_t k = 0; k < n; ++k) {
    const ChainSample& s = problem.sample(k);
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

bool FactorizeWithBounds(ChainProblem* problem, BlockTridiagonalSystem* system,
                         BlockTridiagonalFactorization* factorization,
                         std::vector<StateVector>* step, std::string* error) {
  for (ChainSample& s : problem->samples()) s.at_bound = {false, false};
  const bool any_at_bound = AnyLengthAtBound(*problem);
  if (!Factorize(*system, factorization, error)) return false;
  factorization->Solve(step);
  if (!any_at_bound) return true;
  // A length at a bound is held there when the unconstrained step would
  // take it out of [0, a] (the sign of the step, not of the gradient: in
  // this coupled problem the other states' moves decide where l goes).
  bool any_held = false;
  for (std::size_t k = 0; k < problem->size(); ++k) {
    ChainSample& s = problem->sample(k);
    for (int i = 0; i < 2; ++i) {
      const int e = StateIndex::kL + i;
      const double l = s.x(e), dl = (*step)[k](e);
      s.at_bound[i] = (l <= 0.0 && dl < 0.0) || (l >= problem->model().link_lengths(i) && dl > 0.0);
      any_held = any_held || s.at_bound[i];
    }
  }
  if (!any_held) return true;
  ApplyActiveBounds(*problem, system);
  if (!Factorize(*system, factorization, error)) return false;
  factorization->Solve(step);
  return true;
}

double GaussNewtonSolver::Linearize() {
  LinearizedChain& linear = workspace_.linear;
  RingDeque<UnaryTerms>* unary = collect_unary_ ? &linear.unary : nullptr;
  factorized_as_linearized_ = !keep_normal_equations_ && !collect_unary_ && !AnyLengthAtBound(problem_);
  if (!factorized_as_linearized_) return problem_.Linearize(&linear.system, unary);
  const std::size_t n = problem_.size();
  linear.factorization.Resize(n);
  workspace_.streamed_gradient.resize(n);
  streamed_factorization_ok_ = true;
  return problem_.LinearizeBlocks([this](std::size_t k, const StateMatrix& diagonal,
                                         const StateMatrix* upper, const StateVector& gradient) {
    workspace_.streamed_gradient[k] = gradient;
    // After a failed block the cost is still wanted (the line search may
    // reject this point); the factorization is not.
    if (!streamed_factorization_ok_) return;
    streamed_factorization_ok_ = workspace_.linear.factorization.FactorizeBlock(
        k, diagonal, upper, gradient, &streamed_factorization_error_);
  });
}

bool GaussNewtonSolver::Step(std::vector<StateVector>* step, std::string* error) {
  LinearizedChain& linear = workspace_.linear;
  if (!factorized_as_linearized_) {
    return FactorizeWithBounds(&problem_, &linear.system, &linear.factorization, step, error);
  }
  if (FactorizationFailureForced(error)) return false;
  if (!streamed_factorization_ok_) {
    *error = streamed_factorization_error_;
    return false;
  }
  // No length is at a bound (Linearize checked): no active set.
  for (ChainSample& s : problem_.samples()) s.at_bound = {false, false};
  linear.factorization.Solve(step);
  return true;
}

GaussNewtonSolver::LineSearchOutcome GaussNewtonSolver::LineSearch(
    const std::vector<StateVector>& step, std::vector<StateVector>* accepted, double* cost,
    std::string* error) {
  const std::size_t n = problem_.size();
  for (std::size_t k = 0; k < n; ++k) (*accepted)[k] = problem_.sample(k).x;
  // Whether a trial point was factorized as it was linearized, over the
  // factorization at hand.
  bool trial_factorized = false;
  const bool reject_every_step = FaultFires(&ChainFaultsForTesting().reject_every_step_in);
  for (double fraction = 1.0; fraction > 1.0 / 4096.0; fraction *= 0.5) {
    for (std::size_t k = 0; k < n; ++k) {
      problem_.sample(k).x = (*accepted)[k] + fraction * step[k];
      problem_.ClampToBounds(&problem_.sample(k).x);
    }
    const double new_cost = Linearize();
    trial_factorized = trial_factorized || factorized_as_linearized_;
    if (new_cost <= *cost && !reject_every_step) {
      *cost = new_cost;
      return LineSearchOutcome::kDescended;
    }
  }
  // Back to the states this iteration started from, whose normal
  // equations the factorization at hand still is, or is again: factorized
  // as linearized, or (where a length at a bound that the step left made
  // the iteration store them, but a trial inside the bounds did not) from
  // the same system with the same active set. The same arithmetic on the
  // same states: a factorization that succeeded, to the bit.
  for (std::size_t k = 0; k < n; ++k) problem_.sample(k).x = (*accepted)[k];
  Linearize();
  if (!factorized_as_linearized_) {
    ApplyActiveBounds(problem_, &workspace_.linear.system);
    if (trial_factorized &&
        !workspace_.linear.factorization.Factorize(workspace_.linear.system, error)) {
      return LineSearchOutcome::kFailed;
    }
  }
  return LineSearchOutcome::kNoDescent;
}

bool GaussNewtonSolver::Solve(int max_iterations, ChainSolveResult* result, std::string* error) {
  *result = ChainSolveResult();
  const EstimatorOptions& options = problem_.options();
  const std::size_t n = problem_.size();
  double cost = Linearize();
  result->initial_cost = cost;
  result->termination = SolveTermination::kIterationLimit;
  bool factorized_here = false;
  std::vector<StateVector> step;
  std::vector<StateVector> accepted(n);
  for (int iteration = 0; iteration < max_iterations && n > 0; ++iteration) {
    if (!Step(&step, error)) return false;
    factorized_here = true;
    ++result->iterations;
    const RingDeque<StateVector>& gradient =
        factorized_as_linearized_ ? workspace_.streamed_gradient : workspace_.linear.system.gradient;
    double max_step = 0.0, predicted_decrease = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      max_step = std::max(max_step, step[k].cwiseAbs().maxCoeff());
      // Gauss-Newton model: with H dx = -g the decrease is -1/2 g . dx.
      predicted_decrease -= 0.5 * gradient[k].dot(step[k]);
    }
    if (!std::isfinite(max_step)) {
      *error = "the Gauss-Newton step is not finite";
      return false;
    }
    if (max_step < options.solver.step_tolerance ||
        predicted_decrease <= options.solver.function_tolerance * std::max(cost, 1e-300)) {
      // Nothing worth taking: the factorization at hand is the solution's.
      result->termination = SolveTermination::kConverged;
      break;
    }
    const LineSearchOutcome outcome = LineSearch(step, &accepted, &cost, error);
    if (outcome == LineSearchOutcome::kFailed) return false;
    if (outcome == LineSearchOutcome::kDescended) {
      factorized_here = false;
      continue;
    }
    result->termination = SolveTermination::kNoDescent;
    break;
  }
  if (!factorized_here && !Step(&step, error)) return false;
  result->final_cost = cost;
  for (const ChainSample& s : problem_.samples()) {
    result->bounds_active += s.at_bound[0] + s.at_bound[1];
  }
  return true;
}

}  // namespace internal
}  // namespace cradle
