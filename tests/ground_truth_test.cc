#include "cradle/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "cradle/force_file.h"
#include "chain_scenario_util.h"
#include "cradle/kinematics.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a(0) * b(1) - a(1) * b(0);
}

// data/slipping.yaml's motion agrees with its friction: a contact slides
// (true |d_i'| > v) where the true forces need more friction than it has,
// and holds where they do not, but for a row at each crossing and the row
// where the rates reverse. Its masses are known exactly, as simulated.
TEST(GroundTruth, TheSlippingScenarioSlidesWhereItsFrictionCannotHold) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("slipping.yaml", &scenario);
  const Model& model = scenario.model;
  EXPECT_EQ(model.object.link_masses_std_kg, Eigen::Vector2d::Zero());
  EXPECT_EQ(model.object.centers_of_mass_std_m, Eigen::Vector2d::Zero());
  const std::vector<ForceRow> rows = TrueForceRows(model, sim.truth);
  const int columns[2] = {StateColumn::kD1Dot, StateColumn::kD2Dot};
  for (int i = 0; i < 2; ++i) {
    int slides = 0, disagree = 0, run = 0, longest_run = 0;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const bool slide =
          std::abs(sim.truth.rows[k].value[columns[i]]) > model.slip_speed_threshold_mps;
      const bool exceeded = rows[k].estimate.slip_probability(i) == 1.0;
      slides += slide;
      run = slide != exceeded ? run + 1 : 0;
      disagree += slide != exceeded;
      longest_run = std::max(longest_run, run);
    }
    EXPECT_GT(slides, static_cast<int>(rows.size()) / 2) << "contact " << i + 1;
    EXPECT_LE(longest_run, 1) << "contact " << i + 1;
    EXPECT_LE(disagree, 8) << "contact " << i + 1;  // 4 crossings each way, 2 reversals
  }
}

// The true forces hold each link in equilibrium: the sum of both links'
// force balances (J cancels) and each link's moment balance about joint 3,
// written out here from the free-body diagrams, not from the solver.
TEST(GroundTruth, TrueForcesBalanceEveryLinkOfTheSlippingScenario) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("slipping.yaml", &scenario);
  const Model& model = scenario.model;
  ASSERT_TRUE(model.has_object);
  const std::vector<ForceRow> rows = TrueForceRows(model, sim.truth);
  ASSERT_EQ(rows.size(), sim.truth.rows.size());
  const Eigen::Vector2d g = model.object.gravity_mps2;
  const Eigen::Vector2d m = model.object.link_masses_kg;
  const Eigen::Vector2d q = model.object.ResolvedCentersOfMass(model.contact_geometry());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const StateRow& truth = sim.truth.rows[k];
    const ForceRow& row = rows[k];
    ASSERT_TRUE(row.solved) << k;
    EXPECT_EQ(row.t_s, truth.t);
    const double t1 = truth.value[StateColumn::kTheta1], t2 = truth.value[StateColumn::kTheta2];
    const Eigen::Vector2d n1(std::cos(t1), std::sin(t1)), n2(std::cos(t2), std::sin(t2));
    const Eigen::Vector2d u1(-std::sin(t1), std::cos(t1)), u2(std::sin(t2), -std::cos(t2));
    const double l1 = truth.value[StateColumn::kL1], l2 = truth.value[StateColumn::kL2];
    const Eigen::Vector2d N = row.estimate.forces.normal_force_n;
    const Eigen::Vector2d F = row.estimate.forces.friction_force_n;
    const Eigen::Vector2d net = N(0) * n1 + F(0) * u1 + N(1) * n2 + F(1) * u2 + (m(0) + m(1)) * g;
    EXPECT_NEAR(net.norm(), 0.0, 1e-9) << k;
    EXPECT_NEAR(Cross(-l1 * u1, N(0) * n1) + Cross(-q(0) * u1, m(0) * g), 0.0, 1e-9) << k;
    EXPECT_NEAR(Cross(-l2 * u2, N(1) * n2) + Cross(-q(1) * u2, m(1) * g), 0.0, 1e-9) << k;
    for (int i = 0; i < 2; ++i) {
      EXPECT_GT(N(i), 0.0);
      EXPECT_NEAR(row.estimate.forces.required_friction(i), std::abs(F(i)) / N(i), 1e-12);
      EXPECT_EQ(row.estimate.normal_force_std_n(i), 0.0);
      EXPECT_EQ(row.estimate.friction_force_std_n(i), 0.0);
      EXPECT_EQ(row.estimate.required_friction_std(i), 0.0);
      // Known exactly: the friction is exceeded or it is not.
      const bool exceeded =
          row.estimate.forces.required_friction(i) > model.object.friction_coefficients(i);
      EXPECT_EQ(row.estimate.slip_probability(i), exceeded ? 1.0 : 0.0) << k;
    }
  }
}

