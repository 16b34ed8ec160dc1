#include "motion_prior_tuner.h"

#include "Eigen/Cholesky"
#include "white_noise.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cradle {
namespace {

constexpr double kLogTwoPi = 1.8378770664093453;
constexpr double kPi = 3.14159265358979323846;
// Readings through which the filters' start is fitted.
constexpr std::size_t kStartReadings = 5;
// Inliers before a filter's own running sigma replaces the model's in the
// outlier test.
constexpr int kOwnSigmaAfter = 10;
// The estimated reading std stays within this factor of the stated one.
constexpr double kStdRange = 10.0;
constexpr double kEarlyStdFactor = 3.0;

double Median(std::vector<double>* values) {
  const auto middle = values->begin() + static_cast<long>(values->size() / 2);
  std::nth_element(values->begin(), middle, values->end());
  return *middle;
}

// The transition over dt and the unit-PSD discrete noise (white_noise.h).
void Discretize(double dt, Eigen::Matrix2d* transition, Eigen::Matrix2d* noise) {
  *transition = internal::ConstantVelocityTransition(dt);
  *noise = internal::WhiteNoiseAccelerationCovariance(dt);
}
void Discretize(double dt, Eigen::Matrix3d* transition, Eigen::Matrix3d* noise) {
  *transition = internal::ConstantAccelerationTransition(dt);
  *noise = internal::WhiteNoiseJerkCovariance(dt);
}

// The prediction x = F x, P = F P F^T + lambda Q_unit for the transitions
// of white_noise.h (unit upper triangular: F = [1 dt; 0 1] or
// [1 dt dt^2/2; 0 1 dt; 0 0 1]), written out on the upper triangle: the
// filter banks run about 200 of these per reading, and the general 3 x 3
// products cost twice as much.
void Predict(const Eigen::Matrix2d& f, double lambda, const Eigen::Matrix2d& unit_noise,
             Eigen::Vector2d* mean, Eigen::Matrix2d* covariance) {
  const double dt = f(0, 1);
  Eigen::Matrix2d& p = *covariance;
  (*mean)(0) += dt * (*mean)(1);
  const double p01 = p(0, 1) + dt * p(1, 1);
  p(0, 0) += dt * (p(0, 1) + p01) + lambda * unit_noise(0, 0);
  p(0, 1) = p01 + lambda * unit_noise(0, 1);
  p(1, 1) += lambda * unit_noise(1, 1);
  p(1, 0) = p(0, 1);
}
void Predict(const Eigen::Matrix3d& f, double lambda, const Eigen::Matrix3d& unit_noise,
             Eigen::Vector3d* mean, Eigen::Matrix3d* covariance) {
  const double dt = f(0, 1), h = f(0, 2);
  Eigen::Matrix3d& p = *covariance;
  Eigen::Vector3d& m = *mean;
  m(0) += dt * m(1) + h * m(2);
  m(1) += dt * m(2);
  // Rows of F P: r0 = P0 + dt P1 + h P2, r1 = P1 + dt P2, r2 = P2.
  const double r00 = p(0, 0) + dt * p(1, 0) + h * p(2, 0);
  const double r01 = p(0, 1) + dt * p(1, 1) + h * p(2, 1);
  const double r02 = p(0, 2) + dt * p(1, 2) + h * p(2, 2);
  const double r11 = p(1, 1) + dt * p(2, 1);
  const double r12 = p(1, 2) + dt * p(2, 2);
  // (F P) F^T, upper triangle.
  p(0, 0) = r00 + dt * r01 + h * r02 + lambda * unit_noise(0, 0);
  p(0, 1) = r01 + dt * r02 + lambda * unit_noise(0, 1);
  p(0, 2) = r02 + lambda * unit_noise(0, 2);
  p(1, 1) = r11 + dt * r12 + lambda * unit_noise(1, 1);
  p(1, 2) = r12 + lambda * unit_noise(1, 2);
  p(2, 2) += lambda * unit_noise(2, 2);
  p(1, 0) = p(0, 1);
  p(2, 0) = p(0, 2);
  p(2, 1) = p(1, 2);
}

// The grid value at argmax, moved to the vertex of the parabola through it
// and its neighbours (by at most a grid step) where both are finite and the
// parabola opens downwards.
double RefinedLog10Psd(const std::vector<double>& log10_psd,
                       const std::vector<double>& log_likelihood, std::size_t argmax) {
  double e = log10_psd[argmax];
  if (argmax == 0 || argmax + 1 >= log10_psd.size()) return e;
  const double y0 = log_likelihood[argmax - 1], y1 = log_likelihood[argmax],
               y2 = log_likelihood[argmax + 1];
  if (!std::isfinite(y0) || !std::isfinite(y2)) return e;
  const double curvature = y0 - 2.0 * y1 + y2;
  if (curvature < 0.0) {
    const double h = log10_psd[1] - log10_psd[0];
    e += std::clamp(0.5 * h * (y0 - y2) / curvature, -h, h);
  }
  return e;
}

}  // namespace

