// End-to-end tests of the `cradle` tool, run as a user would run it.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "cradle/scenario.h"
#include "cradle/simulator.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"
#include "cradle/force_file.h"
#include "cradle/chain_state_file.h"
#include "cradle/log_estimator.h"
#include "cradle/model.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace cradle {
namespace {

using testing::RunCommand;

// Runs the tool with `args`; returns its exit code and fills *output with
// stdout and stderr together.
int RunTool(const std::string& args, std::string* output) {
  return RunCommand(std::string(CRADLE_TOOL_PATH) + " " + args + " 2>&1", output);
}

// The same with stdout in *out and stderr in *err (kept in `err_file`).
int RunToolSplit(const std::string& args, const std::string& err_file, std::string* out,
                 std::string* err) {
  const int code = RunCommand(std::string(CRADLE_TOOL_PATH) + " " + args + " 2>" + err_file, out);
  *err = testing::ReadText(err_file);
  return code;
}

bool IsSymlink(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode);
}

std::string LinkTarget(const std::string& path) {
  std::error_code ec;
  return std::filesystem::read_symlink(path, ec).string();
}

// Files in `dir`, hidden ones included.
std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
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

// Objects of N links: the bundled person and three-arm object simulate and
// are estimated in direct mode (the truth's columns, each with its _std,
// then flags), the person in every mode, the three-arm object in batch too;
// online and fixed-lag refuse the three-arm object, naming the model's line,
// with a non-zero exit and no output file.
TEST(CradleTool, SimulatesAndEstimatesObjectsOfNLinks) {
  const std::string dir = testing::ScratchDir();
  std::string output;
  // Each file's name, its log's header and the line of its `contacts:`.
  for (const auto& [name, header, line] :
       {std::make_tuple("person.yaml", "t,theta1,theta2\n", ":9: "),
        std::make_tuple("three_arms.yaml", "t,theta1,theta2,theta3\n", ":10: ")}) {
    const std::string log = dir + "/" + name + ".log.csv", truth = dir + "/" + name + ".truth.csv";
    ASSERT_EQ(RunTool("simulate --scenario " + testing::DataPath(name) + " --truth " + truth +
                          " --log " + log,
                      &output),
              0)
        << output;
    EXPECT_NE(output.find("cradle: simulated 501 rows of an object of "), std::string::npos)
        << output;
    EXPECT_EQ(testing::ReadText(log).rfind(header, 0), 0u) << name;
    EXPECT_NE(testing::ReadText(truth).find(",joint1_x,joint1_y,"), std::string::npos) << name;
    const std::string direct = dir + "/" + name + ".direct.csv";
    ASSERT_EQ(RunTool("estimate --model " + testing::DataPath(name) + " --log " + log +
                          " --out " + direct + " --mode direct",
                      &output),
              0)
        << output;
    EXPECT_NE(output.find("cradle: direct estimate of 501 rows of an object of "),
              std::string::npos)
        << output;
    const std::string truth_header = testing::ReadText(truth).substr(
        0, testing::ReadText(truth).find('\n'));
    const std::string direct_header = testing::ReadText(direct).substr(
        0, testing::ReadText(direct).find('\n'));
    EXPECT_EQ(direct_header.rfind(truth_header + ",", 0), 0u) << direct_header;
    EXPECT_NE(direct_header.find(",l1_std,"), std::string::npos) << direct_header;
    EXPECT_EQ(direct_header.substr(direct_header.size() - 6), ",flags") << direct_header;
    // evaluate scores it column by column, by name.
    ASSERT_EQ(RunTool("evaluate --truth " + truth + " --estimate " + direct, &output), 0)
        << output;
    EXPECT_EQ(output.rfind("quantity ", 0), 0u) << output;
    EXPECT_NE(output.find("\njoints "), std::string::npos) << output;
    EXPECT_NE(output.find("\njoint2_y "), std::string::npos) << output;
    EXPECT_NE(output.find("\nl" + std::to_string(std::string(header).size() > 20 ? 3 : 2) + " "),
              std::string::npos)
        << output;
    EXPECT_NE(RunTool("estimate --model " + testing::DataPath(name) + " --log " + log +
                          " --out " + dir + "/forces_out.csv --mode direct --forces " + dir +
                          "/f.csv",
                      &output),
              0);
    // Direct has no covariance of the contacted part for the forces; the
    // three-arm scenario has no masses.
    EXPECT_NE(output.find(std::string(name) == "person.yaml" ? "--forces for an object of 4 links takes the window modes"
                                        : "the forces need the model's 'object:' section"),
              std::string::npos)
        << output;
    EXPECT_FALSE(std::filesystem::exists(dir + "/forces_out.csv"));
    EXPECT_FALSE(std::filesystem::exists(dir + "/f.csv"));
    // plot draws its files; a --forces that cannot be drawn is refused and
    // nothing is drawn
    ASSERT_EQ(RunTool("plot --model " + testing::DataPath(name) + " --truth " + truth +
                          " --estimate " + direct + " --out " + dir + "/figures_" + name,
                      &output),
              0)
        << output;
    EXPECT_NE(output.find("cradle: wrote 10 figures to "), std::string::npos) << output;
    EXPECT_TRUE(testing::FileExists(dir + "/figures_" + name + "/snapshots.png"));
    EXPECT_NE(RunTool("plot --model " + testing::DataPath(name) + " --truth " + truth +
                          " --forces " + truth + " --out " + dir + "/forces_figures_" + name,
                      &output),
              0);
    // (the truth is no force file: the person's plot refuses it reading it,
    // the three-arm one before, naming the model's line).
    EXPECT_NE(output.find(std::string(name) == "person.yaml"
                              ? truth + ": "
                              : testing::DataPath(name) + line +
                                    "--forces: the contacts figure draws the force file of two"),
              std::string::npos)
        << output;
    EXPECT_FALSE(std::filesystem::exists(dir + "/forces_figures_" + name));
    // The window modes: the person's contacted part is the paper's object;
    // the three-arm object's are the M-contact smoothers.
    const bool person = std::string(name) == "person.yaml";
    for (const char* mode : {"online", "fixed-lag", "batch"}) {
      const std::string out = dir + "/" + name + "." + mode + ".csv";
      const std::string forces = dir + "/" + name + "." + mode + ".forces.csv";
      const int code = RunTool("estimate --model " + testing::DataPath(name) + " --log " + log +
                                   " --out " + out + " --mode " + mode +
                                   (person ? " --forces " + forces : std::string()),
                               &output);
      if (person) {
        ASSERT_EQ(code, 0) << mode << ": " << output;
        EXPECT_NE(output.find(std::string("cradle: ") + mode + " estimate of 501 rows of an "
                              "object of 4 links on 2 arms written to "),
                  std::string::npos)
            << output;
        EXPECT_NE(output.find(", forces to " + forces), std::string::npos) << output;
        EXPECT_EQ(testing::ReadText(out).substr(0, direct_header.size() + 1),
                  direct_header + "\n")
            << mode;
        // The force file of the paper's object: a row per estimate row.
        ForceFile read;
        std::string error;
        ASSERT_TRUE(ReadForceFile(forces, &read, &error)) << error;
        ASSERT_EQ(read.rows.size(), 501u) << mode;
        EXPECT_FALSE(read.has_slip_probability);
        int solved = 0;
        for (const ForceRow& row : read.rows) solved += row.solved ? 1 : 0;
        EXPECT_EQ(solved, 501) << mode;
        EXPECT_GT(read.rows[100].estimate.forces.normal_force_n(1), 0.0) << mode;
        continue;
      }
      // The three-arm object in every mode: the M-contact smoothers (batch
      // whole, online and fixed-lag over a window), every column of the
      // direct estimate's header.
      ASSERT_EQ(code, 0) << mode << ": " << output;
      EXPECT_NE(output.find(std::string("cradle: ") + mode + " estimate of 501 rows of an object "
                            "of 3 links on 3 arms written to "),
                std::string::npos)
          << output;
      EXPECT_EQ(testing::ReadText(out).substr(0, direct_header.size() + 1), direct_header + "\n")
          << mode;
    }
  }
  // The person's forces drawn beside its states: the contacts figure too.
  const std::string person = dir + "/person.yaml";
  ASSERT_EQ(RunTool("plot --model " + testing::DataPath("person.yaml") + " --truth " + person +
                        ".truth.csv --estimate " + person + ".batch.csv --forces " + person +
                        ".batch.forces.csv --out " + dir + "/person_contacts",
                    &output),
            0)
      << output;
  EXPECT_NE(output.find("cradle: wrote 12 figures to "), std::string::npos) << output;
  EXPECT_TRUE(testing::FileExists(dir + "/person_contacts/contacts.png"));
  // The person's true forces and slip episodes, its estimate's, scored.
  ASSERT_EQ(RunTool("simulate --scenario " + testing::DataPath("person.yaml") + " --truth " + dir +
                        "/p.csv --log " + dir + "/pl.csv --forces-truth " + dir +
                        "/pf.csv --events-truth " + dir + "/pv.csv",
                    &output),
            0)
      << output;
  EXPECT_NE(output.find(", true forces " + dir + "/pf.csv, true slip episodes " + dir + "/pv.csv"),
            std::string::npos)
      << output;
  ASSERT_EQ(RunTool("estimate --model " + testing::DataPath("person.yaml") + " --log " + dir +
                        "/pl.csv --out " + dir + "/pe.csv --forces " + dir + "/pef.csv --events " +
                        dir + "/pev.csv",
                    &output),
            0)
      << output;
  ASSERT_EQ(RunTool("evaluate --truth " + dir + "/p.csv --estimate " + dir + "/pe.csv --forces-truth " +
                        dir + "/pf.csv --forces " + dir + "/pef.csv --events-truth " + dir +
                        "/pv.csv --events " + dir + "/pev.csv",
                    &output),
            0)
      << output;
  EXPECT_NE(output.find("\nContact forces\n"), std::string::npos) << output;
  EXPECT_NE(output.find("\nSlip episodes\n"), std::string::npos) << output;
  EXPECT_NE(output.find("false episodes "), std::string::npos) << output;
  // Three arms: no slip episodes (their file is of two contacts); forces
  // need masses; nothing is written.
  for (const auto& [option, message] :
       {std::make_pair("--events-truth", "are for objects on two arms; this one rests on 3"),
        std::make_pair("--forces-truth", "the true forces need the model's 'object:' section")}) {
    EXPECT_NE(RunTool("simulate --scenario " + testing::DataPath("three_arms.yaml") + " --truth " +
                          dir + "/t.csv --log " + dir + "/tl.csv " + option + " " + dir + "/tx.csv",
                      &output),
              0);
    EXPECT_NE(output.find(message), std::string::npos) << output;
    EXPECT_FALSE(std::filesystem::exists(dir + "/t.csv"));
  }
  // With masses, three arms' forces: the least friction over the family,
  // true and estimated (direct), scored by name.
  testing::WriteText(dir + "/arms.yaml",
                     testing::ReadText(testing::DataPath("three_arms.yaml")) +
                         "object:\n  link_masses: [2.0, 1.5, 2.5]\n");
  ASSERT_EQ(RunTool("simulate --scenario " + dir + "/arms.yaml --truth " + dir + "/at.csv --log " +
                        dir + "/al.csv --forces-truth " + dir + "/aft.csv",
                    &output),
            0)
      << output;
  EXPECT_EQ(testing::ReadText(dir + "/aft.csv").rfind("t,N1,N2,N3,F1,F2,F3,", 0), 0u);
  ASSERT_EQ(RunTool("estimate --model " + dir + "/arms.yaml --log " + dir + "/al.csv --out " + dir +
                        "/ad.csv --mode direct --forces " + dir + "/af.csv",
                    &output),
            0)
      << output;
  ASSERT_EQ(RunTool("evaluate --truth " + dir + "/at.csv --estimate " + dir + "/ad.csv " +
                        "--forces-truth " + dir + "/aft.csv --forces " + dir + "/af.csv",
                    &output),
            0)
      << output;
  EXPECT_NE(output.find("\nContact forces\n"), std::string::npos) << output;
  EXPECT_NE(output.find("\nmu_least "), std::string::npos) << output;
  EXPECT_NE(RunTool("estimate --model " + testing::DataPath("three_arms.yaml") + " --log " + dir +
                        "/three_arms.yaml.log.csv --out " + dir + "/te.csv --mode direct --events " +
                        dir + "/tev.csv",
                    &output),
            0);
  EXPECT_NE(output.find("--events is for objects on two arms"), std::string::npos) << output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/te.csv"));
}

