// Internal: a chain of consecutive samples and its solution: the
// least-squares problem (chain_problem.h), shared by the online / fixed-lag
// window and the batch solve, with the solvers that work on it. The normal
// equations are block tridiagonal, so every step costs O(samples).
//
// Where each job is done:
//   chain_problem.h         the samples, their residuals, and where each
//                           residual is linearized
//   gauss_newton.h          the full solve: checked Gauss-Newton steps, the
//                           active set of the link ends
//   incremental_smoother.h  the incremental update: the factorization
//                           extended, samples relinearized, lazy back
//                           substitution
//   marginalization.h       the oldest sample into a prior on the next
//   update_transaction.h    undoing an update or a solve
//   block_tridiagonal.h     the factorization, solves and covariances
//   chain.h (here)          the chain as the estimators see it: it runs
//                           those and keeps what they leave (chain_solution.h)
//
// After a successful Solve or MarginalizeOldest, the normal equations and
// their factorization are those of the current states (with the active
// bounds applied), so every covariance query refers to the samples held now.
#ifndef CRADLE_SRC_CHAIN_H_
#define CRADLE_SRC_CHAIN_H_

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "cradle/estimator_options.h"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "solver/block_tridiagonal.h"
#include "solver/chain_problem.h"
#include "solver/chain_solution.h"
#include "solver/gauss_newton.h"
#include "solver/incremental_smoother.h"
#include "solver/update_transaction.h"

namespace cradle {
namespace internal {

// The solves of a chain, each within `transaction`: committed when they
// succeed, rolled back (the chain as before) when they fail. Chain's own;
// here for the tests that look at the problem and the solution between the
// steps.
//
// The full solve (gauss_newton.h) from the current states, at most
// `max_iterations` steps; `with_unary`: collecting the unary terms for a
// later incremental update; `keep_normal_equations`: see Chain.
bool SolveInTransaction(int max_iterations, bool with_unary, bool keep_normal_equations,
                        ChainProblem* problem, ChainSolution* solution,
                        GaussNewtonWorkspace* workspace, UpdateTransaction* transaction,
                        ChainSolveResult* result, std::string* error);
// The incremental update of the newest sample (incremental_smoother.h),
// from a solution CanUpdateIncrementally accepts.
IncrementalOutcome UpdateInTransaction(const IncrementalSettings& settings, ChainProblem* problem,
                                       ChainSolution* solution, UpdateTransaction* transaction,
                                       ChainSolveResult* result, std::string* error);

class Chain {
 public:
  Chain(const Model& model, const EstimatorOptions& options);

  // Appends a sample (its readings, its arm offset) with initial state x.
  // The caller keeps times increasing. The log's first sample carries the
  // initial prior, its angles centred on `angle_guess`. References to
  // samples taken before may not survive it (their storage may grow).
  void Append(double t, const std::array<double, 2>& reading, const Eigen::Vector2d& arm_offset,
              bool first_of_log, const Eigen::Vector2d& angle_guess, const StateVector& x,
              bool stuck = false) {
    problem_.Append(t, reading, arm_offset, first_of_log, angle_guess, x, stuck);
  }
  // Room for n samples, allocated at once.
  void Reserve(std::size_t n) { problem_.Reserve(n); }

  std::vector<StateVector> states() const;

  // Sets the arm offset rate of sample i (its eq. 17 residual's).
  void SetArmOffsetRate(std::size_t i, const Eigen::Vector2d& arm_offset_dot) {
    problem_.SetArmOffsetRate(i, arm_offset_dot);
  }

  // Restarts angle j from a reading after a silence (the window's are all
  // extrapolations): every held sample's estimate of it is moved by the
  // same step, to the reading at the newest one, its link lengths closed by
  // eq. 11 there, and the marginalization prior forgets what it said of that
  // angle and the lengths (ChainProblem::RestartAngle). The next solve is a
  // full one. Within the update's transaction: a rollback puts it all back.
  void RestartAngle(int j, double reading);

  // Sets the angles' motion prior (models, PSDs: rebuilding the motion
  // residuals) and the readings' std (every sample's reading terms). Where
  // an angle's model changes, the marginalization prior forgets that
  // angle's acceleration (it was held at zero, or is now), keeping what it
  // says of the rest. The readings' share of the prior keeps the std it was
  // formed with; it fades as the window moves on.
  void SetMotionPrior(const MotionPrior& prior);
  const MotionPrior& motion_prior() const { return problem_.motion_prior(); }
  // A new prior (same reading std) reaches only the samples appended from
  // then on (ChainProblem::set_new_prior_for_new_samples): the online
  // window's retunes.
  void set_new_prior_for_new_samples(bool on, std::size_t psd_reach = 0) {
    problem_.set_new_prior_for_new_samples(on, psd_reach);
  }

