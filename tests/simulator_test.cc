#include "cradle/simulator.h"

#include <cmath>

#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

// A scenario of the substitute geometry with slow motion, built in code.
Scenario BaseScenario() {
  Scenario s = testing::SubstituteScenario(20.0, 0.01);
  s.noise.theta_std = 0.0;  // each test sets the noise it needs
  s.theta1_rate.sines = {{0.2, 0.2, 0.0}};
  s.theta2_rate.sines = {{0.2, 0.15, 0.0}};
  return s;
}

double Reading(const TactileSample& s, int sensor) { return sensor == 0 ? s.theta1 : s.theta2; }

TEST(Simulator, VelocityCaseReproducesFigure7Inputs) {
  const SimulationResult sim = testing::SimulateBundled("paper_velocity.yaml");
  ASSERT_EQ(sim.truth.rows.size(), 101u);
  for (std::size_t k = 0; k < sim.truth.rows.size(); ++k) {
    const StateRow& row = sim.truth.rows[k];
    EXPECT_NEAR(row.t, 0.01 * static_cast<double>(k), 1e-15);
    EXPECT_NEAR(row.value[StateColumn::kTheta1Dot], -1.5 * row.t, 1e-14);
    EXPECT_NEAR(row.value[StateColumn::kTheta2Dot], row.t, 1e-14);
    if (k + 1 < sim.truth.rows.size()) {
      // Forward Euler with dt = 0.01 s.
      const StateRow& next = sim.truth.rows[k + 1];
      EXPECT_NEAR(next.value[StateColumn::kTheta1], row.value[StateColumn::kTheta1] + 0.01 * row.value[StateColumn::kTheta1Dot], 1e-14);
      EXPECT_NEAR(next.value[StateColumn::kTheta2], row.value[StateColumn::kTheta2] + 0.01 * row.value[StateColumn::kTheta2Dot], 1e-14);
    }
    // Noise-free, as in the paper: the log is the truth.
    EXPECT_EQ(sim.log.samples[k].theta1, row.value[StateColumn::kTheta1]);
    EXPECT_EQ(sim.log.samples[k].theta2, row.value[StateColumn::kTheta2]);
  }
}

TEST(Simulator, TruthSlipObeysEquations12And18) {
  for (const char* name : {"paper_case3.yaml", "sample.yaml", "sample_async.yaml"}) {
    Scenario scenario;
    const SimulationResult sim = testing::SimulateBundled(name, &scenario);
    const double r_a = scenario.model.arm_radius;
    const auto& first = sim.truth.rows.front().value;
    for (std::size_t k = 0; k < sim.truth.rows.size(); ++k) {
      const auto& v = sim.truth.rows[k].value;
      EXPECT_NEAR(v[StateColumn::kD1], (v[StateColumn::kL1] - first[StateColumn::kL1]) + r_a * (v[StateColumn::kTheta1] - first[StateColumn::kTheta1]), 1e-15);
      EXPECT_NEAR(v[StateColumn::kD2], (v[StateColumn::kL2] - first[StateColumn::kL2]) - r_a * (v[StateColumn::kTheta2] - first[StateColumn::kTheta2]), 1e-15);
      EXPECT_NEAR(v[StateColumn::kD1Dot], v[StateColumn::kL1Dot] + r_a * v[StateColumn::kTheta1Dot], 1e-15);
      EXPECT_NEAR(v[StateColumn::kD2Dot], v[StateColumn::kL2Dot] - r_a * v[StateColumn::kTheta2Dot], 1e-15);
      // The rates are the derivatives of the positions (exact integration):
      // a five-point central difference, accurate to O(dt^4).
      if (k >= 2 && k + 2 < sim.truth.rows.size() && scenario.sensor1.rate_hz == scenario.sensor2.rate_hz) {
        const auto& rows = sim.truth.rows;
        const double dt = rows[k + 1].t - rows[k].t;
        for (const auto& [position, rate] : {std::pair<int, int>{StateColumn::kD1, StateColumn::kD1Dot}, {StateColumn::kD2, StateColumn::kD2Dot},
                                             {StateColumn::kL1, StateColumn::kL1Dot}, {StateColumn::kL2, StateColumn::kL2Dot}, {StateColumn::kTheta2, StateColumn::kTheta2Dot}}) {
          const double derivative =
              (rows[k - 2].value[position] - 8.0 * rows[k - 1].value[position] +
               8.0 * rows[k + 1].value[position] - rows[k + 2].value[position]) /
              (12.0 * dt);
          // Truncation is ~1e-6 here; a wrong term of eq. 12 or 18 would
          // show as ~r_a theta_dot = 0.05.
          EXPECT_NEAR(derivative, v[rate], 1e-5)
              << name << " row " << k << " column " << StateColumnName(rate);
        }
      }
    }
  }
}

