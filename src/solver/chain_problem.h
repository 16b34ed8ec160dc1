// Internal: the least-squares problem over a chain of consecutive samples,
// without its solver. It holds the samples and linearizes, per sample, the
// residuals residuals.h lists for it (VisitUnaryResiduals) and for the pair
// (previous sample, it; VisitPairResiduals): one loop over each list, for
// the Gauss-Newton solver, the incremental smoother and the
// marginalization alike, so a residual the solve uses cannot be missing
// from the normal equations the marginalization reads (chain.h). The same
// lists yield the residuals' Ceres cost functions (Residuals), which the
// tests hold the blocks to (chain_problem_test.cc). Residuals touch one
// sample or two consecutive ones, so the normal equations are block
// tridiagonal; one function assembles a block (AssembleBlockTerms) for
// every caller.
//
//   cost = sum_k [ readings_k (Huber) + hold_k + eqs. 11 and 17_k ]
//        + sum_k>0 [ motion prior (k-1, k) + eq. 12 (k-1, k) ]
//        + initial prior (first sample of the log)
//        + marginalization prior on the first sample held (when any)
#ifndef CRADLE_SRC_CHAIN_PROBLEM_H_
#define CRADLE_SRC_CHAIN_PROBLEM_H_

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <unordered_map>
#include <vector>

#include "ceres/cost_function.h"
#include "cradle/estimator_options.h"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "cradle/state.h"
#include "solver/block_tridiagonal.h"
#include "solver/residuals.h"
#include "util/ring_deque.h"

namespace cradle {
namespace internal {

// The pair residuals between two samples (VisitPairResiduals' rows, in its
// order), linear and homogeneous: r = J_a x_a + J_b x_b. Their Jacobians
// and J_a^T J_a, J_a^T J_b, J_b^T J_b.
struct PairBlocks {
  static constexpr int kRows = kPairRows;
  using Jacobian = Eigen::Matrix<double, kRows, kStateSize>;
  using Residual = Eigen::Matrix<double, kRows, 1>;
  Jacobian j_a = Jacobian::Zero();
  Jacobian j_b = Jacobian::Zero();
  // r at the states x_a (the earlier sample) and x_b.
  Residual At(const StateVector& x_a, const StateVector& x_b) const {
    return j_a.lazyProduct(x_a) + j_b.lazyProduct(x_b);
  }
  StateMatrix h_aa = StateMatrix::Zero();
  StateMatrix h_ab = StateMatrix::Zero();
  StateMatrix h_bb = StateMatrix::Zero();
};

struct ChainSample {
  double t = 0.0;
  std::array<double, 2> reading{};  // NaN: none
  Eigen::Vector2d arm_offset = Eigen::Vector2d::Zero();
  Eigen::Vector2d arm_offset_dot = Eigen::Vector2d::Zero();
  bool first_of_log = false;  // carries the initial prior
  Eigen::Vector2d angle_guess = Eigen::Vector2d::Zero();  // the initial prior's angles
  StateVector x = StateVector::Zero();

