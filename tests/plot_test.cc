#include "cradle/plot.h"

#include <filesystem>

#include "cradle/log_estimator.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

bool IsPng(const std::string& path) {
  const std::string bytes = testing::ReadText(path);
  return bytes.size() > 1000 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
}

bool IsSvg(const std::string& path) {
  const std::string text = testing::ReadText(path);
  return text.size() > 1000 && text.find("<svg") != std::string::npos &&
         text.find("</svg>") != std::string::npos;
}

struct Sample {
  Model model;
  StateTrajectory truth, batch, online;
};

Sample EstimatedSample() {
  Sample s;
  std::string error;
  EXPECT_TRUE(LoadModel(testing::DataPath("sample.yaml"), &s.model, &error)) << error;
  EXPECT_TRUE(ReadStateFile(testing::DataPath("sample_truth.csv"), &s.truth, &error)) << error;
  TactileLog log;
  EXPECT_TRUE(ReadTactileLog(testing::DataPath("sample_log.csv"), &log, &error)) << error;
  LogEstimationReport report;
  EXPECT_TRUE(EstimateLog(s.model, log, EstimationMode::kBatch, s.model.estimator, &s.batch,
                          &report, &error))
      << error;
  EXPECT_TRUE(EstimateLog(s.model, log, EstimationMode::kOnline, s.model.estimator, &s.online,
                          &report, &error))
      << error;
  return s;
}

TEST(Plot, WritesEveryFigureAsPngAndSvg) {
  const Sample s = EstimatedSample();
  const std::string dir = testing::ScratchDir() + "/figures";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteFigures(s.model, &s.truth, {{"batch", s.batch}, {"online", s.online}}, dir,
                           PlotOptions(), &written, &error))
      << error;
  EXPECT_EQ(written.size(), 10u);
  for (const char* name : {"links", "velocities", "joint_path", "snapshots", "errors"}) {
    EXPECT_TRUE(IsPng(dir + "/" + name + ".png")) << name;
    EXPECT_TRUE(IsSvg(dir + "/" + name + ".svg")) << name;
  }
  // Nothing else is left in the directory (no temporary files).
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 10);
  // Without a truth there is no error figure.
  const std::string no_truth = testing::ScratchDir() + "/no_truth";
  ASSERT_TRUE(WriteFigures(s.model, nullptr, {{"batch", s.batch}}, no_truth, PlotOptions(),
                           &written, &error))
      << error;
  EXPECT_EQ(written.size(), 8u);
  EXPECT_FALSE(testing::FileExists(no_truth + "/errors.png"));
}

TEST(Plot, MismatchedRowsFailAndWriteNothing) {
  const Sample s = EstimatedSample();
  StateTrajectory shifted = s.batch;
  shifted.rows[7].t += 0.001;
  StateTrajectory shorter = s.batch;
  shorter.rows.pop_back();
  const std::string dir = testing::ScratchDir() + "/figures";
  std::vector<std::string> written;
  std::string error;
  EXPECT_FALSE(WriteFigures(s.model, &s.truth, {{"shifted", shifted}}, dir, PlotOptions(),
                            &written, &error));
  EXPECT_NE(error.find("estimate 'shifted' data row 8"), std::string::npos) << error;
  EXPECT_FALSE(WriteFigures(s.model, &s.truth, {{"short", shorter}}, dir, PlotOptions(), &written,
                            &error));
  EXPECT_NE(error.find("500 rows, the truth 501"), std::string::npos) << error;
  EXPECT_FALSE(testing::FileExists(dir + "/links.png"));
  PlotOptions broken;
  broken.gnuplot = "cradle-no-such-gnuplot";
  EXPECT_FALSE(WriteFigures(s.model, &s.truth, {{"batch", s.batch}}, dir, broken, &written,
                            &error));
  EXPECT_NE(error.find("not found"), std::string::npos) << error;
  EXPECT_TRUE(written.empty());
}

// The README shows data/figures/*.png; they must be what the current code
// draws (`cmake --build build --target readme_figures` regenerates them).
TEST(Plot, ReadmeFiguresAreCurrent) {
  const Sample s = EstimatedSample();
  const std::string dir = testing::ScratchDir() + "/figures";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteFigures(s.model, &s.truth, {{"batch", s.batch}, {"online", s.online}}, dir,
                           PlotOptions(), &written, &error))
      << error;
  for (const char* name : {"links.png", "snapshots.png"}) {
    EXPECT_EQ(testing::ReadText(dir + "/" + name),
              testing::ReadText(testing::DataPath(std::string("figures/") + name)))
        << name << " differs from data/figures/" << name
        << ": run `cmake --build build --target readme_figures`";
  }
}

}  // namespace
}  // namespace cradle
