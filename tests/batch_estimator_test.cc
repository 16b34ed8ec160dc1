#include "estimators/batch_estimator.h"

#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "cradle/log_estimator.h"
#include "gtest/gtest.h"
#include "solver/chain.h"
#include "solver/solver_faults.h"
#include "test_util.h"

namespace cradle {
namespace {

// The bundled sample's motion, noise, outliers and dropouts over 40 s at
// 200 Hz (8001 rows), with the arms moving so that the arm offset's rate
// (central differences) crosses the segments' joins too.
Scenario LongScenario() {
  Scenario scenario;
  std::string error;
  EXPECT_TRUE(LoadScenario(testing::DataPath("sample.yaml"), &scenario, &error)) << error;
  scenario.duration = 40.0;
  scenario.sensor1.rate_hz = scenario.sensor2.rate_hz = 200.0;
  scenario.arm_offset_moves = true;
  scenario.arm_offset_x_rate.sines = {{0.02, 0.15, 0.0}};
  scenario.arm_offset_y_rate.sines = {{0.01, 0.1, 1.0}};
  return scenario;
}

// Converged far below the differences compared, so that what remains is
// the segments' (the default tolerance leaves ~0.007 sigma in either solve).
EstimatorOptions Tight(int segment_samples) {
  EstimatorOptions options;
  options.solver.function_tolerance = 1e-14;
  options.solver.max_iterations = 50;
  options.batch.segment_samples = segment_samples;
  return options;
}

bool Estimate(const Scenario& scenario, const TactileLog& log, const EstimatorOptions& options,
              StateTrajectory* estimate, LogEstimationReport* report) {
  std::string error;
  const bool ok = EstimateLog(scenario.model, log, EstimationMode::kBatch, options, estimate,
                              report, &error);
  EXPECT_TRUE(ok) << error;
  return ok;
}

// The exact whole-log solve and the segmented one agree on every row and
// column, the slip (joined from the first segment's origin) included, to 1 %
// of the std; the stds to 1 %.
TEST(BatchEstimator, SegmentsEqualTheWholeLogSolve) {
  const Scenario scenario = LongScenario();
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, scenario.seed, &sim, &error)) << error;
  ASSERT_EQ(sim.log.samples.size(), 8001u);
  StateTrajectory whole, segmented;
  LogEstimationReport whole_report, segmented_report;
  ASSERT_TRUE(Estimate(scenario, sim.log, Tight(0), &whole, &whole_report));
  ASSERT_TRUE(Estimate(scenario, sim.log, Tight(1000), &segmented, &segmented_report));
  EXPECT_EQ(whole_report.batch_segments, 1);
  // 8001 rows: the last one, a remainder shorter than the overlap, is kept
  // by the eighth segment rather than solved in a ninth of its own.
  EXPECT_EQ(segmented_report.batch_segments, 8);
  EXPECT_GE(segmented_report.batch_overlap, internal::kInitialSegmentOverlap);
  EXPECT_LE(segmented_report.batch_join_sigmas, internal::kSegmentJoinTolerance);
  EXPECT_NE(segmented_report.BriefReport().find("segments of 1000 samples"), std::string::npos);
  ASSERT_EQ(whole.rows.size(), segmented.rows.size());
  double worst_value = 0.0, worst_std = 0.0, worst_slip = 0.0;
  for (std::size_t k = 0; k < whole.rows.size(); ++k) {
    const StateRow& a = whole.rows[k];
    const StateRow& b = segmented.rows[k];
    ASSERT_EQ(a.t, b.t);
    EXPECT_EQ(a.flags, b.flags) << "row " << k;
    for (int c = 0; c < kNumStateColumns; ++c) {
      if (!(a.std[c] > 0.0)) continue;
      const double value = std::abs(a.value[c] - b.value[c]) / a.std[c];
      const double std = std::abs(a.std[c] - b.std[c]) / a.std[c];
      worst_value = std::max(worst_value, value);
      worst_std = std::max(worst_std, std);
      if (c == StateColumn::kD1 || c == StateColumn::kD2) {
        worst_slip = std::max(worst_slip, std::max(value, std));
      }
    }
  }
  EXPECT_LT(worst_value, 0.01);
  EXPECT_LT(worst_std, 0.01);
  EXPECT_LT(worst_slip, 0.01);
}

