#include "cradle/evaluation.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "test_util.h"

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

// A force file of `rows` rows at 0.1 s steps, every value `value`, every std
// `sigma`.
ForceFile ConstantForces(int rows, double value, double sigma) {
  ForceFile file;
  for (int k = 0; k < rows; ++k) {
    ForceRow row;
    row.t_s = 0.1 * k;
    row.solved = true;
    ContactForceEstimate& e = row.estimate;
    e.forces.normal_force_n.setConstant(value);
    e.forces.friction_force_n.setConstant(value);
    e.forces.required_friction.setConstant(value);
    e.normal_force_std_n.setConstant(sigma);
    e.friction_force_std_n.setConstant(sigma);
    e.required_friction_std.setConstant(sigma);
    file.rows.push_back(row);
  }
  return file;
}

const ErrorMetrics& Named(const std::vector<ErrorMetrics>& metrics, const std::string& name) {
  for (const ErrorMetrics& m : metrics) {
    if (m.name == name) return m;
  }
  ADD_FAILURE() << "no " << name;
  return metrics.front();
}

TEST(EvaluateForces, KnownErrorsAndLeftOutRows) {
  const ForceFile truth = ConstantForces(6, 2.0, 0.0);
  ForceFile estimate = ConstantForces(6, 2.0, 0.5);
  // Errors on N1: +1, -1, +3 in rows 0-2 (2 sigma = 1); F2: +0.5 in row 0.
  estimate.rows[0].estimate.forces.normal_force_n(0) += 1.0;
  estimate.rows[1].estimate.forces.normal_force_n(0) -= 1.0;
  estimate.rows[2].estimate.forces.normal_force_n(0) += 3.0;
  estimate.rows[0].estimate.forces.friction_force_n(1) += 0.5;
  // Rows 3-5 are left out, each for one reason (and its huge error with it).
  estimate.rows[3].solved = false;
  estimate.rows[3].estimate.forces.flags = ContactForceFlag::kSingular;
  estimate.rows[4].estimate.forces.flags = ContactForceFlag::kContact2Opening;
  estimate.rows[4].estimate.forces.normal_force_n(0) = 100.0;
  estimate.rows[5].estimate.required_friction_std(1) = std::numeric_limits<double>::infinity();
  estimate.rows[5].estimate.forces.normal_force_n(0) = 100.0;
  ForceEvaluationReport report;
  std::string error;
  ASSERT_TRUE(EvaluateForces(truth, estimate, &report, &error)) << error;
  EXPECT_EQ(report.rows, 3);
  EXPECT_EQ(report.skipped_singular, 1);
  EXPECT_EQ(report.skipped_opening, 1);
  EXPECT_EQ(report.skipped_non_finite, 1);
  const ErrorMetrics& n1 = Named(report.columns, "N1");
  EXPECT_EQ(n1.count, 3);
  EXPECT_DOUBLE_EQ(n1.rmse, std::sqrt((1.0 + 1.0 + 9.0) / 3.0));
  EXPECT_DOUBLE_EQ(n1.mean_nees, (4.0 + 4.0 + 36.0) / 3.0);
  EXPECT_DOUBLE_EQ(n1.coverage_2sigma, 2.0 / 3.0);
  const ErrorMetrics& n = Named(report.groups, "N");
  EXPECT_EQ(n.count, 6);
  EXPECT_DOUBLE_EQ(n.rmse, std::sqrt(11.0 / 6.0));
  const ErrorMetrics& forces = Named(report.groups, "forces");
  EXPECT_EQ(forces.count, 12);
  EXPECT_DOUBLE_EQ(forces.rmse, std::sqrt((11.0 + 0.25) / 12.0));
  EXPECT_DOUBLE_EQ(forces.coverage_2sigma, 11.0 / 12.0);
  EXPECT_DOUBLE_EQ(Named(report.groups, "mu_required").rmse, 0.0);
  EXPECT_NE(report.Table().find("1 singular, 1 opening, 1 not finite"), std::string::npos)
      << report.Table();
  EXPECT_NE(report.Json().find("\"N1\": {\"count\": 3"), std::string::npos) << report.Json();
}

TEST(EvaluateForces, MismatchedRowsAreAnError) {
  ForceEvaluationReport report;
  std::string error;
  EXPECT_FALSE(EvaluateForces(ConstantForces(3, 1.0, 0.0), ConstantForces(2, 1.0, 0.1), &report,
                              &error));
  EXPECT_NE(error.find("3 rows, the estimate 2"), std::string::npos) << error;
}

SlipEpisode Episode(int contact, double start, double end, double distance = 0.0,
                    double distance_std = 0.0, bool bound = false) {
  SlipEpisode e;
  e.contact = contact;
  e.start_time_s = start;
  e.end_time_s = end;
  e.duration_s = end - start;
  e.distance_m = distance;
  e.distance_std_m = distance_std;
  e.distance_std_is_bound = bound;
  return e;
}