  double motion_dt = 0.0;
  // The pair residuals to the previous sample (null: none; the first
  // sample's). The motion prior and the slip increment are linear and
  // homogeneous in (x_previous, x), r = J_a x_a + J_b x_b, so their
  // Gauss-Newton blocks are constant; they depend only on dt and q, and
  // samples with the same dt share them.
  std::shared_ptr<const PairBlocks> pair;
  // Per angle, the motion model of its acceleration (held at zero under
  // constant velocity) and of the pair to the previous sample: the prior's
  // when the sample was appended (ChainProblem::set_new_prior_for_new_samples).
  std::array<MotionModel, 2> motion_model{MotionModel::kConstantVelocity,
                                          MotionModel::kConstantVelocity};
  std::array<bool, 2> outlier{};   // reading down-weighted at the last linearization
  std::array<bool, 2> at_bound{};  // l_i held at a bound (active set) there
  bool stuck = false;              // a sensor repeated its reading for stuck_seconds
};

// One residual of sample k's registry entry: a Ceres cost function built
// from the residuals' lists (ChainProblem::Residuals), with its loss, on
// sample k or on the pair (k - 1, k). Built on demand, not stored (a batch
// segment's samples would otherwise carry eight heap objects each): the
// tests hold the solver's blocks to these.
struct RegisteredResidual {
  std::unique_ptr<ceres::CostFunction> cost_function;
  double huber_width = 0.0;  // a ceres::HuberLoss of this width when > 0
  bool on_pair = false;      // parameters (x_(k-1), x_k); else x_k alone
};
using SampleResiduals = std::vector<RegisteredResidual>;

// A sample's own (unary) terms linearized at its state: those
// VisitUnaryResiduals lists.
struct UnaryTerms {
  StateMatrix h = StateMatrix::Zero();
  StateVector g = StateVector::Zero();
  double cost = 0.0;
  Eigen::Vector2d arm_offset_dot = Eigen::Vector2d::Zero();  // eq. 17 built with it
  // Block k's cost when it was last assembled (BlockCost: these terms, the
  // pair (k - 1, k), the prior at k = 0), so that an incremental update sums
  // the window's cost without evaluating every pair again.
  double block_cost = 0.0;
};

// The motion prior before the data have chosen one: options.prior.motion_psd
// (when > 0) or options.prior.initial_motion_psd in the model options.prior.motion_model
// names (constant velocity for kAuto), sensor.theta_std for the readings.
MotionPrior StartingMotionPrior(const Model& model, const EstimatorOptions& options);
// The models the tuner considers: the fixed one when options.prior.motion_psd > 0.
MotionModelChoice TunedModels(const EstimatorOptions& options);

class ChainProblem {
 public:
  ChainProblem(const Model& model, const EstimatorOptions& options);

  const Model& model() const { return model_; }
  const EstimatorOptions& options() const { return options_; }

  // Appends a sample (its readings, its arm offset) with initial state x,
  // building its pair blocks. The caller keeps times increasing. The log's
  // first sample carries the initial prior, its angles centred on
  // `angle_guess`. References to samples may not survive it (RingDeque).
  void Append(double t, const std::array<double, 2>& reading, const Eigen::Vector2d& arm_offset,
              bool first_of_log, const Eigen::Vector2d& angle_guess, const StateVector& x,
              bool stuck);
  void RemoveNewest() { samples_.pop_back(); }
  // Room for n samples, allocated at once (a batch segment knows its length).
  void Reserve(std::size_t n) { samples_.Reserve(n); }
  // Removes the oldest sample (whose terms the caller puts into a
  // marginalization prior, SetPrior) and returns it; PushOldest undoes
  // this. The new oldest sample keeps its residuals to the one removed,
  // unused (no pair ends at the first sample), until DropFirstPair.
  ChainSample PopOldest();
  void PushOldest(ChainSample sample) { samples_.push_front(std::move(sample)); }
  void DropFirstPair();

  std::size_t size() const { return samples_.size(); }
  ChainSample& sample(std::size_t i) { return samples_[i]; }
  const ChainSample& sample(std::size_t i) const { return samples_[i]; }
  RingDeque<ChainSample>& samples() { return samples_; }
  const RingDeque<ChainSample>& samples() const { return samples_; }

  // Sets the arm offset rate of sample i (its eq. 17 residual's).
  void SetArmOffsetRate(std::size_t i, const Eigen::Vector2d& arm_offset_dot) {
    samples_[i].arm_offset_dot = arm_offset_dot;
  }

  // Sample k's registry entry: its unary residuals, then those of the pair
  // (k - 1, k) when it has one.
  SampleResiduals Residuals(std::size_t k) const;
  // What the residuals are built from beside a sample's fields.
  ResidualContext residual_context() const { return {model_, options_, motion_}; }

