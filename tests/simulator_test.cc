#include "cradle/simulator.h"

#include <cmath>

#include "Eigen/Cholesky"
#include "gtest/gtest.h"
#include "solver/white_noise.h"
#include "test_util.h"
#include "tools/simulated_motion.h"
#include "util/random.h"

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


// Rest-and-move on both angles, noise-free, 1 kHz for 30 s.
Scenario RestAndMoveScenario() {
  Scenario s = BaseScenario();
  s.duration = 30.0;
  s.sensor1.rate_hz = s.sensor2.rate_hz = 1000.0;
  s.theta1_rate = RateProfile();
  s.theta2_rate = RateProfile();
  s.theta1_rate.rest_and_move.enabled = true;
  s.theta2_rate.rest_and_move.enabled = true;
  return s;
}

TEST(Simulator, RestAndMoveRatesAreTheDerivativeOfTheAngles) {
  const Scenario scenario = RestAndMoveScenario();
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 3, &sim, &error)) << error;
  const auto& rows = sim.truth.rows;
  const double dt = 1e-3;
  const RestAndMove& m = scenario.theta1_rate.rest_and_move;
  for (int angle = 0; angle < 2; ++angle) {
    const int position = angle == 0 ? StateColumn::kTheta1 : StateColumn::kTheta2;
    const int rate = angle == 0 ? StateColumn::kTheta1Dot : StateColumn::kTheta2Dot;
    const double theta0 = rows.front().value[position];
    for (std::size_t k = 2; k + 2 < rows.size(); ++k) {
      // Five-point central difference: its error here is below 1e-5 rad/s
      // (theta is C2 with a bounded jerk, up to 60 amplitude / T^3 ~ 60
      // rad/s^3); a rate off by a factor of the move's duration would miss
      // by 0.1 rad/s.
      const double derivative =
          (rows[k - 2].value[position] - 8.0 * rows[k - 1].value[position] +
           8.0 * rows[k + 1].value[position] - rows[k + 2].value[position]) /
          (12.0 * dt);
      ASSERT_NEAR(derivative, rows[k].value[rate], 2e-5) << "angle " << angle + 1 << " row " << k;
    }
    // Runs of exactly zero rate (rests) and of non-zero rate (moves).
    std::vector<double> rests, moves, amplitudes;
    std::size_t start = 0;
    for (std::size_t k = 1; k <= rows.size(); ++k) {
      const bool resting = rows[start].value[rate] == 0.0;
      if (k < rows.size() && (rows[k].value[rate] == 0.0) == resting) continue;
      const bool last = k == rows.size();
      // A run's duration: from its first row to the next run's first row.
      const double duration = (last ? rows[k - 1].t : rows[k].t) - rows[start].t;
      if (resting && !last) rests.push_back(duration);
      if (!resting && !last) {
        moves.push_back(duration);
        amplitudes.push_back(rows[k].value[position] - rows[start].value[position]);
      }
      start = k;
    }
    ASSERT_GE(moves.size(), 10u) << "angle " << angle + 1;
    EXPECT_EQ(rows.front().value[rate], 0.0);  // a log starts at rest
    // Each rest and move lasts a duration of its range (to a sample), and a
    // rest separates every two moves.
    EXPECT_GE(rests.size(), moves.size());
    for (double r : rests) {
      EXPECT_GE(r, m.rest_min - dt);
      EXPECT_LE(r, m.rest_max + 2 * dt);
    }
    for (double d : moves) {
      EXPECT_GE(d, m.move_min - 2 * dt);
      EXPECT_LE(d, m.move_max + dt);
    }
    int positive = 0;
    for (double a : amplitudes) {
      EXPECT_GE(std::abs(a), m.amplitude_min - 1e-6);
      EXPECT_LE(std::abs(a), m.amplitude_max + 1e-6);
      positive += a > 0.0 ? 1 : 0;
    }
    // Both signs occur.
    EXPECT_GT(positive, 0);
    EXPECT_LT(positive, static_cast<int>(amplitudes.size()));
    for (const StateRow& row : rows) {
      EXPECT_LE(std::abs(row.value[position] - theta0), m.max_excursion + 1e-12);
    }
  }
}

TEST(Simulator, RandomMotionsLeaveTheSensorDrawsAlone) {
  Scenario still = RestAndMoveScenario();
  still.duration = 5.0;
  still.theta1_rate = RateProfile();
  still.theta2_rate = RateProfile();
  still.noise.theta_std = 0.01;
  still.noise.dropout_fraction = 0.1;
  Scenario moving = still;
  moving.theta1_rate.rest_and_move.enabled = true;
  moving.theta2_rate.random_jerk_psd = 1e-3;
  SimulationResult a, b;
  std::string error;
  ASSERT_TRUE(Simulate(still, 4, &a, &error)) << error;
  ASSERT_TRUE(Simulate(moving, 4, &b, &error)) << error;
  ASSERT_EQ(a.log.samples.size(), b.log.samples.size());
  int moved = 0;
  for (std::size_t k = 0; k < a.log.samples.size(); ++k) {
    const auto& ta = a.truth.rows[k].value;
    const auto& tb = b.truth.rows[k].value;
    moved += tb[StateColumn::kTheta1] != ta[StateColumn::kTheta1] ? 1 : 0;
    for (int sensor = 0; sensor < 2; ++sensor) {
      const int column = sensor == 0 ? StateColumn::kTheta1 : StateColumn::kTheta2;
      const double ea = Reading(a.log.samples[k], sensor) - ta[column];
      const double eb = Reading(b.log.samples[k], sensor) - tb[column];
      EXPECT_EQ(std::isnan(ea), std::isnan(eb));
      if (!std::isnan(ea)) {
        EXPECT_NEAR(ea, eb, 1e-14);
      }
    }
  }
  EXPECT_GT(moved, 1000);
}

