// ChainWindowSmoother (src/estimators/chain_window_smoother.h): online and
// fixed-lag estimates of layouts whose contacted part is not the paper's
// object, the batch's problem over a sliding window.
#include "estimators/chain_window_smoother.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "chain_scenario_util.h"
#include "cradle/chain_window_estimator.h"
#include "cradle/log_estimator.h"
#include "estimators/chain_batch_estimator.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

using testing::ChainLogOf;
using testing::ChainScenarioWithNoise;
using testing::SimulatedChain;

// A fixed prior for every skin (the two solvers then solve one problem).
internal::ChainMotionPrior FixedPrior(int skins) {
  internal::ChainMotionPrior prior;
  prior.model.assign(skins, MotionModel::kConstantVelocity);
  prior.psd.assign(skins, 0.05);
  prior.reading_std.assign(skins, 0.01745);
  prior.psd_at_limit.assign(skins, false);
  return prior;
}

TactileLog FirstRows(const TactileLog& log, std::size_t rows) {
  TactileLog out = log;
  out.samples.resize(rows);
  return out;
}

// The largest |a - b| / std_b over a row's columns, and of |std_a / std_b - 1|.
void Compare(const ChainStateRow& a, const std::vector<double>& value_b,
             const std::vector<double>& std_b, double* worst, double* worst_std) {
  for (std::size_t c = 0; c < value_b.size(); ++c) {
    if (!(std_b[c] > 0.0)) continue;  // a length at its link's end
    *worst = std::max(*worst, std::abs(a.value[c] - value_b[c]) / std_b[c]);
    *worst_std = std::max(*worst_std, std::abs(a.std[c] / std_b[c] - 1.0));
  }
}

std::unique_ptr<internal::ChainWindowSmoother> Smoother(
    const Model& model, int window, internal::ChainWindowSmoother::Output output,
    const internal::ChainMotionPrior* prior, const EstimatorOptions& options = EstimatorOptions()) {
  std::unique_ptr<internal::ChainWindowSmoother> smoother;
  std::string error;
  EXPECT_TRUE(internal::ChainWindowSmoother::Create(model, options, window, output, prior, nullptr,
                                                    &smoother, &error))
      << error;
  return smoother;
}

// The newest estimate of a window of 8 samples, the older ones eliminated,
// against the batch estimate of the samples so far, at every step of 60:
// the largest difference of a column in its std, and of a std relative.
void NewestAgainstBatch(const Model& model, const TactileLog& log,
                        const EstimatorOptions& options, double* worst, double* worst_std) {
  const internal::ChainMotionPrior prior = FixedPrior(3);
  auto smoother = Smoother(model, 8, internal::ChainWindowSmoother::Output::kNewest, &prior,
                           options);
  ASSERT_NE(smoother, nullptr);
  std::string error;
  *worst = *worst_std = 0.0;
  for (std::size_t k = 0; k < 60; ++k) {
    ASSERT_TRUE(smoother->Update(log.samples[k], &error)) << k << ": " << error;
    std::vector<ChainStateRow> rows;
    ASSERT_TRUE(smoother->TakeRows(&rows, &error)) << error;
    ASSERT_EQ(rows.size(), 1u);
    if (k < 2) continue;  // batch's start (direct) needs two readings of each skin
    ChainStateTrajectory batch;
    LogEstimationReport report;
    ASSERT_TRUE(internal::EstimateChainBatch(model, FirstRows(log, k + 1), options, &prior,
                                             &batch, &report, &error))
        << error;
    EXPECT_EQ(rows[0].flags, batch.flags.back()) << k;
    Compare(rows[0], batch.value.back(), batch.std.back(), worst, worst_std);
  }
}

