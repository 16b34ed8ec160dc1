// Internal: where an update is undone. One transaction holds everything an
// update of the online / fixed-lag window (window_estimator.cc) or a solve
// of any chain (chain.h) may change, saved as it begins and put back when
// it fails, so that a rejected sample leaves the estimator exactly as it
// was:
//
//   the window's own state   its inputs' bookkeeping (chain_inputs.h), the
//                            running q's edge flags, the consider
//                            covariance (WindowOwnState)
//   the chain's problem      the sample appended (removed again), the arm
//                            offset rate of the one before it, the motion
//                            prior and the marginalization prior
//   a solve                  the samples' states and flags, the normal
//                            equations, unary terms, factorization and the
//                            solution's bookkeeping
//   a marginalization        the sample leaving, the prior, and the flags
//                            of the samples that stay
//
// Its states, in the order an update goes through them:
//
//   kNothing --BeginUpdate--> kUpdateOpen
//     --BeginFullSolve / BeginIncremental--> k...Open
//         --CommitFullSolve / CommitIncremental--> k...Committed
//         --Rollback (the solve failed)--> kUpdateOpen
//     --CommitUpdate, or a marginalization (Clear)--> kNothing
//     --RollbackUpdate (any step failed)--> kNothing, all as before BeginUpdate
//
// Outside an update (a batch segment, a chain driven by the tests) a solve
// goes through the same states from and back to kNothing, and Revert
// undoes a committed solve once.
//
// A full solve works in the Gauss-Newton workspace and swaps its result in:
// undoing it swaps back and puts back the samples' states. An incremental
// solve changes the blocks from some sample on in place: it saves them here
// (SaveFrom) before it changes them, extending the saved tail as it reaches
// further back, and undoing it copies them back.
#ifndef CRADLE_SRC_UPDATE_TRANSACTION_H_
#define CRADLE_SRC_UPDATE_TRANSACTION_H_

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "cradle/motion_prior.h"
#include "solver/block_tridiagonal.h"
#include "solver/chain_inputs.h"
#include "solver/chain_problem.h"
#include "solver/chain_solution.h"
#include "solver/consider_covariance.h"
#include "solver/gauss_newton.h"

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

// What a window update changes of the window estimator's own (outside its
// chain): saved and put back whole, so a field added here is undone with
// the rest.
struct WindowOwnState {
  WindowOwnState(const Model& model, double stuck_seconds)
      : consider(model), inputs(model.arm_offset, stuck_seconds) {}

  ConsiderCovariance consider;        // the model's; d's origin once seen, the smoothing
  std::array<bool, 2> psd_at_edge{};  // the running q at its grid's edge
  InputBuilder inputs;                // the samples so far: offsets, stuck watch, intervals
  // A motion prior the data chose, set at the next update (choosing it and
  // re-eliminating the pairs it reaches would be the slowest update).
  std::optional<MotionPrior> pending_prior;
};

class UpdateTransaction {
 public:
  enum class State {
    kNothing,                // nothing to undo
    kUpdateOpen,             // an update began; no solve of it open or committed
    kFullSolveOpen,          // a full solve is running
    kFullSolveCommitted,     // the workspace holds what the last full solve replaced
    kIncrementalOpen,        // an incremental solve is running
    kIncrementalCommitted,   // the blocks the last incremental solve changed are saved
  };
  State state() const { return state_; }

