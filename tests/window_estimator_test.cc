#include "cradle/window_estimator.h"

#include "solver/chain.h"
#include "solver/solver_faults.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <utility>
#include <vector>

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

// Noise-free readings: each estimate must be within what it claims to know
// (its RMS error below 3 times its RMS std, for every group and mode), and
// where the motion model is exact (constant rates, cases 1 and 3) batch and
// fixed-lag must give the truth back up to the model-error stds of eqs. 11,
// 12, 17 (1e-4 m at most, on residuals the truth satisfies exactly).
TEST(WindowEstimator, NoiselessLogsGiveTheTruthBack) {
  const std::pair<const char*, std::array<int, 2>> groups[] = {
      {"l", {StateColumn::kL1, StateColumn::kL2}},
      {"d", {StateColumn::kD1, StateColumn::kD2}},
      {"l_dot", {StateColumn::kL1Dot, StateColumn::kL2Dot}},
      {"d_dot", {StateColumn::kD1Dot, StateColumn::kD2Dot}}};
  for (const char* name : {"paper_case1.yaml", "paper_case3.yaml", "paper_velocity.yaml"}) {
    Scenario scenario;
    const SimulationResult sim = testing::SimulateBundled(name, &scenario);
    const bool constant_rates = std::string(name) != "paper_velocity.yaml";
    for (EstimationMode mode :
         {EstimationMode::kOnline, EstimationMode::kFixedLag, EstimationMode::kBatch}) {
      StateTrajectory estimate;
      LogEstimationReport log_report;
      std::string error;
      ASSERT_TRUE(EstimateLog(scenario.model, sim.log, mode, EstimatorOptions(), &estimate,
                              &log_report, &error)) << error;
      EvaluationReport report;
      ASSERT_TRUE(Evaluate(sim.truth, estimate, &report, &error)) << error;
      for (const auto& [group, columns] : groups) {
        double variance = 0.0;
        for (const StateRow& row : estimate.rows) {
          for (int c : columns) variance += row.std[c] * row.std[c];
        }
        const double rms_std =
            std::sqrt(variance / (2.0 * static_cast<double>(estimate.rows.size())));
        const double rmse = Group(report, group).rmse;
        EXPECT_LT(rmse, 3.0 * rms_std) << name << " " << EstimationModeName(mode) << " " << group;
        if (constant_rates && mode != EstimationMode::kOnline) {
          const bool rate = std::string(group).find("_dot") != std::string::npos;
          EXPECT_LT(rmse, rate ? 1e-5 : 1e-6)
              << name << " " << EstimationModeName(mode) << " " << group;
        }
      }
    }
  }
}

// Today's RMSE of each mode on each bundled log, simulated with its own
// seed and estimated with the default options (printed by the test below).
struct BundledRmse {
  const char* log;
  EstimationMode mode;
  double l, l_dot, d, d_dot;  // m, m/s, m, m/s
};
const BundledRmse kBundledRmse[] = {
    {"sample.yaml", EstimationMode::kOnline, 0.004152, 0.05461, 0.003791, 0.04817},
    {"sample.yaml", EstimationMode::kFixedLag, 0.001737, 0.01472, 0.001676, 0.01331},
    {"sample.yaml", EstimationMode::kBatch, 0.001731, 0.01466, 0.001670, 0.01326},
    {"sample_async.yaml", EstimationMode::kOnline, 0.004103, 0.06991, 0.008721, 0.06549},
    {"sample_async.yaml", EstimationMode::kFixedLag, 0.001403, 0.01363, 0.002896, 0.01187},
    {"sample_async.yaml", EstimationMode::kBatch, 0.001307, 0.01139, 0.002700, 0.01009},
};
// The margin above today's figure: the runs are deterministic (fixed seeds,
// the same bits on every instruction set), so what moves a figure is a
// change of the numerics; 15 % lets a harmless one through and fails on a
// regression of the accuracy (a 50x one, or a lost model term). A change
// that improves a figure should lower the table's entry.
constexpr double kBundledRmseMargin = 1.15;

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
      const BundledRmse* today = nullptr;
      for (const BundledRmse& entry : kBundledRmse) {
        if (std::string(entry.log) == name && entry.mode == mode) today = &entry;
      }
      ASSERT_NE(today, nullptr) << name << " " << EstimationModeName(mode);
      const std::pair<const char*, double> pinned[] = {
          {"l", today->l}, {"l_dot", today->l_dot}, {"d", today->d}, {"d_dot", today->d_dot}};
      for (const auto& [group, figure] : pinned) {
        EXPECT_LT(Group(report, group).rmse, kBundledRmseMargin * figure)
            << name << " " << EstimationModeName(mode) << " " << group << ": today's RMSE is "
            << figure;
      }
      std::printf("%s %s: RMSE l %.4g m, l_dot %.4g m/s, d %.4g m, d_dot %.4g m/s\n", name,
                  EstimationModeName(mode), Group(report, "l").rmse, Group(report, "l_dot").rmse,
                  Group(report, "d").rmse, Group(report, "d_dot").rmse);
    }
  }
}

