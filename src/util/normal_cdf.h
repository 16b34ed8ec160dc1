// Internal: the standard and the bivariate normal distribution functions
// (the friction-exceeded probability of contact_forces.h is built on them).
#ifndef CRADLE_SRC_NORMAL_CDF_H_
#define CRADLE_SRC_NORMAL_CDF_H_

namespace cradle {
namespace internal {

// Phi(z) = P(Z <= z) for a standard normal Z.
double StandardNormalCdf(double z);

// P(X <= h, Y <= k) for standard normals with correlation rho in [-1, 1]
// (Plackett / Drezner: integral over asin(rho), adaptive Simpson, abs.
// error < 1e-10). NaN if any argument is NaN; rho is clamped to [-1, 1].
double BivariateNormalCdf(double h, double k, double rho);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_NORMAL_CDF_H_