TEST(EvaluateSlipEvents, HitsMissesFalseEpisodesDelaysAndDistances) {
  const std::vector<SlipEpisode> truth = {
      Episode(0, 1.0, 2.0, 0.10),   // hit, late by 0.25 s, split in two: no distance
      Episode(1, 1.0, 3.0, 0.20),   // hit one to one, early by 0.125 s
      Episode(0, 4.0, 5.0, 0.30),   // missed: only contact 2 slides then
      Episode(1, 6.0, 6.1, 0.01),   // too short to score, but excuses an estimate
      Episode(1, 8.0, 9.0, 0.10),   // hit, late by 0.1 s, by an episode that ...
      Episode(1, 9.05, 10.0, 0.10), // ... holds on through the hold: merged onset
  };
  const std::vector<SlipEpisode> estimate = {
      Episode(0, 1.25, 1.5, 0.04, 0.01, true),
      Episode(0, 1.75, 2.5, 0.07, 0.01, false),
      Episode(1, 0.875, 2.5, 0.23, 0.015, false),
      Episode(1, 4.0, 5.0, 0.3),   // false: contact 2 holds then
      Episode(1, 6.05, 6.2, 0.0),  // overlaps the short true episode: not false
      Episode(0, 7.0, 7.5, 0.1),   // false
      Episode(1, 8.1, 10.0, 0.2, 0.01, false),
  };
  SlipEventEvaluationReport report;
  std::string error;
  ASSERT_TRUE(EvaluateSlipEvents(truth, estimate, 30.0, SlipEventEvaluationOptions(), &report,
                                 &error))
      << error;
  EXPECT_EQ(report.true_episodes, 6);
  EXPECT_EQ(report.scored_episodes, 5);
  EXPECT_EQ(report.hits, 4);
  EXPECT_DOUBLE_EQ(report.hit_rate, 4.0 / 5.0);
  EXPECT_EQ(report.estimated_episodes, 7);
  EXPECT_EQ(report.false_episodes, 2);
  EXPECT_DOUBLE_EQ(report.false_per_minute, 4.0);
  ASSERT_EQ(report.onset_delays_s.size(), 3u);
  EXPECT_DOUBLE_EQ(report.onset_delays_s[0], 0.25);
  EXPECT_DOUBLE_EQ(report.onset_delays_s[1], -0.125);
  EXPECT_NEAR(report.onset_delays_s[2], 0.1, 1e-15);
  EXPECT_EQ(report.merged_onsets, 1);
  EXPECT_NEAR(report.onset_delay_median_s, 0.1, 1e-15);
  EXPECT_DOUBLE_EQ(report.onset_delay_max_s, 0.25);
  // Only the second true episode is matched one to one: 0.23 - 0.20, std
  // 0.015 (not a bound).
  ASSERT_EQ(report.distance_errors_m.size(), 1u);
  EXPECT_NEAR(report.distance_rmse_m, 0.03, 1e-15);
  EXPECT_EQ(report.distance_nees_count, 1);
  EXPECT_NEAR(report.distance_mean_nees, 4.0, 1e-12);
  EXPECT_NE(report.Table().find("1 merged"), std::string::npos) << report.Table();
  EXPECT_NE(report.Json().find("\"hits\": 4"), std::string::npos) << report.Json();
}

TEST(EvaluateSlipEvents, AnEarlyEstimateHasAnOnsetOnlyForTheFirstTrueEpisodeItSpans) {
  const std::vector<SlipEpisode> truth = {Episode(0, 1.0, 2.0), Episode(0, 2.1, 3.0)};
  SlipEventEvaluationReport report;
  std::string error;
  ASSERT_TRUE(EvaluateSlipEvents(truth, {Episode(0, 0.5, 3.0)}, 10.0,
                                 SlipEventEvaluationOptions(), &report, &error))
      << error;
  EXPECT_EQ(report.hits, 2);
  ASSERT_EQ(report.onset_delays_s.size(), 1u);
  EXPECT_DOUBLE_EQ(report.onset_delays_s[0], -0.5);
  EXPECT_EQ(report.merged_onsets, 1);
  EXPECT_TRUE(report.distance_errors_m.empty());  // one estimate over two true episodes
}