// A nearly linear problem (tiny noise): the online window, with its
// marginalization prior, must give at every step what the batch solution of
// all samples so far gives for the newest one (a Kalman filter).
TEST(WindowEstimator, WindowWithMarginalizationMatchesBatchAtEveryStep) {
  for (const MotionModelChoice motion_model :
       {MotionModelChoice::kConstantVelocity, MotionModelChoice::kConstantAcceleration}) {
  SCOPED_TRACE(MotionModelChoiceName(motion_model));
  Scenario scenario;
  SimulationResult sim = testing::SimulateBundled("paper_case3.yaml", &scenario);
  Model model = scenario.model;
  model.theta_std = 1e-4;
  EstimatorOptions options;
  options.window.size = 8;
  options.prior.motion_model = motion_model;
  options.prior.motion_psd =
      motion_model == MotionModelChoice::kConstantAcceleration ? 5.0 : 0.05;
  options.prior.estimate_theta_std = false;  // the same problem for both
  options.residuals.huber_width = 0.0;
  options.solver.function_tolerance = 1e-14;
  options.solver.max_iterations = 30;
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
}

// Online with a window holding the whole log and batch solve the same
// problem: at the last sample they must agree, to `relative` of batch's std
// on `columns`. The slip is tied from sample to sample with a model-error
// std, so the model itself only fixes it to sqrt(n) times that std; the two
// solutions may differ at that level.
void ExpectWholeLogWindowEqualsBatch(const Model& model, const TactileLog& log,
                                     const EstimatorOptions& options,
                                     const std::vector<int>& columns, double relative) {
  StateTrajectory online, batch;
  LogEstimationReport report;
  std::string error;
  ASSERT_EQ(static_cast<std::size_t>(options.window.size), log.samples.size());
  ASSERT_TRUE(EstimateLog(model, log, EstimationMode::kOnline, options, &online, &report, &error))
      << error;
  ASSERT_TRUE(EstimateLog(model, log, EstimationMode::kBatch, options, &batch, &report, &error))
      << error;
  const double slip_resolution =
      std::sqrt(static_cast<double>(log.samples.size())) * options.residuals.slip_increment_std;
  const StateRow& a = online.rows.back();
  const StateRow& b = batch.rows.back();
  for (const int c : columns) {
    const bool slip = c == StateColumn::kD1 || c == StateColumn::kD2;
    EXPECT_NEAR(a.value[c], b.value[c], relative * b.std[c] + (slip ? slip_resolution : 1e-12))
        << StateColumnName(c);
    EXPECT_NEAR(a.std[c], b.std[c], relative * b.std[c] + 1e-12) << StateColumnName(c);
  }
}

TEST(WindowEstimator, WholeLogWindowEqualsBatchAtTheLastSample) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample_async.yaml", &scenario);
  EstimatorOptions options;
  options.window.size = static_cast<int>(sim.log.samples.size());
  options.prior.motion_psd = 0.2;
  options.prior.estimate_theta_std = false;  // online's causal choice differs from batch's
  options.solver.function_tolerance = 1e-14;
  options.solver.max_iterations = 30;
  std::vector<int> every_column;
  for (int c = 0; c < kNumStateColumns; ++c) every_column.push_back(c);
  ExpectWholeLogWindowEqualsBatch(scenario.model, sim.log, options, every_column, 1e-4);
}

// The constant-acceleration prior at 1 kHz with a small q is a very stiff
// prior (information ~1/(q dt^5 / 720) ~ 1e20 per step): without the
// motion noise floor the window's Schur complements lose every digit and
// the first marginalization fails ("not positive definite"). With it every
// update succeeds, and the window still gives what batch gives on the
// same problem at its last sample.
TEST(WindowEstimator, StiffJerkPriorAtOneKilohertzStaysSolvable) {
  Scenario scenario;
  testing::SimulateBundled("sample_async.yaml", &scenario);
  scenario.duration = 0.4;
  scenario.sensor1.rate_hz = scenario.sensor2.rate_hz = 1000.0;
  scenario.sensor2.time_offset = 0.0;
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 3, &sim, &error)) << error;
  EstimatorOptions options;
  options.prior.motion_model = MotionModelChoice::kConstantAcceleration;
  options.prior.motion_psd = 0.01;
  options.prior.estimate_theta_std = false;
  options.window.size = static_cast<int>(sim.log.samples.size());
  options.solver.function_tolerance = 1e-14;
  options.solver.max_iterations = 30;
  ExpectWholeLogWindowEqualsBatch(scenario.model, sim.log, options,
                                  {StateColumn::kL1, StateColumn::kL2, StateColumn::kTheta1Dot,
                                   StateColumn::kL1Dot, StateColumn::kD1},
                                  1e-3);
  StateTrajectory online;
  LogEstimationReport report;
  options.window.size = 50;  // with marginalization, 350 of them
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kOnline, options, &online,
                          &report, &error))
      << error;
  for (const int c : {StateColumn::kL1, StateColumn::kL2, StateColumn::kTheta1Dot}) {
    EXPECT_TRUE(std::isfinite(online.rows.back().value[c]));
    EXPECT_GT(online.rows.back().std[c], 0.0);
  }
  // And accurate: finite numbers that lost their digits in the stiff
  // marginalizations would be far off. Online's RMSE against the truth over
  // the whole log, today (printed below): l 7.925e-4 m, l_dot 0.05854 m/s,
  // theta_dot 0.2014 rad/s; pinned 20 % above it (a deterministic run:
  // only a change of the numerics moves it).
  EvaluationReport report_online;
  ASSERT_TRUE(Evaluate(sim.truth, online, &report_online, &error)) << error;
  const std::pair<const char*, double> pinned[] = {
      {"l", 7.925e-4}, {"l_dot", 0.05854}, {"theta_dot", 0.2014}};
  for (const auto& [group, figure] : pinned) {
    EXPECT_EQ(Group(report_online, group).non_finite, 0) << group;
    EXPECT_LT(Group(report_online, group).rmse, 1.2 * figure)
        << group << ": today's RMSE is " << figure;
  }
  std::printf("online, 1 kHz, stiff jerk prior: RMSE l %.4g m, l_dot %.4g m/s, theta_dot %.4g "
              "rad/s\n",
              Group(report_online, "l").rmse, Group(report_online, "l_dot").rmse,
              Group(report_online, "theta_dot").rmse);
}

