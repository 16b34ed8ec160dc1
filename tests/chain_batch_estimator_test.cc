// EstimateChainBatch (src/estimators/chain_batch_estimator.h): the batch
// estimate of layouts the window solver does not hold (three arms, two
// contacts on one link).
#include "estimators/chain_batch_estimator.h"

#include <cmath>
#include <string>
#include <vector>

#include "chain_scenario_util.h"
#include "cradle/direct_estimator.h"
#include "cradle/log_estimator.h"
#include "cradle/simulator.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

using testing::ChainLogOf;
using testing::ChainScenarioWithNoise;
using testing::PapersObjectAsChain;
using testing::SimulatedChain;

// The same problem as the paper's batch: on the paper's object, with the
// same motion prior and both solves run to convergence, the same estimate
// (to 1e-4 of its std) and std, flags and all, under either motion model.
TEST(ChainBatchEstimator, ThePapersObjectIsThePapersBatchEstimate) {
  Scenario scenario;
  std::string error;
  ASSERT_TRUE(LoadScenario(testing::DataPath("sample.yaml"), &scenario, &error)) << error;
  const Model& paper = scenario.model;
  const Model chain = PapersObjectAsChain(paper);
  ASSERT_TRUE(chain.IsValid(&error)) << error;
  SimulationResult sim;
  ASSERT_TRUE(Simulate(scenario, 5, &sim, &error)) << error;
  for (MotionModelChoice choice :
       {MotionModelChoice::kConstantVelocity, MotionModelChoice::kConstantAcceleration}) {
    SCOPED_TRACE(MotionModelChoiceName(choice));
    EstimatorOptions options;
    options.prior.motion_model = choice;
    options.prior.motion_psd = choice == MotionModelChoice::kConstantVelocity ? 0.05 : 2.0;
    options.prior.estimate_theta_std = false;
    // Both solves to convergence.
    options.solver.max_iterations = 50;
    options.solver.function_tolerance = 1e-14;
    options.solver.step_tolerance = 1e-14;
    StateTrajectory expected;
    LogEstimationReport report;
    ASSERT_TRUE(EstimateLog(paper, sim.log, EstimationMode::kBatch, options, &expected, &report,
                            &error))
        << error;
    ChainStateTrajectory estimate;
    ASSERT_TRUE(internal::EstimateChainBatch(chain, sim.log, options, nullptr, &estimate, &report,
                                             &error))
        << error;
    ASSERT_EQ(estimate.t.size(), expected.rows.size());
    const StateLayout& layout = estimate.layout;
    double worst = 0.0, worst_std = 0.0;
    for (std::size_t k = 0; k < expected.rows.size(); ++k) {
      const StateRow& row = expected.rows[k];
      EXPECT_EQ(estimate.flags[k], row.flags) << k;
      for (int c = 0; c < StateColumn::kP3x; ++c) {
        worst = std::max(worst, std::abs(estimate.value[k][c] - row.value[c]) / row.std[c]);
        worst_std = std::max(worst_std, std::abs(estimate.std[k][c] / row.std[c] - 1.0));
      }
      worst = std::max(worst, std::abs(estimate.value[k][layout.joint_x_column(0)] -
                                       row.value[StateColumn::kP3x]) /
                                  row.std[StateColumn::kP3x]);
      worst_std = std::max(worst_std, std::abs(estimate.std[k][layout.joint_x_column(0)] /
                                                   row.std[StateColumn::kP3x] -
                                               1.0));
    }
    // Measured: 3.5e-5 sigma and 4e-7 of the std.
    EXPECT_LT(worst, 1e-4);
    EXPECT_LT(worst_std, 1e-5);
  }
}

