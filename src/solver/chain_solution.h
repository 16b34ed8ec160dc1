// Internal: what a solve of a chain (chain.h) leaves behind, and what it
// reports. The solvers (gauss_newton.h, incremental_smoother.h) write these;
// the update's transaction (update_transaction.h) saves and restores them.
#ifndef CRADLE_SRC_CHAIN_SOLUTION_H_
#define CRADLE_SRC_CHAIN_SOLUTION_H_

#include <cstddef>
#include <cstdint>

#include "cradle/estimator_options.h"
#include "solver/block_tridiagonal.h"
#include "solver/chain_problem.h"
#include "util/ring_deque.h"

namespace cradle {
namespace internal {

// What one solve did: the public SolveResult (estimator_options.h).
using ChainSolveResult = SolveResult;

// The normal equations at some states (with the active bounds applied), their
// factorization, and, for the incremental smoother, the unary terms each
// block was assembled from.
struct LinearizedChain {
  BlockTridiagonalSystem system;
  BlockTridiagonalFactorization factorization;
  RingDeque<UnaryTerms> unary;
};

// What the factorization a chain holds is of.
enum class FactorizationState {
  kNone,  // none: no solve yet
  // The normal equations at the samples' states (a full solve, or a
  // marginalization after one).
  kAtStates,
  // The normal equations at the samples' linearization points (sample.x),
  // with a pending step per sample (an incremental solve): each estimate is
  // its linearization point plus its pending step.
  kAtLinearizationPoints,
};

// Whether the stored unary terms (LinearizedChain::unary) are those of the
// samples' linearization points, so that an incremental update may extend
// the factorization instead of relinearizing everything.
enum class UnaryTermsState { kStale, kCurrent };

// A chain's solution: its linearization and factorization, the incremental
// bookkeeping, and the marginal covariances computed from it so far.
struct ChainSolution {
  LinearizedChain linear;
  FactorizationState factorization_state = FactorizationState::kNone;
  UnaryTermsState unary_state = UnaryTermsState::kStale;
  std::uint64_t motion_version = 0;  // of the motion prior `linear` was built with
  long incremental_updates = 0;      // successful incremental solves, for relinearize_skip
  long deferred_checks = 0;          // of them, checks moved to the next update

  // The pending steps (kAtLinearizationPoints): entries from
  // pending_exact_from on are exact (an update back-substitutes only the
  // samples it checks; an estimate of an older one completes the back
  // substitution); kNoExactSteps: none is.
  static constexpr std::size_t kNoExactSteps = static_cast<std::size_t>(-1);
  mutable RingDeque<StateVector> pending_step;
  mutable std::size_t pending_exact_from = kNoExactSteps;
  // The incremental update's steps while it runs (scratch, no state: kept
  // so that an update allocates nothing of the window's size).
  std::vector<StateVector> step_scratch;

  // Every sample's marginal covariance, filled on the first query after a
  // solve (the held bounds not yet zeroed).
  mutable RingDeque<StateMatrix> covariance_cache;
  mutable bool covariance_cache_valid = false;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_CHAIN_SOLUTION_H_
