// EstimateChainDirect (cradle/direct_estimator.h): the direct baseline for
// an object of N links on M arms.
#include <cmath>
#include <string>
#include <vector>

#include "chain_scenario_util.h"
#include "cradle/direct_estimator.h"
#include "cradle/simulator.h"
#include "gtest/gtest.h"
#include "model/chain_geometry.h"
#include "test_util.h"

namespace cradle {
namespace {

using testing::ChainLogOf;
using testing::ChainScenarioWithNoise;
using testing::SimulatedChain;

ChainStateTrajectory Estimated(const Model& model, const TactileLog& log) {
  ChainStateTrajectory estimate;
  std::string error;
  EXPECT_TRUE(EstimateChainDirect(model, log, &estimate, &error)) << error;
  return estimate;
}

const char* const kLayouts[] = {"person.yaml", "three_arms.yaml"};

// Noiseless readings of a configuration are its angles: the lengths, the
// slips, the joints and the hanging links' angles are the truth's (eq. 11
// per pair is exact for consistent angles), and every column is the
// truth's in name and order.
TEST(ChainDirectEstimator, NoiselessReadingsGiveTheTruthsConfiguration) {
  for (const char* name : kLayouts) {
    const Scenario scenario = ChainScenarioWithNoise(name, "  noise:\n    theta_std: 0.0\n");
    const ChainSimulationResult truth = SimulatedChain(scenario, 1);
    const ChainStateTrajectory estimate = Estimated(scenario.model, ChainLogOf(truth));
    const StateLayout& layout = estimate.layout;
    ASSERT_EQ(layout.Header(false, false), truth.layout.Header(false, false)) << name;
    ASSERT_EQ(estimate.t.size(), truth.t.size()) << name;
    std::vector<int> configuration;
    for (int k = 0; k < layout.contacts(); ++k) {
      configuration.push_back(layout.theta_column(k));
      configuration.push_back(layout.l_column(k));
      configuration.push_back(layout.d_column(k));
    }
    for (int j = 0; j + 1 < layout.links(); ++j) {
      configuration.push_back(layout.joint_x_column(j));
      configuration.push_back(layout.joint_y_column(j));
    }
    for (std::size_t i = 0; i < layout.hanging_links().size(); ++i) {
      configuration.push_back(layout.hanging_angle_column(static_cast<int>(i)));
    }
    double worst = 0.0;
    for (std::size_t row = 0; row < truth.t.size(); ++row) {
      EXPECT_EQ(estimate.flags[row] & StateFlag::kSingular, 0u) << name << " row " << row;
      for (int col : configuration) {
        worst = std::max(worst, std::abs(estimate.value[row][col] - truth.truth[row][col]));
      }
    }
    EXPECT_LT(worst, 1e-9) << name;
  }
}

// The rates: with one closure per pair of unknowns (the person) l_dot
// solves eq. 17 at the readings' theta_dot exactly, and on both layouts the
// backward differences' error shrinks with the step: l_dot's error against
// the truth at 1 kHz is under a fifth of that at 100 Hz (first order in dt).
TEST(ChainDirectEstimator, RatesSolveEq17AndConvergeWithTheStep) {
  for (const char* name : kLayouts) {
    std::vector<double> rms;
    for (const char* rate : {"100", "1000"}) {
      std::string noise = std::string("  noise:\n    theta_std: 0.0\n");
      Scenario scenario = ChainScenarioWithNoise(name, noise);
      for (SensorTiming& sensor : scenario.chain.sensors) sensor.rate_hz = std::stod(rate);
      const ChainSimulationResult truth = SimulatedChain(scenario, 1);
      const ChainStateTrajectory estimate = Estimated(scenario.model, ChainLogOf(truth));
      const StateLayout& layout = estimate.layout;
      const internal::ChainGeometry geometry = internal::ChainGeometryOfModel(scenario.model);
      const int m = layout.contacts();
      double sum = 0.0, worst_closure_rate = 0.0;
      std::size_t count = 0;
      for (std::size_t row = 1; row < truth.t.size(); ++row) {
        std::vector<internal::ContactMotion<double>> motion(m);
        for (int k = 0; k < m; ++k) {
          const std::vector<double>& v = estimate.value[row];
          motion[k] = {v[layout.theta_column(k)], v[layout.theta_dot_column(k)],
                       v[layout.l_column(k)], v[layout.l_dot_column(k)]};
          const double error = v[layout.l_dot_column(k)] - truth.truth[row][layout.l_dot_column(k)];
          sum += error * error;
          ++count;
        }
        double residual[internal::kMaxClosureRows];
        for (int k = 0; k + 1 < m; ++k) {
          const int rows = internal::ClosureRateResidual<double>(geometry, k, motion[k],
                                                                 motion[k + 1], residual);
          for (int r = 0; r < rows; ++r) {
            worst_closure_rate = std::max(worst_closure_rate, std::abs(residual[r]));
          }
        }
      }
      if (std::string(name) == "person.yaml") {
        EXPECT_LT(worst_closure_rate, 1e-12) << rate;
      }
      rms.push_back(std::sqrt(sum / static_cast<double>(count)));
    }
    EXPECT_GT(rms[0], 0.0) << name;
    EXPECT_LT(rms[1], 0.2 * rms[0]) << name << ": " << rms[0] << " -> " << rms[1];
  }
}

// Every _std is theta_std times the norm of the row's derivatives by the
// readings it uses (this row's, the one before and the reference row's):
// checked against central differences of the whole estimate, one reading
// moved at a time.
TEST(ChainDirectEstimator, StdsAreTheReadingsNoisePropagatedToFirstOrder) {
  for (const char* name : kLayouts) {
    const Scenario scenario = ChainScenarioWithNoise(name, "  noise:\n    theta_std: 0.01745\n");
    const TactileLog log = ChainLogOf(SimulatedChain(scenario, 3));
    const ChainStateTrajectory estimate = Estimated(scenario.model, log);
    const StateLayout& layout = estimate.layout;
    const std::size_t row = 200;
    std::vector<double> variance(layout.columns(), 0.0);
    constexpr double kStep = 1e-6;
    for (std::size_t used : {std::size_t{0}, row - 1, row}) {
      for (int k = 0; k < layout.contacts(); ++k) {
        std::vector<std::vector<double>> at;
        for (double step : {kStep, -kStep}) {
          TactileLog moved = log;
          double* theta[] = {&moved.samples[used].theta1, &moved.samples[used].theta2,
                             &moved.samples[used].theta3, &moved.samples[used].theta4};
          *theta[k] += step;
          at.push_back(Estimated(scenario.model, moved).value[row]);
        }
        for (int col = 0; col < layout.columns(); ++col) {
          const double derivative = (at[0][col] - at[1][col]) / (2.0 * kStep);
          variance[col] +=
              scenario.model.theta_std * scenario.model.theta_std * derivative * derivative;
        }
      }
    }
    for (int col = 0; col < layout.columns(); ++col) {
      const double expected = std::sqrt(variance[col]);
      EXPECT_NEAR(estimate.std[row][col], expected, 1e-5 * expected + 1e-12)
          << name << " " << layout.column_name(col);
    }
    // The rates' std is far above the angles' (a difference over dt).
    EXPECT_GT(estimate.std[row][layout.theta_dot_column(0)],
              50.0 * estimate.std[row][layout.theta_column(0)])
        << name;
  }
}

// The std is honest: over 20 noisy logs (Gaussian noise only) the lengths',
// the joints' and the held head's errors, in units of their std, have a mean
// square within the 95 % band of the runs' chi-square (each run's rows share
// its draws, so a run counts once: [0.59, 1.59] for 20 runs, widened to
// [0.5, 1.7] for the joints' two correlated axes).
TEST(ChainDirectEstimator, ErrorsMatchTheirStd) {
  for (const char* name : kLayouts) {
    const Scenario scenario = ChainScenarioWithNoise(name, "  noise:\n    theta_std: 0.01745\n");
    double l_sum = 0.0, joint_sum = 0.0, phi_sum = 0.0;
    std::size_t l_count = 0, joint_count = 0, phi_count = 0;
    for (unsigned long long seed = 1; seed <= 20; ++seed) {
      const ChainSimulationResult truth = SimulatedChain(scenario, seed);
      const ChainStateTrajectory estimate = Estimated(scenario.model, ChainLogOf(truth));
      const StateLayout& layout = estimate.layout;
      for (std::size_t row = 0; row < truth.t.size(); ++row) {
        if (estimate.flags[row] & StateFlag::kSingular) continue;
        const auto z2 = [&](int col) {
          const double z =
              (estimate.value[row][col] - truth.truth[row][col]) / estimate.std[row][col];
          return z * z;
        };
        for (int k = 0; k < layout.contacts(); ++k, ++l_count) l_sum += z2(layout.l_column(k));
        for (int j = 0; j + 1 < layout.links(); ++j, joint_count += 2) {
          joint_sum += z2(layout.joint_x_column(j)) + z2(layout.joint_y_column(j));
        }
        // A hanging link held by a stiff joint (the person's head) moves
        // with the readings; a frictionless one hangs, std 0, exactly.
        for (std::size_t i = 0; i < layout.hanging_links().size(); ++i) {
          const int col = layout.hanging_angle_column(static_cast<int>(i));
          if (estimate.std[row][col] == 0.0) {
            EXPECT_NEAR(estimate.value[row][col], truth.truth[row][col], 1e-12);
            continue;
          }
          const double z = std::remainder(estimate.value[row][col] - truth.truth[row][col],
                                          2.0 * 3.14159265358979323846) /
                           estimate.std[row][col];
          phi_sum += z * z;
          ++phi_count;
        }
      }
    }
    const double l_nees = l_sum / static_cast<double>(l_count);
    const double joint_nees = joint_sum / static_cast<double>(joint_count);
    EXPECT_GT(l_nees, 0.59) << name;
    EXPECT_LT(l_nees, 1.59) << name;
    EXPECT_GT(joint_nees, 0.5) << name;
    EXPECT_LT(joint_nees, 1.7) << name;
    if (phi_count > 0) {
      const double phi_nees = phi_sum / static_cast<double>(phi_count);
      EXPECT_GT(phi_nees, 0.59) << name;
      EXPECT_LT(phi_nees, 1.59) << name;
    }
    EXPECT_EQ(phi_count > 0, std::string(name) == "person.yaml") << name;
  }
}

// Missing readings hold the last one and flag the row (contact 3's own
// bit); a log with fewer theta columns than arms, or one reading of an arm,
// is refused with the reason, and nothing is returned.
TEST(ChainDirectEstimator, FlagsMissingReadingsAndRefusesAShortLog) {
  const Scenario scenario =
      ChainScenarioWithNoise("three_arms.yaml", "  noise:\n    theta_std: 0.0\n");
  TactileLog log = ChainLogOf(SimulatedChain(scenario, 1));
  log.samples[10].theta3 = std::nan("");
  const ChainStateTrajectory estimate = Estimated(scenario.model, log);
  EXPECT_EQ(estimate.flags[10], StateLayout::MissingFlag(2));
  EXPECT_EQ(estimate.value[10][estimate.layout.theta_column(2)], log.samples[9].theta3);
  EXPECT_EQ(estimate.flags[11], 0u);

  ChainStateTrajectory refused;
  std::string error;
  TactileLog two = log;
  two.contacts = 2;
  EXPECT_FALSE(EstimateChainDirect(scenario.model, two, &refused, &error));
  EXPECT_EQ(error, "the log has the readings of 2 arms; the model's object rests on 3");
  TactileLog once = log;
  for (std::size_t k = 1; k < once.samples.size(); ++k) once.samples[k].theta2 = std::nan("");
  EXPECT_FALSE(EstimateChainDirect(scenario.model, once, &refused, &error));
  EXPECT_EQ(error, "the log has fewer than two theta2 readings; a rate needs two");
  EXPECT_TRUE(refused.t.empty());
  // A log in milliseconds, as EstimateLog refuses it.
  TactileLog milliseconds = log;
  for (TactileSample& sample : milliseconds.samples) sample.t *= 1000.0;
  EXPECT_FALSE(EstimateChainDirect(scenario.model, milliseconds, &refused, &error));
  EXPECT_NE(error.find("milliseconds"), std::string::npos) << error;
  Model two_link;
  ASSERT_TRUE(LoadModel(testing::DataPath("sample.yaml"), &two_link, &error)) << error;
  EXPECT_FALSE(EstimateChainDirect(two_link, log, &refused, &error));
  EXPECT_NE(error.find("estimated by EstimateDirect"), std::string::npos) << error;
}

// Statics without a regular solution in every row (the shank's centre of
// mass on the frictionless knee: any angle balances it) are an error naming
// the cause, not a file of zeros; in every mode.
// The paper's object written as an object of two links on two arms: with
// the arms fixed and with arm 2 moving (the log's x_rl, y_rl columns), its
// direct estimate is the paper's direct estimate, column by column (values
// and std to 1e-9), its joint the paper's p3. Offset columns on three arms
// are refused.
TEST(ChainDirectEstimator, ThePapersObjectOnMovingArmsIsThePapersDirectEstimate) {
  Scenario scenario;
  std::string error;
  ASSERT_TRUE(LoadScenario(testing::DataPath("sample.yaml"), &scenario, &error)) << error;
  const Model& paper = scenario.model;
  const Model chain = testing::PapersObjectAsChain(paper);
  ASSERT_TRUE(chain.IsValid(&error)) << error;
  for (bool moving : {false, true}) {
    SCOPED_TRACE(moving ? "arm 2 moving" : "arms fixed");
    Scenario run = scenario;
    run.arm_offset_moves = moving;
    run.arm_offset_x_rate.sines = {{0.02, 0.15, 0.0}};
    run.arm_offset_y_rate.sines = {{0.01, 0.1, 1.0}};
    SimulationResult sim;
    ASSERT_TRUE(Simulate(run, 5, &sim, &error)) << error;
    ASSERT_EQ(sim.log.has_arm_offset_columns, moving);
    StateTrajectory expected;
    ASSERT_TRUE(EstimateDirect(paper, sim.log, &expected, &error)) << error;
    const ChainStateTrajectory estimate = Estimated(chain, sim.log);
    ASSERT_EQ(estimate.t.size(), expected.rows.size());
    const StateLayout& layout = estimate.layout;
    int compared = 0;
    for (std::size_t k = 0; k < expected.rows.size(); ++k) {
      const StateRow& row = expected.rows[k];
      if (row.flags & StateFlag::kSingular) continue;
      for (int c = 0; c < StateColumn::kP3x; ++c) {
        ASSERT_NEAR(estimate.value[k][c], row.value[c], 1e-9) << k << " " << c;
        ASSERT_NEAR(estimate.std[k][c], row.std[c], 1e-9 * (1.0 + row.std[c])) << k << " " << c;
      }
      EXPECT_NEAR(estimate.value[k][layout.joint_x_column(0)], row.value[StateColumn::kP3x], 1e-9);
      EXPECT_NEAR(estimate.value[k][layout.joint_y_column(0)], row.value[StateColumn::kP3y], 1e-9);
      ++compared;
    }
    EXPECT_GT(compared, 400);
  }
  Scenario three = ChainScenarioWithNoise("three_arms.yaml", testing::kBundledChainNoise);
  TactileLog log = ChainLogOf(SimulatedChain(three, 1));
  log.has_arm_offset_columns = true;
  for (TactileSample& sample : log.samples) sample.arm_offset = Eigen::Vector2d(-0.5, 0.0);
  ChainStateTrajectory refused;
  EXPECT_FALSE(EstimateChainDirect(three.model, log, &refused, &error));
  EXPECT_NE(error.find("an object on 3 arms takes its arms' offsets from the model only"),
            std::string::npos)
      << error;
}

TEST(ChainDirectEstimator, StaticsThatHaveNoSolutionAreRefused) {
  Scenario scenario = ChainScenarioWithNoise("person.yaml", "  noise:\n    theta_std: 0.0\n");
  const TactileLog log = ChainLogOf(SimulatedChain(scenario, 1));
  scenario.model.chain.centers_of_mass[0] = scenario.model.chain.link_lengths[0];
  ChainStateTrajectory estimate;
  std::string error;
  EXPECT_FALSE(EstimateChainDirect(scenario.model, log, &estimate, &error));
  EXPECT_EQ(error.rfind("no row could be solved: the hanging links' statics: a singular "
                        "configuration (smallest singular value ",
                        0),
            0u)
      << error;
  EXPECT_NE(error.find("of the moment balance's Jacobian in the hanging angles, below its floor"),
            std::string::npos)
      << error;
  EXPECT_TRUE(estimate.t.empty());
}

}  // namespace
}  // namespace cradle
