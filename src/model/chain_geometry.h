// Internal: the planar geometry of an object of N links on M cylindrical
// arms, the generalization of the paper's two-link object (Zyada 2009,
// eqs. 7-18) that the multi-link state layout (cradle/state.h) is made for.
// Everything that takes a state is templated on the scalar, for ceres::Jet.
//
// The object and its arms (base frame = arm 1's frame, as for two links):
//
//   links j = 0..N-1 in a chain, lengths a_j (m); joint i = 0..N-2 joins
//   link i and link i + 1 (J_(i+1) in 1-based names). Link j's direction
//   angle phi_j is that of e(phi_j) = (cos phi_j, sin phi_j), pointing from
//   its proximal end (joint j - 1, or link 0's free end) to its distal end
//   (joint j, or link N-1's free end):
//
//     J_i = J_(i-1) + a_i e(phi_i)                                     (1)
//
//   contact k = 0..M-1 (the log's column order, chain order), on link L_k,
//   arm radius r_k, arm centre c_k (c_0 = 0 when arm 1 is the base frame).
//   With n(theta) = (cos theta, sin theta), t(theta) = (-sin theta, cos theta):
//
//     s_k = c_k + r_k n(theta_k)                (contact point, eqs. 7, 8)
//     u_k = sigma_k t(theta_k)                  (along the link, to J_(R_k))
//
// Side sigma_k = +1 or -1: which way along the tangent the link runs from
// the contact towards its reference joint R_k. The paper's link 1 leaves
// s1 in direction (-s1, c1) = +t(theta1): sigma = +1; its link 2 leaves s2
// in direction (s2, -c2) = -t(theta2): sigma = -1. Slip (eq. 12) then has
// the side as its sign: d_k = Delta l_k + sigma_k r_k Delta theta_k
// (rolling moves the contact by r_k Delta theta_k along t, so by
// sigma_k r_k Delta theta_k towards the joint).
//
// Reference joint R_k, the one l_k measures to (one rule, from the
// topology): the distal joint of L_k (joint L_k), except on the outermost
// contacted link L_(M-1), which measures back to its proximal joint
// (joint L_(M-1) - 1) unless it is link 0. Every contact of one link so
// measures to the same joint, and two consecutive contacted links both to
// the joint they share. For the paper's object both l1 and l2 measure to
// joint 3 (joint 0 here), as eqs. 7 and 8 do:
//
//     J_(R_k) = s_k + l_k u_k,   l_k = (J_(R_k) - s_k) . u_k           (2)
//
// l_k is signed: positive while the joint lies ahead of the contact along
// u_k. rho_k = +1 when R_k is L_k's distal joint, -1 when proximal, so that
// u_k = rho_k e(phi_(L_k)) and the contacted link's angle is
//
//     phi_(L_k) = theta_k + rho_k sigma_k pi / 2     (mod 2 pi)        (3)
//
// (the paper's links: rho sigma = +1 * +1 and -1 * -1: phi_i = theta_i + pi/2).
// The far joint of L_k, its other end (when it is a joint):
//
//     J_(other) = J_(R_k) - a_(L_k) u_k                                (4)
//
// Closure between consecutive contacts k, k+1 (eqs. 11, 17 generalized):
//
// - On different links L_k < L_(k+1): contact k measures to its distal
//   joint L_k; contact k+1 reaches joint L_(k+1) - 1, by (2) or (4). The
//   links strictly between, when there are any, are walked by (1):
//
//     C = J_(L_(k+1)-1)[via k+1] - J_(L_k)[via k]
//         - sum_(L_k < i < L_(k+1)) a_i e(phi_i) = 0                   (5)
//
//   For adjacent links the sum is empty: eq. 11 (eq. 8 minus eq. 7), 2 rows
//   in m. ValidateObjectTopology refuses a link between two contacted links
//   (its angle is unobservable); the sum is there for the check of exactly
//   that (tests).
// - On the same link: eq. 11's form J[via k+1] - J[via k] has the l-block
//   [u_(k+1), -u_k], singular when the link is one line (u_k = u_(k+1)).
//   Instead, three rows, each well-conditioned:
//
//     C_0 = u_k x u_(k+1)             the link's direction read twice (unitless)
//     C_1 = u_k x (s_(k+1) - s_k)     both contact points on its line (m)
//     C_2 = l_(k+1) - l_k + u_k . (s_(k+1) - s_k)
//                                     the same joint from both, along it (m)
//
//   with a x b = a_x b_y - a_y b_x. C_0 and C_1 involve the angles only
//   (the link is the arms' common tangent); C_2 relates the two lengths.
//   Two rows would not do: without C_2 the lengths' difference is free
//   (the ranks in tests/chain_geometry_test.cc). C_0 also vanishes with
//   the two directions opposed (sides inconsistent with the readings), a
//   branch a solve started near the configuration does not reach.
//
// Their time derivatives (eq. 17 generalized), with u' = -sigma theta' n,
// s' = c' + r theta' t:
//
//   adjacent:  d/dt J[via k] = c_k' + r_k theta_k' t_k + l_k' u_k + l_k u_k'
//              and for (4) a_(L) u' subtracted: (l - a) u'
//   same link: C_0' = sigma_k sigma_(k+1) cos(theta_(k+1) - theta_k)
//                     (theta_(k+1)' - theta_k')
//              C_1' = u_k' x Ds + u_k x Ds'
//              C_2' = l_(k+1)' - l_k' + u_k' . Ds + u_k . Ds'
//   with Ds = s_(k+1) - s_k.
#ifndef CRADLE_SRC_MODEL_CHAIN_GEOMETRY_H_
#define CRADLE_SRC_MODEL_CHAIN_GEOMETRY_H_