// Every window sample's covariance (CalculateEstimate(i), not only the
// newest) is positive definite. Symmetry is not checked here: the backward
// recursion symmetrizes each block as it forms it, so it cannot fail; what
// can (a wrong term of the recursion, a stale or shifted block after a
// marginalization) is checked against batch in the test below.
TEST(WindowEstimator, MarginalCovariancesArePositiveDefinite) {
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
    const Eigen::SelfAdjointEigenSolver<StateMatrix> eigen(0.5 * (p + p.transpose()));
    EXPECT_GT(eigen.eigenvalues().minCoeff(), 0.0) << "window sample " << i;
  }
}

// On a nearly linear problem (the setting of
// WindowWithMarginalizationMatchesBatchAtEveryStep) the window with its
// marginalization prior is exact: the marginal covariance of every sample
// in the window equals what batch gives for that sample from all samples so
// far, to 1e-3 of its std (as for the newest there). Checked at every step
// from before the first marginalization to 30 after it, on every window
// sample, on every output column (d_dot and p3 combine the state's
// covariances: off-diagonal entries count too). Fails on a block of the
// wrong sample (the neighbour's std differs by far more, printed below) or
// one left from before the last update.
TEST(WindowEstimator, EveryWindowSamplesCovarianceEqualsBatchOnTheSamples) {
  Scenario scenario;
  SimulationResult sim = testing::SimulateBundled("paper_case3.yaml", &scenario);
  Model model = scenario.model;
  model.theta_std = 1e-4;
  EstimatorOptions options;
  options.window.size = 8;
  options.prior.motion_psd = 0.05;
  options.prior.estimate_theta_std = false;
  options.residuals.huber_width = 0.0;
  options.solver.function_tolerance = 1e-14;
  options.solver.max_iterations = 30;
  WindowEstimator estimator(model, options);
  TactileLog prefix;
  std::string error;
  double worst_same = 0.0, worst_neighbour = 0.0, worst_stale = 0.0;
  StateTrajectory previous;  // batch's at the step before
  for (std::size_t k = 0; k < 40; ++k) {
    ASSERT_TRUE(estimator.Update(sim.log.samples[k], &error)) << error;
    prefix.samples.push_back(sim.log.samples[k]);
    if (k < 4) continue;
    StateTrajectory batch;
    LogEstimationReport report;
    ASSERT_TRUE(EstimateLog(model, prefix, EstimationMode::kBatch, options, &batch, &report, &error))
        << error;
    const std::size_t n = estimator.window_samples();
    ASSERT_EQ(n, std::min<std::size_t>(k + 1, 8));
    for (std::size_t i = 0; i < n; ++i) {
      SampleEstimate estimate;
      ASSERT_TRUE(estimator.CalculateEstimate(i, &estimate));
      const std::size_t row = k + 1 - n + i;
      const StateRow& expected = batch.rows[row];
      ASSERT_EQ(estimate.t, expected.t);
      for (int c = 0; c < kNumStateColumns; ++c) {
        const double tolerance = 1e-3 * expected.std[c] + 1e-12;
        EXPECT_NEAR(estimate.row.std[c], expected.std[c], tolerance)
            << "step " << k << " window sample " << i << " " << StateColumnName(c);
        worst_same = std::max(worst_same, std::abs(estimate.row.std[c] - expected.std[c]) /
                                              (expected.std[c] + 1e-12));
        const std::size_t other = row + 1 < prefix.samples.size() ? row + 1 : row - 1;
        worst_neighbour =
            std::max(worst_neighbour, std::abs(estimate.row.std[c] - batch.rows[other].std[c]) /
                                          (batch.rows[other].std[c] + 1e-12));
        if (row < previous.rows.size()) {
          worst_stale = std::max(worst_stale,
                                 std::abs(estimate.row.std[c] - previous.rows[row].std[c]) /
                                     (previous.rows[row].std[c] + 1e-12));
        }
      }
    }
    previous = batch;
  }
  std::printf("window covariances vs batch: worst relative std difference %.2e on the same "
              "sample, %.2e against a neighbouring sample, %.2e against the step before\n",
              worst_same, worst_neighbour, worst_stale);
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

// One run of a sensor's silence, `silent(k, &sample)` blanking its
// readings: every update's restart flags (sensor `j` restarted exactly at
// its first reading from `t_back` on, saying `report`; the other never),
// and the l_dot NEES terms over the kAfterReturn s from there.
struct SilenceRun {
  double nees = 0.0;
  int entries = 0, restarts = 0;
};
constexpr double kAfterReturn = 0.5;
SilenceRun RunSilence(const Scenario& scenario, unsigned long long seed, int j, double t_back,
                      const std::string& report,
                      const std::function<void(std::size_t, TactileSample*)>& silent) {
  SilenceRun run;
  SimulationResult sim;
  std::string error;
  EXPECT_TRUE(Simulate(scenario, seed, &sim, &error)) << error;
  WindowEstimator estimator(scenario.model, EstimatorOptions());
  for (std::size_t k = 0; k < sim.log.samples.size(); ++k) {
    TactileSample sample = sim.log.samples[k];
    silent(k, &sample);
    EXPECT_TRUE(estimator.Update(sample, &error)) << error;
    const bool first_back = sample.t >= t_back && sim.log.samples[k - 1].t < t_back;
    EXPECT_EQ(estimator.summary().restarted[j], first_back) << "seed " << seed << ", t " << sample.t;
    EXPECT_FALSE(estimator.summary().restarted[1 - j]) << "seed " << seed << ", t " << sample.t;
    run.restarts += estimator.summary().restarted[j];
    if (first_back) {
      EXPECT_NE(estimator.summary().BriefReport().find(report), std::string::npos)
          << estimator.summary().BriefReport();
    }
    if (sample.t < t_back || sample.t >= t_back + kAfterReturn) continue;
    SampleEstimate estimate;
    EXPECT_TRUE(estimator.CalculateEstimate(&estimate));
    for (int c : {StateColumn::kL1Dot, StateColumn::kL2Dot}) {
      const double z = (estimate.row.value[c] - sim.truth.rows[k].value[c]) / estimate.row.std[c];
      run.nees += z * z;
      ++run.entries;
    }
  }
  EXPECT_EQ(run.restarts, 1) << "seed " << seed;
  return run;
}

// A 4 s silence of sensor 1 in the rocking motion, 100 Hz, 1 deg: its angle
// drifts by the extrapolation of its rate (up to 0.8 rad), on some seeds
// until a length is held at its link end. Where the returning readings
// were fitted to the window's extrapolated states, the rates jumped and
// their std did not cover it (l_dot NEES over the next 0.5 s 8.6-18 on
// seeds 1, 3, 5, 6); restarted from the reading the std covers the error.
// The restart is reported at the return, and at no other update; a sensor
// slower than the other (sample_async.yaml, 60 Hz beside 100 Hz) never
// restarts.
TEST(WindowEstimator, RatesAfterASensorGapAreCoveredByTheirStd) {
  Scenario scenario;
  testing::SimulateBundled("sample.yaml", &scenario);
  scenario.duration = 10.0;
  constexpr double kGapStart = 3.0, kGapEnd = 7.0;
  double nees = 0.0;
  int entries = 0;
  for (unsigned long long seed = 1; seed <= 8; ++seed) {
    const SilenceRun run =
        RunSilence(scenario, seed, 0, kGapEnd, "theta1 restarted", [](std::size_t, TactileSample* s) {
          if (s->t >= kGapStart && s->t < kGapEnd) s->theta1 = std::nan("");
        });
    nees += run.nees;
    entries += run.entries;
  }
  nees /= entries;
  std::printf("l_dot NEES over the 0.5 s after a 4 s gap, 8 seeds: %.2f\n", nees);
  EXPECT_LE(nees, 1.5);

  Scenario async;
  const SimulationResult sim = testing::SimulateBundled("sample_async.yaml", &async);
  WindowEstimator estimator(async.model, EstimatorOptions());
  std::string error;
  for (const TactileSample& sample : sim.log.samples) {
    ASSERT_TRUE(estimator.Update(sample, &error)) << error;
    ASSERT_FALSE(estimator.summary().restarted[0] || estimator.summary().restarted[1])
        << "t " << sample.t;
  }
}

// A sensor silent from the log's start until 2 s (none of its readings in
// the window nor the prior's, its angle the start prior's), or with one
// reading at the start: its first reading after the silence starts the
// angle, reported as such, and the rates' std covers their error over the
// next 0.5 s (before: l_dot NEES about 4).
TEST(WindowEstimator, ASensorThatStartsLateStartsFromItsReading) {
  Scenario scenario;
  testing::SimulateBundled("sample.yaml", &scenario);
  scenario.duration = 4.0;
  for (const bool one_reading : {false, true}) {
    double nees = 0.0;
    int entries = 0;
    for (unsigned long long seed = 1; seed <= 6; ++seed) {
      const SilenceRun run = RunSilence(
          scenario, seed, 1, 2.0, one_reading ? "theta2 restarted" : "theta2 started from its first",
          [one_reading](std::size_t k, TactileSample* s) {
            if (s->t < 2.0 && !(one_reading && k == 0)) s->theta2 = std::nan("");
          });
      nees += run.nees;
      entries += run.entries;
    }
    nees /= entries;
    std::printf("l_dot NEES over the 0.5 s after theta2 %s: %.2f\n",
                one_reading ? "returns to a second reading" : "first reads", nees);
    EXPECT_LE(nees, 1.5);
  }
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

// An estimate by time finds the window sample within the tolerance of the
// time asked for, the nearest one, and no sample that has left the window.
TEST(WindowEstimator, EstimateByTimeFindsTheNearestSampleWithinTheTolerance) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  EstimatorOptions options;
  options.window.size = 20;
  WindowEstimator estimator(scenario.model, options);
  std::string error;
  for (std::size_t k = 0; k < 60; ++k) {
    ASSERT_TRUE(estimator.Update(sim.log.samples[k], &error)) << error;
  }
  ASSERT_EQ(estimator.window_samples(), 20u);
  // Window sample 5 is log row 45; its time computed otherwise than the log's.
  SampleEstimate by_position, by_time;
  ASSERT_TRUE(estimator.CalculateEstimate(5, &by_position));
  const double t = sim.log.samples[45].t;
  const double dt = sim.log.samples[46].t - t;
  ASSERT_TRUE(estimator.CalculateEstimateAt(t, &by_time));
  EXPECT_EQ(by_time.row.value, by_position.row.value);
  for (const double off : {0.4e-6, -0.4e-6}) {
    SampleEstimate near;
    ASSERT_TRUE(estimator.CalculateEstimateAt(t + off, &near)) << off;
    EXPECT_EQ(near.row.t, t);
  }
  SampleEstimate none;
  EXPECT_FALSE(estimator.CalculateEstimateAt(t + 2e-6, &none));
  EXPECT_FALSE(estimator.CalculateEstimateAt(t + 0.5 * dt, &none));
  // A wide tolerance gives the nearest sample, not the first within it.
  ASSERT_TRUE(estimator.CalculateEstimateAt(t + 0.4 * dt, &by_time, 2 * dt));
  EXPECT_EQ(by_time.row.t, t);
  ASSERT_TRUE(estimator.CalculateEstimateAt(t + 0.6 * dt, &by_time, 2 * dt));
  EXPECT_EQ(by_time.row.t, sim.log.samples[46].t);
  // Log row 30 has left the window; bad arguments find nothing.
  EXPECT_FALSE(estimator.CalculateEstimateAt(sim.log.samples[30].t, &none));
  EXPECT_FALSE(estimator.CalculateEstimateAt(t, &none, -1.0));
  EXPECT_FALSE(estimator.CalculateEstimateAt(std::nan(""), &none));
}

// The online API judges the time unit as the tool does: a stream in
// milliseconds is refused at the sample that completes the first ten steps
// (the estimator stays as it was), and the same stream in seconds runs.
TEST(WindowEstimator, ASampleStreamInMillisecondsIsRefusedByItsTimeUnit) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  WindowEstimator estimator(scenario.model, EstimatorOptions());
  std::string error;
  for (std::size_t k = 0; k < 10; ++k) {
    TactileSample sample = sim.log.samples[k];
    sample.t *= 1e3;
    ASSERT_TRUE(estimator.Update(sample, &error)) << k << ": " << error;
  }
  TactileSample eleventh = sim.log.samples[10];
  eleventh.t *= 1e3;
  EXPECT_FALSE(estimator.Update(eleventh, &error));
  EXPECT_NE(error.find("milliseconds"), std::string::npos) << error;
  EXPECT_EQ(estimator.window_samples(), 10u);
  WindowEstimator in_seconds(scenario.model, EstimatorOptions());
  for (std::size_t k = 0; k < 30; ++k) {
    ASSERT_TRUE(in_seconds.Update(sim.log.samples[k], &error)) << error;
  }
}

