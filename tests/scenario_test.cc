#include "cradle/scenario.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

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
  EXPECT_NE(error_of(rates + "  sensors: {theta1: {rate: 0}}\n")
                .find(":10: simulation.sensors.theta1.rate"),
            std::string::npos);
  EXPECT_NE(error_of(rates + "  seed: -3\n").find("non-negative integer"), std::string::npos);
  EXPECT_NE(error_of(rates + "  spam: 1\n").find(":10: unknown key 'spam' in 'simulation'"),
            std::string::npos);
}

// Every range-checked key of the simulation section, out of range on the
// file's last line: the error names the file, that line and the key; and a
// key given twice is refused with both lines.
TEST(Scenario, EveryOutOfRangeValueNamesItsKeysLine) {
  const std::string path = testing::ScratchDir() + "/scenario.yaml";
  const std::string model =
      "arm_radius: 0.1\narm_offset: [-0.6, 0]\nlink_lengths: [0.8, 0.8]\nsensor: {theta_std: 0.01}\n"
      "simulation:\n  initial_theta: [2.3, 0.8]\n  theta1_rate: {constant: 0}\n";
  const std::string rest = "  duration: 1\n  theta2_rate: {constant: 0}\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"  theta2_rate: {constant: 0}\n  duration: -1\n", "simulation.duration"},
      {rest + "  sensors:\n    theta1:\n      rate: -5\n", "simulation.sensors.theta1.rate"},
      {rest + "  sensors:\n    theta2:\n      time_offset: 2\n",
       "simulation.sensors.theta2.time_offset"},
      {rest + "  integration:\n    method: euler\n    step: -0.1\n",
       "simulation.integration.step"},
      {rest + "  noise:\n    theta_std: 0.9\n", "simulation.noise.theta_std"},
      {rest + "  noise:\n    taxel_pitch: 0.9\n", "simulation.noise.taxel_pitch"},
      {rest + "  noise:\n    outlier_fraction: 1\n", "simulation.noise.outlier_fraction"},
      {rest + "  noise:\n    dropout_fraction: -0.1\n", "simulation.noise.dropout_fraction"},
      {rest + "  noise:\n    outlier_amplitude: 4\n", "simulation.noise.outlier_amplitude"},
      {rest + "  noise:\n    theta_bias: [0, 0.7]\n", "simulation.noise.theta_bias"},
      {"  duration: 1\n  theta2_rate:\n    random_psd: -1\n", "simulation.theta2_rate"},
      {"  duration: 1\n  theta2_rate:\n    sines: [{amplitude: 1, frequency: -2}]\n",
       "simulation.theta2_rate"},
      {"  duration: 1\n  theta2_rate:\n    random_psd: 1\n  integration:\n    method: euler\n",
       "simulation.integration.method"},
      {"  theta2_rate: {constant: 0}\n  sensors: {theta1: {rate: 5e4}}\n  duration: 1e3\n",
       "simulation.duration"},
      {rest + "  noise:\n    theta_std: 0.01\n    theta_std: 0.02\n",
       "key 'theta_std' repeats the one on line 11"},
      {rest + "  duration: 2\n", "key 'duration' repeats the one on line 8"},
  };
  for (const auto& [simulation, key] : cases) {
    const std::string text = model + simulation;
    testing::WriteText(path, text);
    Scenario scenario;
    std::string error;
    EXPECT_FALSE(LoadScenario(path, &scenario, &error)) << text;
    const int last_line = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
    const std::string expected = "scenario.yaml:" + std::to_string(last_line) + ": " + key;
    EXPECT_NE(error.find(expected), std::string::npos) << "want '" << expected << "' in: " << error;
  }
}

