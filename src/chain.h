// Internal: the Gauss-Newton solver of the least-squares problem over a
// chain of consecutive samples (the problem: chain_problem.h), shared by
// the online / fixed-lag window and the batch solve. The normal equations
// are block tridiagonal, so every step costs O(samples); the solver keeps
// their factorization (block_tridiagonal.h), extends it incrementally,
// gives the marginal covariances and marginalizes the oldest sample
// (MarginalizeFirstState).
#ifndef CRADLE_SRC_CHAIN_H_
#define CRADLE_SRC_CHAIN_H_

#include <array>
#include <cstdint>
#include <functional>
#include <unordered_map>
#include <memory>
#include <string>
#include <vector>

#include "block_tridiagonal.h"
#include "chain_problem.h"
#include "cradle/estimator_options.h"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"

namespace cradle {
namespace internal {

// Watches each sensor for readings that stay exactly equal (a stuck taxel).
class StuckSensorWatch {
 public:
  explicit StuckSensorWatch(double stuck_seconds) : stuck_seconds_(stuck_seconds) {}
  // Returns whether, with this sample's readings, a sensor looks stuck.
  bool Add(double t, const std::array<double, 2>& reading) {
    bool stuck = false;
    for (int j = 0; j < 2; ++j) {
      if (std::isnan(reading[j])) continue;
      if (!has_[j] || reading[j] != value_[j]) {
        has_[j] = true;
        value_[j] = reading[j];
        since_[j] = t;
      }
      stuck = stuck || t - since_[j] >= stuck_seconds_;
    }
    return stuck;
  }

 private:
  double stuck_seconds_;
  std::array<bool, 2> has_{};
  std::array<double, 2> value_{};
  std::array<double, 2> since_{};
};

struct ChainSolveResult {
  int iterations = 0;  // Gauss-Newton steps computed
  double initial_cost = 0.0;
  double final_cost = 0.0;
  SolveTermination termination = SolveTermination::kIterationLimit;
  int bounds_active = 0;  // link lengths held at a bound at the solution
  int relinearized = 0;   // incremental solve: samples relinearized, all iterations
  bool incremental = false;  // solved incrementally (false: a full solve)
};

// Test hooks: make the chain fail where real data rarely makes it fail, to
// check that a failed update leaves an estimator exactly as it was. Each
// counter fails the call it reaches zero at (1: the next one); 0 is off.
struct ChainFaults {
  int fail_factorization_in = 0;  // counts Factorize calls inside Solve
  int fail_marginalization_in = 0;
  int reject_every_step_in = 0;  // counts Solve's line searches: none descends
};
// This thread's hooks (thread_local, off by default).
ChainFaults& ChainFaultsForTesting();

// The Gauss-Newton solve of a chain's problem (a ChainProblem, which it
// owns and every sample enters through Append). After a successful Solve or MarginalizeOldest, the normal equations and their
// factorization are those of the current states (with the active bounds
// applied), so every covariance query refers to the samples held now.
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
  // Undoes the last Append.
  void RemoveNewest();
  // Room for n samples, allocated at once.
  void Reserve(std::size_t n) { problem_.Reserve(n); }

  std::vector<StateVector> states() const;

  // Sets the arm offset rate of sample i (its eq. 17 residual's).
  void SetArmOffsetRate(std::size_t i, const Eigen::Vector2d& arm_offset_dot) {
    problem_.SetArmOffsetRate(i, arm_offset_dot);
  }

  // Sets the angles' motion prior (models, PSDs: rebuilding the motion
  // residuals) and the readings' std (every sample's reading terms). Where
  // an angle's model changes, the marginalization prior forgets that
  // angle's acceleration (it was held at zero, or is now), keeping what it
  // says of the rest. The readings' share of the prior keeps the std it was
  // formed with; it fades as the window moves on.
  void SetMotionPrior(const MotionPrior& prior);
  // Puts back a marginalization prior (prior()), to undo SetMotionPrior.
  void RestorePrior(const LinearPrior& prior) { problem_.RestorePrior(prior, has_prior()); }
  const MotionPrior& motion_prior() const { return problem_.motion_prior(); }

  // Projected Gauss-Newton from the current states, at most
  // options.max_iterations (or `max_iterations`) steps. Each step is taken
  // only where it does not increase the cost (step halving); 0 <= l_i <= a_i
  // by an active set: a length at a bound whose gradient points outwards is
  // held there in the step and in the covariance. On failure the chain is
  // as it was before the call.
  bool Solve(ChainSolveResult* result, std::string* error);
  bool Solve(int max_iterations, ChainSolveResult* result, std::string* error);
  // Undoes the last successful Solve or SolveIncremental (states, normal
  // equations and factorization), for a caller whose later step failed.
  // Once only.
  void RevertSolve();