// GTSAM's fixed-lag test: on a linear problem the newest estimate of a
// window that has eliminated its older samples is the batch estimate of
// the samples so far, at every step. The M-contact problem is linear but
// for the closures and the readings' Huber loss: with the closures' weight
// 1e-14 of the default and no Huber loss, measured 1e-5 of a std (the
// batch's convergence) and 1e-8 of the std. Leaving the eliminated
// samples' term out makes the window singular (the slips lose their
// origin: the update fails); its gradient with the wrong sign, 1.65 std;
// its information 10 % too large, 0.39 std and 84 % of the std (all
// tried). On the real problem each eliminated sample keeps the point it
// left at (its closures linearized there): measured 0.044 std and 3.7 %
// of the std, right after the first elimination (1.3 % at the end).
TEST(ChainWindowSmoother, TheNewestEstimateIsTheBatchOfTheSamplesSoFar) {
  const Scenario scenario =
      ChainScenarioWithNoise("three_arms.yaml", "  noise:\n    theta_std: 0.01745\n");
  const TactileLog log = ChainLogOf(SimulatedChain(scenario, 3));
  EstimatorOptions linear;
  linear.residuals.position_constraint_std *= 1e7;
  linear.residuals.velocity_constraint_std *= 1e7;
  linear.residuals.huber_width = 0.0;
  // eq. 12's weight 1e-6 of the default: with it (1e12 against the
  // lengths' 1e2) rounding alone makes the two solvers' length std 0.1 %
  // apart.
  linear.residuals.slip_increment_std = 1e-3;
  double worst = 0.0, worst_std = 0.0;
  NewestAgainstBatch(scenario.model, log, linear, &worst, &worst_std);
  EXPECT_LT(worst, 1e-4);
  EXPECT_LT(worst_std, 1e-6);
  NewestAgainstBatch(scenario.model, log, EstimatorOptions(), &worst, &worst_std);
  EXPECT_LT(worst, 0.1);
  EXPECT_LT(worst_std, 0.06);
}

// A window that holds the whole log is the batch (fixed-lag's rows leave
// at the end), to the solvers' tolerance.
TEST(ChainWindowSmoother, AWindowOfTheWholeLogIsTheBatch) {
  const Scenario scenario = ChainScenarioWithNoise(
      "draped.yaml", "  noise:\n    theta_std: 0.01745\n    dropout_fraction: 0.1\n");
  const TactileLog log = FirstRows(ChainLogOf(SimulatedChain(scenario, 2)), 120);
  const internal::ChainMotionPrior prior = FixedPrior(3);
  std::string error;
  ChainStateTrajectory batch;
  LogEstimationReport report;
  ASSERT_TRUE(internal::EstimateChainBatch(scenario.model, log, EstimatorOptions(), &prior,
                                           &batch, &report, &error))
      << error;
  // The first sample's angle prior about each skin's first reading, as batch's.
  std::vector<double> first(3);
  for (int c = 0; c < 3; ++c) {
    for (const TactileSample& s : log.samples) {
      if (s.has_theta(c)) {
        first[c] = s.theta(c);
        break;
      }
    }
  }
  std::unique_ptr<internal::ChainWindowSmoother> smoother;
  ASSERT_TRUE(internal::ChainWindowSmoother::Create(
      scenario.model, EstimatorOptions(), static_cast<int>(log.samples.size()),
      internal::ChainWindowSmoother::Output::kLeaving, &prior, &first, &smoother, &error))
      << error;
  std::vector<ChainStateRow> rows;
  for (const TactileSample& s : log.samples) {
    ASSERT_TRUE(smoother->Update(s, &error)) << error;
    ASSERT_TRUE(smoother->TakeRows(&rows, &error)) << error;
    EXPECT_TRUE(rows.empty());
  }
  ASSERT_TRUE(smoother->TakeRemainingRows(&rows, &error)) << error;
  ASSERT_EQ(rows.size(), log.samples.size());
  double worst = 0.0, worst_std = 0.0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_EQ(rows[k].t, batch.t[k]);
    EXPECT_EQ(rows[k].flags, batch.flags[k]) << k;
    Compare(rows[k], batch.value[k], batch.std[k], &worst, &worst_std);
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(worst_std, 1e-4);
}

