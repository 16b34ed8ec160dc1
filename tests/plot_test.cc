#include "cradle/plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "chain_scenario_util.h"
#include "cradle/direct_estimator.h"
#include "cradle/log_estimator.h"
#include "gtest/gtest.h"
#include "plot_test_util.h"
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
  EstimatorOptions estimator;
  StateTrajectory truth, batch, online;
};

Sample EstimatedSample() {
  Sample s;
  std::string error;
  EXPECT_TRUE(LoadModel(testing::DataPath("sample.yaml"), &s.model, &s.estimator, &error))
      << error;
  EXPECT_TRUE(ReadStateFile(testing::DataPath("sample_truth.csv"), &s.truth, &error)) << error;
  TactileLog log;
  EXPECT_TRUE(ReadTactileLog(testing::DataPath("sample_log.csv"), &log, &error)) << error;
  LogEstimationReport report;
  EXPECT_TRUE(EstimateLog(s.model, log, EstimationMode::kBatch, s.estimator, &s.batch,
                          &report, &error))
      << error;
  EXPECT_TRUE(EstimateLog(s.model, log, EstimationMode::kOnline, s.estimator, &s.online,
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

// SHA-256 (FIPS 180-4), for the hashes of the README figures' data.
std::string Sha256(const std::string& message) {
  static const std::uint32_t k[64] = {
      0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
      0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
      0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
      0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
      0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
      0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
      0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
      0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
      0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
      0xc67178f2};
  std::uint32_t h[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                        0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  std::string data = message;
  const std::uint64_t bits = static_cast<std::uint64_t>(message.size()) * 8;
  data += '\x80';
  while (data.size() % 64 != 56) data += '\0';
  for (int i = 7; i >= 0; --i) data += static_cast<char>((bits >> (8 * i)) & 0xff);
  auto rotr = [](std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); };
  for (std::size_t block = 0; block < data.size(); block += 64) {
    std::uint32_t w[64];
    for (int i = 0; i < 16; ++i) {
      w[i] = 0;
      for (int b = 0; b < 4; ++b) {
        w[i] = (w[i] << 8) | static_cast<unsigned char>(data[block + 4 * i + b]);
      }
    }
    for (int i = 16; i < 64; ++i) {
      const std::uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
      const std::uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
      w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    std::uint32_t v[8];
    std::copy(h, h + 8, v);
    for (int i = 0; i < 64; ++i) {
      const std::uint32_t s1 = rotr(v[4], 6) ^ rotr(v[4], 11) ^ rotr(v[4], 25);
      const std::uint32_t ch = (v[4] & v[5]) ^ (~v[4] & v[6]);
      const std::uint32_t t1 = v[7] + s1 + ch + k[i] + w[i];
      const std::uint32_t s0 = rotr(v[0], 2) ^ rotr(v[0], 13) ^ rotr(v[0], 22);
      const std::uint32_t maj = (v[0] & v[1]) ^ (v[0] & v[2]) ^ (v[1] & v[2]);
      const std::uint32_t t2 = s0 + maj;
      std::copy_backward(v, v + 7, v + 8);
      v[4] += t1;
      v[0] = t1 + t2;
    }
    for (int i = 0; i < 8; ++i) h[i] += v[i];
  }
  std::string hex;
  char digits[9];
  for (std::uint32_t word : h) {
    std::snprintf(digits, sizeof(digits), "%08x", word);
    hex += digits;
  }
  return hex;
}

TEST(Plot, Sha256MatchesTheStandard) {
  EXPECT_EQ(Sha256(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256(std::string(1000, 'a')),
            "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
}

// Every roll curve is r_a (theta - theta_origin) with one origin, the
// truth's first row (else the first estimate's), so a curve starts where
// its first error puts it, and its band, r_a sigma_theta, is that of the
// quantity drawn.
TEST(Plot, EveryRollIsDrawnFromOneOrigin) {
  const Sample s = EstimatedSample();
  const double r_a = s.model.arm_radius;
  const auto expect_rolls = [&](const std::string& file, const StateTrajectory& trajectory,
                                const StateRow& origin) {
    const std::vector<std::vector<double>> data = testing::DataRows(file);
    ASSERT_EQ(data.size(), trajectory.rows.size()) << file;
    for (std::size_t k = 0; k < data.size(); ++k) {
      for (int i = 0; i < 2; ++i) {
        const int column = i == 0 ? StateColumn::kTheta1 : StateColumn::kTheta2;
        const double roll = r_a * (trajectory.rows[k].value[column] - origin.value[column]);
        ASSERT_NEAR(data[k][1 + i], roll, 1e-5 * std::abs(roll) + 1e-12) << file << " row " << k;
      }
    }
  };
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/with_truth";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteFigures(s.model, &s.truth, {{"batch", s.batch}, {"online", s.online}},
                           dir + "/figures", options, &written, &error))
      << error;
  const StateRow& truth_origin = s.truth.rows.front();
  expect_rolls(options.script_dir + "/truth.dat", s.truth, truth_origin);
  expect_rolls(options.script_dir + "/estimate0.dat", s.batch, truth_origin);
  expect_rolls(options.script_dir + "/estimate1.dat", s.online, truth_origin);
  // Online's first row is its first reading: it starts off the truth by
  // the reading's error, not on it.
  EXPECT_GT(std::abs(testing::DataRows(options.script_dir + "/estimate1.dat")[0][1]), 1e-5);
  options.script_dir = dir + "/without_truth";
  ASSERT_TRUE(WriteFigures(s.model, nullptr, {{"batch", s.batch}, {"online", s.online}},
                           dir + "/figures", options, &written, &error))
      << error;
  expect_rolls(options.script_dir + "/estimate0.dat", s.batch, s.batch.rows.front());
  expect_rolls(options.script_dir + "/estimate1.dat", s.online, s.batch.rows.front());
}

// The README shows data/figures/*.png. What cradle controls, the gnuplot
// script and the data it hands gnuplot, must be what the current code
// writes (`cmake --build build --target readme_figures` regenerates them);
// the PNG bytes also depend on the gnuplot, cairo and font versions.
// Golden (label `golden`): the data are estimates, so any change of an
// estimate, to the last digit written, fails it until the figures are
// regenerated.
TEST(PlotGolden, ReadmeFiguresAreCurrent) {
  const Sample s = EstimatedSample();
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/gnuplot";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteFigures(s.model, &s.truth, {{"batch", s.batch}, {"online", s.online}},
                           dir + "/figures", options, &written, &error))
      << error;
  const std::string hint = ": run `cmake --build build --target readme_figures`";
  std::istringstream current(testing::ReadText(options.script_dir + "/figures.gp"));
  std::istringstream committed(testing::ReadText(testing::DataPath("figures/figures.gp")));
  for (int line = 1;; ++line) {
    std::string a, b;
    const bool more_now = static_cast<bool>(std::getline(current, a));
    const bool more_committed = static_cast<bool>(std::getline(committed, b));
    if (!more_now && !more_committed) break;
    if (more_now != more_committed || a != b) {
      ADD_FAILURE() << "the gnuplot script differs from data/figures/figures.gp at line " << line
                    << ":\n  now:       " << a << "\n  committed: " << b << "\n" << hint;
      break;
    }
  }
  std::istringstream sums(testing::ReadText(testing::DataPath("figures/gnuplot_data.sha256")));
  int files = 0;
  for (std::string hash, name; sums >> hash >> name; ++files) {
    EXPECT_EQ(Sha256(testing::ReadText(options.script_dir + "/" + name)), hash)
        << name << " differs from what data/figures/gnuplot_data.sha256 records" << hint;
  }
  // truth, batch, online, the two snapshot sets and the time marks.
  EXPECT_EQ(files, 6) << "data/figures/gnuplot_data.sha256" << hint;
  for (const char* name : {"links.png", "snapshots.png"}) {
    EXPECT_TRUE(IsPng(testing::DataPath(std::string("figures/") + name))) << name;
  }
}

// The kept script and data redraw the figures, and are every file listed.
TEST(Plot, ScriptDirHoldsWhatRedrawsTheFigures) {
  const Sample s = EstimatedSample();
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/gnuplot";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteFigures(s.model, &s.truth, {{"batch", s.batch}}, dir + "/figures", options,
                           &written, &error))
      << error;
  const std::vector<std::string> paths = PlotOutputPaths(dir + "/figures", options, true, 1);
  ASSERT_EQ(paths.size(), 10u + 6u);
  for (const std::string& path : paths) EXPECT_TRUE(testing::FileExists(path)) << path;
  EXPECT_EQ(std::vector<std::string>(paths.begin(), paths.begin() + 10), written);
  // The script names nothing outside its directory.
  const std::string script = testing::ReadText(options.script_dir + "/figures.gp");
  EXPECT_EQ(script.find(dir), std::string::npos);
  ASSERT_EQ(std::system(("cd " + options.script_dir + " && gnuplot figures.gp").c_str()), 0);
  EXPECT_TRUE(IsPng(options.script_dir + "/errors.png"));
}

