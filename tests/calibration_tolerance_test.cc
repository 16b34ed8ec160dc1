#include "calibration_tolerance.h"

#include <cmath>
#include <string>
#include <vector>

#include "cradle/evaluation.h"
#include "cradle/log_estimator.h"
#include "cradle/simulator.h"
#include "cradle/window_estimator.h"
#include "estimate_row.h"
#include "gtest/gtest.h"
#include "random.h"
#include "test_util.h"

namespace cradle {
namespace {

using internal::CalibrationSensitivity;
using internal::CalibrationTolerance;
using internal::kStateIndexOfColumn;

constexpr EstimationMode kModes[] = {EstimationMode::kDirect, EstimationMode::kOnline,
                                     EstimationMode::kFixedLag, EstimationMode::kBatch};

// Both angles rolling, clear of the singular configuration: 1 s at 100 Hz.
Scenario Rolling(double theta_std) {
  Scenario s = testing::SubstituteScenario(1.0, theta_std);
  s.theta1_rate.constant = -0.3;
  s.theta2_rate.sines = {{0.4, 0.5, 0.0}};
  return s;
}

StateVector StateOfRow(const StateRow& row) {
  StateVector x = StateVector::Zero();
  for (int c = 0; c < kNumStateColumns; ++c) {
    if (kStateIndexOfColumn[c] >= 0) x(kStateIndexOfColumn[c]) = row.value[c];
  }
  return x;
}

StateTrajectory Estimate(const Model& model, const TactileLog& log, EstimationMode mode) {
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  EXPECT_TRUE(EstimateLog(model, log, mode, EstimatorOptions(), &estimate, &report, &error))
      << error;
  return estimate;
}

// The sensitivity is what the estimator itself does when the geometry or the
// skins' zero changes: estimating again with r_a + eps (or x_rl + eps,
// y_rl + eps), or on readings minus eps (the truth behind readings from a
// skin biased by eps), moves l, l_dot and d by S eps, signs included.
TEST(CalibrationTolerance, SensitivityIsTheEstimatorsOwnResponse) {
  const Scenario scenario = Rolling(1e-4);
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 1, &sim, &error)) << error;
  const double eps = 1e-3;  // m or rad: well inside the linear range
  for (EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kOnline}) {
    const StateTrajectory base = Estimate(scenario.model, sim.log, mode);
    ASSERT_EQ(base.rows.size(), sim.log.samples.size());
    CalibrationTolerance tolerance(scenario.model);
    tolerance.SetOrigin(base.rows[0]);
    for (int parameter = 0; parameter < internal::kCalibrationParameterCount; ++parameter) {
      Model model = scenario.model;
      TactileLog log = sim.log;
      if (parameter == 0) model.arm_radius += eps;
      if (parameter == 1) model.arm_offset(0) += eps;
      if (parameter == 2) model.arm_offset(1) += eps;
      for (TactileSample& s : log.samples) {
        if (parameter == 3) s.theta1 -= eps;
        if (parameter == 4) s.theta2 -= eps;
      }
      const StateTrajectory moved = Estimate(model, log, mode);
      ASSERT_EQ(moved.rows.size(), base.rows.size());
      // Rows past the start, where the estimates have settled.
      for (std::size_t k = 20; k < base.rows.size(); k += 10) {
        const StateVector x = StateOfRow(base.rows[k]);
        CalibrationSensitivity s;
        ASSERT_TRUE(tolerance.Sensitivity(x, &s));
        const StateVector response = (StateOfRow(moved.rows[k]) - x) / eps;
        for (int i : {StateIndex::kTheta, StateIndex::kTheta + 1, StateIndex::kL,
                      StateIndex::kL + 1, StateIndex::kLDot, StateIndex::kLDot + 1,
                      StateIndex::kSlip, StateIndex::kSlip + 1}) {
          EXPECT_NEAR(response(i), s(i, parameter), 0.02 * std::abs(s(i, parameter)) + 2e-3)
              << EstimationModeName(mode) << ", parameter " << parameter << ", row " << k
              << ", state entry " << i;
        }
      }
    }
  }
}

// Tolerances widen the std and leave every estimate as it was; at d's
// origin, the log's first row, they add nothing to d.
TEST(CalibrationTolerance, WidensTheStdOnlyInEveryMode) {
  const Scenario scenario = Rolling(0.005);
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 2, &sim, &error)) << error;
  Model tolerant = scenario.model;
  tolerant.arm_radius_std = 0.002;
  tolerant.arm_offset_std = Eigen::Vector2d(0.005, 0.003);
  tolerant.theta_bias_std = 0.01;
  for (EstimationMode mode : kModes) {
    const StateTrajectory exact = Estimate(scenario.model, sim.log, mode);
    const StateTrajectory widened = Estimate(tolerant, sim.log, mode);
    ASSERT_EQ(exact.rows.size(), widened.rows.size());
    for (std::size_t k = 0; k < exact.rows.size(); ++k) {
      for (int c = 0; c < kNumStateColumns; ++c) {
        ASSERT_EQ(exact.rows[k].value[c], widened.rows[k].value[c])
            << EstimationModeName(mode) << " row " << k << " column " << StateColumnName(c);
        ASSERT_GE(widened.rows[k].std[c], exact.rows[k].std[c]);
      }
      for (int c : {StateColumn::kTheta1, StateColumn::kTheta2}) {
        EXPECT_GE(widened.rows[k].std[c], tolerant.theta_bias_std);
      }
      if (k > 0) {
        // l's bias from 5 mm of offset is millimetres: far above its noise.
        EXPECT_GT(widened.rows[k].std[StateColumn::kL1], exact.rows[k].std[StateColumn::kL1] + 1e-3);
      }
    }
    if (mode != EstimationMode::kDirect) {
      for (int c : {StateColumn::kD1, StateColumn::kD2}) {
        EXPECT_EQ(widened.rows[0].std[c], exact.rows[0].std[c]) << EstimationModeName(mode);
      }
    }
  }
}

