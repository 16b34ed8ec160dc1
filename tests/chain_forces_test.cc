// ComputeChainForceRow (cradle/force_file.h): the forces on an object of N
// links whose contacted part is the paper's object, checked against an
// independent statics solve of every link and against numeric derivatives.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "Eigen/Dense"
#include "chain_scenario_util.h"
#include "cradle/force_file.h"
#include "cradle/log_estimator.h"
#include "gtest/gtest.h"
#include "model/chain_statics.h"
#include "model/least_friction.h"
#include "util/random.h"
#include "test_util.h"

namespace cradle {
namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

Eigen::Vector2d Along(double angle) { return Eigen::Vector2d(std::cos(angle), std::sin(angle)); }

// The person's batch estimate with, per row, its contacted part's state
// and covariance (what the forces take).
struct Estimated {
  Model model;
  ChainStateTrajectory estimate;
  std::vector<StateVector> x;
  std::vector<StateMatrix> covariance;
};

Estimated EstimatedPerson(const std::string& noise) {
  Estimated out;
  const Scenario scenario = testing::ChainScenarioWithNoise("person.yaml", noise);
  out.model = scenario.model;
  const TactileLog log = testing::ChainLogOf(testing::SimulatedChain(scenario, 11));
  out.x.resize(log.samples.size());
  out.covariance.resize(log.samples.size());
  const RowStateObserver observer = [&](std::size_t k, double, const StateVector& x,
                                        const StateMatrix& covariance) {
    out.x[k] = x;
    out.covariance[k] = covariance;
  };
  LogEstimationReport report;
  std::string error;
  EXPECT_TRUE(EstimateChainLog(out.model, log, EstimationMode::kBatch, EstimatorOptions(),
                               &out.estimate, &report, &error, ProgressCallback(), observer))
      << error;
  return out;
}

// Every link's force and moment balance (about the origin) at contact
// angles `theta`, lengths `l` (meeting eq. 11 exactly) and hanging angles
// `hanging`, the configuration built here from the contacts (the hip at
// s_1 + l_1 u_1, eqs. 7, 8, the rest along the links), in the unknowns
//   z = (N1, F1, N2, F2, J_1x, J_1y, ..., J_(N-1)x, J_(N-1)y)
// with J_j the force of link j on link j + 1 at joint j (and -J_j on link
// j), a stiff joint's torque k (phi_(j+1) - phi_j - rest) on link j and its
// opposite on link j + 1, the arms pushing along n_k and friction along the
// contacted link towards the hip (the force file's convention). 3 N
// equations, 2 N + 2 unknowns: solved by least squares, the residual
// returned (zero where the hanging links hang in equilibrium).
Eigen::VectorXd IndependentStatics(const Model& model, const StateLayout& layout,
                                   const double theta[2], const double l[2],
                                   const std::vector<double>& hanging, double* residual) {
  const ModelChain& chain = model.chain;
  const int n = chain.links();
  std::vector<double> phi(n);
  for (std::size_t i = 0; i < layout.hanging_links().size(); ++i) {
    phi[layout.hanging_links()[i]] = hanging[i];
  }
  const ModelContact& first = chain.contacts[0];
  const ModelContact& second = chain.contacts[1];
  // The paper's link directions: link 1 (-s1, c1) towards the hip, link 2
  // from the hip (-s2, c2).
  phi[first.link] = theta[0] + M_PI / 2;
  phi[second.link] = theta[1] + M_PI / 2;
  std::vector<Eigen::Vector2d> joints(n - 1);
  const Eigen::Vector2d hip =
      first.offset + first.radius * Along(theta[0]) + l[0] * Along(phi[first.link]);
  joints[first.link] = hip;
  for (int j = first.link + 1; j + 1 < n; ++j) joints[j] = joints[j - 1] + chain.link_lengths[j] * Along(phi[j]);
  for (int j = first.link - 1; j >= 0; --j) joints[j] = joints[j + 1] - chain.link_lengths[j + 1] * Along(phi[j + 1]);
  const auto proximal = [&](int j) {
    return j > 0 ? joints[j - 1] : Eigen::Vector2d(joints[0] - chain.link_lengths[0] * Along(phi[0]));
  };
  const int unknowns = 4 + 2 * (n - 1);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(3 * n, unknowns);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(3 * n);
  // A force `column` of z (or a known force `known`) at point p on link j.
  const auto add = [&](int j, const Eigen::Vector2d& p, const Eigen::Vector2d& direction,
                       int column, double sign) {
    a(3 * j, column) += sign * direction.x();
    a(3 * j + 1, column) += sign * direction.y();
    a(3 * j + 2, column) += sign * Cross(p, direction);
  };
  for (int j = 0; j < n; ++j) {
    // Weight at the centre of mass: known, to the right-hand side.
    const Eigen::Vector2d centre = proximal(j) + chain.centers_of_mass[j] * Along(phi[j]);
    const Eigen::Vector2d weight = chain.link_masses[j] * chain.gravity;
    b(3 * j) -= weight.x();
    b(3 * j + 1) -= weight.y();
    b(3 * j + 2) -= Cross(centre, weight);
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int axis = 0; axis < 2; ++axis) {
      const Eigen::Vector2d e = axis == 0 ? Eigen::Vector2d(1, 0) : Eigen::Vector2d(0, 1);
      add(j + 1, joints[j], e, 4 + 2 * j + axis, 1.0);
      add(j, joints[j], e, 4 + 2 * j + axis, -1.0);
    }
    const double bend = std::remainder(phi[j + 1] - phi[j] - chain.joint_rest_angle[j], 2 * M_PI);
    const double torque = chain.joint_stiffness[j] * bend;
    b(3 * j + 2) -= torque;
    b(3 * (j + 1) + 2) += torque;
  }
  for (int k = 0; k < 2; ++k) {
    const ModelContact& contact = chain.contacts[k];
    const Eigen::Vector2d normal = Along(theta[k]);
    const Eigen::Vector2d point = contact.offset + contact.radius * normal;
    // Towards the hip (the joint both lengths measure to): +t for contact 1,
    // -t for contact 2.
    const Eigen::Vector2d towards_hip = (joints[chain.contacts[0].link] - point).normalized();
    add(contact.link, point, normal, 2 * k, 1.0);
    add(contact.link, point, towards_hip, 2 * k + 1, 1.0);
  }
  const Eigen::VectorXd z = a.colPivHouseholderQr().solve(b);
  *residual = (a * z - b).lpNorm<Eigen::Infinity>();
  return z;
}

