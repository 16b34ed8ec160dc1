// The force and slip-event files: written, read back, and bad input refused
// with the file, the line and the problem.
#include "cradle/force_file.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

ForceRow SolvedRow(double t, double scale) {
  ForceRow row;
  row.t_s = t;
  row.solved = true;
  ContactForceEstimate& e = row.estimate;
  e.forces.normal_force_n << 3.0 * scale, 4.0 * scale;
  e.forces.friction_force_n << -1.5 * scale, 0.25 * scale;
  e.forces.required_friction << 0.5, 0.0625;
  e.normal_force_std_n << 0.1, 0.2;
  e.friction_force_std_n << 0.3, 0.4;
  e.required_friction_std << 0.01, 0.02;
  e.slip_probability << 0.125, 0.75;
  e.has_slip_probability = true;
  e.forces.flags = ContactForceFlag::kFriction1Exceeded;
  return row;
}

std::string Write(const std::string& text) {
  const std::string path = testing::ScratchDir() + "/file.csv";
  testing::WriteText(path, text);
  return path;
}

TEST(ForceFile, RoundTripsSolvedSingularAndOpeningRows) {
  std::vector<ForceRow> rows = {SolvedRow(0.0, 1.0), ForceRow(), SolvedRow(0.2, -1.0)};
  rows[1].t_s = 0.1;
  rows[1].estimate.forces.flags = ContactForceFlag::kSingular;
  rows[2].estimate.forces.required_friction(0) = std::numeric_limits<double>::infinity();
  rows[2].estimate.required_friction_std(0) = std::numeric_limits<double>::infinity();
  rows[2].estimate.forces.flags = ContactForceFlag::kContact1Opening;
  const std::string path = Write(FormatForceFile(rows, true));
  ForceFile file;
  std::string error;
  ASSERT_TRUE(ReadForceFile(path, &file, &error)) << error;
  ASSERT_EQ(file.rows.size(), 3u);
  EXPECT_TRUE(file.has_slip_probability);
  EXPECT_TRUE(file.rows[0].solved);
  EXPECT_EQ(file.rows[0].estimate.forces.normal_force_n, rows[0].estimate.forces.normal_force_n);
  EXPECT_EQ(file.rows[0].estimate.forces.friction_force_n,
            rows[0].estimate.forces.friction_force_n);
  EXPECT_EQ(file.rows[0].estimate.required_friction_std, rows[0].estimate.required_friction_std);
  EXPECT_EQ(file.rows[0].estimate.slip_probability, rows[0].estimate.slip_probability);
  EXPECT_EQ(file.rows[0].estimate.forces.flags, ContactForceFlag::kFriction1Exceeded);
  EXPECT_FALSE(file.rows[1].solved);
  EXPECT_TRUE(std::isnan(file.rows[1].estimate.forces.normal_force_n(0)));
  EXPECT_TRUE(std::isinf(file.rows[2].estimate.forces.required_friction(0)));
  EXPECT_EQ(file.rows[2].estimate.forces.flags, ContactForceFlag::kContact1Opening);
}

TEST(ForceFile, AFileRowFormatsAsItsForceRow) {
  for (const bool has_p : {true, false}) {
    ForceRow row = SolvedRow(0.25, -2.0);
    row.estimate.forces.required_friction(1) = std::numeric_limits<double>::infinity();
    std::string from_row, from_file_row;
    AppendForceRow(row, has_p, &from_row);
    AppendForceRow(MakeForceFileRow(row, has_p), &from_file_row);
    EXPECT_EQ(from_file_row, from_row);
    EXPECT_EQ(MakeForceFileRow(row, has_p).count, has_p ? 15 : 13);
  }
}

TEST(ForceFile, AFileRowReadsBackAsItsForceRow) {
  for (const bool has_p : {true, false}) {
    ForceRow row = SolvedRow(0.25, -2.0);
    row.estimate.forces.required_friction(1) = std::numeric_limits<double>::infinity();
    const ForceRow back = ForceRowFromFileRow(MakeForceFileRow(row, has_p));
    EXPECT_TRUE(back.solved);
    EXPECT_EQ(back.estimate.has_slip_probability, has_p);
    std::string from_row, from_back;
    AppendForceRow(row, has_p, &from_row);
    AppendForceRow(back, has_p, &from_back);
    EXPECT_EQ(from_back, from_row);
    ForceRow singular;
    singular.estimate.forces.flags = ContactForceFlag::kSingular;
    EXPECT_FALSE(ForceRowFromFileRow(MakeForceFileRow(singular, has_p)).solved);
  }
}

TEST(ForceFile, WithoutSlipProbabilityColumns) {
  const std::string path = Write(FormatForceFile({SolvedRow(0.0, 1.0)}, false));
  ForceFile file;
  std::string error;
  ASSERT_TRUE(ReadForceFile(path, &file, &error)) << error;
  EXPECT_FALSE(file.has_slip_probability);
  EXPECT_TRUE(std::isnan(file.rows[0].estimate.slip_probability(0)));
}

// Replaces the first occurrence of `from` in the file's text.
std::string Broken(const std::string& text, const std::string& from, const std::string& to) {
  std::string broken = text;
  broken.replace(broken.find(from), from.size(), to);
  return broken;
}

