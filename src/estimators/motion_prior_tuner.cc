#include "estimators/motion_prior_tuner.h"

#include "Eigen/Cholesky"
#include "solver/white_noise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <tuple>

namespace cradle {
namespace {

// The bank's fields are distinct arrays, which the compiler cannot tell
// from their pointers: its loops may run in vector registers.
#if defined(__GNUC__) && !defined(__clang__)
#define CRADLE_INDEPENDENT_ITERATIONS _Pragma("GCC ivdep")
#elif defined(__clang__)
#define CRADLE_INDEPENDENT_ITERATIONS _Pragma("clang loop vectorize(assume_safety)")
#else
#define CRADLE_INDEPENDENT_ITERATIONS
#endif
#if defined(__GNUC__) || defined(__clang__)
#define CRADLE_ALWAYS_INLINE __attribute__((always_inline))
#else
#define CRADLE_ALWAYS_INLINE
#endif
// x86-64 builds carry AVX2 and AVX-512 copies of the bank's loops beside
// the one for the build's own target. Not on Windows (GCC there does not
// align the stack for AVX spills), nor with -ffast-math (which would let
// each copy reorder the arithmetic its own way).
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(_WIN32) && \
    !defined(__FAST_MATH__)
#define CRADLE_BANK_COPIES 1
#else
#define CRADLE_BANK_COPIES 0
#endif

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

// A robust line through (t, value) pairs, its value at the first t
// (Theil-Sen: the median of the pairwise slopes, then the median
// intercept), which one or two outliers among five cannot move.
void TheilSenLine(const std::vector<std::pair<double, double>>& points, double* intercept,
                  double* slope) {
  const double t0 = points.front().first;
  std::vector<double> slopes, intercepts;
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      slopes.push_back((points[j].second - points[i].second) / (points[j].first - points[i].first));
    }
  }
  *slope = Median(&slopes);
  for (const auto& [time, value] : points) intercepts.push_back(value - *slope * (time - t0));
  *intercept = Median(&intercepts);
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

// What one reading brings to every filter of a bank.
struct StepInputs {
  double dt = 0.0, h = 0.0;  // F(0, 1) and, for N = 3, F(0, 2)
  double reading = 0.0;      // in units of theta_std
  double theta_std = 1.0;
  double min_variance = 0.0, max_variance = 0.0;
  double log_inlier_weight = 0.0, log_outlier_density = 0.0;
  bool own_sigma = false;
  double unit_noise[6] = {};  // Q_unit's upper triangle by rows
};

// Every filter of a bank over one reading: prediction, outlier test,
// update. Each filter's arithmetic is that of the filter alone, in the same
// order at any vector width (no reductions across filters, and no a * b + c
// contracted into one rounding: AVX-512 has FMA, the baseline has not), so
// every instruction-set copy below gives the same bits.
template <int N>
CRADLE_ALWAYS_INLINE inline void StepFiltersOf(internal::FilterBank<N>* bank,
                                               const std::vector<double>& lambda,
                                               const StepInputs& in) {
#if defined(__clang__)
#pragma clang fp contract(off)
#endif
  const std::size_t n = bank->size;
  // Raw pointers: the fields are distinct arrays, which lets the loops run
  // in vector registers.
  double* __restrict m0 = bank->mean[0].data();
  double* __restrict m1 = bank->mean[1].data();
  double* __restrict m2 = N == 3 ? bank->mean[N - 1].data() : nullptr;
  // The upper triangle by rows: (0 0, 0 1, 1 1) or (0 0, 0 1, 0 2, 1 1, 1 2, 2 2).
  constexpr int kLast = internal::FilterBank<N>::kCovariances - 1;
  double* __restrict c0 = bank->covariance[0].data();
  double* __restrict c1 = bank->covariance[1].data();
  double* __restrict c2 = bank->covariance[2].data();
  double* __restrict c3 = N == 3 ? bank->covariance[kLast - 2].data() : nullptr;
  double* __restrict c4 = N == 3 ? bank->covariance[kLast - 1].data() : nullptr;
  double* __restrict c5 = N == 3 ? bank->covariance[kLast].data() : nullptr;
  double* __restrict inliers = bank->inliers.data();
  double* __restrict outliers = bank->outliers.data();
  double* __restrict sum_normalized_squares = bank->sum_normalized_squares.data();
  double* __restrict sum_log_variance = bank->sum_log_variance.data();
  double* __restrict variance_product = bank->variance_product.data();
  double* __restrict log_argument = bank->log_argument.data();
  double* __restrict log_of_argument = bank->log_of_argument.data();
  double* __restrict innovation = bank->innovation.data();
  double* __restrict innovation_variance = bank->innovation_variance.data();
  double* __restrict sigma_squared = bank->sigma_squared.data();
  const double* __restrict ratio = lambda.data();
  const double dt = in.dt, h = in.h, y = in.reading, theta_std = in.theta_std;
  const double min_variance = in.min_variance, max_variance = in.max_variance;
  const double log_inlier_weight = in.log_inlier_weight;
  const double log_outlier_density = in.log_outlier_density;
  const bool own_sigma = in.own_sigma;
  const double q0 = in.unit_noise[0], q1 = in.unit_noise[1], q2 = in.unit_noise[2],
               q3 = in.unit_noise[3], q4 = in.unit_noise[4], q5 = in.unit_noise[5];

  // The prediction x = F x, P = F P F^T + lambda Q_unit for the unit upper
  // triangular transitions of white_noise.h (F = [1 dt; 0 1] or
  // [1 dt dt^2/2; 0 1 dt; 0 0 1]), written out on the upper triangle (the
  // general products cost twice as much), and the outlier test's inputs.
  CRADLE_INDEPENDENT_ITERATIONS
  for (std::size_t i = 0; i < n; ++i) {
    if constexpr (N == 2) {
      m0[i] += dt * m1[i];
      const double p01 = c1[i] + dt * c2[i];
      c0[i] += dt * (c1[i] + p01) + ratio[i] * q0;
      c1[i] = p01 + ratio[i] * q1;
      c2[i] += ratio[i] * q2;
    } else {
      m0[i] += dt * m1[i] + h * m2[i];
      m1[i] += dt * m2[i];
      // Rows of F P: r0 = P0 + dt P1 + h P2, r1 = P1 + dt P2, r2 = P2.
      const double r00 = c0[i] + dt * c1[i] + h * c2[i];
      const double r01 = c1[i] + dt * c3[i] + h * c4[i];
      const double r02 = c2[i] + dt * c4[i] + h * c5[i];
      const double r11 = c3[i] + dt * c4[i];
      const double r12 = c4[i] + dt * c5[i];
      // (F P) F^T, upper triangle.
      c0[i] = r00 + dt * r01 + h * r02 + ratio[i] * q0;
      c1[i] = r01 + dt * r02 + ratio[i] * q1;
      c2[i] = r02 + ratio[i] * q2;
      c3[i] = r11 + dt * r12 + ratio[i] * q3;
      c4[i] = r12 + ratio[i] * q4;
      c5[i] += ratio[i] * q5;
    }
    innovation[i] = y - m0[i];
    innovation_variance[i] = c0[i] + 1.0;
  }
  // The outlier test at this filter's own sigma so far (in units of
  // unit_std), once it has kOwnSigmaAfter inliers.
  // Until then, with the std estimated, against kEarlyStdFactor times the
  // stated one: tested against an understated std, too many readings would
  // be outliers and bias every later choice; against a much larger one, an
  // early outlier would inflate the filter's own std for good.
  if (own_sigma) {
    CRADLE_INDEPENDENT_ITERATIONS
    for (std::size_t i = 0; i < n; ++i) {
      double own = sum_normalized_squares[i] / inliers[i];
      own = own < min_variance ? min_variance : (max_variance < own ? max_variance : own);
      sigma_squared[i] =
          inliers[i] >= kOwnSigmaAfter ? own : kEarlyStdFactor * kEarlyStdFactor;
    }
  } else {
    std::fill(sigma_squared, sigma_squared + n, 1.0);
  }
  // log(sigma^2 s theta_std^2), recomputed only when its argument moves by
  // 0.1 % (s and sigma settle quickly; a log per filter and reading was
  // most of the tuner's time).
  for (std::size_t i = 0; i < n; ++i) {
    const double argument = sigma_squared[i] * innovation_variance[i] * theta_std * theta_std;
    if (std::abs(argument - log_argument[i]) > 1e-3 * log_argument[i]) {
      log_argument[i] = argument;
      log_of_argument[i] = std::log(argument);
    }
  }
  // Innovations a uniform outlier density explains better are not updated
  // with; an inlier updates the first state, P -= P e0 e0^T P / s. The
  // update is weighted by w = 1 (inlier) or 0, which leaves an outlier's
  // filter exactly as it was: a branch, or a select the compiler turns into
  // one, would keep the loop out of vector registers.
  CRADLE_INDEPENDENT_ITERATIONS
  for (std::size_t i = 0; i < n; ++i) {
    const double v = innovation[i], s = innovation_variance[i];
    const double log_inlier =
        log_inlier_weight - 0.5 * (kLogTwoPi + log_of_argument[i] + v * v / (sigma_squared[i] * s));
    const double w = log_outlier_density > log_inlier ? 0.0 : 1.0;
    outliers[i] += 1.0 - w;
    inliers[i] += w;
    sum_normalized_squares[i] += w * (v * v / s);
    variance_product[i] *= w * s + (1.0 - w);  // s or 1
    const double gain = w * (v / s);  // (the old mean + p0 (v / s), contracted alike)
    const double p00 = c0[i], p01 = c1[i];
    if constexpr (N == 2) {
      const double p11 = c2[i];
      m0[i] += p00 * gain;
      m1[i] += p01 * gain;
      c0[i] = p00 - w * (p00 * p00 / s);
      c1[i] = p01 - w * (p00 * p01 / s);
      c2[i] = p11 - w * (p01 * p01 / s);
    } else {
      const double p02 = c2[i], p11 = c3[i], p12 = c4[i], p22 = c5[i];
      m0[i] += p00 * gain;
      m1[i] += p01 * gain;
      m2[i] += p02 * gain;
      c0[i] = p00 - w * (p00 * p00 / s);
      c1[i] = p01 - w * (p00 * p01 / s);
      c2[i] = p02 - w * (p00 * p02 / s);
      c3[i] = p11 - w * (p01 * p01 / s);
      c4[i] = p12 - w * (p01 * p02 / s);
      c5[i] = p22 - w * (p02 * p02 / s);
    }
  }
  // sum log s as a product, its log taken before it could overflow (s >= 1).
  for (std::size_t i = 0; i < n; ++i) {
    if (variance_product[i] > 1e150) {
      sum_log_variance[i] += std::log(variance_product[i]);
      variance_product[i] = 1.0;
    }
  }
}

// The bank is nearly all of the tuner's cost, and wider vectors step more
// filters per instruction: 4 or 8 of them instead of 2.
#if CRADLE_BANK_COPIES
template <int N>
__attribute__((target("avx2"))) void StepFiltersAvx2(internal::FilterBank<N>* bank,
                                                     const std::vector<double>& lambda,
                                                     const StepInputs& in) {
  StepFiltersOf<N>(bank, lambda, in);
}
template <int N>
__attribute__((target("avx512f"))) void StepFiltersAvx512(internal::FilterBank<N>* bank,
                                                          const std::vector<double>& lambda,
                                                          const StepInputs& in) {
  StepFiltersOf<N>(bank, lambda, in);
}
#endif

template <int N>
void StepFilters(BankInstructionSet set, internal::FilterBank<N>* bank,
                 const std::vector<double>& lambda, const StepInputs& in) {
#if CRADLE_BANK_COPIES
  if (set == BankInstructionSet::kAvx512) return StepFiltersAvx512<N>(bank, lambda, in);
  if (set == BankInstructionSet::kAvx2) return StepFiltersAvx2<N>(bank, lambda, in);
#endif
  (void)set;
  StepFiltersOf<N>(bank, lambda, in);
}

}  // namespace