  // Sets the angles' motion prior (rebuilding the motion residuals, unless
  // set_new_prior_for_new_samples) and the readings' std (every sample's
  // reading terms). Where an angle's model
  // changes, the marginalization prior forgets that angle's acceleration
  // (it was held at zero, or is now): its Schur complement on the rest.
  // Returns whether the unary terms changed (readings' std or a model):
  // terms linearized before are then stale.
  bool SetMotionPrior(const MotionPrior& prior);
  const MotionPrior& motion_prior() const { return motion_; }
  // Whether a new prior with the same reading std (new PSDs or models)
  // reaches only the samples appended from then on, and a new PSD alone
  // also the pairs of the newest `psd_reach` samples (0: every pair): each
  // sample keeps the model it was appended with (its held accelerations)
  // and each older pair the prior it was built with, a causal estimator's
  // time-varying process noise. A retune then changes at most the newest
  // psd_reach + 1 blocks (instead of every block, or a full relinearization
  // for a new model), and the marginalization prior keeps what it says of
  // the accelerations (its sample keeps its model). Residuals(k) lists the
  // pairs of the current prior. Off (the default): every sample and pair
  // follows the new prior.
  void set_new_prior_for_new_samples(bool on, std::size_t psd_reach = 0) {
    new_prior_for_new_samples_ = on;
    psd_reach_ = psd_reach;
  }
  // The first sample whose model or pair blocks SetMotionPrior(prior)
  // would rebuild (size(): none).
  std::size_t FirstRebuiltBy(const MotionPrior& prior) const;
  // The time from which the samples' pair blocks changed since
  // motion_version() was `version` (+inf: none; -inf: all, or not known).
  double PairsChangedSince(std::uint64_t version) const;
  // The prior and what it set in each sample (its model and pair blocks),
  // to put back exactly what a rebuild replaced (a window mixing samples
  // appended under several priors cannot be rebuilt from one). The
  // marginalization prior is not in it.
  struct PairRebuild {
    std::uint64_t version = 0;  // motion_version() it made
    double t_from = 0.0;        // of the samples from this time on
  };
  struct MotionState {
    MotionPrior prior;
    std::uint64_t version = 0;
    std::vector<PairRebuild> rebuilds;
    std::size_t from = 0;  // the samples saved: from here on
    std::vector<std::array<MotionModel, 2>> models;
    std::vector<std::shared_ptr<const PairBlocks>> pairs;
  };
  // Saves the samples from `from` on.
  void SaveMotionState(std::size_t from, MotionState* state) const;
  // Puts it back on the samples it was saved from (the same indices).
  void RestoreMotionState(const MotionState& state);
  // Bumped whenever the pair blocks change (the motion prior's models,
  // PSDs or reading std: the std sets the noise floor).
  std::uint64_t motion_version() const { return motion_version_; }

  // The marginalization prior on the first sample, when has_prior().
  bool has_prior() const { return has_prior_; }
  const LinearPrior& prior() const { return prior_; }
  void SetPrior(const LinearPrior& prior) {
    prior_ = prior;
    has_prior_ = true;
  }
  // Angle j's sensor reads again after a silence the whole window and the
  // prior's sample lie in: what the prior says of that angle (its rate and
  // acceleration) and of the link lengths and their rates was extrapolated
  // through eq. 11 at angles the readings now contradict. It is forgotten
  // (the Schur complement on the rest) and the first sample's weak start
  // prior put in its place (InitialPriorResidual's terms for those
  // entries), as at a track's start. Returns whether the prior changed.
  bool RestartAngle(int j);
  // Puts back an earlier prior (and whether there was one).
  void RestorePrior(const LinearPrior& prior, bool has_prior) {
    prior_ = prior;
    has_prior_ = has_prior;
  }

