// End-to-end tests of the `cradle` tool, run as a user would run it.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <array>
#include <cstdio>
#include <string>

#include "cradle/scenario.h"
#include "cradle/simulator.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

// Runs the tool with `args`; returns its exit code and fills *output with
// stdout and stderr together.
int RunTool(const std::string& args, std::string* output) {
  const std::string command = std::string(CRADLE_TOOL_PATH) + " " + args + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buffer;
  output->clear();
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe) != nullptr) {
    *output += buffer.data();
  }
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(CradleTool, NoSubcommandPrintsHelp) {
  std::string output;
  EXPECT_EQ(RunTool("", &output), 0);
  for (const char* word : {"simulate", "estimate", "evaluate", "Usage"}) {
    EXPECT_NE(output.find(word), std::string::npos) << output;
  }
  for (const char* sub : {"simulate", "estimate", "evaluate"}) {
    EXPECT_EQ(RunTool(std::string(sub) + " --help", &output), 0);
    EXPECT_NE(output.find("--"), std::string::npos);
  }
}

TEST(CradleTool, SimulateEstimateEvaluate) {
  const std::string dir = testing::ScratchDir();
  std::string output;
  ASSERT_EQ(RunTool("simulate --scenario " + testing::DataPath("sample.yaml") + " --truth " + dir +
                        "/truth.csv --log " + dir + "/log.csv",
                    &output),
            0)
      << output;
  // The bundled sample is what the current simulator writes for it.
  EXPECT_EQ(testing::ReadText(dir + "/log.csv"), testing::ReadText(testing::DataPath("sample_log.csv")));
  EXPECT_EQ(testing::ReadText(dir + "/truth.csv"),
            testing::ReadText(testing::DataPath("sample_truth.csv")));
  ASSERT_EQ(RunTool("estimate --model " + testing::DataPath("sample.yaml") + " --log " + dir +
                        "/log.csv --out " + dir + "/estimate.csv --mode direct",
                    &output),
            0)
      << output;
  StateTrajectory estimate;
  std::string error;
  ASSERT_TRUE(ReadStateFile(dir + "/estimate.csv", &estimate, &error)) << error;
  EXPECT_TRUE(estimate.has_std);
  EXPECT_EQ(estimate.rows.size(), 501u);
  ASSERT_EQ(RunTool("evaluate --truth " + dir + "/truth.csv --estimate " + dir + "/estimate.csv --json",
                    &output),
            0)
      << output;
  EXPECT_NE(output.find("\"l_dot\""), std::string::npos) << output;
  EXPECT_NE(output.find("\"mean_nees\""), std::string::npos) << output;
  // A different seed gives a different log.
  ASSERT_EQ(RunTool("simulate --scenario " + testing::DataPath("sample.yaml") + " --truth " + dir +
                        "/truth2.csv --log " + dir + "/log2.csv --seed 99",
                    &output),
            0);
  EXPECT_NE(testing::ReadText(dir + "/log2.csv"), testing::ReadText(dir + "/log.csv"));
}