MotionPriorTuner::MotionPriorTuner(double theta_std, MotionModelChoice choice, bool estimate_std,
                                   double min_std, double outlier_share)
    : theta_std_(std::max(theta_std, 1e-9)),
      estimate_std_(estimate_std),
      min_variance_(std::min(std::max(1.0 / (kStdRange * kStdRange),
                                      min_std * min_std / (theta_std_ * theta_std_)),
                             1.0)),
      max_variance_(kStdRange * kStdRange),
      log_inlier_weight_(std::log1p(-std::clamp(outlier_share, 1e-12, 0.5))),
      log_outlier_density_(std::log(std::clamp(outlier_share, 1e-12, 0.5) / (2.0 * kPi))) {
  const auto fill = [&](Candidates* c, double min_e, double max_e) {
    c->enabled = true;
    for (double e = min_e; e <= max_e + 1e-9; e += kLog10PsdStep) {
      c->log10_psd.push_back(e);
      c->ratio.push_back(std::pow(10.0, e) / (theta_std_ * theta_std_));
    }
  };
  if (choice != MotionModelChoice::kConstantAcceleration) {
    fill(&velocity_, kMinLog10PsdVelocity, kMaxLog10PsdVelocity);
  }
  if (choice != MotionModelChoice::kConstantVelocity) {
    fill(&acceleration_, kMinLog10PsdAcceleration, kMaxLog10PsdAcceleration);
  }
  for (Sensor& sensor : sensors_) {
    sensor.velocity.resize(velocity_.ratio.size());
    sensor.acceleration.resize(acceleration_.ratio.size());
    if (estimate_std_) {
      sensor.stated_velocity.resize(velocity_.ratio.size());
      sensor.stated_acceleration.resize(acceleration_.ratio.size());
    }
  }
}

template <int N>
void MotionPriorTuner::Start(Filter<N>* f, double intercept, double slope, double span) const {
  // In units of sigma: the line's value and slope to about its own
  // uncertainty, the acceleration loosely (a few sigma over the span).
  f->mean.setZero();
  f->mean(0) = intercept / theta_std_;
  f->mean(1) = slope / theta_std_;
  f->covariance.setZero();
  f->covariance(0, 0) = 2.0;
  f->covariance(1, 1) = 8.0 / (span * span);
  if constexpr (N == 3) f->covariance(2, 2) = 64.0 / (span * span * span * span);
}

void MotionPriorTuner::Add(int sensor_index, double t, double reading) {
  Sensor& sensor = sensors_[sensor_index];
  ++sensor.readings;
  const auto step_all = [&](double time, double value) {
    const double dt = time - sensor.last_t;
    Eigen::Matrix2d transition2, noise2;
    Eigen::Matrix3d transition3, noise3;
    Discretize(dt, &transition2, &noise2);
    Discretize(dt, &transition3, &noise3);
    for (std::size_t i = 0; i < sensor.velocity.size(); ++i) {
      Step(&sensor.velocity[i], velocity_.ratio[i], transition2, noise2, value, estimate_std_);
    }
    for (std::size_t i = 0; i < sensor.acceleration.size(); ++i) {
      Step(&sensor.acceleration[i], acceleration_.ratio[i], transition3, noise3, value,
           estimate_std_);
    }
    for (std::size_t i = 0; i < sensor.stated_velocity.size(); ++i) {
      Step(&sensor.stated_velocity[i], velocity_.ratio[i], transition2, noise2, value, false);
    }
    for (std::size_t i = 0; i < sensor.stated_acceleration.size(); ++i) {
      Step(&sensor.stated_acceleration[i], acceleration_.ratio[i], transition3, noise3, value,
           false);
    }
    sensor.last_t = time;
  };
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
    for (Filter<2>& f : sensor.velocity) Start(&f, intercept, slope, span);
    for (Filter<3>& f : sensor.acceleration) Start(&f, intercept, slope, span);
    for (Filter<2>& f : sensor.stated_velocity) Start(&f, intercept, slope, span);
    for (Filter<3>& f : sensor.stated_acceleration) Start(&f, intercept, slope, span);
    sensor.last_t = t0;
    for (const auto& [time, value] : first) step_all(time, value);
    return;
  }
  step_all(t, reading);
}

