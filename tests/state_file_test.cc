#include "cradle/state_file.h"

#include <cmath>

#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

StateTrajectory MakeTrajectory(bool with_std) {
  StateTrajectory trajectory;
  trajectory.has_std = with_std;
  trajectory.has_flags = with_std;
  for (int k = 0; k < 3; ++k) {
    StateRow row;
    row.t = 0.01 * k;
    for (int c = 0; c < kNumStateColumns; ++c) {
      row.value[c] = std::sin(1.0 + k + 0.37 * c) / 3.0;
      row.std[c] = 1e-3 * (c + 1) / 7.0;
    }
    row.flags = static_cast<std::uint32_t>(k);
    trajectory.rows.push_back(row);
  }
  return trajectory;
}

TEST(StateFile, HeaderIsPinned) {
  const std::string text = FormatStateFile(MakeTrajectory(false));
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "t,theta1,theta2,l1,l2,theta1_dot,theta2_dot,l1_dot,l2_dot,d1,d2,d1_dot,d2_dot,p3x,p3y");
  const std::string with_std = FormatStateFile(MakeTrajectory(true));
  const std::string header = with_std.substr(0, with_std.find('\n'));
  EXPECT_NE(header.find(",p3y,theta1_std,theta2_std,"), std::string::npos);
  EXPECT_EQ(header.substr(header.size() - 13), "p3y_std,flags");
}

TEST(StateFile, RoundTripIsExact) {
  for (const bool with_std : {false, true}) {
    const StateTrajectory original = MakeTrajectory(with_std);
    const std::string path = testing::ScratchDir() + "/state.csv";
    std::string error;
    ASSERT_TRUE(WriteStateFile(path, original, &error)) << error;
    StateTrajectory read;
    ASSERT_TRUE(ReadStateFile(path, &read, &error)) << error;
    EXPECT_EQ(read.has_std, with_std);
    EXPECT_EQ(read.has_flags, with_std);
    ASSERT_EQ(read.rows.size(), original.rows.size());
    for (std::size_t k = 0; k < read.rows.size(); ++k) {
      EXPECT_EQ(read.rows[k].t, original.rows[k].t);
      EXPECT_EQ(read.rows[k].value, original.rows[k].value);
      if (with_std) {
        EXPECT_EQ(read.rows[k].std, original.rows[k].std);
        EXPECT_EQ(read.rows[k].flags, original.rows[k].flags);
      }
    }
  }
}

// Long files are formatted in pieces on several threads and joined; the text
// must be the rows formatted one after the other, in order, whatever the
// number of threads and pieces (several rounds of every thread, and a short
// last one).
TEST(StateFile, LongFilesAreTheRowsInOrder) {
  for (const bool with_std : {false, true}) {
    StateTrajectory trajectory;
    trajectory.has_std = with_std;
    trajectory.has_flags = with_std;
    for (int k = 0; k < 3 * 4 * 1024 + 17; ++k) {
      StateRow row;
      row.t = 1e-3 * k;
      for (int c = 0; c < kNumStateColumns; ++c) {
        row.value[c] = std::sin(0.001 * k + 0.37 * c) * std::pow(10.0, c % 7 - 3);
        row.std[c] = 1e-3 * (c + 1 + k % 13) / 7.0;
      }
      row.value[k % kNumStateColumns] = std::nan("");
      row.flags = static_cast<std::uint32_t>(k % 9);
      trajectory.rows.push_back(row);
    }
    std::string expected = FormatStateHeader(with_std, with_std);
    for (const StateRow& row : trajectory.rows) {
      AppendStateRow(row, with_std, with_std, &expected);
    }
    EXPECT_TRUE(FormatStateFile(trajectory) == expected) << with_std;
    const std::string path = testing::ScratchDir() + "/long_state.csv";
    std::string error;
    ASSERT_TRUE(WriteStateFile(path, trajectory, &error)) << error;
    EXPECT_TRUE(testing::ReadText(path) == expected) << with_std;
    for (const int threads : {1, 2, 3, 4, 64}) {
      EXPECT_TRUE(FormatStateFile(trajectory, threads) == expected) << threads << " threads";
      ASSERT_TRUE(WriteStateFile(path, trajectory, threads, &error)) << error;
      EXPECT_TRUE(testing::ReadText(path) == expected) << threads << " threads";
    }
  }
}

TEST(StateFile, RejectsIncompleteFiles) {
  const std::string path = testing::ScratchDir() + "/state.csv";
  std::string text = FormatStateFile(MakeTrajectory(true));
  const std::string header = text.substr(0, text.find('\n'));
  StateTrajectory read;
  std::string error;
  // Drop the l2_std column name: the header then has 13 of 14 _std columns and
  // one cell too many per row; the header check comes first.
  std::string partial = text;
  partial.replace(partial.find(",l2_std"), 7, ",l2_sd");
  testing::WriteText(path, partial);
  EXPECT_FALSE(ReadStateFile(path, &read, &error));
  EXPECT_NE(error.find("13 of the 14 '_std' columns"), std::string::npos) << error;
  testing::WriteText(path, "t,theta1\n0,1\n");
  EXPECT_FALSE(ReadStateFile(path, &read, &error));
  EXPECT_NE(error.find("missing required column 'theta2'"), std::string::npos) << error;
  testing::WriteText(path, header + "\n");
  EXPECT_FALSE(ReadStateFile(path, &read, &error));
  EXPECT_NE(error.find("no data rows"), std::string::npos) << error;
}

}  // namespace
}  // namespace cradle
