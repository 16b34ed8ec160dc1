#include "motion_prior_tuner.h"

#include <algorithm>
#include <cmath>

namespace cradle {
namespace {

constexpr double kLogTwoPi = 1.8378770664093453;
constexpr double kPi = 3.14159265358979323846;
// Readings through which the filters' start is fitted.
constexpr std::size_t kStartReadings = 5;

double Median(std::vector<double>* values) {
  const auto middle = values->begin() + static_cast<long>(values->size() / 2);
  std::nth_element(values->begin(), middle, values->end());
  return *middle;
}

}  // namespace

MotionPriorTuner::MotionPriorTuner(double theta_std, double min_log10_psd,
                                   double max_log10_psd, double log10_step, double outlier_share)
    : theta_std_(std::max(theta_std, 1e-9)),
      log_inlier_weight_(std::log1p(-outlier_share)),
      log_outlier_density_(std::log(outlier_share / (2.0 * kPi))) {
  for (double e = min_log10_psd; e <= max_log10_psd + 1e-9; e += log10_step) {
    log10_psd_.push_back(e);
    psd_.push_back(std::pow(10.0, e));
  }
  for (Sensor& sensor : sensors_) sensor.filters.resize(log10_psd_.size());
}

void MotionPriorTuner::Add(int sensor_index, double t, double reading) {
  Sensor& sensor = sensors_[sensor_index];
  ++sensor.readings;
  if (sensor.first.size() < kStartReadings) {
    sensor.first.emplace_back(t, reading);
    if (sensor.first.size() < kStartReadings) return;
    // Start every filter on a robust line through the first readings
    // (Theil-Sen: the median of the pairwise slopes, then the median
    // intercept), which one or two outliers among them cannot move.
    const auto& first = sensor.first;
    const double t0 = first.front().first;
    std::vector<double> slopes, intercepts;
    for (std::size_t i = 0; i < first.size(); ++i) {
      for (std::size_t j = i + 1; j < first.size(); ++j) {
        slopes.push_back((first[j].second - first[i].second) / (first[j].first - first[i].first));
      }
    }
    const double slope = Median(&slopes);
    for (const auto& [time, value] : first) intercepts.push_back(value - slope * (time - t0));
    const double intercept = Median(&intercepts);
    const double span = std::max(first.back().first - t0, 1e-6);
    for (Filter& f : sensor.filters) {
      f.mean << intercept, slope;
      f.covariance << 2.0 * theta_std_ * theta_std_, 0.0, 0.0,
          8.0 * theta_std_ * theta_std_ / (span * span);
    }
    sensor.last_t = sensor.first.front().first;
    for (const auto& [time, value] : sensor.first) Step(&sensor, time, value);
    return;
  }
  Step(&sensor, t, reading);
}

void MotionPriorTuner::Step(Sensor* sensor, double t, double reading) {
  const double variance = theta_std_ * theta_std_;
  const double dt = t - sensor->last_t;
  Eigen::Matrix2d transition;
  transition << 1.0, dt, 0.0, 1.0;
  Eigen::Matrix2d unit_noise;
  unit_noise << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
  for (std::size_t i = 0; i < sensor->filters.size(); ++i) {
    Filter& f = sensor->filters[i];
    f.mean = transition * f.mean;
    f.covariance = transition * f.covariance * transition.transpose() +
                   psd_[i] * unit_noise;
    const double innovation = reading - f.mean(0);
    const double s = f.covariance(0, 0) + variance;
    const double log_inlier =
        log_inlier_weight_ - 0.5 * (kLogTwoPi + std::log(s) + innovation * innovation / s);
    const double high = std::max(log_inlier, log_outlier_density_);
    const double low = std::min(log_inlier, log_outlier_density_);
    f.log_likelihood += high + std::log1p(std::exp(low - high));
    if (log_outlier_density_ > log_inlier) continue;  // an outlier: no update
    const Eigen::Vector2d gain = f.covariance.col(0) / s;
    f.mean += gain * innovation;
    f.covariance -= gain * f.covariance.row(0);
    f.covariance = 0.5 * (f.covariance + f.covariance.transpose());
  }
  sensor->last_t = t;
}

Eigen::Vector2d MotionPriorTuner::BestPsd(double fallback, int min_readings,
                                          std::array<bool, 2>* at_edge) const {
  Eigen::Vector2d best;
  if (at_edge != nullptr) *at_edge = {false, false};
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
    if (at_edge != nullptr) {
      (*at_edge)[j] = argmax == 0 || argmax + 1 == sensor.filters.size();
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