TEST(Scenario, LoadsRandomMotionsAndTheirBadKeysNameTheLine) {
  const std::string path = testing::ScratchDir() + "/random_motion.yaml";
  // Lines 1-4: the model; the simulation starts on line 5.
  const std::string base =
      "arm_radius: 0.1\narm_offset: [-0.6, 0]\nlink_lengths: [0.8, 0.8]\n"
      "sensor: {theta_std: 0.01}\n"
      "simulation:\n  duration: 1\n  initial_theta: [2.3, 0.8]\n";
  auto load = [&](const std::string& rates, Scenario* scenario, std::string* error) {
    testing::WriteText(path, base + rates);
    return LoadScenario(path, scenario, error);
  };
  Scenario scenario;
  std::string error;
  ASSERT_TRUE(load("  theta1_rate:\n    rest_and_move: {rest_duration: [0.5, 1.0], "
                   "amplitude: [0.1, 0.2], max_excursion: 0.3}\n"
                   "  theta2_rate: {random_jerk_psd: 0.25, rest_and_move: {}}\n"
                   "  noise: {theta_bias: [0.01, -0.02]}\n",
                   &scenario, &error))
      << error;
  const RestAndMove& m1 = scenario.theta1_rate.rest_and_move;
  EXPECT_TRUE(m1.enabled);
  EXPECT_EQ(m1.rest_min, 0.5);
  EXPECT_EQ(m1.rest_max, 1.0);
  EXPECT_EQ(m1.move_min, RestAndMove().move_min);  // the default
  EXPECT_EQ(m1.amplitude_max, 0.2);
  EXPECT_EQ(m1.max_excursion, 0.3);
  EXPECT_TRUE(scenario.theta2_rate.rest_and_move.enabled);
  EXPECT_EQ(scenario.theta2_rate.random_jerk_psd, 0.25);
  EXPECT_EQ(scenario.noise.theta_bias, Eigen::Vector2d(0.01, -0.02));

  auto error_of = [&](const std::string& rates) {
    std::string why;
    EXPECT_FALSE(load(rates, &scenario, &why)) << rates;
    return why;
  };
  const std::string theta2 = "  theta2_rate: {constant: 0}\n";
  // Line 9 holds the rest_and_move map.
  EXPECT_NE(error_of("  theta1_rate:\n    rest_and_move:\n      rest_duration: [1.2, 0.4]\n" + theta2)
                .find(":10: 'rest_duration' must be [min, max] with 0 < min <= max"),
            std::string::npos);
  EXPECT_NE(error_of("  theta1_rate:\n    rest_and_move: {pause: 1}\n" + theta2)
                .find(":9: unknown key 'pause' in 'rest_and_move'"),
            std::string::npos);
  EXPECT_NE(error_of("  theta1_rate:\n    rest_and_move: {max_excursion: 0.1}\n" + theta2)
                .find(":9: 'max_excursion' must be at least the largest amplitude"),
            std::string::npos);
  EXPECT_NE(error_of("  theta1_rate:\n    random_jerk_psd: fast\n" + theta2)
                .find(":9: 'random_jerk_psd'"),
            std::string::npos);
  EXPECT_NE(error_of("  theta1_rate: {random_jerk_psd: -1}\n" + theta2).find("random_psd"),
            std::string::npos);
  EXPECT_NE(error_of("  theta1_rate: {rest_and_move: {}}\n" + theta2 +
                     "  integration: {method: euler}\n")
                .find("need integration method exact"),
            std::string::npos);
  EXPECT_NE(error_of("  theta1_rate: {constant: 0}\n" + theta2 +
                     "  arm_offset_rate:\n    x: {rest_and_move: {}}\n")
                .find(":11: 'rest_and_move' applies to theta1_rate and theta2_rate only"),
            std::string::npos);
  EXPECT_NE(error_of("  theta1_rate: {constant: 0}\n" + theta2 + "  noise: {theta_bias: [0.01]}\n")
                .find(":10: 'theta_bias' must be a list of two numbers"),
            std::string::npos);
  EXPECT_NE(error_of("  theta1_rate: {constant: 0}\n" + theta2 + "  noise: {theta_bias: [30, 0]}\n")
                .find("noise.theta_bias must be within"),
            std::string::npos);
}

}  // namespace
}  // namespace cradle
