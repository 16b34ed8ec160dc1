// Quantiles of the chi-square distribution, for the accuracy benchmark's
// NEES bands: the mean of N independent squared standard normals lies in
// [chi2_N(0.025) / N, chi2_N(0.975) / N] with probability 0.95.
#ifndef CRADLE_BENCHMARKS_CHI_SQUARE_H_
#define CRADLE_BENCHMARKS_CHI_SQUARE_H_

#include <cmath>
#include <limits>

namespace cradle {
namespace benchmarks {

// The regularized lower incomplete gamma function P(a, x) = gamma(a, x) /
// Gamma(a): its series for x < a + 1, else 1 minus the continued fraction of
// Q(a, x) by the modified Lentz method (Numerical Recipes, 3rd ed., 6.2).
inline double RegularizedLowerGamma(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0)) return std::numeric_limits<double>::quiet_NaN();
  if (x == 0.0) return 0.0;
  const double log_prefactor = -x + a * std::log(x) - std::lgamma(a);
  constexpr double kEpsilon = 1e-15, kTiny = 1e-300;
  if (x < a + 1.0) {
    double term = 1.0 / a, sum = term;
    for (double n = a + 1.0; std::abs(term) > kEpsilon * std::abs(sum); n += 1.0) {
      term *= x / n;
      sum += term;
    }
    return sum * std::exp(log_prefactor);
  }
  double b = x + 1.0 - a, c = 1.0 / kTiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1.0) < kEpsilon) break;
  }
  return 1.0 - std::exp(log_prefactor) * h;
}

// The p-quantile of the chi-square distribution with k degrees of freedom,
// by bisection on its CDF P(k / 2, x / 2) to double precision.
inline double ChiSquareQuantile(double p, double k) {
  if (!(p > 0.0 && p < 1.0) || !(k > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  double low = 0.0, high = k + 40.0 * std::sqrt(2.0 * k) + 100.0;
  for (int i = 0; i < 200 && high - low > 1e-13 * high; ++i) {
    const double middle = 0.5 * (low + high);
    (RegularizedLowerGamma(0.5 * k, 0.5 * middle) < p ? low : high) = middle;
  }
  return 0.5 * (low + high);
}

// The 95 % band of a mean NEES over n independent runs of one scalar.
struct NeesBand {
  double low, high;
};
inline NeesBand NeesBand95(int n) {
  return {ChiSquareQuantile(0.025, n) / n, ChiSquareQuantile(0.975, n) / n};
}

}  // namespace benchmarks
}  // namespace cradle

#endif  // CRADLE_BENCHMARKS_CHI_SQUARE_H_