// The panels of the errors figure, in the order drawn (l1, l2, l_dot1,
// l_dot2, d1, d2, d_dot1, d_dot2): each one's "set yrange [low:high]" and
// the labels it notes as off scale.
struct ErrorPanel {
  double low = 0.0, high = 0.0;
  std::string commands;
};

std::vector<ErrorPanel> ErrorPanels(const std::string& script) {
  std::vector<ErrorPanel> panels;
  const std::size_t start = script.find("set output \"errors.png\"");
  const std::size_t end = script.find("unset output", start);
  const std::string marker = "set title \"error of ";
  for (std::size_t at = script.find(marker, start); at < end;) {
    const std::size_t next = std::min(script.find(marker, at + 1), end);
    ErrorPanel panel;
    panel.commands = script.substr(at, next - at);
    const std::size_t range = panel.commands.find("set yrange [");
    if (range != std::string::npos) {
      panel.low = std::stod(panel.commands.substr(range + 12));
      panel.high = std::stod(panel.commands.substr(panel.commands.find(':', range) + 1));
    }
    panels.push_back(panel);
    at = next;
  }
  return panels;
}

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5)];
}

// The errors figure shows each estimate's errors with their +-2 sigma bands
// (all but a start-up transient, the first 2 % of the rows), except an
// estimate far worse than the best (more than 10 times its 99th-percentile
// error: here the direct one's rates), which neither flattens the others
// nor passes silently: it is clipped and noted.
TEST(Plot, ErrorBandsFitAndAFarEstimateIsClippedAndNoted) {
  const Sample s = EstimatedSample();
  TactileLog log;
  std::string error;
  ASSERT_TRUE(ReadTactileLog(testing::DataPath("sample_log.csv"), &log, &error)) << error;
  StateTrajectory direct;
  LogEstimationReport report;
  ASSERT_TRUE(EstimateLog(s.model, log, EstimationMode::kDirect, s.estimator, &direct,
                          &report, &error))
      << error;
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/gnuplot";
  std::vector<std::string> written;
  const std::vector<PlotSeries> estimates = {
      {"batch", s.batch}, {"online", s.online}, {"est_direct", direct}};
  ASSERT_TRUE(WriteFigures(s.model, &s.truth, estimates, dir + "/figures", options, &written,
                           &error))
      << error;
  const std::vector<ErrorPanel> panels =
      ErrorPanels(testing::ReadText(options.script_dir + "/figures.gp"));
  ASSERT_EQ(panels.size(), 8u);
  const int columns[8] = {StateColumn::kL1,    StateColumn::kL2,    StateColumn::kL1Dot,
                          StateColumn::kL2Dot, StateColumn::kD1,    StateColumn::kD2,
                          StateColumn::kD1Dot, StateColumn::kD2Dot};
  for (int p = 0; p < 8; ++p) {
    const int c = columns[p];
    std::vector<double> reach, band;
    for (const PlotSeries& e : estimates) {
      std::vector<double> errors, edges;
      for (std::size_t k = 0; k < e.trajectory.rows.size(); ++k) {
        const double err = std::abs(e.trajectory.rows[k].value[c] - s.truth.rows[k].value[c]);
        errors.push_back(err);
        edges.push_back(err + 2.0 * e.trajectory.rows[k].std[c]);
      }
      reach.push_back(Percentile(errors, 0.99));
      band.push_back(Percentile(edges, 0.98));
    }
    const double best = *std::min_element(reach.begin(), reach.end());
    for (std::size_t i = 0; i < estimates.size(); ++i) {
      const bool noted = panels[p].commands.find(estimates[i].label + ": off scale") !=
                         std::string::npos;
      if (noted) {
        EXPECT_GT(reach[i], 10.0 * best) << "panel " << p << ": " << estimates[i].label;
        EXPECT_GT(reach[i], panels[p].high) << "panel " << p << ": " << estimates[i].label;
      } else {
        EXPECT_GE(panels[p].high, band[i]) << "panel " << p << ": " << estimates[i].label;
        EXPECT_LE(panels[p].low, -band[i]) << "panel " << p << ": " << estimates[i].label;
      }
      // The direct rates are two orders of magnitude off: clipped; the
      // window estimators never are, here. Direct's positions are clipped
      // where they reach ten times the best (batch's l and d errors are a
      // tenth of direct's or less since batch mixes the motion models).
      const bool rate = p == 2 || p == 3 || p == 6 || p == 7;
      const bool expected = i == 2 && (rate || reach[i] > 10.0 * best);
      EXPECT_EQ(noted, expected) << "panel " << p << ": " << estimates[i].label;
    }
  }
}

