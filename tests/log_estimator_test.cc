#include "cradle/log_estimator.h"

#include "gtest/gtest.h"
#include "offline_prior.h"
#include "test_util.h"

namespace cradle {
namespace {

TEST(LogEstimator, ModeNamesRoundTrip) {
  for (EstimationMode mode : {EstimationMode::kDirect, EstimationMode::kOnline,
                              EstimationMode::kFixedLag, EstimationMode::kBatch}) {
    EstimationMode parsed = EstimationMode::kDirect;
    ASSERT_TRUE(ParseEstimationMode(EstimationModeName(mode), &parsed));
    EXPECT_EQ(parsed, mode);
  }
  EstimationMode parsed;
  EXPECT_FALSE(ParseEstimationMode("smoother", &parsed));
}

TEST(LogEstimator, OneRowPerLogRowInEveryMode) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample_async.yaml", &scenario);
  for (EstimationMode mode : {EstimationMode::kDirect, EstimationMode::kOnline,
                              EstimationMode::kFixedLag, EstimationMode::kBatch}) {
    StateTrajectory estimate;
    LogEstimationReport report;
    std::string error;
    ASSERT_TRUE(
        EstimateLog(scenario.model, sim.log, mode, EstimatorOptions(), &estimate, &report, &error))
        << error;
    ASSERT_EQ(estimate.rows.size(), sim.log.samples.size()) << EstimationModeName(mode);
    EXPECT_TRUE(estimate.has_std);
    EXPECT_TRUE(estimate.has_flags);
    for (std::size_t k = 0; k < estimate.rows.size(); ++k) {
      EXPECT_EQ(estimate.rows[k].t, sim.log.samples[k].t);
    }
    if (mode != EstimationMode::kDirect) {
      EXPECT_GT(report.motion_prior.psd.minCoeff(), 0.0);
      EXPECT_GT(report.motion_prior.reading_std.minCoeff(), 0.0);
      EXPECT_NE(report.BriefReport().find("solves"), std::string::npos);
    }
  }
}

TEST(LogEstimator, OfflineModesChooseThePriorFromTheWholeLog) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  const MotionPrior chosen = ChooseMotionPrior(scenario.model, sim.log, EstimatorOptions());
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kBatch, EstimatorOptions(),
                          &estimate, &report, &error))
      << error;
  EXPECT_EQ(report.motion_prior, chosen);
  // The sample log's noise is the model's: no warning.
  EXPECT_TRUE(report.theta_std_warnings.empty());
  // A fixed q keeps the model it names (constant velocity for auto); the
  // std is still estimated.
  EstimatorOptions fixed;
  fixed.motion_psd = 0.5;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kBatch, fixed, &estimate,
                          &report, &error))
      << error;
  EXPECT_EQ(report.motion_prior.psd, Eigen::Vector2d(0.5, 0.5));
  EXPECT_EQ(report.motion_prior.model[0], MotionModel::kConstantVelocity);
  EXPECT_EQ(report.motion_prior.reading_std, chosen.reading_std);
  fixed.motion_model = MotionModelChoice::kConstantAcceleration;
  fixed.estimate_theta_std = false;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kFixedLag, fixed, &estimate,
                          &report, &error))
      << error;
  EXPECT_EQ(report.motion_prior.model[1], MotionModel::kConstantAcceleration);
  EXPECT_EQ(report.motion_prior.reading_std(1), scenario.model.theta_std);
}

TEST(LogEstimator, WarnsWhenTheReadingsDisagreeWithTheStatedStd) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  Model told = scenario.model;
  told.theta_std = scenario.noise.theta_std / 3.0;
  for (const EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kOnline}) {
    StateTrajectory estimate;
    LogEstimationReport report;
    std::string error;
    ASSERT_TRUE(EstimateLog(told, sim.log, mode, EstimatorOptions(), &estimate, &report, &error))
        << error;
    ASSERT_EQ(report.theta_std_warnings.size(), 2u) << EstimationModeName(mode);
    EXPECT_NE(report.theta_std_warnings[0].find("theta1"), std::string::npos);
    EXPECT_NEAR(report.motion_prior.reading_std(0), scenario.noise.theta_std,
                0.2 * scenario.noise.theta_std);
  }
}

TEST(LogEstimator, RejectsInvalidSettingsAndEmptyLogs) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  EstimatorOptions bad;
  bad.window_size = 1;
  EXPECT_FALSE(EstimateLog(scenario.model, sim.log, EstimationMode::kOnline, bad, &estimate,
                           &report, &error));
  EXPECT_NE(error.find("window_size"), std::string::npos) << error;
  EXPECT_FALSE(EstimateLog(scenario.model, TactileLog(), EstimationMode::kBatch,
                           EstimatorOptions(), &estimate, &report, &error));
  EXPECT_NE(error.find("no rows"), std::string::npos) << error;
}

}  // namespace
}  // namespace cradle
