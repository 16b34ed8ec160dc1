#include "cradle/window_estimator.h"

#include <cmath>

#include "Eigen/Eigenvalues"
#include "cradle/direct_estimator.h"
#include "cradle/evaluation.h"
#include "cradle/log_estimator.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

const ErrorMetrics& Group(const EvaluationReport& report, const std::string& name) {
  for (const ErrorMetrics& m : report.groups) {
    if (m.name == name) return m;
  }
  ADD_FAILURE() << "no group " << name;
  return report.groups.front();
}

EvaluationReport EvaluateMode(const Model& model, const SimulationResult& sim,
                              EstimationMode mode, const EstimatorOptions& options) {
  StateTrajectory estimate;
  LogEstimationReport log_report;
  std::string error;
  EXPECT_TRUE(EstimateLog(model, sim.log, mode, options, &estimate, &log_report, &error)) << error;
  EvaluationReport report;
  EXPECT_TRUE(Evaluate(sim.truth, estimate, &report, &error)) << error;
  return report;
}

TEST(WindowEstimator, NoiselessLogsGiveTheTruthBack) {
  for (const char* name : {"paper_case1.yaml", "paper_case3.yaml", "paper_velocity.yaml"}) {
    Scenario scenario;
    const SimulationResult sim = testing::SimulateBundled(name, &scenario);
    for (EstimationMode mode :
         {EstimationMode::kOnline, EstimationMode::kFixedLag, EstimationMode::kBatch}) {
      const EvaluationReport report = EvaluateMode(scenario.model, sim, mode, EstimatorOptions());
      // The readings are exact; the model's nominal sigma is 1 mrad.
      EXPECT_LT(Group(report, "l").rmse, 1e-3) << name << " " << EstimationModeName(mode);
      EXPECT_LT(Group(report, "d").rmse, 1e-3) << name << " " << EstimationModeName(mode);
      EXPECT_LT(Group(report, "l_dot").rmse, 0.02) << name << " " << EstimationModeName(mode);
      EXPECT_LT(Group(report, "d_dot").rmse, 0.02) << name << " " << EstimationModeName(mode);
    }
  }
}

TEST(WindowEstimator, EveryModeBeatsTheDirectSolveOnTheBundledLogs) {
  for (const char* name : {"sample.yaml", "sample_async.yaml"}) {
    Scenario scenario;
    const SimulationResult sim = testing::SimulateBundled(name, &scenario);
    StateTrajectory direct;
    std::string error;
    ASSERT_TRUE(EstimateDirect(scenario.model, sim.log, &direct, &error)) << error;
    EvaluationReport direct_report;
    ASSERT_TRUE(Evaluate(sim.truth, direct, &direct_report, &error)) << error;
    for (EstimationMode mode :
         {EstimationMode::kOnline, EstimationMode::kFixedLag, EstimationMode::kBatch}) {
      const EvaluationReport report = EvaluateMode(scenario.model, sim, mode, EstimatorOptions());
      for (const char* group : {"l", "l_dot", "d", "d_dot"}) {
        EXPECT_LT(Group(report, group).rmse, Group(direct_report, group).rmse)
            << name << " " << EstimationModeName(mode) << " " << group;
        EXPECT_EQ(Group(report, group).non_finite, 0);
      }
    }
  }
}

// A nearly linear problem (tiny noise): the online window, with its
// marginalization prior, must give at every step what the batch solution of
// all samples so far gives for the newest one (a Kalman filter).
TEST(WindowEstimator, WindowWithMarginalizationMatchesBatchAtEveryStep) {
  Scenario scenario;
  SimulationResult sim = testing::SimulateBundled("paper_case3.yaml", &scenario);
  Model model = scenario.model;
  model.theta_std = 1e-4;
  EstimatorOptions options;
  options.window_size = 8;
  options.motion_psd = 0.05;
  options.huber_width = 0.0;
  options.function_tolerance = 1e-14;
  options.max_iterations = 30;
  WindowEstimator estimator(model, options);
  TactileLog prefix;
  std::string error;
  for (std::size_t k = 0; k < 40; ++k) {
    ASSERT_TRUE(estimator.Update(sim.log.samples[k], &error)) << error;
    prefix.samples.push_back(sim.log.samples[k]);
    if (k < 2) continue;
    StateTrajectory batch;
    LogEstimationReport report;
    ASSERT_TRUE(EstimateLog(model, prefix, EstimationMode::kBatch, options, &batch, &report, &error))
        << error;
    SampleEstimate newest;
    ASSERT_TRUE(estimator.CalculateEstimate(&newest));
    EXPECT_LE(estimator.window_samples(), 8u);
    const StateRow& expected = batch.rows.back();
    for (int c = 0; c < kNumStateColumns; ++c) {
      EXPECT_NEAR(newest.row.value[c], expected.value[c], 1e-3 * expected.std[c] + 1e-12)
          << "step " << k << " " << StateColumnName(c);
      EXPECT_NEAR(newest.row.std[c], expected.std[c], 1e-3 * expected.std[c] + 1e-12)
          << "step " << k << " " << StateColumnName(c);
    }
  }
}