template <int N>
void MotionPriorTuner::Step(Filter<N>* f, double lambda,
                            const Eigen::Matrix<double, N, N>& transition,
                            const Eigen::Matrix<double, N, N>& unit_noise, double reading,
                            bool own_sigma) const {
  Predict(transition, lambda, unit_noise, &f->mean, &f->covariance);
  const double innovation = reading / theta_std_ - f->mean(0);  // in units of theta_std_
  const double s = f->covariance(0, 0) + 1.0;
  // The outlier test at this filter's own sigma so far (in units of
  // theta_std_), once it has kOwnSigmaAfter inliers.
  // Until then, with the std estimated, against kEarlyStdFactor times the
  // stated one: tested against an understated std, too many readings would
  // be outliers and bias every later choice; against a much larger one, an
  // early outlier would inflate the filter's own std for good.
  double sigma_squared = 1.0;
  if (own_sigma) {
    sigma_squared = f->inliers >= kOwnSigmaAfter
                        ? std::clamp(f->sum_normalized_squares / f->inliers, min_variance_,
                                     max_variance_)
                        : kEarlyStdFactor * kEarlyStdFactor;
  }
  // log(sigma^2 s theta_std^2), recomputed only when its argument moves by
  // 0.1 % (s and sigma settle quickly; a log per filter and reading was
  // most of the tuner's time).
  const double argument = sigma_squared * s * theta_std_ * theta_std_;
  if (std::abs(argument - f->log_argument) > 1e-3 * f->log_argument) {
    f->log_argument = argument;
    f->log_of_argument = std::log(argument);
  }
  const double log_inlier =
      log_inlier_weight_ -
      0.5 * (kLogTwoPi + f->log_of_argument + innovation * innovation / (sigma_squared * s));
  if (log_outlier_density_ > log_inlier) {  // an outlier: no update
    ++f->outliers;
    return;
  }
  ++f->inliers;
  f->sum_normalized_squares += innovation * innovation / s;
  // sum log s as a product, its log taken before it could overflow (s >= 1).
  f->variance_product *= s;
  if (f->variance_product > 1e150) {
    f->sum_log_variance += std::log(f->variance_product);
    f->variance_product = 1.0;
  }
  // The measurement update of the first state, P -= P e0 e0^T P / s, on
  // the upper triangle, mirrored (symmetric by construction).
  const Eigen::Matrix<double, N, 1> p0 = f->covariance.col(0);
  f->mean += p0 * (innovation / s);
  for (int c = 0; c < N; ++c) {
    for (int r = 0; r <= c; ++r) {
      f->covariance(r, c) -= p0(r) * p0(c) / s;
      f->covariance(c, r) = f->covariance(r, c);
    }
  }
}

template <int N>
double MotionPriorTuner::LogLikelihood(const Filter<N>& f, bool profile_std,
                                       double* variance) const {
  double sigma_squared = 1.0;
  if (profile_std && f.inliers > 0) {
    // Within kStdRange of the stated std either way (noise-free readings
    // would otherwise drive it to zero), and at least the quantization's.
    sigma_squared =
        std::clamp(f.sum_normalized_squares / f.inliers, min_variance_, max_variance_);
  }
  return LogLikelihoodAt(f, sigma_squared, variance);
}