TEST(Simulator, RollingAtOneContactSlidesAtBoth) {
  // Case 1 of the paper: theta2_dot = 0, yet link 2 slides over the left arm.
  const SimulationResult case1 = testing::SimulateBundled("paper_case1.yaml");
  const auto& end1 = case1.truth.rows.back().value;
  EXPECT_EQ(end1[StateColumn::kTheta2], case1.truth.rows.front().value[StateColumn::kTheta2]);
  EXPECT_GT(std::abs(end1[StateColumn::kD2]), 0.05);
  EXPECT_GT(std::abs(end1[StateColumn::kD1]), 0.05);
  // Case 2, the mirror image: theta1_dot = 0, link 1 slides.
  const SimulationResult case2 = testing::SimulateBundled("paper_case2.yaml");
  const auto& end2 = case2.truth.rows.back().value;
  EXPECT_EQ(end2[StateColumn::kTheta1], case2.truth.rows.front().value[StateColumn::kTheta1]);
  EXPECT_GT(std::abs(end2[StateColumn::kD1]), 0.05);
  EXPECT_GT(std::abs(end2[StateColumn::kD2]), 0.05);
}

TEST(Simulator, SameSeedSameLogOtherSeedOtherLog) {
  Scenario scenario = BaseScenario();
  scenario.noise.theta_std = 0.01;
  scenario.noise.dropout_fraction = 0.1;
  SimulationResult a, b, c;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 5, &a, &error)) << error;
  ASSERT_TRUE(Simulate(scenario, 5, &b, &error)) << error;
  ASSERT_TRUE(Simulate(scenario, 6, &c, &error)) << error;
  EXPECT_EQ(FormatTactileLog(a.log), FormatTactileLog(b.log));
  EXPECT_NE(FormatTactileLog(a.log), FormatTactileLog(c.log));
  EXPECT_EQ(FormatStateFile(a.truth), FormatStateFile(c.truth));
}

// Errors of the readings that exist, and the share of readings dropped.
std::vector<double> ReadingErrors(const SimulationResult& sim, double* dropped_share) {
  std::vector<double> errors;
  int readings = 0;
  for (std::size_t k = 0; k < sim.log.samples.size(); ++k) {
    for (int sensor = 0; sensor < 2; ++sensor) {
      ++readings;
      const double reading = Reading(sim.log.samples[k], sensor);
      if (!std::isnan(reading)) {
        errors.push_back(reading - sim.truth.rows[k].value[sensor == 0 ? StateColumn::kTheta1 : StateColumn::kTheta2]);
      }
    }
  }
  *dropped_share = 1.0 - static_cast<double>(errors.size()) / readings;
  return errors;
}

