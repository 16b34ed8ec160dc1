#include "cradle/log_estimator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cradle/evaluation.h"
#include "cradle/simulator.h"
#include "cradle/window_estimator.h"
#include "gtest/gtest.h"
#include "motion_prior_tuner.h"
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

// The prior of a MotionPriorTuner fed every reading of `log` (the first
// `rows` rows), with the settings the offline modes document for the
// default options: both models, the std estimated, floored at the taxels'
// quantization std.
MotionPrior TunedOn(const Model& model, const TactileLog& log, std::size_t rows) {
  MotionPriorTuner tuner(model.theta_std, MotionModelChoice::kAuto, true,
                         model.taxel_pitch / std::sqrt(12.0));
  tuner.set_rate_variance_averaging(true);  // as offline
  for (std::size_t k = 0; k < rows; ++k) {
    const TactileSample& s = log.samples[k];
    if (!std::isnan(s.theta1)) tuner.Add(0, s.t, s.theta1);
    if (!std::isnan(s.theta2)) tuner.Add(1, s.t, s.theta2);
  }
  return tuner.Best(MotionPrior(), kOfflinePsdMinReadings);
}

TEST(LogEstimator, OfflineModesChooseThePriorFromTheWholeLog) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  const std::size_t rows = sim.log.samples.size();
  const MotionPrior whole = TunedOn(scenario.model, sim.log, rows);
  // What a mode that read part of the log would report differs from it.
  EXPECT_NE(TunedOn(scenario.model, sim.log, rows / 2), whole);
  EXPECT_NE(TunedOn(scenario.model, sim.log, rows - 50), whole);
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  for (const EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kFixedLag}) {
    ASSERT_TRUE(EstimateLog(scenario.model, sim.log, mode, EstimatorOptions(), &estimate, &report,
                            &error))
        << error;
    EXPECT_EQ(report.motion_prior, whole) << EstimationModeName(mode);
  }
  const MotionPrior chosen = ChooseMotionPrior(scenario.model, sim.log, EstimatorOptions());
  EXPECT_EQ(chosen, whole);
  // The sample log's noise is the model's: no warning.
  EXPECT_TRUE(report.theta_std_warnings.empty());
  // A fixed q keeps the model it names (constant velocity for auto); the
  // std is still estimated.
  EstimatorOptions fixed;
  fixed.prior.motion_psd = 0.5;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kBatch, fixed, &estimate,
                          &report, &error))
      << error;
  EXPECT_EQ(report.motion_prior.psd, Eigen::Vector2d(0.5, 0.5));
  EXPECT_EQ(report.motion_prior.model[0], MotionModel::kConstantVelocity);
  EXPECT_EQ(report.motion_prior.reading_std, chosen.reading_std);
  fixed.prior.motion_model = MotionModelChoice::kConstantAcceleration;
  fixed.prior.estimate_theta_std = false;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kFixedLag, fixed, &estimate,
                          &report, &error))
      << error;
  EXPECT_EQ(report.motion_prior.model[1], MotionModel::kConstantAcceleration);
  EXPECT_EQ(report.motion_prior.reading_std(1), scenario.model.theta_std);
}

// A log whose answer is known: theta1 at constant acceleration (a rate
// ramp, which only the constant-acceleration model follows with q -> 0),
// theta2 a random walk of the rate (white-noise acceleration, what the
// constant-velocity model assumes), both read with Gaussian noise of
// 0.003 rad while the model states twice that (outside the factor within
// which the stated std is kept). Both offline modes pick each angle's
// generating model and the readings' true std (to 10 %: 600 readings per
// angle pin a std to about 3 %).
TEST(LogEstimator, OfflineModesFindTheModelAndStdThatGeneratedTheLog) {
  Scenario s = testing::SubstituteScenario(3.0, 0.003);
  s.sensor1.rate_hz = s.sensor2.rate_hz = 200.0;
  s.theta1_rate.slope = 0.05;         // rad/s^2
  s.theta2_rate.random_psd = 0.004;   // rad^2/s^3
  s.model.theta_std = 0.006;
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(s, 4, &sim, &error)) << error;
  for (const EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kFixedLag}) {
    SCOPED_TRACE(EstimationModeName(mode));
    StateTrajectory estimate;
    LogEstimationReport report;
    ASSERT_TRUE(EstimateLog(s.model, sim.log, mode, EstimatorOptions(), &estimate, &report, &error))
        << error;
    EXPECT_EQ(report.motion_prior.model[0], MotionModel::kConstantAcceleration);
    EXPECT_EQ(report.motion_prior.model[1], MotionModel::kConstantVelocity);
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(report.motion_prior.reading_std(j), 0.003, 0.1 * 0.003) << "theta" << j + 1;
    }
    std::printf("%s: theta1 %s q %.3g, std %.4g; theta2 %s q %.3g, std %.4g\n",
                EstimationModeName(mode), MotionModelName(report.motion_prior.model[0]),
                report.motion_prior.psd(0), report.motion_prior.reading_std(0),
                MotionModelName(report.motion_prior.model[1]), report.motion_prior.psd(1),
                report.motion_prior.reading_std(1));
  }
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
  bad.window.size = 1;
  EXPECT_FALSE(EstimateLog(scenario.model, sim.log, EstimationMode::kOnline, bad, &estimate,
                           &report, &error));
  EXPECT_NE(error.find("window_size"), std::string::npos) << error;
  EXPECT_FALSE(EstimateLog(scenario.model, TactileLog(), EstimationMode::kBatch,
                           EstimatorOptions(), &estimate, &report, &error));
  EXPECT_NE(error.find("no rows"), std::string::npos) << error;
}