TEST(WindowEstimator, FixedLagReportsEverySampleOnceInOrder) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  EstimatorOptions options;
  options.window.size = 20;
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

// Rocking motion of the substitute geometry with 2 degree taxels (and the
// sensor std the quantization implies), as in the report of shifted
// fixed-lag covariances.
Scenario TaxelScenario(double duration) {
  constexpr double kDegree = 3.14159265358979323846 / 180.0;
  Scenario s = testing::SubstituteScenario(duration, 0.25 * kDegree);
  s.theta1_rate.sines = {{0.35, 0.3, 3.14159}, {0.1, 0.9, 0.0}};
  s.theta2_rate.sines = {{0.4, 0.2, 0.0}, {0.1, 1.1, 1.0}};
  s.noise.taxel_pitch = 2.0 * kDegree;
  s.model.theta_std = std::sqrt(std::pow(0.25 * kDegree, 2) + std::pow(2.0 * kDegree, 2) / 12.0);
  return s;
}

// The last window's rows of fixed-lag see the same data as batch's last
// rows, so their uncertainties must agree row for row, not with batch's
// previous row (as a factorization indexed from before a marginalization
// would give).
TEST(WindowEstimator, FixedLagTailCovariancesEqualBatchOnTheSameRows) {
  const Scenario s = TaxelScenario(2.995);  // 300 rows at 100 Hz
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(s, 5, &sim, &error)) << error;
  ASSERT_EQ(sim.log.samples.size(), 300u);
  EstimatorOptions options;
  options.window.size = 50;
  options.prior.motion_psd = 0.5;  // the same prior for both
  options.window.max_iterations_per_update = 5;
  StateTrajectory fixed_lag, batch;
  LogEstimationReport report;
  ASSERT_TRUE(EstimateLog(s.model, sim.log, EstimationMode::kFixedLag, options, &fixed_lag,
                          &report, &error)) << error;
  ASSERT_TRUE(EstimateLog(s.model, sim.log, EstimationMode::kBatch, options, &batch, &report,
                          &error)) << error;
  double worst_same = 0.0, worst_previous = 0.0;
  for (std::size_t k = 300 - 49; k < 300; ++k) {
    for (int c : {StateColumn::kL1, StateColumn::kL2, StateColumn::kTheta1Dot, StateColumn::kL1Dot}) {
      const double same = std::abs(fixed_lag.rows[k].std[c] / batch.rows[k].std[c] - 1.0);
      const double previous = std::abs(fixed_lag.rows[k].std[c] / batch.rows[k - 1].std[c] - 1.0);
      worst_same = std::max(worst_same, same);
      worst_previous = std::max(worst_previous, previous);
      EXPECT_LT(same, 0.01) << "row " << k << " " << StateColumnName(c);
    }
  }
  std::printf("fixed-lag tail std vs batch: worst relative difference %.2e on the same row, "
              "%.2e against the previous row\n", worst_same, worst_previous);
}