// The window modes' force file of M arms (data/draped.yaml: three arms,
// masses): every row's forces at its estimated angles, mu_least's std from
// their joint covariance (ComputeChainForceRowFromAngles), scored by
// evaluate; the covariance is the estimate's (its diagonal the theta std
// columns).
TEST(CradleTool, TheWindowModesWriteTheForcesOfMArms) {
  const std::string dir = testing::ScratchDir();
  std::string output, error;
  // Two seconds of the bundled scenario, for time.
  const std::string model_path = dir + "/draped.yaml";
  std::string text = testing::ReadText(testing::DataPath("draped.yaml"));
  ASSERT_NE(text.find("duration: 5.0"), std::string::npos);
  text.replace(text.find("duration: 5.0"), 13, "duration: 2.0");
  testing::WriteText(model_path, text);
  ASSERT_EQ(RunTool("simulate --scenario " + model_path + " --truth " + dir + "/t.csv --log " + dir +
                        "/l.csv --forces-truth " + dir + "/ft.csv",
                    &output),
            0)
      << output;
  Model model;
  EstimatorOptions options;
  ASSERT_TRUE(LoadModel(model_path, &model, &options, &error)) << error;
  TactileLog log;
  ASSERT_TRUE(ReadTactileLog(dir + "/l.csv", 3, &log, &error)) << error;
  for (const std::string mode : {"batch", "online", "fixed-lag"}) {
    SCOPED_TRACE(mode);
    ASSERT_EQ(RunTool("estimate --model " + model_path + " --log " + dir + "/l.csv --out " + dir +
                          "/e.csv --mode " + mode + " --forces " + dir + "/f.csv",
                      &output),
              0)
        << output;
    EstimationMode parsed = EstimationMode::kBatch;
    ASSERT_TRUE(ParseEstimationMode(mode, &parsed));
    ChainStateTrajectory estimate;
    LogEstimationReport report;
    ASSERT_TRUE(EstimateChainLog(model, log, parsed, options, &estimate, &report, &error)) << error;
    ASSERT_EQ(estimate.theta_covariance.size(), estimate.t.size());
    std::string expected = FormatChainForceHeader(3);
    for (std::size_t k = 0; k < estimate.t.size(); ++k) {
      std::vector<double> theta(3);
      const Eigen::MatrixXd p = ThetaCovarianceOf(estimate.theta_covariance[k]);
      ASSERT_EQ(p.rows(), 3);
      for (int c = 0; c < 3; ++c) {
        const int column = estimate.layout.theta_column(c);
        theta[c] = estimate.value[k][column];
        EXPECT_NEAR(std::sqrt(p(c, c)), estimate.std[k][column], 1e-12 * estimate.std[k][column]);
      }
      EXPECT_NE(p(0, 2), 0.0);  // the closures correlate the angles
      AppendChainForceRow(ComputeChainForceRowFromAngles(model, estimate.t[k], theta, p),
                          &expected);
    }
    EXPECT_EQ(testing::ReadText(dir + "/f.csv"), expected);
    ASSERT_EQ(RunTool("evaluate --truth " + dir + "/t.csv --estimate " + dir + "/e.csv " +
                          "--forces-truth " + dir + "/ft.csv --forces " + dir + "/f.csv",
                      &output),
              0)
        << output;
    EXPECT_NE(output.find("\nmu_least "), std::string::npos) << output;
  }
}

