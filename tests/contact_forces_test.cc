#include "cradle/contact_forces.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "Eigen/Cholesky"
#include "Eigen/LU"
#include "Eigen/QR"
#include "cradle/kinematics.h"
#include "cradle/state.h"

namespace cradle {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a(0) * b(1) - a(1) * b(0);
}

ContactGeometry TestGeometry() {
  ContactGeometry geometry;
  geometry.arm_radius_m = 0.10;
  geometry.arm_offset_m = Eigen::Vector2d(-0.60, 0.0);
  geometry.link_lengths_m = Eigen::Vector2d(0.80, 0.80);
  return geometry;
}

ObjectModel TestObject() {
  ObjectModel object;
  object.link_masses_kg = Eigen::Vector2d(1.0, 1.0);
  return object;
}

Eigen::Vector2d LinkLengths(double theta1, double theta2,
                            const ContactGeometry& geometry) {
  Eigen::Vector2d l;
  EXPECT_TRUE(SolveLinkLengths<double>(theta1, theta2, geometry.arm_radius_m,
                                       geometry.arm_offset_m, 1e-6, &l));
  return l;
}

// Independent formulation: both links' force balances and moment balances
// about the base origin (not joint 3), positions from eqs. 7, 8. Unknowns
// z = (N1, F1, N2, F2, Jx, Jy); A z = rhs.
void FullSystem(double theta1, double theta2, const Eigen::Vector2d& l,
                const ContactGeometry& geometry, const Eigen::Vector2d& q,
                const Eigen::Vector2d& f1, const Eigen::Vector2d& f2,
                Eigen::Matrix<double, 6, 6>* a, Eigen::Matrix<double, 6, 1>* rhs) {
  const Eigen::Vector2d n1(std::cos(theta1), std::sin(theta1));
  const Eigen::Vector2d n2(std::cos(theta2), std::sin(theta2));
  const Eigen::Vector2d u1 = Link1Direction(theta1);
  const Eigen::Vector2d u2 = Link2Direction(theta2);
  const Eigen::Vector2d s1 = ContactPoint1(theta1, geometry.arm_radius_m);
  const Eigen::Vector2d s2 =
      ContactPoint2(theta2, geometry.arm_radius_m, geometry.arm_offset_m);
  const Eigen::Vector2d p3 = JointFromRightArm(theta1, l(0), geometry.arm_radius_m);
  const Eigen::Vector2d p3_left =
      JointFromLeftArm(theta2, l(1), geometry.arm_radius_m, geometry.arm_offset_m);
  EXPECT_LT((p3 - p3_left).norm(), 1e-12);
  const Eigen::Vector2d g1 = p3 - q(0) * u1;  // centres of mass
  const Eigen::Vector2d g2 = p3 - q(1) * u2;
  a->setZero();
  // Link 1: N1 n1 + F1 u1 + J = -f1.
  a->block<2, 1>(0, 0) = n1;
  a->block<2, 1>(0, 1) = u1;
  a->block<2, 2>(0, 4) = Eigen::Matrix2d::Identity();
  // About the origin: s1 x (N1 n1 + F1 u1) + p3 x J + g1 x f1 = 0.
  (*a)(2, 0) = Cross(s1, n1);
  (*a)(2, 1) = Cross(s1, u1);
  (*a)(2, 4) = -p3(1);
  (*a)(2, 5) = p3(0);
  // Link 2: N2 n2 + F2 u2 - J = -f2.
  a->block<2, 1>(3, 2) = n2;
  a->block<2, 1>(3, 3) = u2;
  a->block<2, 2>(3, 4) = -Eigen::Matrix2d::Identity();
  (*a)(5, 2) = Cross(s2, n2);
  (*a)(5, 3) = Cross(s2, u2);
  (*a)(5, 4) = p3(1);
  (*a)(5, 5) = -p3(0);
  *rhs << -f1, -Cross(g1, f1), -f2, -Cross(g2, f2);
}

Eigen::Matrix<double, 6, 1> Unknowns(const ContactForces& forces) {
  Eigen::Matrix<double, 6, 1> z;
  z << forces.normal_force_n(0), forces.friction_force_n(0),
      forces.normal_force_n(1), forces.friction_force_n(1),
      forces.joint_force_n(0), forces.joint_force_n(1);
  return z;
}

