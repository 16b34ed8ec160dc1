#include "cradle/direct_estimator.h"

#include <cmath>

#include "cradle/kinematics.h"
#include "estimators/direct_estimator_internal.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

Model LoadBundledModel(const std::string& name) {
  Model model;
  std::string error;
  EXPECT_TRUE(LoadModel(testing::DataPath(name), &model, &error)) << error;
  return model;
}

TEST(DirectEstimator, EqualsEquation11OnTheMeasuredAngles) {
  for (const char* name : {"sample.yaml", "sample_async.yaml"}) {
    const SimulationResult sim = testing::SimulateBundled(name);
    const Model model = LoadBundledModel(name);
    StateTrajectory estimate;
    std::string error;
    ASSERT_TRUE(EstimateDirect(model, sim.log, &estimate, &error)) << error;
    ASSERT_EQ(estimate.rows.size(), sim.log.samples.size());
    int compared = 0;
    for (std::size_t k = 0; k < estimate.rows.size(); ++k) {
      const TactileSample& s = sim.log.samples[k];
      const StateRow& row = estimate.rows[k];
      for (int c = 0; c < kNumStateColumns; ++c) {
        ASSERT_TRUE(std::isfinite(row.value[c]) && std::isfinite(row.std[c])) << name << " " << k;
      }
      // Each angle is a reading of its sensor, this row's when it has one.
      if (s.has_theta1()) {
        EXPECT_EQ(row.value[StateColumn::kTheta1], s.theta1);
      }
      if (s.has_theta2()) {
        EXPECT_EQ(row.value[StateColumn::kTheta2], s.theta2);
      }
      if (row.flags & StateFlag::kSingular) continue;
      const Eigen::Vector2d offset = s.has_arm_offset() ? s.arm_offset : model.arm_offset;
      Eigen::Vector2d l;
      ASSERT_TRUE(SolveLinkLengths(row.value[StateColumn::kTheta1], row.value[StateColumn::kTheta2], model.arm_radius,
                                   offset, model.min_abs_sin, &l, &error));
      EXPECT_NEAR(row.value[StateColumn::kL1], l(0), 1e-15);
      EXPECT_NEAR(row.value[StateColumn::kL2], l(1), 1e-15);
      ++compared;
    }
    EXPECT_GT(compared, 200) << name;
  }
}

TEST(DirectEstimator, NoiselessLogGivesTheTruthBack) {
  const SimulationResult sim = testing::SimulateBundled("paper_velocity.yaml");
  const Model model = LoadBundledModel("paper_velocity.yaml");
  StateTrajectory estimate;
  std::string error;
  ASSERT_TRUE(EstimateDirect(model, sim.log, &estimate, &error)) << error;
  for (std::size_t k = 0; k < estimate.rows.size(); ++k) {
    const auto& v = estimate.rows[k].value;
    const auto& truth = sim.truth.rows[k].value;
    for (int c : {StateColumn::kTheta1, StateColumn::kTheta2, StateColumn::kL1, StateColumn::kL2, StateColumn::kD1, StateColumn::kD2, StateColumn::kP3x, StateColumn::kP3y}) {
      EXPECT_NEAR(v[c], truth[c], 1e-13) << StateColumnName(c) << " row " << k;
    }
    // A backward difference of the Euler path gives the previous step's rate:
    // |error| = |theta_ddot| dt = 1.5 * 0.01 rad/s at most.
    EXPECT_NEAR(v[StateColumn::kTheta1Dot], truth[StateColumn::kTheta1Dot], 0.015 + 1e-12);
    EXPECT_NEAR(v[StateColumn::kTheta2Dot], truth[StateColumn::kTheta2Dot], 0.010 + 1e-12);
    EXPECT_EQ(estimate.rows[k].flags, 0u);
  }
}