// On two arms of different radii (not the paper's object) --forces writes
// the force file of M arms and --events the episodes beside it, in every
// mode: the episodes those of a run without --forces.
TEST(CradleTool, TheForcesOfMArmsKeepTheEpisodes) {
  const std::string dir = testing::ScratchDir();
  std::string output;
  std::string text = testing::ReadText(testing::DataPath("person.yaml"));
  const std::string arm2 = "{link: 3, side: -1, radius: 0.05,";
  ASSERT_NE(text.find(arm2), std::string::npos);
  text.replace(text.find(arm2), arm2.size(), "{link: 3, side: -1, radius: 0.06,");
  testing::WriteText(dir + "/p2.yaml", text);
  ASSERT_EQ(RunTool("simulate --scenario " + dir + "/p2.yaml --truth " + dir + "/t.csv --log " +
                        dir + "/l.csv",
                    &output),
            0)
      << output;
  for (const std::string mode : {"batch", "fixed-lag", "online", "direct"}) {
    SCOPED_TRACE(mode);
    const std::string run = "estimate --model " + dir + "/p2.yaml --log " + dir +
                            "/l.csv --mode " + mode + " --events " + dir + "/";
    ASSERT_EQ(RunTool(run + "v.csv --out " + dir + "/e.csv", &output), 0) << output;
    ASSERT_EQ(RunTool(run + "vf.csv --out " + dir + "/ef.csv --forces " + dir + "/f.csv", &output),
              0)
        << output;
    EXPECT_EQ(testing::ReadText(dir + "/vf.csv"), testing::ReadText(dir + "/v.csv"));
    EXPECT_EQ(testing::ReadText(dir + "/ef.csv"), testing::ReadText(dir + "/e.csv"));
    EXPECT_EQ(testing::ReadText(dir + "/f.csv").rfind("t,N1,N2,F1,F2,", 0), 0u);
    std::filesystem::remove(dir + "/vf.csv");
  }
}

