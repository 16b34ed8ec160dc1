#include "cradle/contact_forces.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "Eigen/Core"
#include "unsupported/Eigen/AutoDiff"

#include "model/contact_forces_internal.h"
#include "util/normal_cdf.h"

namespace cradle {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool AllFinite(const Eigen::Vector2d& v) { return v.allFinite(); }

void SetError(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
}

using internal::ForcesT;

bool CheckConfiguration(double theta1, double theta2, const Eigen::Vector2d& l,
                        const ContactForceOptions& options, std::string* error) {
  if (!std::isfinite(theta1) || !std::isfinite(theta2) || !AllFinite(l)) {
    SetError(error, "contact forces: contact angles or link lengths are not finite");
    return false;
  }
  const double s = std::sin(theta2 - theta1);
  if (!(std::abs(s) >= options.min_abs_sin)) {
    std::ostringstream why;
    why << "contact forces: singular geometry: |sin(theta2 - theta1)| = "
        << std::abs(s) << " < " << options.min_abs_sin
        << " (links nearly parallel: the friction forces are undetermined)";
    SetError(error, why.str());
    return false;
  }
  for (int i = 0; i < 2; ++i) {
    if (!(l(i) >= options.min_contact_distance_m)) {
      std::ostringstream why;
      why << "contact forces: contact " << i + 1 << " at joint 3: l" << i + 1
          << " = " << l(i) << " m < " << options.min_contact_distance_m
          << " m (the normal force is unbounded)";
      SetError(error, why.str());
      return false;
    }
  }
  return true;
}

void FillFrictionAndFlags(const ContactGeometry* geometry,
                          const ObjectModel* object, const Eigen::Vector2d& l,
                          ContactForces* forces) {
  for (int i = 0; i < 2; ++i) {
    const double normal = forces->normal_force_n(i);
    const double friction = forces->friction_force_n(i);
    if (normal > 0.0) {
      forces->required_friction(i) = std::abs(friction) / normal;
    } else {
      forces->required_friction(i) = kInf;
      forces->flags |= i == 0 ? ContactForceFlag::kContact1Opening
                              : ContactForceFlag::kContact2Opening;
    }
    if (object != nullptr && std::isfinite(object->friction_coefficients(i)) &&
        !(forces->required_friction(i) <= object->friction_coefficients(i))) {
      forces->flags |= i == 0 ? ContactForceFlag::kFriction1Exceeded
                              : ContactForceFlag::kFriction2Exceeded;
    }
    if (geometry != nullptr && l(i) > geometry->link_lengths_m(i)) {
      forces->flags |= ContactForceFlag::kContactOffLink;
    }
  }
}

}  // namespace

bool ContactGeometry::IsValid(std::string* error) const {
  if (!(std::isfinite(arm_radius_m) && arm_radius_m > 0.0)) {
    SetError(error, "arm_radius_m must be finite and > 0");
    return false;
  }
  if (!AllFinite(arm_offset_m)) {
    SetError(error, "arm_offset_m must be finite");
    return false;
  }
  if (!(AllFinite(link_lengths_m) && link_lengths_m.minCoeff() > 0.0)) {
    SetError(error, "link_lengths_m must be finite and > 0");
    return false;
  }
  return true;
}

