// Internal: the one way a chain (chain.h) undoes a solve. A solve opens it
// (Begin*), a failed solve rolls it back (Rollback), a successful one
// commits it (Commit*), and a caller whose next step failed undoes the
// committed solve once (Revert). A marginalization makes it stale (Clear):
// what it saved refers to a sample that has left.
//
// A full solve works in the Gauss-Newton workspace and swaps its result in:
// undoing it swaps back and puts back the samples' states. An incremental
// solve changes the blocks from some sample on in place: it saves them here
// (SaveFrom) before it changes them, extending the saved tail as it reaches
// further back, and undoing it copies them back.
#ifndef CRADLE_SRC_CHAIN_UNDO_H_
#define CRADLE_SRC_CHAIN_UNDO_H_

#include <array>
#include <cstdint>
#include <vector>

#include "block_tridiagonal.h"
#include "chain_problem.h"
#include "chain_solution.h"
#include "gauss_newton.h"

namespace cradle {
namespace internal {

// What a solve changes in a sample: its state and the flags it sets.
struct SampleSolveState {
  StateVector x;
  std::array<bool, 2> outlier;
  std::array<bool, 2> at_bound;
};
void SaveSampleStates(const ChainProblem& problem, std::vector<SampleSolveState>* saved);
void RestoreSampleStates(const std::vector<SampleSolveState>& saved, ChainProblem* problem);

class ChainUndo {
 public:
  enum class State {
    kNothing,                // nothing to undo: no solve since the last Clear
    kFullSolveOpen,          // a full solve is running
    kFullSolveCommitted,     // the workspace holds what the last full solve replaced
    kIncrementalOpen,        // an incremental solve is running
    kIncrementalCommitted,   // the blocks the last incremental solve changed are saved
  };
  State state() const { return state_; }

  // A full solve starts: saves the samples' states and the solution's
  // bookkeeping (taking its covariance cache).
  void BeginFullSolve(const ChainProblem& problem, ChainSolution* solution);
  // It succeeded and swapped its linearization in from the workspace (and
  // its unary terms, when `swapped_unary`).
  void CommitFullSolve(bool swapped_unary) {
    swapped_unary_ = swapped_unary;
    state_ = State::kFullSolveCommitted;
  }

  // An incremental solve of a chain whose newest sample is new starts.
  void BeginIncremental(const ChainProblem& problem, ChainSolution* solution);
  // Saves the blocks from `from` on (the normal equations, unary terms,
  // states, outlier flags and factorization) before the solve changes them;
  // a no-op for blocks already saved.
  void SaveFrom(std::size_t from, const ChainProblem& problem, const ChainSolution& solution);
  void CommitIncremental() { state_ = State::kIncrementalCommitted; }

  // Undoes an open solve (it failed): the chain is as before it began.
  void Rollback(ChainProblem* problem, ChainSolution* solution);
  // Undoes the last committed solve, once; `workspace`: where a full solve
  // left what it replaced. A no-op when there is nothing to undo.
  void Revert(ChainProblem* problem, ChainSolution* solution, GaussNewtonWorkspace* workspace);

  // Forgets what was saved (keeping the buffers' capacity).
  void Clear() { state_ = State::kNothing; }

 private:
  // Puts back the blocks SaveFrom saved.
  void RestoreTail(ChainProblem* problem, ChainSolution* solution);
  // Saves the solution's bookkeeping, taking its covariance cache (a solve
  // makes it stale), and puts them back.
  void SaveBookkeeping(ChainSolution* solution);
  void RestoreBookkeeping(ChainSolution* solution);
  void ClearTail();

  State state_ = State::kNothing;
  // The solution's bookkeeping when the solve began.
  FactorizationState factorization_state_ = FactorizationState::kNone;
  UnaryTermsState unary_state_ = UnaryTermsState::kStale;
  std::uint64_t motion_version_ = 0;
  long incremental_updates_ = 0;
  bool covariance_cache_valid_ = false;
  RingDeque<StateMatrix> covariance_cache_;
  // A full solve: every sample's state when it began, and whether it
  // swapped the unary terms in too.
  std::vector<SampleSolveState> states_;
  bool swapped_unary_ = false;
  // An incremental solve: the samples before the one appended, and the
  // blocks from tail_from_ on (when tail_saved_), as they were.
  std::size_t old_size_ = 0;
  bool tail_saved_ = false;
  std::size_t tail_from_ = 0;
  std::vector<StateMatrix> diag_, upper_;
  std::vector<StateVector> grad_, x_;
  std::vector<UnaryTerms> unary_;
  std::vector<std::array<bool, 2>> outlier_;
  BlockTridiagonalFactorization::Tail factorization_;
};

// Commits a successful full solve of `problem` (GaussNewtonSolver::Solve
// into `workspace`): its linearization (and, when `with_unary`, its unary
// terms) swapped into `solution`, what it replaced left in `workspace` for
// ChainUndo::Revert. Without the normal equations (`factorized_as_linearized`)
// the solution keeps none.
void CommitFullSolve(const ChainProblem& problem, bool factorized_as_linearized, bool with_unary,
                     GaussNewtonWorkspace* workspace, ChainSolution* solution, ChainUndo* undo);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_CHAIN_UNDO_H_