// Golden (label `golden`): the bundled logs and truths are, byte for byte,
// what the current simulator writes for their scenarios; any change of the
// simulated numbers, to the last digit, fails it until data/ is
// regenerated with `cradle simulate`.
TEST(CradleToolGolden, BundledLogsAreWhatTheSimulatorWrites) {
  const std::string dir = testing::ScratchDir();
  std::string output;
  for (const std::string name : {"sample", "sample_async"}) {
    ASSERT_EQ(RunTool("simulate --scenario " + testing::DataPath(name + ".yaml") + " --truth " +
                          dir + "/truth.csv --log " + dir + "/log.csv",
                      &output),
              0)
        << output;
    EXPECT_EQ(testing::ReadText(dir + "/log.csv"),
              testing::ReadText(testing::DataPath(name + "_log.csv")))
        << "data/" << name << "_log.csv";
    EXPECT_EQ(testing::ReadText(dir + "/truth.csv"),
              testing::ReadText(testing::DataPath(name + "_truth.csv")))
        << "data/" << name << "_truth.csv";
  }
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
      {"nan time", "t,theta1,theta2\n0,2.3,0.8\nnan,2.3,0.8\n",
       "log.csv:3: t is nan; every row needs a finite time"},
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
  for (const std::string mode : {"online", "fixed-lag", "batch", "direct"}) {
    const bool windowed = mode == "online" || mode == "fixed-lag";
    ASSERT_EQ(RunTool("estimate --model " + testing::DataPath("sample_async.yaml") + " --log " +
                          testing::DataPath("sample_async_log.csv") + " --out " + dir +
                          "/e.csv --mode " + mode + (windowed ? " --window 20" : ""),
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
  // --threads changes nothing but the time.
  for (const char* threads : {"1", "2"}) {
    ASSERT_EQ(RunTool("estimate --quiet --model " + testing::DataPath("sample.yaml") + " --log " +
                          testing::DataPath("sample_log.csv") + " --out " + dir + "/threads" +
                          threads + ".csv --threads " + threads,
                      &output),
              0)
        << output;
  }
  EXPECT_EQ(testing::ReadText(dir + "/threads1.csv"), testing::ReadText(dir + "/threads2.csv"));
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
  EXPECT_EQ(RunTool(base + " --estimate " + dir + "/batch.csv --label a --label b", &output), 2);
  EXPECT_NE(output.find("one --label per --estimate"), std::string::npos) << output;
  EXPECT_EQ(RunTool(base + " --estimate " + dir + "/missing.csv", &output), 2);
}

// A long log (100001 rows: an estimate of about 60 MB) in `dir`.
std::string WriteLongLog(const std::string& dir, std::size_t* rows) {
  Scenario scenario;
  std::string error;
  EXPECT_TRUE(LoadScenario(testing::DataPath("sample.yaml"), &scenario, &error)) << error;
  scenario.duration = 1000.0;
  SimulationResult sim;
  EXPECT_TRUE(Simulate(scenario, 1, &sim, &error)) << error;
  const std::string log = dir + "/long.csv";
  EXPECT_TRUE(WriteTactileLog(log, sim.log, &error)) << error;
  *rows = sim.log.samples.size();
  return log;
}

// Runs `cradle estimate` of `log` in `mode` onto dir/estimate.csv (first
// holding `old_contents`, every other file of `dir` but the log removed) and
// sends it `signal_number` as soon as it writes: a new file with contents
// appears beside the output (a temporary file) or the output is no longer
// the old one. Returns whether it was caught writing (not finished first),
// with its wait status.
bool SignalWhileWriting(const std::string& dir, const std::string& log, const char* mode,
                        const std::string& old_contents, int signal_number, int* status) {
  const std::string out = dir + "/estimate.csv";
  const std::string log_name = std::filesystem::path(log).filename().string();
  for (const std::string& name : Entries(dir)) {
    if (name != log_name) std::filesystem::remove(dir + "/" + name);
  }
  testing::WriteText(out, old_contents);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl(CRADLE_TOOL_PATH, "cradle", "estimate", "--model",
            testing::DataPath("sample.yaml").c_str(), "--log", log.c_str(), "--out", out.c_str(),
            "--mode", mode, "--quiet", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  bool writing = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!writing && std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, status, WNOHANG) == pid) return false;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
      const std::string name = entry.path().filename().string();
      std::error_code size_ec;
      const auto size = std::filesystem::file_size(entry.path(), size_ec);
      if (size_ec) continue;
      if ((name == "estimate.csv" && size != old_contents.size()) ||
          (name != "estimate.csv" && name != log_name && size > 0)) {
        writing = true;
      }
    }
    if (!writing) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  ::kill(pid, writing ? signal_number : SIGKILL);
  ::waitpid(pid, status, 0);
  // (Signalled but exited 0: it finished before the signal came.)
  return writing && WIFSIGNALED(*status);
}

// An interrupted run leaves the old output, never a partial file: the run
// is killed while it writes the output (a large estimate, so writing takes a
// while). direct writes its estimate at the end; online writes each row to a
// hidden temporary file as it is estimated. Killed while either writes, the
// run leaves the old output as it was.
TEST(CradleTool, KilledRunLeavesTheOldOutput) {
  const std::string dir = testing::ScratchDir();
  std::size_t rows = 0;
  const std::string log = WriteLongLog(dir, &rows);
  const std::string out = dir + "/estimate.csv";
  const std::string old_contents = "old\n";
  for (const char* mode : {"direct", "online"}) {
    SCOPED_TRACE(mode);
    bool killed_while_writing = false;
    for (int attempt = 0; attempt < 3 && !killed_while_writing; ++attempt) {
      int status = 0;
      if (!SignalWhileWriting(dir, log, mode, old_contents, SIGKILL, &status)) continue;
      killed_while_writing = true;
      const std::string left = testing::ReadText(out);
      EXPECT_TRUE(left == old_contents)
          << "a killed run left a partial output of " << left.size() << " bytes";
      // Whatever it left is hidden beside the output, never at the output.
      for (const std::string& name : Entries(dir)) {
        EXPECT_TRUE(name == "long.csv" || name == "estimate.csv" || name[0] == '.') << name;
      }
    }
    ASSERT_TRUE(killed_while_writing) << "the run was never caught writing its output";
  }
  // Uninterrupted, the same run replaces the file whole.
  std::string output;
  ASSERT_EQ(RunTool("estimate --model " + testing::DataPath("sample.yaml") + " --log " + log +
                        " --out " + out + " --mode direct --quiet",
                    &output),
            0)
      << output;
  StateTrajectory estimate;
  std::string error;
  ASSERT_TRUE(ReadStateFile(out, &estimate, &error)) << error;
  EXPECT_EQ(estimate.rows.size(), rows);
}

// SIGTERM or SIGINT (kill, Ctrl-C) while the output is written: the run
// ends by that signal, the old output stays, and no temporary file is left.
TEST(CradleTool, TerminatedRunRemovesItsTemporaryFiles) {
  const std::string dir = testing::ScratchDir();
  std::size_t rows = 0;
  const std::string log = WriteLongLog(dir, &rows);
  const std::string old_contents = "old\n";
  for (const int signal_number : {SIGTERM, SIGINT}) {
    for (const char* mode : {"direct", "online"}) {
      SCOPED_TRACE(std::string(mode) + ", signal " + std::to_string(signal_number));
      bool caught = false;
      int status = 0;
      for (int attempt = 0; attempt < 3 && !caught; ++attempt) {
        caught = SignalWhileWriting(dir, log, mode, old_contents, signal_number, &status);
      }
      ASSERT_TRUE(caught) << "the run was never caught writing its output";
      EXPECT_EQ(WTERMSIG(status), signal_number);
      EXPECT_EQ(testing::ReadText(dir + "/estimate.csv"), old_contents);
      EXPECT_EQ(Entries(dir), (std::vector<std::string>{"estimate.csv", "long.csv"}));
    }
  }
}

// `cradle estimate --out - | head -1`: when the reader of stdout leaves,
// the run ends as other tools do, killed by SIGPIPE, with no message, and
// removes its other outputs' temporary files.
TEST(CradleTool, AClosedStdoutEndsTheRunQuietly) {
  const std::string dir = testing::ScratchDir();
  Scenario scenario;
  std::string error;
  ASSERT_TRUE(LoadScenario(testing::DataPath("slipping.yaml"), &scenario, &error)) << error;
  SimulationResult sim;
  ASSERT_TRUE(Simulate(scenario, 1, &sim, &error)) << error;
  const std::string log = dir + "/slipping_log.csv";
  const std::string out_dir = dir + "/out";  // --events goes here
  std::filesystem::create_directory(out_dir);
  ASSERT_TRUE(WriteTactileLog(log, sim.log, &error)) << error;
  for (const char* mode : {"direct", "online"}) {
    SCOPED_TRACE(mode);
    int pipe_fds[2];
    ASSERT_EQ(::pipe(pipe_fds), 0);
    const std::string err = dir + "/stderr.txt";
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::close(pipe_fds[0]);
      ::dup2(pipe_fds[1], STDOUT_FILENO);
      const int err_fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(err_fd, STDERR_FILENO);
      ::execl(CRADLE_TOOL_PATH, "cradle", "estimate", "--model",
              testing::DataPath("slipping.yaml").c_str(), "--log", log.c_str(), "--out", "-",
              "--mode", mode,
              "--events", (out_dir + "/events.csv").c_str(), "--quiet", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(pipe_fds[1]);
    // The header line, as `head -1` reads it, then the reader goes.
    char c = 0;
    std::string line;
    while (::read(pipe_fds[0], &c, 1) == 1 && c != '\n') line += c;
    ::close(pipe_fds[0]);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    EXPECT_EQ(line.rfind("t,theta1,theta2,", 0), 0u) << line;
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGPIPE)
        << "exit status " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    EXPECT_EQ(testing::ReadText(err), "");
    EXPECT_EQ(Entries(out_dir), std::vector<std::string>{});
  }
}

// Reads a FIFO until its writer closes it, without blocking forever if no
// writer ever comes (the poll gives up after `seconds`).
std::string ReadFifo(const std::string& path, int seconds) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK);
  std::string data;
  if (fd < 0) return data;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  bool had_data = false;
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd wait{fd, POLLIN, 0};
    if (::poll(&wait, 1, 100) <= 0) continue;
    char buffer[65536];
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n > 0) {
      data.append(buffer, static_cast<std::size_t>(n));
      had_data = true;
    } else if (n == 0 && (had_data || (wait.revents & POLLHUP))) {
      break;  // the writer closed it
    }
  }
  ::close(fd);
  return data;
}