// The forces on the estimator's own state equal those of every link's
// statics solved on its own, to 1e-9 of the weight: the hanging links'
// weights and the stiff neck's torque enter as they should (the hanging
// angles are checked there too: the residual is zero only where they hang
// in equilibrium).
TEST(ChainForces, EqualAnIndependentStaticsSolveOfEveryLink) {
  const Estimated e = EstimatedPerson("  noise:\n    theta_std: 0.01\n");
  double mass = 0.0;
  for (double m : e.model.chain.link_masses) mass += m;
  const double weight = mass * e.model.chain.gravity.norm();
  int checked = 0;
  StateLayout layout;
  std::string error;
  ASSERT_TRUE(StateLayout::Create(e.model.topology(), &layout, &error)) << error;
  const ModelContact& second = e.model.chain.contacts[1];
  for (std::size_t k = 0; k < e.x.size(); k += 25) {
    // The estimator's angles with lengths that close eq. 11 exactly: batch
    // meets it to about 2e-8 m, which moves N2 by about 2e-5 N (N2 times
    // the gap over l2), above the 1e-9 of the weight this compares at.
    StateVector x = e.x[k];
    const double theta[2] = {x(StateIndex::kTheta), x(StateIndex::kTheta + 1)};
    Eigen::Matrix2d a;
    a.col(0) = Along(theta[0] + M_PI / 2);
    a.col(1) = -Along(theta[1] - M_PI / 2);
    const Eigen::Vector2d lengths = a.lu().solve(
        second.offset + second.radius * Along(theta[1]) - e.model.chain.contacts[0].radius * Along(theta[0]));
    const double l[2] = {lengths(0), lengths(1)};
    EXPECT_LT(std::abs(l[0] - x(StateIndex::kL)) + std::abs(l[1] - x(StateIndex::kL + 1)), 1e-6);
    x(StateIndex::kL) = l[0];
    x(StateIndex::kL + 1) = l[1];
    std::vector<double> hanging;
    std::string problem;
    ASSERT_TRUE(internal::HangingAngles(e.model, internal::ChainGeometryOfModel(e.model), layout,
                                        {theta[0], theta[1]}, {l[0], l[1]}, &hanging, &problem))
        << problem;
    const ForceRow row = ComputeChainForceRow(e.model, e.estimate.t[k], x, e.covariance[k]);
    ASSERT_TRUE(row.solved) << k;
    double residual = 0.0;
    const Eigen::VectorXd z = IndependentStatics(e.model, layout, theta, l, hanging, &residual);
    EXPECT_LT(residual, 1e-9 * weight) << k;
    const ContactForces& f = row.estimate.forces;
    EXPECT_NEAR(f.normal_force_n(0), z(0), 1e-9 * weight) << k;
    EXPECT_NEAR(f.friction_force_n(0), z(1), 1e-9 * weight) << k;
    EXPECT_NEAR(f.normal_force_n(1), z(2), 1e-9 * weight) << k;
    EXPECT_NEAR(f.friction_force_n(1), z(3), 1e-9 * weight) << k;
    // J on the thigh from the torso at the hip (joint 2): -J_2 of z.
    EXPECT_NEAR(f.joint_force_n(0), -z(4 + 2), 1e-9 * weight) << k;
    EXPECT_NEAR(f.joint_force_n(1), -z(4 + 3), 1e-9 * weight) << k;
    EXPECT_NEAR(f.required_friction(0), std::abs(z(1)) / z(0), 1e-9) << k;
    ++checked;
  }
  EXPECT_EQ(checked, 21);
}