bool ObjectModel::IsValid(const ContactGeometry& geometry,
                          std::string* error) const {
  if (!geometry.IsValid(error)) return false;
  if (!(AllFinite(link_masses_kg) && link_masses_kg.minCoeff() > 0.0)) {
    SetError(error, "link_masses_kg must be finite and > 0");
    return false;
  }
  const Eigen::Vector2d q = ResolvedCentersOfMass(geometry);
  for (int i = 0; i < 2; ++i) {
    if (!(std::isfinite(q(i)) && q(i) >= 0.0 &&
          q(i) <= geometry.link_lengths_m(i))) {
      SetError(error,
               "centers_of_mass_m must lie on the links, in [0, a_i] m from joint 3 "
               "(NaN: a_i / 2)");
      return false;
    }
  }
  if (!AllFinite(gravity_mps2)) {
    SetError(error, "gravity_mps2 must be finite");
    return false;
  }
  for (int i = 0; i < 2; ++i) {
    if (!std::isnan(friction_coefficients(i)) &&
        !(std::isfinite(friction_coefficients(i)) &&
          friction_coefficients(i) >= 0.0)) {
      SetError(error, "friction_coefficients must be >= 0 and finite, or NaN (not given)");
      return false;
    }
  }
  if (!(AllFinite(link_masses_std_kg) && link_masses_std_kg.minCoeff() >= 0.0 &&
        AllFinite(centers_of_mass_std_m) &&
        centers_of_mass_std_m.minCoeff() >= 0.0)) {
    SetError(error, "link_masses_std_kg and centers_of_mass_std_m must be finite and >= 0");
    return false;
  }
  const Eigen::Vector2d inertia = ResolvedInertias(geometry);
  if (!(AllFinite(inertia) && inertia.minCoeff() >= 0.0)) {
    SetError(error, "link_inertias_kgm2 must be finite and >= 0, or NaN (uniform rod)");
    return false;
  }
  return true;
}

Eigen::Vector2d ObjectModel::ResolvedCentersOfMass(
    const ContactGeometry& geometry) const {
  Eigen::Vector2d q = centers_of_mass_m;
  for (int i = 0; i < 2; ++i) {
    if (std::isnan(q(i))) q(i) = 0.5 * geometry.link_lengths_m(i);
  }
  return q;
}

Eigen::Vector2d ObjectModel::ResolvedInertias(
    const ContactGeometry& geometry) const {
  Eigen::Vector2d inertia = link_inertias_kgm2;
  for (int i = 0; i < 2; ++i) {
    if (std::isnan(inertia(i))) {
      inertia(i) = link_masses_kg(i) * geometry.link_lengths_m(i) *
                   geometry.link_lengths_m(i) / 12.0;
    }
  }
  return inertia;
}

bool ContactForceOptions::IsValid(std::string* error) const {
  if (!(std::isfinite(min_abs_sin) && min_abs_sin > 0.0 && min_abs_sin < 1.0)) {
    SetError(error, "min_abs_sin must be in (0, 1)");
    return false;
  }
  if (!(std::isfinite(min_contact_distance_m) && min_contact_distance_m > 0.0)) {
    SetError(error, "min_contact_distance_m must be finite and > 0");
    return false;
  }
  if (!(std::isfinite(inertial_ratio_threshold) && inertial_ratio_threshold > 0.0)) {
    SetError(error, "inertial_ratio_threshold must be finite and > 0");
    return false;
  }
  return true;
}

bool SolveContactForces(double theta1, double theta2, const Eigen::Vector2d& l,
                        const Eigen::Vector2d& centers_of_mass_m,
                        const LinkLoads& loads, const ContactForceOptions& options,
                        ContactForces* forces, std::string* error) {
  if (forces == nullptr) {
    SetError(error, "contact forces: no output");
    return false;
  }
  if (!options.IsValid(error)) return false;
  if (!AllFinite(centers_of_mass_m) || !AllFinite(loads.force1_n) ||
      !AllFinite(loads.force2_n) || !AllFinite(loads.couple_nm)) {
    SetError(error, "contact forces: loads or centres of mass are not finite");
    return false;
  }
  if (!CheckConfiguration(theta1, theta2, l, options, error)) return false;
  Eigen::Matrix<double, 6, 1> y;
  ForcesT<double>(theta1, theta2, l(0), l(1), centers_of_mass_m(0),
                  centers_of_mass_m(1), loads.force1_n, loads.force2_n,
                  loads.couple_nm(0), loads.couple_nm(1), &y);
  ContactForces result;
  result.normal_force_n = y.segment<2>(0);
  result.friction_force_n = y.segment<2>(2);
  result.joint_force_n = y.segment<2>(4);
  FillFrictionAndFlags(nullptr, nullptr, l, &result);
  *forces = result;
  return true;
}