// Outputs that are not regular files are written through, never replaced:
// a symbolic link stays a link (its final target is replaced atomically), a
// FIFO's reader gets the data and it stays a FIFO, "-" and descriptors of
// the process are its streams, a link to a device does not become a file.
TEST(CradleTool, OutputsThatAreNotRegularFilesAreWrittenThrough) {
  const std::string dir = testing::ScratchDir();
  const std::string estimate = "estimate --model " + testing::DataPath("sample.yaml") + " --log " +
                               testing::DataPath("sample_log.csv") + " --mode direct --quiet";
  std::string output, err;
  ASSERT_EQ(RunTool(estimate + " --out " + dir + "/plain.csv", &output), 0) << output;
  const std::string expected = testing::ReadText(dir + "/plain.csv");
  ASSERT_GT(expected.size(), 1000u);

  // A chain of symbolic links with relative targets, each relative to the
  // directory holding the link (the tool runs elsewhere).
  std::filesystem::create_directories(dir + "/real");
  std::filesystem::create_directories(dir + "/links");
  testing::WriteText(dir + "/real/target.csv", "old\n");
  ::chmod((dir + "/real/target.csv").c_str(), 0640);
  std::filesystem::create_symlink("../real/target.csv", dir + "/links/first.csv");
  std::filesystem::create_symlink("first.csv", dir + "/links/second.csv");
  ASSERT_EQ(RunTool(estimate + " --out " + dir + "/links/second.csv", &output), 0) << output;
  EXPECT_TRUE(IsSymlink(dir + "/links/second.csv"));
  EXPECT_TRUE(IsSymlink(dir + "/links/first.csv"));
  EXPECT_EQ(LinkTarget(dir + "/links/second.csv"), "first.csv");
  EXPECT_EQ(LinkTarget(dir + "/links/first.csv"), "../real/target.csv");
  EXPECT_EQ(testing::ReadText(dir + "/real/target.csv"), expected);
  struct stat st {};
  ASSERT_EQ(::stat((dir + "/real/target.csv").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u) << "the replaced file keeps its permissions";
  EXPECT_EQ(Entries(dir + "/links"), (std::vector<std::string>{"first.csv", "second.csv"}));
  EXPECT_EQ(Entries(dir + "/real"), (std::vector<std::string>{"target.csv"}));
  // A link to a file not there yet creates the target.
  std::filesystem::create_symlink("../real/new.csv", dir + "/links/dangling.csv");
  ASSERT_EQ(RunTool(estimate + " --out " + dir + "/links/dangling.csv", &output), 0) << output;
  EXPECT_TRUE(IsSymlink(dir + "/links/dangling.csv"));
  EXPECT_EQ(testing::ReadText(dir + "/real/new.csv"), expected);

  // A FIFO: the reader gets the whole estimate, the FIFO stays a FIFO.
  const std::string fifo = dir + "/estimate.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] { received = ReadFifo(fifo, 30); });
  const int code = RunTool(estimate + " --out " + fifo, &output);
  reader.join();
  EXPECT_EQ(code, 0) << output;
  EXPECT_EQ(received, expected);
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));

  // "-" is stdout; the summary stays on stderr.
  EXPECT_EQ(RunToolSplit(estimate + " --out -", dir + "/stderr.txt", &output, &err), 0) << err;
  EXPECT_EQ(output, expected);
  std::remove((dir + "/stderr.txt").c_str());
  // A link to this process's stdout (what /dev/stdout is) writes to the stream.
  std::filesystem::create_symlink("/proc/self/fd/1", dir + "/to_stdout");
  EXPECT_EQ(RunToolSplit(estimate + " --out " + dir + "/to_stdout", dir + "/stderr.txt", &output,
                         &err),
            0)
      << err;
  EXPECT_EQ(output, expected);
  EXPECT_EQ(LinkTarget(dir + "/to_stdout"), "/proc/self/fd/1");
  std::remove((dir + "/stderr.txt").c_str());
  // A link to a character device (as /dev/stdout is on a terminal).
  std::filesystem::create_symlink("/dev/null", dir + "/to_null");
  ASSERT_EQ(RunTool(estimate + " --out " + dir + "/to_null", &output), 0) << output;
  EXPECT_EQ(LinkTarget(dir + "/to_null"), "/dev/null");
  ASSERT_EQ(::lstat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  EXPECT_EQ(Entries(dir), (std::vector<std::string>{"estimate.fifo", "links", "plain.csv",
                                                    "real", "to_null", "to_stdout"}));

  // simulate writes both of its outputs the same way.
  const std::string truth_fifo = dir + "/truth.fifo";
  ASSERT_EQ(::mkfifo(truth_fifo.c_str(), 0600), 0);
  std::string truth;
  std::thread truth_reader([&] { truth = ReadFifo(truth_fifo, 30); });
  const int simulated = RunTool("simulate --scenario " + testing::DataPath("sample.yaml") +
                                    " --truth " + truth_fifo + " --log " + dir + "/links/log.csv",
                                &output);
  truth_reader.join();
  EXPECT_EQ(simulated, 0) << output;
  // What the same run writes to regular files.
  ASSERT_EQ(RunTool("simulate --scenario " + testing::DataPath("sample.yaml") + " --truth " + dir +
                        "/plain_truth.csv --log " + dir + "/plain_log.csv",
                    &output),
            0)
      << output;
  EXPECT_EQ(truth, testing::ReadText(dir + "/plain_truth.csv"));
  EXPECT_EQ(testing::ReadText(dir + "/links/log.csv"), testing::ReadText(dir + "/plain_log.csv"));
  std::remove((dir + "/plain_truth.csv").c_str());
  std::remove((dir + "/plain_log.csv").c_str());
  // A directory cannot be an output, nor a file in a directory that is not
  // there; nothing is written and nothing runs.
  EXPECT_EQ(RunTool(estimate + " --out " + dir + "/real", &output), 1);
  EXPECT_NE(output.find("is a directory"), std::string::npos) << output;
  EXPECT_EQ(RunTool(estimate + " --out " + dir + "/nowhere/e.csv", &output), 1);
  EXPECT_NE(output.find("the directory " + dir + "/nowhere does not exist"), std::string::npos)
      << output;
}

