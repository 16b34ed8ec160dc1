#include "model/chain_geometry.h"

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "Eigen/Dense"
#include "ceres/jet.h"
#include "cradle/kinematics.h"
#include "gtest/gtest.h"

namespace cradle {
namespace internal {
namespace {

constexpr double kRadius = 0.10;
const Eigen::Vector2d kOffset(-0.60, 0.0);
const Eigen::Vector2d kLengths(0.80, 0.80);

// Rank of a Jacobian: singular values above 1e-9 of the largest. At the
// configurations below the smallest kept one is above 0.25 of the largest
// and a dropped one below 1e-15 of it: the count does not hang on the bound.
int Rank(const Eigen::MatrixXd& jacobian) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(jacobian);
  svd.setThreshold(1e-9);
  return static_cast<int>(svd.rank());
}

// The Jacobian of rows(x) at x, by ceres::Jet (exact derivatives).
using Jet = ceres::Jet<double, 8>;
using RowsFunction = std::function<std::vector<Jet>(const std::vector<Jet>&)>;
Eigen::MatrixXd JetJacobian(const RowsFunction& rows, const std::vector<double>& x) {
  std::vector<Jet> jets(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) jets[i] = Jet(x[i], static_cast<int>(i));
  const std::vector<Jet> out = rows(jets);
  Eigen::MatrixXd jacobian(out.size(), x.size());
  for (std::size_t r = 0; r < out.size(); ++r) {
    for (std::size_t c = 0; c < x.size(); ++c) jacobian(r, c) = out[r].v(c);
  }
  return jacobian;
}

double WrappedDifference(double a, double b) { return std::remainder(a - b, 2.0 * M_PI); }

// An object in a configuration and arms placed to touch it: per contact its
// link, side, radius and where along the link (fraction of its length from
// the proximal end) it touches. Everything is shifted so that arm 1's centre
// is the origin.
struct Placed {
  ChainGeometry geometry;
  ChainConfiguration<double> configuration;
};

struct ContactSpec {
  int link;
  int side;
  double radius_m;
  double fraction;
};

Placed Place(const std::vector<double>& lengths, const std::vector<double>& angles_deg,
             const std::vector<ContactSpec>& specs) {
  Placed placed;
  placed.geometry.link_lengths_m = lengths;
  for (const ContactSpec& spec : specs) {
    placed.geometry.contacts.push_back({spec.link, spec.side, spec.radius_m, Eigen::Vector2d::Zero()});
  }
  std::vector<double> angles;
  for (double deg : angles_deg) angles.push_back(deg * M_PI / 180.0);
  placed.configuration.link_angles = angles;
  placed.configuration.joints =
      JointsFromAnchor(lengths, angles, 0, Eigen::Vector2d(0.3, -0.7));
  const ChainGeometry& g = placed.geometry;
  for (int k = 0; k < g.contact_count(); ++k) {
    const ChainContact& contact = g.contacts[k];
    const int j = contact.link;
    const Eigen::Vector2d e = Normal(angles[j]);
    const Eigen::Vector2d proximal =
        j > 0 ? placed.configuration.joints[j - 1] : Eigen::Vector2d(placed.configuration.joints[0] - lengths[0] * e);
    const Eigen::Vector2d point = proximal + specs[k].fraction * lengths[j] * e;
    const double theta = angles[j] - ReferenceEnd(g, k) * contact.side * kHalfPi;
    placed.geometry.contacts[k].centre_m = point - contact.radius_m * Normal(theta);
  }
  const Eigen::Vector2d origin = placed.geometry.contacts[0].centre_m;
  for (ChainContact& contact : placed.geometry.contacts) contact.centre_m -= origin;
  for (Eigen::Vector2d& joint : placed.configuration.joints) joint -= origin;
  return placed;
}

// The objects of the design note, at generic configurations.
Placed TwoLinksTwoArms() {
  return Place({0.8, 0.7}, {-50, 35}, {{0, +1, 0.10, 0.55}, {1, -1, 0.12, 0.40}});
}
Placed ThreeLinksThreeArms() {
  return Place({0.5, 0.6, 0.45}, {-40, 10, 55},
               {{0, +1, 0.10, 0.6}, {1, +1, 0.08, 0.5}, {2, -1, 0.11, 0.3}});
}
Placed TwoLinksThreeContacts() {
  return Place({0.9, 0.7}, {-30, 40},
               {{0, +1, 0.10, 0.25}, {0, +1, 0.09, 0.75}, {1, -1, 0.10, 0.5}});
}
Placed ThreeLinksOuterContacts() {  // links 1 and 3 only (refused by validation)
  return Place({0.5, 0.6, 0.45}, {-40, 10, 55}, {{0, +1, 0.10, 0.6}, {2, -1, 0.11, 0.3}});
}
// A person: shank hanging, thigh on arm 1, torso on arm 2, head hanging.
Placed Person() {
  return Place({0.45, 0.45, 0.6, 0.25}, {-100, -35, 25, 80},
               {{1, +1, 0.06, 0.5}, {2, -1, 0.06, 0.45}});
}
// One link pinched between two arms (opposite sides), then a second link.
Placed Pinched() {
  return Place({0.8, 0.6}, {20, -30}, {{0, +1, 0.05, 0.4}, {0, -1, 0.05, 0.6}, {1, -1, 0.1, 0.5}});
}
// Two links with the second one touching twice.
Placed SecondLinkTwice() {
  return Place({0.7, 0.9}, {-45, 25}, {{0, +1, 0.1, 0.5}, {1, -1, 0.1, 0.3}, {1, -1, 0.07, 0.8}});
}
// Three links, all contacts on link 1 (refused: it slides along itself unseen).
Placed FirstLinkOnly() {
  return Place({0.9, 0.4, 0.3}, {10, -60, -95}, {{0, +1, 0.1, 0.2}, {0, +1, 0.12, 0.7}});
}

std::vector<Placed> ValidObjects() {
  return {TwoLinksTwoArms(), ThreeLinksThreeArms(), TwoLinksThreeContacts(), Person(), Pinched(),
          SecondLinkTwice()};
}

std::vector<double> HangingAngles(const ChainGeometry& g, const ChainConfiguration<double>& c) {
  StateLayout layout;
  std::string error;
  EXPECT_TRUE(StateLayout::Create(g.topology(), &layout, &error)) << error;
  std::vector<double> out;
  for (int link : layout.hanging_links()) out.push_back(c.link_angles[link]);
  return out;
}

TEST(ChainGeometryTest, TwoLinkSidesAndReferenceJointAreThePapers) {
  const ChainGeometry g = ChainGeometry::TwoLink(kRadius, kOffset, kLengths);
  std::string error;
  ASSERT_TRUE(ValidateChainGeometry(g, &error)) << error;
  // Both lengths measure to joint 3 (joint 0), link 1 to its distal end,
  // link 2 to its proximal end.
  EXPECT_EQ(ReferenceJoint(g, 0), 0);
  EXPECT_EQ(ReferenceJoint(g, 1), 0);
  EXPECT_EQ(ReferenceEnd(g, 0), +1);
  EXPECT_EQ(ReferenceEnd(g, 1), -1);
  EXPECT_EQ(ClosureKindOf(g, 0), ClosureKind::kAdjacentLinks);
  const double theta1 = 2.1, theta2 = 0.9;
  EXPECT_EQ(ContactDirection(g.contacts[0], theta1), Link1Direction(theta1));
  EXPECT_EQ(ContactDirection(g.contacts[1], theta2), Link2Direction(theta2));
  EXPECT_EQ(ChainContactPoint(g.contacts[1], theta2), ContactPoint2(theta2, kRadius, Vector2<double>(kOffset)));
  // Link directions proximal to distal: both theta + pi/2.
  EXPECT_NEAR(LinkAngleFromContact(g, 0, theta1), theta1 + M_PI / 2, 1e-15);
  EXPECT_NEAR(WrappedDifference(LinkAngleFromContact(g, 1, theta2), theta2 + M_PI / 2), 0, 1e-15);
  // Eq. 12: the side is the slip's sign.
  const Eigen::Vector2d paper = Slip(Eigen::Vector2d(0.01, -0.02), Eigen::Vector2d(0.3, -0.4), kRadius);
  EXPECT_DOUBLE_EQ(ContactSlip(g.contacts[0], 0.01, 0.3), paper(0));
  EXPECT_DOUBLE_EQ(ContactSlip(g.contacts[1], -0.02, -0.4), paper(1));
}

TEST(ChainGeometryTest, TwoLinkClosureIsEq11AndEq17) {
  const Vector2<double> offset_dot(0.03, -0.02);
  int cases = 0;
  for (double theta1 : {2.36, 1.7, -2.9}) {
    for (double theta2 : {0.79, 0.2, 2.5}) {
      for (double l1 : {0.32, -0.1, 0.7}) {
        const double l2 = 0.9 - l1, theta1_dot = -0.52, theta2_dot = 0.7;
        const double l1_dot = 0.04, l2_dot = -0.11;
        const Eigen::Vector2d offset = kOffset + Eigen::Vector2d(0.01 * cases, -0.02);
        const ChainGeometry g = ChainGeometry::TwoLink(kRadius, offset, kLengths);
        const Vector2<double> mine = JointClosure<double>(g, 0, theta1, l1, theta2, l2, nullptr);
        const Vector2<double> paper =
            PositionConstraint(theta1, theta2, l1, l2, kRadius, Vector2<double>(offset));
        // Relative to the size of eq. 11's terms.
        const double scale = offset.lpNorm<1>() + 2 * kRadius + std::abs(l1) + std::abs(l2);
        EXPECT_LE((mine - paper).lpNorm<Eigen::Infinity>(), 1e-15 * scale);

        const ContactMotion<double> here{theta1, theta1_dot, l1, l1_dot, Vector2<double>::Zero()};
        const ContactMotion<double> next{theta2, theta2_dot, l2, l2_dot, offset_dot};
        const Vector2<double> mine_dot = JointClosureRate(g, 0, here, next);
        const Vector2<double> paper_dot =
            VelocityConstraint(theta1, theta2, l1, l2, theta1_dot, theta2_dot, l1_dot, l2_dot,
                               kRadius, offset_dot);
        const double rate_scale = std::abs(l1_dot) + std::abs(l2_dot) +
                                  (kRadius + std::abs(l1)) * std::abs(theta1_dot) +
                                  (kRadius + std::abs(l2)) * std::abs(theta2_dot) +
                                  offset_dot.lpNorm<1>();
        EXPECT_LE((mine_dot - paper_dot).lpNorm<Eigen::Infinity>(), 1e-15 * rate_scale);

        // The joint from the state is eq. 7's p3.
        const double theta[] = {theta1, theta2}, l[] = {l1, l2};
        const std::vector<Vector2<double>> joints = JointsFromState<double>(g, theta, l, nullptr);
        ASSERT_EQ(joints.size(), 1u);
        EXPECT_LE((joints[0] - JointFromRightArm(theta1, l1, kRadius)).norm(), 1e-15);
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 27);
}

TEST(ChainGeometryTest, ConfigurationRoundTripsThroughReadings) {
  for (const Placed& placed : ValidObjects()) {
    const ChainGeometry& g = placed.geometry;
    const ChainConfiguration<double>& c = placed.configuration;
    std::string error;
    ASSERT_TRUE(ValidateChainGeometry(g, &error)) << error;
    const int m = g.contact_count();
    std::vector<double> theta(m), l(m);
    SimulateContacts(g, c, theta.data(), l.data());
    for (int k = 0; k < m; ++k) {
      EXPECT_NEAR(Tangency(g, k, c), 0, 1e-12) << k;
      // l_k is where the contact was placed, measured to its reference joint.
      EXPECT_GT(std::abs(l[k]), 0.01);
    }
    for (int k = 0; k + 1 < m; ++k) {
      double residual[kMaxClosureRows];
      const int rows = ClosureResidual<double>(g, k, theta.data(), l.data(), nullptr, residual);
      EXPECT_EQ(rows, ClosureRows(g, k));
      for (int row = 0; row < rows; ++row) EXPECT_NEAR(residual[row], 0, 1e-12) << k << " " << row;
    }
    const std::vector<double> hanging = HangingAngles(g, c);
    const std::vector<double> angles = LinkAngles(g, theta.data(), hanging.data());
    for (int j = 0; j < g.links(); ++j) {
      EXPECT_NEAR(WrappedDifference(angles[j], c.link_angles[j]), 0, 1e-12) << j;
    }
    const std::vector<Vector2<double>> joints =
        JointsFromState(g, theta.data(), l.data(), hanging.data());
    ASSERT_EQ(joints.size(), c.joints.size());
    for (std::size_t i = 0; i < joints.size(); ++i) {
      EXPECT_LE((joints[i] - c.joints[i]).norm(), 1e-12) << i;
    }
    // A wrong length or angle breaks a closure.
    for (int k = 0; k < m; ++k) {
      std::vector<double> l_off = l, theta_off = theta;
      l_off[k] += 1e-3;
      theta_off[k] += 1e-3;
      double moved_l = 0, moved_theta = 0;
      for (int pair = 0; pair + 1 < m; ++pair) {
        double r[kMaxClosureRows];
        const int rows = ClosureResidual<double>(g, pair, theta.data(), l_off.data(), nullptr, r);
        for (int row = 0; row < rows; ++row) moved_l = std::max(moved_l, std::abs(r[row]));
        ClosureResidual<double>(g, pair, theta_off.data(), l.data(), nullptr, r);
        for (int row = 0; row < rows; ++row) moved_theta = std::max(moved_theta, std::abs(r[row]));
      }
      EXPECT_GT(moved_l, 5e-4) << k;
      EXPECT_GT(moved_theta, 1e-5) << k;
    }
  }
}

// A smooth path of every contact's angle, length and arm centre, not
// meeting the closures: the rates must be the residuals' time derivatives
// wherever they are.
struct Path {
  ChainGeometry base;
  ContactMotion<double> At(int k, double t) const {
    const double w = 1.0 + 0.3 * k;
    ContactMotion<double> m;
    m.theta = 0.7 * k + 0.4 * std::sin(w * t);
    m.theta_dot = 0.4 * w * std::cos(w * t);
    m.l = 0.3 + 0.05 * k + 0.1 * std::cos(2 * w * t);
    m.l_dot = -0.2 * w * std::sin(2 * w * t);
    m.centre_dot = k == 0 ? Vector2<double>::Zero()
                          : Vector2<double>(0.02 * std::cos(t), -0.03 * std::sin(t));
    return m;
  }
  Eigen::Vector2d Centre(int k, double t) const {
    if (k == 0) return base.contacts[0].centre_m;
    return base.contacts[k].centre_m + Eigen::Vector2d(0.02 * std::sin(t), 0.03 * std::cos(t));
  }
  std::vector<double> Closure(int pair, double t) const {
    ChainGeometry g = base;
    std::vector<double> theta, l;
    for (int k = 0; k < g.contact_count(); ++k) {
      g.contacts[k].centre_m = Centre(k, t);
      theta.push_back(At(k, t).theta);
      l.push_back(At(k, t).l);
    }
    double r[kMaxClosureRows];
    const int rows = ClosureResidual<double>(g, pair, theta.data(), l.data(), nullptr, r);
    return std::vector<double>(r, r + rows);
  }
};

TEST(ChainGeometryTest, ClosureRatesAreTheClosuresTimeDerivatives) {
  for (const Placed& placed : ValidObjects()) {
    const Path path{placed.geometry};
    for (double t : {0.0, 0.37, 1.2}) {
      for (int pair = 0; pair + 1 < placed.geometry.contact_count(); ++pair) {
        ChainGeometry g = placed.geometry;
        for (int k = 0; k < g.contact_count(); ++k) g.contacts[k].centre_m = path.Centre(k, t);
        double rate[kMaxClosureRows];
        const int rows =
            ClosureRateResidual(g, pair, path.At(pair, t), path.At(pair + 1, t), rate);
        constexpr double h = 1e-5;
        const std::vector<double> ahead = path.Closure(pair, t + h);
        const std::vector<double> behind = path.Closure(pair, t - h);
        ASSERT_EQ(static_cast<int>(ahead.size()), rows);
        for (int row = 0; row < rows; ++row) {
          const double numeric = (ahead[row] - behind[row]) / (2 * h);
          EXPECT_NEAR(rate[row], numeric, 1e-9) << pair << " " << row << " t " << t;
        }
      }
    }
  }
}

TEST(ChainGeometryTest, SameLinkClosureIsWellConditionedWhereEq11IsSingular) {
  const Placed placed = TwoLinksThreeContacts();
  const ChainGeometry& g = placed.geometry;
  std::vector<double> theta(3), l(3);
  SimulateContacts(g, placed.configuration, theta.data(), l.data());
  ASSERT_EQ(ClosureKindOf(g, 0), ClosureKind::kSameLink);
  const std::vector<double> x = {theta[0], theta[1], l[0], l[1]};
  // Eq. 11's form on one link: the joint reached from both contacts.
  const Eigen::MatrixXd eq11 = JetJacobian(
      [&](const std::vector<Jet>& v) {
        const Vector2<Jet> d = ReferenceJointFromContact(g.contacts[1], v[1], v[3]) -
                               ReferenceJointFromContact(g.contacts[0], v[0], v[2]);
        return std::vector<Jet>{d(0), d(1)};
      },
      x);
  Eigen::JacobiSVD<Eigen::MatrixXd> l_block(eq11.rightCols(2));
  EXPECT_LT(l_block.singularValues()(1), 1e-12);
  const Eigen::MatrixXd same = JetJacobian(
      [&](const std::vector<Jet>& v) {
        const Vector3<Jet> c = SameLinkClosure(g, 0, v[0], v[2], v[1], v[3]);
        return std::vector<Jet>{c(0), c(1), c(2)};
      },
      x);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(same);
  EXPECT_GT(svd.singularValues()(2), 0.05);
  EXPECT_LT(svd.singularValues()(0) / svd.singularValues()(2), 30);
}

// Observability as the design note counts it: the object's configuration
// (the angles of the links from the first to the last contacted one, and
// the first contact's reference joint) against the readings theta_k and the
// tangencies (each link touching its arms).
Eigen::MatrixXd PoseJacobian(const Placed& placed) {
  const ChainGeometry& g = placed.geometry;
  const int first = g.contacts.front().link, last = g.contacts.back().link;
  const int anchor = ReferenceJoint(g, 0);
  std::vector<double> x;
  for (int j = first; j <= last; ++j) x.push_back(placed.configuration.link_angles[j]);
  x.push_back(placed.configuration.joints[anchor](0));
  x.push_back(placed.configuration.joints[anchor](1));
  return JetJacobian(
      [&](const std::vector<Jet>& q) {
        ChainConfiguration<Jet> c;
        for (double angle : placed.configuration.link_angles) c.link_angles.push_back(Jet(angle));
        for (int j = first; j <= last; ++j) c.link_angles[j] = q[j - first];
        const int n = last - first + 1;
        c.joints = JointsFromAnchor(g.link_lengths_m, c.link_angles, anchor,
                                    Vector2<Jet>(q[n], q[n + 1]));
        std::vector<Jet> theta(g.contact_count()), l(g.contact_count()), rows;
        SimulateContacts(g, c, theta.data(), l.data());
        rows = theta;
        for (int k = 0; k < g.contact_count(); ++k) rows.push_back(Tangency(g, k, c));
        return rows;
      },
      x);
}

// Per object: the Jacobian's rows, unknowns and rank.
struct RankCase {
  Placed placed;
  int rows, unknowns, rank;
};

void ExpectRanks(const std::vector<RankCase>& cases,
                 const std::function<Eigen::MatrixXd(const Placed&)>& jacobian_of) {
  for (const RankCase& c : cases) {
    const Eigen::MatrixXd jacobian = jacobian_of(c.placed);
    EXPECT_EQ(jacobian.rows(), c.rows);
    EXPECT_EQ(jacobian.cols(), c.unknowns);
    EXPECT_EQ(Rank(jacobian), c.rank) << jacobian;
  }
}

TEST(ChainGeometryTest, ObservabilityCountsOfTheDesignNote) {
  const std::vector<RankCase> cases = {{TwoLinksTwoArms(), 4, 4, 4},
                                       {ThreeLinksThreeArms(), 6, 5, 5},
                                       {TwoLinksThreeContacts(), 6, 4, 4},
                                       {ThreeLinksOuterContacts(), 4, 5, 4},
                                       {FirstLinkOnly(), 4, 3, 2}};
  for (const RankCase& c : cases) {
    for (int k = 0; k < c.placed.geometry.contact_count(); ++k) {
      ASSERT_NEAR(Tangency(c.placed.geometry, k, c.placed.configuration), 0, 1e-12);
    }
  }
  ExpectRanks(cases, PoseJacobian);
}

// The same in the state's terms: unknowns theta_k, l_k (and the angle of a
// link between contacted links), rows the readings and the closures.
Eigen::MatrixXd StateJacobian(const Placed& placed, bool without_along_row = false) {
  const ChainGeometry& g = placed.geometry;
  const int m = g.contact_count();
  std::vector<double> theta(m), l(m);
  SimulateContacts(g, placed.configuration, theta.data(), l.data());
  std::vector<double> x = theta;
  x.insert(x.end(), l.begin(), l.end());
  std::vector<int> between_start;
  for (int k = 0; k + 1 < m; ++k) {
    between_start.push_back(static_cast<int>(x.size()));
    for (int j = g.contacts[k].link + 1; j < g.contacts[k + 1].link; ++j) {
      x.push_back(placed.configuration.link_angles[j]);
    }
  }
  return JetJacobian(
      [&](const std::vector<Jet>& v) {
        std::vector<Jet> rows(v.begin(), v.begin() + m);  // the readings
        for (int k = 0; k + 1 < m; ++k) {
          Jet r[kMaxClosureRows];
          int n = ClosureResidual(g, k, v.data(), v.data() + m, v.data() + between_start[k], r);
          if (without_along_row && n == 3) n = 2;
          rows.insert(rows.end(), r, r + n);
        }
        return rows;
      },
      x);
}

TEST(ChainGeometryTest, ObservabilityFromTheClosures) {
  // Rank = unknowns where the note finds the object observable; the link
  // between contacts on links 1 and 3 leaves one direction free, a single
  // contacted link its slide along itself.
  ExpectRanks({{TwoLinksTwoArms(), 4, 4, 4},
               {ThreeLinksThreeArms(), 7, 6, 6},
               {TwoLinksThreeContacts(), 8, 6, 6},
               {ThreeLinksOuterContacts(), 4, 5, 4},
               {FirstLinkOnly(), 5, 4, 3}},
              [](const Placed& placed) { return StateJacobian(placed); });
  // Two rows for two contacts on one link (direction and line) leave the
  // lengths' difference free.
  const Eigen::MatrixXd two_rows = StateJacobian(TwoLinksThreeContacts(), true);
  EXPECT_EQ(two_rows.rows(), 7);
  EXPECT_EQ(Rank(two_rows), 5);
}

TEST(ChainGeometryTest, LengthsFollowFromTheAngles) {
  for (const Placed& placed : ValidObjects()) {
    const ChainGeometry& g = placed.geometry;
    std::vector<double> theta(g.contact_count()), l(g.contact_count());
    SimulateContacts(g, placed.configuration, theta.data(), l.data());
    std::vector<double> solved(g.contact_count(), 0.0);
    std::string error;
    ASSERT_TRUE(SolveContactLengths(g, theta.data(), 0.05, solved.data(), &error)) << error;
    for (int k = 0; k < g.contact_count(); ++k) EXPECT_NEAR(solved[k], l[k], 1e-12) << k;
  }
  // Two links: SolveLinkLengths (eq. 11 solved), and its singular point.
  for (double theta2 : {0.79, 0.3, 2.6}) {
    const double theta[] = {2.36, theta2};
    const ChainGeometry g = ChainGeometry::TwoLink(kRadius, kOffset, kLengths);
    double solved[2];
    std::string error;
    ASSERT_TRUE(SolveContactLengths(g, theta, 0.01, solved, &error)) << error;
    Eigen::Vector2d paper;
    ASSERT_TRUE(SolveLinkLengths(theta[0], theta[1], kRadius, kOffset, 0.01, &paper, &error));
    EXPECT_NEAR(solved[0], paper(0), 1e-14 * paper.norm());
    EXPECT_NEAR(solved[1], paper(1), 1e-14 * paper.norm());
  }
  const ChainGeometry g = ChainGeometry::TwoLink(kRadius, kOffset, kLengths);
  const double parallel[] = {2.36, 2.36 + 1e-3};
  double solved[2] = {-7, -7};
  std::string error;
  EXPECT_FALSE(SolveContactLengths(g, parallel, 0.01, solved, &error));
  EXPECT_NE(error.find("parallel"), std::string::npos) << error;
  EXPECT_EQ(solved[0], -7);
  EXPECT_EQ(solved[1], -7);
}

TEST(ChainGeometryTest, ValidationRefusesWhatCannotBeObservedOrIsNotAnObject) {
  std::string error;
  EXPECT_FALSE(ValidateChainGeometry(ThreeLinksOuterContacts().geometry, &error));
  EXPECT_NE(error.find("link 2"), std::string::npos) << error;
  EXPECT_FALSE(ValidateChainGeometry(FirstLinkOnly().geometry, &error));
  EXPECT_NE(error.find("every contact is on link 1"), std::string::npos) << error;
  ChainGeometry g = ChainGeometry::TwoLink(kRadius, kOffset, kLengths);
  g.contacts[1].side = 0;
  EXPECT_FALSE(ValidateChainGeometry(g, &error));
  EXPECT_NE(error.find("side"), std::string::npos) << error;
  g = ChainGeometry::TwoLink(0.0, kOffset, kLengths);
  EXPECT_FALSE(ValidateChainGeometry(g, &error));
  EXPECT_NE(error.find("radius"), std::string::npos) << error;
  g = ChainGeometry::TwoLink(kRadius, kOffset, Eigen::Vector2d(0.8, -0.1));
  EXPECT_FALSE(ValidateChainGeometry(g, &error));
  EXPECT_NE(error.find("link 2"), std::string::npos) << error;
}

}  // namespace
}  // namespace internal
}  // namespace cradle
