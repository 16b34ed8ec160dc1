#include "cradle/log_estimator.h"

#include "gtest/gtest.h"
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
      EXPECT_GT(report.motion_psd.minCoeff(), 0.0);
      EXPECT_NE(report.BriefReport().find("solves"), std::string::npos);
    }
  }
}

TEST(LogEstimator, OfflineModesChooseThePsdFromTheWholeLog) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  const Eigen::Vector2d q = ChooseMotionPsd(scenario.model, sim.log, EstimatorOptions());
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kBatch, EstimatorOptions(),
                          &estimate, &report, &error))
      << error;
  EXPECT_EQ(report.motion_psd, q);
  EstimatorOptions fixed;
  fixed.motion_psd = 0.5;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kBatch, fixed, &estimate,
                          &report, &error))
      << error;
  EXPECT_EQ(report.motion_psd, Eigen::Vector2d(0.5, 0.5));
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