bool BankInstructionSetSupported(BankInstructionSet set) {
#if CRADLE_BANK_COPIES
  __builtin_cpu_init();  // (a no-op once run; needed before constructors have)
#endif
  switch (set) {
    case BankInstructionSet::kBaseline:
      return true;
#if CRADLE_BANK_COPIES
    case BankInstructionSet::kAvx2:
      return __builtin_cpu_supports("avx2");
    case BankInstructionSet::kAvx512:
      return __builtin_cpu_supports("avx512f");
#endif
    default:
      return false;
  }
}

BankInstructionSet WidestBankInstructionSet() {
  static const BankInstructionSet widest =
      BankInstructionSetSupported(BankInstructionSet::kAvx512) ? BankInstructionSet::kAvx512
      : BankInstructionSetSupported(BankInstructionSet::kAvx2) ? BankInstructionSet::kAvx2
                                                               : BankInstructionSet::kBaseline;
  return widest;
}

bool MotionPriorTuner::set_instruction_set(BankInstructionSet set) {
  if (!BankInstructionSetSupported(set)) return false;
  instruction_set_ = set;
  return true;
}

MotionPriorTuner::MotionPriorTuner(const std::array<double, 2>& theta_std,
                                   MotionModelChoice choice, bool estimate_std, double min_std,
                                   double outlier_share)
    : estimate_std_(estimate_std),
      max_variance_(kStdRange * kStdRange),
      log_inlier_weight_(std::log1p(-std::clamp(outlier_share, 1e-12, 0.5))),
      log_outlier_density_(std::log(std::clamp(outlier_share, 1e-12, 0.5) / (2.0 * kPi))) {
  const auto fill = [&](Candidates* c, double min_e, double max_e) {
    c->enabled = true;
    for (double e = min_e; e <= max_e + 1e-9; e += kLog10PsdStep) c->log10_psd.push_back(e);
  };
  if (choice != MotionModelChoice::kConstantAcceleration) {
    fill(&velocity_, kMinLog10PsdVelocity, kMaxLog10PsdVelocity);
  }
  if (choice != MotionModelChoice::kConstantVelocity) {
    fill(&acceleration_, kMinLog10PsdAcceleration, kMaxLog10PsdAcceleration);
  }
  for (int j = 0; j < 2; ++j) {
    Sensor& sensor = sensors_[j];
    sensor.theta_std = std::max(theta_std[j], 1e-9);
    const double unit = sensor.theta_std;
    const double min_variance = std::min(
        std::max(1.0 / (kStdRange * kStdRange), min_std * min_std / (unit * unit)), 1.0);
    const auto lambda = [&](const Candidates& c) {
      std::vector<double> ratio;
      for (double e : c.log10_psd) ratio.push_back(std::pow(10.0, e) / (unit * unit));
      return ratio;
    };
    const std::vector<double> velocity = lambda(velocity_), acceleration = lambda(acceleration_);
    const std::vector<double> none;
    sensor.velocity.Reset(velocity, unit, min_variance);
    sensor.acceleration.Reset(acceleration, unit, min_variance);
    sensor.stated_velocity.Reset(estimate_std_ ? velocity : none, unit, min_variance);
    sensor.stated_acceleration.Reset(estimate_std_ ? acceleration : none, unit, min_variance);
  }
}