template <int N>
double MotionPriorTuner::LogLikelihoodAt(const Filter<N>& f, double sigma_squared,
                                         double* variance) const {
  // The densities per radian, like the outliers' (candidates differ in how
  // many readings they call outliers).
  const double n = f.inliers;
  *variance = sigma_squared * theta_std_ * theta_std_;
  return n * log_inlier_weight_ + f.outliers * log_outlier_density_ -
         0.5 * (n * (kLogTwoPi + std::log(*variance)) + f.sum_log_variance +
                std::log(f.variance_product) +
                f.sum_normalized_squares / sigma_squared);
}

template <int N>
MotionPriorTuner::Choice MotionPriorTuner::BestOf(const std::vector<Filter<N>>& filters,
                                                  const Candidates& candidates,
                                                  bool profile_std) const {
  Choice choice{-std::numeric_limits<double>::infinity(), 0.0, theta_std_, false};
  if (filters.empty()) return choice;
  std::vector<double> log_likelihood(filters.size()), variance(filters.size());
  std::size_t argmax = 0;
  for (std::size_t i = 0; i < filters.size(); ++i) {
    log_likelihood[i] = LogLikelihood(filters[i], profile_std, &variance[i]);
    if (log_likelihood[i] > log_likelihood[argmax]) argmax = i;
  }
  choice.log_likelihood = log_likelihood[argmax];
  double e = RefinedLog10Psd(candidates.log10_psd, log_likelihood, argmax);
  std::size_t chosen = argmax;
  if (psd_upper_margin_ > 0.0 && std::isfinite(choice.log_likelihood) &&
      log_likelihood[0] >= choice.log_likelihood - psd_upper_margin_) {
    // The likelihood-ratio interval's upper end, where the log-likelihood
    // crosses max - margin (linear between grid points).
    const double floor = choice.log_likelihood - psd_upper_margin_;
    while (chosen + 1 < filters.size() && log_likelihood[chosen + 1] >= floor) ++chosen;
    e = std::max(e, candidates.log10_psd[chosen]);
    if (chosen + 1 < filters.size() && std::isfinite(log_likelihood[chosen + 1])) {
      const double drop = log_likelihood[chosen] - log_likelihood[chosen + 1];
      const double h = candidates.log10_psd[chosen + 1] - candidates.log10_psd[chosen];
      if (drop > 0.0) {
        e = std::max(e, candidates.log10_psd[chosen] +
                            h * std::clamp((log_likelihood[chosen] - floor) / drop, 0.0, 1.0));
      }
    }
  }
  // Whether the q used is an end of the grid (the likelihood may go on
  // rising beyond it).
  choice.at_edge = chosen == 0 || chosen + 1 == filters.size();
  // q = lambda sigma^2: the grid's q at the model's std, rescaled to the
  // std the data chose at that lambda (sigma is profiled per lambda, so
  // (lambda, sigma) is a point of the profile likelihood).
  const double std_ratio_squared = variance[chosen] / (theta_std_ * theta_std_);
  choice.psd = std::pow(10.0, e) * std_ratio_squared;
  choice.reading_std = std::sqrt(variance[chosen]);
  return choice;
}

MotionPriorTuner::Choice MotionPriorTuner::BestModel(const Sensor& sensor, bool stated,
                                                     MotionModel* model) const {
  const Choice velocity = stated ? BestOf(sensor.stated_velocity, velocity_, false)
                                 : BestOf(sensor.velocity, velocity_, estimate_std_);
  const Choice acceleration = stated ? BestOf(sensor.stated_acceleration, acceleration_, false)
                                     : BestOf(sensor.acceleration, acceleration_, estimate_std_);
  const bool use_acceleration = acceleration.log_likelihood > velocity.log_likelihood;
  *model = use_acceleration ? MotionModel::kConstantAcceleration : MotionModel::kConstantVelocity;
  return use_acceleration ? acceleration : velocity;
}

bool MotionPriorTuner::KeepsStatedStd(double reading_std) const {
  const double ratio = reading_std / theta_std_;
  return ratio <= kKeepStatedStdFactor && ratio >= 1.0 / kKeepStatedStdFactor;
}