TEST(Simulator, SensorModelHasTheRequestedStatistics) {
  Scenario scenario = BaseScenario();
  scenario.noise.theta_std = 0.01;
  scenario.noise.dropout_fraction = 0.3;
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 1, &sim, &error)) << error;
  ASSERT_EQ(sim.log.samples.size(), 2001u);
  double dropped = 0.0;
  std::vector<double> errors = ReadingErrors(sim, &dropped);
  EXPECT_NEAR(dropped, 0.3, 0.02);
  double sum = 0.0, sum_squared = 0.0;
  for (double e : errors) {
    sum += e;
    sum_squared += e * e;
  }
  const double n = static_cast<double>(errors.size());
  EXPECT_NEAR(sum / n, 0.0, 4.0 * 0.01 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum_squared / n), 0.01, 0.0005);

  // Outliers uniform in +-0.3 rad: 80 % of them land beyond 0.06 rad = 6 sigma.
  scenario.noise.dropout_fraction = 0.0;
  scenario.noise.outlier_fraction = 0.05;
  scenario.noise.outlier_amplitude = 0.3;
  ASSERT_TRUE(Simulate(scenario, 1, &sim, &error)) << error;
  errors = ReadingErrors(sim, &dropped);
  EXPECT_EQ(dropped, 0.0);
  int far = 0;
  for (double e : errors) far += std::abs(e) > 0.06 ? 1 : 0;
  EXPECT_NEAR(far / static_cast<double>(errors.size()), 0.05 * 0.8, 0.01);
}

TEST(Simulator, QuantizesToTheTaxelPitch) {
  Scenario scenario = BaseScenario();
  scenario.duration = 2.0;
  scenario.noise.theta_std = 0.0;
  scenario.noise.taxel_pitch = 0.005;
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 1, &sim, &error)) << error;
  for (std::size_t k = 0; k < sim.log.samples.size(); ++k) {
    for (int sensor = 0; sensor < 2; ++sensor) {
      const double reading = Reading(sim.log.samples[k], sensor);
      const double steps = reading / 0.005;
      EXPECT_NEAR(steps, std::round(steps), 1e-9);
      EXPECT_LE(std::abs(reading - sim.truth.rows[k].value[sensor]), 0.0025 + 1e-12);
    }
  }
}

TEST(Simulator, AsynchronousSensorsShareOneTimeline) {
  Scenario scenario = BaseScenario();
  scenario.duration = 1.0;
  scenario.sensor1 = {100.0, 0.0};
  scenario.sensor2 = {30.0, 0.002};
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 1, &sim, &error)) << error;
  int readings1 = 0, readings2 = 0;
  for (std::size_t k = 0; k < sim.log.samples.size(); ++k) {
    const TactileSample& s = sim.log.samples[k];
    if (k > 0) {
      EXPECT_GT(s.t, sim.log.samples[k - 1].t);
    }
    readings1 += s.has_theta1() ? 1 : 0;
    readings2 += s.has_theta2() ? 1 : 0;
    EXPECT_TRUE(s.has_theta1() || s.has_theta2()) << "row " << k << " has no reading";
    EXPECT_EQ(sim.truth.rows[k].t, s.t);
  }
  EXPECT_EQ(readings1, 101);
  EXPECT_EQ(readings2, 30);
  EXPECT_EQ(sim.log.samples.size(), 131u);
}

TEST(Simulator, ReportsSingularMotionAndContactsRunningOffTheLinks) {
  Scenario scenario = BaseScenario();
  scenario.theta1_rate = RateProfile();
  scenario.theta2_rate = RateProfile();
  scenario.theta2_rate.constant = -1.0;  // theta2 - theta1 reaches -pi
  scenario.duration = 3.0;
  // Long links and a wide singular band, so that the links stay on their
  // arms until the motion turns singular (l grows like 1 / sin).
  scenario.model.link_lengths = Eigen::Vector2d(15.0, 15.0);
  scenario.model.min_abs_sin = 0.1;
  SimulationResult sim;
  std::string error;
  EXPECT_FALSE(Simulate(scenario, 1, &sim, &error));
  EXPECT_NE(error.find("singular"), std::string::npos) << error;
  EXPECT_NE(error.find("at t = "), std::string::npos) << error;

  scenario = BaseScenario();
  scenario.model.link_lengths = Eigen::Vector2d(0.33, 0.33);
  scenario.theta1_rate = RateProfile();
  scenario.theta1_rate.constant = 0.5;
  EXPECT_FALSE(Simulate(scenario, 1, &sim, &error));
  EXPECT_NE(error.find("runs off link"), std::string::npos) << error;
}

}  // namespace
}  // namespace cradle