// WindowForPrior against the rule written out: kMemoryTimeConstants time
// constants lambda^(-1/(m+1)) of the slower angle, within [50, 2000].
TEST(LogEstimator, WindowForPriorCoversTheSlowerAnglesMemory) {
  MotionPrior prior;
  prior.model = {MotionModel::kConstantVelocity, MotionModel::kConstantAcceleration};
  prior.psd = Eigen::Vector2d(0.0656, 3.0);
  prior.reading_std = Eigen::Vector2d(0.01745, 0.01745);
  const double dt = 1e-3;
  const double lambda_cv = std::sqrt(0.0656 * dt * dt * dt) / 0.01745;
  const double lambda_ca = std::sqrt(3.0 * std::pow(dt, 5)) / 0.01745;
  const double expected = std::ceil(4.0 * std::max(std::pow(lambda_cv, -0.5),
                                                   std::pow(lambda_ca, -1.0 / 3.0)));
  EXPECT_EQ(WindowForPrior(prior, dt), static_cast<int>(expected));
  EXPECT_GT(expected, 150.0);  // at 1 kHz the memory is far longer than 50 samples
  // At 100 Hz the same motion needs fewer than 50: the floor.
  EXPECT_EQ(WindowForPrior(prior, 0.01), 50);
  // A prior that remembers for ever: the ceiling.
  prior.psd(0) = 0.0;
  EXPECT_EQ(WindowForPrior(prior, dt), 2000);
}

// With estimator.window_size 0 (the default), fixed-lag at 1 kHz takes the
// window from the prior it chose, and is then as good as batch on the rates:
// with the old fixed 50 samples l_dot was 1.8x batch's error on this log
// (measured on this log: 2.06x at 50 samples, 1.02x with the derived 191).
TEST(LogEstimator, FixedLagDerivesItsWindowFromThePrior) {
  Scenario scenario;
  testing::SimulateBundled("sample.yaml", &scenario);
  scenario.sensor1.rate_hz = scenario.sensor2.rate_hz = 1000.0;
  scenario.noise.outlier_fraction = scenario.noise.dropout_fraction = 0.0;
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 3, &sim, &error)) << error;
  const EstimatorOptions defaults;
  ASSERT_EQ(defaults.window.size, 0);
  StateTrajectory fixed_lag, batch;
  LogEstimationReport fixed_lag_report, batch_report;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kFixedLag, defaults, &fixed_lag,
                          &fixed_lag_report, &error)) << error;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kBatch, defaults, &batch,
                          &batch_report, &error)) << error;
  EXPECT_TRUE(fixed_lag_report.window_derived);
  const double dt = (sim.log.samples.back().t - sim.log.samples.front().t) /
                    static_cast<double>(sim.log.samples.size() - 1);
  EXPECT_EQ(fixed_lag_report.window_samples, WindowForPrior(fixed_lag_report.motion_prior, dt));
  EXPECT_GT(fixed_lag_report.window_samples, 100);
  EXPECT_NE(fixed_lag_report.BriefReport().find("window " +
                                                std::to_string(fixed_lag_report.window_samples) +
                                                " samples, derived from the prior"),
            std::string::npos);
  EvaluationReport fixed_lag_errors, batch_errors;
  ASSERT_TRUE(Evaluate(sim.truth, fixed_lag, &fixed_lag_errors, &error)) << error;
  ASSERT_TRUE(Evaluate(sim.truth, batch, &batch_errors, &error)) << error;
  const auto rmse = [](const EvaluationReport& r, const std::string& group) {
    for (const ErrorMetrics& m : r.groups) {
      if (m.name == group) return m.rmse;
    }
    return std::nan("");
  };
  EXPECT_LT(rmse(fixed_lag_errors, "l_dot"), 1.10 * rmse(batch_errors, "l_dot"));
  EXPECT_LT(rmse(fixed_lag_errors, "l"), 1.10 * rmse(batch_errors, "l"));
}

}  // namespace
}  // namespace cradle
