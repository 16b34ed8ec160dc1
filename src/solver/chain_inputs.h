// Internal: what every estimator builds from a log's readings before it
// solves, in one place, one sample at a time (InputBuilder): the online /
// fixed-lag window (window_estimator.cc), batch (batch_estimator.cc),
// direct (direct_estimator.cc) and the tests' chains.
//
//   the arm offset      the latest logged one; the model's before any
//   stuck flags         a sensor repeating its reading (stuck_sensor_watch.h)
//   reading intervals   each sensor's mean interval between its readings
//   arm offset rates    arm_offset_rate.h's quotient of the held offsets at a
//                       sample's neighbours (window, batch), or of the two
//                       latest logged offsets (direct)
//   start states        where Gauss-Newton starts each sample (sample_start.h):
//                       predicted online, from the readings' running median
//                       in batch
//
// and the one rule for the motion prior's time constant, from which the
// window's length and the batch segments' overlap follow.
#ifndef CRADLE_SRC_CHAIN_INPUTS_H_
#define CRADLE_SRC_CHAIN_INPUTS_H_

#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include "Eigen/Core"
#include "cradle/model.h"
#include "cradle/motion_prior.h"
#include "cradle/state.h"
#include "cradle/tactile_log.h"
#include "solver/stuck_sensor_watch.h"

namespace cradle {
namespace internal {

// One sample's inputs to a chain (ChainProblem::Append).
struct SampleInputs {
  double t = 0.0;
  std::array<double, 2> reading{};  // NaN: none
  Eigen::Vector2d arm_offset = Eigen::Vector2d::Zero();
  bool stuck = false;
};

class InputBuilder {
 public:
  // `initial_arm_offset`: the model's, held until the log gives one.
  InputBuilder(const Eigen::Vector2d& initial_arm_offset, double stuck_seconds);

  // The log's next sample (times increasing) and its inputs.
  SampleInputs Add(const TactileSample& sample);

  // Samples added.
  long samples() const { return samples_; }

  // The arm offset rates at the newest sample and the one before it, as the
  // held offsets of their neighbours give them (samples() >= 2): the newest
  // one-sided (backward), the previous now central, or one-sided (forward)
  // when it is the log's first sample.
  Eigen::Vector2d NewestArmOffsetRate() const;
  Eigen::Vector2d PreviousArmOffsetRate() const;
  bool previous_is_first() const { return samples_ == 2; }
  // The backward difference of the two latest logged offsets (zero before
  // there are two): direct's, which like the paper's per-sample solve uses
  // only the readings up to the row.
  Eigen::Vector2d LoggedArmOffsetRate() const;

  // Each sensor's mean interval between its readings so far (s); 1 for a
  // sensor with fewer than two.
  Eigen::Vector2d MeanReadingIntervals() const;
  // Readings per sensor so far.
  const std::array<int, 2>& readings() const { return readings_; }
  // The time of each sensor's latest reading so far (s); -inf before its first.
  double LastReadingTime(int j) const {
    return readings_[j] > 0 ? last_reading_t_[j] : -std::numeric_limits<double>::infinity();
  }