  // The incremental solve (after set_incremental(true) and one Solve): the
  // chain keeps, per sample, its linearization point (sample(i).x) and its
  // linearized unary terms, and the forward factorization of the normal
  // equations. A sample appended since extends it by one block; the step
  // of every sample follows by back substitution (cheap); a sample whose
  // step exceeds `relinearize_threshold` sigmas of the newest sample is
  // relinearized at its estimate, and forward elimination reruns from the
  // oldest such sample (iSAM2's fluid relinearization on a chain). Older
  // samples are checked every `relinearize_skip`-th update only (as
  // ISAM2Params::relinearizeSkip); the newest at every one. Up to
  // `max_iterations` such rounds. The estimate is the linearization point
  // plus the pending step (Estimate). Falls back to Solve where a length
  // is at or reaches a bound (the active set), or when no incremental
  // state is at hand. On failure the chain is as it was before the call.
  void set_incremental(bool incremental);
  bool SolveIncremental(int max_iterations, double relinearize_threshold, int relinearize_skip,
                        ChainSolveResult* result, std::string* error);
  // Whether the estimates carry pending steps (the last solve was incremental).
  bool pending_steps() const { return pending_steps_; }
  // The estimate of sample i: its state, plus its pending step if any.
  StateVector Estimate(std::size_t i) const;

  // Whether the factorization is that of the samples held now (after an
  // Append, once they are solved). Changing residuals (arm offset rate,
  // motion PSD) is for the moment before a Solve, or to undo a change.
  bool factorized() const { return factorized_ && factorization_.size() == problem_.size(); }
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
  // batch segment), Solve factorizes each block as soon as it is
  // linearized: the normal equations are never stored, a pass over
  // memory less per iteration. Where a length is at a bound, the active
  // set needs them; that linearization stores them as before. After a
  // solve that ended without them, MarginalizeOldest fails until the next
  // solve with them.
  void set_keep_normal_equations(bool keep) { keep_normal_equations_ = keep; }

  // Frees what only a later Solve, SolveIncremental or RevertSolve needs
  // (the normal equations, the revert copies), keeping the factorization:
  // a long batch's covariances then need no more than it.
  void ReleaseSolveMemory();

  // Marginalizes the oldest sample into a prior on the next one, from the
  // normal equations of the current states (call after Solve), and drops
  // it. The remaining samples' covariances are unchanged, as they must be.
  // On failure nothing changes.
  bool MarginalizeOldest(std::string* error);

  std::size_t size() const { return problem_.size(); }
  const ChainSample& sample(std::size_t i) const { return problem_.sample(i); }
  SampleResiduals Residuals(std::size_t i) const { return problem_.Residuals(i); }
  bool has_prior() const { return problem_.has_prior(); }
  const LinearPrior& prior() const { return problem_.prior(); }  // on sample(0), when has_prior()

 private:
  RingDeque<ChainSample>& samples() { return problem_.samples(); }
  const RingDeque<ChainSample>& samples() const { return problem_.samples(); }
  const Model& model() const { return problem_.model(); }
  const EstimatorOptions& options() const { return problem_.options(); }
  // Holds the lengths flagged at_bound: their rows and columns become unit
  // ones with zero gradient, so the step leaves them and their covariance
  // is that of the problem constrained to the bound.
  void ApplyActiveBounds(BlockTridiagonalSystem* system) const;
  // Factorizes `system` and solves for the step, holding at its bound each
  // length there whose unconstrained step leaves [0, a] (the active set;
  // sets at_bound and modifies `system` accordingly).
  bool FactorizeWithBounds(BlockTridiagonalSystem* system,
                           BlockTridiagonalFactorization* factorization,
                           std::vector<StateVector>* step, std::string* error);
  // The normal equations at the current states (and, incrementally, the
  // unary terms into work_unary_); returns the cost.
  double Linearize(BlockTridiagonalSystem* system);
  // Whether some sample's length is at (or beyond) one of its bounds.
  bool AnyLengthAtBound() const;
  // Solve's linearization at the current states, returning the cost: into
  // work_system_, or, without kept normal equations and with no length at
  // a bound, straight into work_factorization_ (factorized_as_linearized_).
  double LinearizeForSolve();
  // The step from that linearization (FactorizeWithBounds on work_system_,
  // or the factorization formed with it); false when it is not positive
  // definite.
  bool StepForSolve(std::vector<StateVector>* step, std::string* error);
  bool Factorize(const BlockTridiagonalSystem& system, BlockTridiagonalFactorization* factorization,
                 std::string* error) const;