StateTrajectory RatesTrajectory(const std::vector<double>& d1_dot,
                                const std::vector<double>& d2_dot) {
  StateTrajectory truth;
  for (std::size_t k = 0; k < d1_dot.size(); ++k) {
    StateRow row;
    row.t = 0.1 * static_cast<double>(k);
    row.value.fill(0.0);
    row.value[StateColumn::kD1Dot] = d1_dot[k];
    row.value[StateColumn::kD2Dot] = d2_dot[k];
    row.value[StateColumn::kD1] = static_cast<double>(k * k);  // any d: distances from it
    row.value[StateColumn::kD2] = -static_cast<double>(k);
    truth.rows.push_back(row);
  }
  return truth;
}

TEST(GroundTruth, EpisodesAreTheMaximalRunsAboveTheThreshold) {
  Model model;
  model.slip_speed_threshold_mps = 0.01;
  // Contact 1: rows 1-2 above (the 0.01 at row 3 is not: strictly above),
  // rows 5-6 to the end. Contact 2: row 3 alone, negative.
  const StateTrajectory truth = RatesTrajectory({0.0, 0.02, -0.05, 0.01, 0.0, 0.03, 0.04},
                                                {0.0, 0.0, 0.0, -0.02, 0.0, 0.0, 0.0});
  const std::vector<SlipEpisode> episodes = TrueSlipEpisodes(model, truth);
  ASSERT_EQ(episodes.size(), 3u);
  // In the order they end.
  EXPECT_EQ(episodes[0].contact, 0);
  EXPECT_EQ(episodes[0].start_row, 1u);
  EXPECT_EQ(episodes[0].end_row, 2u);
  EXPECT_DOUBLE_EQ(episodes[0].start_time_s, 0.1);
  EXPECT_DOUBLE_EQ(episodes[0].duration_s, 0.2 - 0.1);
  EXPECT_DOUBLE_EQ(episodes[0].peak_slip_rate_mps, -0.05);
  EXPECT_DOUBLE_EQ(episodes[0].distance_m, 4.0 - 1.0);
  EXPECT_FALSE(episodes[0].open_at_end);
  EXPECT_EQ(episodes[1].contact, 1);
  EXPECT_EQ(episodes[1].start_row, 3u);
  EXPECT_EQ(episodes[1].end_row, 3u);
  EXPECT_DOUBLE_EQ(episodes[1].duration_s, 0.0);
  EXPECT_DOUBLE_EQ(episodes[1].distance_m, 0.0);
  EXPECT_EQ(episodes[2].contact, 0);
  EXPECT_EQ(episodes[2].start_row, 5u);
  EXPECT_EQ(episodes[2].end_row, 6u);
  EXPECT_DOUBLE_EQ(episodes[2].distance_m, 36.0 - 25.0);
  EXPECT_TRUE(episodes[2].open_at_end);
  for (const SlipEpisode& e : episodes) {
    EXPECT_EQ(e.distance_std_m, 0.0);
    EXPECT_FALSE(e.distance_std_is_bound);
  }
}

TEST(GroundTruth, ForcesNeedAnObjectAndNothingIsWrittenWithout) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("sample.yaml", &scenario);
  ASSERT_FALSE(scenario.model.has_object);
  const std::string dir = testing::ScratchDir();
  GroundTruthPaths extra;
  extra.forces = dir + "/forces.csv";
  std::string error;
  EXPECT_FALSE(
      WriteSimulation(scenario.model, sim, dir + "/truth.csv", dir + "/log.csv", extra, &error));
  EXPECT_NE(error.find("object"), std::string::npos) << error;
  EXPECT_FALSE(testing::FileExists(dir + "/truth.csv"));
  EXPECT_FALSE(testing::FileExists(dir + "/forces.csv"));
}

