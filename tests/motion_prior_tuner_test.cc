#include "motion_prior_tuner.h"

#include "cradle/estimator_options.h"

#include "cradle/simulator.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

// Readings of a white-noise-acceleration angle with PSD q, noise sigma.
SimulationResult RandomMotion(double q, double sigma, double outliers, unsigned long long seed) {
  Scenario s = testing::RandomMotionScenario(q, sigma);
  s.noise.outlier_fraction = outliers;
  s.noise.outlier_amplitude = 0.2;
  SimulationResult result;
  std::string error;
  EXPECT_TRUE(Simulate(s, seed, &result, &error)) << error;
  return result;
}

double GeometricMeanPsd(double q, double outliers) {
  double log_sum = 0.0;
  int count = 0;
  for (unsigned long long seed = 1; seed <= 10; ++seed) {
    const SimulationResult sim = RandomMotion(q, 0.003, outliers, seed);
    MotionPriorTuner tuner(0.003);
    for (const TactileSample& s : sim.log.samples) {
      tuner.Add(0, s.t, s.theta1);
      tuner.Add(1, s.t, s.theta2);
    }
    const Eigen::Vector2d best = tuner.BestPsd(1.0, kOfflinePsdMinReadings);
    log_sum += std::log(best(0)) + std::log(best(1));
    count += 2;
  }
  return std::exp(log_sum / count);
}

TEST(MotionPriorTuner, FindsThePsdOfTheMotion) {
  // Over 10 seeds the maximum-likelihood q is near the truth (a single short
  // log pins it only to a factor of a few).
  EXPECT_NEAR(std::log10(GeometricMeanPsd(0.04, 0.0)), std::log10(0.04), 0.25);
  EXPECT_NEAR(std::log10(GeometricMeanPsd(0.01, 0.0)), std::log10(0.01), 0.25);
}

TEST(MotionPriorTuner, OutliersDoNotInflateThePsd) {
  EXPECT_NEAR(std::log10(GeometricMeanPsd(0.04, 0.05)), std::log10(0.04), 0.3);
}

TEST(MotionPriorTuner, FallsBackUntilEnoughReadings) {
  MotionPriorTuner tuner(0.01);
  for (int k = 0; k < 5; ++k) tuner.Add(0, 0.01 * k, 1.0 + 0.01 * k);
  EXPECT_EQ(tuner.BestPsd(0.7, kOfflinePsdMinReadings)(0), 0.7);
  EXPECT_EQ(tuner.BestPsd(0.7, kOfflinePsdMinReadings)(1), 0.7);
  EXPECT_EQ(tuner.readings(0), 5);
}

}  // namespace
}  // namespace cradle