TEST(CradleTool, BadInputFailsWithFileAndLineAndWritesNothing) {
  const std::string dir = testing::ScratchDir();
  const std::string model = testing::DataPath("sample.yaml");
  const std::string out = dir + "/estimate.csv";
  struct Case {
    const char* what;
    std::string log;
    const char* expected;
  };
  const std::vector<Case> cases = {
      {"empty", "", "log.csv: empty file"},
      {"nan time", "t,theta1,theta2\n0,2.3,0.8\nnan,2.3,0.8\n", "log.csv:3: column 't'"},
      {"non-increasing", "t,theta1,theta2\n0,2.3,0.8\n0,2.3,0.8\n", "log.csv:3: time 0 repeats"},
      {"degrees", "t,theta1,theta2\n0,135,45\n0.1,135,45\n", "log.csv:2: column 'theta1'"},
      {"singular", "t,theta1,theta2\n0,1,1\n0.1,1,1\n", "singular geometry in every row"},
  };
  std::string output;
  for (const Case& c : cases) {
    testing::WriteText(dir + "/log.csv", c.log);
    EXPECT_EQ(RunTool("estimate --model " + model + " --log " + dir + "/log.csv --out " + out +
                          " --mode direct",
                      &output),
              1)
        << c.what;
    EXPECT_NE(output.find("cradle: error: "), std::string::npos) << output;
    EXPECT_NE(output.find(c.expected), std::string::npos) << c.what << ": " << output;
    EXPECT_FALSE(testing::FileExists(out)) << c.what;
  }
  // A bad model file.
  testing::WriteText(dir + "/model.yaml", "arm_radius: 0.1\n");
  testing::WriteText(dir + "/log.csv", "t,theta1,theta2\n0,2.3,0.8\n0.1,2.3,0.8\n");
  EXPECT_EQ(RunTool("estimate --model " + dir + "/model.yaml --log " + dir + "/log.csv --out " + out,
                    &output),
            1);
  EXPECT_NE(output.find("model.yaml:1: missing required key 'arm_offset'"), std::string::npos)
      << output;
  EXPECT_FALSE(testing::FileExists(out));
  // A scenario that goes singular writes neither truth nor log.
  testing::WriteText(dir + "/scenario.yaml",
                     "arm_radius: 0.1\narm_offset: [-0.6, 0]\nlink_lengths: [15, 15]\n"
                     "min_abs_sin: 0.1\nsensor: {theta_std: 0.01}\nsimulation:\n  duration: 3\n"
                     "  initial_theta: [2.3, 0.8]\n  theta1_rate: {constant: 0}\n"
                     "  theta2_rate: {constant: -1}\n");
  EXPECT_EQ(RunTool("simulate --scenario " + dir + "/scenario.yaml --truth " + dir + "/t.csv --log " +
                        dir + "/l.csv",
                    &output),
            1);
  EXPECT_NE(output.find("scenario.yaml: at t = "), std::string::npos) << output;
  EXPECT_FALSE(testing::FileExists(dir + "/t.csv"));
  EXPECT_FALSE(testing::FileExists(dir + "/l.csv"));
  // An unknown mode is a usage error.
  EXPECT_EQ(RunTool("estimate --model " + model + " --log " + dir + "/log.csv --out " + out +
                        " --mode magic",
                    &output),
            2);
  EXPECT_NE(output.find("magic not in"), std::string::npos) << output;
  EXPECT_FALSE(testing::FileExists(out));
}

TEST(CradleTool, EveryModeWritesOneRowPerLogRow) {
  const std::string dir = testing::ScratchDir();
  std::string output;
  for (const char* mode : {"online", "fixed-lag", "batch", "direct"}) {
    ASSERT_EQ(RunTool("estimate --model " + testing::DataPath("sample_async.yaml") + " --log " +
                          testing::DataPath("sample_async_log.csv") + " --out " + dir +
                          "/e.csv --window 20 --mode " + mode,
                      &output),
              0)
        << output;
    StateTrajectory estimate;
    std::string error;
    ASSERT_TRUE(ReadStateFile(dir + "/e.csv", &estimate, &error)) << error;
    EXPECT_EQ(estimate.rows.size(), 641u) << mode;
    EXPECT_TRUE(estimate.has_std && estimate.has_flags) << mode;
  }
  EXPECT_EQ(RunTool("estimate --model " + testing::DataPath("sample.yaml") + " --log " +
                        testing::DataPath("sample_log.csv") + " --out " + dir + "/e.csv --window 1",
                    &output),
            2);
}

