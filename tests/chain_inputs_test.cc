// The chain's inputs (chain_inputs.h): one rule for the held arm offset,
// its rates, the stuck flags and the reading intervals, whether the samples
// come one at a time (the window, direct) or as a whole log (batch); where
// the window starts a sample; the prior's time constant.
#include "solver/chain_inputs.h"

#include <cmath>
#include <limits>
#include <vector>

#include "chain_test_util.h"
#include "cradle/window_estimator.h"
#include "gtest/gtest.h"
#include "solver/arm_offset_rate.h"
#include "solver/chain_problem.h"
#include "solver/sample_start.h"
#include "solver/stuck_sensor_watch.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

const double kNaN = std::nan("");

TactileSample Sample(double t, double theta1, double theta2, Eigen::Vector2d offset) {
  TactileSample s;
  s.t = t;
  s.theta1 = theta1;
  s.theta2 = theta2;
  s.arm_offset = offset;
  return s;
}

// A log with gaps in both sensors and offsets logged on some rows only.
TactileLog GappyLog() {
  const Eigen::Vector2d none(kNaN, kNaN);
  TactileLog log;
  log.samples = {Sample(0.00, 1.0, kNaN, none),
                 Sample(0.01, 1.1, 2.0, Eigen::Vector2d(-0.6, 0.0)),
                 Sample(0.03, kNaN, 2.1, none),
                 Sample(0.04, 1.2, 2.1, Eigen::Vector2d(-0.5, 0.1)),
                 Sample(0.07, 1.3, kNaN, Eigen::Vector2d(-0.4, 0.3)),
                 Sample(0.08, 1.3, 2.2, none)};
  return log;
}

Model TestModel() {
  Model model;
  model.arm_offset = Eigen::Vector2d(-0.7, 0.05);
  return model;
}

// The held offset is the latest logged (the model's before any); batch's
// rate at row k is the quotient of its neighbours' held offsets, one-sided
// at the ends (a rate taken of row k's own offset, or of logged rows only,
// fails here).
TEST(ChainInputs, BatchRatesAreTheNeighboursQuotientOfTheHeldOffsets) {
  const TactileLog log = GappyLog();
  const Model model = TestModel();
  const LogInputs in = BuildLogInputs(model, log, 2.0);
  const std::vector<Eigen::Vector2d> held = {model.arm_offset, {-0.6, 0.0}, {-0.6, 0.0},
                                             {-0.5, 0.1},      {-0.4, 0.3}, {-0.4, 0.3}};
  const std::size_t n = log.samples.size();
  ASSERT_EQ(in.arm_offset.size(), n);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_TRUE(SameBits(in.arm_offset[k], held[k])) << "row " << k;
    const std::size_t a = k == 0 ? 0 : k - 1, b = k + 1 == n ? k : k + 1;
    EXPECT_TRUE(SameBits(in.arm_offset_dot[k],
                         ArmOffsetRate(log.samples[a].t, held[a], log.samples[b].t, held[b])))
        << "row " << k;
  }
}

// A log without arm offsets keeps no per-row arrays: every row's offset is
// the model's and its rate is exactly +0, the bits a rate of two equal
// offsets gives (so batch's outputs do not change).
TEST(ChainInputs, LogWithoutOffsetsHoldsTheModelsWithoutArrays) {
  TactileLog log = GappyLog();
  for (TactileSample& s : log.samples) s.arm_offset = Eigen::Vector2d(kNaN, kNaN);
  ASSERT_FALSE(log.samples[1].has_arm_offset());
  const Model model = TestModel();
  const LogInputs in = BuildLogInputs(model, log, 2.0);
  EXPECT_TRUE(in.arm_offset.empty());
  EXPECT_TRUE(in.arm_offset_dot.empty());
  ASSERT_EQ(in.stuck.size(), log.samples.size());
  for (std::size_t k = 0; k < log.samples.size(); ++k) {
    EXPECT_TRUE(SameBits(in.ArmOffset(k), model.arm_offset)) << "row " << k;
    EXPECT_TRUE(SameBits(in.ArmOffsetDot(k), ArmOffsetRate(0.0, model.arm_offset, 0.01,
                                                           model.arm_offset)))
        << "row " << k;
    EXPECT_FALSE(std::signbit(in.ArmOffsetDot(k)(0)));
  }
}

// Online, the rates come as the samples do: the newest one-sided, the one
// before it then the batch's (the same rule, not a second one).
TEST(ChainInputs, OnlineRatesBecomeTheBatchRatesOneSampleLater) {
  const TactileLog log = GappyLog();
  const Model model = TestModel();
  const LogInputs batch = BuildLogInputs(model, log, 2.0);
  InputBuilder builder(model.arm_offset, 2.0);
  for (std::size_t k = 0; k < log.samples.size(); ++k) {
    const SampleInputs in = builder.Add(log.samples[k]);
    EXPECT_TRUE(SameBits(in.arm_offset, batch.arm_offset[k]));
    EXPECT_EQ(builder.previous_is_first(), k == 1);
    if (k == 0) continue;
    EXPECT_TRUE(SameBits(builder.PreviousArmOffsetRate(), batch.arm_offset_dot[k - 1]))
        << "row " << k - 1;
  }
  EXPECT_TRUE(SameBits(builder.NewestArmOffsetRate(), batch.arm_offset_dot.back()));
}

