#include "solver/chain_inputs.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cradle/kinematics.h"
#include "solver/arm_offset_rate.h"
#include "solver/sample_start.h"

namespace cradle {
namespace internal {

InputBuilder::InputBuilder(const Eigen::Vector2d& initial_arm_offset, double stuck_seconds)
    : offset_(initial_arm_offset), stuck_watch_(stuck_seconds) {}

SampleInputs InputBuilder::Add(const TactileSample& sample) {
  SampleInputs in;
  in.t = sample.t;
  in.reading = {sample.theta1, sample.theta2};
  if (sample.has_arm_offset()) {
    offset_ = sample.arm_offset;
    logged_[1] = logged_[0];
    logged_[0] = {sample.t, sample.arm_offset};
    ++logged_count_;
  }
  in.arm_offset = offset_;
  in.stuck = stuck_watch_.Add(sample.t, in.reading);
  recent_[2] = recent_[1];
  recent_[1] = recent_[0];
  recent_[0] = {sample.t, offset_};
  ++samples_;
  for (int j = 0; j < 2; ++j) {
    if (std::isnan(in.reading[j])) continue;
    if (readings_[j]++ == 0) first_reading_t_[j] = sample.t;
    last_reading_t_[j] = sample.t;
  }
  return in;
}

Eigen::Vector2d InputBuilder::NewestArmOffsetRate() const {
  return ArmOffsetRate(recent_[1].t, recent_[1].offset, recent_[0].t, recent_[0].offset);
}

Eigen::Vector2d InputBuilder::PreviousArmOffsetRate() const {
  const HeldOffset& before = previous_is_first() ? recent_[1] : recent_[2];
  return ArmOffsetRate(before.t, before.offset, recent_[0].t, recent_[0].offset);
}

Eigen::Vector2d InputBuilder::LoggedArmOffsetRate() const {
  if (logged_count_ < 2) return Eigen::Vector2d::Zero();
  return ArmOffsetRate(logged_[1].t, logged_[1].offset, logged_[0].t, logged_[0].offset);
}

Eigen::Vector2d InputBuilder::MeanReadingIntervals() const {
  Eigen::Vector2d interval = Eigen::Vector2d::Ones();
  for (int j = 0; j < 2; ++j) {
    if (readings_[j] > 1) {
      interval(j) =
          (last_reading_t_[j] - first_reading_t_[j]) / static_cast<double>(readings_[j] - 1);
    }
  }
  return interval;
}

StartState OnlineStart(const Model& model, const SampleInputs& in, const StateVector* newest,
                       double newest_t) {
  StartState start;
  if (newest == nullptr) {
    start.first_of_log = true;
    start.angle_guess = FirstAngleGuess(in.reading);
    start.x = InitialState(model, start.angle_guess, in.arm_offset);
  } else {
    start.x = PredictState(model, *newest, in.t - newest_t, in.arm_offset);
  }
  return start;
}

namespace {

// start_theta: each row's median of the 9 readings of the sensor centred on
// its latest reading at or before the row.
void RunningMedians(const TactileLog& log, LogInputs* in) {
  const std::size_t n = log.samples.size();
  for (int j = 0; j < 2; ++j) {
    std::vector<std::size_t> rows;
    std::vector<double> readings;
    for (std::size_t k = 0; k < n; ++k) {
      const double r = j == 0 ? log.samples[k].theta1 : log.samples[k].theta2;
      if (!std::isnan(r)) {
        rows.push_back(k);
        readings.push_back(r);
      }
    }
    in->start_theta[j].assign(n, std::nan(""));
    if (readings.empty()) continue;
    constexpr std::size_t kHalfWidth = 4;  // median of 9 readings
    std::size_t next = 0;                  // first reading after row k
    std::vector<double> window;
    for (std::size_t k = 0; k < n; ++k) {
      while (next < rows.size() && rows[next] <= k) ++next;
      const std::size_t centre = next == 0 ? 0 : next - 1;
      const std::size_t lo = centre >= kHalfWidth ? centre - kHalfWidth : 0;
      const std::size_t hi = std::min(readings.size(), centre + kHalfWidth + 1);
      window.assign(readings.begin() + static_cast<long>(lo),
                    readings.begin() + static_cast<long>(hi));
      std::nth_element(window.begin(), window.begin() + static_cast<long>(window.size() / 2),
                       window.end());
      in->start_theta[j][k] = window[window.size() / 2];
    }
  }
}

}  // namespace

LogInputs BuildLogInputs(const Model& model, const TactileLog& log, double stuck_seconds) {
  const std::size_t n = log.samples.size();
  LogInputs in;
  RunningMedians(log, &in);
  in.model_arm_offset = model.arm_offset;
  const bool any_arm_offset = std::any_of(log.samples.begin(), log.samples.end(),
                                          [](const TactileSample& s) { return s.has_arm_offset(); });
  if (any_arm_offset) {
    in.arm_offset.resize(n);
    in.arm_offset_dot.resize(n, Eigen::Vector2d::Zero());
  }
  in.stuck.resize(n);
  InputBuilder builder(model.arm_offset, stuck_seconds);
  for (std::size_t k = 0; k < n; ++k) {
    const SampleInputs s = builder.Add(log.samples[k]);
    in.stuck[k] = s.stuck;
    if (!any_arm_offset) continue;
    in.arm_offset[k] = s.arm_offset;
    // Row k - 1's neighbours are both known now.
    if (k > 0) in.arm_offset_dot[k - 1] = builder.PreviousArmOffsetRate();
  }
  if (any_arm_offset && n > 1) in.arm_offset_dot[n - 1] = builder.NewestArmOffsetRate();
  in.reading_intervals = builder.MeanReadingIntervals();
  return in;
}

StateVector BatchStart(const Model& model, const LogInputs& in, std::size_t k,
                       const StateVector* previous, Eigen::Vector2d* angle_guess) {
  *angle_guess = FirstAngleGuess({in.start_theta[0][k], in.start_theta[1][k]});
  StateVector x = InitialState(model, *angle_guess, in.ArmOffset(k));
  if (previous != nullptr) {
    x.segment<2>(StateIndex::kSlip) =
        previous->segment<2>(StateIndex::kSlip) +
        Slip<double>(x.segment<2>(StateIndex::kL) - previous->segment<2>(StateIndex::kL),
                     x.segment<2>(StateIndex::kTheta) - previous->segment<2>(StateIndex::kTheta),
                     model.arm_radius);
  }
  return x;
}

double MeanSampleInterval(const TactileLog& log) {
  const std::size_t n = log.samples.size();
  return n > 1 ? (log.samples[n - 1].t - log.samples[0].t) / static_cast<double>(n - 1) : 1.0;
}

double PriorTimeConstantSamples(const MotionPrior& prior, double dt) {
  double samples = 0.0;
  for (int j = 0; j < 2; ++j) {
    const int m = prior.model[j] == MotionModel::kConstantAcceleration ? 2 : 1;
    const double lambda = std::sqrt(prior.psd(j) * std::pow(dt, 2 * m + 1)) / prior.reading_std(j);
    if (!(lambda > 0.0)) return std::numeric_limits<double>::infinity();
    samples = std::max(samples, std::pow(lambda, -1.0 / (m + 1)));
  }
  return samples;
}

}  // namespace internal
}  // namespace cradle
