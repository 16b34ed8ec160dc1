// Internal: the full Gauss-Newton solve of a chain's problem
// (chain_problem.h), with step halving and an active set for the link ends.
// Every solve of the batch mode, and the window's while it fills or where
// the incremental smoother (incremental_smoother.h) cannot go.
//
//   repeat up to max_iterations:
//     H dx = -g           normal equations at the states, block tridiagonal
//     stop when -1/2 g.dx <= function_tolerance * cost or |dx| < step_tolerance
//     x <- x + f dx       the largest f in 1, 1/2, ..., 1/4096 that does not
//                         raise the cost, l projected onto [0, a]
//
// A length at a bound whose unconstrained step would leave [0, a] is held
// there: its row and column of H become unit ones with zero gradient, so the
// step leaves it and its covariance is that of the problem constrained to
// the bound.
#ifndef CRADLE_SRC_GAUSS_NEWTON_H_
#define CRADLE_SRC_GAUSS_NEWTON_H_

#include <string>
#include <vector>

#include "solver/block_tridiagonal.h"
#include "solver/chain_problem.h"
#include "solver/chain_solution.h"
#include "util/ring_deque.h"

namespace cradle {
namespace internal {

// Whether some sample's length is at (or beyond) one of its bounds.
bool AnyLengthAtBound(const ChainProblem& problem);
// Holds the lengths flagged at_bound: their rows and columns become unit
// ones with zero gradient.
void ApplyActiveBounds(const ChainProblem& problem, BlockTridiagonalSystem* system);
// Factorizes `system` and solves for the step, holding at its bound each
// length there whose unconstrained step leaves [0, a] (the active set; sets
// the samples' at_bound and modifies `system` accordingly).
bool FactorizeWithBounds(ChainProblem* problem, BlockTridiagonalSystem* system,
                         BlockTridiagonalFactorization* factorization,
                         std::vector<StateVector>* step, std::string* error);

// Where a full solve works: its normal equations, their factorization and
// unary terms, and the gradient of a linearization that factorized as it
// went. Kept from solve to solve (their storage), and, once a solve has
// been committed (chain.h), holding what it replaced.
struct GaussNewtonWorkspace {
  LinearizedChain linear;
  RingDeque<StateVector> streamed_gradient;
};

class GaussNewtonSolver {
 public:
  // `collect_unary`: also keep each sample's unary terms (what the
  // incremental smoother extends). `keep_normal_equations`: store the normal
  // equations (what marginalization reads); without them, each block is
  // factorized as soon as it is linearized, a pass over memory less per
  // iteration, except where a length is at a bound (the active set needs
  // them).
  GaussNewtonSolver(ChainProblem* problem, GaussNewtonWorkspace* workspace, bool collect_unary,
                    bool keep_normal_equations)
      : problem_(*problem),
        workspace_(*workspace),
        collect_unary_(collect_unary),
        keep_normal_equations_(keep_normal_equations) {}

  // Up to `max_iterations` checked steps from the samples' states. On
  // success the workspace holds the normal equations (unless
  // factorized_as_linearized()) and the factorization at the solution; on
  // failure the samples' states and flags are left where the solve stopped,
  // for the caller to restore.
  bool Solve(int max_iterations, ChainSolveResult* result, std::string* error);

  // Whether the last linearization factorized as it went, without storing
  // the normal equations: the workspace's system is then not the solution's.
  bool factorized_as_linearized() const { return factorized_as_linearized_; }

 private:
  // The linearization at the current states, returning the cost: into the
  // workspace's system, or, without kept normal equations and with no
  // length at a bound, straight into its factorization.
  double Linearize();
  // The step from that linearization; false when H is not positive definite.
  bool Step(std::vector<StateVector>* step, std::string* error);
  // Step halving from the states (saved in `accepted`): the largest
  // fraction of `step` in 1, 1/2, ..., 1/4096 that does not raise `cost`,
  // projected onto 0 <= l <= a (kDescended, with `cost` updated); else the
  // states and their factorization are put back (kNoDescent).
  enum class LineSearchOutcome { kDescended, kNoDescent, kFailed };
  LineSearchOutcome LineSearch(const std::vector<StateVector>& step,
                               std::vector<StateVector>* accepted, double* cost,
                               std::string* error);

  ChainProblem& problem_;
  GaussNewtonWorkspace& workspace_;
  bool collect_unary_;
  bool keep_normal_equations_;
  bool factorized_as_linearized_ = false;
  // A linearization that factorized as it went: whether every block
  // factorized, else why not.
  bool streamed_factorization_ok_ = false;
  std::string streamed_factorization_error_;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_GAUSS_NEWTON_H_
