// Internal: the least-squares problem over a chain of consecutive samples,
// shared by the online / fixed-lag window and the batch solve. Residuals
// touch one sample or two consecutive ones, so the Gauss-Newton normal
// equations are block tridiagonal and every step costs O(samples).
#ifndef CRADLE_SRC_CHAIN_H_
#define CRADLE_SRC_CHAIN_H_

#include <array>
#include <cstdint>
#include <deque>
#include <unordered_map>
#include <memory>
#include <string>
#include <vector>

#include "ceres/cost_function.h"
#include "block_tridiagonal.h"
#include "cradle/estimator_options.h"
#include "cradle/model.h"
#include "residuals.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"

namespace cradle {
namespace internal {

// J_a^T J_a, J_a^T J_b, J_b^T J_b of the pair residuals between two samples.
struct PairBlocks {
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
  StateVector x = StateVector::Zero();

  // Residual blocks: unary ones on this sample, binary ones to the previous.
  std::array<std::unique_ptr<ceres::CostFunction>, 2> measurement;
  std::unique_ptr<ceres::CostFunction> position;
  std::unique_ptr<ceres::CostFunction> velocity;
  std::unique_ptr<ceres::CostFunction> initial_prior;
  std::unique_ptr<ceres::CostFunction> motion;          // to the previous sample
  std::unique_ptr<ceres::CostFunction> slip_increment;  // to the previous sample
  double motion_dt = 0.0;
  // The motion prior and the slip increment are linear and homogeneous in
  // (x_previous, x), r = J_a x_a + J_b x_b, so their Gauss-Newton blocks are
  // constant; they depend only on dt and q, and samples with the same dt
  // share them.
  std::shared_ptr<const PairBlocks> pair;
  std::array<bool, 2> outlier{};  // reading down-weighted at the last solve
  bool stuck = false;             // a sensor repeated its reading for stuck_seconds
};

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
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool converged = false;
};

class Chain {
 public:
  Chain(const Model& model, const EstimatorOptions& options);

  // Appends a sample (its readings, its arm offset) with initial state x.
  // The caller keeps times increasing. The log's first sample carries the
  // initial prior, its angles centred on `angle_guess`.
  void Append(double t, const std::array<double, 2>& reading, const Eigen::Vector2d& arm_offset,
              bool first_of_log, const Eigen::Vector2d& angle_guess, const StateVector& x,
              bool stuck = false);
  // Undoes the last Append.
  void RemoveNewest();

  std::vector<StateVector> states() const;
  void set_states(const std::vector<StateVector>& states);

  // Sets the arm offset rate of sample i (rebuilding its eq. 17 residual).
  void SetArmOffsetRate(std::size_t i, const Eigen::Vector2d& arm_offset_dot);

  // Sets the angles' motion PSD, rebuilding the motion residuals.
  void SetMotionPsd(const Eigen::Vector2d& q_theta);
  const Eigen::Vector2d& motion_psd() const { return q_theta_; }

  // Gauss-Newton (with step halving) from the current states, at most
  // options.max_iterations (or `max_iterations`) iterations; the last step is
  // taken without relinearizing. Leaves the factorization for the covariance
  // queries below.
  bool Solve(ChainSolveResult* result, std::string* error);
  bool Solve(int max_iterations, ChainSolveResult* result, std::string* error);

  // Marginal covariance of sample i, from the last Solve.
  StateMatrix Covariance(std::size_t i) const;
  StateMatrix NewestCovariance() const;
  // All marginal covariances at once, O(samples).
  void AllCovariances(std::vector<StateMatrix>* covariances) const;

  // Marginalizes the oldest sample into a prior on the next one, linearized
  // at the current states (call after Solve), and drops it.
  bool MarginalizeOldest(std::string* error);

  std::size_t size() const { return samples_.size(); }
  const ChainSample& sample(std::size_t i) const { return samples_[i]; }
  bool has_prior() const { return has_prior_; }

 private:
  // Builds the normal equations at the current states; returns the cost.
  double Linearize();
  // Adds reading j of sample s (Huber-weighted); returns its cost.
  double AddReading(const ChainSample& s, int j, StateMatrix* h, StateVector* g) const;
  void BuildMotionResidual(ChainSample* sample);
  // Adds the previous-to-this pair terms of `sample` (index k >= 1 holds the
  // pair (k - 1, k)); returns their cost.
  static double AddPairTerms(const ChainSample& sample, const StateVector& x_a,
                             StateMatrix* h_aa, StateMatrix* h_ab, StateMatrix* h_bb,
                             StateVector* g_a, StateVector* g_b);
  double LinkPsd() const;
  void ClampToBounds(StateVector* x) const;

  Model model_;
  EstimatorOptions options_;
  Eigen::Vector2d q_theta_;
  // Pair blocks by dt (its bit pattern), for the current q; cleared when q
  // changes or when it holds kMaxCachedPairs entries (jittery timing).
  std::unordered_map<std::uint64_t, std::shared_ptr<const PairBlocks>> pair_cache_;
  std::deque<ChainSample> samples_;
  bool has_prior_ = false;
  LinearPrior prior_;  // on samples_.front()
  BlockTridiagonalSystem system_;
  BlockTridiagonalFactorization factorization_;
  bool factorized_ = false;
  mutable std::vector<StateMatrix> covariance_cache_;
  mutable bool covariance_cache_valid_ = false;
};

// Starting states for Gauss-Newton. The first: angles from the readings (or
// the guess), rates zero, l from eq. 11 (clamped to the links), slip zero.
StateVector InitialState(const Model& model, const Eigen::Vector2d& angles,
                         const Eigen::Vector2d& arm_offset);
// The next, by constant-velocity prediction from the previous state, with l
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

// The state-file row of a state and its covariance: theta, l and their
// rates and d directly, d_dot by eq. 18 and p3 by eq. 7, each std by
// first-order propagation of the covariance.
StateRow MakeStateRow(double t, const StateVector& x, const StateMatrix& covariance,
                      double arm_radius);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_CHAIN_H_
