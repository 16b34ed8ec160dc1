// Internal: the parts of a simulation shared by the paper's object and an
// object of N links: sensors' sample times, the readings' noise, and the
// motions that are drawn at random (scenario.h's RateProfile): white-noise-
// acceleration and white-noise-jerk random walks and rest-and-move motion.
// Each draws from a stream of its own, so that switching one on leaves the
// other draws of a simulation alone.
#ifndef CRADLE_SRC_SIMULATED_MOTION_H_
#define CRADLE_SRC_SIMULATED_MOTION_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "Eigen/Cholesky"
#include "Eigen/Core"
#include "cradle/scenario.h"
#include "solver/white_noise.h"
#include "util/random.h"

namespace cradle {
namespace internal {

// The random part of a rate profile's derivative: a white-noise-jerk process
// (value, rate, acceleration) advanced exactly between increasing times,
// x_{k+1} = F x_k + w_k with F and Q = q WhiteNoiseJerkCovariance(dt) of
// white_noise.h. Q = q S C S with S = diag(dt^(5/2), dt^(3/2), dt^(1/2)) and
// C the constant matrix of Q(1), so that its Cholesky factor is S chol(C):
// well conditioned at any step (Q's entries span dt^5 .. dt).
class RandomWalkAcceleration {
 public:
  RandomWalkAcceleration(double psd, std::uint64_t seed) : psd_(psd), random_(seed) {
    unit_lower_ = WhiteNoiseJerkCovariance(1.0).llt().matrixL();
  }
  // Advances to time t and returns (angle offset, rate offset, acceleration).
  Eigen::Vector3d At(double t) {
    const double dt = t - t_;
    if (psd_ > 0.0 && dt > 0.0) {
      const double root = std::sqrt(dt);
      const Eigen::Vector3d scale(dt * dt * root, dt * root, root);
      const Eigen::Vector3d draw(random_.Gaussian(), random_.Gaussian(), random_.Gaussian());
      state_ = ConstantAccelerationTransition(dt) * state_ +
               std::sqrt(psd_) * scale.asDiagonal() * (unit_lower_ * draw);
    }
    t_ = t;
    return state_;
  }

 private:
  double psd_;
  Random random_;
  Eigen::Matrix3d unit_lower_;
  double t_ = 0.0;
  Eigen::Vector3d state_ = Eigen::Vector3d::Zero();
};

// Times at which a sensor samples within [0, duration].
inline std::vector<double> SampleTimes(const SensorTiming& timing, double duration) {
  std::vector<double> times;
  const double slack = 1e-9 * std::max(1.0, duration);
  for (long k = 0;; ++k) {
    const double t = timing.time_offset + static_cast<double>(k) / timing.rate_hz;
    if (t > duration + slack) break;
    times.push_back(t);
  }
  return times;
}

// The random part of a rate profile: a white-noise-acceleration process
// (value, rate) advanced exactly between increasing times.
class RandomWalkRate {
 public:
  RandomWalkRate(double psd, std::uint64_t seed) : psd_(psd), random_(seed) {}
  // Advances to time t and returns (angle offset, rate offset).
  Eigen::Vector2d At(double t) {
    const double dt = t - t_;
    if (psd_ > 0.0 && dt > 0.0) {
      const Eigen::Matrix2d lower =
          (psd_ * internal::WhiteNoiseAccelerationCovariance(dt)).llt().matrixL();
      const Eigen::Vector2d draw(random_.Gaussian(), random_.Gaussian());
      state_ = Eigen::Vector2d(state_(0) + dt * state_(1), state_(1)) + lower * draw;
    }
    t_ = t;
    return state_;
  }

 private:
  double psd_;
  internal::Random random_;
  double t_ = 0.0;
  Eigen::Vector2d state_ = Eigen::Vector2d::Zero();
};

// "at t = 0.5 s: ", the start of a simulation error.
inline std::string AtTime(double t) {
  std::ostringstream out;
  out << "at t = " << t << " s: ";
  return out.str();
}

// One reading of a skin under `noise` (Gaussian, outliers, taxel
// quantization, dropouts: NaN). Every reading consumes the same number of
// draws whatever the noise settings, so that switching one effect on leaves
// the others' draws alone.
inline double Measure(const SensorNoiseModel& noise, double theta_true, Random* random) {
  const double gaussian = random->Gaussian();
  const double outlier_draw = random->Uniform();
  const double outlier_value = 2.0 * random->Uniform() - 1.0;
  const double dropout_draw = random->Uniform();
  double reading = theta_true + noise.theta_std * gaussian;
  if (outlier_draw < noise.outlier_fraction) {
    reading += noise.outlier_amplitude * outlier_value;
  }
  if (noise.taxel_pitch > 0.0) {
    reading = noise.taxel_pitch * std::round(reading / noise.taxel_pitch);
  }
  return dropout_draw < noise.dropout_fraction ? std::nan("") : reading;
}

// The rest-and-move part of a rate profile (RestAndMove), its moves drawn
// up front for the whole duration.
class RestAndMovePath {
 public:
  RestAndMovePath(const RestAndMove& motion, double duration, std::uint64_t seed) {
    if (!motion.enabled) return;
    Random random(seed);
    auto uniform = [&](double min, double max) { return min + (max - min) * random.Uniform(); };
    double t = 0.0, offset = 0.0;
    while (t <= duration) {
      // Every move takes the same four draws, so that the schedule of one
      // setting is a prefix of a longer log's.
      const double rest = uniform(motion.rest_min, motion.rest_max);
      const double magnitude = uniform(motion.amplitude_min, motion.amplitude_max);
      double amplitude = random.Uniform() < 0.5 ? -magnitude : magnitude;
      const double length = uniform(motion.move_min, motion.move_max);
      if (std::abs(offset + amplitude) > motion.max_excursion) amplitude = -amplitude;
      moves_.push_back({t + rest, length, offset, amplitude});
      t += rest + length;
      offset += amplitude;
    }
  }
  bool enabled() const { return !moves_.empty(); }
  // The offset from the initial angle and its rate at time t:
  //   offset = from + a s(tau), rate = a s'(tau) / T, tau = (t - start) / T,
  //   s = 10 tau^3 - 15 tau^4 + 6 tau^5, s' = 30 tau^2 (1 - tau)^2;
  // before a move's start, its `from` at rate 0.
  void At(double t, double* offset, double* rate) const {
    // The last move starting at or before t.
    auto next = std::upper_bound(moves_.begin(), moves_.end(), t,
                                 [](double time, const Move& m) { return time < m.start; });
    if (next == moves_.begin()) {
      *offset = 0.0;
      *rate = 0.0;
      return;
    }
    const Move& m = *(next - 1);
    const double tau = (t - m.start) / m.duration;
    if (tau >= 1.0) {
      *offset = m.from + m.amplitude;
      *rate = 0.0;
      return;
    }
    const double tau3 = tau * tau * tau;
    *offset = m.from + m.amplitude * tau3 * (10.0 + tau * (-15.0 + 6.0 * tau));
    *rate = m.amplitude * 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / m.duration;
  }

 private:
  struct Move {
    double start, duration, from, amplitude;  // s, s, rad, rad
  };
  std::vector<Move> moves_;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_SIMULATED_MOTION_H_