MotionPrior MotionPriorTuner::Best(const MotionPrior& fallback, int min_readings,
                                   std::array<bool, 2>* at_edge) const {
  MotionPrior best = fallback;
  if (at_edge != nullptr) *at_edge = {false, false};
  for (int j = 0; j < 2; ++j) {
    const Sensor& sensor = sensors_[j];
    if (sensor.readings < min_readings || sensor.first.size() < kStartReadings) continue;
    MotionModel model = MotionModel::kConstantVelocity;
    Choice chosen = BestModel(sensor, false, &model);
    // Near the stated std the stated one is kept (and q chosen at it, by
    // the filters that test outliers against it).
    if (estimate_std_ && KeepsStatedStd(chosen.reading_std)) {
      chosen = BestModel(sensor, true, &model);
    }
    best.model[j] = model;
    best.psd(j) = chosen.psd;
    best.reading_std(j) = chosen.reading_std;
    if (at_edge != nullptr) (*at_edge)[j] = chosen.at_edge;
  }
  return best;
}

MotionPrior MotionPriorTuner::Choose(const MotionPrior& start, bool psd_fixed, int min_readings,
                                     std::array<bool, 2>* at_edge) const {
  if (!psd_fixed) return Best(start, min_readings, at_edge);
  if (at_edge != nullptr) *at_edge = {false, false};
  MotionPrior chosen = start;
  for (int j = 0; j < 2; ++j) {
    if (readings(j) >= min_readings) {
      chosen.reading_std(j) = StdAtPsd(j, start.model[j], start.psd(j));
    }
  }
  return chosen;
}

bool MotionPriorTuner::BestFor(int sensor, MotionModel model, double* psd, double* reading_std,
                               bool* at_edge) const {
  const Sensor& s = sensors_[sensor];
  if (s.first.size() < kStartReadings) return false;
  const auto best_of = [&](bool stated) {
    if (model == MotionModel::kConstantVelocity) {
      return stated ? BestOf(s.stated_velocity, velocity_, false)
                    : BestOf(s.velocity, velocity_, estimate_std_);
    }
    return stated ? BestOf(s.stated_acceleration, acceleration_, false)
                  : BestOf(s.acceleration, acceleration_, estimate_std_);
  };
  Choice choice = best_of(false);
  if (estimate_std_ && KeepsStatedStd(choice.reading_std)) choice = best_of(true);
  if (!std::isfinite(choice.log_likelihood)) return false;
  *psd = choice.psd;
  *reading_std = choice.reading_std;
  *at_edge = choice.at_edge;
  return true;
}

template <int N>
double MotionPriorTuner::StdAtPsdOf(const std::vector<Filter<N>>& filters,
                                    const Candidates& candidates, double psd) const {
  // Filter i runs lambda_i = 10^e_i / theta_std^2; with q fixed it is the
  // filter of sigma^2 = q / lambda_i, i.e. q / 10^e_i in units of
  // theta_std^2. The most likely of those.
  const std::size_t n = filters.size();
  std::vector<double> log_likelihood(n, -std::numeric_limits<double>::infinity());
  std::size_t argmax = n;
  for (std::size_t i = 0; i < n; ++i) {
    const double sigma_squared = psd / std::pow(10.0, candidates.log10_psd[i]);
    if (sigma_squared < min_variance_ || sigma_squared > max_variance_) continue;
    double variance = 0.0;
    log_likelihood[i] = LogLikelihoodAt(filters[i], sigma_squared, &variance);
    if (argmax == n || log_likelihood[i] > log_likelihood[argmax]) argmax = i;
  }
  if (argmax == n) return theta_std_;
  // Between grid points (a step is 10^(kLog10PsdStep / 2) in sigma).
  const double e = RefinedLog10Psd(candidates.log10_psd, log_likelihood, argmax);
  const double sigma_squared = std::clamp(psd / std::pow(10.0, e), min_variance_, max_variance_);
  return theta_std_ * std::sqrt(sigma_squared);
}

double MotionPriorTuner::StdAtPsd(int sensor, MotionModel model, double psd) const {
  const Sensor& s = sensors_[sensor];
  if (!estimate_std_ || s.first.size() < kStartReadings) return theta_std_;
  const double reading_std = model == MotionModel::kConstantVelocity
                                 ? StdAtPsdOf(s.velocity, velocity_, psd)
                                 : StdAtPsdOf(s.acceleration, acceleration_, psd);
  return KeepsStatedStd(reading_std) ? theta_std_ : reading_std;
}

