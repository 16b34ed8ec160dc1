#include "util/csv.h"

#include <cmath>
#include <limits>

#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace internal {
namespace {

TEST(Csv, FormatNumberRoundTripsExactly) {
  for (const double v : {0.0, -0.0, 1.0 / 3.0, 2.356194490192345, 1e-300, -123456.789e10,
                         std::numeric_limits<double>::denorm_min(),
                         std::numeric_limits<double>::max()}) {
    double parsed = 0.0;
    bool missing = true;
    std::string problem;
    ASSERT_TRUE(ParseCell(FormatNumber(v), &parsed, &missing, &problem)) << problem;
    EXPECT_FALSE(missing);
    EXPECT_EQ(parsed, v);
  }
  EXPECT_EQ(FormatNumber(std::nan("")), "nan");
}

TEST(Csv, ParseCellRejectsWhatIsNotAFiniteNumber) {
  double value = 0.0;
  bool missing = false;
  std::string problem;
  for (const char* bad : {"abc", "1.2.3", "1e", "0x10", "inf", "-inf", "1,5", "1e999", "--1"}) {
    EXPECT_FALSE(ParseCell(bad, &value, &missing, &problem)) << bad;
    EXPECT_FALSE(problem.empty());
  }
  EXPECT_TRUE(ParseCell("", &value, &missing, &problem));
  EXPECT_TRUE(missing);
  EXPECT_TRUE(ParseCell("NaN", &value, &missing, &problem));
  EXPECT_TRUE(missing);
  EXPECT_TRUE(ParseCell("+2.5e-1", &value, &missing, &problem));
  EXPECT_FALSE(missing);
  EXPECT_EQ(value, 0.25);
}

TEST(Csv, ReadsCommentsCrlfAndBom) {
  const std::string path = testing::ScratchDir() + "/table.csv";
  testing::WriteText(path, "\xEF\xBB\xBF# a comment\r\na, b\r\n1, 2\r\n\r\n# more\r\n3,4\r\n");
  CsvTable table;
  std::string error;
  ASSERT_TRUE(ReadCsv(path, &table, &error)) << error;
  EXPECT_EQ(table.header, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(table.rows.size(), 2u);
  EXPECT_EQ(table.rows[0].line, 3);
  EXPECT_EQ(table.rows[1].cells[1], "4");
  EXPECT_EQ(table.rows[1].line, 6);
}

// A file of another delimiter is named as such (any of cradle's CSV
// files: its header reads as one column); a single column without one
// reads.
TEST(Csv, AnotherDelimiterIsNamed) {
  const std::string path = testing::ScratchDir() + "/table.csv";
  CsvTable table;
  std::string error;
  testing::WriteText(path, "# comment\nt;theta1\n0;1\n");
  EXPECT_FALSE(ReadCsv(path, &table, &error));
  EXPECT_EQ(error, path + ":2: the header's columns are separated by ';'; cradle reads "
                          "comma-separated files");
  testing::WriteText(path, "t\tl1\n0\t1\n");
  EXPECT_FALSE(ReadCsv(path, &table, &error));
  EXPECT_NE(error.find(":1: the header's columns are separated by tabs"), std::string::npos)
      << error;
  testing::WriteText(path, "t\n0\n");
  EXPECT_TRUE(ReadCsv(path, &table, &error)) << error;
}

}  // namespace
}  // namespace internal
}  // namespace cradle