template <int N>
void internal::FilterBank<N>::Reset(const std::vector<double>& candidates, double unit,
                                    double min_sigma_squared) {
  lambda = candidates;
  unit_std = unit;
  min_variance = min_sigma_squared;
  const std::size_t n = candidates.size();
  size = n;
  for (auto& m : mean) m.assign(n, 0.0);
  for (auto& p : covariance) p.assign(n, 0.0);
  for (std::vector<double>* v :
       {&inliers, &outliers, &sum_normalized_squares, &sum_log_variance, &log_argument,
        &log_of_argument, &innovation, &innovation_variance, &sigma_squared}) {
    v->assign(n, 0.0);
  }
  variance_product.assign(n, 1.0);
  for (std::vector<double>* v : {&first_inliers, &first_outliers, &first_sum_normalized_squares,
                                 &first_sum_log_variance}) {
    v->assign(n, 0.0);
  }
}

template <int N>
void internal::FilterBank<N>::KeepFirstSums() {
  first_inliers = inliers;
  first_outliers = outliers;
  first_sum_normalized_squares = sum_normalized_squares;
  for (std::size_t i = 0; i < size; ++i) {
    first_sum_log_variance[i] = sum_log_variance[i] + std::log(variance_product[i]);
  }
}

template <int N>
void MotionPriorTuner::Start(Bank<N>* bank, double intercept, double slope, double span) const {
  // In units of sigma: the line's value and slope to about its own
  // uncertainty, the acceleration loosely (a few sigma over the span).
  for (auto& m : bank->mean) m.assign(bank->size, 0.0);
  for (auto& p : bank->covariance) p.assign(bank->size, 0.0);
  bank->mean[0].assign(bank->size, intercept / bank->unit_std);
  bank->mean[1].assign(bank->size, slope / bank->unit_std);
  bank->covariance[0].assign(bank->size, 2.0);  // (0, 0)
  bank->covariance[N].assign(bank->size, 8.0 / (span * span));  // (1, 1)
  if constexpr (N == 3) {
    bank->covariance[5].assign(bank->size, 64.0 / (span * span * span * span));  // (2, 2)
  }
}