TEST(Simulator, ThetaBiasOffsetsTheReadingsNotTheTruth) {
  Scenario scenario = BaseScenario();
  scenario.duration = 1.0;
  SimulationResult plain, biased;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 1, &plain, &error)) << error;
  scenario.noise.theta_bias = Eigen::Vector2d(0.01, -0.02);
  ASSERT_TRUE(Simulate(scenario, 1, &biased, &error)) << error;
  EXPECT_EQ(FormatStateFile(plain.truth), FormatStateFile(biased.truth));
  for (std::size_t k = 0; k < biased.log.samples.size(); ++k) {
    EXPECT_NEAR(biased.log.samples[k].theta1 - plain.log.samples[k].theta1, 0.01, 1e-15);
    EXPECT_NEAR(biased.log.samples[k].theta2 - plain.log.samples[k].theta2, -0.02, 1e-15);
  }
}

// The white-noise-jerk walk's increments x_{k+1} - F x_k, whitened by the
// Cholesky factor of their claimed covariance q Q(dt) (white_noise.h), over
// steps of 0.1 ms to 20 ms: their sample covariance is the identity. With n
// = 20000 every entry's sampling std is at most sqrt(2 / n) = 0.01, so a
// bound of 5 of them fails by chance with odds below 6e-7 per entry (about
// 4e-6 for the six); a Q off by 10 % in any entry, or a step taken with the
// wrong dt, fails it.
TEST(Simulator, JerkRandomWalkHasTheExactDiscreteCovariance) {
  const double q = 2.0;  // rad^2/s^5
  internal::RandomWalkAcceleration walk(q, 11);
  internal::Random steps(12);
  const int n = 20000;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  double t = 0.0, sum_acceleration = 0.0, sum_squared_acceleration = 0.0, sum_dt = 0.0;
  Eigen::Vector3d x = walk.At(0.0);
  for (int k = 0; k < n; ++k) {
    const double dt = 1e-4 * std::pow(200.0, steps.Uniform());
    t += dt;
    const Eigen::Vector3d next = walk.At(t);
    const Eigen::Vector3d innovation = next - internal::ConstantAccelerationTransition(dt) * x;
    const Eigen::Matrix3d lower =
        (q * internal::WhiteNoiseJerkCovariance(dt)).llt().matrixL();
    const Eigen::Vector3d white = lower.triangularView<Eigen::Lower>().solve(innovation);
    sum += white * white.transpose();
    // The acceleration's increments alone: variance q dt.
    const double increment = next(2) - x(2);
    sum_acceleration += increment / std::sqrt(q * dt);
    sum_squared_acceleration += increment * increment / (q * dt);
    sum_dt += dt;
    x = next;
  }
  const Eigen::Matrix3d covariance = sum / n;
  const double bound = 5.0 * std::sqrt(2.0 / n);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(covariance(i, j), i == j ? 1.0 : 0.0, bound) << i << ", " << j;
    }
  }
  EXPECT_NEAR(sum_squared_acceleration / n, 1.0, bound);
  EXPECT_NEAR(sum_acceleration / n, 0.0, 5.0 / std::sqrt(n));
  EXPECT_GT(sum_dt, 10.0);
}

TEST(Simulator, JerkRandomWalkDrivesTheAngles) {
  Scenario scenario = BaseScenario();
  scenario.duration = 2.0;
  scenario.theta1_rate = RateProfile();
  scenario.theta2_rate = RateProfile();
  scenario.theta2_rate.random_jerk_psd = 1.0;
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 2, &sim, &error)) << error;
  const auto& rows = sim.truth.rows;
  double largest_rate = 0.0;
  for (std::size_t k = 0; k + 1 < rows.size(); ++k) {
    EXPECT_EQ(rows[k].value[StateColumn::kTheta1Dot], 0.0);
    largest_rate = std::max(largest_rate, std::abs(rows[k].value[StateColumn::kTheta2Dot]));
    // theta2 is the integral of its rate. The trapezoid rule is exact for a
    // rate that is linear over the step; here the acceleration wanders by
    // about sqrt(q dt) = 0.1 rad/s^2 over a step of dt = 0.01 s, an error of
    // order dt^2 sqrt(q dt) / 12 ~ 1e-6 rad. A rate that is not theta's
    // derivative would miss by ~dt |rate| ~ 5e-4.
    const double dt = rows[k + 1].t - rows[k].t;
    const double trapezoid =
        0.5 * dt * (rows[k].value[StateColumn::kTheta2Dot] + rows[k + 1].value[StateColumn::kTheta2Dot]);
    EXPECT_NEAR(rows[k + 1].value[StateColumn::kTheta2] - rows[k].value[StateColumn::kTheta2], trapezoid,
                2e-5);
  }
  EXPECT_GT(largest_rate, 0.05);
}

}  // namespace
}  // namespace cradle