double MotionPriorTuner::BestLogLikelihood(int sensor, MotionModel model) const {
  return model == MotionModel::kConstantVelocity
             ? BestOf(sensors_[sensor].velocity, velocity_, estimate_std_).log_likelihood
             : BestOf(sensors_[sensor].acceleration, acceleration_, estimate_std_).log_likelihood;
}

namespace {

template <int N>
double LeaveOneOutErrorOf(const std::vector<std::pair<double, double>>& readings, double psd,
                          double reading_std, double score_std, std::size_t max_readings) {
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;
  const std::size_t n = std::min(readings.size(), max_readings);
  if (n < kStartReadings + 2) return std::numeric_limits<double>::infinity();
  const double variance = reading_std * reading_std;
  const double log_outlier_density = std::log(0.01 / (2.0 * kPi));
  const double log_inlier_weight = std::log1p(-0.01);
  std::vector<Vector> mean_f(n), mean_p(n);
  std::vector<Matrix> cov_f(n), cov_p(n), transition(n);
  std::vector<char> used(n, 0);
  // Start near what the tuner does: the line through the first and fifth
  // readings (the start matters little to a whole-log score).
  const double t0 = readings[0].first;
  const double span = std::max(readings[kStartReadings - 1].first - t0, 1e-6);
  Vector mean = Vector::Zero();
  mean(0) = readings[0].second;
  mean(1) = (readings[kStartReadings - 1].second - readings[0].second) / span;
  Matrix cov = Matrix::Zero();
  cov(0, 0) = 2.0 * variance;
  cov(1, 1) = 8.0 * variance / (span * span);
  if constexpr (N == 3) cov(2, 2) = 64.0 * variance / (span * span * span * span);
  double last_t = t0;
  for (std::size_t k = 0; k < n; ++k) {
    Matrix f, unit_noise;
    Discretize(readings[k].first - last_t, &f, &unit_noise);
    last_t = readings[k].first;
    transition[k] = f;
    mean = f * mean;
    cov = f * cov * f.transpose() + psd * unit_noise;
    mean_p[k] = mean;
    cov_p[k] = cov;
    const double innovation = readings[k].second - mean(0);
    const double s = cov(0, 0) + variance;
    const double log_inlier =
        log_inlier_weight - 0.5 * (kLogTwoPi + std::log(s) + innovation * innovation / s);
    if (log_inlier >= log_outlier_density) {
      used[k] = 1;
      const Vector gain = cov.col(0) / s;
      mean += gain * innovation;
      cov -= gain * cov.row(0);
      cov = 0.5 * (cov + cov.transpose());
    }
    mean_f[k] = mean;
    cov_f[k] = cov;
  }
  // RTS backwards, scoring each reading on its smoothed marginal.
  double sum = 0.0;
  Vector mean_s = mean_f[n - 1];
  Matrix cov_s = cov_f[n - 1];
  for (std::size_t i = n; i-- > 0;) {
    if (i + 1 < n) {
      const Matrix gain = cov_f[i] * transition[i + 1].transpose() *
                          cov_p[i + 1].ldlt().solve(Matrix::Identity());
      mean_s = mean_f[i] + gain * (mean_s - mean_p[i + 1]);
      cov_s = cov_f[i] + gain * (cov_s - cov_p[i + 1]) * gain.transpose();
    }
    const double e = readings[i].second - mean_s(0);
    // A reading not updated with is already left out of the smoother.
    const double h = used[i] ? std::min(cov_s(0, 0) / variance, 0.999) : 0.0;
    const double r = e / (1.0 - h) / score_std;
    sum += std::min(r * r, 9.0);
  }
  return sum / static_cast<double>(n);
}

}  // namespace

double LeaveOneOutError(const std::vector<std::pair<double, double>>& readings, MotionModel model,
                        double psd, double reading_std, double score_std,
                        std::size_t max_readings) {
  return model == MotionModel::kConstantAcceleration
             ? LeaveOneOutErrorOf<3>(readings, psd, reading_std, score_std, max_readings)
             : LeaveOneOutErrorOf<2>(readings, psd, reading_std, score_std, max_readings);
}

}  // namespace cradle