// A refused sample leaves the smoother as it was: the rows after it are
// those of a run that never saw it, bit for bit.
TEST(ChainWindowSmoother, ARefusedSampleChangesNothing) {
  const Scenario scenario =
      ChainScenarioWithNoise("three_arms.yaml", "  noise:\n    theta_std: 0.01745\n");
  const TactileLog log = FirstRows(ChainLogOf(SimulatedChain(scenario, 4)), 40);
  auto clean = Smoother(scenario.model, 10, internal::ChainWindowSmoother::Output::kNewest,
                        nullptr);
  auto tried = Smoother(scenario.model, 10, internal::ChainWindowSmoother::Output::kNewest,
                        nullptr);
  std::string error;
  for (std::size_t k = 0; k < log.samples.size(); ++k) {
    if (k == 15 || k == 25) {
      TactileSample late = log.samples[k - 1];  // not after the last sample
      EXPECT_FALSE(tried->Update(late, &error));
      EXPECT_NE(error.find("repeats the previous sample's"), std::string::npos) << error;
      TactileSample offset = log.samples[k];
      offset.arm_offset = Eigen::Vector2d(std::nan(""), 0.5);  // half an offset too
      EXPECT_FALSE(tried->Update(offset, &error));
      EXPECT_NE(error.find("arm offset"), std::string::npos) << error;
      TactileSample degrees = log.samples[k];
      degrees.theta2 = 90.0;
      EXPECT_FALSE(tried->Update(degrees, &error));
      EXPECT_NE(error.find("theta2 = 90 rad is not finite or beyond two turns"),
                std::string::npos)
          << error;
      TactileSample fourth = log.samples[k];
      fourth.theta4 = 0.3;
      EXPECT_FALSE(tried->Update(fourth, &error));
      EXPECT_NE(error.find("theta4"), std::string::npos) << error;
    }
    ASSERT_TRUE(clean->Update(log.samples[k], &error)) << error;
    ASSERT_TRUE(tried->Update(log.samples[k], &error)) << error;
    std::vector<ChainStateRow> a, b;
    ASSERT_TRUE(clean->TakeRows(&a, &error));
    ASSERT_TRUE(tried->TakeRows(&b, &error));
    ASSERT_EQ(a[0].value, b[0].value) << k;
    ASSERT_EQ(a[0].std, b[0].std) << k;
  }
}

TEST(ChainWindowSmoother, RefusesWhatItCannotTake) {
  const Scenario scenario =
      ChainScenarioWithNoise("three_arms.yaml", "  noise:\n    theta_std: 0.01745\n");
  std::unique_ptr<internal::ChainWindowSmoother> smoother;
  std::string error;
  EXPECT_FALSE(internal::ChainWindowSmoother::Create(
      scenario.model, EstimatorOptions(), 1, internal::ChainWindowSmoother::Output::kNewest,
      nullptr, nullptr, &smoother, &error));
  EXPECT_NE(error.find("needs 2 or more"), std::string::npos) << error;
  Model tolerant = scenario.model;
  tolerant.chain.contacts[2].radius_std = 0.001;
  EXPECT_FALSE(internal::ChainWindowSmoother::Create(
      tolerant, EstimatorOptions(), 50, internal::ChainWindowSmoother::Output::kNewest, nullptr,
      nullptr, &smoother, &error));
  EXPECT_NE(error.find("calibration tolerances"), std::string::npos) << error;
  // A log in milliseconds: refused at the sample that completes the first
  // steps the time unit is judged on, as the paper's online estimator does.
  const TactileLog log = FirstRows(ChainLogOf(SimulatedChain(scenario, 1)), 20);
  auto online = Smoother(scenario.model, 50, internal::ChainWindowSmoother::Output::kNewest,
                         nullptr);
  std::size_t accepted = 0;
  for (TactileSample s : log.samples) {
    s.t *= 1000.0;
    if (!online->Update(s, &error)) break;
    ++accepted;
  }
  EXPECT_EQ(accepted, 10u);
  EXPECT_NE(error.find("steps"), std::string::npos) << error;
  const internal::ChainMotionPrior two = FixedPrior(2);
  EXPECT_FALSE(internal::ChainWindowSmoother::Create(
      scenario.model, EstimatorOptions(), 50, internal::ChainWindowSmoother::Output::kNewest, &two,
      nullptr, &smoother, &error));
  EXPECT_NE(error.find("3 skins"), std::string::npos) << error;
}