// Direct's rate: the backward difference of the two latest logged offsets,
// zero before there are two; rows without an offset change nothing.
TEST(ChainInputs, LoggedRateIsTheBackwardDifferenceOfTheLoggedOffsets) {
  const TactileLog log = GappyLog();
  InputBuilder builder(TestModel().arm_offset, std::numeric_limits<double>::infinity());
  const std::vector<Eigen::Vector2d> expected = {
      Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
      ArmOffsetRate(0.01, {-0.6, 0.0}, 0.04, {-0.5, 0.1}),
      ArmOffsetRate(0.04, {-0.5, 0.1}, 0.07, {-0.4, 0.3}),
      ArmOffsetRate(0.04, {-0.5, 0.1}, 0.07, {-0.4, 0.3})};
  for (std::size_t k = 0; k < log.samples.size(); ++k) {
    EXPECT_FALSE(builder.Add(log.samples[k]).stuck) << "no stuck flags at an infinite time";
    EXPECT_TRUE(SameBits(builder.LoggedArmOffsetRate(), expected[k])) << "row " << k;
  }
}

// Each sensor's mean interval between its own readings (not between rows),
// 1 with fewer than two; and the stuck flags are the watch's.
TEST(ChainInputs, ReadingIntervalsAndStuckFlags) {
  const TactileLog log = GappyLog();
  InputBuilder builder(TestModel().arm_offset, 0.035);
  StuckSensorWatch watch(0.035);
  builder.Add(log.samples[0]);
  watch.Add(0.0, {1.0, kNaN});
  EXPECT_EQ(builder.MeanReadingIntervals(), Eigen::Vector2d(1.0, 1.0));
  for (std::size_t k = 1; k < log.samples.size(); ++k) {
    const TactileSample& s = log.samples[k];
    EXPECT_EQ(builder.Add(s).stuck, watch.Add(s.t, {s.theta1, s.theta2})) << "row " << k;
  }
  EXPECT_EQ(builder.readings(), (std::array<int, 2>{5, 4}));
  EXPECT_TRUE(SameBits(builder.MeanReadingIntervals(),
                       Eigen::Vector2d((0.08 - 0.0) / 4.0, (0.08 - 0.01) / 3.0)));
  // theta1 has repeated 1.3 since 0.07: for 0.035 s at 0.105.
  EXPECT_FALSE(builder.Add(Sample(0.10, 1.3, 2.3, Eigen::Vector2d(kNaN, kNaN))).stuck);
  EXPECT_TRUE(builder.Add(Sample(0.11, 1.3, 2.4, Eigen::Vector2d(kNaN, kNaN))).stuck);
}

// The window's start: the log's first sample from its readings, carrying
// the initial prior; the next predicted from the newest estimate; the rates
// set as the builder gives them, the log's first sample keeping zero.
TEST(ChainInputs, AppendOnlineStartsAsTheWindowDoes) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample_async.yaml", &scenario);
  const Model& model = scenario.model;
  ChainProblem problem(model, EstimatorOptions());
  InputBuilder builder(model.arm_offset, 2.0);
  for (std::size_t k = 0; k < 4; ++k) {
    const SampleInputs in = builder.Add(sim.log.samples[k]);
    const StateVector newest =
        k == 0 ? StateVector::Zero() : problem.sample(problem.size() - 1).x;
    const double newest_t = k == 0 ? 0.0 : problem.sample(problem.size() - 1).t;
    AppendOnline(model, in, builder, newest, &problem);
    const ChainSample& s = problem.sample(k);
    EXPECT_EQ(s.first_of_log, k == 0);
    const StateVector expected =
        k == 0 ? InitialState(model, FirstAngleGuess(in.reading), in.arm_offset)
               : PredictState(model, newest, in.t - newest_t, in.arm_offset);
    EXPECT_TRUE(SameBits(s.x, expected)) << "sample " << k;
    if (k >= 1) {
      EXPECT_TRUE(SameBits(s.arm_offset_dot, builder.NewestArmOffsetRate()));
    }
    if (k >= 2) {
      EXPECT_TRUE(SameBits(problem.sample(k - 1).arm_offset_dot,
                           builder.PreviousArmOffsetRate()));
    }
  }
  EXPECT_TRUE(SameBits(problem.sample(0).arm_offset_dot, Eigen::Vector2d::Zero().eval()));
  ASSERT_FALSE(SameBits(problem.sample(1).arm_offset_dot, Eigen::Vector2d::Zero().eval()))
      << "the case under test";
}

// The time constant written out: the slower angle's lambda^(-1/(m + 1));
// infinite without a lambda > 0.
TEST(ChainInputs, PriorTimeConstantIsTheSlowerAnglesAndInfiniteWithoutQ) {
  const Model model = TestModel();
  const MotionPrior prior = MixedPrior(model, 30.0, 0.2);
  const double dt = 0.001;
  const double lambda_ca = std::sqrt(30.0 * std::pow(dt, 5)) / model.theta_std;
  const double lambda_cv = std::sqrt(0.2 * std::pow(dt, 3)) / model.theta_std;
  EXPECT_EQ(PriorTimeConstantSamples(prior, dt),
            std::max(std::pow(lambda_ca, -1.0 / 3.0), std::pow(lambda_cv, -0.5)));
  MotionPrior still = prior;
  still.psd(1) = 0.0;
  EXPECT_TRUE(std::isinf(PriorTimeConstantSamples(still, dt)));
  EXPECT_EQ(WindowForPrior(still, dt), EstimatorOptions::Window::kMaxDerivedSamples);
}

}  // namespace
}  // namespace internal
}  // namespace cradle