// An output that is one of the inputs is refused before anything is read or
// written: the same path, a hard link or a symbolic link to it.
TEST(CradleTool, AnOutputThatIsAnInputIsRefused) {
  const std::string dir = testing::ScratchDir();
  const std::string model = dir + "/model.yaml";
  const std::string log = dir + "/log.csv";
  testing::WriteText(model, testing::ReadText(testing::DataPath("sample.yaml")));
  testing::WriteText(log, testing::ReadText(testing::DataPath("sample_log.csv")));
  const std::string model_text = testing::ReadText(model);
  const std::string log_text = testing::ReadText(log);
  ASSERT_EQ(::link(log.c_str(), (dir + "/hard.csv").c_str()), 0);
  std::filesystem::create_symlink("log.csv", dir + "/soft.csv");
  std::filesystem::create_directories(dir + "/sub");
  std::string output;
  struct Case {
    std::string out, named;
  };
  const std::vector<Case> cases = {{log, "--log " + log},
                                   {dir + "/sub/../log.csv", "--log " + log},
                                   {dir + "/hard.csv", "--log " + log},
                                   {dir + "/soft.csv", "--log " + log},
                                   {model, "--model " + model}};
  for (const Case& c : cases) {
    EXPECT_EQ(RunTool("estimate --model " + model + " --log " + log + " --out " + c.out, &output),
              1)
        << c.out;
    EXPECT_EQ(output.rfind("cradle: error: --out " + c.out + " and " + c.named +
                               " are the same file",
                           0),
              0u)
        << output;
    EXPECT_EQ(testing::ReadText(log), log_text);
    EXPECT_EQ(testing::ReadText(model), model_text);
  }
  EXPECT_TRUE(IsSymlink(dir + "/soft.csv"));
  EXPECT_EQ(Entries(dir), (std::vector<std::string>{"hard.csv", "log.csv", "model.yaml",
                                                    "soft.csv", "sub"}));

  // simulate: one path for both outputs fails and writes nothing, new or old.
  const std::string simulate = "simulate --scenario " + testing::DataPath("sample.yaml");
  EXPECT_EQ(RunTool(simulate + " --truth " + dir + "/both.csv --log " + dir + "/both.csv", &output),
            1);
  EXPECT_NE(output.find("--truth " + dir + "/both.csv and --log " + dir +
                        "/both.csv are the same file"),
            std::string::npos)
      << output;
  EXPECT_FALSE(testing::FileExists(dir + "/both.csv"));
  testing::WriteText(dir + "/both.csv", "old\n");
  EXPECT_EQ(RunTool(simulate + " --truth " + dir + "/both.csv --log " + dir + "/./both.csv",
                    &output),
            1);
  EXPECT_EQ(testing::ReadText(dir + "/both.csv"), "old\n");
  EXPECT_EQ(RunTool(simulate + " --truth " + dir + "/both.csv --log " + dir + "/hard.csv",
                    &output),
            0)
      << "different files are fine: " << output;
  std::filesystem::remove(dir + "/hard.csv");
  std::filesystem::remove(dir + "/both.csv");
  // ... nor may an output be the scenario.
  testing::WriteText(dir + "/scenario.yaml", model_text);
  EXPECT_EQ(RunTool("simulate --scenario " + dir + "/scenario.yaml --truth " + dir +
                        "/t.csv --log " + dir + "/scenario.yaml",
                    &output),
            1);
  EXPECT_NE(output.find("--log " + dir + "/scenario.yaml and --scenario"), std::string::npos)
      << output;
  EXPECT_EQ(testing::ReadText(dir + "/scenario.yaml"), model_text);
  EXPECT_FALSE(testing::FileExists(dir + "/t.csv"));

  // plot: no figure (or, with --script-dir, data file) may be an input.
  ASSERT_EQ(RunTool("estimate --model " + model + " --log " + log + " --out " + dir +
                        "/e.csv --mode direct",
                    &output),
            0)
      << output;
  std::filesystem::create_directories(dir + "/figures");
  std::filesystem::copy_file(dir + "/e.csv", dir + "/figures/links.png");
  const std::string estimate_text = testing::ReadText(dir + "/e.csv");
  EXPECT_EQ(RunTool("plot --model " + model + " --estimate " + dir + "/figures/links.png --out " +
                        dir + "/figures",
                    &output),
            1);
  EXPECT_NE(output.find("--out " + dir + "/figures/links.png and --estimate"), std::string::npos)
      << output;
  EXPECT_EQ(testing::ReadText(dir + "/figures/links.png"), estimate_text);
  EXPECT_EQ(Entries(dir + "/figures"), std::vector<std::string>{"links.png"});
  EXPECT_EQ(RunTool("plot --model " + model + " --truth " + dir + "/e.csv --out " + dir +
                        "/figures2 --script-dir " + dir + " --estimate " + dir + "/e.csv",
                    &output),
            0)
      << "no script file is named e.csv: " << output;
  std::filesystem::copy_file(dir + "/e.csv", dir + "/truth.dat",
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_EQ(RunTool("plot --model " + model + " --truth " + dir + "/truth.dat --out " + dir +
                        "/figures3 --script-dir " + dir,
                    &output),
            1);
  EXPECT_NE(output.find("--script-dir " + dir + "/truth.dat and --truth"), std::string::npos)
      << output;
  EXPECT_EQ(testing::ReadText(dir + "/truth.dat"), estimate_text);
  EXPECT_FALSE(testing::FileExists(dir + "/figures3"));
}

// Usage errors: one line "cradle: error: ...", exit 2, nothing written.
TEST(CradleTool, UsageErrorsFollowTheDocumentedFormat) {
  const std::string dir = testing::ScratchDir();
  const std::string model = testing::DataPath("sample.yaml");
  const std::string log = testing::DataPath("sample_log.csv");
  const std::string out = dir + "/e.csv";
  const std::string base = "estimate --model " + model + " --log " + log + " --out " + out;
  struct Case {
    std::string args, expected;
  };
  const std::vector<Case> cases = {
      {base + " --mode magic", "--mode: magic not in {online,fixed-lag,batch,direct}"},
      {"estimate --model " + model + " --log " + dir + "/missing.csv --out " + out,
       "--log: " + dir + "/missing.csv: no such file"},
      {"estimate --model " + model + " --log " + dir + " --out " + out, "is a directory"},
      {"estimate --model " + model + " --log " + log, "--out is required"},
      {base + " --frobnicate", "--frobnicate"},
      {base + " --window ten", "--window"},
      {base + " --window 1", "--window"},
      {base + " --window 20", "--window applies to --mode online and fixed-lag"},
      {base + " --window 20 --mode direct", "--window applies to --mode online and fixed-lag"},
      {base + " --threads -1", "--threads"},
      {base + " --threads many", "--threads"},
      {"simulate --scenario " + model + " --truth " + out, "--log is required"},
      {"plot --model " + model + " --out " + dir + "/figures", "nothing to plot"},
      {"plot --model " + model + " --estimate " + log + " --label a --label b --out " + dir,
       "one --label per --estimate"},
      {"teleport", "teleport"},
  };
  std::string output;
  for (const Case& c : cases) {
    EXPECT_EQ(RunTool(c.args, &output), 2) << c.args << ": " << output;
    EXPECT_EQ(output.rfind("cradle: error: ", 0), 0u) << c.args << ": " << output;
    EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << c.args << ": " << output;
    EXPECT_NE(output.find(c.expected), std::string::npos) << c.args << ": " << output;
    EXPECT_NE(output.find("--help"), std::string::npos) << "where to look: " << output;
    EXPECT_FALSE(testing::FileExists(out)) << c.args;
  }
  EXPECT_FALSE(testing::FileExists(dir + "/figures"));
  // A window longer than the log: every sample stays in it, and a warning
  // says so (online, fixed-lag).
  testing::WriteText(dir + "/short.csv", "t,theta1,theta2\n0,2.3,0.8\n0.01,2.3,0.8\n0.02,2.3,0.8\n");
  for (const char* mode : {"online", "fixed-lag"}) {
    std::string err;
    EXPECT_EQ(RunToolSplit("estimate --model " + model + " --log " + dir + "/short.csv --out " +
                               out + " --quiet --window 10 --mode " + mode,
                           dir + "/stderr.txt", &output, &err),
              0)
        << err;
    EXPECT_EQ(err,
              "cradle: warning: the window (10 samples, from --window) is longer than the log "
              "(3 rows): every sample stays in the window\n")
        << mode;
    StateTrajectory estimate;
    std::string error;
    ASSERT_TRUE(ReadStateFile(out, &estimate, &error)) << error;
    EXPECT_EQ(estimate.rows.size(), 3u);
  }
  // Without --window: online's default, fixed-lag's derived window.
  for (const auto& [mode, from] : {std::make_pair("online", "50 samples, the online default"),
                                   std::make_pair("fixed-lag", "50 samples, derived from the prior")}) {
    std::string err;
    EXPECT_EQ(RunToolSplit("estimate --model " + model + " --log " + dir + "/short.csv --out " +
                               out + " --quiet --mode " + mode,
                           dir + "/stderr.txt", &output, &err),
              0)
        << err;
    EXPECT_EQ(err, "cradle: warning: the window (" + std::string(from) +
                       ") is longer than the log (3 rows): every sample stays in the window\n")
        << mode;
  }
}

// The example commands of `help` (the lines of its "Examples:" section
// that start with "cradle", continuation lines joined, comments dropped),
// without the leading "cradle ". Examples fed by a pipe need a sensor and
// are left out.
std::vector<std::string> HelpExamples(const std::string& help) {
  std::vector<std::string> examples;
  const std::size_t section = help.find("\nExamples:\n");
  if (section == std::string::npos) return examples;
  std::istringstream lines(help.substr(section + 11));
  std::string line, command;
  while (std::getline(lines, line) && line.rfind("  ", 0) == 0) {
    const std::size_t comment = line.find('#');
    if (comment != std::string::npos) line.erase(comment);
    while (!line.empty() && line.back() == ' ') line.pop_back();
    const bool continued = !line.empty() && line.back() == '\\';
    if (continued) line.pop_back();
    command += line;
    if (continued) continue;
    const std::size_t begin = command.find_first_not_of(' ');
    if (begin != std::string::npos && command.compare(begin, 7, "cradle ") == 0 &&
        command.find('|') == std::string::npos) {
      examples.push_back(command.substr(begin + 7));
    }
    command.clear();
  }
  return examples;
}

// The words of `text`, split at anything but letters, digits, '/' and '_'
// ("(m/s)," gives "m/s").
std::set<std::string> Words(const std::string& text) {
  std::set<std::string> words;
  std::string word;
  for (const char c : text + " ") {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '/' || c == '_') {
      word += c;
    } else if (!word.empty()) {
      words.insert(word);
      word.clear();
    }
  }
  return words;
}