// The forces' std is the first-order propagation of the contacted part's
// (theta, l) covariance through everything the forces depend on, the
// hanging angles' statics included: checked against central differences of
// the whole computation (each perturbed state solves its statics anew).
TEST(ChainForces, StdIsTheCovariancePropagatedThroughTheStatics) {
  const Estimated e = EstimatedPerson("  noise:\n    theta_std: 0.01\n");
  const int index[4] = {StateIndex::kTheta, StateIndex::kTheta + 1, StateIndex::kL,
                        StateIndex::kL + 1};
  for (std::size_t k : {std::size_t{40}, std::size_t{260}}) {
    const ForceRow row = ComputeChainForceRow(e.model, e.estimate.t[k], e.x[k], e.covariance[k]);
    ASSERT_TRUE(row.solved);
    Eigen::Matrix<double, 6, 4> jacobian;
    for (int i = 0; i < 4; ++i) {
      const double h = i < 2 ? 1e-6 : 1e-7;
      StateVector plus = e.x[k], minus = e.x[k];
      plus(index[i]) += h;
      minus(index[i]) -= h;
      const ForceRow p = ComputeChainForceRow(e.model, 0.0, plus, e.covariance[k]);
      const ForceRow m = ComputeChainForceRow(e.model, 0.0, minus, e.covariance[k]);
      ASSERT_TRUE(p.solved && m.solved);
      const auto y = [](const ForceRow& r) {
        Eigen::Matrix<double, 6, 1> out;
        out << r.estimate.forces.normal_force_n, r.estimate.forces.friction_force_n,
            r.estimate.forces.joint_force_n;
        return out;
      };
      jacobian.col(i) = (y(p) - y(m)) / (2 * h);
    }
    Eigen::Matrix4d block;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) block(r, c) = e.covariance[k](index[r], index[c]);
    }
    const Eigen::Matrix<double, 6, 6> numeric = jacobian * block * jacobian.transpose();
    const ContactForceEstimate& est = row.estimate;
    const double reported[6] = {est.normal_force_std_n(0),   est.normal_force_std_n(1),
                                est.friction_force_std_n(0), est.friction_force_std_n(1),
                                est.joint_force_std_n(0),    est.joint_force_std_n(1)};
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(reported[i], std::sqrt(numeric(i, i)), 1e-4 * std::sqrt(numeric(i, i)))
          << "row " << k << " output " << i;
    }
    // mu_i = |F_i| / N_i: its std from the same numeric covariance.
    for (int i = 0; i < 2; ++i) {
      const double n = est.forces.normal_force_n(i), f = est.forces.friction_force_n(i);
      const Eigen::Vector2d grad(-std::abs(f) / (n * n), (f >= 0 ? 1.0 : -1.0) / n);
      Eigen::Matrix2d nf;
      nf << numeric(i, i), numeric(i, 2 + i), numeric(2 + i, i), numeric(2 + i, 2 + i);
      const double expected = std::sqrt(grad.dot(nf * grad));
      EXPECT_NEAR(est.required_friction_std(i), expected, 1e-4 * expected) << "row " << k;
    }
  }
}