// Without a truth, an estimate whose values scatter more than ten times
// wider than another's (the direct rates against online's) is clipped and
// noted too, in the value panels; the positions, alike, are drawn alike.
TEST(Plot, WithoutATruthAScatteredEstimateIsClippedAndNoted) {
  const Sample s = EstimatedSample();
  TactileLog log;
  std::string error;
  ASSERT_TRUE(ReadTactileLog(testing::DataPath("sample_log.csv"), &log, &error)) << error;
  StateTrajectory direct;
  LogEstimationReport report;
  ASSERT_TRUE(EstimateLog(s.model, log, EstimationMode::kDirect, s.estimator, &direct,
                          &report, &error))
      << error;
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/gnuplot";
  std::vector<std::string> written;
  ASSERT_TRUE(WriteFigures(s.model, nullptr, {{"online", s.online}, {"direct", direct}},
                           dir + "/figures", options, &written, &error))
      << error;
  const std::string script = testing::ReadText(options.script_dir + "/figures.gp");
  auto notes_in = [&](const std::string& figure) {
    const std::size_t start = script.find("set output \"" + figure + ".png\"");
    const std::size_t end = script.find("unset output", start);
    int notes = 0;
    for (std::size_t at = script.find("direct: off scale", start); at < end;
         at = script.find("direct: off scale", at + 1)) {
      ++notes;
    }
    return notes;
  };
  EXPECT_EQ(notes_in("velocities"), 6);
  EXPECT_EQ(notes_in("links"), 0);
}