void MotionPriorTuner::Add(int sensor_index, double t, double reading) {
  Sensor& sensor = sensors_[sensor_index];
  ++sensor.readings;
  const auto step_all = [&](double time, double value) {
    if (conditioning_span_ > 0.0 && !sensor.conditioned &&
        time - sensor.first.front().first > conditioning_span_) {
      sensor.velocity.KeepFirstSums();
      sensor.acceleration.KeepFirstSums();
      sensor.stated_velocity.KeepFirstSums();
      sensor.stated_acceleration.KeepFirstSums();
      sensor.conditioned = true;
    }
    const double dt = time - sensor.last_t;
    Eigen::Matrix2d transition2, noise2;
    Eigen::Matrix3d transition3, noise3;
    Discretize(dt, &transition2, &noise2);
    Discretize(dt, &transition3, &noise3);
    Step(&sensor.velocity, transition2, noise2, value, estimate_std_);
    Step(&sensor.acceleration, transition3, noise3, value, estimate_std_);
    Step(&sensor.stated_velocity, transition2, noise2, value, false);
    Step(&sensor.stated_acceleration, transition3, noise3, value, false);
    sensor.last_t = time;
  };
  if (sensor.first.size() < kStartReadings) {
    sensor.first.emplace_back(t, reading);
    if (sensor.first.size() < kStartReadings) return;
    // Start every filter on a robust line through the first readings.
    const auto& first = sensor.first;
    const double t0 = first.front().first;
    double intercept = 0.0, slope = 0.0;
    TheilSenLine(first, &intercept, &slope);
    const double span = std::max(first.back().first - t0, 1e-6);
    Start(&sensor.velocity, intercept, slope, span);
    Start(&sensor.acceleration, intercept, slope, span);
    Start(&sensor.stated_velocity, intercept, slope, span);
    Start(&sensor.stated_acceleration, intercept, slope, span);
    sensor.last_t = t0;
    for (const auto& [time, value] : first) step_all(time, value);
    return;
  }
  step_all(t, reading);
}

template <int N>
void MotionPriorTuner::Step(Bank<N>* bank, const Eigen::Matrix<double, N, N>& transition,
                            const Eigen::Matrix<double, N, N>& unit_noise, double reading,
                            bool own_sigma) const {
  if (bank->size == 0) return;
  StepInputs in;
  in.dt = transition(0, 1);
  in.h = N == 3 ? transition(0, N - 1) : 0.0;
  in.reading = reading / bank->unit_std;  // in units of unit_std
  in.theta_std = bank->unit_std;
  in.min_variance = bank->min_variance;
  in.max_variance = max_variance_;
  in.log_inlier_weight = log_inlier_weight_;
  in.log_outlier_density = log_outlier_density_;
  in.own_sigma = own_sigma;
  // Q_unit's upper triangle by rows, as the covariance's.
  for (int r = 0, e = 0; r < N; ++r) {
    for (int c = r; c < N; ++c) in.unit_noise[e++] = unit_noise(r, c);
  }
  StepFilters<N>(instruction_set_, bank, bank->lambda, in);
}

template <int N>
double MotionPriorTuner::LogLikelihood(const Bank<N>& bank, std::size_t i, bool profile_std,
                                       double* variance) const {
  double sigma_squared = 1.0;
  if (profile_std && bank.inliers[i] > 0) {
    // Within kStdRange of the stated std either way (noise-free readings
    // would otherwise drive it to zero), and at least the quantization's.
    sigma_squared = std::clamp(bank.sum_normalized_squares[i] / bank.inliers[i], bank.min_variance,
                               max_variance_);
  }
  return LogLikelihoodAt(bank, i, sigma_squared, variance);
}

