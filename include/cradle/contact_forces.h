// Quasi-static contact forces on the two-link object, their uncertainty, and
// the probability that the available friction cannot hold a contact.
// Eigen only. See docs/contact_forces.md for the derivation in full.
//
// Symbols (base frame b = right-arm frame, taken as inertial; model.md):
//   n_i = (cos theta_i, sin theta_i)  outward normal at contact s_i: the arm
//                                     pushes link i along +n_i with N_i.
//   u_1 = (-s1,  c1), u_2 = (s2, -c2) unit vector along link i from its
//                                     contact towards joint 3 (eqs. 7, 8).
//   F_i                               friction on link i along +u_i (N).
//   J                                 force on link 1 from link 2 at joint 3
//                                     (link 2 gets -J); the joint is a pin:
//                                     no moment.
//   q_i                               centre of mass of link i, at p3 - q_i u_i
//                                     (q_i metres from joint 3 towards the
//                                     contact and beyond; default a_i / 2).
//   f_i, tau_i                        applied load on link i other than the
//                                     contact and the joint: a force through
//                                     its centre of mass and a couple
//                                     (quasi-static: f_i = m_i g, tau_i = 0;
//                                     with d'Alembert terms:
//                                     f_i = m_i (g - a_i), tau_i = -I_i theta_i'').
//   cross(a, b) = a_x b_y - a_y b_x.
//
// Per link, force and moment (about joint 3) balances: 6 equations in
// N1, F1, N2, F2, Jx, Jy:
//
//   link 1:  N1 n1 + F1 u1 + J + f1 = 0
//            cross(-l1 u1, N1 n1) + cross(-q1 u1, f1) + tau1 = 0
//   link 2:  N2 n2 + F2 u2 - J + f2 = 0
//            cross(-l2 u2, N2 n2) + cross(-q2 u2, f2) + tau2 = 0
//
// F_i and J pass through joint 3 and drop out of the moments. With
// cross(u1, v) = -n1 . v and cross(u2, v) = +n2 . v:
//
//   N1 = -(q1 n1 . f1 + tau1) / l1                                  (1)
//   N2 =  (tau2 - q2 n2 . f2) / l2                                  (2)
//
// The sum of the two force balances eliminates J:
//
//   F1 u1 + F2 u2 = b,   b = -(N1 n1 + N2 n2 + f1 + f2)
//
// and since n1 . u1 = n2 . u2 = 0, n2 . u1 = n1 . u2 = sin(theta2 - theta1) = S
// (the determinant of eq. 11):
//
//   F1 = (n2 . b) / S,   F2 = (n1 . b) / S                          (3)
//   J  = -(N1 n1 + F1 u1 + f1)                                      (4)
//
// Singular where eq. 11 is (S -> 0: parallel links) and where a contact
// reaches joint 3 (l_i -> 0). Required friction mu_i = |F_i| / N_i; N_i <= 0
// means the contact would open (mu_i is then +infinity and flagged).
#ifndef CRADLE_CONTACT_FORCES_H_
#define CRADLE_CONTACT_FORCES_H_

#include <cstdint>
#include <limits>
#include <string>

#include "Eigen/Core"
#include "cradle/export.h"
#include "cradle/kinematics.h"
#include "cradle/state.h"

namespace cradle {

// The arms and the object's link lengths, base frame.
struct CRADLE_EXPORT ContactGeometry {
  double arm_radius_m = std::numeric_limits<double>::quiet_NaN();  // r_a > 0
  // r_rl = left-arm centre minus right-arm centre.
  Eigen::Vector2d arm_offset_m =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  // a_1, a_2 > 0: joint 3 to each free end.
  Eigen::Vector2d link_lengths_m =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());

  bool IsValid(std::string* error) const;
};