#include <cmath>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "cradle/kinematics.h"
#include "cradle/model.h"
#include "cradle/state.h"

namespace cradle {
namespace internal {

template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;

struct ChainContact {
  int link = 0;                                         // L_k, 0-based
  int side = 1;                                         // sigma_k, +1 or -1
  double radius_m = 0.1;                                // r_k
  Eigen::Vector2d centre_m = Eigen::Vector2d::Zero();  // c_k, base frame
};

struct ChainGeometry {
  std::vector<double> link_lengths_m;  // a_j, N entries
  std::vector<ChainContact> contacts;  // M entries, chain order

  int links() const { return static_cast<int>(link_lengths_m.size()); }
  int contact_count() const { return static_cast<int>(contacts.size()); }
  ObjectTopology topology() const;

  // The paper's object: contact 1 on link 1 (side +1) at the origin, contact 2
  // on link 2 (side -1) at arm_offset, both arms of radius arm_radius.
  static ChainGeometry TwoLink(double arm_radius, const Eigen::Vector2d& arm_offset,
                               const Eigen::Vector2d& link_lengths);
};

// A model's object (cradle/model.h): its chain, or the paper's two links
// (TwoLink) when it has none. Arm k's centre is its offset.
ChainGeometry ChainGeometryOfModel(const Model& model);

// A geometry the skins observe: a valid topology (ValidateObjectTopology)
// with contacts on at least two links (on one link only, it slides along
// itself unseen), sides +-1, radii and lengths positive and finite. False
// with a message.
bool ValidateChainGeometry(const ChainGeometry& geometry, std::string* error);

// R_k, the joint l_k measures to (0-based: joint i joins links i, i + 1),
// and rho_k: +1 when it is L_k's distal joint, -1 when its proximal one.
int ReferenceJoint(const ChainGeometry& geometry, int k);
int ReferenceEnd(const ChainGeometry& geometry, int k);

enum class ClosureKind { kSameLink, kAdjacentLinks, kLinksBetween };
ClosureKind ClosureKindOf(const ChainGeometry& geometry, int k);
// Rows of the closure between contacts k and k + 1: 3 on one link, else 2.
int ClosureRows(const ChainGeometry& geometry, int k);
inline constexpr int kMaxClosureRows = 3;

inline constexpr double kHalfPi = 1.57079632679489661923;

template <typename T>
Vector2<T> Normal(const T& theta) {
  using std::cos;
  using std::sin;
  return Vector2<T>(cos(theta), sin(theta));
}

// t(theta): the paper's link 1 direction, (-s1, c1).
template <typename T>
Vector2<T> Tangent(const T& theta) {
  return Link1Direction(theta);
}

template <typename T>
T Cross(const Vector2<T>& a, const Vector2<T>& b) {
  return a(0) * b(1) - a(1) * b(0);
}

// u_k, from the contact along the link towards its reference joint.
template <typename T>
Vector2<T> ContactDirection(const ChainContact& contact, const T& theta) {
  return T(contact.side) * Tangent(theta);
}

// s_k = c_k + r_k n(theta_k).
template <typename T>
Vector2<T> ChainContactPoint(const ChainContact& contact, const T& theta) {
  return contact.centre_m.cast<T>() + T(contact.radius_m) * Normal(theta);
}

// Eq. (2): J_(R_k) = s_k + l_k u_k (eqs. 7, 8).
template <typename T>
Vector2<T> ReferenceJointFromContact(const ChainContact& contact, const T& theta, const T& l) {
  return ChainContactPoint(contact, theta) + l * ContactDirection(contact, theta);
}

// Eq. (3): phi_(L_k) = theta_k + rho_k sigma_k pi / 2, not wrapped.
template <typename T>
T LinkAngleFromContact(const ChainGeometry& geometry, int k, const T& theta) {
  const int sign = ReferenceEnd(geometry, k) * geometry.contacts[k].side;
  return theta + T(sign * kHalfPi);
}

// Eq. 12 per contact: d_k = Delta l_k + sigma_k r_k Delta theta_k (and
// eq. 18 for the rates, with the rates in place of the differences).
template <typename T>
T ContactSlip(const ChainContact& contact, const T& delta_l, const T& delta_theta) {
  return delta_l + T(contact.side * contact.radius_m) * delta_theta;
}

// Eq. (5): the closure between contacts k, k+1 on different links, 2 rows
// (m). between_angles: the angles of the links strictly between L_k and
// L_(k+1), in chain order (none, nullptr allowed, for adjacent links).
template <typename T>
Vector2<T> JointClosure(const ChainGeometry& geometry, int k, const T& theta_k, const T& l_k,
                        const T& theta_next, const T& l_next, const T* between_angles) {
  const ChainContact& here = geometry.contacts[k];
  const ChainContact& next = geometry.contacts[k + 1];
  const Vector2<T> from_here = ReferenceJointFromContact(here, theta_k, l_k);
  Vector2<T> from_next = ReferenceJointFromContact(next, theta_next, l_next);
  if (ReferenceEnd(geometry, k + 1) > 0) {
    // Contact k+1 measures to its distal joint: eq. (4) to the proximal one.
    from_next -= T(geometry.link_lengths_m[next.link]) * ContactDirection(next, theta_next);
  }
  Vector2<T> residual = from_next - from_here;
  for (int link = here.link + 1, i = 0; link < next.link; ++link, ++i) {
    residual -= T(geometry.link_lengths_m[link]) * Normal(between_angles[i]);
  }
  return residual;
}

// The closure between contacts k, k+1 on the same link: C_0, C_1, C_2 above.
template <typename T>
Vector3<T> SameLinkClosure(const ChainGeometry& geometry, int k, const T& theta_k, const T& l_k,
                           const T& theta_next, const T& l_next) {
  const ChainContact& here = geometry.contacts[k];
  const ChainContact& next = geometry.contacts[k + 1];
  const Vector2<T> u = ContactDirection(here, theta_k);
  const Vector2<T> ds = ChainContactPoint(next, theta_next) - ChainContactPoint(here, theta_k);
  return Vector3<T>(Cross(u, ContactDirection(next, theta_next)), Cross(u, ds),
                    l_next - l_k + u.dot(ds));
}

// The closure between contacts k, k+1 whatever their links, into
// residual[0 .. ClosureRows(geometry, k)); theta, l over all M contacts.
template <typename T>
int ClosureResidual(const ChainGeometry& geometry, int k, const T* theta, const T* l,
                    const T* between_angles, T* residual) {
  if (ClosureKindOf(geometry, k) == ClosureKind::kSameLink) {
    const Vector3<T> c = SameLinkClosure(geometry, k, theta[k], l[k], theta[k + 1], l[k + 1]);
    for (int row = 0; row < 3; ++row) residual[row] = c(row);
    return 3;
  }
  const Vector2<T> c =
      JointClosure(geometry, k, theta[k], l[k], theta[k + 1], l[k + 1], between_angles);
  residual[0] = c(0);
  residual[1] = c(1);
  return 2;
}

// The lengths from the angles alone (the paper's claim that the
// configuration follows from the contact angles, SolveLinkLengths for any
// chain): given theta, every closure row is affine in l, A l + b = 0, and l
// is its least-squares solution (exact for the readings of a configuration;
// rows of the angles alone, C_0 and C_1, do not take part). False, l
// untouched, when A's smallest singular value is below min_singular_value:
// for two links it is sqrt(1 - |cos(theta2 - theta1)|), near parallel links
// |sin(theta2 - theta1)| / sqrt(2), zero where the lengths are undetermined.
bool SolveContactLengths(const ChainGeometry& geometry, const double* theta,
                         double min_singular_value, double* l, std::string* error);

// One contact's values and rates for the closures' time derivatives.
template <typename T>
struct ContactMotion {
  T theta, theta_dot;                         // rad, rad/s
  T l, l_dot;                                 // m, m/s
  Vector2<T> centre_dot = Vector2<T>::Zero();  // c_k' (m/s), base frame
};

// d/dt of s_k + (l_k - along) u_k, along = 0 or a_(L_k) (eq. (4)).
template <typename T>
Vector2<T> JointRateFromContact(const ChainContact& contact, const ContactMotion<T>& m,
                                const T& along) {
  const Vector2<T> u_dot = -T(contact.side) * m.theta_dot * Normal(m.theta);
  return m.centre_dot + T(contact.radius_m) * m.theta_dot * Tangent(m.theta) +
         m.l_dot * ContactDirection(contact, m.theta) + (m.l - along) * u_dot;
}

// Eq. 17 generalized: d/dt of JointClosure for adjacent links (2 rows, m/s).
template <typename T>
Vector2<T> JointClosureRate(const ChainGeometry& geometry, int k, const ContactMotion<T>& here,
                            const ContactMotion<T>& next) {
  const ChainContact& next_contact = geometry.contacts[k + 1];
  const T along = ReferenceEnd(geometry, k + 1) > 0
                      ? T(geometry.link_lengths_m[next_contact.link])
                      : T(0);
  return JointRateFromContact(next_contact, next, along) -
         JointRateFromContact(geometry.contacts[k], here, T(0));
}

// d/dt of SameLinkClosure (rows 1/s, m/s, m/s).
template <typename T>
Vector3<T> SameLinkClosureRate(const ChainGeometry& geometry, int k, const ContactMotion<T>& here,
                               const ContactMotion<T>& next) {
  using std::cos;
  const ChainContact& a = geometry.contacts[k];
  const ChainContact& b = geometry.contacts[k + 1];
  const Vector2<T> u = ContactDirection(a, here.theta);
  const Vector2<T> u_dot = -T(a.side) * here.theta_dot * Normal(here.theta);
  const Vector2<T> ds = ChainContactPoint(b, next.theta) - ChainContactPoint(a, here.theta);
  const Vector2<T> ds_dot = next.centre_dot +
                            T(b.radius_m) * next.theta_dot * Tangent(next.theta) -
                            here.centre_dot -
                            T(a.radius_m) * here.theta_dot * Tangent(here.theta);
  return Vector3<T>(
      T(a.side * b.side) * cos(next.theta - here.theta) * (next.theta_dot - here.theta_dot),
      Cross(u_dot, ds) + Cross(u, ds_dot), next.l_dot - here.l_dot + u_dot.dot(ds) + u.dot(ds_dot));
}

// The rate of ClosureResidual for a valid topology (no links between).
template <typename T>
int ClosureRateResidual(const ChainGeometry& geometry, int k, const ContactMotion<T>& here,
                        const ContactMotion<T>& next, T* residual) {
  if (ClosureKindOf(geometry, k) == ClosureKind::kSameLink) {
    const Vector3<T> c = SameLinkClosureRate(geometry, k, here, next);
    for (int row = 0; row < 3; ++row) residual[row] = c(row);
    return 3;
  }
  const Vector2<T> c = JointClosureRate(geometry, k, here, next);
  residual[0] = c(0);
  residual[1] = c(1);
  return 2;
}

// Every link's angle: a contacted link's from its first contact (eq. (3)),
// a hanging link's (StateLayout::hanging_links(), chain order) as given;
// into angles[0 .. N) (no allocation: the statics call it per row).
template <typename T>
void LinkAnglesInto(const ChainGeometry& geometry, const T* theta, const T* hanging_angles,
                    T* angles) {
  bool set[ObjectTopology::kMaxLinks] = {};
  for (int k = 0; k < geometry.contact_count(); ++k) {
    const int link = geometry.contacts[k].link;
    if (set[link]) continue;
    angles[link] = LinkAngleFromContact(geometry, k, theta[k]);
    set[link] = true;
  }
  int hanging = 0;
  for (int link = 0; link < geometry.links(); ++link) {
    if (!set[link]) angles[link] = hanging_angles[hanging++];
  }
}

template <typename T>
std::vector<T> LinkAngles(const ChainGeometry& geometry, const T* theta, const T* hanging_angles) {
  std::vector<T> angles(geometry.links());
  LinkAnglesInto(geometry, theta, hanging_angles, angles.data());
  return angles;
}

// Joints 0..N-2 by eq. (1) from joint `anchor` at anchor_position, into
// joints[0 .. N-1).
template <typename T>
void JointsFromAnchorInto(const std::vector<double>& link_lengths_m, const T* link_angles,
                          int anchor, const Vector2<T>& anchor_position, Vector2<T>* joints) {
  const int count = static_cast<int>(link_lengths_m.size()) - 1;
  joints[anchor] = anchor_position;
  for (int i = anchor + 1; i < count; ++i) {
    joints[i] = joints[i - 1] + T(link_lengths_m[i]) * Normal(link_angles[i]);
  }
  for (int i = anchor - 1; i >= 0; --i) {
    joints[i] = joints[i + 1] - T(link_lengths_m[i + 1]) * Normal(link_angles[i + 1]);
  }
}

template <typename T>
std::vector<Vector2<T>> JointsFromAnchor(const std::vector<double>& link_lengths_m,
                                         const std::vector<T>& link_angles, int anchor,
                                         const Vector2<T>& anchor_position) {
  std::vector<Vector2<T>> out(link_lengths_m.size() - 1);
  JointsFromAnchorInto(link_lengths_m, link_angles.data(), anchor, anchor_position, out.data());
  return out;
}

// Every joint from the state: contact 1's reference joint by eq. (2) (the
// paper's p3 through the right arm, eq. 7), the others by eq. (1) with
// LinkAngles. A state that meets the closures gives the same joints from
// any contact.
template <typename T>
std::vector<Vector2<T>> JointsFromState(const ChainGeometry& geometry, const T* theta, const T* l,
                                        const T* hanging_angles) {
  return JointsFromAnchor(geometry.link_lengths_m, LinkAngles(geometry, theta, hanging_angles),
                          ReferenceJoint(geometry, 0),
                          ReferenceJointFromContact(geometry.contacts[0], theta[0], l[0]));
}

// A configuration of the object: every link's angle and every joint.
template <typename T>
struct ChainConfiguration {
  std::vector<T> link_angles;       // phi_j, N entries
  std::vector<Vector2<T>> joints;  // J_i, N - 1 entries
};

// The forward model (simulation, tests): the readings theta_k and lengths
// l_k of a configuration that touches the arms (inverting eqs. (2), (3)).
template <typename T>
void SimulateContacts(const ChainGeometry& geometry, const ChainConfiguration<T>& configuration,
                      T* theta, T* l) {
  for (int k = 0; k < geometry.contact_count(); ++k) {
    const ChainContact& contact = geometry.contacts[k];
    const int sign = ReferenceEnd(geometry, k) * contact.side;
    theta[k] = configuration.link_angles[contact.link] - T(sign * kHalfPi);
    l[k] = (configuration.joints[ReferenceJoint(geometry, k)] - ChainContactPoint(contact, theta[k]))
               .dot(ContactDirection(contact, theta[k]));
  }
}

// How far link L_k's line misses arm k: (J - c_k) . n_k - r_k for J its
// reference joint and n_k the normal the reading theta_k of (3) gives. Zero
// when the configuration touches the arm.
template <typename T>
T Tangency(const ChainGeometry& geometry, int k, const ChainConfiguration<T>& configuration) {
  const ChainContact& contact = geometry.contacts[k];
  const int sign = ReferenceEnd(geometry, k) * contact.side;
  const T theta = configuration.link_angles[contact.link] - T(sign * kHalfPi);
  return (configuration.joints[ReferenceJoint(geometry, k)] - contact.centre_m.cast<T>())
             .dot(Normal(theta)) -
         T(contact.radius_m);
}

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_MODEL_CHAIN_GEOMETRY_H_
