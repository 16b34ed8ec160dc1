#include "cradle/tactile_log.h"

#include <cmath>

#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

struct BadLog {
  const char* what;
  std::string text;
  const char* expected;  // substring of the error, after "path:"
};

TEST(TactileLog, RoundTripKeepsEveryValueAndEveryGap) {
  TactileLog log;
  log.has_arm_offset_columns = true;
  TactileSample a;
  a.t = 0.0;
  a.theta1 = 2.356194490192345;
  a.theta2 = std::nan("");
  a.arm_offset = Eigen::Vector2d(-0.6, 1.0 / 3.0);
  TactileSample b;
  b.t = 0.01;
  b.theta1 = std::nan("");
  b.theta2 = 0.1 + 0.2;
  log.samples = {a, b};
  const std::string path = testing::ScratchDir() + "/log.csv";
  std::string error;
  ASSERT_TRUE(WriteTactileLog(path, log, &error)) << error;
  TactileLog read;
  ASSERT_TRUE(ReadTactileLog(path, &read, &error)) << error;
  ASSERT_EQ(read.samples.size(), 2u);
  EXPECT_TRUE(read.has_arm_offset_columns);
  EXPECT_EQ(read.samples[0].theta1, a.theta1);
  EXPECT_FALSE(read.samples[0].has_theta2());
  EXPECT_EQ(read.samples[0].arm_offset, a.arm_offset);
  EXPECT_FALSE(read.samples[1].has_theta1());
  EXPECT_EQ(read.samples[1].theta2, b.theta2);
  EXPECT_FALSE(read.samples[1].has_arm_offset());
  EXPECT_EQ(FormatTactileLog(read), FormatTactileLog(log));
}

TEST(TactileLog, AcceptsAnyColumnOrderCommentsCrlfBomAndExtraColumns) {
  const std::string path = testing::ScratchDir() + "/log.csv";
  testing::WriteText(path,
                     "\xEF\xBB\xBF# recorded on the bench\r\n"
                     "theta2,note,t,theta1\r\n"
                     "0.8,x,0.0,2.3\r\n"
                     "NaN,y,0.01,2.31\r\n"
                     "# a comment between rows\r\n"
                     "0.82,z,0.02,\r\n");
  TactileLog log;
  std::string error;
  ASSERT_TRUE(ReadTactileLog(path, &log, &error)) << error;
  ASSERT_EQ(log.samples.size(), 3u);
  EXPECT_EQ(log.samples[0].theta1, 2.3);
  EXPECT_EQ(log.samples[0].theta2, 0.8);
  EXPECT_FALSE(log.samples[1].has_theta2());
  EXPECT_FALSE(log.samples[2].has_theta1());
  EXPECT_EQ(log.samples[2].t, 0.02);
  EXPECT_FALSE(log.has_arm_offset_columns);
}

