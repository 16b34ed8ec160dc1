#include "cradle/log_estimator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "cradle/direct_estimator.h"
#include "cradle/evaluation.h"
#include "cradle/simulator.h"
#include "cradle/window_estimator.h"
#include "estimators/motion_prior_tuner.h"
#include "estimators/offline_prior.h"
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
  tuner.set_conditioning_span(kModelConditioningSpan);
  std::vector<double> times;
  std::array<std::vector<double>, 2> readings;
  for (std::size_t k = 0; k < rows; ++k) {
    const TactileSample& s = log.samples[k];
    if (!std::isnan(s.theta1)) tuner.Add(0, s.t, s.theta1);
    if (!std::isnan(s.theta2)) tuner.Add(1, s.t, s.theta2);
    times.push_back(s.t);
    readings[0].push_back(s.theta1);
    readings[1].push_back(s.theta2);
  }
  MotionPrior best = tuner.Best(MotionPrior(), kOfflinePsdMinReadings);
  // Each angle's model: the one of higher stacking weight, at its own q and std.
  for (int j = 0; j < 2; ++j) {
    MotionModelWeights weights;
    if (!WeighMotionModels(tuner, j, times, readings[j], &weights)) continue;
    const int m = weights.acceleration_weight > 0.5 ? 1 : 0;
    best.model[j] = m == 1 ? MotionModel::kConstantAcceleration : MotionModel::kConstantVelocity;
    best.psd(j) = weights.psd[m];
    best.reading_std(j) = weights.reading_std[m];
  }
  return best;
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

