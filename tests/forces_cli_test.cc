// `cradle estimate --forces` and `--events`, run as a user would run them.
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "cradle/contact_forces.h"
#include "cradle/force_file.h"
#include "cradle/model.h"
#include "cradle/state_file.h"
#include "gtest/gtest.h"
#include "test_util.h"
#include "util/csv.h"

namespace cradle {
namespace {

// Runs the tool with `args`; returns its exit code, *output has stdout and
// stderr together.
int Tool(const std::string& args, std::string* output) {
  return testing::RunCommand(std::string(CRADLE_TOOL_PATH) + " " + args + " 2>&1", output);
}

// data/slipping.yaml simulated into `dir` (truth.csv, log.csv).
void SimulateSlipping(const std::string& dir) {
  std::string output;
  ASSERT_EQ(Tool("simulate --scenario " + testing::DataPath("slipping.yaml") + " --truth " + dir +
                     "/truth.csv --log " + dir + "/log.csv",
                 &output),
            0)
      << output;
}

std::string Estimate(const std::string& dir, const std::string& mode, const std::string& extra) {
  return "estimate --quiet --model " + testing::DataPath("slipping.yaml") + " --log " + dir +
         "/log.csv --out " + dir + "/e.csv --mode " + mode + " " + extra;
}

internal::CsvTable ReadTable(const std::string& path) {
  internal::CsvTable table;
  std::string error;
  EXPECT_TRUE(internal::ReadCsv(path, &table, &error)) << error;
  return table;
}

double Cell(const internal::CsvTable& table, std::size_t row, const std::string& column) {
  const int c = table.ColumnIndex(column);
  EXPECT_GE(c, 0) << column;
  if (c < 0) return std::nan("");
  return std::stod(table.rows[row].cells[static_cast<std::size_t>(c)]);
}

TEST(ForcesCli, OneRowPerLogRowEqualToARecomputationFromTheStateFile) {
  const std::string dir = testing::ScratchDir();
  SimulateSlipping(dir);
  Model model;
  std::string error;
  ASSERT_TRUE(LoadModel(testing::DataPath("slipping.yaml"), &model, &error)) << error;
  const std::vector<std::string> columns = ForceColumnNames(true);
  for (const std::string mode : {"batch", "online", "fixed-lag", "direct"}) {
    std::string output;
    ASSERT_EQ(Tool(Estimate(dir, mode, "--forces " + dir + "/f.csv"), &output), 0) << output;
    StateTrajectory estimate;
    ASSERT_TRUE(ReadStateFile(dir + "/e.csv", &estimate, &error)) << error;
    const internal::CsvTable forces = ReadTable(dir + "/f.csv");
    std::vector<std::string> header = columns;
    header.push_back("flags");
    EXPECT_EQ(forces.header, header) << mode;
    EXPECT_EQ(testing::ReadText(dir + "/f.csv").rfind(FormatForceHeader(true), 0), 0u);
    ASSERT_EQ(forces.rows.size(), 501u) << mode;
    ASSERT_EQ(estimate.rows.size(), 501u) << mode;
    for (std::size_t k = 0; k < forces.rows.size(); ++k) {
      // Well clear of the singularity, both contacts holding: every number
      // finite, the std positive.
      for (const std::string& c : columns) {
        ASSERT_TRUE(std::isfinite(Cell(forces, k, c))) << mode << " row " << k << " " << c;
      }
      EXPECT_GT(Cell(forces, k, "N1_std"), 0.0);
      EXPECT_EQ(Cell(forces, k, "t"), estimate.rows[k].t);
      // N_i from the state file's theta and l, independently.
      const StateRow& row = estimate.rows[k];
      ContactForces expected;
      ContactForceOptions options;
      options.min_abs_sin = model.min_abs_sin;
      ASSERT_TRUE(SolveContactForces(
          row.value[StateColumn::kTheta1], row.value[StateColumn::kTheta2],
          Eigen::Vector2d(row.value[StateColumn::kL1], row.value[StateColumn::kL2]),
          model.contact_geometry(), model.object, options, &expected, &error))
          << error;
      EXPECT_EQ(Cell(forces, k, "N1"), expected.normal_force_n(0)) << mode << " row " << k;
      EXPECT_EQ(Cell(forces, k, "N2"), expected.normal_force_n(1)) << mode << " row " << k;
      EXPECT_EQ(Cell(forces, k, "F1"), expected.friction_force_n(0)) << mode << " row " << k;
      EXPECT_EQ(Cell(forces, k, "mu2_required"), expected.required_friction(1));
    }
  }
}

TEST(ForcesCli, TheForcesDoNotDependOnTheThreads) {
  // Batch in three segments, and direct in pieces, on one and two threads.
  const std::string dir = testing::ScratchDir();
  std::string text = testing::ReadText(testing::DataPath("slipping.yaml"));
  text.replace(text.find("duration: 5.0"), 13, "duration: 25.0");
  testing::WriteText(dir + "/long.yaml", text + "estimator:\n  batch_segment_samples: 1000\n");
  std::string output;
  ASSERT_EQ(Tool("simulate --scenario " + dir + "/long.yaml --truth " + dir + "/truth.csv --log " +
                     dir + "/log.csv",
                 &output),
            0)
      << output;
  for (const std::string mode : {"batch", "direct"}) {
    for (const char* threads : {"1", "2"}) {
      ASSERT_EQ(Tool("estimate --quiet --model " + dir + "/long.yaml --log " + dir + "/log.csv --out " +
                         dir + "/e.csv --mode " + mode + " --threads " + threads + " --forces " +
                         dir + "/f" + threads + ".csv",
                     &output),
                0)
          << output;
    }
    EXPECT_EQ(testing::ReadText(dir + "/f1.csv"), testing::ReadText(dir + "/f2.csv")) << mode;
    EXPECT_EQ(ReadTable(dir + "/f1.csv").rows.size(), 2501u);
  }
}

TEST(ForcesCli, ForcesWithoutAnObjectSectionFailAndWriteNothing) {
  const std::string dir = testing::ScratchDir();
  std::string output;
  for (const std::string mode : {"batch", "online"}) {
    const int code = Tool("estimate --model " + testing::DataPath("sample.yaml") + " --log " +
                              testing::DataPath("sample_log.csv") + " --out " + dir +
                              "/e.csv --forces " + dir + "/f.csv --mode " + mode,
                          &output);
    EXPECT_EQ(code, 2) << output;
    EXPECT_NE(output.find("cradle: error: --forces needs the model's 'object:' section"),
              std::string::npos)
        << output;
    EXPECT_NE(output.find("sample.yaml does not have"), std::string::npos) << output;
    EXPECT_FALSE(testing::FileExists(dir + "/e.csv"));
    EXPECT_FALSE(testing::FileExists(dir + "/f.csv"));
  }
  // --events needs only the slip rates: no object section is fine.
  EXPECT_EQ(Tool("estimate --quiet --model " + testing::DataPath("sample.yaml") + " --log " +
                     testing::DataPath("sample_log.csv") + " --out " + dir + "/e.csv --events " +
                     dir + "/v.csv",
                 &output),
            0)
      << output;
  EXPECT_EQ(testing::ReadText(dir + "/v.csv").rfind(FormatSlipEpisodeHeader(), 0), 0u);
}

TEST(ForcesCli, AForceOrEventFileThatIsAnotherFileIsRefused) {
  const std::string dir = testing::ScratchDir();
  SimulateSlipping(dir);
  const std::string log_before = testing::ReadText(dir + "/log.csv");
  std::string output;
  const struct {
    std::string extra, message;
  } cases[] = {
      {"--forces " + dir + "/log.csv", "--forces " + dir + "/log.csv and --log"},
      {"--events " + dir + "/log.csv", "--events " + dir + "/log.csv and --log"},
      {"--forces " + dir + "/e.csv", "--out " + dir + "/e.csv and --forces"},
      {"--forces " + dir + "/x.csv --events " + dir + "/x.csv", "and --events"},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(Tool(Estimate(dir, "batch", c.extra), &output), 1) << c.extra << "\n" << output;
    EXPECT_NE(output.find(c.message), std::string::npos) << output;
    EXPECT_NE(output.find("nothing was written"), std::string::npos) << output;
    EXPECT_FALSE(testing::FileExists(dir + "/e.csv"));
    EXPECT_FALSE(testing::FileExists(dir + "/x.csv"));
  }
  EXPECT_EQ(testing::ReadText(dir + "/log.csv"), log_before);
  // A forces file in a directory that does not exist: nothing written.
  EXPECT_EQ(Tool(Estimate(dir, "online", "--forces " + dir + "/none/f.csv"), &output), 1);
  EXPECT_FALSE(testing::FileExists(dir + "/e.csv"));
}

// Intervals of the truth where |d_i'| exceeds v, longer than 0.05 s.
std::vector<std::array<double, 2>> TruthEpisodes(const StateTrajectory& truth, int contact,
                                                  double v) {
  std::vector<std::array<double, 2>> episodes;
  bool in = false;
  double start = 0.0;
  for (const StateRow& row : truth.rows) {
    const bool fast = std::abs(row.value[StateColumn::kD1Dot + contact]) > v;
    if (fast && !in) start = row.t;
    if (!fast && in && row.t - start > 0.05) episodes.push_back({start, row.t});
    in = fast;
  }
  if (in) episodes.push_back({start, truth.rows.back().t});
  return episodes;
}

// The intervals with those less than `gap` apart joined: a slide paused
// for a row where the rates reverse is one slide.
std::vector<std::array<double, 2>> Joined(const std::vector<std::array<double, 2>>& intervals,
                                          double gap) {
  std::vector<std::array<double, 2>> joined;
  for (const std::array<double, 2>& interval : intervals) {
    if (!joined.empty() && interval[0] - joined.back()[1] < gap) {
      joined.back()[1] = interval[1];
    } else {
      joined.push_back(interval);
    }
  }
  return joined;
}

TEST(ForcesCli, EventsFindTheEpisodesOfASlippingObject) {
  const std::string dir = testing::ScratchDir();
  SimulateSlipping(dir);
  StateTrajectory truth;
  std::string error;
  ASSERT_TRUE(ReadStateFile(dir + "/truth.csv", &truth, &error)) << error;
  for (const std::string mode : {"batch", "online", "fixed-lag"}) {
    std::string output;
    ASSERT_EQ(Tool(Estimate(dir, mode, "--events " + dir + "/v.csv"), &output), 0) << output;
    const internal::CsvTable events = ReadTable(dir + "/v.csv");
    std::string header = FormatSlipEpisodeHeader();
    header.pop_back();
    std::string joined;
    for (const std::string& h : events.header) joined += (joined.empty() ? "" : ",") + h;
    EXPECT_EQ(joined, header);
    for (int contact = 0; contact < 2; ++contact) {
      const std::vector<std::array<double, 2>> expected =
          Joined(TruthEpisodes(truth, contact, 0.01), 0.05);
      ASSERT_EQ(expected.size(), 2u);  // (0.2, 2.3), (2.7, 4.8) s roughly
      std::vector<std::array<double, 2>> found;
      for (std::size_t r = 0; r < events.rows.size(); ++r) {
        if (Cell(events, r, "contact") != contact + 1) continue;
        found.push_back({Cell(events, r, "start"), Cell(events, r, "end")});
        EXPECT_GT(Cell(events, r, "peak_probability"), 0.9);
        // One way it slides some 0.13 m; an episode held on through the
        // reversal (online) slides out and back.
        const double distance = std::abs(Cell(events, r, "distance"));
        if (found.back()[1] - found.back()[0] < 1.5) {
          EXPECT_GT(distance, 0.04) << mode;
        } else {
          EXPECT_LT(distance, 0.04) << mode;
        }
        EXPECT_EQ(Cell(events, r, "open_at_end"), 0.0);  // the object rests at the end
      }
      found = Joined(found, 0.05);
      ASSERT_EQ(found.size(), expected.size()) << mode << " contact " << contact + 1;
      for (std::size_t e = 0; e < found.size(); ++e) {
        // The estimate needs a few rows of evidence, and online starts
        // uncertain (so at once): within 0.25 s of the truth.
        EXPECT_NEAR(found[e][0], expected[e][0], 0.25) << mode;
        EXPECT_NEAR(found[e][1], expected[e][1], 0.15) << mode;
      }
    }
  }
}

// data/slipping.yaml simulated with its true forces and episodes.
void SimulateSlippingWithTruth(const std::string& dir) {
  std::string output;
  ASSERT_EQ(Tool("simulate --scenario " + testing::DataPath("slipping.yaml") + " --truth " + dir +
                     "/truth.csv --log " + dir + "/log.csv --forces-truth " + dir +
                     "/forces_truth.csv --events-truth " + dir + "/events_truth.csv",
                 &output),
            0)
      << output;
}

TEST(ForcesCli, SimulateWritesTheTrueForcesAndEpisodes) {
  const std::string dir = testing::ScratchDir();
  SimulateSlippingWithTruth(dir);
  std::string output;
  const internal::CsvTable truth = ReadTable(dir + "/truth.csv");
  const internal::CsvTable forces = ReadTable(dir + "/forces_truth.csv");
  EXPECT_EQ(forces.header.size(), ForceColumnNames(true).size() + 1);
  ASSERT_EQ(forces.rows.size(), truth.rows.size());
  for (std::size_t k = 0; k < forces.rows.size(); ++k) {
    EXPECT_EQ(Cell(forces, k, "t"), Cell(truth, k, "t"));
    EXPECT_EQ(Cell(forces, k, "N1_std"), 0.0);
    EXPECT_GT(Cell(forces, k, "N1"), 0.0);
  }
  // The scenario slides at both contacts out and back twice, each slide
  // paused for a row where the rates reverse.
  const internal::CsvTable events = ReadTable(dir + "/events_truth.csv");
  EXPECT_EQ(events.rows.size(), 8u);
  // `plot --forces` alone draws the contacts figure.
  ASSERT_EQ(Tool("plot --model " + testing::DataPath("slipping.yaml") + " --forces " + dir +
                     "/forces_truth.csv --out " + dir + "/figures",
                 &output),
            0)
      << output;
  EXPECT_TRUE(testing::FileExists(dir + "/figures/contacts.png"));
  EXPECT_FALSE(testing::FileExists(dir + "/figures/links.png"));
}

// The person with its available friction per contact (object.friction):
// the true forces' p_slip is 1 exactly where a contact's required friction
// exceeds its own coefficient, and the estimate's force file carries
// p_slip in every window mode, near the truth's share of slipping rows.
TEST(ForcesCli, APersonWithFrictionHasTheSlipProbability) {
  const std::string dir = testing::ScratchDir();
  std::string text = testing::ReadText(testing::DataPath("person.yaml"));
  const std::string rest = "  joint_rest_angle: [0.0, 0.0, 0.0]";
  const std::size_t at = text.find(rest);
  ASSERT_NE(at, std::string::npos);
  text.insert(text.find('\n', at) + 1, "  friction: [0.985, 0.975]\n");
  testing::WriteText(dir + "/person.yaml", text);
  std::string output;
  ASSERT_EQ(Tool("simulate --scenario " + dir + "/person.yaml --truth " + dir + "/truth.csv --log " +
                     dir + "/log.csv --forces-truth " + dir + "/forces_truth.csv",
                 &output),
            0)
      << output;
  const internal::CsvTable truth = ReadTable(dir + "/forces_truth.csv");
  EXPECT_EQ(truth.header.size(), ForceColumnNames(true).size() + 1);
  const double mu[] = {0.985, 0.975};
  std::array<double, 2> slipping{};
  std::array<bool, 2> both{};
  for (std::size_t k = 0; k < truth.rows.size(); ++k) {
    for (int i = 0; i < 2; ++i) {
      const std::string c = std::to_string(i + 1);
      const bool exceeded = Cell(truth, k, "mu" + c + "_required") > mu[i];
      EXPECT_EQ(Cell(truth, k, "p_slip" + c), exceeded ? 1.0 : 0.0) << "row " << k;
      const auto flags = static_cast<std::uint32_t>(Cell(truth, k, "flags"));
      const std::uint32_t bit = i == 0 ? ContactForceFlag::kFriction1Exceeded
                                       : ContactForceFlag::kFriction2Exceeded;
      EXPECT_EQ((flags & bit) != 0, exceeded) << "row " << k << ": the friction flag";
      slipping[i] += exceeded;
      both[i] = both[i] || exceeded != (Cell(truth, 0, "mu" + c + "_required") > mu[i]);
    }
  }
  EXPECT_TRUE(both[0] && both[1]) << "the case under test: each contact holds and slips";
  for (const std::string mode : {"batch", "online", "fixed-lag"}) {
    ASSERT_EQ(Tool("estimate --quiet --model " + dir + "/person.yaml --log " + dir +
                       "/log.csv --out " + dir + "/e.csv --mode " + mode + " --forces " + dir +
                       "/f.csv",
                   &output),
              0)
        << output;
    const internal::CsvTable forces = ReadTable(dir + "/f.csv");
    ASSERT_EQ(forces.header.size(), ForceColumnNames(true).size() + 1) << mode;
    ASSERT_EQ(forces.rows.size(), truth.rows.size()) << mode;
    for (int i = 0; i < 2; ++i) {
      double expected_slipping = 0.0;
      for (std::size_t k = 0; k < forces.rows.size(); ++k) {
        expected_slipping += Cell(forces, k, "p_slip" + std::to_string(i + 1));
      }
      // The expected number of slipping rows against the true count.
      EXPECT_NEAR(expected_slipping, slipping[i], 0.1 * forces.rows.size())
          << mode << ", contact " << i + 1;
    }
  }
}

TEST(ForcesCli, SimulateTrueForcesWithoutAnObjectFailAndWriteNothing) {
  const std::string dir = testing::ScratchDir();
  std::string output;
  EXPECT_EQ(Tool("simulate --scenario " + testing::DataPath("sample.yaml") + " --truth " + dir +
                     "/truth.csv --log " + dir + "/log.csv --forces-truth " + dir + "/f.csv",
                 &output),
            2);
  EXPECT_NE(output.find("'object:' section"), std::string::npos) << output;
  for (const char* name : {"/truth.csv", "/log.csv", "/f.csv"}) {
    EXPECT_FALSE(testing::FileExists(dir + name)) << name;
  }
  // An events file in a directory that is not there: no file at all.
  EXPECT_EQ(Tool("simulate --scenario " + testing::DataPath("slipping.yaml") + " --truth " + dir +
                     "/truth.csv --log " + dir + "/log.csv --events-truth " + dir +
                     "/missing/e.csv",
                 &output),
            1);
  EXPECT_FALSE(testing::FileExists(dir + "/truth.csv"));
  EXPECT_FALSE(testing::FileExists(dir + "/log.csv"));
}

TEST(ForcesCli, EvaluateScoresForcesAndEpisodes) {
  const std::string dir = testing::ScratchDir();
  SimulateSlippingWithTruth(dir);
  std::string output;
  ASSERT_EQ(Tool(Estimate(dir, "batch", "--forces " + dir + "/f.csv --events " + dir + "/v.csv"),
                 &output),
            0)
      << output;
  const std::string scored = "evaluate --truth " + dir + "/truth.csv --estimate " + dir +
                             "/e.csv --forces-truth " + dir + "/forces_truth.csv --forces " + dir +
                             "/f.csv --events-truth " + dir + "/events_truth.csv --events " + dir +
                             "/v.csv";
  ASSERT_EQ(Tool(scored, &output), 0) << output;
  EXPECT_NE(output.find("Contact forces"), std::string::npos) << output;
  EXPECT_NE(output.find("mu2_required"), std::string::npos) << output;
  EXPECT_NE(output.find("rows compared: 501"), std::string::npos) << output;
  EXPECT_NE(output.find("Slip episodes"), std::string::npos) << output;
  ASSERT_EQ(Tool(scored + " --json", &output), 0) << output;
  EXPECT_NE(output.find("\"forces\": {"), std::string::npos) << output;
  EXPECT_NE(output.find("\"scored_episodes\": 8"), std::string::npos) << output;
  // The estimate against itself as the truth: no error at all.
  ASSERT_EQ(Tool("evaluate --truth " + dir + "/truth.csv --estimate " + dir +
                     "/e.csv --forces-truth " + dir + "/f.csv --forces " + dir +
                     "/f.csv --events-truth " + dir + "/v.csv --events " + dir + "/v.csv --json",
                 &output),
            0)
      << output;
  EXPECT_NE(output.find("\"hit_rate\": 1,"), std::string::npos) << output;
  EXPECT_NE(output.find("\"false_episodes\": 0,"), std::string::npos) << output;
  EXPECT_NE(output.find("\"N\": {\"count\": 1002, \"non_finite\": 0, \"rmse\": 0,"),
            std::string::npos)
      << output;
}

TEST(ForcesCli, EvaluateRefusesHalfAPairAndBadFiles) {
  const std::string dir = testing::ScratchDir();
  SimulateSlippingWithTruth(dir);
  std::string output;
  const std::string base =
      "evaluate --truth " + dir + "/truth.csv --estimate " + dir + "/truth.csv";
  EXPECT_EQ(Tool(base + " --forces " + dir + "/forces_truth.csv", &output), 2);
  EXPECT_NE(output.find("--forces-truth and --forces together"), std::string::npos) << output;
  EXPECT_EQ(Tool(base + " --events " + dir + "/events_truth.csv", &output), 2);
  EXPECT_EQ(Tool(base + " --events-truth " + dir + "/events_truth.csv --events " + dir +
                     "/events_truth.csv --min-episode-duration -1",
                 &output),
            2);
  std::string text = testing::ReadText(dir + "/forces_truth.csv");
  text.replace(text.find("\n0.01,"), 6, "\n0.01,x");
  testing::WriteText(dir + "/bad.csv", text);
  EXPECT_EQ(Tool(base + " --forces-truth " + dir + "/forces_truth.csv --forces " + dir + "/bad.csv",
                 &output),
            1);
  EXPECT_NE(output.find(dir + "/bad.csv:3: column 'N1'"), std::string::npos) << output;
}

}  // namespace
}  // namespace cradle