bool SolveContactForces(double theta1, double theta2, const Eigen::Vector2d& l,
                        const ContactGeometry& geometry,
                        const ObjectModel& object,
                        const ContactForceOptions& options,
                        ContactForces* forces, std::string* error) {
  if (!object.IsValid(geometry, error)) return false;
  LinkLoads loads;
  loads.force1_n = object.link_masses_kg(0) * object.gravity_mps2;
  loads.force2_n = object.link_masses_kg(1) * object.gravity_mps2;
  ContactForces result;
  if (!SolveContactForces(theta1, theta2, l,
                          object.ResolvedCentersOfMass(geometry), loads, options,
                          &result, error)) {
    return false;
  }
  result.flags = 0;
  FillFrictionAndFlags(&geometry, &object, l, &result);
  *forces = result;
  return true;
}

bool ContactForceJacobian(double theta1, double theta2, const Eigen::Vector2d& l,
                          const ContactGeometry& geometry,
                          const ObjectModel& object,
                          const ContactForceOptions& options,
                          ForceJacobian* jacobian, std::string* error) {
  if (jacobian == nullptr) {
    SetError(error, "contact forces: no output");
    return false;
  }
  if (!options.IsValid(error) || !object.IsValid(geometry, error)) return false;
  if (!CheckConfiguration(theta1, theta2, l, options, error)) return false;
  using Derivatives = Eigen::Matrix<double, kForceParameterCount, 1>;
  using Ad = Eigen::AutoDiffScalar<Derivatives>;
  const Eigen::Vector2d q = object.ResolvedCentersOfMass(geometry);
  const Ad a_theta1(theta1, kForceParameterCount, 0);
  const Ad a_theta2(theta2, kForceParameterCount, 1);
  const Ad a_l1(l(0), kForceParameterCount, 2);
  const Ad a_l2(l(1), kForceParameterCount, 3);
  const Ad a_m1(object.link_masses_kg(0), kForceParameterCount, 4);
  const Ad a_m2(object.link_masses_kg(1), kForceParameterCount, 5);
  const Ad a_q1(q(0), kForceParameterCount, 6);
  const Ad a_q2(q(1), kForceParameterCount, 7);
  const Vector2<Ad> g(Ad(object.gravity_mps2(0), Derivatives::Zero()),
                      Ad(object.gravity_mps2(1), Derivatives::Zero()));
  const Vector2<Ad> f1 = a_m1 * g;
  const Vector2<Ad> f2 = a_m2 * g;
  const Ad zero(0.0, Derivatives::Zero());
  Eigen::Matrix<Ad, 6, 1> y;
  ForcesT<Ad>(a_theta1, a_theta2, a_l1, a_l2, a_q1, a_q2, f1, f2, zero, zero,
              &y);
  for (int r = 0; r < kForceOutputCount; ++r) {
    jacobian->row(r) = y(r).derivatives().transpose();
  }
  return true;
}

double StandardNormalCdf(double z) { return internal::StandardNormalCdf(z); }

double FrictionExceededProbability(double normal_mean, double friction_mean,
                                   const Eigen::Matrix2d& covariance,
                                   double friction_coefficient) {
  const double mu = friction_coefficient;
  const double var_n = std::max(0.0, covariance(0, 0));
  const double var_f = std::max(0.0, covariance(1, 1));
  const double cov_nf = 0.5 * (covariance(0, 1) + covariance(1, 0));
  // Z1 = F - mu N, Z2 = -F - mu N; held = {Z1 <= 0, Z2 <= 0}.
  const double mean1 = friction_mean - mu * normal_mean;
  const double mean2 = -friction_mean - mu * normal_mean;
  const double var1 = std::max(0.0, var_f - 2.0 * mu * cov_nf + mu * mu * var_n);
  const double var2 = std::max(0.0, var_f + 2.0 * mu * cov_nf + mu * mu * var_n);
  const double cov12 = mu * mu * var_n - var_f;
  const double sd1 = std::sqrt(var1), sd2 = std::sqrt(var2);
  const double tiny = 1e-300;
  // P(Z <= 0) for a scalar Gaussian, with a zero variance as a step.
  const auto below_zero = [](double mean, double sd) {
    if (sd <= 0.0) return mean <= 0.0 ? 1.0 : 0.0;
    return StandardNormalCdf(-mean / sd);
  };
  double held;
  if (sd1 <= tiny && sd2 <= tiny) {
    held = (mean1 <= 0.0 && mean2 <= 0.0) ? 1.0 : 0.0;
  } else if (sd1 <= tiny) {
    held = mean1 <= 0.0 ? below_zero(mean2, sd2) : 0.0;
  } else if (sd2 <= tiny) {
    held = mean2 <= 0.0 ? below_zero(mean1, sd1) : 0.0;
  } else {
    const double rho = std::max(-1.0, std::min(1.0, cov12 / (sd1 * sd2)));
    held = internal::BivariateNormalCdf(-mean1 / sd1, -mean2 / sd2, rho);
  }
  return std::max(0.0, std::min(1.0, 1.0 - held));
}