// A stiff neck changes the forces (its torque reaches the torso): the same
// state with the neck made frictionless gives other normal forces, and a
// model without masses has no forces.
// With the object's available friction per contact (`object.friction`),
// each row's P(slip) of contact i is the probability that |F_i| exceeds
// mu_i N_i under the Gaussian of (N_i, F_i) the row reports: checked by
// drawing from that Gaussian at rows where it is neither 0 nor 1, each
// contact with its own coefficient (a swap fails). Without it, none.
TEST(ChainForces, SlipProbabilityIsOfEachContactsOwnFriction) {
  Estimated e = EstimatedPerson("  noise:\n    theta_std: 0.03\n");
  EXPECT_FALSE(ForceFileHasSlipProbability(e.model));
  const ForceRow without = ComputeChainForceRow(e.model, 0.0, e.x[0], e.covariance[0]);
  EXPECT_FALSE(without.estimate.has_slip_probability);
  // Coefficients near the person's required friction (about 0.98), so
  // that some rows are uncertain.
  e.model.chain.friction = {0.985, 0.975};
  ASSERT_TRUE(ForceFileHasSlipProbability(e.model));
  internal::Random random(7);
  int checked = 0;
  for (std::size_t k = 0; k < e.x.size(); ++k) {
    const ForceRow row = ComputeChainForceRow(e.model, 0.0, e.x[k], e.covariance[k]);
    ASSERT_TRUE(row.solved) << "row " << k;
    ASSERT_TRUE(row.estimate.has_slip_probability);
    for (int i = 0; i < 2; ++i) {
      const double p = row.estimate.slip_probability(i);
      if (!(p > 0.05 && p < 0.95)) continue;
      Eigen::Matrix2d cov;
      cov << row.estimate.covariance(i, i), row.estimate.covariance(i, 2 + i),
          row.estimate.covariance(2 + i, i), row.estimate.covariance(2 + i, 2 + i);
      const Eigen::Matrix2d root = cov.llt().matrixL();
      const Eigen::Vector2d mean(row.estimate.forces.normal_force_n(i),
                                 row.estimate.forces.friction_force_n(i));
      constexpr int kDraws = 20000;
      int exceeded = 0;
      for (int d = 0; d < kDraws; ++d) {
        const Eigen::Vector2d z(random.Gaussian(), random.Gaussian());
        const Eigen::Vector2d nf = mean + root * z;
        exceeded += std::abs(nf(1)) > e.model.chain.friction[i] * nf(0);
      }
      const double drawn = static_cast<double>(exceeded) / kDraws;
      // 4 binomial sigmas of the draws, plus the first-order slack of the
      // probability's own computation.
      EXPECT_NEAR(p, drawn, 4.0 * std::sqrt(0.25 / kDraws) + 0.01)
          << "row " << k << ", contact " << i + 1;
      ++checked;
    }
  }
  EXPECT_GE(checked, 10) << "the case under test: uncertain rows";
}