TEST(ContactForces, ClosedFormMatchesFullLinearSystem) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> angle1(95.0 * kDeg, 175.0 * kDeg);
  std::uniform_real_distribution<double> angle2(5.0 * kDeg, 85.0 * kDeg);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const ContactGeometry geometry = TestGeometry();
  int tested = 0;
  double max_rel_error = 0.0, max_rel_residual = 0.0;
  for (int trial = 0; trial < 5000 && tested < 1000; ++trial) {
    const double theta1 = angle1(rng), theta2 = angle2(rng);
    if (std::abs(std::sin(theta2 - theta1)) < 0.05) continue;
    Eigen::Vector2d l;
    if (!SolveLinkLengths<double>(theta1, theta2, geometry.arm_radius_m,
                                  geometry.arm_offset_m, 1e-6, &l)) {
      continue;
    }
    if (l.minCoeff() < 0.02 || l.maxCoeff() > 0.78) continue;
    ObjectModel object;
    object.link_masses_kg = Eigen::Vector2d(0.2 + 2.0 * unit(rng), 0.2 + 2.0 * unit(rng));
    object.centers_of_mass_m = Eigen::Vector2d(0.8 * unit(rng), 0.8 * unit(rng));
    const double g_angle = -kPi / 2 + 0.6 * (unit(rng) - 0.5);
    object.gravity_mps2 = 9.81 * Eigen::Vector2d(std::cos(g_angle), std::sin(g_angle));
    ContactForces forces;
    std::string error;
    ASSERT_TRUE(SolveContactForces(theta1, theta2, l, geometry, object,
                                   ContactForceOptions(), &forces, &error))
        << error;
    Eigen::Matrix<double, 6, 6> a;
    Eigen::Matrix<double, 6, 1> rhs;
    FullSystem(theta1, theta2, l, geometry, object.centers_of_mass_m,
               object.link_masses_kg(0) * object.gravity_mps2,
               object.link_masses_kg(1) * object.gravity_mps2, &a, &rhs);
    const Eigen::Matrix<double, 6, 1> z_lu = a.fullPivLu().solve(rhs);
    const Eigen::Matrix<double, 6, 1> z = Unknowns(forces);
    const double rel_error = (z - z_lu).norm() / z_lu.norm();
    const double rel_residual =
        (a * z - rhs).norm() / (a.norm() * z.norm() + rhs.norm());
    EXPECT_LE(rel_error, 1e-9) << "theta " << theta1 << " " << theta2;
    EXPECT_LE(rel_residual, 1e-9);
    max_rel_error = std::max(max_rel_error, rel_error);
    max_rel_residual = std::max(max_rel_residual, rel_residual);
    ++tested;
  }
  EXPECT_EQ(tested, 1000);
  std::printf("closed form vs 6x6 FullPivLU over %d configurations: max rel error %.3g, "
              "max rel residual %.3g\n",
              tested, max_rel_error, max_rel_residual);
}

TEST(ContactForces, GeneralLoadsMatchFullLinearSystem) {
  // With couples: the 6x6 system gets tau_i on the moment rows.
  const ContactGeometry geometry = TestGeometry();
  const double theta1 = 150 * kDeg, theta2 = 50 * kDeg;
  const Eigen::Vector2d l = LinkLengths(theta1, theta2, geometry);
  LinkLoads loads;
  loads.force1_n = Eigen::Vector2d(1.5, -7.0);
  loads.force2_n = Eigen::Vector2d(-0.5, -12.0);
  loads.couple_nm = Eigen::Vector2d(0.3, -0.2);
  const Eigen::Vector2d q(0.35, 0.5);
  ContactForces forces;
  std::string error;
  ASSERT_TRUE(SolveContactForces(theta1, theta2, l, q, loads,
                                 ContactForceOptions(), &forces, &error))
      << error;
  Eigen::Matrix<double, 6, 6> a;
  Eigen::Matrix<double, 6, 1> rhs;
  FullSystem(theta1, theta2, l, geometry, q, loads.force1_n, loads.force2_n, &a,
             &rhs);
  rhs(2) -= loads.couple_nm(0);
  rhs(5) -= loads.couple_nm(1);
  const Eigen::Matrix<double, 6, 1> z_qr = a.colPivHouseholderQr().solve(rhs);
  EXPECT_LE((Unknowns(forces) - z_qr).norm() / z_qr.norm(), 1e-9);
}

TEST(ContactForces, MirrorSymmetricConfiguration) {
  // Arms symmetric about x = -0.3 (the mirror line of the two centres),
  // theta2 = pi - theta1, equal links and masses: the mirror maps n1 to n2
  // and u1 to u2, so N1 = N2, F1 = F2 and J (on link 1) is horizontal.
  const ContactGeometry geometry = TestGeometry();
  ObjectModel object = TestObject();
  object.link_masses_kg = Eigen::Vector2d(0.7, 0.7);
  for (double theta1_deg : {100.0, 120.0, 135.0, 160.0, 175.0}) {
    const double theta1 = theta1_deg * kDeg, theta2 = kPi - theta1;
    const Eigen::Vector2d l = LinkLengths(theta1, theta2, geometry);
    ASSERT_NEAR(l(0), l(1), 1e-12);
    ContactForces forces;
    std::string error;
    ASSERT_TRUE(SolveContactForces(theta1, theta2, l, geometry, object,
                                   ContactForceOptions(), &forces, &error))
        << error;
    const double scale = forces.normal_force_n.norm() + forces.friction_force_n.norm();
    EXPECT_NEAR(forces.normal_force_n(0), forces.normal_force_n(1), 1e-12 * scale);
    EXPECT_NEAR(forces.friction_force_n(0), forces.friction_force_n(1), 1e-12 * scale);
    EXPECT_NEAR(forces.joint_force_n(1), 0.0, 1e-12 * scale);
    EXPECT_GT(forces.normal_force_n(0), 0.0);
  }
}