 private:
  struct HeldOffset {
    double t = 0.0;
    Eigen::Vector2d offset = Eigen::Vector2d::Zero();
  };
  Eigen::Vector2d offset_;
  StuckSensorWatch stuck_watch_;
  long samples_ = 0;
  std::array<HeldOffset, 3> recent_;  // the newest sample's, the previous, the one before
  std::array<HeldOffset, 2> logged_;  // the latest logged offset, the one before
  int logged_count_ = 0;
  std::array<int, 2> readings_{};
  std::array<double, 2> first_reading_t_{};  // s, each sensor's first reading
  std::array<double, 2> last_reading_t_{};   // and its latest
};

// Where Gauss-Newton starts a sample online (the window, the tests'
// chains): the log's first from its readings (FirstAngleGuess,
// InitialState), the others predicted from the newest estimate
// (PredictState).
struct StartState {
  bool first_of_log = false;
  Eigen::Vector2d angle_guess = Eigen::Vector2d::Zero();  // the first's
  StateVector x = StateVector::Zero();
};
// `newest`: the chain's newest sample's estimate and time; null for the
// log's first sample.
StartState OnlineStart(const Model& model, const SampleInputs& in, const StateVector* newest,
                       double newest_t);

// Appends sample `in` to a chain (Chain or ChainProblem) as the online
// window does: started by OnlineStart from `newest_estimate` (ignored for
// an empty chain), then the arm offset rates it changes, the newest
// one-sided and the previous central (the log's first sample keeps its
// rate of zero). `inputs` has taken the sample (it gave `in`).
template <typename ChainLike>
void AppendOnline(const Model& model, const SampleInputs& in, const InputBuilder& inputs,
                  const StateVector& newest_estimate, ChainLike* chain) {
  const std::size_t n = chain->size();
  const StartState start =
      OnlineStart(model, in, n == 0 ? nullptr : &newest_estimate,
                  n == 0 ? 0.0 : chain->sample(n - 1).t);
  chain->Append(in.t, in.reading, in.arm_offset, start.first_of_log, start.angle_guess, start.x,
                in.stuck);
  if (n == 0) return;
  chain->SetArmOffsetRate(n, inputs.NewestArmOffsetRate());
  if (!inputs.previous_is_first()) chain->SetArmOffsetRate(n - 1, inputs.PreviousArmOffsetRate());
}

// Batch's inputs, over the whole log at once so that where a segment starts
// changes none of them.
struct LogInputs {
  // A running median of each sensor's readings (robust to the outliers a
  // plain start would put into the first linearization): the angles
  // Gauss-Newton starts from.
  std::array<std::vector<double>, 2> start_theta;
  // Each row's held arm offset and its rate (central differences, one-sided
  // at the ends); both empty where the log gives no offset: the model's on
  // every row, its rate exactly 0, with no arrays of the log's length.
  std::vector<Eigen::Vector2d> arm_offset;
  std::vector<Eigen::Vector2d> arm_offset_dot;
  Eigen::Vector2d model_arm_offset = Eigen::Vector2d::Zero();
  std::vector<char> stuck;

  Eigen::Vector2d ArmOffset(std::size_t k) const {
    return arm_offset.empty() ? model_arm_offset : arm_offset[k];
  }
  Eigen::Vector2d ArmOffsetDot(std::size_t k) const {
    return arm_offset_dot.empty() ? Eigen::Vector2d::Zero() : arm_offset_dot[k];
  }
  Eigen::Vector2d reading_intervals = Eigen::Vector2d::Ones();  // MeanReadingIntervals
};
LogInputs BuildLogInputs(const Model& model, const TactileLog& log, double stuck_seconds);
// Batch's start of row k: the angles from start_theta, l from eq. 11
// (InitialState), the slip advanced by eq. 12 from `previous` (the row
// before's start; null for a segment's first row).
StateVector BatchStart(const Model& model, const LogInputs& in, std::size_t k,
                       const StateVector* previous, Eigen::Vector2d* angle_guess);

// The log's mean sample interval (s); 1 for a log of fewer than two.
double MeanSampleInterval(const TactileLog& log);

// The smoother's time constant under `prior`, in samples dt apart: each
// angle's is about lambda^(-1/(m + 1)), lambda = sqrt(q dt^(2m + 1)) /
// sigma (m = 1 constant velocity, 2 constant acceleration); the slower
// angle's. Infinite when an angle has no lambda > 0. The window covers
// kMemoryTimeConstants of them (WindowForPrior), a batch segment's overlap
// 18 (batch_estimator.cc).
double PriorTimeConstantSamples(const MotionPrior& prior, double dt);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_CHAIN_INPUTS_H_