  // Block k of system_ from the stored unary terms (ChainProblem::AssembleBlock;
  // `pair` carries a pair residual from one block to the next).
  double AssembleBlock(std::size_t k, ChainProblem::PairResidual* pair) {
    return unary_[k].block_cost = problem_.AssembleBlock(k, unary_, &system_, pair);
  }
  // What SolveIncremental changed, from block `from` on, to undo it.
  struct IncrementalUndo {
    bool active = false;
    std::size_t from = 0;
    std::size_t old_size = 0;  // samples before the one appended
    std::vector<StateMatrix> diag, upper;
    std::vector<StateVector> grad, x;
    std::vector<UnaryTerms> unary;
    std::vector<std::array<bool, 2>> outlier;
    BlockTridiagonalFactorization::Tail factorization;
    void Clear();  // keeps the buffers' capacity
  };
  void SaveUndo(std::size_t from);
  void RestoreUndo();
  bool InIncrementalRegion(const ChainSample& s, const StateVector& x) const;

  struct SampleSolveState {
    StateVector x;
    std::array<bool, 2> outlier;
    std::array<bool, 2> at_bound;
  };
  void SaveSolveStates(std::vector<SampleSolveState>* saved) const;
  void RestoreSolveStates(const std::vector<SampleSolveState>& saved);

  ChainProblem problem_;
  // The normal equations and factorization of the current states, valid
  // when factorized_.
  BlockTridiagonalSystem system_;
  BlockTridiagonalFactorization factorization_;
  bool factorized_ = false;
  mutable RingDeque<StateMatrix> covariance_cache_;
  mutable bool covariance_cache_valid_ = false;
  // Solve works here and swaps into place on success; what it replaced
  // stays here for RevertSolve.
  BlockTridiagonalSystem work_system_;
  BlockTridiagonalFactorization work_factorization_;
  // Without kept normal equations: whether the last LinearizeForSolve
  // factorized as it went, its gradient (for the predicted decrease), and
  // whether that factorization succeeded (else why not).
  bool keep_normal_equations_ = true;
  bool factorized_as_linearized_ = false;
  RingDeque<StateVector> linearized_gradient_;
  bool linearized_factorization_ok_ = false;
  std::string linearized_factorization_error_;
  // Incremental solve: the unary terms of system_ per sample, and the
  // pending steps from the last back substitution.
  bool incremental_ = false;
  bool unary_valid_ = false;
  std::uint64_t system_motion_version_ = 0;  // the motion prior system_ was built with
  RingDeque<UnaryTerms> unary_, work_unary_;
  bool pending_steps_ = false;
  long updates_ = 0;  // successful incremental solves, for relinearize_skip
  // The pending steps: entries from delta_from_ on are exact (an update
  // back-substitutes only the samples it checks; Estimate of an older one
  // completes the back substitution); kNoExactSteps: none is.
  static constexpr std::size_t kNoExactSteps = static_cast<std::size_t>(-1);
  mutable RingDeque<StateVector> delta_;
  mutable std::size_t delta_from_ = kNoExactSteps;
  IncrementalUndo undo_;
  struct Revert {
    bool available = false;
    bool incremental = false;  // undo_ holds what to restore
    bool pending_steps = false;
    long updates = 0;
    bool unary_valid = false;
    std::uint64_t system_motion_version = 0;
    bool factorized = false;
    bool covariance_cache_valid = false;
    RingDeque<StateMatrix> covariance_cache;
    std::vector<SampleSolveState> states;
  } revert_;
};

// Starting states for Gauss-Newton. The first: angles from the readings (or
// the guess), rates zero, l from eq. 11 (clamped to the links), slip zero.
StateVector InitialState(const Model& model, const Eigen::Vector2d& angles,
                         const Eigen::Vector2d& arm_offset);
// The next, by constant-acceleration prediction from the previous state
// (constant velocity where the acceleration is held at zero), with l
// and l_dot re-solved from eqs. 11 and 17 where they are solvable and the
// slip advanced by eq. 12.
StateVector PredictState(const Model& model, const StateVector& previous, double dt,
                         const Eigen::Vector2d& arm_offset);

// The angle guess for the log's first sample: the readings that exist, and
// for a sensor that has none the other angle -+ pi/2 (the best-conditioned
// configuration, links perpendicular); (3 pi / 4, pi / 4) with no reading.
Eigen::Vector2d FirstAngleGuess(const std::array<double, 2>& reading);

// The flags of a solved sample: missing readings, down-weighted readings,
// singular configuration, a contact at a link end, a stuck sensor.
std::uint32_t SampleFlags(const ChainSample& sample, const Model& model);
// The same for an estimate x of the sample (its state plus a pending step).
std::uint32_t SampleFlags(const ChainSample& sample, const StateVector& x, const Model& model);

// The state-file row of a state and its covariance: theta, l and their
// rates and d directly, d_dot by eq. 18 and p3 by eq. 7, each std by
// first-order propagation of the covariance.
StateRow MakeStateRow(double t, const StateVector& x, const StateMatrix& covariance,
                      double arm_radius);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_CHAIN_H_