// The quasi-static check of the contacted links (flags bit 5): their
// inertial ratio is the paper's object's made by hand from the person's
// numbers (thigh and torso, arm 2 at (-0.55, 0), radius 0.05; centres of
// mass from the hip: 0.45 - 0.20 and 0.30), and it flags a row whose
// accelerations pass a tenth of gravity, not one at rest.
TEST(ChainForces, TheInertialCheckIsOfTheContactedLinks) {
  const Estimated e = EstimatedPerson("  noise:\n    theta_std: 0.01\n");
  ContactGeometry pair;
  pair.arm_radius_m = 0.05;
  pair.arm_offset_m = Eigen::Vector2d(-0.55, 0.0);
  pair.link_lengths_m = Eigen::Vector2d(0.45, 0.60);
  ObjectModel object;
  object.link_masses_kg = Eigen::Vector2d(20.0, 34.0);
  object.centers_of_mass_m = Eigen::Vector2d(0.45 - 0.20, 0.30);
  const ContactForceOptions options;
  for (const double scale : {0.0, 1.0, 30.0}) {
    StateVector x = e.x[100];
    x.segment<2>(StateIndex::kThetaDot) *= scale;
    x.segment<2>(StateIndex::kLDot) *= scale;
    x.segment<2>(StateIndex::kThetaDdot) = scale * Eigen::Vector2d(0.4, -0.3);
    const ForceRow row = ComputeChainForceRow(e.model, 0.0, x, e.covariance[100]);
    ASSERT_TRUE(row.solved);
    InertialLoads expected;
    std::string error;
    ASSERT_TRUE(ComputeInertialLoads(x, pair, object, Eigen::Vector2d::Zero(), options,
                                     &expected, &error))
        << error;
    EXPECT_NEAR((row.estimate.inertial_ratio - expected.inertial_ratio).norm(), 0.0,
                1e-12 * (1.0 + expected.inertial_ratio.norm()))
        << "scale " << scale;
    const bool flagged = (row.estimate.forces.flags & ContactForceFlag::kInertialNotNegligible) != 0;
    EXPECT_EQ(flagged, expected.inertial_ratio.maxCoeff() > options.inertial_ratio_threshold)
        << "scale " << scale;
    if (scale == 0.0) {
      EXPECT_FALSE(flagged);
    }
    if (scale == 30.0) {
      EXPECT_TRUE(flagged);
    }
  }
}

TEST(ChainForces, TheHangingLoadsMatterAndMassesAreNeeded) {
  const Estimated e = EstimatedPerson("  noise:\n    theta_std: 0.01\n");
  const std::size_t k = 100;
  const ForceRow stiff = ComputeChainForceRow(e.model, 0.0, e.x[k], e.covariance[k]);
  Model limp = e.model;
  limp.chain.joint_stiffness.assign(limp.chain.joint_stiffness.size(), 0.0);
  const ForceRow frictionless = ComputeChainForceRow(limp, 0.0, e.x[k], e.covariance[k]);
  ASSERT_TRUE(stiff.solved && frictionless.solved);
  EXPECT_GT(std::abs(stiff.estimate.forces.normal_force_n(1) -
                     frictionless.estimate.forces.normal_force_n(1)),
            1.0);
  Model massless = e.model;
  massless.has_object = false;
  const ForceRow none = ComputeChainForceRow(massless, 0.0, e.x[k], e.covariance[k]);
  EXPECT_FALSE(none.solved);
  EXPECT_TRUE(none.estimate.forces.flags & ContactForceFlag::kSingular);
  std::string why;
  EXPECT_FALSE(ChainForcesApply(massless, &why));
  EXPECT_NE(why.find("'object:' section"), std::string::npos) << why;
  // Arms of two radii, or a layout whose contacted part is not the paper's
  // object: refused, saying which layout the forces take.
  Model radii = e.model;
  radii.chain.contacts[1].radius = 0.06;
  EXPECT_FALSE(ChainForcesApply(radii, &why));
  EXPECT_NE(why.find("a layout whose contacted part is the paper's object"), std::string::npos)
      << why;
  EXPECT_FALSE(ComputeChainForceRow(radii, 0.0, e.x[k], e.covariance[k]).solved);
  EXPECT_TRUE(ChainForcesApply(e.model, &why));
}

