// SimulateChain (cradle/simulator.h): an object of N links on M arms.
#include <cmath>
#include <string>
#include <vector>

#include "cradle/simulator.h"
#include "gtest/gtest.h"
#include "model/chain_geometry.h"
#include "test_util.h"

namespace cradle {
namespace {

using internal::ChainGeometry;

constexpr double kPi = 3.14159265358979323846;

Scenario Load(const std::string& name) {
  Scenario scenario;
  std::string error;
  EXPECT_TRUE(LoadScenario(testing::DataPath(name), &scenario, &error)) << error;
  return scenario;
}

// A bundled scenario's text with `from` replaced by `to`, parsed.
bool Edited(const std::string& name, const std::string& from, const std::string& to,
            Scenario* scenario, std::string* error) {
  std::string text = testing::ReadText(testing::DataPath(name));
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return ParseScenarioText(text, name, scenario, error);
}

ChainSimulationResult Simulated(const Scenario& scenario, unsigned long long seed) {
  ChainSimulationResult result;
  std::string error;
  EXPECT_TRUE(SimulateChain(scenario, seed, &result, &error)) << error;
  return result;
}

// Every row of the truth against the chain's geometry, computed here from
// the truth's own columns: the closures (eq. 11 per pair) and their rates
// (eq. 17), each contact's tangency to its arm, and the joints.
void ExpectTruthCloses(const Scenario& scenario, const ChainSimulationResult& result) {
  const ChainGeometry geometry = internal::ChainGeometryOfModel(scenario.model);
  const StateLayout& layout = result.layout;
  const int m = layout.contacts();
  ASSERT_FALSE(result.truth.empty());
  double worst_position = 0.0, worst_rate = 0.0, worst_tangency = 0.0, worst_joint = 0.0;
  for (const std::vector<double>& row : result.truth) {
    ASSERT_EQ(static_cast<int>(row.size()), layout.columns());
    std::vector<double> theta(m), l(m), hanging;
    std::vector<internal::ContactMotion<double>> motion(m);
    for (int k = 0; k < m; ++k) {
      theta[k] = row[layout.theta_column(k)];
      l[k] = row[layout.l_column(k)];
      motion[k] = {theta[k], row[layout.theta_dot_column(k)], l[k], row[layout.l_dot_column(k)]};
    }
    for (std::size_t i = 0; i < layout.hanging_links().size(); ++i) {
      hanging.push_back(row[layout.hanging_angle_column(static_cast<int>(i))]);
    }
    double residual[internal::kMaxClosureRows];
    for (int k = 0; k + 1 < m; ++k) {
      const int rows =
          internal::ClosureResidual<double>(geometry, k, theta.data(), l.data(), nullptr, residual);
      for (int r = 0; r < rows; ++r) worst_position = std::max(worst_position, std::abs(residual[r]));
      internal::ClosureRateResidual<double>(geometry, k, motion[k], motion[k + 1], residual);
      for (int r = 0; r < rows; ++r) worst_rate = std::max(worst_rate, std::abs(residual[r]));
    }
    internal::ChainConfiguration<double> configuration;
    configuration.link_angles = internal::LinkAngles(geometry, theta.data(), hanging.data());
    for (int j = 0; j + 1 < geometry.links(); ++j) {
      configuration.joints.emplace_back(row[layout.joint_x_column(j)],
                                        row[layout.joint_y_column(j)]);
    }
    // The joints: each link between two of them has its length.
    for (int j = 1; j + 1 < geometry.links(); ++j) {
      worst_joint = std::max(worst_joint, std::abs((configuration.joints[j] -
                                                    configuration.joints[j - 1]).norm() -
                                                   geometry.link_lengths_m[j]));
    }
    for (int k = 0; k < m; ++k) {
      worst_tangency =
          std::max(worst_tangency, std::abs(internal::Tangency(geometry, k, configuration)));
    }
  }
  EXPECT_LT(worst_position, 1e-9);
  EXPECT_LT(worst_rate, 1e-9);
  EXPECT_LT(worst_tangency, 1e-9);
  EXPECT_LT(worst_joint, 1e-9);
}

TEST(ChainSimulator, ThePersonsTruthClosesAtEveryRow) {
  const Scenario scenario = Load("person.yaml");
  const ChainSimulationResult result = Simulated(scenario, scenario.seed);
  EXPECT_EQ(result.t.size(), 501u);
  EXPECT_EQ(result.layout.Header(false, false),
            "t,theta1,theta2,l1,l2,theta1_dot,theta2_dot,l1_dot,l2_dot,d1,d2,d1_dot,d2_dot,"
            "joint1_x,joint1_y,joint2_x,joint2_y,joint3_x,joint3_y,phi1,phi4");
  ExpectTruthCloses(scenario, result);
}

TEST(ChainSimulator, ThreeArmsTruthClosesAndTheDependentAngleFollows) {
  const Scenario scenario = Load("three_arms.yaml");
  ASSERT_EQ(scenario.chain.driven, (std::vector<bool>{true, false, true}));
  const ChainSimulationResult result = Simulated(scenario, scenario.seed);
  ExpectTruthCloses(scenario, result);
  // theta2 is not driven: it moves with the others (from closure), and
  // starts at the initial_theta entry only approximately.
  const int theta2 = result.layout.theta_column(1);
  EXPECT_NE(result.truth.front()[theta2], scenario.chain.initial_theta[1]);
  EXPECT_NEAR(result.truth.front()[theta2], scenario.chain.initial_theta[1], 0.05);
  double range = 0.0;
  for (const auto& row : result.truth) {
    range = std::max(range, std::abs(row[theta2] - result.truth.front()[theta2]));
  }
  EXPECT_GT(range, 0.05);
}

TEST(ChainSimulator, RatesAreTheDerivativesOfTheValues) {
  for (const char* name : {"person.yaml", "three_arms.yaml"}) {
    const Scenario scenario = Load(name);
    const ChainSimulationResult result = Simulated(scenario, scenario.seed);
    const StateLayout& layout = result.layout;
    double worst = 0.0;
    for (std::size_t row = 1; row + 1 < result.t.size(); ++row) {
      const double dt = result.t[row + 1] - result.t[row - 1];
      for (int k = 0; k < layout.contacts(); ++k) {
        for (const auto& [value, rate] :
             {std::make_pair(layout.theta_column(k), layout.theta_dot_column(k)),
              std::make_pair(layout.l_column(k), layout.l_dot_column(k)),
              std::make_pair(layout.d_column(k), layout.d_dot_column(k))}) {
          const double difference =
              (result.truth[row + 1][value] - result.truth[row - 1][value]) / dt;
          worst = std::max(worst, std::abs(difference - result.truth[row][rate]));
        }
      }
    }
    // Central differences at 100 Hz of motions of about 1 rad/s^2.
    EXPECT_LT(worst, 2e-3) << name;
  }
}

TEST(ChainSimulator, HangingLinksHangOrBalanceTheirJointsStiffness) {
  const Scenario scenario = Load("person.yaml");
  const ChainSimulationResult result = Simulated(scenario, scenario.seed);
  const StateLayout& layout = result.layout;
  ASSERT_EQ(layout.hanging_links(), (std::vector<int>{0, 3}));
  const ModelChain& chain = scenario.model.chain;
  const ChainGeometry geometry = internal::ChainGeometryOfModel(scenario.model);
  for (const auto& row : result.truth) {
    // The knee is frictionless: the shank points from the foot up to the
    // knee, against gravity (0, -9.81).
    EXPECT_NEAR(row[layout.hanging_angle_column(0)], kPi / 2, 1e-12);
    // The neck holds the head: its stiffness moment balances the head's
    // weight about the neck (joint 3).
    const double theta2 = row[layout.theta_column(1)];
    const double torso = internal::LinkAngleFromContact(geometry, 1, theta2);
    const double head = row[layout.hanging_angle_column(1)];
    const double bend = std::remainder(head - torso - chain.joint_rest_angle[2], 2 * kPi);
    const Eigen::Vector2d lever = chain.centers_of_mass[3] * internal::Normal(head);
    const double weight_moment = internal::Cross<double>(lever, chain.link_masses[3] * chain.gravity);
    EXPECT_NEAR(chain.joint_stiffness[2] * bend, weight_moment, 1e-9);
    EXPECT_GT(std::abs(bend), 0.05);  // it does not hang straight down
  }
}

TEST(ChainSimulator, FrictionlessByDefaultWithoutAnObjectSection) {
  Scenario scenario;
  std::string error;
  ASSERT_TRUE(Edited("person.yaml", "  joint_stiffness: [0.0, 0.0, 20.0]", "", &scenario, &error))
      << error;
  const ChainSimulationResult result = Simulated(scenario, 1);
  for (const auto& row : result.truth) {
    EXPECT_NEAR(row[result.layout.hanging_angle_column(1)], -kPi / 2, 1e-12);  // head down
  }
}

TEST(ChainSimulator, TheSameSeedGivesTheSameLog) {
  const Scenario scenario = Load("three_arms.yaml");
  const ChainSimulationResult a = Simulated(scenario, 3), b = Simulated(scenario, 3), c = Simulated(scenario, 4);
  EXPECT_EQ(FormatChainLog(a), FormatChainLog(b));
  EXPECT_EQ(FormatChainTruth(a), FormatChainTruth(b));
  EXPECT_NE(FormatChainLog(a), FormatChainLog(c));
  // The motion is not random: the truth does not depend on the seed.
  EXPECT_EQ(FormatChainTruth(a), FormatChainTruth(c));
  EXPECT_EQ(FormatChainLog(a).substr(0, FormatChainLog(a).find('\n')), "t,theta1,theta2,theta3");
}

TEST(ChainSimulator, TheReadingsHaveTheNoiseModelsStatistics) {
  Scenario scenario = Load("three_arms.yaml");
  scenario.duration = 200.0;
  for (RateProfile& rate : scenario.chain.rates) rate.sines.clear();  // at rest
  scenario.noise.outlier_fraction = 0.0;
  const ChainSimulationResult result = Simulated(scenario, 9);
  double sum2 = 0.0;
  int readings = 0, missing = 0;
  for (std::size_t row = 0; row < result.t.size(); ++row) {
    for (int k = 0; k < 3; ++k) {
      const double error = result.theta[row][k] - result.truth[row][result.layout.theta_column(k)];
      if (std::isnan(error)) {
        ++missing;
      } else {
        sum2 += error * error;
        ++readings;
      }
    }
  }
  const double total = readings + missing;
  EXPECT_NEAR(missing / total, scenario.noise.dropout_fraction, 0.005);
  EXPECT_NEAR(std::sqrt(sum2 / readings), scenario.noise.theta_std, 0.02 * scenario.noise.theta_std);
}

// Each skin's noise is its own std where the scenario gives one
// (chain.theta_std, from the contacts' theta_std), else noise.theta_std,
// also when that is set in code after loading (the benchmarks' cells do).
TEST(ChainSimulator, EachSkinsNoiseIsItsOwnStdOrTheScenarios) {
  Scenario scenario = Load("three_arms.yaml");
  scenario.duration = 100.0;
  for (RateProfile& rate : scenario.chain.rates) rate.sines.clear();  // at rest
  scenario.noise.outlier_fraction = 0.0;
  scenario.noise.theta_std = 0.004;
  ASSERT_EQ(scenario.chain.theta_std, std::vector<double>(3, 0.0));
  scenario.chain.theta_std[2] = 0.03;
  const ChainSimulationResult result = Simulated(scenario, 9);
  for (int k = 0; k < 3; ++k) {
    double sum2 = 0.0;
    int readings = 0;
    for (std::size_t row = 0; row < result.t.size(); ++row) {
      const double error = result.theta[row][k] - result.truth[row][result.layout.theta_column(k)];
      if (std::isnan(error)) continue;
      sum2 += error * error;
      ++readings;
    }
    const double expected = k == 2 ? 0.03 : 0.004;
    EXPECT_NEAR(std::sqrt(sum2 / readings), expected, 0.03 * expected) << "theta" << k + 1;
  }
}

TEST(ChainSimulator, RefusesMotionsThatLeaveTheGeometry) {
  Scenario scenario;
  std::string error;
  // A steady roll of arm 1's angle runs the thigh's contact off its link.
  ASSERT_TRUE(Edited("person.yaml",
                     "    sines: [{amplitude: 0.25, frequency: 0.3, phase: 3.14159}, {amplitude: "
                     "0.05, frequency: 0.9}]",
                     "    constant: 0.5", &scenario, &error))
      << error;
  ChainSimulationResult result;
  EXPECT_FALSE(SimulateChain(scenario, 1, &result, &error));
  EXPECT_NE(error.find("runs off link"), std::string::npos) << error;
  EXPECT_EQ(error.rfind("at t = ", 0), 0u) << error;
  // Three arms whose middle link's tilt the outer angles do not fix: the
  // symmetric U.
  ASSERT_TRUE(Edited("three_arms.yaml", "offset: [-0.99, -0.02]", "offset: [-1.04, 0.0]",
                     &scenario, &error))
      << error;
  scenario.chain.initial_theta = {2.356194490192345, kPi / 2, 0.7853981633974483};
  scenario.model.chain.contacts[1].offset = Eigen::Vector2d(-0.52, -0.28);
  EXPECT_FALSE(SimulateChain(scenario, 1, &result, &error));
  EXPECT_NE(error.find("singular configuration"), std::string::npos) << error;
}

TEST(ChainSimulator, RefusesTheWrongNumberOfDrivenAngles) {
  Scenario scenario;
  std::string error;
  EXPECT_FALSE(Edited("three_arms.yaml", "  theta3_rate:", "  theta2_rate: {constant: 0.0}\n  theta3_rate:",
                      &scenario, &error));
  EXPECT_NE(error.find("three_arms.yaml:20: "), std::string::npos) << error;
  EXPECT_NE(error.find("moves with 2 degrees of freedom: give that many of theta1_rate..theta3_rate "
                       "(got 3)"),
            std::string::npos)
      << error;
  EXPECT_FALSE(Edited("person.yaml", "  theta2_rate:", "  theta3_rate: {constant: 0}\n  theta2_rate:",
                      &scenario, &error));
  EXPECT_NE(error.find("'theta3_rate': the object has 2 arms"), std::string::npos) << error;
}

TEST(ChainSimulator, ThePapersSimulateRefusesAnObjectOfNLinks) {
  const Scenario scenario = Load("person.yaml");
  SimulationResult result;
  std::string error;
  EXPECT_FALSE(Simulate(scenario, 1, &result, &error));
  EXPECT_NE(error.find("are simulated by SimulateChain"), std::string::npos) << error;
}

}  // namespace
}  // namespace cradle