TEST(WindowEstimator, WholeLogWindowEqualsBatchAtTheLastSample) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample_async.yaml", &scenario);
  EstimatorOptions options;
  options.window_size = static_cast<int>(sim.log.samples.size());
  options.motion_psd = 0.2;
  options.function_tolerance = 1e-14;
  options.max_iterations = 30;
  StateTrajectory online, batch;
  LogEstimationReport report;
  std::string error;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kOnline, options, &online,
                          &report, &error))
      << error;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kBatch, options, &batch,
                          &report, &error))
      << error;
  // Both solve the same problem to tight tolerances. The slip is tied from
  // sample to sample with a model-error std, so the model itself only fixes
  // it to sqrt(n) times that std (2.5e-5 m here); the two solutions may
  // differ at that level.
  const double slip_resolution =
      std::sqrt(static_cast<double>(sim.log.samples.size())) * options.slip_increment_std;
  for (int c = 0; c < kNumStateColumns; ++c) {
    const bool slip = c == StateColumn::kD1 || c == StateColumn::kD2;
    EXPECT_NEAR(online.rows.back().value[c], batch.rows.back().value[c],
                1e-4 * batch.rows.back().std[c] + (slip ? slip_resolution : 1e-12))
        << StateColumnName(c);
    EXPECT_NEAR(online.rows.back().std[c], batch.rows.back().std[c],
                1e-4 * batch.rows.back().std[c] + 1e-12)
        << StateColumnName(c);
  }
}

TEST(WindowEstimator, MarginalCovariancesAreSymmetricPositiveDefinite) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  WindowEstimator estimator(scenario.model, EstimatorOptions());
  std::string error;
  for (std::size_t k = 0; k < 120; ++k) {
    ASSERT_TRUE(estimator.Update(sim.log.samples[k], &error)) << error;
  }
  ASSERT_EQ(estimator.window_samples(), 50u);
  for (std::size_t i = 0; i < estimator.window_samples(); ++i) {
    SampleEstimate estimate;
    ASSERT_TRUE(estimator.CalculateEstimate(i, &estimate));
    const StateMatrix& p = estimate.covariance;
    EXPECT_LT((p - p.transpose()).cwiseAbs().maxCoeff(), 1e-12 * p.cwiseAbs().maxCoeff());
    const Eigen::SelfAdjointEigenSolver<StateMatrix> eigen(0.5 * (p + p.transpose()));
    EXPECT_GT(eigen.eigenvalues().minCoeff(), 0.0) << "window sample " << i;
  }
}

TEST(WindowEstimator, AsynchronousAndMissingReadings) {
  Scenario scenario;
  SimulationResult sim = testing::SimulateBundled("sample_async.yaml", &scenario);
  // A 0.3 s silence of sensor 2 on top of its 60 Hz timing.
  for (TactileSample& s : sim.log.samples) {
    if (s.t > 1.0 && s.t < 1.3) s.theta2 = std::nan("");
  }
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kOnline, EstimatorOptions(),
                          &estimate, &report, &error))
      << error;
  ASSERT_EQ(estimate.rows.size(), sim.log.samples.size());
  double std_before = 0.0, std_in_gap = 0.0;
  for (std::size_t k = 0; k < estimate.rows.size(); ++k) {
    for (int c = 0; c < kNumStateColumns; ++c) {
      ASSERT_TRUE(std::isfinite(estimate.rows[k].value[c]) && std::isfinite(estimate.rows[k].std[c]));
    }
    const double t = estimate.rows[k].t;
    if (t > 0.9 && t < 1.0) std_before = std::max(std_before, estimate.rows[k].std[StateColumn::kTheta2]);
    if (t > 1.25 && t < 1.3) std_in_gap = std::max(std_in_gap, estimate.rows[k].std[StateColumn::kTheta2]);
    EXPECT_EQ(estimate.rows[k].flags & StateFlag::kTheta2Missing,
              sim.log.samples[k].has_theta2() ? 0u : static_cast<unsigned>(StateFlag::kTheta2Missing));
  }
  // The uncertainty grows where information is lacking.
  EXPECT_GT(std_in_gap, 3.0 * std_before);
}