  // The full solve (gauss_newton.h) from the current states, at most
  // options.solver.max_iterations (or `max_iterations`) steps. On failure the
  // chain is as it was before the call.
  bool Solve(ChainSolveResult* result, std::string* error);
  bool Solve(int max_iterations, ChainSolveResult* result, std::string* error);
  // Undoes the last successful Solve or SolveIncremental (states, normal
  // equations and factorization), for a caller whose later step failed.
  // Once only; not after a MarginalizeOldest.
  void RevertSolve();

  // An update of the window (update_transaction.h): everything it changes
  // from here on, in the chain and in `own`, is tentative. Commit it once
  // every step succeeded, or roll it back (after any failed step; a
  // committed solve is undone too): the chain and `own` are then as they
  // were at BeginUpdate. A MarginalizeOldest commits it.
  void BeginUpdate(const WindowOwnState& own) {
    transaction_.BeginUpdate(problem_, solution_, own);
  }
  void CommitUpdate() { transaction_.CommitUpdate(); }
  void RollbackUpdate(WindowOwnState* own) {
    transaction_.RollbackUpdate(&problem_, &solution_, &workspace_, own);
  }
  // For the tests: where the transaction is.
  UpdateTransaction::State transaction_state() const { return transaction_.state(); }

  // The incremental update (incremental_smoother.h), after
  // set_incremental(true) and one Solve. Falls back to Solve where a length
  // is at or reaches a bound, near the singular configuration, or when no
  // incremental state is at hand. On failure the chain is as it was before
  // the call.
  void set_incremental(bool incremental);
  bool SolveIncremental(const IncrementalSettings& settings, ChainSolveResult* result,
                        std::string* error);
  // Whether the estimates carry pending steps (the last solve was incremental).
  bool pending_steps() const {
    return solution_.factorization_state == FactorizationState::kAtLinearizationPoints;
  }
  // The estimate of sample i: its state, plus its pending step if any.
  StateVector Estimate(std::size_t i) const;

  // Whether the factorization is that of the samples held now (after an
  // Append, once they are solved). Changing residuals (arm offset rate,
  // motion PSD) is for the moment before a Solve, or to undo a change.
  bool factorized() const {
    return solution_.factorization_state != FactorizationState::kNone &&
           solution_.linear.factorization.size() == problem_.size();
  }
  // Marginal covariance of sample i (requires factorized()); an entry held
  // at a bound has zero variance.
  StateMatrix Covariance(std::size_t i) const;
  StateMatrix NewestCovariance() const;
  // All marginal covariances at once, O(samples).
  void AllCovariances(std::vector<StateMatrix>* covariances) const;
  // The same, one sample at a time (last to first, down to sample
  // `first`), without storing them.
  void VisitCovariances(const std::function<void(std::size_t, const StateMatrix&)>& visit,
                        std::size_t first = 0) const;
  // Whether Solve keeps the normal equations (default true): what
  // MarginalizeOldest and SolveIncremental start from. Without them (a
  // batch segment) a solve factorizes each block as soon as it is
  // linearized (gauss_newton.h). After a solve that ended without them,
  // MarginalizeOldest fails until the next solve with them.
  void set_keep_normal_equations(bool keep) { keep_normal_equations_ = keep; }

  // Frees what only a later Solve, SolveIncremental or RevertSolve needs
  // (the normal equations, the transaction), keeping the factorization: a long
  // batch's covariances then need no more than it.
  void ReleaseSolveMemory();

  // Marginalizes the oldest sample into a prior on the next one
  // (marginalization.h), from the normal equations of the current states
  // (call after Solve), and drops it. The remaining samples' covariances
  // are unchanged, as they must be. On failure nothing changes.
  bool MarginalizeOldest(std::string* error);

  std::size_t size() const { return problem_.size(); }
  const ChainSample& sample(std::size_t i) const { return problem_.sample(i); }
  SampleResiduals Residuals(std::size_t i) const { return problem_.Residuals(i); }
  bool has_prior() const { return problem_.has_prior(); }
  const LinearPrior& prior() const { return problem_.prior(); }  // on sample(0), when has_prior()

 private:
  // Drops the oldest sample, its prior `prior` now on the next: refactorizes
  // what remains (where the next sample's length is held at a bound), or
  // keeps the factorization without its first block.
  bool DropOldestRefactorizing(const LinearPrior& prior, std::string* error);
  void DropOldestKeepingFactorization(const LinearPrior& prior,
                                      const StateMatrix& pair_information_b,
                                      const StateVector& pair_gradient_b);

  ChainProblem problem_;
  ChainSolution solution_;
  GaussNewtonWorkspace workspace_;
  UpdateTransaction transaction_;
  bool incremental_ = false;
  bool keep_normal_equations_ = true;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_CHAIN_H_