// Mean of (error / std)^2, the share inside 2 std and the RMSE of a column
// group over rows.
struct Consistency {
  double squared = 0.0, nees = 0.0;
  long inside = 0, count = 0;
  void Add(double error, double std) {
    squared += error * error;
    nees += (error / std) * (error / std);
    inside += std::abs(error) <= 2.0 * std ? 1 : 0;
    ++count;
  }
  double Nees() const { return nees / static_cast<double>(count); }
  double Inside() const { return static_cast<double>(inside) / static_cast<double>(count); }
  double Rmse() const { return std::sqrt(squared / static_cast<double>(count)); }
};

ChainStateTrajectory Batch(const Model& model, const TactileLog& log) {
  ChainStateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  EXPECT_TRUE(EstimateChainLog(model, log, EstimationMode::kBatch, EstimatorOptions(), &estimate,
                               &report, &error))
      << error;
  return estimate;
}

// The bundled three-arm object (three skins over two degrees of freedom),
// Gaussian noise: l and the joints within their std over ten logs, and
// the third skin pays: the same logs without it (the thigh-and-torso-like
// pair of links 1 and 2, link 3 hanging, through the paper's batch) have a
// larger error of l1 and of the joints. Measured: l1 RMSE 1.08 mm with
// three skins, 1.64 mm with two; joints 0.76 / 1.14 mm; NEES l 0.78 (98.8 %
// inside 2 std), joints 0.77.
TEST(ChainBatchEstimator, ThreeArmsAreConsistentAndTheThirdSkinPays) {
  const Scenario scenario =
      ChainScenarioWithNoise("three_arms.yaml", "  noise:\n    theta_std: 0.01745\n");
  // Links 1 and 2 on arms 1 and 2 only: contact 2 now measures to its
  // proximal joint (chain_geometry.h's rule), so its side flips.
  Model two_skins = scenario.model;
  two_skins.chain.contacts.pop_back();
  two_skins.chain.contacts[1].side = -1;
  std::string error;
  ASSERT_TRUE(two_skins.IsValid(&error)) << error;
  Consistency l, joints, l1_three, l1_two, joints_three, joints_two;
  for (unsigned long long seed = 1; seed <= 10; ++seed) {
    const ChainSimulationResult sim = SimulatedChain(scenario, seed);
    const TactileLog log = ChainLogOf(sim);
    TactileLog two_log = log;
    two_log.contacts = 2;
    for (TactileSample& sample : two_log.samples) sample.theta3 = std::nan("");
    const ChainStateTrajectory three = Batch(scenario.model, log);
    const ChainStateTrajectory two = Batch(two_skins, two_log);
    ASSERT_EQ(three.t.size(), sim.t.size());
    ASSERT_EQ(two.t.size(), sim.t.size());
    const StateLayout& layout = three.layout;
    for (std::size_t k = 0; k < sim.t.size(); ++k) {
      for (int c = 0; c < 3; ++c) {
        const int column = layout.l_column(c);
        l.Add(three.value[k][column] - sim.truth[k][column], three.std[k][column]);
      }
      // l1 measures to joint 1 in both layouts; the joints are the same.
      const int l1 = layout.l_column(0);
      l1_three.Add(three.value[k][l1] - sim.truth[k][l1], three.std[k][l1]);
      l1_two.Add(two.value[k][two.layout.l_column(0)] - sim.truth[k][l1],
                 two.std[k][two.layout.l_column(0)]);
      for (int j = 0; j < 2; ++j) {
        for (int axis = 0; axis < 2; ++axis) {
          const int column = layout.joint_x_column(j) + axis;
          const int two_column = two.layout.joint_x_column(j) + axis;
          joints.Add(three.value[k][column] - sim.truth[k][column], three.std[k][column]);
          joints_three.Add(three.value[k][column] - sim.truth[k][column], three.std[k][column]);
          joints_two.Add(two.value[k][two_column] - sim.truth[k][column], two.std[k][two_column]);
        }
      }
    }
  }
  EXPECT_GT(l.Nees(), 0.6);
  EXPECT_LT(l.Nees(), 1.4);
  EXPECT_GT(l.Inside(), 0.92);
  EXPECT_GT(joints.Nees(), 0.6);
  EXPECT_LT(joints.Nees(), 1.4);
  EXPECT_LT(l1_three.Rmse(), 0.8 * l1_two.Rmse());
  EXPECT_LT(joints_three.Rmse(), 0.8 * joints_two.Rmse());
}