// Three links on three arms with masses: the forces from the angles alone.
Scenario ThreeArmsWithMasses() {
  Scenario scenario =
      testing::ChainScenarioWithNoise("three_arms.yaml", "  noise:\n    theta_std: 0.01745\n");
  scenario.model.has_object = true;
  scenario.model.chain.link_masses = {2.0, 1.5, 2.5};
  scenario.model.chain.centers_of_mass = {0.30, 0.20, 0.25};
  return scenario;
}

// At the true angles the forces are the least-friction distribution of the
// true configuration (the lengths from the angles by the closures' least
// squares, exact there), flagged indeterminate; their std with the angles
// known exactly is 0.
TEST(ChainForces, FromTheAnglesTheyAreTheLeastFrictionDistribution) {
  const Scenario scenario = ThreeArmsWithMasses();
  const ChainSimulationResult result = testing::SimulatedChain(scenario, 5);
  const StateLayout& layout = result.layout;
  const internal::ChainGeometry geometry = internal::ChainGeometryOfModel(scenario.model);
  for (std::size_t k = 0; k < result.t.size(); k += 100) {
    std::vector<double> theta(3);
    for (int c = 0; c < 3; ++c) theta[c] = result.truth[k][layout.theta_column(c)];
    const ChainForceRow row = ComputeChainForceRowFromAngles(scenario.model, result.t[k], theta, 0.0);
    ASSERT_TRUE(row.solved) << k;
    EXPECT_TRUE(row.flags & ChainForceFlag::kChainIndeterminate);
    internal::ChainConfiguration<double> c;
    c.link_angles = internal::LinkAngles(geometry, theta.data(), static_cast<double*>(nullptr));
    for (int j = 0; j < 2; ++j) {
      c.joints.emplace_back(result.truth[k][layout.joint_x_column(j)],
                            result.truth[k][layout.joint_y_column(j)]);
    }
    internal::EquilibriumFamily family;
    internal::LeastFriction least;
    std::string problem;
    ASSERT_TRUE(internal::EquilibriumFamilyAt(scenario.model, geometry, theta, c, &family,
                                              &problem))
        << problem;
    ASSERT_TRUE(internal::SolveLeastFriction(family, 3, &least, &problem));
    EXPECT_NEAR(row.least_friction, least.coefficient, 1e-9) << k;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(row.normal_n[i], least.normal_n[i], 1e-6) << k;
    EXPECT_EQ(row.least_friction_std, 0.0);
  }
  // A row without every angle has no forces, and says so.
  const ChainForceRow none = ComputeChainForceRowFromAngles(
      scenario.model, 0.0, {0.1, std::numeric_limits<double>::quiet_NaN(), 0.2}, 0.01);
  EXPECT_FALSE(none.solved);
  EXPECT_TRUE(none.flags & ChainForceFlag::kSingular);
  EXPECT_TRUE(std::isnan(none.least_friction));
}

// The spread (std) of mu_least over 2000 draws of three angles theta +
// root z, z standard normal; NaN where a draw has no forces.
double LeastFrictionSpread(const Model& model, const std::vector<double>& theta,
                           const Eigen::Matrix3d& root, internal::Random* random) {
  double sum = 0.0, squares = 0.0;
  constexpr int kDraws = 2000;
  for (int draw = 0; draw < kDraws; ++draw) {
    Eigen::Vector3d z;
    for (int c = 0; c < 3; ++c) z(c) = random->Gaussian();
    const Eigen::Vector3d offset = root * z;
    std::vector<double> noisy = theta;
    for (int c = 0; c < 3; ++c) noisy[c] += offset(c);
    const ChainForceRow r = ComputeChainForceRowFromAngles(model, 0.0, noisy, 0.0);
    if (!r.solved) return std::numeric_limits<double>::quiet_NaN();
    sum += r.least_friction;
    squares += r.least_friction * r.least_friction;
  }
  const double mean = sum / kDraws;
  return std::sqrt(squares / kDraws - mean * mean);
}

