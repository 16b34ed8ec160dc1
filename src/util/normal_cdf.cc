#include "util/normal_cdf.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cradle {
namespace internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

// Adaptive Simpson on [a, b] for the bivariate-normal integrand.
template <typename F>
double AdaptiveSimpson(const F& f, double a, double b, double fa, double fm,
                       double fb, double whole, double tolerance, int depth) {
  const double m = 0.5 * (a + b);
  const double lm = 0.5 * (a + m), rm = 0.5 * (m + b);
  const double flm = f(lm), frm = f(rm);
  const double left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
  const double right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
  const double delta = left + right - whole;
  if (depth <= 0 || std::abs(delta) <= 15.0 * tolerance) {
    return left + right + delta / 15.0;
  }
  return AdaptiveSimpson(f, a, m, fa, flm, fm, left, 0.5 * tolerance, depth - 1) +
         AdaptiveSimpson(f, m, b, fm, frm, fb, right, 0.5 * tolerance, depth - 1);
}

}  // namespace

double StandardNormalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

double BivariateNormalCdf(double h, double k, double rho) {
  if (std::isnan(h) || std::isnan(k) || std::isnan(rho)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  rho = std::max(-1.0, std::min(1.0, rho));
  if (h == -kInf || k == -kInf) return 0.0;
  if (h == kInf) return StandardNormalCdf(k);
  if (k == kInf) return StandardNormalCdf(h);
  // Perfectly correlated limits.
  if (rho >= 1.0 - 1e-15) return StandardNormalCdf(std::min(h, k));
  if (rho <= -1.0 + 1e-15) {
    return std::max(0.0, StandardNormalCdf(h) + StandardNormalCdf(k) - 1.0);
  }
  // Phi2(h, k; rho) = Phi(h) Phi(k)
  //   + 1/(2 pi) int_0^asin(rho) exp(-(h^2 - 2 h k sin t + k^2) / (2 cos^2 t)) dt
  // (d Phi2 / d rho = phi2(h, k; rho), substituted r = sin t). The integrand
  // lies in [0, 1] and is smooth on the open interval.
  const double end = std::asin(rho);
  const auto integrand = [h, k](double t) {
    const double c = std::cos(t);
    const double c2 = c * c;
    if (c2 <= 1e-300) return 0.0;
    return std::exp(-(h * h - 2.0 * h * k * std::sin(t) + k * k) / (2.0 * c2));
  };
  const double fa = integrand(0.0), fb = integrand(end),
               fm = integrand(0.5 * end);
  const double whole = end / 6.0 * (fa + 4.0 * fm + fb);
  const double integral =
      AdaptiveSimpson(integrand, 0.0, end, fa, fm, fb, whole, 1e-11, 40);
  const double p =
      StandardNormalCdf(h) * StandardNormalCdf(k) + integral / (2.0 * kPi);
  return std::max(0.0, std::min(1.0, p));
}

}  // namespace internal
}  // namespace cradle
