// The equilibrium family of an object of N links and its least friction
// (model/least_friction.h): against the paper's statics where the object is
// determinate, and against a brute-force search over the family where it
// is not.
#include "model/least_friction.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "chain_scenario_util.h"
#include "Eigen/Dense"
#include "cradle/force_file.h"
#include "cradle/ground_truth.h"
#include "gtest/gtest.h"
#include "model/chain_geometry.h"
#include "test_util.h"

namespace cradle {
namespace {

using internal::ChainConfiguration;
using internal::ChainGeometry;
using internal::EquilibriumFamily;
using internal::LeastFriction;

// A truth row of a simulation as the configuration and angles the family
// takes.
ChainConfiguration<double> ConfigurationAt(const ChainGeometry& geometry,
                                           const ChainSimulationResult& result, std::size_t row,
                                           std::vector<double>* theta) {
  const StateLayout& layout = result.layout;
  const std::vector<double>& v = result.truth[row];
  theta->assign(layout.contacts(), 0.0);
  std::vector<double> hanging(layout.hanging_links().size());
  for (int k = 0; k < layout.contacts(); ++k) (*theta)[k] = v[layout.theta_column(k)];
  for (std::size_t i = 0; i < hanging.size(); ++i) {
    hanging[i] = v[layout.hanging_angle_column(static_cast<int>(i))];
  }
  ChainConfiguration<double> c;
  c.link_angles = internal::LinkAngles(geometry, theta->data(), hanging.data());
  for (int j = 0; j + 1 < layout.links(); ++j) {
    c.joints.emplace_back(v[layout.joint_x_column(j)], v[layout.joint_y_column(j)]);
  }
  return c;
}

// max_k |F_k| / N_k over a distribution z of the family (infinite where a
// contact would pull).
double Demand(const Eigen::VectorXd& z, int contacts) {
  double mu = 0.0;
  for (int k = 0; k < contacts; ++k) {
    if (!(z(2 * k) > 0.0)) return std::numeric_limits<double>::infinity();
    mu = std::max(mu, std::abs(z(2 * k + 1)) / z(2 * k));
  }
  return mu;
}

// The least demand over the family by brute force: a grid over the null
// space's coordinates, zoomed ten times around its best point.
double BruteForce(const EquilibriumFamily& family, int contacts) {
  const int p = static_cast<int>(family.null.cols());
  EXPECT_LE(p, 2) << "the search covers one or two dimensions";
  Eigen::VectorXd centre = Eigen::VectorXd::Zero(p);
  double half = 10.0 * std::max(1.0, family.z0.lpNorm<Eigen::Infinity>());
  double best = Demand(family.z0, contacts);
  for (int zoom = 0; zoom < 12; ++zoom) {
    constexpr int kSteps = 200;
    Eigen::VectorXd best_s = centre;
    const int count = p == 1 ? kSteps + 1 : (kSteps / 4 + 1) * (kSteps / 4 + 1);
    for (int i = 0; i < count; ++i) {
      Eigen::VectorXd s(p);
      if (p == 1) {
        s(0) = centre(0) - half + 2.0 * half * i / kSteps;
      } else {
        const int side = kSteps / 4 + 1;
        s(0) = centre(0) - half + 2.0 * half * (i % side) / (side - 1);
        s(1) = centre(1) - half + 2.0 * half * (i / side) / (side - 1);
      }
      const double mu = Demand(family.z0 + family.null * s, contacts);
      if (mu < best) {
        best = mu;
        best_s = s;
      }
    }
    centre = best_s;
    half *= p == 1 ? 0.05 : 0.2;
  }
  return best;
}

// The person (two arms) is determinate: one distribution, that of the
// paper's statics with the hanging links' weights as loads.
TEST(LeastFriction, ThePersonIsDeterminateAndItsForcesAreThePapersStatics) {
  const Scenario scenario =
      testing::ChainScenarioWithNoise("person.yaml", testing::kBundledChainNoise);
  const ChainSimulationResult result = testing::SimulatedChain(scenario, 11);
  const ChainGeometry geometry = internal::ChainGeometryOfModel(scenario.model);
  const std::vector<ForceRow> pair = TrueChainForceRows(scenario.model, result);
  double weight = 0.0;
  for (double m : scenario.model.chain.link_masses) weight += m * 9.81;
  for (std::size_t row = 0; row < result.t.size(); row += 100) {
    std::vector<double> theta;
    const ChainConfiguration<double> c = ConfigurationAt(geometry, result, row, &theta);
    EquilibriumFamily family;
    LeastFriction least;
    std::string problem;
    ASSERT_TRUE(internal::EquilibriumFamilyAt(scenario.model, geometry, theta, c, &family,
                                              &problem))
        << problem;
    ASSERT_TRUE(internal::SolveLeastFriction(family, 2, &least, &problem)) << problem;
    EXPECT_EQ(least.indeterminacy, 0);
    const ContactForces& f = pair[row].estimate.forces;
    for (int k = 0; k < 2; ++k) {
      EXPECT_NEAR(least.normal_n[k], f.normal_force_n(k), 1e-9 * weight) << row;
      EXPECT_NEAR(least.friction_n[k], f.friction_force_n(k), 1e-9 * weight) << row;
    }
    EXPECT_NEAR(least.coefficient, f.required_friction.maxCoeff(), 1e-9) << row;
  }
}

// Three links on three arms: the friction split is indeterminate by one;
// the least friction equals a brute-force search over the family to 1e-6,
// and its distribution is in equilibrium with every N_k >= 0.
TEST(LeastFriction, ThreeArmsMatchABruteForceSearchOverTheFamily) {
  Scenario scenario =
      testing::ChainScenarioWithNoise("three_arms.yaml", testing::kBundledChainNoise);
  ModelChain& chain = scenario.model.chain;
  scenario.model.has_object = true;
  chain.link_masses = {2.0, 1.5, 2.5};
  chain.centers_of_mass = {0.30, 0.20, 0.25};
  const ChainSimulationResult result = testing::SimulatedChain(scenario, 5);
  const ChainGeometry geometry = internal::ChainGeometryOfModel(scenario.model);
  int checked = 0;
  for (std::size_t row = 0; row < result.t.size(); row += 50) {
    std::vector<double> theta;
    const ChainConfiguration<double> c = ConfigurationAt(geometry, result, row, &theta);
    EquilibriumFamily family;
    LeastFriction least;
    std::string problem;
    ASSERT_TRUE(internal::EquilibriumFamilyAt(scenario.model, geometry, theta, c, &family,
                                              &problem))
        << problem;
    ASSERT_TRUE(internal::SolveLeastFriction(family, 3, &least, &problem)) << problem;
    EXPECT_EQ(least.indeterminacy, 1);
    const double brute = BruteForce(family, 3);
    ASSERT_TRUE(std::isfinite(brute)) << row;
    EXPECT_NEAR(least.coefficient, brute, 1e-6 * std::max(1.0, brute)) << row;
    // Its distribution: in the family, every N_k >= 0, demanding exactly it.
    Eigen::VectorXd z = family.z0;
    Eigen::VectorXd forces(6);
    for (int k = 0; k < 3; ++k) forces.segment<2>(2 * k) << least.normal_n[k], least.friction_n[k];
    const Eigen::VectorXd s =
        family.null.topRows(6).colPivHouseholderQr().solve(forces - family.z0.head(6));
    EXPECT_LT((family.z0.head(6) + family.null.topRows(6) * s - forces).norm(), 1e-6);
    for (int k = 0; k < 3; ++k) EXPECT_GE(least.normal_n[k], 0.0) << row;
    // Its demand is the coefficient to the solver's feasibility tolerance
    // (1e-9 of the largest force) over the smallest normal force.
    EXPECT_NEAR(Demand(family.z0 + family.null * s, 3), least.coefficient, 1e-7) << row;
    ++checked;
  }
  EXPECT_EQ(checked, 11);
}

// The least friction of configuration `c` (every N_k >= 0, the family
// indeterminate by `indeterminacy`), and the brute-force search's.
double LeastFrictionAndBruteForce(const Model& model, const ChainGeometry& geometry,
                                  const std::vector<double>& theta,
                                  const ChainConfiguration<double>& c, int indeterminacy,
                                  double* brute) {
  const int contacts = static_cast<int>(theta.size());
  EquilibriumFamily family;
  LeastFriction least;
  std::string problem;
  EXPECT_TRUE(internal::EquilibriumFamilyAt(model, geometry, theta, c, &family, &problem))
      << problem;
  EXPECT_TRUE(internal::SolveLeastFriction(family, contacts, &least, &problem)) << problem;
  EXPECT_EQ(least.indeterminacy, indeterminacy);
  for (int k = 0; k < contacts; ++k) EXPECT_GE(least.normal_n[k], 0.0) << k;
  *brute = BruteForce(family, contacts);
  return least.coefficient;
}

// Two links with a third contact on one of them: indeterminate by two,
// against the brute-force search in two dimensions, over a grid of
// configurations (the link angles 30-70 deg up and down; at 60 / -60 the
// least-friction distribution unloads a contact, which a first version
// took for one that would pull). Each configuration is built by hand: arms
// placed beneath the links.
double ThirdContactLeastFriction(double up_deg, double down_deg, double* brute) {
  Model model;
  ModelChain& chain = model.chain;
  chain.link_lengths = {0.6, 0.6};
  chain.link_masses = {3.0, 2.0};
  chain.centers_of_mass = {0.3, 0.3};
  chain.joint_stiffness = {0.0};
  chain.joint_rest_angle = {0.0};
  model.has_object = true;
  // Link 1 rising to the joint, link 2 falling from it (a V on its head).
  ChainConfiguration<double> c;
  const double pi = 3.14159265358979323846;
  c.link_angles = {up_deg * pi / 180.0, down_deg * pi / 180.0};
  c.joints = {Eigen::Vector2d(0.0, 0.0)};
  // Contacts 1 and 2 on link 1, 3 on link 2, the sides that put each arm
  // beneath its link (eq. 3: the normal n(theta) points up); each arm's
  // centre below its contact point, the link tangent to it.
  const double radius = 0.08;
  const double along[3] = {0.15, 0.45, 0.3};  // m from each link's proximal end
  const int links[3] = {0, 0, 1};
  const int sides[3] = {-1, -1, 1};
  for (int k = 0; k < 3; ++k) {
    ModelContact contact;
    contact.link = links[k];
    contact.side = sides[k];
    contact.radius = radius;
    chain.contacts.push_back(contact);
  }
  ChainGeometry geometry = internal::ChainGeometryOfModel(model);
  std::vector<double> theta(3);
  for (int k = 0; k < 3; ++k) {
    const int link = links[k];
    const double phi = c.link_angles[link];
    const int sign = internal::ReferenceEnd(geometry, k) * sides[k];
    theta[k] = phi - sign * pi / 2.0;
    const Eigen::Vector2d e(std::cos(phi), std::sin(phi));
    const Eigen::Vector2d proximal =
        link == 0 ? Eigen::Vector2d(c.joints[0] - chain.link_lengths[0] * e) : c.joints[0];
    const Eigen::Vector2d point = proximal + along[k] * e;
    geometry.contacts[k].centre_m =
        point - radius * Eigen::Vector2d(std::cos(theta[k]), std::sin(theta[k]));
    EXPECT_GT(std::sin(theta[k]), 0.0) << k;  // the arm lies below its link
  }
  return LeastFrictionAndBruteForce(model, geometry, theta, c, 2, brute);
}

TEST(LeastFriction, AThirdContactOnOneLinkIsIndeterminateByTwo) {
  int configurations = 0;
  for (double up : {30.0, 40.0, 50.0, 60.0, 70.0}) {
    for (double down : {-30.0, -40.0, -50.0, -60.0, -70.0}) {
      double brute = 0.0;
      const double mu = ThirdContactLeastFriction(up, down, &brute);
      ASSERT_TRUE(std::isfinite(brute)) << up << " " << down;
      EXPECT_NEAR(mu, brute, 1e-6 * std::max(1.0, brute)) << up << " " << down;
      ++configurations;
    }
  }
  EXPECT_EQ(configurations, 25);
}

// Four links on four arms, one contact per link (a W of links: angles up,
// down, up, down): indeterminate by 2 M - N_c - 2 = 2, against the
// brute-force search in two dimensions over a grid of configurations. Each
// arm is placed beneath its contact point, its side the one that puts it
// there (sigma_k = -rho_k for a link within 90 deg of level).
double FourArmsLeastFriction(const std::array<double, 4>& phi_deg, double* brute) {
  Model model;
  ModelChain& chain = model.chain;
  chain.link_lengths = {0.5, 0.5, 0.5, 0.5};
  chain.link_masses = {2.0, 3.0, 3.0, 2.0};
  chain.centers_of_mass = {0.25, 0.25, 0.25, 0.25};
  chain.joint_stiffness = {0.0, 0.0, 0.0};
  chain.joint_rest_angle = {0.0, 0.0, 0.0};
  model.has_object = true;
  const double pi = 3.14159265358979323846;
  ChainConfiguration<double> c;
  for (double deg : phi_deg) c.link_angles.push_back(deg * pi / 180.0);
  // Joint j at the distal end of link j, link 0's proximal end at the origin.
  Eigen::Vector2d end(0.0, 0.0);
  std::vector<Eigen::Vector2d> proximal;
  for (int j = 0; j < 4; ++j) {
    proximal.push_back(end);
    end += chain.link_lengths[j] * Eigen::Vector2d(std::cos(c.link_angles[j]),
                                                   std::sin(c.link_angles[j]));
    if (j < 3) c.joints.push_back(end);
  }
  const double radius = 0.06;
  for (int k = 0; k < 4; ++k) {
    ModelContact contact;
    contact.link = k;
    contact.radius = radius;
    chain.contacts.push_back(contact);
  }
  ChainGeometry geometry = internal::ChainGeometryOfModel(model);
  std::vector<double> theta(4);
  for (int k = 0; k < 4; ++k) {
    geometry.contacts[k].side = -internal::ReferenceEnd(geometry, k);
    const double phi = c.link_angles[k];
    theta[k] = internal::LinkAngleFromContact(geometry, k, 0.0);  // rho sigma pi / 2
    theta[k] = phi - theta[k];
    const Eigen::Vector2d point =
        proximal[k] + (k == 1 || k == 2 ? 0.4 : 0.25) * Eigen::Vector2d(std::cos(phi), std::sin(phi));
    geometry.contacts[k].centre_m =
        point - radius * Eigen::Vector2d(std::cos(theta[k]), std::sin(theta[k]));
    EXPECT_GT(std::sin(theta[k]), 0.0) << k;  // the arm lies below its link
  }
  return LeastFrictionAndBruteForce(model, geometry, theta, c, 2, brute);
}

TEST(LeastFriction, FourArmsOneOnEachLinkMatchABruteForceSearch) {
  int configurations = 0, finite = 0;
  for (double up : {20.0, 35.0, 50.0}) {
    for (double down : {-20.0, -35.0, -50.0}) {
      double brute = 0.0;
      const double mu = FourArmsLeastFriction({up, down, 0.8 * up, 0.8 * down}, &brute);
      if (std::isfinite(brute)) {
        EXPECT_NEAR(mu, brute, 1e-6 * std::max(1.0, brute)) << up << " " << down;
        ++finite;
      } else {
        EXPECT_FALSE(std::isfinite(mu)) << up << " " << down;
      }
      ++configurations;
    }
  }
  EXPECT_EQ(configurations, 9);
  EXPECT_GE(finite, 6) << "most of these configurations can rest";
}

}  // namespace
}  // namespace cradle