TEST(ContactForces, HandComputedCase) {
  // theta = (135 deg, 45 deg), r_a = 0.1 m, r_rl = (-0.6, 0) m, m_i = 1 kg,
  // q_i = a_i / 2 = 0.4 m, g = (0, -9.81).
  // Joint 3 is on the mirror line x = -0.3:
  //   -0.1 / sqrt2 - l / sqrt2 = -0.3  =>  l = 0.3 sqrt2 - 0.1 = 0.324264 m.
  // n1 = (-1, 1)/sqrt2, so n1 . g = -9.81/sqrt2; eq. (1):
  //   N = q m g / (sqrt2 l) = 0.4 * 9.81 * 0.707107 / 0.324264 = 8.556875 N.
  // Link 1's vertical balance with J horizontal (symmetry), u1 = (-1, -1)/sqrt2:
  //   N/sqrt2 - F/sqrt2 - m g = 0  =>  F = N - sqrt2 m g = -5.316560 N
  // (friction pushes link 1 up, away from joint 3), mu = |F|/N = 0.621320.
  // Horizontal: Jx = (N + F)/sqrt2 = 2.291248 N (link 2 pushes link 1 to +x).
  const ContactGeometry geometry = TestGeometry();
  const ObjectModel object = TestObject();
  const Eigen::Vector2d l = LinkLengths(135 * kDeg, 45 * kDeg, geometry);
  EXPECT_NEAR(l(0), 0.324264, 1e-6);
  ContactForces forces;
  std::string error;
  ASSERT_TRUE(SolveContactForces(135 * kDeg, 45 * kDeg, l, geometry, object,
                                 ContactForceOptions(), &forces, &error));
  EXPECT_NEAR(forces.normal_force_n(0), 8.556875, 1e-6);
  EXPECT_NEAR(forces.normal_force_n(1), 8.556875, 1e-6);
  EXPECT_NEAR(forces.friction_force_n(0), -5.316560, 1e-6);
  EXPECT_NEAR(forces.friction_force_n(1), -5.316560, 1e-6);
  EXPECT_NEAR(forces.required_friction(0), 0.621320, 1e-6);
  EXPECT_NEAR(forces.joint_force_n(0), 2.291248, 1e-6);
  EXPECT_NEAR(forces.joint_force_n(1), 0.0, 1e-9);
  EXPECT_EQ(forces.flags, 0u);

  // Available friction below the required: flagged.
  ObjectModel slippery = object;
  slippery.friction_coefficients = Eigen::Vector2d(0.5, 0.7);
  ASSERT_TRUE(SolveContactForces(135 * kDeg, 45 * kDeg, l, geometry, slippery,
                                 ContactForceOptions(), &forces, &error));
  EXPECT_EQ(forces.flags, ContactForceFlag::kFriction1Exceeded);
}

TEST(ContactForces, ContactOpeningIsFlagged) {
  // Gravity along +y (the object upside down): the arms would have to pull.
  const ContactGeometry geometry = TestGeometry();
  ObjectModel object = TestObject();
  object.gravity_mps2 = Eigen::Vector2d(0.0, 9.81);
  const Eigen::Vector2d l = LinkLengths(135 * kDeg, 45 * kDeg, geometry);
  ContactForces forces;
  std::string error;
  ASSERT_TRUE(SolveContactForces(135 * kDeg, 45 * kDeg, l, geometry, object,
                                 ContactForceOptions(), &forces, &error));
  EXPECT_LT(forces.normal_force_n.maxCoeff(), 0.0);
  EXPECT_TRUE(forces.flags & ContactForceFlag::kContact1Opening);
  EXPECT_TRUE(forces.flags & ContactForceFlag::kContact2Opening);
  EXPECT_TRUE(std::isinf(forces.required_friction(0)));
  EXPECT_FALSE(std::isnan(forces.required_friction(1)));
}