namespace internal {

void FillForceUncertainty(const Eigen::Vector2d& friction_coefficients,
                          ContactForceEstimate* estimate) {
  const auto sd = [estimate](int i) {
    return std::sqrt(std::max(0.0, estimate->covariance(i, i)));
  };
  estimate->normal_force_std_n << sd(0), sd(1);
  estimate->friction_force_std_n << sd(2), sd(3);
  estimate->joint_force_std_n << sd(4), sd(5);

  for (int i = 0; i < 2; ++i) {
    const double normal = estimate->forces.normal_force_n(i);
    const double friction = estimate->forces.friction_force_n(i);
    Eigen::Matrix2d nf;  // Cov of (N_i, F_i)
    nf << estimate->covariance(i, i), estimate->covariance(i, 2 + i),
        estimate->covariance(2 + i, i), estimate->covariance(2 + i, 2 + i);
    // mu = |F| / N: d mu = (sign(F) dF - mu dN) / N.
    if (normal > 0.0) {
      const double mu = estimate->forces.required_friction(i);
      const double sign = friction >= 0.0 ? 1.0 : -1.0;
      const Eigen::Vector2d grad(-mu / normal, sign / normal);
      estimate->required_friction_std(i) =
          std::sqrt(std::max(0.0, grad.dot(nf * grad)));
    } else {
      estimate->required_friction_std(i) = kInf;
    }
    const double sd_n = std::sqrt(std::max(0.0, nf(0, 0)));
    estimate->opening_probability(i) =
        sd_n > 0.0 ? StandardNormalCdf(-normal / sd_n) : (normal <= 0.0 ? 1.0 : 0.0);
  }
  estimate->has_slip_probability =
      std::isfinite(friction_coefficients(0)) ||
      std::isfinite(friction_coefficients(1));
  for (int i = 0; i < 2; ++i) {
    if (std::isfinite(friction_coefficients(i))) {
      Eigen::Matrix2d nf;
      nf << estimate->covariance(i, i), estimate->covariance(i, 2 + i),
          estimate->covariance(2 + i, i), estimate->covariance(2 + i, 2 + i);
      estimate->slip_probability(i) = FrictionExceededProbability(
          estimate->forces.normal_force_n(i), estimate->forces.friction_force_n(i), nf,
          friction_coefficients(i));
    }
  }
}

}  // namespace internal

