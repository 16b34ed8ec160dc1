#include "util/normal_cdf.h"

#include <cmath>
#include <limits>

#include "gtest/gtest.h"

namespace cradle {
namespace internal {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(NormalCdf, StandardNormalKnownValues) {
  EXPECT_DOUBLE_EQ(StandardNormalCdf(0.0), 0.5);
  EXPECT_NEAR(StandardNormalCdf(1.0), 0.8413447460685429, 1e-15);
  EXPECT_NEAR(StandardNormalCdf(-1.96), 0.024997895148220435, 1e-15);
  EXPECT_NEAR(StandardNormalCdf(0.7) + StandardNormalCdf(-0.7), 1.0, 1e-15);
}

TEST(NormalCdf, BivariateNormalKnownValues) {
  // Phi2(0, 0; rho) = 1/4 + asin(rho) / (2 pi); rho = 0: product.
  for (double rho : {-0.999, -0.9, -0.5, 0.0, 0.3, 0.8, 0.99, 0.99999}) {
    EXPECT_NEAR(BivariateNormalCdf(0.0, 0.0, rho), 0.25 + std::asin(rho) / (2 * kPi),
                1e-10)
        << rho;
  }
  EXPECT_NEAR(BivariateNormalCdf(0.7, -1.2, 0.0),
              StandardNormalCdf(0.7) * StandardNormalCdf(-1.2), 1e-12);
  EXPECT_NEAR(BivariateNormalCdf(0.7, -1.2, 1.0), StandardNormalCdf(-1.2), 1e-12);
  EXPECT_NEAR(BivariateNormalCdf(0.7, 1.2, -1.0),
              StandardNormalCdf(0.7) + StandardNormalCdf(1.2) - 1.0, 1e-12);
  // Near-perfect correlation approaches the limit continuously.
  EXPECT_NEAR(BivariateNormalCdf(0.7, -1.2, 1.0 - 1e-10), StandardNormalCdf(-1.2), 1e-6);
}

TEST(NormalCdf, BivariateNormalLimits) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(BivariateNormalCdf(-inf, 0.3, 0.5), 0.0);
  EXPECT_EQ(BivariateNormalCdf(0.3, inf, 0.5), StandardNormalCdf(0.3));
  EXPECT_EQ(BivariateNormalCdf(inf, -0.4, 0.5), StandardNormalCdf(-0.4));
  // rho outside [-1, 1] is clamped.
  EXPECT_EQ(BivariateNormalCdf(0.7, -1.2, 3.0), BivariateNormalCdf(0.7, -1.2, 1.0));
  EXPECT_TRUE(std::isnan(BivariateNormalCdf(std::nan(""), 0.0, 0.0)));
  EXPECT_TRUE(std::isnan(BivariateNormalCdf(0.0, 0.0, std::nan(""))));
}

}  // namespace
}  // namespace internal
}  // namespace cradle