// The incremental update (kept factorization, fluid relinearization) against
// a full re-solve of the window converged at every update (20 checked
// Gauss-Newton steps): the newest estimates agree to a small fraction of
// their std, row by row, once the window has filled.
TEST(WindowEstimator, IncrementalUpdatesMatchAConvergedFullResolve) {
  for (const char* name : {"sample.yaml", "sample_async.yaml"}) {
    Scenario scenario;
    const SimulationResult sim = testing::SimulateBundled(name, &scenario);
    EstimatorOptions incremental, full;
    full.window.incremental = false;
    full.window.max_iterations_per_update = 20;
    WindowEstimator a(scenario.model, incremental), b(scenario.model, full);
    std::vector<double> row_worst;
    std::string error;
    int relinearized = 0;
    for (std::size_t k = 0; k < sim.log.samples.size(); ++k) {
      ASSERT_TRUE(a.Update(sim.log.samples[k], &error)) << error;
      ASSERT_TRUE(b.Update(sim.log.samples[k], &error)) << error;
      relinearized += a.summary().relinearized;
      SampleEstimate x, y;
      ASSERT_TRUE(a.CalculateEstimate(&x));
      ASSERT_TRUE(b.CalculateEstimate(&y));
      if (k < 60) continue;
      double worst = 0.0;
      for (int c = 0; c < kNumStateColumns; ++c) {
        if (y.row.std[c] <= 0.0) continue;
        worst = std::max(worst, std::abs(x.row.value[c] - y.row.value[c]) / y.row.std[c]);
        EXPECT_NEAR(x.row.std[c], y.row.std[c], 0.01 * y.row.std[c])
            << name << " row " << k << " " << StateColumnName(c);
      }
      row_worst.push_back(worst);
    }
    std::sort(row_worst.begin(), row_worst.end());
    const double median = row_worst[row_worst.size() / 2];
    EXPECT_LT(median, 0.01) << name;
    EXPECT_LT(row_worst.back(), 0.05) << name;
    // Fewer samples relinearized than a full re-solve's window per update.
    EXPECT_LT(relinearized, 20 * static_cast<int>(sim.log.samples.size())) << name;
    std::printf("%s: incremental vs converged full re-solve, worst column per row: median %.4f, "
                "max %.4f sigma; %.2f samples relinearized per update\n",
                name, median, row_worst.back(),
                static_cast<double>(relinearized) / static_cast<double>(sim.log.samples.size()));
  }
}