// Mass properties of the object, and the friction available at the contacts.
struct CRADLE_EXPORT ObjectModel {
  // m_1, m_2 > 0.
  Eigen::Vector2d link_masses_kg =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  // q_i: centre of mass of link i, metres from joint 3 along the link towards
  // its contact and free end, in [0, a_i]. NaN: a_i / 2 (uniform link).
  Eigen::Vector2d centers_of_mass_m =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  // g in the base frame.
  Eigen::Vector2d gravity_mps2 = Eigen::Vector2d(0.0, -9.81);
  // Available (static) friction coefficient at each contact, >= 0. NaN: not
  // given (no slip probability, no friction flag).
  Eigen::Vector2d friction_coefficients =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  // 1-sigma tolerances of the masses and centres of mass, independent
  // Gaussians, >= 0 (default 0: known exactly).
  Eigen::Vector2d link_masses_std_kg = Eigen::Vector2d::Zero();
  Eigen::Vector2d centers_of_mass_std_m = Eigen::Vector2d::Zero();
  // I_i about the centre of mass (inertial terms only). NaN: uniform rod,
  // m_i a_i^2 / 12.
  Eigen::Vector2d link_inertias_kgm2 =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());

  // Checks against the geometry (centres of mass within the links).
  bool IsValid(const ContactGeometry& geometry, std::string* error) const;
  // q_i with the NaN default resolved.
  Eigen::Vector2d ResolvedCentersOfMass(const ContactGeometry& geometry) const;
  // I_i with the NaN default resolved.
  Eigen::Vector2d ResolvedInertias(const ContactGeometry& geometry) const;
};

struct CRADLE_EXPORT ContactForceOptions {
  // |sin(theta2 - theta1)| below this: singular (as eq. 11's solve).
  double min_abs_sin = kDefaultMinAbsSin;
  // l_i below this (m): the contact is at joint 3, N_i unbounded: singular.
  double min_contact_distance_m = 1e-3;
  // kInertialNotNegligible when an inertial / gravity ratio exceeds this.
  double inertial_ratio_threshold = 0.1;

  bool IsValid(std::string* error) const;
};

// Bits of ContactForces::flags. A flagged value is still finite unless the
// bit says otherwise.
struct ContactForceFlag {
  enum : std::uint32_t {
    kContact1Opening = 1u << 0,  // N1 <= 0: contact 1 would open (mu1 = +inf)
    kContact2Opening = 1u << 1,  // N2 <= 0
    kSingular = 1u << 2,         // |S| < min_abs_sin or l_i < min_contact_distance
                                 // (no forces: the solve returns false)
    kFriction1Exceeded = 1u << 3,  // mu1 required > available (or N1 <= 0)
    kFriction2Exceeded = 1u << 4,
    kInertialNotNegligible = 1u << 5,  // d'Alembert / gravity > threshold:
                                       // the quasi-static numbers are off
    kContactOffLink = 1u << 6,  // l_i > a_i: the contact is past a free end
  };
};

// Forces at one sample (N, base frame for J).
struct ContactForces {
  Eigen::Vector2d normal_force_n = Eigen::Vector2d::Zero();    // N1, N2
  Eigen::Vector2d friction_force_n = Eigen::Vector2d::Zero();  // F1, F2 along u_i
  Eigen::Vector2d joint_force_n = Eigen::Vector2d::Zero();     // J on link 1
  // |F_i| / N_i; +infinity when N_i <= 0.
  Eigen::Vector2d required_friction = Eigen::Vector2d::Zero();
  std::uint32_t flags = 0;  // ContactForceFlag bits
};

// Applied loads other than contacts and joint (see the symbols above).
struct LinkLoads {
  Eigen::Vector2d force1_n = Eigen::Vector2d::Zero();  // f_1, through q_1
  Eigen::Vector2d force2_n = Eigen::Vector2d::Zero();  // f_2, through q_2
  Eigen::Vector2d couple_nm = Eigen::Vector2d::Zero();  // tau_1, tau_2 (ccw +)
};

// Eqs. (1)-(4) for a general load. l = (l1, l2) m, centers_of_mass = (q1, q2).
// false (and *forces untouched) with a message on non-finite input or a
// singular configuration.
CRADLE_EXPORT bool SolveContactForces(double theta1, double theta2, const Eigen::Vector2d& l,
                                      const Eigen::Vector2d& centers_of_mass_m,
                                      const LinkLoads& loads, const ContactForceOptions& options,
                                      ContactForces* forces, std::string* error);