// The online API on the three-arm object: row by row, the stream's rows
// (EstimateChainOnlineStream, which the CLI writes), bit for bit; its
// estimate consistent over the log (measured: l NEES 1.19, 94 % inside 2
// std on this log).
TEST(ChainWindowSmoother, TheOnlineApiIsTheOnlineStream) {
  const Scenario scenario =
      ChainScenarioWithNoise("three_arms.yaml", "  noise:\n    theta_std: 0.01745\n");
  const ChainSimulationResult sim = SimulatedChain(scenario, 5);
  const TactileLog log = FirstRows(ChainLogOf(sim), 200);
  std::unique_ptr<ChainWindowEstimator> estimator;
  std::string error;
  ASSERT_TRUE(ChainWindowEstimator::Create(scenario.model, EstimatorOptions(), &estimator, &error))
      << error;
  EXPECT_FALSE(estimator->has_contacted_part());
  ChainWindowSummary summary;
  EXPECT_FALSE(estimator->summary(&summary, &error));
  EXPECT_NE(error.find("no update yet"), std::string::npos) << error;
  std::vector<ChainStateRow> api;
  int iterations = 0;
  for (const TactileSample& s : log.samples) {
    ASSERT_TRUE(estimator->Update(s, &error)) << error;
    ChainStateRow row;
    ASSERT_TRUE(estimator->CalculateEstimate(&row, &error)) << error;
    api.push_back(row);
    ASSERT_TRUE(estimator->summary(&summary, &error)) << error;
    iterations += summary.iterations;
    EXPECT_GT(summary.solve_time_us, 0.0);
  }
  // The last update's summary: the stream's report at its end.
  std::size_t next_row = 0;
  std::vector<ChainStateRow> stream;
  StateLayout layout;
  LogEstimationReport report;
  ASSERT_TRUE(EstimateChainOnlineStream(
      scenario.model, EstimatorOptions(),
      [&](TactileSample* sample, bool* end, std::string*) {
        *end = next_row == log.samples.size();
        if (!*end) *sample = log.samples[next_row++];
        return true;
      },
      [&](const ChainStateRow& row, std::string*) {
        stream.push_back(row);
        return true;
      },
      &layout, &report, &error))
      << error;
  ASSERT_EQ(stream.size(), api.size());
  EXPECT_EQ(iterations, report.iterations);
  EXPECT_EQ(summary.window_samples, EstimatorOptions::Window::kOnlineSamples);
  ASSERT_EQ(summary.motion_model.size(), 3u);
  for (int j = 0; j < 2; ++j) {
    EXPECT_EQ(summary.motion_model[j], report.motion_prior.model[j]);
    EXPECT_EQ(summary.motion_psd[j], report.motion_prior.psd(j));
    EXPECT_EQ(summary.reading_std[j], report.motion_prior.reading_std(j));
  }
  EXPECT_NE(summary.BriefReport().find("; theta3 "), std::string::npos) << summary.BriefReport();
  double nees = 0.0;
  int inside = 0, count = 0;
  for (std::size_t k = 0; k < api.size(); ++k) {
    ASSERT_EQ(api[k].value, stream[k].value) << k;
    ASSERT_EQ(api[k].std, stream[k].std) << k;
    ASSERT_EQ(api[k].flags, stream[k].flags) << k;
    ASSERT_EQ(api[k].theta_covariance, stream[k].theta_covariance) << k;
    ASSERT_EQ(api[k].theta_covariance.size(), 9u);
    for (int c = 0; c < 3; ++c) {
      const int column = layout.l_column(c);
      const double e = (api[k].value[column] - sim.truth[k][column]) / api[k].std[column];
      nees += e * e;
      inside += std::abs(e) <= 2.0 ? 1 : 0;
      ++count;
    }
  }
  nees /= count;
  EXPECT_GT(nees, 0.6);
  EXPECT_LT(nees, 1.6);
  EXPECT_GT(static_cast<double>(inside) / count, 0.9);
  EXPECT_EQ(report.solves, 200);
  EXPECT_EQ(report.window_samples, EstimatorOptions::Window::kOnlineSamples);
}

}  // namespace
}  // namespace cradle