// Each subcommand's help exits 0 and has examples that run as written
// (from a directory whose data/ is the bundled data, in the order simulate,
// estimate, evaluate, plot: the later ones read what the earlier ones
// wrote), and names the unit of every quantity its files hold (angles,
// lengths, times and their rates; the scenario's sensor rates).
TEST(CradleTool, HelpExamplesRunAndNameTheUnits) {
  const std::string dir = testing::ScratchDir();
  std::filesystem::create_directory_symlink(CRADLE_DATA_DIR, dir + "/data");
  struct Case {
    std::string sub;
    std::vector<std::string> units;
  };
  const std::vector<Case> cases = {
      {"simulate", {"m", "rad", "rad/s", "s", "Hz"}},
      {"estimate", {"s", "rad", "m", "rad/s", "m/s"}},
      {"evaluate", {"rad/s", "m", "m/s"}},
      {"plot", {"s", "m", "m/s"}},
  };
  std::string output;
  for (const Case& c : cases) {
    ASSERT_EQ(RunTool(c.sub + " --help", &output), 0) << output;
    const std::string help = output;
    const std::vector<std::string> examples = HelpExamples(help);
    EXPECT_FALSE(examples.empty()) << c.sub << " --help has no runnable example:\n" << help;
    for (const std::string& example : examples) {
      EXPECT_EQ(example.rfind(c.sub + " ", 0), 0u) << c.sub << " --help shows: " << example;
      EXPECT_EQ(RunCommand("cd " + dir + " && " + CRADLE_TOOL_PATH + " " + example + " 2>&1",
                           &output),
                0)
          << "cradle " << example << ":\n" << output;
    }
    const std::set<std::string> words = Words(help);
    for (const std::string& unit : c.units) {
      EXPECT_EQ(words.count(unit), 1u) << c.sub << " --help names no quantity in " << unit;
    }
  }
  // A window is counted in log rows, not seconds: its option's entry (its
  // line and the description under it) says so.
  ASSERT_EQ(RunTool("estimate --help", &output), 0);
  std::istringstream lines(output);
  std::string entry;
  bool in_entry = false;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("  -", 0) == 0 || line.find_first_not_of(' ') < 4) {
      in_entry = line.rfind("  --window ", 0) == 0;
    }
    if (in_entry) entry += line + "\n";
  }
  EXPECT_NE(entry.find("rows"), std::string::npos) << "--window's entry:\n" << entry;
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