TEST(WindowEstimator, RejectsOutOfOrderAndDuplicateTimesAndStaysUsable) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  WindowEstimator estimator(scenario.model, EstimatorOptions());
  WindowEstimator reference(scenario.model, EstimatorOptions());
  std::string error;
  for (std::size_t k = 0; k < 30; ++k) {
    ASSERT_TRUE(estimator.Update(sim.log.samples[k], &error)) << error;
    ASSERT_TRUE(reference.Update(sim.log.samples[k], &error)) << error;
  }
  EXPECT_FALSE(estimator.Update(sim.log.samples[29], &error));
  EXPECT_NE(error.find("repeats"), std::string::npos) << error;
  EXPECT_FALSE(estimator.Update(sim.log.samples[10], &error));
  EXPECT_NE(error.find("is before"), std::string::npos) << error;
  TactileSample bad = sim.log.samples[30];
  bad.theta1 = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(estimator.Update(bad, &error));
  bad.theta1 = 100.0;
  EXPECT_FALSE(estimator.Update(bad, &error));
  // The rejected samples left no trace.
  for (std::size_t k = 30; k < 60; ++k) {
    ASSERT_TRUE(estimator.Update(sim.log.samples[k], &error)) << error;
    ASSERT_TRUE(reference.Update(sim.log.samples[k], &error)) << error;
  }
  SampleEstimate a, b;
  ASSERT_TRUE(estimator.CalculateEstimate(&a));
  ASSERT_TRUE(reference.CalculateEstimate(&b));
  EXPECT_EQ(a.row.value, b.row.value);
  EXPECT_NE(estimator.summary().BriefReport().find("iterations"), std::string::npos);
  // Reset starts over.
  estimator.Reset();
  EXPECT_FALSE(estimator.initialized());
  EXPECT_EQ(estimator.window_samples(), 0u);
  EXPECT_TRUE(estimator.Update(sim.log.samples[5], &error)) << error;
}

TEST(WindowEstimator, FixedLagReportsEverySampleOnceInOrder) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  EstimatorOptions options;
  options.window_size = 20;
  std::size_t progress_calls = 0, last_done = 0;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kFixedLag, options, &estimate,
                          &report, &error,
                          [&](std::size_t done, std::size_t total) {
                            ++progress_calls;
                            last_done = done;
                            EXPECT_EQ(total, sim.log.samples.size());
                          }))
      << error;
  ASSERT_EQ(estimate.rows.size(), sim.log.samples.size());
  for (std::size_t k = 0; k < estimate.rows.size(); ++k) {
    EXPECT_EQ(estimate.rows[k].t, sim.log.samples[k].t);
  }
  EXPECT_GT(progress_calls, 0u);
  EXPECT_EQ(last_done, sim.log.samples.size());
}

// Monte Carlo over fixed seeds on motion that is what the prior assumes
// (white-noise acceleration): a consistent estimator's errors have mean NEES
// 1 and 95.4 % of them inside 2 sigma.
TEST(WindowEstimator, MonteCarloConsistency) {
  const Scenario s = testing::RandomMotionScenario(0.04, 0.003);
  for (EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kOnline}) {
    double nees_l = 0.0, nees_l_dot = 0.0, coverage_l = 0.0, coverage_l_dot = 0.0;
    const int runs = 20;
    for (int seed = 1; seed <= runs; ++seed) {
      SimulationResult sim;
      std::string error;
      ASSERT_TRUE(Simulate(s, static_cast<unsigned long long>(seed), &sim, &error)) << error;
      const EvaluationReport report = EvaluateMode(s.model, sim, mode, EstimatorOptions());
      nees_l += Group(report, "l").mean_nees / runs;
      nees_l_dot += Group(report, "l_dot").mean_nees / runs;
      coverage_l += Group(report, "l").coverage_2sigma / runs;
      coverage_l_dot += Group(report, "l_dot").coverage_2sigma / runs;
    }
    const char* name = EstimationModeName(mode);
    EXPECT_GT(nees_l, 0.7) << name;
    EXPECT_LT(nees_l, 1.4) << name;
    EXPECT_GT(nees_l_dot, 0.7) << name;
    EXPECT_LT(nees_l_dot, 1.4) << name;
    EXPECT_GT(coverage_l, 0.90) << name;
    EXPECT_LT(coverage_l, 0.98) << name;
    EXPECT_GT(coverage_l_dot, 0.90) << name;
    EXPECT_LT(coverage_l_dot, 0.98) << name;
    std::printf("%s: mean NEES l %.3f, l_dot %.3f; inside 2 sigma l %.1f %%, l_dot %.1f %%\n",
                name, nees_l, nees_l_dot, 100 * coverage_l, 100 * coverage_l_dot);
  }
}

}  // namespace
}  // namespace cradle
