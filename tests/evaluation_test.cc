#include "cradle/evaluation.h"

#include <cmath>

#include "gtest/gtest.h"

namespace cradle {
namespace {

StateTrajectory Constant(int rows, double value, double std_value) {
  StateTrajectory trajectory;
  trajectory.has_std = std_value > 0.0;
  for (int k = 0; k < rows; ++k) {
    StateRow row;
    row.t = 0.1 * k;
    row.value.fill(value);
    row.std.fill(std_value);
    trajectory.rows.push_back(row);
  }
  return trajectory;
}

const ErrorMetrics& Group(const EvaluationReport& report, const std::string& name) {
  for (const ErrorMetrics& m : report.groups) {
    if (m.name == name) return m;
  }
  ADD_FAILURE() << "no group " << name;
  return report.groups.front();
}

TEST(Evaluation, RmseNeesAndCoverageOfKnownErrors) {
  const StateTrajectory truth = Constant(4, 1.0, 0.0);
  StateTrajectory estimate = Constant(4, 1.0, 0.5);
  // Errors on l1: +1, -1, +1, -1 (inside 2 sigma = 1.0); on l2: 0, 0, 3, 0.
  for (int k = 0; k < 4; ++k) estimate.rows[k].value[StateColumn::kL1] += (k % 2 == 0 ? 1.0 : -1.0);
  estimate.rows[2].value[StateColumn::kL2] += 3.0;
  EvaluationReport report;
  std::string error;
  ASSERT_TRUE(Evaluate(truth, estimate, &report, &error)) << error;
  EXPECT_DOUBLE_EQ(report.columns[StateColumn::kL1].rmse, 1.0);
  EXPECT_DOUBLE_EQ(report.columns[StateColumn::kL2].rmse, 1.5);
  const ErrorMetrics& l = Group(report, "l");
  EXPECT_EQ(l.count, 8);
  EXPECT_DOUBLE_EQ(l.rmse, std::sqrt((4.0 + 9.0) / 8.0));
  EXPECT_DOUBLE_EQ(l.mean_nees, (4 * 4.0 + 36.0) / 8.0);
  EXPECT_DOUBLE_EQ(l.coverage_2sigma, 7.0 / 8.0);
  EXPECT_DOUBLE_EQ(Group(report, "p3").rmse, 0.0);
  EXPECT_NE(report.Table().find("l_dot"), std::string::npos);
  EXPECT_NE(report.Json().find("\"l\": {\"count\": 8"), std::string::npos) << report.Json();
}

TEST(Evaluation, CountsNonFiniteEstimatesAsFailures) {
  const StateTrajectory truth = Constant(3, 1.0, 0.0);
  StateTrajectory estimate = Constant(3, 1.0, 0.1);
  estimate.rows[1].value[StateColumn::kD1] = std::nan("");
  EvaluationReport report;
  std::string error;
  ASSERT_TRUE(Evaluate(truth, estimate, &report, &error)) << error;
  EXPECT_EQ(report.columns[StateColumn::kD1].non_finite, 1);
  EXPECT_EQ(report.columns[StateColumn::kD1].count, 2);
  EXPECT_EQ(Group(report, "d").non_finite, 1);
}

TEST(Evaluation, MismatchedRowsAreAnError) {
  const StateTrajectory truth = Constant(3, 1.0, 0.0);
  EvaluationReport report;
  std::string error;
  EXPECT_FALSE(Evaluate(truth, Constant(2, 1.0, 0.1), &report, &error));
  EXPECT_NE(error.find("3 rows, the estimate 2"), std::string::npos) << error;
  StateTrajectory shifted = Constant(3, 1.0, 0.1);
  shifted.rows[2].t += 0.001;
  EXPECT_FALSE(Evaluate(truth, shifted, &report, &error));
  EXPECT_NE(error.find("data row 3"), std::string::npos) << error;
}

}  // namespace
}  // namespace cradle