  // The normal equations at the current states, with every residual and
  // the prior; returns the cost. `unary` (optional) receives each sample's
  // unary terms. Sets the samples' outlier flags.
  double Linearize(BlockTridiagonalSystem* system, RingDeque<UnaryTerms>* unary = nullptr);
  // The same normal equations handed over block by block, k = 0, 1, ...,
  // each once it is complete (`upper`: H(k, k + 1), null for the last
  // block; the references are valid during the call only), without storing
  // them: what a factorization that runs along needs (Chain::Solve).
  using BlockSink = std::function<void(std::size_t k, const StateMatrix& diagonal,
                                       const StateMatrix* upper, const StateVector& gradient)>;
  double LinearizeBlocks(const BlockSink& block, RingDeque<UnaryTerms>* unary = nullptr);
  // Sample `sample`'s unary terms at its state (sets its outlier flags):
  // each residual of VisitUnaryResiduals added in its order.
  void LinearizeUnary(ChainSample* sample, UnaryTerms* unary) const;
  // The residual of the pair (k - 1, k), which blocks k - 1 and k both
  // use: assembling block k - 1 leaves it here for block k, when the states
  // do not change in between.
  struct PairResidual {
    std::size_t k = static_cast<std::size_t>(-1);  // none
    PairBlocks::Residual r = PairBlocks::Residual::Zero();
  };
  // Block k of `system` (diagonal, gradient, and the upper block to k + 1)
  // from stored unary terms, the pairs' constant blocks and the prior, at
  // the current states (AssembleBlockTerms); returns block k's share of the
  // cost. `pair` (optional) passes the pair residual from one block to the
  // next.
  double AssembleBlock(std::size_t k, const RingDeque<UnaryTerms>& unary,
                       BlockTridiagonalSystem* system, PairResidual* pair = nullptr) const;
  // That share of the cost alone.
  double BlockCost(std::size_t k, const RingDeque<UnaryTerms>& unary) const;

  // Projects the link lengths of x onto 0 <= l_i <= a_i.
  void ClampToBounds(StateVector* x) const;

 private:
  // The one assembly of block k, for LinearizeBlocks, AssembleBlock and
  // BlockCost: from sample k's unary terms, the prior (k = 0), the pair
  // (k - 1, k) at its residual r_in (null for k = 0) and the pair (k, k + 1)
  // at r_out (null for the last block),
  //   H(k, k)     = unary_k + prior + H_bb(k - 1, k) + H_aa(k, k + 1),
  //   g_k         = unary_k + prior + J_b^T r_in + J_a^T r_out,
  //   H(k, k + 1) = H_ab(k, k + 1),
  // each summed in this order. Returns block k's share of the cost: its
  // unary terms, the prior, the pair (k - 1, k). Null diagonal: the cost
  // alone (gradient and upper are then not read); null upper: none.
  double AssembleBlockTerms(std::size_t k, const UnaryTerms& unary,
                            const PairBlocks::Residual* r_in, const PairBlocks::Residual* r_out,
                            StateMatrix* diagonal, StateMatrix* upper,
                            StateVector* gradient) const;
  // The residual of the pair (b - 1, b) at the current states.
  PairBlocks::Residual PairResidualAt(std::size_t b) const {
    return samples_[b].pair->At(samples_[b - 1].x, samples_[b].x);
  }
  // The pair blocks of `sample` and its previous one, for the current prior.
  void BuildMotionResidual(ChainSample* sample);
  // Removes entry e from the marginalization prior (its Schur complement).
  void DropFromPrior(int e);
  // Adds the marginalization prior's terms at the first sample's state
  // (h, g: optional); returns its cost.
  double AddPrior(StateMatrix* h, StateVector* g) const;

  Model model_;
  EstimatorOptions options_;
  MotionPrior motion_;
  std::uint64_t motion_version_ = 0;
  bool new_prior_for_new_samples_ = false;
  std::size_t psd_reach_ = 0;
  // The latest pair rebuilds, oldest first (PairsChangedSince).
  std::vector<PairRebuild> rebuilds_;
  static constexpr std::size_t kKeptRebuilds = 8;
  void NoteRebuild(double t_from);
  // Whether `prior` rebuilds every sample's model and pairs (not only the
  // newest or the ones to come).
  bool ReachesEverySample(const MotionPrior& prior) const;
  // Pair blocks by dt (its bit pattern), for the current prior; cleared when it
  // changes or when it holds kMaxCachedPairs entries (jittery timing).
  std::unordered_map<std::uint64_t, std::shared_ptr<const PairBlocks>> pair_cache_;
  RingDeque<ChainSample> samples_;
  bool has_prior_ = false;
  LinearPrior prior_;  // on samples_.front()
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_CHAIN_PROBLEM_H_