// Where the overlap cannot reach the join tolerance (capped at the segment
// length: a stiff prior whose smoother remembers more than a segment), the
// result still comes back, and the report warns with the figure reached.
TEST(BatchEstimator, JoinsBeyondTheToleranceAreReported) {
  const Scenario scenario = LongScenario();
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 3, &sim, &error)) << error;
  sim.log.samples.resize(4000);
  EstimatorOptions options;
  options.batch.segment_samples = 1000;
  options.prior.motion_model = MotionModelChoice::kConstantAcceleration;
  options.prior.motion_psd = 1e-4;  // rad^2/s^5: a smoother memory of ~2000 samples at 200 Hz
  options.prior.estimate_theta_std = false;
  StateTrajectory estimate;
  LogEstimationReport report;
  ASSERT_TRUE(Estimate(scenario, sim.log, options, &estimate, &report));
  EXPECT_EQ(report.batch_overlap, 1000u);
  ASSERT_GT(report.batch_join_sigmas, internal::kSegmentJoinTolerance);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("join rows differ"), std::string::npos) << report.warnings[0];
  // Within the tolerance there is no warning.
  options.prior.motion_psd = 100.0;
  ASSERT_TRUE(Estimate(scenario, sim.log, options, &estimate, &report));
  EXPECT_LE(report.batch_join_sigmas, internal::kSegmentJoinTolerance);
  EXPECT_TRUE(report.warnings.empty());
}

// Segments solved on one thread or several give the same bytes.
TEST(BatchEstimator, ThreadsDoNotChangeTheResult) {
  const Scenario scenario = LongScenario();
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 3, &sim, &error)) << error;
  sim.log.samples.resize(5000);
  std::vector<StateTrajectory> estimates;
  for (const int threads : {1, 2, 3}) {
    EstimatorOptions options;
    options.batch.segment_samples = 1000;
    options.batch.threads = threads;
    StateTrajectory estimate;
    LogEstimationReport report;
    ASSERT_TRUE(Estimate(scenario, sim.log, options, &estimate, &report));
    EXPECT_EQ(report.batch_segments, 5);
    estimates.push_back(estimate);
  }
  for (std::size_t i = 1; i < estimates.size(); ++i) {
    EXPECT_EQ(FormatStateFile(estimates[i]), FormatStateFile(estimates[0])) << i;
  }
}

// Progress comes on the calling thread, rising, and ends at the log's rows.
TEST(BatchEstimator, ProgressOnTheCallingThread) {
  const Scenario scenario = LongScenario();
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 3, &sim, &error)) << error;
  sim.log.samples.resize(6000);
  EstimatorOptions options;
  options.batch.segment_samples = 1000;
  options.batch.threads = 2;
  const std::thread::id caller = std::this_thread::get_id();
  std::vector<std::size_t> done;
  bool elsewhere = false;
  StateTrajectory estimate;
  LogEstimationReport report;
  ASSERT_TRUE(EstimateLog(scenario.model, sim.log, EstimationMode::kBatch, options, &estimate,
                          &report, &error, [&](std::size_t rows, std::size_t total) {
                            elsewhere = elsewhere || std::this_thread::get_id() != caller;
                            EXPECT_EQ(total, 6000u);
                            done.push_back(rows);
                          }))
      << error;
  EXPECT_FALSE(elsewhere);
  ASSERT_FALSE(done.empty());
  EXPECT_GE(done.size(), 2u);
  for (std::size_t i = 1; i < done.size(); ++i) EXPECT_GT(done[i], done[i - 1]);
  EXPECT_EQ(done.back(), 6000u);
}

// A segment whose solve fails names its rows, and no rows come back.
TEST(BatchEstimator, AFailedSegmentNamesItsRows) {
  const Scenario scenario = LongScenario();
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 3, &sim, &error)) << error;
  sim.log.samples.resize(3000);
  EstimatorOptions options;
  options.batch.segment_samples = 1000;
  options.batch.threads = 1;  // the fault hook is this thread's
  internal::ChainFaultsForTesting().fail_factorization_in = 1;
  StateTrajectory estimate;
  LogEstimationReport report;
  const bool ok = EstimateLog(scenario.model, sim.log, EstimationMode::kBatch, options, &estimate,
                              &report, &error);
  internal::ChainFaultsForTesting() = internal::ChainFaults();
  EXPECT_FALSE(ok);
  EXPECT_NE(error.find("batch solve failed (log rows 1 to "), std::string::npos) << error;
  EXPECT_TRUE(estimate.rows.empty());
}

TEST(BatchEstimator, OptionsAreChecked) {
  std::string error;
  EstimatorOptions options;
  options.batch.segment_samples = 999;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("batch_segment_samples"), std::string::npos) << error;
  options.batch.segment_samples = 0;
  options.batch.threads = -1;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("batch_threads"), std::string::npos) << error;
  options.batch.threads = 0;
  EXPECT_TRUE(options.IsValid(&error)) << error;
}

}  // namespace
}  // namespace cradle