bool ContactForcesWithCovariance(const StateVector& x,
                                 const StateMatrix& covariance,
                                 const ContactGeometry& geometry,
                                 const ObjectModel& object,
                                 const ContactForceOptions& options,
                                 ContactForceEstimate* estimate,
                                 std::string* error) {
  if (estimate == nullptr) {
    SetError(error, "contact forces: no output");
    return false;
  }
  if (!x.allFinite() || !covariance.allFinite()) {
    SetError(error, "contact forces: the state or its covariance is not finite");
    return false;
  }
  const double theta1 = x(StateIndex::kTheta), theta2 = x(StateIndex::kTheta + 1);
  const Eigen::Vector2d l = x.segment<2>(StateIndex::kL);
  ContactForceEstimate result;
  if (!SolveContactForces(theta1, theta2, l, geometry, object, options,
                          &result.forces, error)) {
    return false;
  }
  ForceJacobian jacobian;
  if (!ContactForceJacobian(theta1, theta2, l, geometry, object, options,
                            &jacobian, error)) {
    return false;
  }
  // P = blkdiag(Sigma_x over (theta1, theta2, l1, l2), diag(sigma_m^2, sigma_q^2)).
  const int state_index[4] = {StateIndex::kTheta, StateIndex::kTheta + 1,
                              StateIndex::kL, StateIndex::kL + 1};
  Eigen::Matrix<double, kForceParameterCount, kForceParameterCount> p =
      Eigen::Matrix<double, kForceParameterCount, kForceParameterCount>::Zero();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      p(r, c) = 0.5 * (covariance(state_index[r], state_index[c]) +
                       covariance(state_index[c], state_index[r]));
    }
  }
  for (int i = 0; i < 2; ++i) {
    p(4 + i, 4 + i) = object.link_masses_std_kg(i) * object.link_masses_std_kg(i);
    p(6 + i, 6 + i) =
        object.centers_of_mass_std_m(i) * object.centers_of_mass_std_m(i);
  }
  result.covariance = jacobian * p * jacobian.transpose();
  internal::FillForceUncertainty(object.friction_coefficients, &result);

  InertialLoads inertial;
  if (ComputeInertialLoads(x, geometry, object, Eigen::Vector2d::Zero(), options,
                           &inertial, nullptr)) {
    result.inertial_ratio = inertial.inertial_ratio;
    if (inertial.inertial_ratio.maxCoeff() > options.inertial_ratio_threshold) {
      result.forces.flags |= ContactForceFlag::kInertialNotNegligible;
    }
  }
  *estimate = result;
  return true;
}

bool SolveLinkAccelerations(const Eigen::Vector2d& theta,
                            const Eigen::Vector2d& theta_dot,
                            const Eigen::Vector2d& theta_ddot,
                            const Eigen::Vector2d& l,
                            const Eigen::Vector2d& l_dot, double arm_radius_m,
                            const Eigen::Vector2d& arm_offset_ddot_mps2,
                            double min_abs_sin, Eigen::Vector2d* l_ddot,
                            std::string* error) {
  if (l_ddot == nullptr) {
    SetError(error, "link accelerations: no output");
    return false;
  }
  if (!theta.allFinite() || !theta_dot.allFinite() || !theta_ddot.allFinite() ||
      !l.allFinite() || !l_dot.allFinite() || !std::isfinite(arm_radius_m) ||
      !arm_offset_ddot_mps2.allFinite()) {
    SetError(error, "link accelerations: input is not finite");
    return false;
  }
  const double s = std::sin(theta(1) - theta(0));
  if (!(std::abs(s) >= min_abs_sin)) {
    std::ostringstream why;
    why << "link accelerations: singular geometry: |sin(theta2 - theta1)| = "
        << std::abs(s) << " < " << min_abs_sin;
    SetError(error, why.str());
    return false;
  }
  const double r = arm_radius_m;
  const double s1 = std::sin(theta(0)), c1 = std::cos(theta(0));
  const double s2 = std::sin(theta(1)), c2 = std::cos(theta(1));
  const double w1 = theta_dot(0), w2 = theta_dot(1);
  Eigen::Matrix2d a_dot, b, b_dot;
  a_dot << c1 * w1, c2 * w2, s1 * w1, s2 * w2;
  b << r * s1 + l(0) * c1, -r * s2 + l(1) * c2, -r * c1 + l(0) * s1,
      r * c2 + l(1) * s2;
  b_dot << (r * c1 - l(0) * s1) * w1 + l_dot(0) * c1,
      (-r * c2 - l(1) * s2) * w2 + l_dot(1) * c2,
      (r * s1 + l(0) * c1) * w1 + l_dot(0) * s1,
      (-r * s2 + l(1) * c2) * w2 + l_dot(1) * s2;
  const Eigen::Vector2d rhs =
      a_dot * l_dot + b_dot * theta_dot + b * theta_ddot + arm_offset_ddot_mps2;
  // A l'' = -rhs, A^-1 = [-c2 -s2; c1 s1] / S.
  (*l_ddot)(0) = (c2 * rhs(0) + s2 * rhs(1)) / s;
  (*l_ddot)(1) = -(c1 * rhs(0) + s1 * rhs(1)) / s;
  return true;
}

