#include "cradle/motion_prior_tuner.h"

#include <algorithm>
#include <cmath>

namespace cradle {
namespace {

// Prior std of an angle's rate before its second reading, rad/s.
constexpr double kInitialRateStd = 3.0;
constexpr double kLogTwoPi = 1.8378770664093453;

}  // namespace

MotionPriorTuner::MotionPriorTuner(double theta_std, double min_log10_psd,
                                   double max_log10_psd, double log10_step, double gate)
    : theta_std_(std::max(theta_std, 1e-9)), gate_(gate) {
  for (double e = min_log10_psd; e <= max_log10_psd + 1e-9; e += log10_step) {
    log10_psd_.push_back(e);
  }
  for (Sensor& sensor : sensors_) sensor.filters.resize(log10_psd_.size());
}

void MotionPriorTuner::Add(int sensor_index, double t, double reading) {
  Sensor& sensor = sensors_[sensor_index];
  const double variance = theta_std_ * theta_std_;
  if (sensor.readings == 0) {
    for (Filter& f : sensor.filters) {
      f.mean << reading, 0.0;
      f.covariance << variance, 0.0, 0.0, kInitialRateStd * kInitialRateStd;
    }
  } else {
    const double dt = t - sensor.last_t;
    Eigen::Matrix2d transition;
    transition << 1.0, dt, 0.0, 1.0;
    Eigen::Matrix2d unit_noise;
    unit_noise << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
    for (std::size_t i = 0; i < sensor.filters.size(); ++i) {
      Filter& f = sensor.filters[i];
      f.mean = transition * f.mean;
      f.covariance = transition * f.covariance * transition.transpose() +
                     std::pow(10.0, log10_psd_[i]) * unit_noise;
      const double innovation = reading - f.mean(0);
      const double s = f.covariance(0, 0) + variance;
      const double normalized = std::abs(innovation) / std::sqrt(s);
      if (normalized > gate_) {
        // Huber-like: linear beyond the gate, and no update.
        f.log_likelihood -= 0.5 * (kLogTwoPi + std::log(s)) + gate_ * normalized - 0.5 * gate_ * gate_;
        continue;
      }
      f.log_likelihood -= 0.5 * (kLogTwoPi + std::log(s) + innovation * innovation / s);
      const Eigen::Vector2d gain = f.covariance.col(0) / s;
      f.mean += gain * innovation;
      f.covariance -= gain * f.covariance.row(0);
      f.covariance = 0.5 * (f.covariance + f.covariance.transpose());
    }
  }
  sensor.last_t = t;
  ++sensor.readings;
}

Eigen::Vector2d MotionPriorTuner::BestPsd(double fallback, int min_readings) const {
  Eigen::Vector2d best;
  for (int j = 0; j < 2; ++j) {
    const Sensor& sensor = sensors_[j];
    if (sensor.readings < min_readings) {
      best(j) = fallback;
      continue;
    }
    std::size_t argmax = 0;
    for (std::size_t i = 1; i < sensor.filters.size(); ++i) {
      if (sensor.filters[i].log_likelihood > sensor.filters[argmax].log_likelihood) argmax = i;
    }
    double e = log10_psd_[argmax];
    if (argmax > 0 && argmax + 1 < sensor.filters.size()) {
      // Vertex of the parabola through the best grid point and its neighbours.
      const double y0 = sensor.filters[argmax - 1].log_likelihood;
      const double y1 = sensor.filters[argmax].log_likelihood;
      const double y2 = sensor.filters[argmax + 1].log_likelihood;
      const double curvature = y0 - 2.0 * y1 + y2;
      if (curvature < 0.0) {
        const double h = log10_psd_[1] - log10_psd_[0];
        e += std::clamp(0.5 * h * (y0 - y2) / curvature, -h, h);
      }
    }
    best(j) = std::pow(10.0, e);
  }
  return best;
}

}  // namespace cradle