// Quasi-static: f_i = m_i g, tau_i = 0. Also sets the opening, friction and
// off-link flags from the object's available friction and link lengths.
CRADLE_EXPORT bool SolveContactForces(double theta1, double theta2, const Eigen::Vector2d& l,
                                      const ContactGeometry& geometry, const ObjectModel& object,
                                      const ContactForceOptions& options, ContactForces* forces,
                                      std::string* error);

// The inputs the forces depend on, in this order, and the outputs:
//   p = (theta1, theta2, l1, l2, m1, m2, q1, q2)
//   y = (N1, N2, F1, F2, Jx, Jy)
inline constexpr int kForceParameterCount = 8;
inline constexpr int kForceOutputCount = 6;
using ForceJacobian =
    Eigen::Matrix<double, kForceOutputCount, kForceParameterCount>;

// dy/dp of the quasi-static forces (forward-mode automatic differentiation).
CRADLE_EXPORT bool ContactForceJacobian(double theta1, double theta2, const Eigen::Vector2d& l,
                                        const ContactGeometry& geometry, const ObjectModel& object,
                                        const ContactForceOptions& options, ForceJacobian* jacobian,
                                        std::string* error);

// Quasi-static forces with first-order uncertainty.
struct ContactForceEstimate {
  ContactForces forces;  // at the mean
  // Covariance of y = (N1, N2, F1, F2, Jx, Jy).
  Eigen::Matrix<double, kForceOutputCount, kForceOutputCount> covariance =
      Eigen::Matrix<double, kForceOutputCount, kForceOutputCount>::Zero();
  Eigen::Vector2d normal_force_std_n = Eigen::Vector2d::Zero();
  Eigen::Vector2d friction_force_std_n = Eigen::Vector2d::Zero();
  Eigen::Vector2d joint_force_std_n = Eigen::Vector2d::Zero();
  // Std of mu_i = |F_i| / N_i; +infinity when N_i <= 0.
  Eigen::Vector2d required_friction_std = Eigen::Vector2d::Zero();
  // P(|F_i| > mu_avail N_i) under the Gaussian of (N_i, F_i): the contact
  // cannot be held by friction (it slides or opens). NaN at a contact whose
  // available friction is not given (has_slip_probability: at least one is).
  Eigen::Vector2d slip_probability =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  bool has_slip_probability = false;
  // P(N_i <= 0) under the Gaussian of N_i.
  Eigen::Vector2d opening_probability = Eigen::Vector2d::Zero();
  // Inertial / gravity ratio of each link (see InertialLoads); the
  // kInertialNotNegligible flag compares its max with the threshold.
  Eigen::Vector2d inertial_ratio = Eigen::Vector2d::Zero();
};

// Forces at the state's (theta, l), their std by first-order propagation of
// the state's full covariance (the theta, l block with its correlations:
// entries 0, 1, 4, 5) and the object's tolerances (independent):
//
//   Cov(y) = G P G^T,  G = dy/dp,  P = blkdiag(Sigma_x[theta, l], diag(sigma_m^2, sigma_q^2))
//
// Also fills the inertial ratio from the state's rates and accelerations
// (theta_ddot is zero under the constant-velocity prior: the ratio then has
// the velocity terms only) with the arms at rest relative to each other.
CRADLE_EXPORT bool ContactForcesWithCovariance(const StateVector& x, const StateMatrix& covariance,
                                               const ContactGeometry& geometry,
                                               const ObjectModel& object,
                                               const ContactForceOptions& options,
                                               ContactForceEstimate* estimate, std::string* error);