// The paper's object with skin 2 three times as noisy as skin 1, stated
// as sensor.arm_theta_std: the simulation draws each skin's noise at its
// std (the scenario leaves noise.theta_std out), direct reports it, every
// window mode weights each skin by it (each angle's mean (error / std)^2
// over 10 logs inside [0.6, 1.6] with the std not estimated), and with it
// estimated the stated stds are kept without a warning.
TEST(LogEstimator, EachOfThePapersSkinsIsWeightedByItsOwnStd) {
  constexpr double kSkin1Std = 0.01745, kSkin2Std = 0.0524;
  const std::string text = testing::ReplacedOnce(
      testing::ReadText(testing::DataPath("sample.yaml")),
      {{"  theta_std: 0.01745          # rad (1 deg)\n",
        "  theta_std: 0.01745\n  arm_theta_std: [0, 0.0524]\n"},
       {"    theta_std: 0.01745\n", ""}});
  Scenario scenario;
  std::string error;
  ASSERT_TRUE(ParseScenarioText(text, "sample.yaml", &scenario, &error)) << error;
  const double stated[2] = {kSkin1Std, kSkin2Std};
  for (const EstimationMode mode : {EstimationMode::kDirect, EstimationMode::kBatch,
                                    EstimationMode::kFixedLag, EstimationMode::kOnline}) {
    SCOPED_TRACE(EstimationModeName(mode));
    double sum[2] = {0, 0}, scatter[2] = {0, 0};
    std::size_t count[2] = {0, 0}, readings[2] = {0, 0};
    for (unsigned long long seed = 1; seed <= 10; ++seed) {
      SimulationResult sim;
      ASSERT_TRUE(Simulate(scenario, seed, &sim, &error)) << error;
      EstimatorOptions options;
      options.prior.estimate_theta_std = false;
      StateTrajectory estimate;
      LogEstimationReport report;
      ASSERT_TRUE(EstimateLog(scenario.model, sim.log, mode, options, &estimate, &report, &error))
          << error;
      for (std::size_t k = 0; k < estimate.rows.size(); ++k) {
        const TactileSample& sample = sim.log.samples[k];
        for (int j = 0; j < 2; ++j) {
          const int column = StateColumn::kTheta1 + j;
          const double truth = sim.truth.rows[k].value[column];
          const double reading = j == 0 ? sample.theta1 : sample.theta2;
          if (mode == EstimationMode::kDirect && !std::isnan(reading)) {
            // Outliers (2 % of the readings, up to 0.2 rad) left out.
            if (std::abs(reading - truth) < 5.0 * stated[j]) {
              scatter[j] += (reading - truth) * (reading - truth);
              ++readings[j];
            }
            EXPECT_EQ(estimate.rows[k].std[column], stated[j]) << k;
          }
          const double e = (estimate.rows[k].value[column] - truth) / estimate.rows[k].std[column];
          sum[j] += e * e;
          ++count[j];
        }
      }
      if (mode == EstimationMode::kDirect) continue;
      ASSERT_TRUE(EstimateLog(scenario.model, sim.log, mode, EstimatorOptions(), &estimate, &report,
                              &error))
          << error;
      for (int j = 0; j < 2; ++j) EXPECT_NEAR(report.motion_prior.reading_std(j), stated[j], 1e-15);
      EXPECT_TRUE(report.theta_std_warnings.empty()) << report.theta_std_warnings.front();
    }
    for (int j = 0; j < 2 && mode == EstimationMode::kDirect; ++j) {
      EXPECT_NEAR(std::sqrt(scatter[j] / static_cast<double>(readings[j])), stated[j],
                  0.05 * stated[j]) << "theta" << j + 1;
    }
    for (int j = 0; j < 2 && mode != EstimationMode::kDirect; ++j) {
      const double nees = sum[j] / static_cast<double>(count[j]);
      EXPECT_GT(nees, 0.6) << "theta" << j + 1;
      EXPECT_LT(nees, 1.6) << "theta" << j + 1;
    }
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

// A log in milliseconds or microseconds is refused by its sample rate, in
// every mode and streamed, before a row is estimated wrongly; the same log
// in seconds runs.
TEST(LogEstimator, TimesInMillisecondsOrMicrosecondsAreNamed) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  for (const auto& [scale, unit] : {std::pair<double, const char*>{1e3, "milliseconds"},
                                    {1e6, "microseconds"}}) {
    TactileLog scaled = sim.log;
    for (TactileSample& s : scaled.samples) s.t *= scale;
    for (EstimationMode mode : {EstimationMode::kDirect, EstimationMode::kOnline,
                                EstimationMode::kFixedLag, EstimationMode::kBatch}) {
      StateTrajectory estimate;
      LogEstimationReport report;
      std::string error;
      EXPECT_FALSE(EstimateLog(scenario.model, scaled, mode, scenario.estimator, &estimate,
                               &report, &error))
          << unit << " " << EstimationModeName(mode);
      EXPECT_NE(error.find(unit), std::string::npos) << error;
    }
    // Streamed, the run ends by the row that completes the steps looked at
    // (or earlier, where the wrong unit fails a solve first).
    std::size_t next = 0, written = 0;
    const SampleSource source = [&](TactileSample* sample, bool* end, std::string*) {
      *end = next == scaled.samples.size();
      if (!*end) *sample = scaled.samples[next++];
      return true;
    };
    const RowSink sink = [&](const StateRow&, std::string*) { return ++written > 0; };
    LogEstimationReport report;
    std::string error;
    EXPECT_FALSE(EstimateOnlineStream(scenario.model, scenario.estimator, source, sink, &report,
                                      &error));
    EXPECT_NE(error.find(unit), std::string::npos) << error;
    EXPECT_LE(written, 10u);
  }
  // Two rows in milliseconds are enough to tell; the bundled log in seconds runs.
  TactileLog two;
  two.samples.assign(sim.log.samples.begin(), sim.log.samples.begin() + 2);
  for (TactileSample& s : two.samples) s.t *= 1e3;
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  EXPECT_FALSE(EstimateLog(scenario.model, two, EstimationMode::kOnline, scenario.estimator,
                           &estimate, &report, &error));
  EXPECT_NE(error.find("milliseconds"), std::string::npos) << error;
  EXPECT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kOnline, scenario.estimator,
                          &estimate, &report, &error))
      << error;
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
  // Online's window with window_size 0 is its default, not derived.
  StateTrajectory online;
  LogEstimationReport online_report;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kOnline, defaults, &online,
                          &online_report, &error)) << error;
  EXPECT_FALSE(online_report.window_derived);
  EXPECT_TRUE(online_report.window_default);
  EXPECT_NE(online_report.BriefReport().find("window 50 samples, the online default"),
            std::string::npos)
      << online_report.BriefReport();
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