// Two contacts on one link (C_0..C_2 of chain_geometry.h): the bundled
// draped object, its torso across arms 1 and 2, the thigh on arm 3, the
// shank hanging; it slides along the two arms (one degree of freedom,
// driven by theta3). Both torso skins read its one direction, so their
// estimates agree (C_0) and the torso's angle is the arms' common tangent
// (C_1); the lengths within their std, with dropped readings flagged.
// Measured over five logs: l NEES 0.71, 95.8 % inside 2 std, RMSE 0.58 mm
// (direct: 4.6 mm).
TEST(ChainBatchEstimator, TwoContactsOnOneLinkReadItsOneDirection) {
  const Scenario scenario = ChainScenarioWithNoise(
      "draped.yaml", "  noise:\n    theta_std: 0.01745\n    dropout_fraction: 0.1\n");
  std::string error;
  Consistency l, direct_l;
  for (unsigned long long seed = 1; seed <= 5; ++seed) {
    const ChainSimulationResult sim = SimulatedChain(scenario, seed);
    const TactileLog log = ChainLogOf(sim);
    const ChainStateTrajectory batch = Batch(scenario.model, log);
    ChainStateTrajectory direct;
    ASSERT_TRUE(EstimateChainDirect(scenario.model, log, &direct, &error)) << error;
    const StateLayout& layout = batch.layout;
    for (std::size_t k = 0; k < sim.t.size(); ++k) {
      ASSERT_NEAR(batch.value[k][layout.theta_column(0)], batch.value[k][layout.theta_column(1)],
                  1e-6);
      ASSERT_NEAR(batch.value[k][layout.theta_column(0)], sim.truth[k][layout.theta_column(0)],
                  1e-4);
      for (int c = 0; c < 3; ++c) {
        const int column = layout.l_column(c);
        l.Add(batch.value[k][column] - sim.truth[k][column], batch.std[k][column]);
        direct_l.Add(direct.value[k][column] - sim.truth[k][column], direct.std[k][column]);
      }
      // A dropped reading is flagged, its angle still estimated.
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ((batch.flags[k] & StateLayout::MissingFlag(c)) != 0, std::isnan(sim.theta[k][c]));
      }
    }
  }
  EXPECT_LT(l.Nees(), 1.4);
  EXPECT_GT(l.Inside(), 0.92);
  EXPECT_LT(l.Rmse(), 0.2 * direct_l.Rmse());
}

