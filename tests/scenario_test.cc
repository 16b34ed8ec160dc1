#include "cradle/scenario.h"

#include <cmath>

#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

TEST(Scenario, LoadsThePaperCases) {
  Scenario scenario;
  std::string error;
  ASSERT_TRUE(LoadScenario(testing::DataPath("paper_velocity.yaml"), &scenario, &error)) << error;
  EXPECT_EQ(scenario.integration, Integration::kEuler);
  EXPECT_EQ(scenario.euler_step, 0.01);
  EXPECT_EQ(scenario.theta1_rate.Rate(2.0), -3.0);
  EXPECT_EQ(scenario.theta2_rate.Rate(2.0), 2.0);
  EXPECT_EQ(scenario.noise.theta_std, 0.0);
  ASSERT_TRUE(LoadScenario(testing::DataPath("sample_async.yaml"), &scenario, &error)) << error;
  EXPECT_TRUE(scenario.arm_offset_moves);
  EXPECT_EQ(scenario.sensor2.rate_hz, 60.0);
  EXPECT_EQ(scenario.sensor2.time_offset, 0.005);
  // A scenario is also a model file.
  Model model;
  ASSERT_TRUE(LoadModel(testing::DataPath("sample_async.yaml"), &model, &error)) << error;
  EXPECT_EQ(model.theta_std, scenario.model.theta_std);
}

TEST(Scenario, RateIntegralIsTheIntegralOfTheRate) {
  RateProfile profile;
  profile.constant = 0.3;
  profile.slope = -1.5;
  profile.sines = {{0.4, 0.7, 0.2}, {0.1, 0.0, 1.0}};
  // Composite Simpson's rule on [0, 2].
  const int n = 2000;
  const double h = 2.0 / n;
  double simpson = profile.Rate(0.0) + profile.Rate(2.0);
  for (int i = 1; i < n; ++i) simpson += (i % 2 == 1 ? 4.0 : 2.0) * profile.Rate(i * h);
  simpson *= h / 3.0;
  EXPECT_NEAR(profile.Integral(2.0), simpson, 1e-12);
  EXPECT_EQ(profile.Integral(0.0), 0.0);
}

TEST(Scenario, BadScenariosAreRejectedWithTheirCause) {
  const std::string path = testing::ScratchDir() + "/scenario.yaml";
  const std::string model =
      "arm_radius: 0.1\narm_offset: [-0.6, 0]\nlink_lengths: [0.8, 0.8]\nsensor: {theta_std: 0.01}\n";
  auto error_of = [&](const std::string& simulation) {
    testing::WriteText(path, model + simulation);
    Scenario scenario;
    std::string error;
    EXPECT_FALSE(LoadScenario(path, &scenario, &error)) << simulation;
    return error;
  };
  EXPECT_NE(error_of("").find("missing required section 'simulation'"), std::string::npos);
  const std::string base = "simulation:\n  duration: 1\n  initial_theta: [2.3, 0.8]\n";
  EXPECT_NE(error_of(base + "  theta1_rate: {constant: 1}\n").find("'theta2_rate'"),
            std::string::npos);
  const std::string rates = base + "  theta1_rate: {constant: 0}\n  theta2_rate: {constant: 0}\n";
  EXPECT_NE(error_of(rates + "  integration: {method: rk4}\n").find("'rk4' is not one of"),
            std::string::npos);
  EXPECT_NE(error_of(rates + "  noise: {outlier_fraction: 1.5}\n").find("outlier_fraction"),
            std::string::npos);
  EXPECT_NE(error_of(rates + "  noise: {theta_std: 2}\n").find("radians"), std::string::npos);
  EXPECT_NE(error_of(rates + "  sensors: {theta1: {rate: 0}}\n").find("sensor rates"),
            std::string::npos);
  EXPECT_NE(error_of(rates + "  seed: -3\n").find("non-negative integer"), std::string::npos);
  EXPECT_NE(error_of(rates + "  spam: 1\n").find(":10: unknown key 'spam' in 'simulation'"),
            std::string::npos);
}

}  // namespace
}  // namespace cradle