// Labels and file names are drawn as written: gnuplot's enhanced text would
// turn "est_direct" into "est" with a subscript "d".
TEST(Plot, LabelsAreDrawnAsWritten) {
  const Sample s = EstimatedSample();
  const std::string dir = testing::ScratchDir() + "/figures";
  std::vector<std::string> written;
  std::string error;
  const std::string label = "est_direct^2 {x} @y & \"q\"";
  ASSERT_TRUE(WriteFigures(s.model, &s.truth, {{label, s.batch}}, dir, PlotOptions(), &written,
                           &error))
      << error;
  // SVG escapes the ampersand.
  const std::string drawn = "est_direct^2 {x} @y &amp; \"q\"";
  for (const char* name : {"links", "velocities", "joint_path", "snapshots", "errors"}) {
    const std::string svg = testing::ReadText(dir + "/" + name + ".svg");
    EXPECT_NE(svg.find(drawn), std::string::npos) << name << ".svg does not show the label";
  }
}

// CIE 1976 colour difference of two sRGB colours (0..255).
double DeltaE(const std::array<int, 3>& a, const std::array<int, 3>& b) {
  auto lab = [](const std::array<int, 3>& rgb) {
    double linear[3];
    for (int i = 0; i < 3; ++i) {
      const double c = rgb[i] / 255.0;
      linear[i] = c > 0.04045 ? std::pow((c + 0.055) / 1.055, 2.4) : c / 12.92;
    }
    const double x = (0.4124 * linear[0] + 0.3576 * linear[1] + 0.1805 * linear[2]) / 0.95047;
    const double y = 0.2126 * linear[0] + 0.7152 * linear[1] + 0.0722 * linear[2];
    const double z = (0.0193 * linear[0] + 0.1192 * linear[1] + 0.9505 * linear[2]) / 1.08883;
    auto f = [](double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116.0; };
    return std::array<double, 3>{116.0 * f(y) - 16.0, 500.0 * (f(x) - f(y)),
                                 200.0 * (f(y) - f(z))};
  };
  const std::array<double, 3> p = lab(a), q = lab(b);
  return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                   (p[2] - q[2]) * (p[2] - q[2]));
}