TEST(ForceFile, BadInputNamesFileLineAndProblem) {
  const std::string good = FormatForceFile({SolvedRow(0.0, 1.0), SolvedRow(0.5, 1.0)}, true);
  struct Case {
    std::string text, expected;
  };
  const std::vector<Case> cases = {
      {Broken(good, "N2_std,", "N2_sd,"), "missing required column 'N2_std'"},
      {Broken(good, "p_slip2,", "p_slip_2,"), "only one of 'p_slip1' and 'p_slip2'"},
      {Broken(good, "0.5,3,", "0.5,x,"), ":3: column 'N1': 'x' is not a number"},
      {Broken(good, "0.5,3,", "0.5,inf,"), ":3: column 'N1':"},
      {Broken(good, "0.5,3,", "0,3,"), ":3: t must be strictly increasing"},
      {Broken(good, "0.5,3,", ",3,"), ":3: column 't': every row needs a time"},
      {Broken(good, ",8\n0.5", ",-8\n0.5"), ":2: column 'flags':"},
      {Broken(good, ",8\n0.5", ",8.5\n0.5"), ":2: column 'flags':"},
  };
  for (const Case& c : cases) {
    const std::string path = Write(c.text);
    ForceFile file;
    std::string error;
    EXPECT_FALSE(ReadForceFile(path, &file, &error)) << c.expected;
    EXPECT_NE(error.find(path), std::string::npos) << error;
    EXPECT_NE(error.find(c.expected), std::string::npos) << error;
  }
}

SlipEpisode Episode(int contact, double start, double end) {
  SlipEpisode e;
  e.contact = contact;
  e.start_time_s = start;
  e.end_time_s = end;
  e.duration_s = end - start;
  e.peak_slip_rate_mps = -0.04;
  e.peak_slip_rate_std_mps = 0.002;
  e.distance_m = -0.01;
  e.distance_std_m = 0.003;
  e.distance_std_is_bound = true;
  e.peak_probability = 0.99;
  return e;
}

TEST(SlipEpisodeFile, RoundTripsAndAcceptsNoEpisode) {
  std::vector<SlipEpisode> episodes = {Episode(1, 0.5, 1.25), Episode(0, 0.25, 2.0)};
  episodes[1].open_at_end = true;
  episodes[1].distance_std_is_bound = false;
  std::vector<SlipEpisode> read;
  std::string error;
  ASSERT_TRUE(ReadSlipEpisodeFile(Write(FormatSlipEpisodeFile(episodes)), &read, &error)) << error;
  ASSERT_EQ(read.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(read[k].contact, episodes[k].contact);
    EXPECT_EQ(read[k].start_time_s, episodes[k].start_time_s);
    EXPECT_EQ(read[k].end_time_s, episodes[k].end_time_s);
    EXPECT_EQ(read[k].duration_s, episodes[k].duration_s);
    EXPECT_EQ(read[k].peak_slip_rate_mps, episodes[k].peak_slip_rate_mps);
    EXPECT_EQ(read[k].distance_m, episodes[k].distance_m);
    EXPECT_EQ(read[k].distance_std_m, episodes[k].distance_std_m);
    EXPECT_EQ(read[k].distance_std_is_bound, episodes[k].distance_std_is_bound);
    EXPECT_EQ(read[k].open_at_end, episodes[k].open_at_end);
  }
  ASSERT_TRUE(ReadSlipEpisodeFile(Write(FormatSlipEpisodeFile({})), &read, &error)) << error;
  EXPECT_TRUE(read.empty());
}

// The duration is end - start in doubles (2.07 - 0.2 = 1.8699999999999999);
// the file gives it to 12 significant digits, and the times as they are.
TEST(SlipEpisodeFile, TheDurationReadsAsTheTimesDifference) {
  SlipEpisode e = Episode(0, 0.2, 2.07);
  e.duration_s = e.end_time_s - e.start_time_s;
  ASSERT_NE(e.duration_s, 1.87);  // the doubles' rounding this test is about
  const std::string text = FormatSlipEpisodeFile({e});
  EXPECT_NE(text.find("\n1,0.2,2.07,1.87,"), std::string::npos) << text;
  SlipEpisode fine = Episode(1, 0.5, 0.623456789012345);
  fine.duration_s = 0.123456789012345;
  EXPECT_NE(FormatSlipEpisodeFile({fine}).find(",0.123456789012,"), std::string::npos);
}

TEST(SlipEpisodeFile, BadInputNamesFileLineAndProblem) {
  const std::string good = FormatSlipEpisodeFile({Episode(0, 0.5, 1.25)});
  struct Case {
    std::string text, expected;
  };
  const std::vector<Case> cases = {
      {Broken(good, "peak_probability,", "peak_p,"), "missing required column 'peak_probability'"},
      {Broken(good, "\n1,", "\n3,"), ":2: column 'contact': '3' is not 1 or 2"},
      {Broken(good, "1,0.5,1.25", "1,1.5,1.25"), ":2: column 'end': the episode ends before"},
      {Broken(good, "1,0.5,1.25", "1,nan,1.25"), ":2: column 'start':"},
      {Broken(good, ",1,0.99", ",2,0.99"), ":2: column 'distance_std_is_bound': '2' is not 0 or 1"},
      {Broken(good, "0.99,0\n", "0.99,yes\n"), ":2: column 'open_at_end':"},
  };
  for (const Case& c : cases) {
    const std::string path = Write(c.text);
    std::vector<SlipEpisode> read;
    std::string error;
    EXPECT_FALSE(ReadSlipEpisodeFile(path, &read, &error)) << c.expected;
    EXPECT_NE(error.find(path), std::string::npos) << error;
    EXPECT_NE(error.find(c.expected), std::string::npos) << error;
  }
}

}  // namespace
}  // namespace cradle