TEST(ContactForces, SingularConfigurationFailsWithoutNan) {
  const ContactGeometry geometry = TestGeometry();
  const ObjectModel object = TestObject();
  const ContactForceOptions options;
  ContactForces forces;
  forces.normal_force_n = Eigen::Vector2d(-123.0, -123.0);
  std::string error;
  // Parallel links: theta1 = theta2 (and theta1 = theta2 + pi).
  for (double d_theta : {0.0, 1e-4, kPi, kPi - 1e-4}) {
    error.clear();
    EXPECT_FALSE(SolveContactForces(100 * kDeg, 100 * kDeg + d_theta,
                                    Eigen::Vector2d(0.3, 0.3), geometry, object,
                                    options, &forces, &error));
    EXPECT_NE(error.find("singular"), std::string::npos) << error;
    EXPECT_EQ(forces.normal_force_n(0), -123.0);  // untouched
  }
  // A contact at joint 3.
  EXPECT_FALSE(SolveContactForces(135 * kDeg, 45 * kDeg, Eigen::Vector2d(0.0, 0.3),
                                  geometry, object, options, &forces, &error));
  EXPECT_NE(error.find("joint 3"), std::string::npos) << error;
  // Not finite.
  EXPECT_FALSE(SolveContactForces(std::nan(""), 45 * kDeg, Eigen::Vector2d(0.3, 0.3),
                                  geometry, object, options, &forces, &error));
  // Bad object.
  ObjectModel bad = object;
  bad.link_masses_kg(1) = -1.0;
  EXPECT_FALSE(SolveContactForces(135 * kDeg, 45 * kDeg, Eigen::Vector2d(0.3, 0.3),
                                  geometry, bad, options, &forces, &error));
  EXPECT_EQ(forces.normal_force_n(0), -123.0);

  // With covariance: false too, estimate untouched.
  StateVector x = StateVector::Zero();
  x(0) = 100 * kDeg;
  x(1) = 100 * kDeg;
  x(4) = 0.3;
  x(5) = 0.3;
  ContactForceEstimate estimate;
  estimate.normal_force_std_n(0) = -7.0;
  EXPECT_FALSE(ContactForcesWithCovariance(x, StateMatrix::Identity() * 1e-6,
                                           geometry, object, options, &estimate,
                                           &error));
  EXPECT_EQ(estimate.normal_force_std_n(0), -7.0);
  EXPECT_NE(error.find("singular"), std::string::npos);
}

TEST(ContactForces, JacobianMatchesCentralDifferences) {
  const ContactGeometry geometry = TestGeometry();
  ObjectModel object = TestObject();
  object.link_masses_kg = Eigen::Vector2d(0.8, 1.3);
  object.centers_of_mass_m = Eigen::Vector2d(0.3, 0.45);
  object.gravity_mps2 = Eigen::Vector2d(0.8, -9.7);
  const ContactForceOptions options;
  for (const auto& angles : {Eigen::Vector2d(135 * kDeg, 45 * kDeg),
                             Eigen::Vector2d(160 * kDeg, 70 * kDeg),
                             Eigen::Vector2d(110 * kDeg, 20 * kDeg)}) {
    const Eigen::Vector2d l = LinkLengths(angles(0), angles(1), geometry) +
                              Eigen::Vector2d(0.01, -0.02);  // off eq. 11 too
    ForceJacobian jacobian;
    std::string error;
    ASSERT_TRUE(ContactForceJacobian(angles(0), angles(1), l, geometry, object,
                                     options, &jacobian, &error))
        << error;
    Eigen::Matrix<double, 8, 1> p;
    p << angles, l, object.link_masses_kg, object.centers_of_mass_m;
    const auto evaluate = [&](const Eigen::Matrix<double, 8, 1>& pp) {
      ObjectModel o = object;
      o.link_masses_kg = pp.segment<2>(4);
      o.centers_of_mass_m = pp.segment<2>(6);
      ContactForces forces;
      EXPECT_TRUE(SolveContactForces(pp(0), pp(1), pp.segment<2>(2), geometry, o,
                                     options, &forces, nullptr));
      Eigen::Matrix<double, 6, 1> y;
      y << forces.normal_force_n, forces.friction_force_n, forces.joint_force_n;
      return y;
    };
    ForceJacobian numeric;
    for (int c = 0; c < 8; ++c) {
      const double h = 1e-6;
      Eigen::Matrix<double, 8, 1> plus = p, minus = p;
      plus(c) += h;
      minus(c) -= h;
      numeric.col(c) = (evaluate(plus) - evaluate(minus)) / (2 * h);
    }
    const double scale = numeric.cwiseAbs().maxCoeff();
    EXPECT_LE((jacobian - numeric).cwiseAbs().maxCoeff(), 1e-6 * scale)
        << "analytic\n" << jacobian << "\nnumeric\n" << numeric;
  }
}