TEST(CradleTool, PlotWritesFiguresAndRejectsMismatchedInputs) {
  const std::string dir = testing::ScratchDir();
  std::string output;
  ASSERT_EQ(RunTool("estimate --model " + testing::DataPath("sample.yaml") + " --log " +
                        testing::DataPath("sample_log.csv") + " --out " + dir + "/batch.csv",
                    &output),
            0)
      << output;
  const std::string base = "plot --model " + testing::DataPath("sample.yaml") + " --truth " +
                           testing::DataPath("sample_truth.csv") + " --out " + dir + "/figures";
  ASSERT_EQ(RunTool(base + " --estimate " + dir + "/batch.csv --label batch", &output), 0)
      << output;
  EXPECT_TRUE(testing::FileExists(dir + "/figures/links.svg"));
  EXPECT_TRUE(testing::FileExists(dir + "/figures/errors.png"));
  // An estimate of another log.
  ASSERT_EQ(RunTool("estimate --model " + testing::DataPath("sample_async.yaml") + " --log " +
                        testing::DataPath("sample_async_log.csv") + " --out " + dir + "/async.csv",
                    &output),
            0);
  const std::string other = base + "2 --estimate " + dir + "/async.csv";
  EXPECT_EQ(RunTool(other, &output), 1);
  EXPECT_NE(output.find("has 641 rows, the truth 501"), std::string::npos) << output;
  EXPECT_FALSE(testing::FileExists(dir + "/figures2/links.png"));
  EXPECT_EQ(RunTool(base + " --estimate " + dir + "/batch.csv --label a --label b", &output), 1);
  EXPECT_NE(output.find("one --label per --estimate"), std::string::npos) << output;
  EXPECT_EQ(RunTool(base + " --estimate " + dir + "/missing.csv", &output), 2);
}

// An interrupted run leaves the old output (or none), never a partial file.
TEST(CradleTool, KilledRunLeavesTheOldOutput) {
  const std::string dir = testing::ScratchDir();
  Scenario scenario;
  std::string error;
  ASSERT_TRUE(LoadScenario(testing::DataPath("sample.yaml"), &scenario, &error)) << error;
  scenario.duration = 200.0;  // 20001 rows: several seconds of online estimation
  SimulationResult sim;
  ASSERT_TRUE(Simulate(scenario, 1, &sim, &error)) << error;
  ASSERT_TRUE(WriteTactileLog(dir + "/long.csv", sim.log, &error)) << error;
  const std::string out = dir + "/estimate.csv";
  for (const int delay_ms : {300, 1500}) {
    testing::WriteText(out, "old\n");
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::execl(CRADLE_TOOL_PATH, "cradle", "estimate", "--model",
              testing::DataPath("sample.yaml").c_str(), "--log", (dir + "/long.csv").c_str(),
              "--out", out.c_str(), "--mode", "online", "--quiet", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed";
    EXPECT_EQ(testing::ReadText(out), "old\n");
  }
  // Uninterrupted, the same run replaces the file whole.
  std::string output;
  ASSERT_EQ(RunTool("estimate --model " + testing::DataPath("sample.yaml") + " --log " + dir +
                        "/long.csv --out " + out + " --mode batch --quiet",
                    &output),
            0)
      << output;
  StateTrajectory estimate;
  ASSERT_TRUE(ReadStateFile(out, &estimate, &error)) << error;
  EXPECT_EQ(estimate.rows.size(), sim.log.samples.size());
}

TEST(CradleTool, EvaluateRejectsMismatchedFiles) {
  const std::string dir = testing::ScratchDir();
  std::string output;
  ASSERT_EQ(RunTool("estimate --model " + testing::DataPath("sample_async.yaml") + " --log " +
                        testing::DataPath("sample_async_log.csv") + " --out " + dir + "/e.csv",
                    &output),
            0)
      << output;
  EXPECT_EQ(RunTool("evaluate --truth " + testing::DataPath("sample_truth.csv") + " --estimate " +
                        dir + "/e.csv",
                    &output),
            1);
  EXPECT_NE(output.find("rows"), std::string::npos) << output;
}

}  // namespace
}  // namespace cradle