bool ComputeInertialLoads(const StateVector& x, const ContactGeometry& geometry,
                          const ObjectModel& object,
                          const Eigen::Vector2d& arm_offset_ddot_mps2,
                          const ContactForceOptions& options,
                          InertialLoads* inertial, std::string* error) {
  if (inertial == nullptr) {
    SetError(error, "inertial loads: no output");
    return false;
  }
  if (!options.IsValid(error) || !object.IsValid(geometry, error)) return false;
  if (!x.allFinite()) {
    SetError(error, "inertial loads: the state is not finite");
    return false;
  }
  const Eigen::Vector2d theta = x.segment<2>(StateIndex::kTheta);
  const Eigen::Vector2d w = x.segment<2>(StateIndex::kThetaDot);
  const Eigen::Vector2d w_dot = x.segment<2>(StateIndex::kThetaDdot);
  const Eigen::Vector2d l = x.segment<2>(StateIndex::kL);
  const Eigen::Vector2d l_dot = x.segment<2>(StateIndex::kLDot);
  InertialLoads result;
  if (!SolveLinkAccelerations(theta, w, w_dot, l, l_dot, geometry.arm_radius_m,
                              arm_offset_ddot_mps2, options.min_abs_sin,
                              &result.link_accelerations_m, error)) {
    return false;
  }
  const Eigen::Vector2d q = object.ResolvedCentersOfMass(geometry);
  const Eigen::Vector2d inertia = object.ResolvedInertias(geometry);
  const double r = geometry.arm_radius_m;
  const Eigen::Vector2d& l_ddot = result.link_accelerations_m;
  const Eigen::Vector2d n1(std::cos(theta(0)), std::sin(theta(0)));
  const Eigen::Vector2d n2(std::cos(theta(1)), std::sin(theta(1)));
  const Eigen::Vector2d u1 = Link1Direction(theta(0));
  const Eigen::Vector2d u2 = Link2Direction(theta(1));
  const double e1 = l(0) - q(0), e2 = l(1) - q(1);
  result.com_accelerations_mps2.col(0) =
      (r * w_dot(0) + l_ddot(0) - e1 * w(0) * w(0)) * u1 -
      (r * w(0) * w(0) + 2.0 * l_dot(0) * w(0) + e1 * w_dot(0)) * n1;
  result.com_accelerations_mps2.col(1) =
      arm_offset_ddot_mps2 +
      (l_ddot(1) - r * w_dot(1) - e2 * w(1) * w(1)) * u2 +
      (2.0 * l_dot(1) * w(1) - r * w(1) * w(1) + e2 * w_dot(1)) * n2;
  const Eigen::Vector2d& g = object.gravity_mps2;
  const Eigen::Vector2d& m = object.link_masses_kg;
  result.loads.force1_n = m(0) * (g - result.com_accelerations_mps2.col(0));
  result.loads.force2_n = m(1) * (g - result.com_accelerations_mps2.col(1));
  result.loads.couple_nm << -inertia(0) * w_dot(0), -inertia(1) * w_dot(1);
  const double g_norm = g.norm();
  for (int i = 0; i < 2; ++i) {
    if (g_norm > 0.0) {
      const double force_ratio = result.com_accelerations_mps2.col(i).norm() / g_norm;
      const double gravity_moment = m(i) * g_norm * q(i);
      const double moment_ratio =
          gravity_moment > 0.0 ? inertia(i) * std::abs(w_dot(i)) / gravity_moment
                               : (w_dot(i) != 0.0 ? kInf : 0.0);
      result.inertial_ratio(i) = std::max(force_ratio, moment_ratio);
    } else {
      result.inertial_ratio(i) = kInf;
    }
  }
  *inertial = result;
  return true;
}

}  // namespace cradle