// A covariance over (theta1, theta2, l1, l2) as the direct solve of eq. 11
// gives it: l = L(theta), so Sigma_l = G Sigma_theta G^T (+ a little), with
// the theta-l cross terms Sigma_theta G^T; embedded in a 12 x 12 state
// covariance with the other entries independent.
StateMatrix CorrelatedCovariance(double theta1, double theta2,
                                 const ContactGeometry& geometry,
                                 double sigma_theta) {
  Eigen::Matrix2d g;
  const double h = 1e-7;
  for (int c = 0; c < 2; ++c) {
    Eigen::Vector2d plus(theta1, theta2), minus(theta1, theta2);
    plus(c) += h;
    minus(c) -= h;
    g.col(c) = (LinkLengths(plus(0), plus(1), geometry) -
                LinkLengths(minus(0), minus(1), geometry)) /
               (2 * h);
  }
  Eigen::Matrix2d sigma_theta_m;
  sigma_theta_m << 1.0, 0.3, 0.3, 1.0;
  sigma_theta_m *= sigma_theta * sigma_theta;
  StateMatrix covariance = StateMatrix::Identity() * 1e-4;
  covariance.block<2, 2>(0, 0) = sigma_theta_m;
  covariance.block<2, 2>(4, 4) =
      g * sigma_theta_m * g.transpose() + Eigen::Matrix2d::Identity() * 1e-8;
  covariance.block<2, 2>(0, 4) = sigma_theta_m * g.transpose();
  covariance.block<2, 2>(4, 0) = g * sigma_theta_m;
  return covariance;
}

StateVector StateAt(double theta1, double theta2, const ContactGeometry& geometry) {
  StateVector x = StateVector::Zero();
  x(StateIndex::kTheta) = theta1;
  x(StateIndex::kTheta + 1) = theta2;
  x.segment<2>(StateIndex::kL) = LinkLengths(theta1, theta2, geometry);
  return x;
}

TEST(ContactForces, PropagatedStdMatchesMonteCarlo) {
  const ContactGeometry geometry = TestGeometry();
  ObjectModel object = TestObject();
  object.link_masses_kg = Eigen::Vector2d(1.0, 1.4);
  object.link_masses_std_kg = Eigen::Vector2d(0.01, 0.02);
  object.centers_of_mass_m = Eigen::Vector2d(0.4, 0.35);
  object.centers_of_mass_std_m = Eigen::Vector2d(0.004, 0.003);
  const ContactForceOptions options;
  const double theta1 = 140 * kDeg, theta2 = 55 * kDeg;
  const StateVector x = StateAt(theta1, theta2, geometry);
  const StateMatrix covariance =
      CorrelatedCovariance(theta1, theta2, geometry, 0.3 * kDeg);
  ContactForceEstimate estimate;
  std::string error;
  ASSERT_TRUE(ContactForcesWithCovariance(x, covariance, geometry, object, options,
                                          &estimate, &error))
      << error;

  // Ignoring the theta-l correlation would give a different std: the test
  // below can tell.
  StateMatrix diagonal = covariance.diagonal().asDiagonal();
  ContactForceEstimate uncorrelated;
  ASSERT_TRUE(ContactForcesWithCovariance(x, diagonal, geometry, object, options,
                                          &uncorrelated, &error));
  const double differs =
      (uncorrelated.normal_force_std_n.array() / estimate.normal_force_std_n.array() - 1.0)
          .abs()
          .maxCoeff();
  EXPECT_GT(differs, 0.10);

  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Matrix<double, 12, 12> chol = covariance.llt().matrixL();
  const int samples = 100000;
  std::vector<Eigen::Matrix<double, 6, 1>> draws;
  draws.reserve(samples);
  for (int k = 0; k < samples; ++k) {
    StateVector z;
    for (int i = 0; i < 12; ++i) z(i) = normal(rng);
    const StateVector xs = x + chol * z;
    ObjectModel os = object;
    for (int i = 0; i < 2; ++i) {
      os.link_masses_kg(i) += object.link_masses_std_kg(i) * normal(rng);
      os.centers_of_mass_m(i) += object.centers_of_mass_std_m(i) * normal(rng);
    }
    ContactForces forces;
    ASSERT_TRUE(SolveContactForces(xs(0), xs(1), xs.segment<2>(4), geometry, os,
                                   options, &forces, &error));
    Eigen::Matrix<double, 6, 1> y;
    y << forces.normal_force_n, forces.friction_force_n, forces.required_friction;
    draws.push_back(y);
  }
  Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
  for (const auto& y : draws) mean += y;
  mean /= samples;
  Eigen::Matrix<double, 6, 1> var = Eigen::Matrix<double, 6, 1>::Zero();
  for (const auto& y : draws) var += (y - mean).cwiseAbs2();
  var /= (samples - 1);
  Eigen::Matrix<double, 6, 1> propagated;
  propagated << estimate.normal_force_std_n, estimate.friction_force_std_n,
      estimate.required_friction_std;
  const char* names[6] = {"N1", "N2", "F1", "F2", "mu1", "mu2"};
  for (int i = 0; i < 6; ++i) {
    const double ratio = std::sqrt(var(i)) / propagated(i);
    std::printf("%s: propagated std %.5g, Monte Carlo %.5g, ratio %.4f\n", names[i],
                propagated(i), std::sqrt(var(i)), ratio);
    EXPECT_NEAR(ratio, 1.0, 0.05) << names[i];
  }
}