namespace cradle {
namespace {

// 4 s at 100 Hz of an angle started at rest and driven by white noise of
// PSD q in its acceleration (order 1: the constant-velocity prior's sample)
// or its jerk (order 2: the constant-acceleration prior's), read with noise
// sigma: the accuracy benchmark's prior-sample cells.
std::vector<double> PriorSample(int order, double q, double sigma, unsigned seed) {
  std::mt19937 engine(seed);
  std::normal_distribution<double> normal;
  const double dt = 0.01;
  double theta = 1.0, rate = 0.0, acceleration = 0.0;
  std::vector<double> readings;
  for (int k = 0; k < 400; ++k) {
    readings.push_back(theta + sigma * normal(engine));
    for (int s = 0; s < 10; ++s) {  // sub-steps of the continuous process
      const double h = dt / 10.0, kick = std::sqrt(q * h) * normal(engine);
      theta += h * rate + 0.5 * h * h * acceleration;
      rate += h * acceleration + (order == 1 ? kick : 0.0);
      acceleration += order == 2 ? kick : 0.0;
    }
  }
  return readings;
}

struct ModelCounts {
  int angles = 0;
  int by_likelihood = 0;  // constant acceleration chosen by the whole-log likelihood
  int by_stacking = 0;    // ... by the stacking weight
  double mean_probability = 0.0;  // of constant acceleration, by the fair likelihood
  double mean_whole_log_probability = 0.0;  // ... by the whole log's
  int by_probability = 0;  // fair probability above 1/2
};

// 40 angles (20 seeds, two sensors) of `order`'s prior samples.
ModelCounts CountAcceleration(int order, double q) {
  const double sigma = 3.14159265358979 / 180.0;
  ModelCounts counts;
  std::vector<double> times(400);
  for (int k = 0; k < 400; ++k) times[k] = 0.01 * k;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    MotionPriorTuner tuner(sigma);
    tuner.set_rate_variance_averaging(true);
    tuner.set_conditioning_span(kModelConditioningSpan);
    const std::array<std::vector<double>, 2> readings = {PriorSample(order, q, sigma, seed),
                                                         PriorSample(order, q, sigma, seed + 100)};
    for (int k = 0; k < 400; ++k) {
      for (int j = 0; j < 2; ++j) tuner.Add(j, times[k], readings[j][k]);
    }
    const MotionPrior by_likelihood = tuner.Best(MotionPrior(), kOfflinePsdMinReadings);
    for (int j = 0; j < 2; ++j) {
      MotionModelWeights weights;
      EXPECT_TRUE(WeighMotionModels(tuner, j, times, readings[j], &weights));
      ++counts.angles;
      counts.by_likelihood += by_likelihood.model[j] == MotionModel::kConstantAcceleration;
      counts.by_stacking += weights.acceleration_weight > 0.5;
      counts.mean_probability += weights.acceleration_probability;
      counts.by_probability += weights.acceleration_probability > 0.5;
      counts.mean_whole_log_probability +=
          1.0 / (1.0 + std::exp(tuner.BestLogLikelihood(j, MotionModel::kConstantVelocity) -
                                tuner.BestLogLikelihood(j, MotionModel::kConstantAcceleration)));
    }
  }
  counts.mean_probability /= counts.angles;
  counts.mean_whole_log_probability /= counts.angles;
  return counts;
}

// On samples of the constant-acceleration prior itself the whole-log
// likelihood picks constant velocity: its start of theta_ddot costs
// constant acceleration several nats that constant velocity never pays.
// The stacking weight and the fair likelihood do not depend on the start.
TEST(WeighMotionModels, ConstantAccelerationSamplesAreNotDecidedByTheStart) {
  const ModelCounts counts = CountAcceleration(2, 1e-3);
  // Measured: 0, 25 and 12 of 40; mean probabilities 0.019 and 0.29.
  EXPECT_LE(counts.by_likelihood, 2);
  EXPECT_LE(counts.mean_whole_log_probability, 0.05);
  EXPECT_GE(counts.by_stacking, 22);
  EXPECT_GE(counts.by_probability, 8);
  EXPECT_GE(counts.mean_probability, 0.2);
}

// On constant-velocity samples the fair likelihood still gives constant
// acceleration little probability, which keeps the rates' std from
// shrinking to the constant-acceleration smoother's. Stacking picks it on
// about as many of these angles as on the constant-acceleration samples
// (both smooth about as well: its weight is for the mean, not the std).
TEST(WeighMotionModels, ConstantVelocitySamplesKeepALowProbabilityOfConstantAcceleration) {
  const ModelCounts counts = CountAcceleration(1, 2e-3);
  // Measured: mean probability 0.094, above 1/2 on 1 of 40.
  EXPECT_LE(counts.mean_probability, 0.15);
  EXPECT_LE(counts.by_probability, 3);
}

}  // namespace
}  // namespace cradle