TEST(DirectEstimator, StdIsTheFirstOrderPropagationOfTheSensorNoise) {
  const SimulationResult sim = testing::SimulateBundled("paper_case3.yaml");
  Model model = LoadBundledModel("paper_case3.yaml");
  model.theta_std = 0.01;
  StateTrajectory estimate;
  std::string error;
  ASSERT_TRUE(EstimateDirect(model, sim.log, &estimate, &error)) << error;
  const std::size_t k = 40;
  const TactileSample& s = sim.log.samples[k];
  const StateRow& row = estimate.rows[k];
  const double dt = s.t - sim.log.samples[k - 1].t;
  EXPECT_DOUBLE_EQ(row.std[StateColumn::kTheta1], 0.01);
  EXPECT_NEAR(row.std[StateColumn::kTheta1Dot], 0.01 * std::sqrt(2.0) / dt, 1e-9);
  // l depends on this row's two readings only: compare with central differences.
  const double h = 1e-6;
  Eigen::Vector2d l_plus, l_minus, l_jacobian_1, l_jacobian_2;
  SolveLinkLengths(s.theta1 + h, s.theta2, model.arm_radius, model.arm_offset, 0.01, &l_plus, &error);
  SolveLinkLengths(s.theta1 - h, s.theta2, model.arm_radius, model.arm_offset, 0.01, &l_minus, &error);
  l_jacobian_1 = (l_plus - l_minus) / (2 * h);
  SolveLinkLengths(s.theta1, s.theta2 + h, model.arm_radius, model.arm_offset, 0.01, &l_plus, &error);
  SolveLinkLengths(s.theta1, s.theta2 - h, model.arm_radius, model.arm_offset, 0.01, &l_minus, &error);
  l_jacobian_2 = (l_plus - l_minus) / (2 * h);
  for (int i = 0; i < 2; ++i) {
    const double expected = 0.01 * std::hypot(l_jacobian_1(i), l_jacobian_2(i));
    EXPECT_NEAR(row.std[StateColumn::kL1 + i], expected, 1e-8 * expected);
  }
  // The slip at the first row is exactly zero, and so is its std.
  EXPECT_EQ(estimate.rows[0].value[StateColumn::kD1], 0.0);
  EXPECT_EQ(estimate.rows[0].std[StateColumn::kD1], 0.0);
  EXPECT_GT(estimate.rows[k].std[StateColumn::kD1], 0.0);
}

TEST(DirectEstimator, MissingReadingsHoldTheLastOneAndAreFlagged) {
  SimulationResult sim = testing::SimulateBundled("paper_case3.yaml");
  sim.log.samples[10].theta1 = std::nan("");
  sim.log.samples[11].theta1 = std::nan("");
  sim.log.samples[0].theta2 = std::nan("");
  StateTrajectory estimate;
  std::string error;
  ASSERT_TRUE(EstimateDirect(LoadBundledModel("paper_case3.yaml"), sim.log, &estimate, &error))
      << error;
  EXPECT_EQ(estimate.rows[11].value[StateColumn::kTheta1], sim.log.samples[9].theta1);
  EXPECT_EQ(estimate.rows[11].flags, StateFlag::kTheta1Missing);
  EXPECT_EQ(estimate.rows[0].value[StateColumn::kTheta2], sim.log.samples[1].theta2);
  EXPECT_EQ(estimate.rows[0].flags, StateFlag::kTheta2Missing);
  // The rate after the gap spans the gap: (theta_12 - theta_9) / (t_12 - t_9).
  const double expected = (sim.log.samples[12].theta1 - sim.log.samples[9].theta1) /
                          (sim.log.samples[12].t - sim.log.samples[9].t);
  EXPECT_NEAR(estimate.rows[12].value[StateColumn::kTheta1Dot], expected, 1e-12);
}

