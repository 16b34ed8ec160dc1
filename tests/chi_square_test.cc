#include "../benchmarks/chi_square.h"

#include <cmath>

#include "gtest/gtest.h"

namespace cradle {
namespace {

using benchmarks::ChiSquareQuantile;
using benchmarks::RegularizedLowerGamma;

TEST(ChiSquare, QuantilesMatchTheTables) {
  // Abramowitz & Stegun, Table 26.8, and R's qchisq.
  const struct {
    double p, k, quantile;
  } known[] = {{0.95, 1, 3.841458821}, {0.975, 1, 5.023886187}, {0.025, 20, 9.590777392},
               {0.975, 20, 34.16960690}, {0.5, 10, 9.341817766}, {0.025, 50, 32.35736409},
               {0.975, 50, 71.42019544}, {0.025, 100, 74.22192747}, {0.975, 100, 129.5611972}};
  for (const auto& row : known) {
    EXPECT_NEAR(ChiSquareQuantile(row.p, row.k), row.quantile, 1e-7 * row.quantile)
        << "p " << row.p << ", k " << row.k;
  }
  // The band of a mean NEES over 50 runs.
  const benchmarks::NeesBand band = benchmarks::NeesBand95(50);
  EXPECT_NEAR(band.low, 0.6471, 1e-4);
  EXPECT_NEAR(band.high, 1.4284, 1e-4);
}

TEST(ChiSquare, IncompleteGammaHasItsClosedForms) {
  // P(1, x) = 1 - exp(-x); P(1/2, x) = erf(sqrt(x)); both branches.
  for (double x : {0.01, 0.5, 1.9, 2.1, 7.0, 40.0}) {
    EXPECT_NEAR(RegularizedLowerGamma(1.0, x), 1.0 - std::exp(-x), 1e-14) << x;
    EXPECT_NEAR(RegularizedLowerGamma(0.5, x), std::erf(std::sqrt(x)), 1e-14) << x;
  }
  EXPECT_EQ(RegularizedLowerGamma(3.0, 0.0), 0.0);
}

}  // namespace
}  // namespace cradle