std::vector<std::array<int, 3>> SnapshotColours(const std::string& script) {
  std::vector<std::array<int, 3>> colours;
  const std::size_t start = script.find("set output \"snapshots.png\"");
  const std::size_t end = script.find("unset output", start);
  const std::string marker = "\"snapshots_reference.dat\" index ";
  for (std::size_t at = script.find(marker, start); at < end;
       at = script.find(marker, at + 1)) {
    const std::string item = script.substr(at, script.find(", ", at) - at);
    if (item.find("with lines") == std::string::npos) continue;
    const std::size_t hash = item.find("\"#");
    colours.push_back({std::stoi(item.substr(hash + 2, 2), nullptr, 16),
                       std::stoi(item.substr(hash + 4, 2), nullptr, 16),
                       std::stoi(item.substr(hash + 6, 2), nullptr, 16)});
  }
  return colours;
}

// Snapshots: colours far apart, a canvas of the scene's proportions; the
// joint path marks the snapshots' times.
TEST(Plot, SnapshotsAreDistinctAndTheJointPathHasTimeMarks) {
  const Sample s = EstimatedSample();
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/gnuplot";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteFigures(s.model, &s.truth, {{"batch", s.batch}}, dir + "/figures", options,
                           &written, &error))
      << error;
  const std::string script = testing::ReadText(options.script_dir + "/figures.gp");
  const std::vector<std::array<int, 3>> colours = SnapshotColours(script);
  ASSERT_EQ(colours.size(), 6u);
  for (std::size_t i = 0; i < colours.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GT(DeltaE(colours[i], colours[j]), 35.0)
          << "snapshots " << j << " and " << i << " look alike";
    }
  }
  // The sample's scene is about twice as wide as it is high.
  const std::string png = testing::ReadText(dir + "/figures/snapshots.png");
  ASSERT_GT(png.size(), 24u);
  auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned char>(png[at]) << 24) | (static_cast<unsigned char>(png[at + 1]) << 16) |
           (static_cast<unsigned char>(png[at + 2]) << 8) | static_cast<unsigned char>(png[at + 3]);
  };
  const double aspect = static_cast<double>(be32(20)) / static_cast<double>(be32(16));
  EXPECT_GT(aspect, 0.45);
  EXPECT_LT(aspect, 0.75) << "the snapshots leave the canvas half empty";
  // Time marks: the joint at each snapshot time, labelled.
  const std::string marks = testing::ReadText(options.script_dir + "/time_marks.dat");
  EXPECT_EQ(std::count(marks.begin(), marks.end(), '\n'), 6) << marks;
  EXPECT_NE(marks.find("\"0.00 s\""), std::string::npos) << marks;
  EXPECT_NE(marks.find("\"5.00 s\""), std::string::npos) << marks;
  const std::size_t path = script.find("set output \"joint_path.png\"");
  EXPECT_LT(script.find("\"time_marks.dat\" using 1:2:3 with labels", path),
            script.find("unset output", path));
}

// An object of N links: the bundled scenario's truth and its direct
// estimate (the quickest that has every column with a std).
struct ChainSample {
  Model model;
  ChainStateTrajectory truth, estimate;
};

ChainSample EstimatedChain(const std::string& name) {
  ChainSample s;
  const Scenario scenario = testing::ChainScenarioWithNoise(name, "  noise:\n    theta_std: 0.005\n");
  s.model = scenario.model;
  const ChainSimulationResult result = testing::SimulatedChain(scenario, 3);
  s.truth.layout = result.layout;
  s.truth.t = result.t;
  s.truth.value = result.truth;
  std::string error;
  EXPECT_TRUE(EstimateChainDirect(s.model, testing::ChainLogOf(result), &s.estimate, &error))
      << error;
  return s;
}

// The numbers of each line of a gnuplot data file, its blank lines (block
// ends) as empty entries.
std::vector<std::vector<double>> DataLines(const std::string& text) {
  std::vector<std::vector<double>> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::istringstream fields(line);
    std::vector<double> numbers;
    for (double v; fields >> v;) numbers.push_back(v);
    lines.push_back(numbers);
  }
  return lines;
}