// The same at 1 kHz with a window of 200 (the fixed-lag length slow motion
// at 1 kHz derives), where max_relinearized_depth (20) leaves most of the
// window at the points it was last linearized at (online: the derived
// depth): the newest estimates
// stay within 0.05 sigma of the converged re-solve's at every update. With
// the bound at 1 sample they do not (the case the bound's default guards).
TEST(WindowEstimator, BoundedRelinearizationMatchesAConvergedFullResolveAt1kHz) {
  Scenario scenario;
  testing::SimulateBundled("sample.yaml", &scenario);
  scenario.duration = 1.6;
  scenario.sensor1.rate_hz = scenario.sensor2.rate_hz = 1000.0;
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 3, &sim, &error)) << error;
  std::vector<double> worst_by_depth;
  for (const int depth : {0, 1}) {  // derived (20 online), 1
    EstimatorOptions bounded, full;
    bounded.window.size = full.window.size = 200;
    bounded.window.max_relinearized_depth = depth;
    full.window.incremental = false;
    full.window.max_iterations_per_update = 20;
    WindowEstimator a(scenario.model, bounded), b(scenario.model, full);
    double worst = 0.0;
    int limited = 0;
    for (std::size_t k = 0; k < sim.log.samples.size(); ++k) {
      ASSERT_TRUE(a.Update(sim.log.samples[k], &error)) << error;
      ASSERT_TRUE(b.Update(sim.log.samples[k], &error)) << error;
      limited += a.summary().depth_limited ? 1 : 0;
      SampleEstimate x, y;
      ASSERT_TRUE(a.CalculateEstimate(&x));
      ASSERT_TRUE(b.CalculateEstimate(&y));
      if (k < 300) continue;
      for (int c = 0; c < kNumStateColumns; ++c) {
        if (y.row.std[c] <= 0.0) continue;
        worst = std::max(worst, std::abs(x.row.value[c] - y.row.value[c]) / y.row.std[c]);
      }
    }
    EXPECT_GT(limited, 0) << "the case under test: the bound is reached";
    worst_by_depth.push_back(worst);
    std::printf("max_relinearized_depth %d: worst column %.4f sigma from the converged "
                "re-solve; %d updates reached the bound\n",
                depth, worst, limited);
  }
  EXPECT_LT(worst_by_depth[0], 0.05);
  EXPECT_GT(worst_by_depth[1], 0.05) << "a bound of one sample is too stale to pass";
}

// Feeds `log` rows [from, to) to both estimators, which must then agree
// bit for bit on everything they report.
void ExpectTwins(WindowEstimator* a, WindowEstimator* b, const TactileLog& log, std::size_t from,
                 std::size_t to) {
  std::string error;
  for (std::size_t k = from; k < to; ++k) {
    ASSERT_TRUE(a->Update(log.samples[k], &error)) << error;
    ASSERT_TRUE(b->Update(log.samples[k], &error)) << error;
    SampleEstimate x, y;
    ASSERT_TRUE(a->CalculateEstimate(&x));
    ASSERT_TRUE(b->CalculateEstimate(&y));
    ASSERT_EQ(x.state, y.state) << "row " << k;
    ASSERT_EQ(x.covariance, y.covariance) << "row " << k;
    ASSERT_EQ(x.row.flags, y.row.flags) << "row " << k;
    ASSERT_EQ(a->summary().final_cost, b->summary().final_cost) << "row " << k;
    ASSERT_EQ(a->summary().motion_prior, b->summary().motion_prior) << "row " << k;
  }
  ASSERT_EQ(a->window_samples(), b->window_samples());
  for (std::size_t i = 0; i < a->window_samples(); ++i) {
    SampleEstimate x, y;
    ASSERT_TRUE(a->CalculateEstimate(i, &x));
    ASSERT_TRUE(b->CalculateEstimate(i, &y));
    ASSERT_EQ(x.state, y.state) << "window sample " << i;
    ASSERT_EQ(x.covariance, y.covariance) << "window sample " << i;
  }
  const std::vector<SampleEstimate> left_a = a->TakeLeavingEstimates();
  const std::vector<SampleEstimate> left_b = b->TakeLeavingEstimates();
  ASSERT_EQ(left_a.size(), left_b.size());
  for (std::size_t i = 0; i < left_a.size(); ++i) ASSERT_EQ(left_a[i].state, left_b[i].state);
}