TEST(GroundTruth, WrittenFilesReadBackAsComputed) {
  Scenario scenario;
  const SimulationResult sim = testing::SimulateBundled("slipping.yaml", &scenario);
  const std::string dir = testing::ScratchDir();
  GroundTruthPaths extra{dir + "/forces.csv", dir + "/events.csv"};
  std::string error;
  ASSERT_TRUE(
      WriteSimulation(scenario.model, sim, dir + "/truth.csv", dir + "/log.csv", extra, &error))
      << error;
  ForceFile forces;
  ASSERT_TRUE(ReadForceFile(dir + "/forces.csv", &forces, &error)) << error;
  const std::vector<ForceRow> expected = TrueForceRows(scenario.model, sim.truth);
  ASSERT_EQ(forces.rows.size(), expected.size());
  EXPECT_TRUE(forces.has_slip_probability);
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_EQ(forces.rows[k].estimate.forces.normal_force_n,
              expected[k].estimate.forces.normal_force_n);
    EXPECT_EQ(forces.rows[k].estimate.forces.flags, expected[k].estimate.forces.flags);
  }
  std::vector<SlipEpisode> events;
  ASSERT_TRUE(ReadSlipEpisodeFile(dir + "/events.csv", &events, &error)) << error;
  const std::vector<SlipEpisode> expected_events = TrueSlipEpisodes(scenario.model, sim.truth);
  ASSERT_EQ(events.size(), expected_events.size());
  ASSERT_FALSE(events.empty());  // the scenario slides
  for (std::size_t k = 0; k < events.size(); ++k) {
    EXPECT_EQ(events[k].contact, expected_events[k].contact);
    EXPECT_EQ(events[k].start_time_s, expected_events[k].start_time_s);
    EXPECT_EQ(events[k].distance_m, expected_events[k].distance_m);
  }
}

// The person (an object on two arms): its true forces are those of its
// truth rows (every std 0), its episodes those of its contacts' columns as
// the paper's object's would be, and the files are written all or none.
TEST(GroundTruth, ThePersonsForcesAndEpisodesAreOfItsTruth) {
  const Scenario scenario =
      testing::ChainScenarioWithNoise("person.yaml", testing::kBundledChainNoise);
  const ChainSimulationResult result = testing::SimulatedChain(scenario, 11);
  const std::vector<ForceRow> forces = TrueChainForceRows(scenario.model, result);
  ASSERT_EQ(forces.size(), result.t.size());
  const StateLayout& layout = result.layout;
  for (std::size_t k = 0; k < forces.size(); k += 50) {
    ASSERT_TRUE(forces[k].solved) << k;
    StateVector x = StateVector::Zero();
    x(StateIndex::kTheta) = result.truth[k][layout.theta_column(0)];
    x(StateIndex::kTheta + 1) = result.truth[k][layout.theta_column(1)];
    x(StateIndex::kL) = result.truth[k][layout.l_column(0)];
    x(StateIndex::kL + 1) = result.truth[k][layout.l_column(1)];
    const ForceRow direct = ComputeChainForceRow(scenario.model, result.t[k], x, StateMatrix::Zero());
    EXPECT_EQ(forces[k].estimate.forces.normal_force_n, direct.estimate.forces.normal_force_n);
    EXPECT_EQ(forces[k].estimate.forces.friction_force_n, direct.estimate.forces.friction_force_n);
    EXPECT_EQ(forces[k].estimate.normal_force_std_n, Eigen::Vector2d::Zero());
  }
  // The episodes: the maximal runs of |d_k'| above the threshold.
  const std::vector<SlipEpisode> episodes = TrueChainSlipEpisodes(scenario.model, result);
  ASSERT_FALSE(episodes.empty());
  const double v = scenario.model.slip_speed_threshold_mps;
  for (const SlipEpisode& e : episodes) {
    for (std::size_t k = e.start_row; k <= e.end_row; ++k) {
      EXPECT_GT(std::abs(result.truth[k][layout.d_dot_column(e.contact)]), v);
    }
    if (e.start_row > 0) {
      EXPECT_LE(std::abs(result.truth[e.start_row - 1][layout.d_dot_column(e.contact)]), v);
    }
  }
  // Three arms have neither file; the refusal writes nothing.
  const Scenario arms = testing::ChainScenarioWithNoise("three_arms.yaml", testing::kBundledChainNoise);
  GroundTruthPaths extra;
  extra.events = testing::ScratchDir() + "/events.csv";
  std::string error;
  EXPECT_FALSE(CanWriteChainGroundTruth(arms.model, extra, &error));
  EXPECT_NE(error.find("this one rests on 3"), std::string::npos) << error;
  const std::string truth = testing::ScratchDir() + "/truth.csv";
  EXPECT_FALSE(WriteChainSimulation(arms.model, testing::SimulatedChain(arms, 5), truth,
                                    testing::ScratchDir() + "/log.csv", extra, &error));
  EXPECT_FALSE(testing::FileExists(truth));
  EXPECT_FALSE(testing::FileExists(extra.events));
  EXPECT_TRUE(TrueChainForceRows(arms.model, testing::SimulatedChain(arms, 5)).empty());
}

}  // namespace
}  // namespace cradle