// The least friction's std is the spread the reading noise gives it: 2000
// draws of angles 0.002 rad off the truth (small enough for first order).
TEST(ChainForces, TheLeastFrictionStdIsItsSpreadUnderReadingNoise) {
  const Scenario scenario = ThreeArmsWithMasses();
  const ChainSimulationResult result = testing::SimulatedChain(scenario, 5);
  const StateLayout& layout = result.layout;
  const double sigma = 0.002;
  internal::Random random(7);
  for (std::size_t k : {std::size_t{50}, std::size_t{300}}) {
    std::vector<double> theta(3);
    for (int c = 0; c < 3; ++c) theta[c] = result.truth[k][layout.theta_column(c)];
    const ChainForceRow row = ComputeChainForceRowFromAngles(scenario.model, 0.0, theta, sigma);
    ASSERT_TRUE(row.solved);
    const double spread = LeastFrictionSpread(scenario.model, theta,
                                              sigma * Eigen::Matrix3d::Identity(), &random);
    EXPECT_NEAR(row.least_friction_std, spread, 0.1 * spread) << "row " << k;
    // Angles of different std (each skin's own): the variance is the sum
    // of each angle's alone.
    const std::vector<double> stds = {0.001, 0.004, 0.002};
    const ChainForceRow mixed = ComputeChainForceRowFromAngles(scenario.model, 0.0, theta, stds);
    double variance = 0.0;
    for (int c = 0; c < 3; ++c) {
      std::vector<double> alone(3, 0.0);
      alone[c] = stds[c];
      const double s = ComputeChainForceRowFromAngles(scenario.model, 0.0, theta, alone)
                           .least_friction_std;
      variance += s * s;
    }
    EXPECT_GT(mixed.least_friction_std, 0.0);
    EXPECT_NEAR(mixed.least_friction_std, std::sqrt(variance), 1e-12 * std::sqrt(variance));
  }
}

