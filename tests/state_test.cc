#include "cradle/state.h"

#include <set>
#include <string>

#include "cradle/state.h"
#include "cradle/state_file.h"
#include "gtest/gtest.h"

namespace cradle {
namespace {

StateLayout MustCreate(int links, std::vector<int> contact_link) {
  ObjectTopology topology;
  topology.links = links;
  topology.contact_link = std::move(contact_link);
  StateLayout layout;
  std::string error;
  EXPECT_TRUE(StateLayout::Create(topology, &layout, &error)) << error;
  return layout;
}

std::string Refusal(int links, std::vector<int> contact_link) {
  ObjectTopology topology;
  topology.links = links;
  topology.contact_link = std::move(contact_link);
  StateLayout layout;
  std::string error;
  EXPECT_FALSE(StateLayout::Create(topology, &layout, &error));
  return error;
}

// The paper's object gets the solver layout of cradle/state.h entry by entry.
TEST(StateLayout, TwoLinkSolverEntriesAreStateIndex) {
  const StateLayout& layout = StateLayout::TwoLink();
  ASSERT_EQ(layout.size(), kStateSize);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(layout.entry(StateQuantity::kTheta, k), StateIndex::kTheta + k);
    EXPECT_EQ(layout.entry(StateQuantity::kThetaDot, k), StateIndex::kThetaDot + k);
    EXPECT_EQ(layout.entry(StateQuantity::kL, k), StateIndex::kL + k);
    EXPECT_EQ(layout.entry(StateQuantity::kLDot, k), StateIndex::kLDot + k);
    EXPECT_EQ(layout.entry(StateQuantity::kSlip, k), StateIndex::kSlip + k);
    EXPECT_EQ(layout.entry(StateQuantity::kThetaDdot, k), StateIndex::kThetaDdot + k);
  }
}

// ... and the state file's columns, names and flag bits of
// cradle/state_file.h, so generating them changes no file.
TEST(StateLayout, TwoLinkColumnsAreTheStateFiles) {
  const StateLayout& layout = StateLayout::TwoLink();
  ASSERT_EQ(layout.columns(), kNumStateColumns);
  EXPECT_TRUE(layout.hanging_links().empty());
  const int theta[2] = {StateColumn::kTheta1, StateColumn::kTheta2};
  const int l[2] = {StateColumn::kL1, StateColumn::kL2};
  const int theta_dot[2] = {StateColumn::kTheta1Dot, StateColumn::kTheta2Dot};
  const int l_dot[2] = {StateColumn::kL1Dot, StateColumn::kL2Dot};
  const int d[2] = {StateColumn::kD1, StateColumn::kD2};
  const int d_dot[2] = {StateColumn::kD1Dot, StateColumn::kD2Dot};
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(layout.theta_column(k), theta[k]);
    EXPECT_EQ(layout.l_column(k), l[k]);
    EXPECT_EQ(layout.theta_dot_column(k), theta_dot[k]);
    EXPECT_EQ(layout.l_dot_column(k), l_dot[k]);
    EXPECT_EQ(layout.d_column(k), d[k]);
    EXPECT_EQ(layout.d_dot_column(k), d_dot[k]);
  }
  EXPECT_EQ(layout.joint_x_column(0), StateColumn::kP3x);
  EXPECT_EQ(layout.joint_y_column(0), StateColumn::kP3y);
  EXPECT_EQ(layout.Header(false, false),
            "t,theta1,theta2,l1,l2,theta1_dot,theta2_dot,l1_dot,l2_dot,d1,d2,d1_dot,d2_dot,"
            "p3x,p3y");
  EXPECT_EQ(layout.Header(true, true) + "\n", FormatStateHeader(true, true));
  EXPECT_STREQ(StateColumnName(StateColumn::kP3y), "p3y");

  EXPECT_EQ(StateLayout::MissingFlag(0), StateFlag::kTheta1Missing);
  EXPECT_EQ(StateLayout::MissingFlag(1), StateFlag::kTheta2Missing);
  EXPECT_EQ(StateLayout::OutlierFlag(0), StateFlag::kOutlierTheta1);
  EXPECT_EQ(StateLayout::OutlierFlag(1), StateFlag::kOutlierTheta2);
}