template <int N>
double MotionPriorTuner::LogLikelihoodAt(const Bank<N>& bank, std::size_t i,
                                         double sigma_squared, double* variance) const {
  // The densities per radian, like the outliers' (candidates differ in how
  // many readings they call outliers).
  const double n = bank.inliers[i];
  *variance = sigma_squared * bank.unit_std * bank.unit_std;
  return n * log_inlier_weight_ + bank.outliers[i] * log_outlier_density_ -
         0.5 * (n * (kLogTwoPi + std::log(*variance)) + bank.sum_log_variance[i] +
                std::log(bank.variance_product[i]) +
                bank.sum_normalized_squares[i] / sigma_squared);
}

template <int N>
MotionPriorTuner::Choice MotionPriorTuner::BestOf(const Bank<N>& bank,
                                                  const Candidates& candidates,
                                                  bool profile_std) const {
  Choice choice{-std::numeric_limits<double>::infinity(), 0.0, bank.unit_std, false};
  const std::size_t filters = bank.size;
  if (filters == 0) return choice;
  std::vector<double> log_likelihood(filters), variance(filters);
  std::size_t argmax = 0;
  for (std::size_t i = 0; i < filters; ++i) {
    log_likelihood[i] = LogLikelihood(bank, i, profile_std, &variance[i]);
    if (log_likelihood[i] > log_likelihood[argmax]) argmax = i;
  }
  choice.log_likelihood = log_likelihood[argmax];
  double e = RefinedLog10Psd(candidates.log10_psd, log_likelihood, argmax);
  std::size_t chosen = argmax;
  if (rate_variance_averaging_ && std::isfinite(choice.log_likelihood)) {
    const double alpha = N == 2 ? 0.75 : 0.5;
    double weight_sum = 0.0, moment = 0.0;
    for (std::size_t i = 0; i < filters; ++i) {
      if (!std::isfinite(log_likelihood[i])) continue;
      const double w = std::exp(log_likelihood[i] - choice.log_likelihood);
      weight_sum += w;
      moment += w * std::pow(10.0, alpha * candidates.log10_psd[i]);
    }
    e = std::log10(moment / weight_sum) / alpha;
    // The grid point nearest it, for the std profiled there.
    chosen = 0;
    for (std::size_t i = 1; i < filters; ++i) {
      if (std::abs(candidates.log10_psd[i] - e) < std::abs(candidates.log10_psd[chosen] - e)) chosen = i;
    }
  }
  if (psd_upper_margin_ > 0.0 && std::isfinite(choice.log_likelihood) &&
      log_likelihood[0] >= choice.log_likelihood - psd_upper_margin_) {
    // The likelihood-ratio interval's upper end, where the log-likelihood
    // crosses max - margin (linear between grid points).
    const double floor = choice.log_likelihood - psd_upper_margin_;
    while (chosen + 1 < filters && log_likelihood[chosen + 1] >= floor) ++chosen;
    e = std::max(e, candidates.log10_psd[chosen]);
    if (chosen + 1 < filters && std::isfinite(log_likelihood[chosen + 1])) {
      const double drop = log_likelihood[chosen] - log_likelihood[chosen + 1];
      const double h = candidates.log10_psd[chosen + 1] - candidates.log10_psd[chosen];
      if (drop > 0.0) {
        e = std::max(e, candidates.log10_psd[chosen] +
                            h * std::clamp((log_likelihood[chosen] - floor) / drop, 0.0, 1.0));
      }
    }
  }
  // Whether the q used is an end of the grid (the likelihood may go on
  // rising beyond it); averaged, whether the most likely one is (the
  // average then depends on where the grid stops).
  const std::size_t edge_index = rate_variance_averaging_ ? argmax : chosen;
  choice.at_edge = edge_index == 0 || edge_index + 1 == filters;
  // q = lambda sigma^2: the grid's q at the model's std, rescaled to the
  // std the data chose at that lambda (sigma is profiled per lambda, so
  // (lambda, sigma) is a point of the profile likelihood).
  const double std_ratio_squared = variance[chosen] / (bank.unit_std * bank.unit_std);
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

bool MotionPriorTuner::KeepsStatedStd(const Sensor& sensor, double reading_std) const {
  const double ratio = reading_std / sensor.theta_std;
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
    if (estimate_std_ && KeepsStatedStd(sensor, chosen.reading_std)) {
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
  if (estimate_std_ && KeepsStatedStd(s, choice.reading_std)) choice = best_of(true);
  if (!std::isfinite(choice.log_likelihood)) return false;
  *psd = choice.psd;
  *reading_std = choice.reading_std;
  *at_edge = choice.at_edge;
  return true;
}

template <int N>
double MotionPriorTuner::StdAtPsdOf(const Bank<N>& bank,
                                    const Candidates& candidates, double psd) const {
  // Filter i runs lambda_i = 10^e_i / theta_std^2; with q fixed it is the
  // filter of sigma^2 = q / lambda_i, i.e. q / 10^e_i in units of
  // theta_std^2. The most likely of those.
  const std::size_t n = bank.size;
  std::vector<double> log_likelihood(n, -std::numeric_limits<double>::infinity());
  std::size_t argmax = n;
  for (std::size_t i = 0; i < n; ++i) {
    const double sigma_squared = psd / std::pow(10.0, candidates.log10_psd[i]);
    if (sigma_squared < bank.min_variance || sigma_squared > max_variance_) continue;
    double variance = 0.0;
    log_likelihood[i] = LogLikelihoodAt(bank, i, sigma_squared, &variance);
    if (argmax == n || log_likelihood[i] > log_likelihood[argmax]) argmax = i;
  }
  if (argmax == n) return bank.unit_std;
  // Between grid points (a step is 10^(kLog10PsdStep / 2) in sigma).
  const double e = RefinedLog10Psd(candidates.log10_psd, log_likelihood, argmax);
  const double sigma_squared =
      std::clamp(psd / std::pow(10.0, e), bank.min_variance, max_variance_);
  return bank.unit_std * std::sqrt(sigma_squared);
}

double MotionPriorTuner::StdAtPsd(int sensor, MotionModel model, double psd) const {
  const Sensor& s = sensors_[sensor];
  if (!estimate_std_ || s.first.size() < kStartReadings) return s.theta_std;
  const double reading_std = model == MotionModel::kConstantVelocity
                                 ? StdAtPsdOf(s.velocity, velocity_, psd)
                                 : StdAtPsdOf(s.acceleration, acceleration_, psd);
  return KeepsStatedStd(s, reading_std) ? s.theta_std : reading_std;
}

template <int N>
double MotionPriorTuner::ConditionalLogLikelihoodOf(const Bank<N>& bank, bool profile_std) const {
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < bank.size; ++i) {
    const double n = bank.inliers[i] - bank.first_inliers[i];
    if (n <= 0.0) continue;
    const double sum_squares = bank.sum_normalized_squares[i] - bank.first_sum_normalized_squares[i];
    const double sigma_squared =
        profile_std ? std::clamp(sum_squares / n, bank.min_variance, max_variance_) : 1.0;
    const double sum_log_variance = bank.sum_log_variance[i] + std::log(bank.variance_product[i]) -
                                    bank.first_sum_log_variance[i];
    const double log_likelihood =
        n * log_inlier_weight_ + (bank.outliers[i] - bank.first_outliers[i]) * log_outlier_density_ -
        0.5 * (n * (kLogTwoPi + std::log(sigma_squared * bank.unit_std * bank.unit_std)) +
               sum_log_variance + sum_squares / sigma_squared);
    best = std::max(best, log_likelihood);
  }
  return best;
}

double MotionPriorTuner::ConditionalLogLikelihood(int sensor_index, MotionModel model) const {
  const Sensor& sensor = sensors_[sensor_index];
  if (!sensor.conditioned) return -std::numeric_limits<double>::infinity();
  // The banks Best would read: the stated std's where the estimate is near it.
  MotionModel best_model = MotionModel::kConstantVelocity;
  const bool stated =
      estimate_std_ && KeepsStatedStd(sensor, BestModel(sensor, false, &best_model).reading_std);
  const bool profile_std = estimate_std_ && !stated;
  if (model == MotionModel::kConstantVelocity) {
    return ConditionalLogLikelihoodOf(stated ? sensor.stated_velocity : sensor.velocity,
                                      profile_std);
  }
  return ConditionalLogLikelihoodOf(stated ? sensor.stated_acceleration : sensor.acceleration,
                                    profile_std);
}

double MotionPriorTuner::BestLogLikelihood(int sensor, MotionModel model) const {
  return model == MotionModel::kConstantVelocity
             ? BestOf(sensors_[sensor].velocity, velocity_, estimate_std_).log_likelihood
             : BestOf(sensors_[sensor].acceleration, acceleration_, estimate_std_).log_likelihood;
}

namespace {

// The transition over dt alone (Discretize's first output).
Eigen::Matrix2d Transition(double dt, const Eigen::Matrix2d*) {
  return internal::ConstantVelocityTransition(dt);
}
Eigen::Matrix3d Transition(double dt, const Eigen::Matrix3d*) {
  return internal::ConstantAccelerationTransition(dt);
}

// The Kalman update of (mean, cov) with a reading of theta of the given
// variance whose innovation is `innovation`. The smoother's forward and
// backward passes both call it: the same operations, the same bits.
template <typename Vector, typename Matrix>
void UpdateWithReading(double innovation, double variance, Vector* mean, Matrix* cov) {
  const Vector gain = cov->col(0) / ((*cov)(0, 0) + variance);
  *mean += gain * innovation;
  *cov -= gain * cov->row(0);
  *cov = 0.5 * (*cov + cov->transpose());
}

// A Kalman filter + RTS smoother of one sensor's readings `values` at
// `times` (NaN: no reading at that time, a prediction only) under PSD q and
// reading std sigma, from the first reading on (with `robust_start`, the
// tuner's robust line through the first readings; else the line through
// the first and fifth). Readings the filter takes for outliers (as the
// tuner does) are not updated with. `visit(k, mean,
// covariance, updated)` is called for every k from the last to the first
// reading's, with the smoothed state there; false with fewer than
// kStartReadings + 2 readings.
//
// Only the predictions are kept between the passes (with whether each row
// was updated with): the backward pass redoes each row's update and
// transition from them, which the forward pass computed by the same
// operations, rather than keep the filtered states and transitions too
// (N = 3: 12 doubles a row instead of 33, on logs of 10^6 rows).
template <int N, typename Visit>
bool SmoothReadings(const std::vector<double>& times, const std::vector<double>& values,
                    double psd, double reading_std, bool robust_start, const Visit& visit) {
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;
  const std::size_t n = times.size();
  // The first kStartReadings readings' rows, and the count of readings.
  std::array<std::size_t, kStartReadings> first_index{};
  std::size_t reading_count = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (std::isnan(values[k])) continue;
    if (reading_count < kStartReadings) first_index[reading_count] = k;
    ++reading_count;
  }
  if (reading_count < kStartReadings + 2) return false;
  const std::size_t begin = first_index[0];
  const double variance = reading_std * reading_std;
  const double log_outlier_density = std::log(0.01 / (2.0 * kPi));
  const double log_inlier_weight = std::log1p(-0.01);
  // One block for both (on a long log, one the allocator maps and unmaps
  // whole rather than keeps).
  struct Prediction {
    Prediction() {}  // unset, not zeroed: every row from begin on is set
    Matrix cov;
    Vector mean;
  };
  std::vector<Prediction> predicted(n);
  std::vector<char> used(n, 0);
  // Start near what the tuner does: the line through the first and fifth
  // readings (the start matters little to a whole-log smoother).
  const double t0 = times[begin];
  const std::size_t fifth = first_index[kStartReadings - 1];
  const double span = std::max(times[fifth] - t0, 1e-6);
  Vector mean = Vector::Zero();
  mean(0) = values[begin];
  mean(1) = (values[fifth] - values[begin]) / span;
  if (robust_start) {
    std::vector<std::pair<double, double>> first;
    for (const std::size_t k : first_index) first.emplace_back(times[k], values[k]);
    TheilSenLine(first, &mean(0), &mean(1));
  }
  Matrix cov = Matrix::Zero();
  cov(0, 0) = 2.0 * variance;
  cov(1, 1) = 8.0 * variance / (span * span);
  if constexpr (N == 3) cov(2, 2) = 64.0 * variance / (span * span * span * span);
  double last_t = t0;
  for (std::size_t k = begin; k < n; ++k) {
    Matrix f, unit_noise;
    Discretize(times[k] - last_t, &f, &unit_noise);
    last_t = times[k];
    mean = f * mean;
    cov = f * cov * f.transpose() + psd * unit_noise;
    predicted[k].mean = mean;
    predicted[k].cov = cov;
    if (!std::isnan(values[k])) {
      const double innovation = values[k] - mean(0);
      const double s = cov(0, 0) + variance;
      const double log_inlier =
          log_inlier_weight - 0.5 * (kLogTwoPi + std::log(s) + innovation * innovation / s);
      if (log_inlier >= log_outlier_density) {
        used[k] = 1;
        UpdateWithReading(innovation, variance, &mean, &cov);
      }
    }
  }
  Vector mean_s = Vector::Zero();
  Matrix cov_s = Matrix::Zero();
  for (std::size_t k = n; k-- > begin;) {
    // Row k's filtered state, as the forward pass had it.
    Vector mean_f = predicted[k].mean;
    Matrix cov_f = predicted[k].cov;
    if (used[k] != 0) UpdateWithReading(values[k] - mean_f(0), variance, &mean_f, &cov_f);
    if (k + 1 < n) {
      const Matrix transition = Transition(times[k + 1] - times[k], &cov_f);
      const Prediction& next = predicted[k + 1];
      const Matrix gain =
          cov_f * transition.transpose() * next.cov.ldlt().solve(Matrix::Identity());
      mean_s = mean_f + gain * (mean_s - next.mean);
      cov_s = cov_f + gain * (cov_s - next.cov) * gain.transpose();
    } else {
      mean_s = mean_f;
      cov_s = cov_f;
    }
    visit(k, mean_s, cov_s, used[k] != 0);
  }
  return true;
}

template <int N>
double LeaveOneOutErrorOf(const std::vector<std::pair<double, double>>& readings, double psd,
                          double reading_std, double score_std, std::size_t max_readings) {
  const std::size_t n = std::min(readings.size(), max_readings);
  std::vector<double> times(n), values(n);
  for (std::size_t i = 0; i < n; ++i) std::tie(times[i], values[i]) = readings[i];
  const double variance = reading_std * reading_std;
  // Each reading scored on its smoothed marginal.
  double sum = 0.0;
  const auto score = [&](std::size_t i, const Eigen::Matrix<double, N, 1>& mean_s,
                         const Eigen::Matrix<double, N, N>& cov_s, bool used) {
    const double e = values[i] - mean_s(0);
    // A reading not updated with is already left out of the smoother.
    const double h = used ? std::min(cov_s(0, 0) / variance, 0.999) : 0.0;
    const double r = e / (1.0 - h) / score_std;
    sum += std::min(r * r, 9.0);
  };
  if (!SmoothReadings<N>(times, values, psd, reading_std, false, score)) {
    return std::numeric_limits<double>::infinity();
  }
  return sum / static_cast<double>(n);
}

// SmoothAngle's rows: `row(k, mean, covariance)` for every k from the last
// row to the first reading's, `*first` that reading's row (the caller's rows
// before it are its).
template <int N, typename Row>
bool SmoothAngleRowsOf(const std::vector<double>& times, const std::vector<double>& values,
                       double psd, double reading_std, const Row& row, std::size_t* first,
                       std::vector<double>* leave_one_out_log_density) {
  leave_one_out_log_density->clear();
  const double variance = reading_std * reading_std;
  const double log_outlier_density = std::log(0.01 / (2.0 * kPi));
  const double log_inlier_weight = std::log1p(-0.01);
  std::size_t readings = 0, updated = 0;
  const auto keep = [&](std::size_t k, const Eigen::Matrix<double, N, 1>& mean_s,
                        const Eigen::Matrix<double, N, N>& cov_s, bool used) {
    *first = k;
    readings += !std::isnan(values[k]);
    updated += used;
    row(k, mean_s.template head<2>(), cov_s.template topLeftCorner<2, 2>());
    if (std::isnan(values[k])) return;
    // The leave-one-out predictive density of the reading: for a reading
    // updated with, mean z - e / (1 - h) and variance sigma^2 / (1 - h)
    // (h = P_s(theta) / sigma^2); else the smoothed marginal plus sigma^2.
    // With the outlier density's share, as the filter's test.
    const double e = values[k] - mean_s(0);
    const double h = used ? std::min(cov_s(0, 0) / variance, 0.999) : 0.0;
    const double r = used ? e / (1.0 - h) : e;
    const double v = used ? variance / (1.0 - h) : variance + cov_s(0, 0);
    const double log_inlier = log_inlier_weight - 0.5 * (kLogTwoPi + std::log(v) + r * r / v);
    leave_one_out_log_density->push_back(
        std::max(log_inlier, log_outlier_density) +
        std::log1p(std::exp(-std::abs(log_inlier - log_outlier_density))));
  };
  if (!SmoothReadings<N>(times, values, psd, reading_std, true, keep)) return false;
  // A filter that took most readings for outliers has lost the angle.
  if (2 * updated < readings) return false;
  std::reverse(leave_one_out_log_density->begin(), leave_one_out_log_density->end());
  return true;
}

// One smoother per model whatever the caller keeps of its rows (a call
// per row: the smoother's own loops stay as compact as they were).
using AngleRow = std::function<void(std::size_t k, const Eigen::Vector2d& mean,
                                    const Eigen::Matrix2d& covariance)>;
bool SmoothAngleRowsBy(const std::vector<double>& times, const std::vector<double>& readings,
                       MotionModel model, double psd, double reading_std, const AngleRow& row,
                       std::size_t* first, std::vector<double>* leave_one_out_log_density) {
  return model == MotionModel::kConstantAcceleration
             ? SmoothAngleRowsOf<3>(times, readings, psd, reading_std, row, first,
                                    leave_one_out_log_density)
             : SmoothAngleRowsOf<2>(times, readings, psd, reading_std, row, first,
                                    leave_one_out_log_density);
}

}  // namespace