TEST(ContactForces, FrictionExceededProbabilityMatchesMonteCarlo) {
  struct Case {
    double n, f, var_n, var_f, cov_nf, mu;
  };
  const std::vector<Case> cases = {
      {8.0, -5.0, 0.5, 0.4, 0.3, 0.62},    // near the cone edge, correlated
      {8.0, 2.0, 0.5, 0.4, -0.3, 0.5},     // well inside
      {1.0, 0.2, 0.8, 0.3, 0.1, 0.4},      // near opening: N < 0 region matters
      {-0.5, 0.0, 0.5, 0.5, 0.0, 0.8},     // mostly open
      {5.0, 0.0, 1.0, 1e-12, 0.0, 0.1},    // F nearly known
      {5.0, 0.5, 1e-14, 0.2, 0.0, 0.1},    // N nearly known
  };
  std::mt19937_64 rng(99);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (const Case& c : cases) {
    Eigen::Matrix2d cov;
    cov << c.var_n, c.cov_nf, c.cov_nf, c.var_f;
    const double p = FrictionExceededProbability(c.n, c.f, cov, c.mu);
    const Eigen::Matrix2d chol = (cov + 1e-300 * Eigen::Matrix2d::Identity()).llt().matrixL();
    const int samples = 400000;
    int exceeded = 0;
    for (int k = 0; k < samples; ++k) {
      const Eigen::Vector2d s =
          Eigen::Vector2d(c.n, c.f) + chol * Eigen::Vector2d(normal(rng), normal(rng));
      if (std::abs(s(1)) > c.mu * s(0)) ++exceeded;
    }
    const double p_mc = static_cast<double>(exceeded) / samples;
    const double tolerance = 4.0 * std::sqrt(std::max(p * (1 - p), 1e-6) / samples);
    std::printf("p_slip formula %.5f, Monte Carlo %.5f (N %.2g F %.2g mu %.2g)\n", p, p_mc,
                c.n, c.f, c.mu);
    EXPECT_NEAR(p, p_mc, tolerance);
  }
}

TEST(ContactForces, SlipProbabilityFromStateMatchesMonteCarlo) {
  // The whole chain: state draws through the nonlinear statics, against the
  // Gaussian (first-order) slip probability. Friction set near the required.
  const ContactGeometry geometry = TestGeometry();
  ObjectModel object = TestObject();
  object.link_masses_std_kg = Eigen::Vector2d(0.02, 0.02);
  const ContactForceOptions options;
  const double theta1 = 135 * kDeg, theta2 = 48 * kDeg;
  const StateVector x = StateAt(theta1, theta2, geometry);
  const StateMatrix covariance =
      CorrelatedCovariance(theta1, theta2, geometry, 0.5 * kDeg);
  ContactForceEstimate estimate;
  std::string error;
  ASSERT_TRUE(ContactForcesWithCovariance(x, covariance, geometry, object, options,
                                          &estimate, &error));
  // Available friction one std above the required (contact 1) and half a std
  // below it (contact 2): slip probabilities near 0.16 and 0.69.
  object.friction_coefficients =
      estimate.forces.required_friction +
      Eigen::Vector2d(1.0, -0.5).cwiseProduct(estimate.required_friction_std);
  ASSERT_TRUE(ContactForcesWithCovariance(x, covariance, geometry, object, options,
                                          &estimate, &error));
  ASSERT_TRUE(estimate.has_slip_probability);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Matrix<double, 12, 12> chol = covariance.llt().matrixL();
  const int samples = 100000;
  int exceeded[2] = {0, 0};
  for (int k = 0; k < samples; ++k) {
    StateVector z;
    for (int i = 0; i < 12; ++i) z(i) = normal(rng);
    const StateVector xs = x + chol * z;
    ObjectModel os = object;
    for (int i = 0; i < 2; ++i) os.link_masses_kg(i) += 0.02 * normal(rng);
    ContactForces forces;
    ASSERT_TRUE(SolveContactForces(xs(0), xs(1), xs.segment<2>(4), geometry, os,
                                   options, &forces, &error));
    for (int i = 0; i < 2; ++i) {
      if (std::abs(forces.friction_force_n(i)) >
          object.friction_coefficients(i) * forces.normal_force_n(i)) {
        ++exceeded[i];
      }
    }
  }
  for (int i = 0; i < 2; ++i) {
    const double p_mc = static_cast<double>(exceeded[i]) / samples;
    std::printf("contact %d: p_slip propagated %.4f, Monte Carlo through the statics %.4f\n",
                i + 1, estimate.slip_probability(i), p_mc);
    EXPECT_GT(estimate.slip_probability(i), 0.02);  // a case that says something
    EXPECT_LT(estimate.slip_probability(i), 0.98);
    EXPECT_NEAR(estimate.slip_probability(i), p_mc, 0.015);
  }
}

// --- Inertial terms ---------------------------------------------------------