// Outliers: a reading far off is flagged and does not pull the estimate.
TEST(ChainBatchEstimator, FlagsOutliersAndRefusesWhatItDoesNotTake) {
  const Scenario scenario = ChainScenarioWithNoise(
      "three_arms.yaml",
      "  noise:\n    theta_std: 0.01745\n    outlier_fraction: 0.03\n    outlier_amplitude: 0.3\n");
  const ChainSimulationResult sim = SimulatedChain(scenario, 3);
  const TactileLog log = ChainLogOf(sim);
  const ChainStateTrajectory batch = Batch(scenario.model, log);
  const StateLayout& layout = batch.layout;
  int far = 0, flagged_far = 0, flagged_near = 0;
  for (std::size_t k = 0; k < sim.t.size(); ++k) {
    for (int c = 0; c < 3; ++c) {
      const double off = std::abs(sim.theta[k][c] - sim.truth[k][layout.theta_column(c)]);
      const bool flagged = (batch.flags[k] & StateLayout::OutlierFlag(c)) != 0;
      if (off > 0.15) {
        ++far;
        flagged_far += flagged ? 1 : 0;
      } else if (off < 0.02) {
        flagged_near += flagged ? 1 : 0;
      }
      EXPECT_LT(std::abs(batch.value[k][layout.theta_column(c)] -
                         sim.truth[k][layout.theta_column(c)]),
                0.02);
    }
  }
  EXPECT_GT(far, 10);
  EXPECT_EQ(flagged_far, far);
  EXPECT_EQ(flagged_near, 0);

  std::string error;
  ChainStateTrajectory refused;
  LogEstimationReport report;
  Model tolerances = scenario.model;
  tolerances.chain.contacts[2].radius_std = 0.002;
  EXPECT_FALSE(EstimateChainLog(tolerances, log, EstimationMode::kBatch, EstimatorOptions(),
                                &refused, &report, &error));
  EXPECT_NE(error.find("calibration tolerances (radius_std, offset_std, theta_bias_std) are not "
                       "taken for this layout yet"),
            std::string::npos)
      << error;
  TactileLog moving = log;
  moving.has_arm_offset_columns = true;
  for (TactileSample& sample : moving.samples) sample.arm_offset = Eigen::Vector2d(-0.5, -0.31);
  EXPECT_FALSE(EstimateChainLog(scenario.model, moving, EstimationMode::kBatch,
                                EstimatorOptions(), &refused, &report, &error));
  EXPECT_NE(error.find("takes the arms' centres from the model only"), std::string::npos) << error;
  TactileLog backwards = log;
  backwards.samples[7].t = backwards.samples[6].t;
  EXPECT_FALSE(EstimateChainLog(scenario.model, backwards, EstimationMode::kBatch,
                                EstimatorOptions(), &refused, &report, &error));
  EXPECT_NE(error.find("row 8: t = "), std::string::npos) << error;
  TactileLog long_log = log;
  long_log.samples.resize(internal::kMaxChainBatchRows + 1, log.samples.back());
  for (std::size_t k = 0; k < long_log.samples.size(); ++k) {
    long_log.samples[k].t = 0.01 * static_cast<double>(k);
  }
  EXPECT_FALSE(EstimateChainLog(scenario.model, long_log, EstimationMode::kBatch,
                                EstimatorOptions(), &refused, &report, &error));
  EXPECT_NE(error.find("takes at most 100000 rows"), std::string::npos) << error;
  EXPECT_TRUE(refused.t.empty());
}

// Each skin's estimated reading std is checked against its own stated one,
// and the warning names the skin (theta3 here, beyond the first pair).
TEST(ChainBatchEstimator, WarnsOfAReadingStdFarFromTheStatedOneNamingTheSkin) {
  const Scenario scenario =
      ChainScenarioWithNoise("three_arms.yaml", "  noise:\n    theta_std: 0.01745\n");
  const TactileLog log = ChainLogOf(SimulatedChain(scenario, 2));
  Model understated = scenario.model;
  understated.chain.contacts[2].theta_std = 0.004;  // a quarter of the noise
  std::string error;
  ASSERT_TRUE(understated.IsValid(&error)) << error;
  const std::vector<const Model*> models = {&scenario.model, &understated};
  for (const Model* model : models) {
    ChainStateTrajectory estimate;
    LogEstimationReport report;
    ASSERT_TRUE(EstimateChainLog(*model, log, EstimationMode::kBatch, EstimatorOptions(),
                                 &estimate, &report, &error))
        << error;
    if (model == &scenario.model) {
      EXPECT_TRUE(report.theta_std_warnings.empty());
      continue;
    }
    ASSERT_EQ(report.theta_std_warnings.size(), 1u);
    EXPECT_EQ(report.theta_std_warnings[0].rfind("the readings of theta3 scatter with std 0.01", 0),
              0u)
        << report.theta_std_warnings[0];
  }
}

}  // namespace
}  // namespace cradle