TEST(EvaluateSlipEvents, MinimumDurationDecidesWhatIsScored) {
  const std::vector<SlipEpisode> truth = {Episode(0, 1.0, 1.3), Episode(0, 2.0, 2.1)};
  SlipEventEvaluationOptions options;
  SlipEventEvaluationReport report;
  std::string error;
  ASSERT_TRUE(EvaluateSlipEvents(truth, {}, 10.0, options, &report, &error)) << error;
  EXPECT_EQ(report.scored_episodes, 1);
  EXPECT_DOUBLE_EQ(report.hit_rate, 0.0);
  EXPECT_TRUE(std::isnan(report.onset_delay_median_s));
  options.min_duration_s = 0.0;
  ASSERT_TRUE(EvaluateSlipEvents(truth, {}, 10.0, options, &report, &error)) << error;
  EXPECT_EQ(report.scored_episodes, 2);
  options.min_duration_s = -1.0;
  EXPECT_FALSE(EvaluateSlipEvents(truth, {}, 10.0, options, &report, &error));
  EXPECT_FALSE(EvaluateSlipEvents(truth, {}, std::nan(""), SlipEventEvaluationOptions(), &report,
                                  &error));
}

}  // namespace
}  // namespace cradle

namespace cradle {
namespace {

// An object of N links: every truth column scored by name, grouped over the
// contacts (joints, hanging links); a hanging link's direction the short
// way round; a column the estimate lacks named.
TEST(EvaluateChainStateFiles, ScoresEveryColumnByName) {
  const std::string dir = testing::ScratchDir();
  const std::string truth = dir + "/truth.csv", estimate = dir + "/estimate.csv";
  testing::WriteText(truth,
                     "t,theta1,theta2,l1,l2,joint1_x,joint1_y,phi3\n"
                     "0,1,2,0.1,0.2,0,0,3.14\n"
                     "0.01,1,2,0.1,0.2,0,0,-3.14\n");
  testing::WriteText(estimate,
                     "t,theta1,theta2,l1,l2,joint1_x,joint1_y,phi3,theta1_std,theta2_std,"
                     "l1_std,l2_std,joint1_x_std,joint1_y_std,phi3_std,flags\n"
                     "0,1.1,2,0.1,0.2,0,0.003,-3.14,0.1,1,1,1,1,0.001,0.01,0\n"
                     "0.01,0.9,2,0.1,0.2,0,0.004,3.14,0.1,1,1,1,1,0.001,0.01,0\n");
  EXPECT_TRUE(IsChainStateFile(truth));
  EXPECT_FALSE(IsChainStateFile(testing::DataPath("sample_truth.csv")));
  EvaluationReport report;
  std::string error;
  ASSERT_TRUE(EvaluateChainStateFiles(truth, estimate, &report, &error)) << error;
  ASSERT_EQ(report.columns.size(), 7u);
  EXPECT_EQ(report.columns[0].name, "theta1");
  EXPECT_NEAR(report.columns[0].rmse, 0.1, 1e-12);
  EXPECT_NEAR(report.columns[0].mean_nees, 1.0, 1e-12);
  ASSERT_EQ(report.groups.size(), 4u);
  EXPECT_EQ(report.groups[0].name, "theta");
  EXPECT_EQ(report.groups[0].count, 4);
  EXPECT_EQ(report.groups[2].name, "joints");
  EXPECT_NEAR(report.groups[2].rmse, std::sqrt((9e-6 + 16e-6) / 4.0), 1e-12);
  EXPECT_NEAR(report.groups[2].mean_nees, (9.0 + 16.0) / 4.0, 1e-9);
  EXPECT_EQ(report.groups[3].name, "phi");
  const double wrapped = 2.0 * 3.14159265358979323846 - 6.28;
  EXPECT_NEAR(report.groups[3].rmse, wrapped, 1e-12);

  testing::WriteText(estimate, "t,theta1,theta2,l1,l2,joint1_x,joint1_y\n0,1,2,0.1,0.2,0,0\n"
                               "0.01,1,2,0.1,0.2,0,0\n");
  EXPECT_FALSE(EvaluateChainStateFiles(truth, estimate, &report, &error));
  EXPECT_EQ(error, estimate + ": missing column 'phi3' that " + truth + " has");
  testing::WriteText(estimate, "t,theta1,theta2,l1,l2,joint1_x,joint1_y,phi3\n0,1,2,0.1,0.2,0,0,x\n"
                               "0.01,1,2,0.1,0.2,0,0,0\n");
  EXPECT_FALSE(EvaluateChainStateFiles(truth, estimate, &report, &error));
  EXPECT_EQ(error.rfind(estimate + ":2: column 'phi3' (8): ", 0), 0u) << error;
  testing::WriteText(estimate, "t,theta1,theta2,l1,l2,joint1_x,joint1_y,phi3\n0,1,2,0.1,0.2,0,0,0\n");
  EXPECT_FALSE(EvaluateChainStateFiles(truth, estimate, &report, &error));
  EXPECT_NE(error.find("the truth has 2 rows, the estimate 1"), std::string::npos) << error;
}

}  // namespace
}  // namespace cradle