// Rows are solved in pieces on several threads, each piece starting from the
// readings and offsets before it. Every piece size and thread count must give
// the one-piece result, on a log whose readings and arm offsets alternate
// between rows (so most piece boundaries fall on a missing reading), with
// gaps and a singular stretch.
TEST(DirectEstimator, PiecesAndThreadsGiveTheOnePieceResult) {
  SimulationResult sim = testing::SimulateBundled("sample_async.yaml");
  const Model model = LoadBundledModel("sample_async.yaml");
  std::vector<TactileSample>& samples = sim.log.samples;
  for (std::size_t k = 200; k < 230; ++k) samples[k].theta1 = std::nan("");
  for (std::size_t k = 300; k < 320; ++k) samples[k].arm_offset.setConstant(std::nan(""));
  for (std::size_t k = 400; k < 410; ++k) samples[k].theta2 = samples[k].theta1;  // singular
  const std::size_t n = samples.size();
  StateTrajectory whole;
  std::string error;
  ASSERT_TRUE(internal::EstimateDirect(model, sim.log, 1, n, &whole, &error)) << error;
  int singular = 0;
  for (const StateRow& row : whole.rows) singular += (row.flags & StateFlag::kSingular) ? 1 : 0;
  ASSERT_GT(singular, 0);
  for (const std::size_t piece : {std::size_t{1}, std::size_t{7}, std::size_t{100}}) {
    for (const int threads : {1, 3}) {
      StateTrajectory pieces;
      ASSERT_TRUE(internal::EstimateDirect(model, sim.log, threads, piece, &pieces, &error))
          << error;
      ASSERT_EQ(pieces.rows.size(), n);
      for (std::size_t k = 0; k < n; ++k) {
        const std::string where =
            "row " + std::to_string(k) + ", pieces of " + std::to_string(piece) + ", " +
            std::to_string(threads) + " threads";
        ASSERT_EQ(pieces.rows[k].t, whole.rows[k].t) << where;
        ASSERT_EQ(pieces.rows[k].value, whole.rows[k].value) << where;
        ASSERT_EQ(pieces.rows[k].std, whole.rows[k].std) << where;
        ASSERT_EQ(pieces.rows[k].flags, whole.rows[k].flags) << where;
      }
    }
  }
}

TEST(DirectEstimator, SingularRowsAreFlaggedAndHeldFinite) {
  SimulationResult sim = testing::SimulateBundled("paper_case3.yaml");
  // Rows 20-22 (and the first row) read parallel links.
  for (std::size_t k : {0, 20, 21, 22}) sim.log.samples[k].theta2 = sim.log.samples[k].theta1;
  StateTrajectory estimate;
  std::string error;
  ASSERT_TRUE(EstimateDirect(LoadBundledModel("paper_case3.yaml"), sim.log, &estimate, &error))
      << error;
  for (std::size_t k : {0, 20, 21, 22}) {
    EXPECT_TRUE(estimate.rows[k].flags & StateFlag::kSingular) << k;
    for (int c = 0; c < kNumStateColumns; ++c) {
      EXPECT_TRUE(std::isfinite(estimate.rows[k].value[c])) << k;
    }
  }
  EXPECT_EQ(estimate.rows[21].value[StateColumn::kL1], estimate.rows[19].value[StateColumn::kL1]);
  EXPECT_EQ(estimate.rows[0].value[StateColumn::kL1], estimate.rows[1].value[StateColumn::kL1]);
  EXPECT_EQ(estimate.rows[23].flags, 0u);
}

TEST(DirectEstimator, RefusesLogsItCannotSolve) {
  const Model model = LoadBundledModel("paper_case3.yaml");
  TactileLog log;
  log.samples.resize(3);
  for (int k = 0; k < 3; ++k) {
    log.samples[k].t = 0.1 * k;
    log.samples[k].theta1 = 2.3;
    log.samples[k].theta2 = k == 0 ? 0.8 : std::nan("");
  }
  StateTrajectory estimate;
  std::string error;
  EXPECT_FALSE(EstimateDirect(model, log, &estimate, &error));
  EXPECT_NE(error.find("fewer than two theta2 readings"), std::string::npos) << error;
  for (auto& s : log.samples) s.theta2 = s.theta1 + 3.14159265358979;
  EXPECT_FALSE(EstimateDirect(model, log, &estimate, &error));
  EXPECT_NE(error.find("singular geometry in every row"), std::string::npos) << error;
}

}  // namespace
}  // namespace cradle