// The online API's estimates and covariances carry the tolerances as the
// log estimator's rows do.
TEST(CalibrationTolerance, WindowEstimatorCovarianceIncludesThem) {
  const Scenario scenario = Rolling(0.005);
  SimulationResult sim;
  std::string error;
  ASSERT_TRUE(Simulate(scenario, 3, &sim, &error)) << error;
  Model tolerant = scenario.model;
  tolerant.arm_offset_std = Eigen::Vector2d(0.005, 0.005);
  WindowEstimator exact(scenario.model, EstimatorOptions());
  WindowEstimator widened(tolerant, EstimatorOptions());
  for (const TactileSample& sample : sim.log.samples) {
    ASSERT_TRUE(exact.Update(sample, &error)) << error;
    ASSERT_TRUE(widened.Update(sample, &error)) << error;
    SampleEstimate a, b;
    ASSERT_TRUE(exact.CalculateEstimate(&a));
    ASSERT_TRUE(widened.CalculateEstimate(&b));
    ASSERT_EQ(a.state, b.state);
    const double added = b.covariance(StateIndex::kL, StateIndex::kL) -
                         a.covariance(StateIndex::kL, StateIndex::kL);
    EXPECT_GT(added, 1e-6);  // (1 mm)^2: l moves with x_rl about one for one
    EXPECT_NEAR(b.row.std[StateColumn::kL1], std::sqrt(b.covariance(StateIndex::kL, StateIndex::kL)),
                1e-12);
  }
}

// Monte Carlo over geometries drawn from the tolerances: with them stated,
// l's and p3's std cover the errors (pooled NEES near 1); without, they do
// not. The bias is one draw per run, so the pooled NEES scatters like a
// mean of 60 chi-square(1) draws (std 0.18): [0.5, 1.6] is about three of
// those from 1 on the low side and beyond on the high side.
TEST(CalibrationTolerance, StdCoversGeometryDrawnFromTheTolerances) {
  Scenario scenario = Rolling(0.005);
  Model stated = scenario.model;
  stated.arm_radius_std = 0.002;
  stated.arm_offset_std = Eigen::Vector2d(0.005, 0.005);
  stated.theta_bias_std = 0.005;
  constexpr int kRuns = 60;
  for (EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kOnline}) {
    double nees_stated[2] = {0.0, 0.0}, nees_exact[2] = {0.0, 0.0};
    int count = 0;
    internal::Random random(17);
    for (int run = 1; run <= kRuns; ++run) {
      Scenario truth = scenario;
      truth.model.arm_radius += stated.arm_radius_std * random.Gaussian();
      truth.model.arm_offset(0) += stated.arm_offset_std(0) * random.Gaussian();
      truth.model.arm_offset(1) += stated.arm_offset_std(1) * random.Gaussian();
      const double bias[2] = {stated.theta_bias_std * random.Gaussian(),
                              stated.theta_bias_std * random.Gaussian()};
      SimulationResult sim;
      std::string error;
      ASSERT_TRUE(Simulate(truth, static_cast<unsigned long long>(run), &sim, &error)) << error;
      for (TactileSample& s : sim.log.samples) {
        s.theta1 += bias[0];
        s.theta2 += bias[1];
      }
      const StateTrajectory with = Estimate(stated, sim.log, mode);
      const StateTrajectory without = Estimate(scenario.model, sim.log, mode);
      for (std::size_t k = 0; k < sim.truth.rows.size(); ++k) {
        const int groups[2][2] = {{StateColumn::kL1, StateColumn::kL2},
                                  {StateColumn::kP3x, StateColumn::kP3y}};
        for (int g = 0; g < 2; ++g) {
          for (int c : groups[g]) {
            const double e = with.rows[k].value[c] - sim.truth.rows[k].value[c];
            nees_stated[g] += e * e / (with.rows[k].std[c] * with.rows[k].std[c]);
            nees_exact[g] += e * e / (without.rows[k].std[c] * without.rows[k].std[c]);
          }
        }
        count += 2;
      }
    }
    for (int g = 0; g < 2; ++g) {
      const char* group = g == 0 ? "l" : "p3";
      EXPECT_GT(nees_stated[g] / count, 0.5) << EstimationModeName(mode) << " " << group;
      EXPECT_LT(nees_stated[g] / count, 1.6) << EstimationModeName(mode) << " " << group;
      // The test can tell: without the tolerances the std is far too small.
      EXPECT_GT(nees_exact[g] / count, 4.0) << EstimationModeName(mode) << " " << group;
    }
  }
}

}  // namespace
}  // namespace cradle