// The circles the snapshots draw: centre x, y and radius.
std::vector<std::array<double, 3>> SnapshotCircles(const std::string& script) {
  std::vector<std::array<double, 3>> circles;
  const std::size_t start = script.find("set output \"snapshots.png\"");
  const std::size_t end = script.find("unset output", start);
  for (std::size_t at = script.find(" circle at ", start); at < end;
       at = script.find(" circle at ", at + 1)) {
    std::array<double, 3> c{};
    char comma = 0;
    std::string size_word;
    std::istringstream(script.substr(at + 11)) >> c[0] >> comma >> c[1] >> size_word >> c[2];
    circles.push_back(c);
  }
  return circles;
}

// The snapshots draw the object as the state file has it: the polyline
// runs free end, every joint (the row's own columns), free end, each link
// its length long; every contact lies on its arm's circle, and the circles
// are the model's arms (fixed in these scenarios). A sign slip in a
// contact's direction or side puts the contacts and circles elsewhere.
void ExpectSnapshotsDrawTheObject(const ChainSample& s, const std::string& gnuplot_dir) {
  const std::string script = testing::ReadText(gnuplot_dir + "/figures.gp");
  const std::vector<std::array<double, 3>> circles = SnapshotCircles(script);
  const ModelChain& chain = s.model.chain;
  ASSERT_EQ(circles.size(), chain.contacts.size());
  for (std::size_t k = 0; k < circles.size(); ++k) {
    EXPECT_NEAR(circles[k][0], chain.contacts[k].offset.x(), 1e-5) << "arm " << k + 1;
    EXPECT_NEAR(circles[k][1], chain.contacts[k].offset.y(), 1e-5) << "arm " << k + 1;
    EXPECT_NEAR(circles[k][2], chain.contacts[k].radius, 1e-9) << "arm " << k + 1;
  }
  const std::vector<std::vector<double>> lines =
      DataLines(testing::ReadText(gnuplot_dir + "/snapshots_reference.dat"));
  const StateLayout& layout = s.truth.layout;
  const int n = layout.links(), m = layout.contacts();
  const std::vector<std::size_t> rows = {0, (s.truth.t.size() - 1) / 5};  // snapshots 0 and 1
  std::size_t at = 0;
  for (std::size_t shot = 0; shot < rows.size(); ++shot) {
    const std::vector<double>& truth = s.truth.value[rows[shot]];
    // The polyline: n + 1 points.
    ASSERT_LE(at + n + 1, lines.size());
    for (int j = 0; j + 1 < n; ++j) {
      EXPECT_NEAR(lines[at + 1 + j][0], truth[layout.joint_x_column(j)], 1e-5);
      EXPECT_NEAR(lines[at + 1 + j][1], truth[layout.joint_y_column(j)], 1e-5);
    }
    for (int link = 0; link < n; ++link) {
      const double dx = lines[at + link + 1][0] - lines[at + link][0];
      const double dy = lines[at + link + 1][1] - lines[at + link][1];
      EXPECT_NEAR(std::hypot(dx, dy), chain.link_lengths[link], 1e-5) << "link " << link + 1;
      // A hanging link points along its angle.
      const std::vector<int>& hanging = layout.hanging_links();
      const auto it = std::find(hanging.begin(), hanging.end(), link);
      if (it != hanging.end()) {
        const double phi = truth[layout.hanging_angle_column(static_cast<int>(it - hanging.begin()))];
        EXPECT_NEAR(std::remainder(std::atan2(dy, dx) - phi, 2 * M_PI), 0.0, 1e-4)
            << "link " << link + 1;
      }
    }
    at += n + 1;
    ASSERT_TRUE(lines[at].empty() && lines[at + 1].empty());
    at += 2;
    // The marks: the m contacts, each on its arm, then the joints.
    ASSERT_LE(at + m + n - 1, lines.size());
    for (int k = 0; k < m; ++k) {
      const double gap = std::hypot(lines[at + k][0] - chain.contacts[k].offset.x(),
                                    lines[at + k][1] - chain.contacts[k].offset.y());
      EXPECT_NEAR(gap, chain.contacts[k].radius, 1e-5) << "contact " << k + 1;
    }
    at += m + n - 1 + 2;
  }
}