// P(|F| > mu N) for (N, F) Gaussian with the given mean and covariance
// (entries (0, 0) = Var N, (1, 1) = Var F):
//
//   slip = {F - mu N > 0} union {-F - mu N > 0}
//   P(slip) = 1 - P(Z1 <= 0, Z2 <= 0),  Z1 = F - mu N,  Z2 = -F - mu N,
//
// (Z1, Z2) jointly Gaussian: E Z1 = F - mu N, E Z2 = -F - mu N,
// Var Z1,2 = Var F -/+ 2 mu Cov(N, F) + mu^2 Var N,
// Cov(Z1, Z2) = mu^2 Var N - Var F. Exact for the Gaussian (no
// approximation beyond the Gaussian itself); degenerate variances handled.
CRADLE_EXPORT double FrictionExceededProbability(double normal_mean, double friction_mean,
                                                 const Eigen::Matrix2d& covariance,
                                                 double friction_coefficient);

// Standard normal CDF.
CRADLE_EXPORT double StandardNormalCdf(double z);

// --- Inertial terms -----------------------------------------------------------

// l'' from eq. 17 differentiated once more in time:
//
//   A l'' + A' l' + B' theta' + B theta'' + r_rl'' = 0,
//   A = [s1 s2; -c1 -c2],  B = [r_a s1 + l1 c1, -r_a s2 + l2 c2;
//                               -r_a c1 + l1 s1,  r_a c2 + l2 s2]   (eq. 17)
//   A' = [c1 w1, c2 w2; s1 w1, s2 w2]                (w_i = theta_i')
//   B' = [(r_a c1 - l1 s1) w1 + l1' c1, (-r_a c2 - l2 s2) w2 + l2' c2;
//         (r_a s1 + l1 c1) w1 + l1' s1, (-r_a s2 + l2 c2) w2 + l2' s2]
//
// solved as eq. 11 is (A^-1 = [-c2 -s2; c1 s1] / S). false when singular.
CRADLE_EXPORT bool SolveLinkAccelerations(
    const Eigen::Vector2d& theta, const Eigen::Vector2d& theta_dot,
    const Eigen::Vector2d& theta_ddot, const Eigen::Vector2d& l, const Eigen::Vector2d& l_dot,
    double arm_radius_m, const Eigen::Vector2d& arm_offset_ddot_mps2, double min_abs_sin,
    Eigen::Vector2d* l_ddot, std::string* error);

// Accelerations of each link and the d'Alembert loads they imply.
struct InertialLoads {
  Eigen::Vector2d link_accelerations_m = Eigen::Vector2d::Zero();  // l''
  // Centre-of-mass accelerations, base frame (columns: link 1, link 2):
  //   a_1 = (r_a w1' + l1'' - e1 w1^2) u1 - (r_a w1^2 + 2 l1' w1 + e1 w1') n1
  //   a_2 = r_rl'' + (l2'' - r_a w2' - e2 w2^2) u2
  //         + (2 l2' w2 - r_a w2^2 + e2 w2') n2,        e_i = l_i - q_i
  // (the second time derivative of p3 -/+ q_i u_i with eqs. 7, 8; each
  // link turns with its own contact angle: angular acceleration w_i').
  Eigen::Matrix2d com_accelerations_mps2 = Eigen::Matrix2d::Zero();
  // The load for SolveContactForces: f_i = m_i (g - a_i), tau_i = -I_i w_i'.
  LinkLoads loads;
  // max(|a_i| / |g|, I_i |w_i'| / (m_i |g| q_i)) per link: inertial over
  // gravitational force and moment (about joint 3).
  Eigen::Vector2d inertial_ratio = Eigen::Vector2d::Zero();
};

// From the state's theta, theta', theta'', l, l' (l'' from
// SolveLinkAccelerations, not from the state). false when singular.
CRADLE_EXPORT bool ComputeInertialLoads(const StateVector& x, const ContactGeometry& geometry,
                                        const ObjectModel& object,
                                        const Eigen::Vector2d& arm_offset_ddot_mps2,
                                        const ContactForceOptions& options, InertialLoads* inertial,
                                        std::string* error);

}  // namespace cradle

#endif  // CRADLE_CONTACT_FORCES_H_