struct Trajectory {
  Eigen::Vector2d theta0, w0, alpha, jerk;
  Eigen::Vector2d offset0, offset_v, offset_a;  // r_rl(t), quadratic
  Eigen::Vector2d Theta(double t) const {
    return theta0 + w0 * t + 0.5 * alpha * t * t + jerk * t * t * t / 6.0;
  }
  Eigen::Vector2d ThetaDot(double t) const {
    return w0 + alpha * t + 0.5 * jerk * t * t;
  }
  Eigen::Vector2d ThetaDdot(double t) const { return alpha + jerk * t; }
  Eigen::Vector2d Offset(double t) const {
    return offset0 + offset_v * t + 0.5 * offset_a * t * t;
  }
  Eigen::Vector2d OffsetDot(double t) const { return offset_v + offset_a * t; }
};

Eigen::Vector2d LengthsAt(const Trajectory& trajectory, double t, double r) {
  const Eigen::Vector2d theta = trajectory.Theta(t);
  Eigen::Vector2d l;
  EXPECT_TRUE(SolveLinkLengths<double>(theta(0), theta(1), r, trajectory.Offset(t),
                                       1e-6, &l));
  return l;
}

TEST(ContactForces, LinkAccelerationsMatchFiniteDifferences) {
  const double r = 0.1;
  Trajectory trajectory;
  trajectory.theta0 = Eigen::Vector2d(135 * kDeg, 45 * kDeg);
  trajectory.w0 = Eigen::Vector2d(-0.5, 0.7);
  trajectory.alpha = Eigen::Vector2d(-1.5, 1.0);
  trajectory.jerk = Eigen::Vector2d(0.8, -0.4);
  for (const Eigen::Vector2d& offset_a :
       {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(0.3, -0.2)}) {
    trajectory.offset0 = Eigen::Vector2d(-0.6, 0.0);
    trajectory.offset_v = offset_a.norm() > 0 ? Eigen::Vector2d(0.05, 0.02)
                                              : Eigen::Vector2d(0.0, 0.0);
    trajectory.offset_a = offset_a;
    for (double t : {0.0, 0.3, 0.7}) {
      const Eigen::Vector2d theta = trajectory.Theta(t);
      const Eigen::Vector2d w = trajectory.ThetaDot(t);
      const Eigen::Vector2d l = LengthsAt(trajectory, t, r);
      Eigen::Vector2d l_dot;
      ASSERT_TRUE(SolveLinkVelocities<double>(theta(0), theta(1), l(0), l(1), w(0),
                                              w(1), r, trajectory.OffsetDot(t), 1e-6,
                                              &l_dot));
      Eigen::Vector2d l_ddot;
      std::string error;
      ASSERT_TRUE(SolveLinkAccelerations(theta, w, trajectory.ThetaDdot(t), l, l_dot,
                                         r, offset_a, 1e-6, &l_ddot, &error))
          << error;
      const double h = 1e-4;
      const Eigen::Vector2d fd = (LengthsAt(trajectory, t + h, r) - 2.0 * l +
                                  LengthsAt(trajectory, t - h, r)) /
                                 (h * h);
      EXPECT_LE((l_ddot - fd).norm(), 1e-5 * (1.0 + fd.norm()))
          << "t " << t << " analytic " << l_ddot.transpose() << " fd " << fd.transpose();
      // l' from the velocity solve against a difference of l too.
      const Eigen::Vector2d fd_dot =
          (LengthsAt(trajectory, t + h, r) - LengthsAt(trajectory, t - h, r)) / (2 * h);
      EXPECT_LE((l_dot - fd_dot).norm(), 1e-5 * (1.0 + fd_dot.norm()))
          << "t " << t << " l_dot " << l_dot.transpose() << " fd " << fd_dot.transpose();
    }
  }
}