TEST(PlotChain, ThePersonsFiguresDrawEveryLinkJointAndArm) {
  const ChainSample s = EstimatedChain("person.yaml");
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/gnuplot";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteChainFigures(s.model, &s.truth, {{"direct", s.estimate}}, dir + "/figures",
                                options, &written, &error))
      << error;
  // The same files as the paper's object's, each a drawing.
  const std::vector<std::string> paths = PlotOutputPaths(dir + "/figures", options, true, 1);
  EXPECT_EQ(written, std::vector<std::string>(paths.begin(), paths.begin() + 10));
  for (const std::string& path : written) {
    EXPECT_TRUE(path.substr(path.size() - 4) == ".png" ? IsPng(path) : IsSvg(path)) << path;
  }
  ExpectSnapshotsDrawTheObject(s, options.script_dir);
  const std::string script = testing::ReadText(options.script_dir + "/figures.gp");
  // A column of panels per contact; every joint's path, each named.
  EXPECT_NE(script.find("\"length l, contact 2\""), std::string::npos);
  EXPECT_EQ(script.find("contact 3"), std::string::npos);
  for (const char* joint : {"\"joint 1\"", "\"joint 2\"", "\"joint 3\""}) {
    EXPECT_NE(script.find(joint), std::string::npos) << joint;
  }
  // The time marks sit on contact 1's joint (the hip, joint 2).
  const std::vector<std::vector<double>> marks =
      DataLines(testing::ReadText(options.script_dir + "/time_marks.dat"));
  ASSERT_FALSE(marks.empty());
  EXPECT_NEAR(marks[0][0], s.truth.value[0][s.truth.layout.joint_x_column(1)], 1e-5);
  EXPECT_NEAR(marks[0][1], s.truth.value[0][s.truth.layout.joint_y_column(1)], 1e-5);
  // The errors are the estimate's minus the truth's, column by column:
  // contact 1's l at data column 2 + M + 0, its error 2 widths further.
  const std::vector<std::vector<double>> estimate =
      DataLines(testing::ReadText(options.script_dir + "/estimate0.dat"));
  const int width = s.truth.layout.columns(), l1 = 1 + s.truth.layout.l_column(0);
  ASSERT_EQ(estimate.size(), s.truth.t.size());
  EXPECT_NEAR(estimate[7][l1 + 2 * width], s.estimate.value[7][l1 - 1] - s.truth.value[7][l1 - 1],
              1e-6);
}

TEST(PlotChain, ThreeArmsGetThreeColumnsOfPanels) {
  const ChainSample s = EstimatedChain("three_arms.yaml");
  const std::string dir = testing::ScratchDir();
  PlotOptions options;
  options.script_dir = dir + "/gnuplot";
  std::vector<std::string> written;
  std::string error;
  ASSERT_TRUE(WriteChainFigures(s.model, nullptr, {{"direct", s.estimate}}, dir + "/figures",
                                options, &written, &error))
      << error;
  EXPECT_EQ(written.size(), 8u);  // no errors figure without a truth
  const std::string script = testing::ReadText(options.script_dir + "/figures.gp");
  // Without a truth the arms are the model's, each once (the direct
  // estimate meets the three closures in the least-squares sense only).
  const std::vector<std::array<double, 3>> circles = SnapshotCircles(script);
  ASSERT_EQ(circles.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(circles[k][0], s.model.chain.contacts[k].offset.x());
    EXPECT_EQ(circles[k][1], s.model.chain.contacts[k].offset.y());
  }
  EXPECT_NE(script.find("\"slip d, contact 3\""), std::string::npos);
  EXPECT_NE(script.find("\"slip velocity dd/dt, contact 3\""), std::string::npos);
  EXPECT_EQ(script.find("contact 4"), std::string::npos);
}

// A file of another object is refused, and nothing is written.
TEST(PlotChain, AFileOfAnotherObjectIsRefused) {
  const ChainSample person = EstimatedChain("person.yaml");
  const ChainSample arms = EstimatedChain("three_arms.yaml");
  const std::string dir = testing::ScratchDir() + "/figures";
  std::vector<std::string> written;
  std::string error;
  EXPECT_FALSE(WriteChainFigures(person.model, &person.truth, {{"direct", arms.estimate}}, dir,
                                 PlotOptions(), &written, &error));
  EXPECT_NE(error.find("estimate 'direct' is not of the model's object (4 links on 2 arms)"),
            std::string::npos)
      << error;
  EXPECT_FALSE(std::filesystem::exists(dir));
}

}  // namespace
}  // namespace cradle