namespace cradle {
namespace {

// The bundled asynchronous log's theta2 starts with an outlier; the offline
// modes' mixture over the models stays on the angle (its smoother once
// diverged there by several rad, and took batch and fixed-lag with it).
TEST(LogEstimator, OfflineModesStayOnTheAnglesOfTheAsynchronousSample) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample_async.yaml", &scenario);
  for (const EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kFixedLag}) {
    StateTrajectory estimate;
    LogEstimationReport report;
    EvaluationReport evaluation;
    std::string error;
    ASSERT_TRUE(EstimateLog(scenario.model, sim.log, mode, EstimatorOptions(), &estimate, &report,
                            &error))
        << error;
    ASSERT_TRUE(Evaluate(sim.truth, estimate, &evaluation, &error)) << error;
    for (const ErrorMetrics& m : evaluation.columns) {
      if (m.name == "theta2" || m.name == "l1") {
        EXPECT_LT(m.rmse, 0.01) << EstimationModeName(mode) << " " << m.name;
      }
    }
  }
}


// An object of N links on M arms is EstimateChainLog's: every mode of
// EstimateLog (whose trajectory is the paper's object's) and the online API
// refuse it with the model's file and line, and write nothing.
TEST(LogEstimator, EveryModeRefusesAnObjectOfNLinks) {
  Model model;
  std::string error;
  ASSERT_TRUE(LoadModel(testing::DataPath("person.yaml"), &model, &error)) << error;
  TactileLog log;
  for (int k = 0; k < 20; ++k) {
    TactileSample sample;
    sample.t = 0.01 * k;
    sample.theta1 = 2.356;
    sample.theta2 = 0.785;
    log.samples.push_back(sample);
  }
  const std::string refusal = testing::DataPath("person.yaml") +
                              ":9: objects of 4 links on 2 arms are estimated by cradle "
                              "estimate, EstimateChainLog, ChainWindowEstimator and cradle.estimate(); this "
                              "estimator takes the paper's two-link object";
  for (EstimationMode mode : {EstimationMode::kDirect, EstimationMode::kOnline,
                              EstimationMode::kFixedLag, EstimationMode::kBatch}) {
    StateTrajectory estimate;
    LogEstimationReport report;
    error.clear();
    EXPECT_FALSE(EstimateLog(model, log, mode, EstimatorOptions(), &estimate, &report, &error))
        << EstimationModeName(mode);
    EXPECT_EQ(error, refusal) << EstimationModeName(mode);
    EXPECT_TRUE(estimate.rows.empty()) << EstimationModeName(mode);
  }
  StateTrajectory direct;
  EXPECT_FALSE(EstimateDirect(model, log, &direct, &error));
  EXPECT_EQ(error, refusal);
  std::size_t next = 0;
  LogEstimationReport report;
  EXPECT_FALSE(EstimateOnlineStream(
      model, EstimatorOptions(),
      [&](TactileSample* sample, bool* end, std::string*) {
        *end = next == log.samples.size();
        if (!*end) *sample = log.samples[next++];
        return true;
      },
      [](const StateRow&, std::string*) { return true; }, &report, &error));
  EXPECT_EQ(error, refusal);
  WindowEstimator estimator(model, EstimatorOptions());
  EXPECT_FALSE(estimator.Update(log.samples[0], &error));
  EXPECT_NE(error.find(refusal), std::string::npos) << error;
}

}  // namespace
}  // namespace cradle