// With an estimate's joint covariance of the angles (correlated through the
// closures), mu_least's std is the spread of draws of that covariance; the
// std of each angle alone (the correlations dropped) is not. The
// covariance is mostly along a direction v that leaves mu_least unchanged
// to first order (v orthogonal to its gradient), where dropping the
// correlations counts v's spread in full.
TEST(ChainForces, TheLeastFrictionStdCarriesTheAnglesCorrelation) {
  const Scenario scenario = ThreeArmsWithMasses();
  const ChainSimulationResult result = testing::SimulatedChain(scenario, 5);
  const StateLayout& layout = result.layout;
  const double sigma = 0.002;  // rad
  internal::Random random(11);
  for (std::size_t k : {std::size_t{50}, std::size_t{300}}) {
    std::vector<double> theta(3), alone_std(3);
    for (int c = 0; c < 3; ++c) theta[c] = result.truth[k][layout.theta_column(c)];
    Eigen::Vector3d gradient;
    for (int c = 0; c < 3; ++c) {
      std::vector<double> plus = theta, minus = theta;
      plus[c] += 1e-6;
      minus[c] -= 1e-6;
      gradient(c) = (ComputeChainForceRowFromAngles(scenario.model, 0.0, plus, 0.0).least_friction -
                     ComputeChainForceRowFromAngles(scenario.model, 0.0, minus, 0.0).least_friction) /
                    2e-6;
    }
    const Eigen::Vector3d v = gradient.cross(Eigen::Vector3d(1.0, -1.0, 1.0)).normalized();
    const Eigen::Matrix3d covariance =
        sigma * sigma * (v * v.transpose() + 0.02 * Eigen::Matrix3d::Identity());
    const Eigen::Matrix3d root = covariance.llt().matrixL();
    for (int c = 0; c < 3; ++c) alone_std[c] = std::sqrt(covariance(c, c));
    const ChainForceRow row =
        ComputeChainForceRowFromAngles(scenario.model, 0.0, theta, Eigen::MatrixXd(covariance));
    ASSERT_TRUE(row.solved);
    const double spread = LeastFrictionSpread(scenario.model, theta, root, &random);
    EXPECT_NEAR(row.least_friction_std, spread, 0.1 * spread) << "row " << k;
    const double independent =
        ComputeChainForceRowFromAngles(scenario.model, 0.0, theta, alone_std).least_friction_std;
    EXPECT_GT(independent, 1.5 * spread) << "row " << k;
    // A diagonal covariance is the std version's independent noise.
    const ChainForceRow diagonal = ComputeChainForceRowFromAngles(
        scenario.model, 0.0, theta, Eigen::MatrixXd(covariance.diagonal().asDiagonal()));
    EXPECT_NEAR(diagonal.least_friction_std, independent, 1e-12 * independent);
    EXPECT_EQ(diagonal.least_friction, row.least_friction);
  }
  std::vector<double> theta(3);
  for (int c = 0; c < 3; ++c) theta[c] = result.truth[50][layout.theta_column(c)];
  // Known angles: std 0; a covariance of the wrong size or not finite: no forces.
  EXPECT_EQ(ComputeChainForceRowFromAngles(scenario.model, 0.0, theta, Eigen::MatrixXd::Zero(3, 3))
                .least_friction_std,
            0.0);
  EXPECT_FALSE(
      ComputeChainForceRowFromAngles(scenario.model, 0.0, theta, Eigen::MatrixXd::Identity(2, 2))
          .solved);
  // Where no distribution holds the object (mu_least inf) its std is NaN
  // with a covariance as with the stds, not 0 (0 means known exactly).
  bool cannot_rest = false;
  for (int draw = 0; draw < 4000 && !cannot_rest; ++draw) {
    std::vector<double> off = theta;
    for (double& v : off) v += random.Uniform() - 0.5;
    const ChainForceRow with_std = ComputeChainForceRowFromAngles(scenario.model, 0.0, off, sigma);
    if (!with_std.solved || !(with_std.flags & ChainForceFlag::kChainCannotRest)) continue;
    cannot_rest = true;
    EXPECT_TRUE(std::isinf(with_std.least_friction));
    EXPECT_TRUE(std::isnan(with_std.least_friction_std));
    const ChainForceRow with_covariance = ComputeChainForceRowFromAngles(
        scenario.model, 0.0, off, Eigen::MatrixXd(Eigen::MatrixXd::Identity(3, 3) * sigma * sigma));
    EXPECT_TRUE(std::isinf(with_covariance.least_friction));
    EXPECT_TRUE(std::isnan(with_covariance.least_friction_std));
  }
  EXPECT_TRUE(cannot_rest) << "no draw where the object cannot rest";
  Eigen::MatrixXd not_finite = Eigen::MatrixXd::Identity(3, 3) * sigma * sigma;
  not_finite(0, 2) = std::numeric_limits<double>::quiet_NaN();
  const ChainForceRow refused = ComputeChainForceRowFromAngles(scenario.model, 0.0, theta, not_finite);
  EXPECT_FALSE(refused.solved);
  EXPECT_TRUE(refused.flags & ChainForceFlag::kSingular);
}

// The file of M arms: a header and rows of as many fields.
TEST(ChainForces, TheForceFileOfMArmsHasAFieldPerColumn) {
  const Scenario scenario = ThreeArmsWithMasses();
  const ChainSimulationResult result = testing::SimulatedChain(scenario, 5);
  const std::string header = FormatChainForceHeader(3);
  EXPECT_EQ(header.rfind("t,N1,N2,N3,F1,F2,F3,mu1_required,", 0), 0u) << header;
  EXPECT_NE(header.find(",mu3_required,mu_least,mu_least_std,flags\n"),
            std::string::npos)
      << header;
  std::vector<double> theta(3);
  for (int c = 0; c < 3; ++c) theta[c] = result.truth[0][result.layout.theta_column(c)];
  std::string text;
  AppendChainForceRow(ComputeChainForceRowFromAngles(scenario.model, 0.0, theta, 0.01), &text);
  EXPECT_EQ(std::count(text.begin(), text.end(), ','), std::count(header.begin(), header.end(), ','));
}

}  // namespace
}  // namespace cradle