// A rejected update leaves the estimator exactly as it was: forced
// failures of the solve (at its first, second and final factorization) and
// of the marginalization, on a log with moving arms (arm-offset rates are
// rebuilt by each update) and a running choice of q (which changes as
// readings come), after which the estimator and a twin that never saw the
// failed sample agree bit for bit.
TEST(WindowEstimator, FailedUpdatesLeaveTheEstimatorAsItWas) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample_async.yaml", &scenario);
  struct Case {
    const char* what;
    int factorization;
    int marginalization;
  };
  for (const bool incremental : {false, true}) {
    EstimatorOptions options;
    options.window.size = 20;
    options.window.incremental = incremental;
    SCOPED_TRACE(incremental ? "incremental updates" : "full re-solves");
    for (const Case& c : {Case{"first factorization", 1, 0}, Case{"second factorization", 2, 0},
                          Case{"third factorization", 3, 0}, Case{"marginalization", 0, 1}}) {
      SCOPED_TRACE(c.what);
      int failures = 0;
      for (std::size_t at : {std::size_t{5}, std::size_t{25}, std::size_t{160}, std::size_t{300}}) {
        WindowEstimator estimator(scenario.model, options), twin(scenario.model, options);
        estimator.set_report_leaving(true);
        twin.set_report_leaving(true);
        ExpectTwins(&estimator, &twin, sim.log, 0, at);
        std::string error;
        internal::ChainFaults& faults = internal::ChainFaultsForTesting();
        faults.fail_factorization_in = c.factorization;
        faults.fail_marginalization_in = c.marginalization;
        const bool accepted = estimator.Update(sim.log.samples[at], &error);
        const bool fired = faults.fail_factorization_in == 0 && faults.fail_marginalization_in == 0;
        faults = internal::ChainFaults();
        if (!fired) continue;  // e.g. converged before a third factorization, or nothing left yet
        ++failures;
        EXPECT_FALSE(accepted) << "row " << at;
        EXPECT_NE(error.find("forced by a test"), std::string::npos) << error;
        // The twin never saw the sample; now both take it and what follows.
        ExpectTwins(&estimator, &twin, sim.log, at, at + 40);
      }
      // Each failure point is reached somewhere (an incremental update that
      // converges at once factorizes only once or twice).
      if (!incremental || c.factorization <= 1) {
        EXPECT_GE(failures, 1);
      }
    }
  }
}

// Guards the test above against hooks that never fire, and against a
// failure that is not the hook's: each rejected update says it was forced
// (and by which hook), consumed its hook, and a twin in the same state
// without hooks accepts the same sample, as the estimator itself does once
// the hooks are off.
TEST(WindowEstimator, FaultHooksFireWhereTheyShould) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample_async.yaml", &scenario);
  EstimatorOptions options;
  options.window.size = 20;
  WindowEstimator estimator(scenario.model, options), twin(scenario.model, options);
  std::string error;
  for (std::size_t k = 0; k < 30; ++k) {
    ASSERT_TRUE(estimator.Update(sim.log.samples[k], &error)) << error;
    ASSERT_TRUE(twin.Update(sim.log.samples[k], &error)) << error;
  }
  internal::ChainFaults& faults = internal::ChainFaultsForTesting();
  faults.fail_marginalization_in = 1;
  error.clear();
  EXPECT_FALSE(estimator.Update(sim.log.samples[30], &error));
  EXPECT_EQ(faults.fail_marginalization_in, 0) << "the marginalization hook did not fire";
  EXPECT_NE(error.find("marginalize"), std::string::npos) << error;
  EXPECT_NE(error.find("forced by a test"), std::string::npos) << error;
  faults.fail_factorization_in = 1;
  error.clear();
  EXPECT_FALSE(estimator.Update(sim.log.samples[30], &error));
  EXPECT_EQ(faults.fail_factorization_in, 0) << "the factorization hook did not fire";
  EXPECT_NE(error.find("not positive definite"), std::string::npos) << error;
  EXPECT_NE(error.find("forced by a test"), std::string::npos) << error;
  faults = internal::ChainFaults();
  // Without a hook the same sample is accepted, by the twin and by the
  // estimator the hooks failed.
  EXPECT_TRUE(twin.Update(sim.log.samples[30], &error)) << error;
  EXPECT_TRUE(estimator.Update(sim.log.samples[30], &error)) << error;
}

// A sensor that never reads leaves the configuration unobserved: every
// mode refuses the log, naming the sensor; the online API says so in its
// summary.
TEST(WindowEstimator, ASensorThatNeverReadsIsNamed) {
  Scenario scenario;
  SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  for (TactileSample& s : sim.log.samples) s.theta2 = std::nan("");
  for (EstimationMode mode : {EstimationMode::kDirect, EstimationMode::kOnline,
                              EstimationMode::kFixedLag, EstimationMode::kBatch}) {
    StateTrajectory estimate;
    LogEstimationReport report;
    std::string error;
    EXPECT_FALSE(EstimateLog(scenario.model, sim.log, mode, EstimatorOptions(), &estimate, &report,
                             &error))
        << EstimationModeName(mode);
    EXPECT_NE(error.find("theta2"), std::string::npos) << error;
    EXPECT_NE(error.find("no reading"), std::string::npos) << error;
  }
  WindowEstimator estimator(scenario.model, EstimatorOptions());
  std::string error;
  for (std::size_t k = 0; k < 20; ++k) ASSERT_TRUE(estimator.Update(sim.log.samples[k], &error));
  EXPECT_EQ(estimator.summary().readings[1], 0);
  EXPECT_GT(estimator.summary().readings[0], 0);
  EXPECT_NE(estimator.summary().BriefReport().find("theta2 has given no reading"),
            std::string::npos)
      << estimator.summary().BriefReport();
}

