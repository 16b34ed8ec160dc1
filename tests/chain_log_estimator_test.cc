// EstimateChainLog and EstimateChainOnlineStream (cradle/log_estimator.h):
// an object of N links on M arms in every mode.
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "chain_scenario_util.h"
#include "cradle/chain_window_estimator.h"
#include "cradle/log_estimator.h"
#include "cradle/simulator.h"
#include "gtest/gtest.h"
#include "test_util.h"
#include "util/random.h"

namespace cradle {
namespace {

using testing::ChainLogOf;
using testing::ChainScenarioWithNoise;
using testing::SimulatedChain;

constexpr double kPi = 3.14159265358979323846;

// The person's contacted part (thigh on arm 1, torso on arm 2) as the
// paper's object, written out here.
Model ThighAndTorso(const Model& person) {
  Model pair = person;
  pair.chain = ModelChain();
  pair.has_object = false;
  pair.object = ObjectModel();
  pair.arm_radius = 0.05;
  pair.arm_offset = Eigen::Vector2d(-0.55, 0.0);
  pair.link_lengths = Eigen::Vector2d(0.45, 0.60);
  return pair;
}

// The person's contacted part is the paper's object: in every window mode
// the twelve columns and the flags are the paper's estimate of it, bit for
// bit, and its joint 3 (the hip) is joint 2 of the chain.
TEST(ChainLogEstimator, TheContactedPartIsThePapersEstimate) {
  const Scenario scenario = ChainScenarioWithNoise("person.yaml", testing::kBundledChainNoise);
  const TactileLog log = ChainLogOf(SimulatedChain(scenario, 11));
  const Model pair = ThighAndTorso(scenario.model);
  for (EstimationMode mode :
       {EstimationMode::kOnline, EstimationMode::kFixedLag, EstimationMode::kBatch}) {
    ChainStateTrajectory chain;
    StateTrajectory paper;
    LogEstimationReport report;
    std::string error;
    ASSERT_TRUE(
        EstimateChainLog(scenario.model, log, mode, EstimatorOptions(), &chain, &report, &error))
        << error;
    ASSERT_TRUE(EstimateLog(pair, log, mode, EstimatorOptions(), &paper, &report, &error)) << error;
    const StateLayout& layout = chain.layout;
    ASSERT_EQ(chain.t.size(), paper.rows.size());
    for (std::size_t k = 0; k < paper.rows.size(); ++k) {
      for (int c = 0; c < StateColumn::kP3x; ++c) {
        ASSERT_EQ(chain.value[k][c], paper.rows[k].value[c]) << k << " " << c;
        ASSERT_EQ(chain.std[k][c], paper.rows[k].std[c]) << k << " " << c;
      }
      ASSERT_EQ(chain.flags[k], paper.rows[k].flags) << k;
      EXPECT_NEAR(chain.value[k][layout.joint_x_column(1)], paper.rows[k].value[StateColumn::kP3x],
                  1e-12);
      EXPECT_NEAR(chain.value[k][layout.joint_y_column(1)], paper.rows[k].value[StateColumn::kP3y],
                  1e-12);
      // p3's std is the paper's (eq. 7 through arm 1, as the chain's joints).
      EXPECT_NEAR(chain.std[k][layout.joint_x_column(1)], paper.rows[k].std[StateColumn::kP3x],
                  1e-9 + 1e-6 * paper.rows[k].std[StateColumn::kP3x]);
    }
  }
}

// Over 20 logs of Gaussian noise (1 deg, 100 Hz, 5 s) the person's lengths,
// slips, knee and neck and held head are as accurate as their std says, in
// batch and online: mean (error / std)^2 inside [0.5, 1.6] (the runs'
// 95 % band, widened for the columns' correlation), and a batch estimate
// far better than direct's.
TEST(ChainLogEstimator, ThePersonsErrorsMatchTheirStd) {
  const Scenario scenario =
      ChainScenarioWithNoise("person.yaml", "  noise:\n    theta_std: 0.01745\n");
  for (EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kOnline}) {
    double sum[4] = {0, 0, 0, 0};
    std::size_t count[4] = {0, 0, 0, 0};
    double batch_l_error = 0.0, direct_l_error = 0.0;
    for (unsigned long long seed = 1; seed <= 20; ++seed) {
      const ChainSimulationResult truth = SimulatedChain(scenario, seed);
      const TactileLog log = ChainLogOf(truth);
      ChainStateTrajectory estimate, direct;
      LogEstimationReport report;
      std::string error;
      ASSERT_TRUE(EstimateChainLog(scenario.model, log, mode, EstimatorOptions(), &estimate,
                                   &report, &error))
          << error;
      ASSERT_TRUE(EstimateChainLog(scenario.model, log, EstimationMode::kDirect, EstimatorOptions(),
                                   &direct, &report, &error))
          << error;
      const StateLayout& layout = estimate.layout;
      for (std::size_t k = 0; k < truth.t.size(); ++k) {
        const auto add = [&](int group, int col, bool angle) {
          double e = estimate.value[k][col] - truth.truth[k][col];
          if (angle) e = std::remainder(e, 2.0 * kPi);
          if (estimate.std[k][col] <= 0.0) return;
          sum[group] += (e / estimate.std[k][col]) * (e / estimate.std[k][col]);
          ++count[group];
        };
        for (int c = 0; c < 2; ++c) {
          add(0, layout.l_column(c), false);
          add(1, layout.d_column(c), false);
          batch_l_error +=
              std::abs(estimate.value[k][layout.l_column(c)] - truth.truth[k][layout.l_column(c)]);
          direct_l_error +=
              std::abs(direct.value[k][layout.l_column(c)] - truth.truth[k][layout.l_column(c)]);
        }
        for (int j : {0, 2}) {  // the knee and the neck
          add(2, layout.joint_x_column(j), false);
          add(2, layout.joint_y_column(j), false);
        }
        add(3, layout.hanging_angle_column(1), true);  // the head
      }
    }
    const char* names[] = {"l", "d", "knee and neck", "head"};
    for (int g = 0; g < 4; ++g) {
      ASSERT_GT(count[g], 0u) << names[g];
      const double nees = sum[g] / static_cast<double>(count[g]);
      EXPECT_GT(nees, 0.5) << EstimationModeName(mode) << " " << names[g];
      EXPECT_LT(nees, 1.6) << EstimationModeName(mode) << " " << names[g];
    }
    EXPECT_LT(batch_l_error, 0.5 * direct_l_error) << EstimationModeName(mode);
  }
}

// The person with arm 2's skin three times as noisy as arm 1's, stated as
// its contact's theta_std: the simulation draws each skin's noise at its
// std, direct reports it, and batch and online weight each skin's readings
// by it: each angle's errors match its std (mean (error / std)^2 pooled over
// 10 logs, inside [0.6, 1.6], with the std not estimated, so that only the
// stated one can give it), and with it estimated the stated stds are kept
// without a warning (3 times sensor.theta_std would be warned of).
TEST(ChainLogEstimator, EachSkinIsWeightedByItsOwnStd) {
  constexpr double kArm1Std = 0.01745, kArm2Std = 0.0524;
  const std::string text = testing::ReplacedOnce(
      testing::ReadText(testing::DataPath("person.yaml")),
      {{testing::kBundledChainNoise, "  noise:\n    dropout_fraction: 0.05\n"},
       {"offset: [-0.55, 0.0]}", "offset: [-0.55, 0.0], theta_std: 0.0524}"}});
  Scenario scenario;
  std::string error;
  ASSERT_TRUE(ParseScenarioText(text, "person.yaml", &scenario, &error)) << error;
  double scatter[2] = {0, 0};
  std::size_t readings[2] = {0, 0};
  for (EstimationMode mode :
       {EstimationMode::kDirect, EstimationMode::kBatch, EstimationMode::kOnline}) {
    double sum[2] = {0, 0};
    std::size_t count[2] = {0, 0};
    for (unsigned long long seed = 1; seed <= 10; ++seed) {
      const ChainSimulationResult truth = SimulatedChain(scenario, seed);
      const TactileLog log = ChainLogOf(truth);
      EstimatorOptions options;
      options.prior.estimate_theta_std = false;
      ChainStateTrajectory estimate, estimated_std;
      LogEstimationReport report;
      ASSERT_TRUE(EstimateChainLog(scenario.model, log, mode, options, &estimate, &report, &error))
          << error;
      const StateLayout& layout = estimate.layout;
      for (std::size_t k = 0; k < truth.t.size(); ++k) {
        for (int c = 0; c < 2; ++c) {
          const int col = layout.theta_column(c);
          if (mode == EstimationMode::kDirect && !std::isnan(truth.theta[k][c])) {
            const double e = truth.theta[k][c] - truth.truth[k][col];
            scatter[c] += e * e;
            ++readings[c];
            EXPECT_EQ(estimate.std[k][col], c == 0 ? kArm1Std : kArm2Std) << k;
          }
          const double e = std::remainder(estimate.value[k][col] - truth.truth[k][col], 2.0 * kPi);
          sum[c] += (e / estimate.std[k][col]) * (e / estimate.std[k][col]);
          ++count[c];
        }
      }
      if (mode == EstimationMode::kDirect) continue;
      ASSERT_TRUE(EstimateChainLog(scenario.model, log, mode, EstimatorOptions(), &estimated_std,
                                   &report, &error))
          << error;
      EXPECT_NEAR(report.motion_prior.reading_std(0), kArm1Std, 1e-15) << seed;
      EXPECT_NEAR(report.motion_prior.reading_std(1), kArm2Std, 1e-15) << seed;
      EXPECT_TRUE(report.theta_std_warnings.empty()) << report.theta_std_warnings.front();
    }
    if (mode == EstimationMode::kDirect) continue;
    for (int c = 0; c < 2; ++c) {
      const double nees = sum[c] / static_cast<double>(count[c]);
      EXPECT_GT(nees, 0.6) << EstimationModeName(mode) << " theta" << c + 1;
      EXPECT_LT(nees, 1.6) << EstimationModeName(mode) << " theta" << c + 1;
    }
  }
  // The simulated readings' scatter is each skin's std (2 % on ~4750 readings each).
  EXPECT_NEAR(std::sqrt(scatter[0] / static_cast<double>(readings[0])), kArm1Std, 0.05 * kArm1Std);
  EXPECT_NEAR(std::sqrt(scatter[1] / static_cast<double>(readings[1])), kArm2Std, 0.05 * kArm2Std);
}

// Over `runs` logs whose true radii, arm 2's offset and skin zeros are drawn
// from `stated`'s tolerances (independently per arm), mean (error / std)^2
// of the person's lengths [0] and joints (knee, hip, neck) [1], with the
// tolerances ([0]) and without them ([1]).
std::array<std::array<double, 2>, 2> NeesUnderDrawnGeometry(const Scenario& scenario,
                                                            const Model& stated,
                                                            EstimationMode mode, int runs) {
  double nees[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
  std::size_t count[2] = {0, 0};
  internal::Random random(23);
  std::string error;
  for (int run = 1; run <= runs; ++run) {
    Scenario truth = scenario;
    for (int k = 0; k < 2; ++k) {
      const ModelContact& tolerance = stated.chain.contacts[k];
      ModelContact& contact = truth.model.chain.contacts[k];
      contact.radius += tolerance.radius_std * random.Gaussian();
      contact.offset(0) += tolerance.offset_std(0) * random.Gaussian();
      contact.offset(1) += tolerance.offset_std(1) * random.Gaussian();
      truth.chain.theta_bias[k] = tolerance.theta_bias_std * random.Gaussian();
    }
    const ChainSimulationResult sim = SimulatedChain(truth, static_cast<unsigned long long>(run));
    const TactileLog log = ChainLogOf(sim);
    const Model* models[2] = {&stated, &scenario.model};
    for (int m = 0; m < 2; ++m) {
      ChainStateTrajectory estimate;
      LogEstimationReport report;
      EXPECT_TRUE(EstimateChainLog(*models[m], log, mode, EstimatorOptions(), &estimate, &report,
                                   &error))
          << error;
      const StateLayout& layout = estimate.layout;
      std::vector<int> groups[2] = {{layout.l_column(0), layout.l_column(1)}, {}};
      for (int j = 0; j < 3; ++j) {
        groups[1].push_back(layout.joint_x_column(j));
        groups[1].push_back(layout.joint_y_column(j));
      }
      for (std::size_t k = 0; k < sim.t.size() && k < estimate.t.size(); ++k) {
        for (int g = 0; g < 2; ++g) {
          for (int c : groups[g]) {
            const double e = (estimate.value[k][c] - sim.truth[k][c]) / estimate.std[k][c];
            nees[m][g] += e * e;
            if (m == 0) ++count[g];
          }
        }
      }
    }
  }
  std::array<std::array<double, 2>, 2> out;
  for (int m = 0; m < 2; ++m) {
    for (int g = 0; g < 2; ++g) out[m][g] = nees[m][g] / static_cast<double>(count[g]);
  }
  return out;
}

// Each arm's calibration tolerances (contacts[k].radius_std, offset_std,
// theta_bias_std, of different stds per arm): the person's lengths and
// joints are as accurate as their std says in batch and online (mean
// (error / std)^2 over 40 logs of drawn geometry inside [0.5, 1.6]);
// without the tolerances the std is far too small (above 4). Arm 1's radius
// alone, which moves every joint along its normal besides l: the joints
// still inside [0.5, 1.6]. Direct mode refuses the tolerances.
TEST(ChainLogEstimator, EachArmsCalibrationTolerancesAreInTheStd) {
  const Scenario scenario = ChainScenarioWithNoise("person.yaml", "  noise:\n    theta_std: 0.005\n");
  Model stated = scenario.model;
  stated.chain.contacts[0].radius_std = 0.002;
  stated.chain.contacts[1].radius_std = 0.004;
  stated.chain.contacts[1].offset_std = Eigen::Vector2d(0.005, 0.003);
  stated.chain.contacts[0].theta_bias_std = 0.004;
  stated.chain.contacts[1].theta_bias_std = 0.008;
  std::string error;
  ASSERT_TRUE(stated.IsValid(&error)) << error;
  const char* names[2] = {"l", "joints"};
  for (EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kOnline}) {
    const auto nees = NeesUnderDrawnGeometry(scenario, stated, mode, 40);
    for (int g = 0; g < 2; ++g) {
      EXPECT_GT(nees[0][g], 0.5) << EstimationModeName(mode) << " " << names[g];
      EXPECT_LT(nees[0][g], 1.6) << EstimationModeName(mode) << " " << names[g];
      EXPECT_GT(nees[1][g], 4.0) << EstimationModeName(mode) << " " << names[g];
    }
  }
  Model arm1 = scenario.model;
  arm1.chain.contacts[0].radius_std = 0.01;
  const auto nees = NeesUnderDrawnGeometry(scenario, arm1, EstimationMode::kBatch, 30);
  EXPECT_GT(nees[0][1], 0.5) << "joints, arm 1's radius alone";
  EXPECT_LT(nees[0][1], 1.6) << "joints, arm 1's radius alone";
  EXPECT_GT(nees[1][1], 4.0) << "joints, arm 1's radius alone";
  const TactileLog log = ChainLogOf(SimulatedChain(scenario, 1));
  ChainStateTrajectory direct;
  LogEstimationReport report;
  EXPECT_FALSE(EstimateChainLog(stated, log, EstimationMode::kDirect, EstimatorOptions(), &direct,
                                &report, &error));
  EXPECT_NE(error.find("taken by the window modes"), std::string::npos) << error;
  // A layout the window modes do not take says that no mode takes them.
  Scenario three = ChainScenarioWithNoise("three_arms.yaml", testing::kBundledChainNoise);
  three.model.chain.contacts[1].radius_std = 0.001;
  EXPECT_FALSE(EstimateChainLog(three.model, ChainLogOf(SimulatedChain(three, 1)),
                                EstimationMode::kDirect, EstimatorOptions(), &direct, &report,
                                &error));
  EXPECT_NE(error.find("which this object's is not: no mode estimates it with them yet"),
            std::string::npos)
      << error;
}

// Online row by row gives EstimateChainLog's online rows; layouts the window
// estimators do not take yet are refused naming the model's line.
TEST(ChainLogEstimator, OnlineStreamAndRefusals) {
  const Scenario scenario = ChainScenarioWithNoise("person.yaml", testing::kBundledChainNoise);
  const TactileLog log = ChainLogOf(SimulatedChain(scenario, 11));
  ChainStateTrajectory whole;
  LogEstimationReport report;
  std::string error;
  ASSERT_TRUE(EstimateChainLog(scenario.model, log, EstimationMode::kOnline, EstimatorOptions(),
                               &whole, &report, &error))
      << error;
  std::size_t next_row = 0, rows = 0;
  const SampleSource next = [&](TactileSample* sample, bool* end, std::string*) {
    *end = next_row == log.samples.size();
    if (!*end) *sample = log.samples[next_row++];
    return true;
  };
  StateLayout layout;
  const ChainRowSink sink = [&](const ChainStateRow& row, std::string*) {
    EXPECT_EQ(row.value, whole.value[rows]) << rows;
    EXPECT_EQ(row.std, whole.std[rows]) << rows;
    EXPECT_EQ(row.flags, whole.flags[rows]) << rows;
    ++rows;
    return true;
  };
  ASSERT_TRUE(EstimateChainOnlineStream(scenario.model, EstimatorOptions(), next, sink, &layout,
                                        &report, &error))
      << error;
  EXPECT_EQ(rows, log.samples.size());
  EXPECT_EQ(layout.Header(true, true), whole.layout.Header(true, true));

  // Every mode takes the other layouts (the M-contact smoothers), each
  // refusing a log of two arms for an object on three.
  Model three_arms;
  ASSERT_TRUE(LoadModel(testing::DataPath("three_arms.yaml"), &three_arms, &error)) << error;
  ChainStateTrajectory refused;
  for (EstimationMode mode :
       {EstimationMode::kOnline, EstimationMode::kFixedLag, EstimationMode::kBatch}) {
    SCOPED_TRACE(EstimationModeName(mode));
    EXPECT_FALSE(
        EstimateChainLog(three_arms, log, mode, EstimatorOptions(), &refused, &report, &error));
    EXPECT_EQ(error, "the log has the readings of 2 arms; the model's object rests on 3");
    EXPECT_TRUE(refused.t.empty());
  }
}

// The online API: one Update and one CalculateEstimate per log row give
// EstimateChainOnlineStream's rows bit for bit; a row the contacted part's
// estimator refuses (time that does not increase) changes nothing.
TEST(ChainWindowEstimator, RowByRowItIsTheOnlineStream) {
  const Scenario scenario = ChainScenarioWithNoise("person.yaml", testing::kBundledChainNoise);
  const TactileLog log = ChainLogOf(SimulatedChain(scenario, 11));
  ChainStateTrajectory online;
  LogEstimationReport report;
  std::string error;
  ASSERT_TRUE(EstimateChainLog(scenario.model, log, EstimationMode::kOnline, EstimatorOptions(),
                               &online, &report, &error))
      << error;
  std::unique_ptr<ChainWindowEstimator> estimator;
  ASSERT_TRUE(ChainWindowEstimator::Create(scenario.model, EstimatorOptions(), &estimator, &error))
      << error;
  ChainStateRow row;
  EXPECT_FALSE(estimator->CalculateEstimate(&row, &error));
  EXPECT_NE(error.find("no sample has been accepted"), std::string::npos) << error;
  EXPECT_EQ(estimator->layout().Header(true, true), online.layout.Header(true, true));
  for (std::size_t k = 0; k < log.samples.size(); ++k) {
    ASSERT_TRUE(estimator->Update(log.samples[k], &error)) << k << ": " << error;
    ASSERT_TRUE(estimator->CalculateEstimate(&row, &error)) << k << ": " << error;
    ASSERT_EQ(row.t, online.t[k]);
    ASSERT_EQ(row.value, online.value[k]) << k;
    ASSERT_EQ(row.std, online.std[k]) << k;
    ASSERT_EQ(row.flags, online.flags[k]) << k;
    if (k == 100) {
      // A repeated time is refused and the next row is as before.
      TactileSample again = log.samples[k];
      EXPECT_FALSE(estimator->Update(again, &error));
    }
  }
  EXPECT_EQ(estimator->contacted_part().summary().readings[0] > 0, true);
  EXPECT_TRUE(estimator->has_contacted_part());
  // A layout whose contacted part is not the paper's object has the
  // M-contact window smoother (tests/chain_window_smoother_test.cc).
  Model three_arms;
  ASSERT_TRUE(LoadModel(testing::DataPath("three_arms.yaml"), &three_arms, &error)) << error;
  std::unique_ptr<ChainWindowEstimator> other;
  ASSERT_TRUE(ChainWindowEstimator::Create(three_arms, EstimatorOptions(), &other, &error))
      << error;
  EXPECT_FALSE(other->has_contacted_part());
}

}  // namespace
}  // namespace cradle