TEST(ContactForces, CentreOfMassAccelerationsMatchFiniteDifferences) {
  ContactGeometry geometry = TestGeometry();
  ObjectModel object = TestObject();
  object.centers_of_mass_m = Eigen::Vector2d(0.45, 0.2);
  const double r = geometry.arm_radius_m;
  Trajectory trajectory;
  trajectory.theta0 = Eigen::Vector2d(140 * kDeg, 50 * kDeg);
  trajectory.w0 = Eigen::Vector2d(-0.6, 0.9);
  trajectory.alpha = Eigen::Vector2d(2.0, -1.2);
  trajectory.jerk = Eigen::Vector2d(0.0, 0.0);
  trajectory.offset0 = geometry.arm_offset_m;
  trajectory.offset_v = Eigen::Vector2d(0.04, -0.03);
  trajectory.offset_a = Eigen::Vector2d(0.2, 0.1);
  const auto com = [&](double t) {
    const Eigen::Vector2d theta = trajectory.Theta(t);
    const Eigen::Vector2d l = LengthsAt(trajectory, t, r);
    Eigen::Matrix2d p;
    p.col(0) = JointFromRightArm(theta(0), l(0), r) -
               object.centers_of_mass_m(0) * Link1Direction(theta(0));
    p.col(1) = JointFromLeftArm(theta(1), l(1), r, trajectory.Offset(t)) -
               object.centers_of_mass_m(1) * Link2Direction(theta(1));
    return p;
  };
  const double t = 0.4;
  StateVector x = StateVector::Zero();
  x.segment<2>(StateIndex::kTheta) = trajectory.Theta(t);
  x.segment<2>(StateIndex::kThetaDot) = trajectory.ThetaDot(t);
  x.segment<2>(StateIndex::kThetaDdot) = trajectory.ThetaDdot(t);
  const Eigen::Vector2d l = LengthsAt(trajectory, t, r);
  x.segment<2>(StateIndex::kL) = l;
  Eigen::Vector2d l_dot;
  ASSERT_TRUE(SolveLinkVelocities<double>(x(0), x(1), l(0), l(1), x(2), x(3), r,
                                          trajectory.OffsetDot(t), 1e-6, &l_dot));
  x.segment<2>(StateIndex::kLDot) = l_dot;
  geometry.arm_offset_m = trajectory.Offset(t);
  InertialLoads inertial;
  std::string error;
  ASSERT_TRUE(ComputeInertialLoads(x, geometry, object, trajectory.offset_a,
                                   ContactForceOptions(), &inertial, &error))
      << error;
  const double h = 1e-4;
  const Eigen::Matrix2d fd = (com(t + h) - 2.0 * com(t) + com(t - h)) / (h * h);
  EXPECT_LE((inertial.com_accelerations_mps2 - fd).norm(), 1e-5 * (1.0 + fd.norm()))
      << "analytic\n" << inertial.com_accelerations_mps2 << "\nfd\n" << fd;
  EXPECT_GT(inertial.inertial_ratio.maxCoeff(), 0.0);
  // d'Alembert loads enter the statics as a load.
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector2d f =
        i == 0 ? inertial.loads.force1_n : inertial.loads.force2_n;
    EXPECT_LE((f - object.link_masses_kg(i) *
                       (object.gravity_mps2 - inertial.com_accelerations_mps2.col(i)))
                  .norm(),
              1e-12);
  }
}

TEST(ContactForces, InertialFlagFollowsTheRatio) {
  const ContactGeometry geometry = TestGeometry();
  const ObjectModel object = TestObject();
  StateVector x = StateAt(135 * kDeg, 45 * kDeg, geometry);
  const StateMatrix covariance = StateMatrix::Identity() * 1e-8;
  ContactForceEstimate estimate;
  std::string error;
  // At rest: no inertial terms.
  ASSERT_TRUE(ContactForcesWithCovariance(x, covariance, geometry, object,
                                          ContactForceOptions(), &estimate, &error));
  EXPECT_EQ(estimate.inertial_ratio.maxCoeff(), 0.0);
  EXPECT_FALSE(estimate.forces.flags & ContactForceFlag::kInertialNotNegligible);
  // Fast rolling: w = 3 rad/s gives r_a w^2 alone ~ 0.9 m/s^2 (~ 9 % of g)
  // and more from the link terms.
  x(StateIndex::kThetaDot) = -3.0;
  x(StateIndex::kThetaDot + 1) = 3.0;
  Eigen::Vector2d l_dot;
  ASSERT_TRUE(SolveLinkVelocities<double>(x(0), x(1), x(4), x(5), x(2), x(3), 0.1,
                                          Eigen::Vector2d::Zero(), 1e-6, &l_dot));
  x.segment<2>(StateIndex::kLDot) = l_dot;
  ASSERT_TRUE(ContactForcesWithCovariance(x, covariance, geometry, object,
                                          ContactForceOptions(), &estimate, &error));
  EXPECT_GT(estimate.inertial_ratio.maxCoeff(), 0.1);
  EXPECT_TRUE(estimate.forces.flags & ContactForceFlag::kInertialNotNegligible);
}

TEST(ContactForces, OptionsAndModelValidation) {
  std::string error;
  EXPECT_TRUE(ContactForceOptions().IsValid(&error));
  ContactForceOptions options;
  options.min_abs_sin = 0.0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_FALSE(ContactGeometry().IsValid(&error));  // NaN defaults: must be set
  EXPECT_TRUE(TestGeometry().IsValid(&error));
  ObjectModel object = TestObject();
  EXPECT_TRUE(object.IsValid(TestGeometry(), &error)) << error;
  object.centers_of_mass_m = Eigen::Vector2d(0.9, 0.4);  // past a_1 = 0.8
  EXPECT_FALSE(object.IsValid(TestGeometry(), &error));
  object = TestObject();
  object.friction_coefficients(0) = -0.1;
  EXPECT_FALSE(object.IsValid(TestGeometry(), &error));
  EXPECT_EQ(TestObject().ResolvedCentersOfMass(TestGeometry()), Eigen::Vector2d(0.4, 0.4));
}

}  // namespace
}  // namespace cradle