TEST(TactileLog, EachKindOfBadInputGivesItsError) {
  const std::string header = "t,theta1,theta2\n";
  const std::vector<BadLog> cases = {
      {"empty file", "", "empty file"},
      {"comments only", "# nothing\n", "empty file"},
      {"header only", header, "no data rows"},
      {"missing column", "t,theta1\n0,1\n", "missing required column 'theta2'"},
      {"duplicated column", "t,theta1,theta1,theta2\n0,1,1,1\n", ":1: column 'theta1' appears twice"},
      {"unnamed column", "t,,theta2\n", ":1: header column 2 has no name"},
      {"non-numeric", header + "0,1,abc\n", ":2: column 'theta2' (3): 'abc' is not a number"},
      {"inf", header + "0,inf,1\n", ":2: column 'theta1' (2): 'inf' is not finite"},
      {"missing time", header + ",1,1\n", ":2: t is empty; every row needs a finite time"},
      {"nan time", header + "0,1,1\nNaN,1,1\n", ":3: t is nan; every row needs a finite time"},
      {"semicolons", "t;theta1;theta2\n0;1;1\n",
       ":1: the header's columns are separated by ';'; cradle reads comma-separated files"},
      {"tabs", "t\ttheta1\ttheta2\n0\t1\t1\n",
       ":1: the header's columns are separated by tabs; cradle reads comma-separated files"},
      {"time backwards", header + "0,1,1\n0.2,1,1\n0.1,1,1\n", ":4: time 0.1 is before the previous row's 0.2"},
      {"duplicate time", header + "0,1,1\n0,1,1\n", ":3: time 0 repeats the previous row's time"},
      {"degrees", header + "0,135,45\n", ":2: column 'theta1': 135 rad is outside +-4 pi"},
      {"short row", header + "0,1,1\n0.1,1\n0.2,1,1\n", ":3: expected 3 cells as in the header, found 2"},
      {"truncated last line", header + "0,1,1\n0.1,1", ":3: expected 3 cells as in the header, found 2 (truncated last line?)"},
      {"binary", std::string("t,theta1\0\x01\x02", 11), ":1: binary data"},
      {"one offset column", "t,theta1,theta2,x_rl\n0,1,1,0\n", "only one of 'x_rl', 'y_rl'"},
      {"half an offset", "t,theta1,theta2,x_rl,y_rl\n0,1,1,-0.6,\n", ":2: give both x_rl and y_rl"},
      {"offset in mm", "t,theta1,theta2,x_rl,y_rl\n0,1,1,-600,0\n", ":2: arm offset is more than 20 m"},
  };
  const std::string path = testing::ScratchDir() + "/bad.csv";
  for (const BadLog& bad : cases) {
    testing::WriteText(path, bad.text);
    TactileLog log;
    std::string error;
    EXPECT_FALSE(ReadTactileLog(path, &log, &error)) << bad.what;
    EXPECT_EQ(error.rfind(path + ":", 0), 0u) << bad.what << ": " << error;
    EXPECT_NE(error.find(bad.expected), std::string::npos)
        << bad.what << ": expected '" << bad.expected << "' in: " << error;
  }
  TactileLog log;
  std::string error;
  EXPECT_FALSE(ReadTactileLog(path + ".nonexistent", &log, &error));
  EXPECT_NE(error.find("cannot open"), std::string::npos);
}

// A log of three or four arms: theta3 (and theta4) read when asked for, with
// theta1's checks and errors; ignored by a two-arm read; written back.
TEST(TactileLog, ReadsTheReadingsOfMoreArms) {
  const std::string dir = testing::ScratchDir();
  const std::string path = dir + "/three.csv";
  testing::WriteText(path, "t,theta3,theta1,theta2\n0,0.5,1,2\n0.01,,1.1,2.1\n");
  TactileLog log;
  std::string error;
  ASSERT_TRUE(ReadTactileLog(path, 3, &log, &error)) << error;
  ASSERT_EQ(log.samples.size(), 2u);
  EXPECT_EQ(log.contacts, 3);
  EXPECT_EQ(log.samples[0].theta3, 0.5);
  EXPECT_EQ(log.samples[0].theta(2), 0.5);
  EXPECT_FALSE(log.samples[1].has_theta(2));
  EXPECT_FALSE(log.samples[0].has_theta(3));
  EXPECT_EQ(FormatTactileLog(log), "t,theta1,theta2,theta3\n0,1,2,0.5\n0.01,1.1,2.1,\n");
  TactileLog two;
  ASSERT_TRUE(ReadTactileLog(path, &two, &error)) << error;
  EXPECT_EQ(two.contacts, 2);
  EXPECT_FALSE(two.samples[0].has_theta(2));
  EXPECT_EQ(FormatTactileLog(two), "t,theta1,theta2\n0,1,2\n0.01,1.1,2.1\n");

  EXPECT_FALSE(ReadTactileLog(path, 4, &log, &error));
  EXPECT_EQ(error, path + ": missing required column 'theta4' in the header");
  testing::WriteText(path, "t,theta1,theta2,theta3\n0,1,2,57\n");
  EXPECT_FALSE(ReadTactileLog(path, 3, &log, &error));
  EXPECT_EQ(error, path + ":2: column 'theta3': 57 rad is outside +-4 pi; angles are in radians "
                          "(degrees given?)");
  testing::WriteText(path, "t,theta1,theta2,theta3\n0,1,2,x\n");
  EXPECT_FALSE(ReadTactileLog(path, 3, &log, &error));
  EXPECT_EQ(error.rfind(path + ":2: column 'theta3' (4): ", 0), 0u) << error;
  EXPECT_FALSE(ReadTactileLog(path, 5, &log, &error));
  EXPECT_EQ(error, path + ": a log has the readings of 2 to 4 arms, not 5");
}

}  // namespace
}  // namespace cradle