double LeaveOneOutError(const std::vector<std::pair<double, double>>& readings, MotionModel model,
                        double psd, double reading_std, double score_std,
                        std::size_t max_readings) {
  return model == MotionModel::kConstantAcceleration
             ? LeaveOneOutErrorOf<3>(readings, psd, reading_std, score_std, max_readings)
             : LeaveOneOutErrorOf<2>(readings, psd, reading_std, score_std, max_readings);
}

bool SmoothAngle(const std::vector<double>& times, const std::vector<double>& readings,
                 MotionModel model, double psd, double reading_std, AngleSmoothing* smoothing) {
  smoothing->mean.resize(times.size());
  smoothing->covariance.resize(times.size());
  std::size_t first = 0;
  if (!SmoothAngleRowsBy(
          times, readings, model, psd, reading_std,
          [smoothing](std::size_t k, const Eigen::Vector2d& mean, const Eigen::Matrix2d& covariance) {
            smoothing->mean[k] = mean;
            smoothing->covariance[k] = covariance;
          },
          &first, &smoothing->leave_one_out_log_density)) {
    return false;
  }
  // Before the first reading: its smoothed state.
  for (std::size_t k = 0; k < first; ++k) {
    smoothing->mean[k] = smoothing->mean[first];
    smoothing->covariance[k] = smoothing->covariance[first];
  }
  return true;
}

bool SmoothAngleInto(const std::vector<double>& times, const std::vector<double>& readings,
                     MotionModel model, double psd, double reading_std, bool subtract,
                     std::vector<AngleMoments>* rows,
                     std::vector<double>* leave_one_out_log_density) {
  rows->resize(times.size());
  std::size_t first = 0;
  const AngleRow keep =
      [rows](std::size_t k, const Eigen::Vector2d& mean, const Eigen::Matrix2d& covariance) {
        (*rows)[k] = {mean, covariance};
      };
  const AngleRow subtract_from_kept =
      [rows](std::size_t k, const Eigen::Vector2d& mean, const Eigen::Matrix2d& covariance) {
        AngleMoments& r = (*rows)[k];
        r = {mean - r.mean, covariance - r.covariance};
      };
  if (!SmoothAngleRowsBy(times, readings, model, psd, reading_std,
                         subtract ? subtract_from_kept : keep, &first,
                         leave_one_out_log_density)) {
    return false;
  }
  // Rows before the first reading hold its row (as stored, or the difference
  // of what both models had there: its own difference, to the bit).
  std::fill(rows->begin(), rows->begin() + static_cast<std::ptrdiff_t>(first), (*rows)[first]);
  return true;
}

}  // namespace cradle