// Online at 1 kHz on slow rocking motion, the first few hundred readings
// cannot tell q from 0: the most likely q fell to the grid's bottom and the
// rates' std to a tenth of their error (theta_dot NEES 3 to 38 in 0.1 s
// bins between 0.2 and 0.8 s; 9.6 with 72 % inside 2 sigma over the span
// below). The causal choice takes q at the upper end of its likelihood
// interval there (MotionPriorTuner::set_psd_upper_margin).
TEST(WindowEstimator, OnlineRatesAreNotOverconfidentWhileTheReadingsCannotBoundQ) {
  constexpr double kDegree = 3.14159265358979323846 / 180.0;
  Scenario rocking = testing::SubstituteScenario(1.0, 1.0 * kDegree);
  rocking.sensor1.rate_hz = rocking.sensor2.rate_hz = 1000.0;
  rocking.theta1_rate.sines = {{0.35, 0.3, 3.14159}, {0.1, 0.9, 0.0}};
  rocking.theta2_rate.sines = {{0.4, 0.2, 0.0}, {0.1, 1.1, 1.0}};
  double sum_nees = 0.0;
  int count = 0, inside = 0;
  for (unsigned long long seed = 1; seed <= 3; ++seed) {
    SimulationResult sim;
    std::string error;
    ASSERT_TRUE(Simulate(rocking, seed, &sim, &error)) << error;
    StateTrajectory estimate;
    LogEstimationReport report;
    ASSERT_TRUE(EstimateLog(rocking.model, sim.log, EstimationMode::kOnline, EstimatorOptions(),
                            &estimate, &report, &error)) << error;
    for (std::size_t k = 0; k < estimate.rows.size(); ++k) {
      const StateRow& row = estimate.rows[k];
      if (row.t < 0.15 || row.t > 0.8) continue;
      for (const int c : {StateColumn::kTheta1Dot, StateColumn::kTheta2Dot}) {
        const double z = (row.value[c] - sim.truth.rows[k].value[c]) / row.std[c];
        sum_nees += z * z;
        inside += std::abs(z) <= 2.0 ? 1 : 0;
        ++count;
      }
    }
  }
  const double nees = sum_nees / count, coverage = static_cast<double>(inside) / count;
  std::printf("online theta_dot, 0.15 to 0.8 s at 1 kHz: NEES %.2f, %.0f %% inside 2 sigma\n", nees,
              100.0 * coverage);
  EXPECT_LT(nees, 2.0);
  EXPECT_GT(coverage, 0.9);
}

// A motion the grid cannot follow (the object at rest: q -> 0) is said so:
// the summary names the angle and every row carries the flag.
TEST(WindowEstimator, AMotionPsdAtTheEdgeOfItsGridIsReported) {
  Scenario resting = testing::SubstituteScenario(3.0, 0.01);
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(resting, 2, &sim, &error)) << error;
  StateTrajectory estimate;
  LogEstimationReport report;
  ASSERT_TRUE(EstimateLog(resting.model, sim.log, EstimationMode::kBatch, EstimatorOptions(),
                          &estimate, &report, &error)) << error;
  EXPECT_TRUE(report.motion_psd_at_limit[0] && report.motion_psd_at_limit[1]);
  EXPECT_NE(report.BriefReport().find("edge of its search grid"), std::string::npos);
  for (const StateRow& row : estimate.rows) {
    ASSERT_TRUE(row.flags & StateFlag::kMotionPsdAtLimit) << "t = " << row.t;
  }
  // A moving object's q is inside the grid: no flag.
  Scenario moving = TaxelScenario(3.0);
  ASSERT_TRUE(Simulate(moving, 2, &sim, &error)) << error;
  ASSERT_TRUE(EstimateLog(moving.model, sim.log, EstimationMode::kBatch, EstimatorOptions(),
                          &estimate, &report, &error)) << error;
  EXPECT_FALSE(report.motion_psd_at_limit[0] || report.motion_psd_at_limit[1]);
  EXPECT_EQ(report.BriefReport().find("edge"), std::string::npos);
}

}  // namespace
}  // namespace cradle

namespace cradle {
namespace {

// An estimate adjustment changes each estimate's state and covariance
// before its row is made, at that sample's time; without one the rows are
// the window's own.
TEST(WindowEstimator, AnEstimateAdjustmentReachesTheRows) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  EstimatorOptions options;
  options.window.size = 20;
  WindowEstimator plain(scenario.model, options), adjusted(scenario.model, options);
  std::vector<double> times_seen;
  adjusted.SetEstimateAdjustment([&](double t, StateVector* x, StateMatrix* covariance) {
    times_seen.push_back(t);
    (*x)(StateIndex::kL) += 0.01;
    (*covariance)(StateIndex::kL, StateIndex::kL) += 1e-4;
  });
  std::string error;
  for (std::size_t k = 0; k < 60; ++k) {
    ASSERT_TRUE(plain.Update(sim.log.samples[k], &error)) << error;
    ASSERT_TRUE(adjusted.Update(sim.log.samples[k], &error)) << error;
  }
  SampleEstimate a, b;
  ASSERT_TRUE(plain.CalculateEstimate(5, &a));
  times_seen.clear();
  ASSERT_TRUE(adjusted.CalculateEstimate(5, &b));
  ASSERT_EQ(times_seen.size(), 1u);
  EXPECT_EQ(times_seen[0], a.t);
  EXPECT_NEAR(b.row.value[StateColumn::kL1], a.row.value[StateColumn::kL1] + 0.01, 1e-12);
  EXPECT_NEAR(b.row.std[StateColumn::kL1] * b.row.std[StateColumn::kL1],
              a.row.std[StateColumn::kL1] * a.row.std[StateColumn::kL1] + 1e-4, 1e-12);
  EXPECT_EQ(b.row.value[StateColumn::kL2], a.row.value[StateColumn::kL2]);
}

}  // namespace
}  // namespace cradle