// The design note's person: shank hanging, thigh on arm 1, torso on arm 2,
// head hanging. Two contacts: the paper's 12 solver entries, with four
// links' worth of columns.
TEST(StateLayout, FourLinkPersonHasTwoHangingLinks) {
  const StateLayout layout = MustCreate(4, {1, 2});
  EXPECT_EQ(layout.size(), 12);
  EXPECT_EQ(layout.hanging_links(), (std::vector<int>{0, 3}));
  ASSERT_EQ(layout.columns(), 12 + 2 * 3 + 2);
  EXPECT_EQ(layout.column_name(layout.joint_x_column(0)), "joint1_x");
  EXPECT_EQ(layout.column_name(layout.joint_y_column(2)), "joint3_y");
  EXPECT_EQ(layout.column_name(layout.hanging_angle_column(0)), "phi1");
  EXPECT_EQ(layout.column_name(layout.hanging_angle_column(1)), "phi4");
  // The per-contact columns keep the paper's names.
  EXPECT_EQ(layout.column_name(layout.d_dot_column(1)), "d2_dot");
}

// Three links on three arms, and two links with three contacts (one link
// touched twice): every contact gets its six entries, distinct.
TEST(StateLayout, ThreeContactLayoutsGiveEveryContactItsEntries) {
  for (const StateLayout& layout : {MustCreate(3, {0, 1, 2}), MustCreate(2, {0, 0, 1})}) {
    EXPECT_EQ(layout.size(), 18);
    std::set<int> entries;
    for (int q = 0; q < static_cast<int>(StateQuantity::kCount); ++q) {
      for (int k = 0; k < 3; ++k) {
        const int e = layout.entry(static_cast<StateQuantity>(q), k);
        EXPECT_GE(e, 0);
        EXPECT_LT(e, layout.size());
        entries.insert(e);
      }
    }
    EXPECT_EQ(static_cast<int>(entries.size()), layout.size());
    EXPECT_EQ(layout.column_name(layout.theta_column(2)), "theta3");
    EXPECT_EQ(layout.column_name(layout.l_dot_column(2)), "l3_dot");
    std::set<std::string> names;
    for (int c = 0; c < layout.columns(); ++c) names.insert(layout.column_name(c));
    EXPECT_EQ(static_cast<int>(names.size()), layout.columns()) << layout.Header(false, false);
  }
}

// Contact 3 and 4's flag bits stay clear of every bit StateFlag defines and
// of each other.
TEST(StateLayout, FlagBitsOfMoreContactsAreDistinct) {
  std::uint32_t used = StateFlag::kTheta1Missing | StateFlag::kTheta2Missing |
                       StateFlag::kSingular | StateFlag::kOutlierTheta1 |
                       StateFlag::kOutlierTheta2 | StateFlag::kLinkEnd |
                       StateFlag::kSensorStuck | StateFlag::kMotionPsdAtLimit;
  for (int k = 2; k < ObjectTopology::kMaxContacts; ++k) {
    for (std::uint32_t bit : {StateLayout::MissingFlag(k), StateLayout::OutlierFlag(k)}) {
      EXPECT_EQ(used & bit, 0u) << "contact " << k + 1;
      used |= bit;
    }
  }
}

TEST(StateLayout, RefusesWhatTheSkinsCannotObserve) {
  // Contacts on links 1 and 3 only: link 2's angle is one unknown too many.
  const std::string gap = Refusal(3, {0, 2});
  EXPECT_NE(gap.find("link 2 has no contact"), std::string::npos) << gap;
  EXPECT_NE(Refusal(2, {0, 2}).find("link 3, which the object does not have"),
            std::string::npos);
  EXPECT_NE(Refusal(1, {0, 0}).find("1 links"), std::string::npos);
  EXPECT_NE(Refusal(7, {0, 1}).find("7 links"), std::string::npos);
  EXPECT_NE(Refusal(2, {0}).find("1 contacts"), std::string::npos);
  EXPECT_NE(Refusal(3, {0, 1, 2, 2, 1}).find("5 contacts"), std::string::npos);
  EXPECT_NE(Refusal(2, {1, 0}).find("chain order"), std::string::npos);
  // Two arms under one link: it slides along its own line unseen.
  EXPECT_NE(Refusal(3, {1, 1}).find("every contact is on link 2"), std::string::npos);
}

}  // namespace
}  // namespace cradle