  // An update starts, before it changes anything: saves the window's own
  // state and what the update changes in `problem` (its motion prior and
  // marginalization prior, the newest sample's arm offset rate; the sample
  // it appends is removed on a rollback) and in `solution` beyond a solve
  // (whether its linearization is of the motion prior and reading std).
  void BeginUpdate(const ChainProblem& problem, const ChainSolution& solution,
                   const WindowOwnState& own);
  // The update is about to set `prior` on `problem`: the samples it
  // rebuilds (every one for a new reading std, the newest for a new PSD)
  // have their models and pair blocks saved, then only, so that a rollback
  // puts back the window's mix of priors exactly.
  void BeforeMotionPriorChange(const ChainProblem& problem, const MotionPrior& prior);
  // The update is about to restart an angle (Chain::RestartAngle), moving
  // every sample's state and the marginalization prior: the states are
  // saved (the prior was at BeginUpdate).
  void BeforeRestart(const ChainProblem& problem);
  // It succeeded.
  void CommitUpdate() {
    update_open_ = false;
    rebuilt_motion_ = false;
    restarted_ = false;
    state_ = State::kNothing;
  }
  // It failed at any step after BeginUpdate (a committed solve is undone
  // first): the chain and `own` are as before it began. A no-op outside an
  // update.
  void RollbackUpdate(ChainProblem* problem, ChainSolution* solution,
                      GaussNewtonWorkspace* workspace, WindowOwnState* own);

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

  // A marginalization that factorizes afresh (chain.cc) starts: the oldest
  // sample is taken out of `problem` (kept here) and `prior` put on the
  // next; the flags of the samples that stay are saved. The committed solve
  // stays undoable meanwhile.
  void BeginMarginalization(const LinearPrior& prior, ChainProblem* problem);
  // It failed: the sample, the prior and the flags are put back.
  void RollbackMarginalization(ChainProblem* problem);

  // A marginalization succeeded: what was saved refers to a sample that has
  // left, so nothing can be undone any more (an update is committed with
  // it). Keeps the buffers' capacity.
  void Clear() { CommitUpdate(); }

 private:
  // Where an undone solve leaves the transaction.
  State AfterSolve() const { return update_open_ ? State::kUpdateOpen : State::kNothing; }
  // Puts back the blocks SaveFrom saved.
  void RestoreTail(ChainProblem* problem, ChainSolution* solution);
  // Saves the solution's bookkeeping, taking its covariance cache (a solve
  // makes it stale), and puts them back.
  void SaveBookkeeping(ChainSolution* solution);
  void RestoreBookkeeping(ChainSolution* solution);
  void ClearTail();

  State state_ = State::kNothing;
  // An update (BeginUpdate): whether one is open, the window's own state
  // and the problem's priors as they were, and the newest sample's arm
  // offset rate (when there was a sample).
  bool update_open_ = false;
  std::optional<WindowOwnState> own_;
  MotionPrior motion_prior_;
  LinearPrior marginal_prior_;
  bool rebuilt_motion_ = false;  // the update rebuilt samples' priors
  bool restarted_ = false;       // it restarted an angle: the states before
  std::vector<SampleSolveState> restart_states_;
  ChainProblem::MotionState motion_state_;  // what that rebuild replaced
  // Whether the solution's unary terms and pair blocks were those of that
  // motion prior: a prior put back makes them so again.
  UnaryTermsState update_unary_state_ = UnaryTermsState::kStale;
  bool linear_of_motion_prior_ = false;
  bool had_newest_ = false;
  Eigen::Vector2d newest_arm_offset_rate_ = Eigen::Vector2d::Zero();
  // The solution's bookkeeping when the solve began.
  FactorizationState factorization_state_ = FactorizationState::kNone;
  UnaryTermsState unary_state_ = UnaryTermsState::kStale;
  std::uint64_t motion_version_ = 0;
  long incremental_updates_ = 0;
  long deferred_checks_ = 0;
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
  // A marginalization: the sample leaving, the prior it replaces, and the
  // flags of the samples that stay.
  ChainSample leaving_;
  LinearPrior old_prior_;
  bool old_has_prior_ = false;
  std::vector<SampleSolveState> staying_flags_;
};

// Commits a successful full solve of `problem` (GaussNewtonSolver::Solve
// into `workspace`): its linearization (and, when `with_unary`, its unary
// terms) swapped into `solution`, what it replaced left in `workspace` for
// UpdateTransaction::Revert. Without the normal equations
// (`factorized_as_linearized`) the solution keeps none.
void CommitFullSolve(const ChainProblem& problem, bool factorized_as_linearized, bool with_unary,
                     GaussNewtonWorkspace* workspace, ChainSolution* solution,
                     UpdateTransaction* transaction);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_UPDATE_TRANSACTION_H_
