#include "cradle/plot.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cradle/kinematics.h"
#include "csv.h"

namespace cradle {
namespace {

namespace fs = std::filesystem;

// Columns of the data files handed to gnuplot (1-based, as gnuplot counts).
enum PlotColumn {
  kColT = 1,
  kColRoll1 = 2,  // r_a (theta1 - theta1(0)), m
  kColL1 = 4,
  kColD1 = 6,
  kColRollRate1 = 8,  // r_a theta1_dot, m/s
  kColLDot1 = 10,
  kColDDot1 = 12,
  kColP3x = 14,
  kColP3y = 15,
};
constexpr int kValueColumns = 14;  // columns 2..15
constexpr int kStdOffset = 14;     // std of column c at c + 14
constexpr int kErrorOffset = 28;   // error of column c at c + 28

const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};

const char* Colour(std::size_t estimate) { return kColours[estimate % 6]; }

// The 14 plotted values of a row (columns 2..15) and their std.
void PlotValues(const StateRow& row, const StateRow& first, double r_a, bool has_std,
                std::array<double, kValueColumns>* value, std::array<double, kValueColumns>* sd) {
  const auto& v = row.value;
  *value = {r_a * (v[StateColumn::kTheta1] - first.value[StateColumn::kTheta1]),
            r_a * (v[StateColumn::kTheta2] - first.value[StateColumn::kTheta2]),
            v[StateColumn::kL1], v[StateColumn::kL2], v[StateColumn::kD1], v[StateColumn::kD2],
            r_a * v[StateColumn::kTheta1Dot], r_a * v[StateColumn::kTheta2Dot],
            v[StateColumn::kL1Dot], v[StateColumn::kL2Dot], v[StateColumn::kD1Dot], v[StateColumn::kD2Dot], v[StateColumn::kP3x], v[StateColumn::kP3y]};
  if (!has_std) {
    sd->fill(0.0);
    return;
  }
  const auto& s = row.std;
  *sd = {r_a * s[StateColumn::kTheta1], r_a * s[StateColumn::kTheta2], s[StateColumn::kL1], s[StateColumn::kL2], s[StateColumn::kD1], s[StateColumn::kD2],
         r_a * s[StateColumn::kTheta1Dot], r_a * s[StateColumn::kTheta2Dot], s[StateColumn::kL1Dot], s[StateColumn::kL2Dot], s[StateColumn::kD1Dot], s[StateColumn::kD2Dot],
         s[StateColumn::kP3x], s[StateColumn::kP3y]};
}

// The arm offset at a row, from eq. 8 solved for r_rl (the state file does not
// carry it, and the arms may move).
Eigen::Vector2d ArmOffset(const StateRow& row, double r_a) {
  const double theta2 = row.value[StateColumn::kTheta2], l2 = row.value[StateColumn::kL2];
  return Eigen::Vector2d(row.value[StateColumn::kP3x], row.value[StateColumn::kP3y]) -
         r_a * Eigen::Vector2d(std::cos(theta2), std::sin(theta2)) -
         l2 * Link2Direction(theta2);
}

// Polylines free end 1 - contact 1 - joint - contact 2 - free end 2, one
// gnuplot data block per snapshot, then the three marked points.
bool WriteSnapshotData(const std::string& path, const StateTrajectory& series,
                       const std::vector<std::size_t>& rows, const Model& model,
                       std::string* error) {
  std::ofstream out(path);
  if (!out) {
    *error = path + ": cannot write plot data";
    return false;
  }
  for (std::size_t k : rows) {
    const StateRow& row = series.rows[k];
    const ObjectPose pose = ComputeObjectPose(
        row.value[StateColumn::kTheta1], row.value[StateColumn::kTheta2], row.value[StateColumn::kL1], row.value[StateColumn::kL2], model.arm_radius,
        ArmOffset(row, model.arm_radius), model.link_lengths);
    for (const Eigen::Vector2d& p :
         {pose.free_end1, pose.contact1, pose.joint, pose.contact2, pose.free_end2}) {
      out << internal::FormatNumber(p(0)) << ' ' << internal::FormatNumber(p(1)) << '\n';
    }
    out << "\n\n";
    for (const Eigen::Vector2d& p : {pose.contact1, pose.joint, pose.contact2}) {
      out << internal::FormatNumber(p(0)) << ' ' << internal::FormatNumber(p(1)) << '\n';
    }
    out << "\n\n";
  }
  return static_cast<bool>(out);
}

struct Input {
  std::string file;  // gnuplot data file
  std::string label;
  std::string colour;
  bool is_truth = false;
  bool has_std = false;
  // What the file holds: columns 2..15 per row, and their errors.
  std::vector<std::array<double, kValueColumns>> values, errors;
};

// The y range of a panel: the truth's span (or, without one, the central
// 98 % of the estimates' values) with a margin, so that a start-up
// transient or a wide band does not flatten every curve.
std::string YRange(const std::vector<Input>& inputs, int column, bool error) {
  std::vector<double> v;
  bool from_truth = false;
  for (const Input& in : inputs) {
    if (in.is_truth && !error) {
      for (const auto& row : in.values) v.push_back(row[column - 2]);
      from_truth = true;
    }
  }
  if (!from_truth) {
    for (const Input& in : inputs) {
      if (in.is_truth) continue;
      for (const auto& row : error ? in.errors : in.values) v.push_back(row[column - 2]);
    }
  }
  if (v.empty()) return "set autoscale y\n";
  std::sort(v.begin(), v.end());
  const std::size_t cut = from_truth ? 0 : v.size() / 100;
  double low = v[cut], high = v[v.size() - 1 - cut];
  if (error) {
    const double bound = std::max(std::abs(low), std::abs(high));
    low = -bound;
    high = bound;
  }
  const double margin = std::max(0.3 * (high - low), 1e-6 * std::max(1.0, std::abs(high)));
  return "set yrange [" + internal::FormatNumber(low - margin) + ":" +
         internal::FormatNumber(high + margin) + "]\n";
}

// Writes a series' data file (t, columns 2..15, their std, and with a truth
// their errors) and keeps the values for the panels' ranges.
bool WriteSeriesData(const StateTrajectory& series, const StateTrajectory* truth, double r_a,
                     Input* input, std::string* error) {
  std::ofstream out(input->file);
  if (!out) {
    *error = input->file + ": cannot write plot data";
    return false;
  }
  std::array<double, kValueColumns> value, sd, truth_value, truth_sd, difference;
  for (std::size_t k = 0; k < series.rows.size(); ++k) {
    PlotValues(series.rows[k], series.rows.front(), r_a, series.has_std, &value, &sd);
    out << internal::FormatNumber(series.rows[k].t);
    for (double v : value) out << ' ' << internal::FormatNumber(v);
    for (double s : sd) out << ' ' << internal::FormatNumber(s);
    input->values.push_back(value);
    if (truth != nullptr) {
      PlotValues(truth->rows[k], truth->rows.front(), r_a, false, &truth_value, &truth_sd);
      for (int c = 0; c < kValueColumns; ++c) {
        difference[c] = value[c] - truth_value[c];
        out << ' ' << internal::FormatNumber(difference[c]);
      }
      input->errors.push_back(difference);
    }
    out << '\n';
  }
  return static_cast<bool>(out);
}

std::string Quote(const std::string& text) {
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return quoted + "\"";
}

// One panel: the value (or, with `error`, each estimate's error) of data
// column `column` over time, with +-2 sigma bands.
std::string TimePanel(const std::vector<Input>& inputs, int column, const std::string& title,
                      const std::string& ylabel, bool error, bool key) {
  std::ostringstream plot;
  plot << "set title " << Quote(title) << "\nset ylabel " << Quote(ylabel) << "\n"
       << YRange(inputs, column, error)
       << (key ? "set key top left opaque box\n" : "unset key\n");
  std::vector<std::string> items;
  for (const Input& in : inputs) {
    if (error && in.is_truth) continue;
    const int value_column = error ? column + kErrorOffset : column;
    const int std_column = column + kStdOffset;
    if (in.has_std) {
      std::ostringstream band;
      band << Quote(in.file) << " using 1:($" << value_column << "-2*$" << std_column << "):($"
           << value_column << "+2*$" << std_column << ") with filledcurves fc rgb "
           << Quote(in.colour) << " fs transparent solid 0.18 noborder notitle";
      items.push_back(band.str());
    }
  }
  if (error) items.push_back("0 with lines lc rgb \"#000000\" dt 3 notitle");
  for (const Input& in : inputs) {
    if (error && in.is_truth) continue;
    std::ostringstream line;
    line << Quote(in.file) << " using 1:" << (error ? column + kErrorOffset : column)
         << " with lines lw " << (in.is_truth ? 2.5 : 1.5) << " lc rgb " << Quote(in.colour)
         << " title " << Quote(in.label + (in.has_std ? " (±2σ)" : ""));
    items.push_back(line.str());
  }
  plot << "plot ";
  for (std::size_t i = 0; i < items.size(); ++i) plot << (i ? ", \\\n     " : "") << items[i];
  plot << "\n";
  return plot.str();
}

struct Quantity {
  int column;  // link 1's; link 2's is the next
  const char* name;
  const char* unit;
};

std::string TimeFigure(const std::vector<Input>& inputs, const std::vector<Quantity>& rows,
                       bool error, const std::string& title) {
  std::ostringstream out;
  out << "set multiplot layout " << rows.size() << ",2 title " << Quote(title)
      << "\nset xlabel \"t (s)\"\n";
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (int link = 0; link < 2; ++link) {
      const std::string name = std::string(rows[r].name) + ", link " + std::to_string(link + 1);
      out << TimePanel(inputs, rows[r].column + link,
                       error ? "error of " + name : name,
                       std::string(error ? "error (" : "") + rows[r].unit + (error ? ")" : ""),
                       error, r == 0 && link == 0);
    }
  }
  out << "unset multiplot\n";
  return out.str();
}

}  // namespace

bool WriteFigures(const Model& model, const StateTrajectory* truth,
                  const std::vector<PlotSeries>& estimates, const std::string& out_dir,
                  const PlotOptions& options, std::vector<std::string>* written,
                  std::string* error) {
  written->clear();
  if (estimates.empty() && truth == nullptr) {
    *error = "nothing to plot: give a truth or at least one estimate";
    return false;
  }
  const StateTrajectory& reference = truth != nullptr ? *truth : estimates.front().trajectory;
  if (reference.rows.size() < 2) {
    *error = "a plot needs at least two rows";
    return false;
  }
  for (const PlotSeries& e : estimates) {
    if (truth == nullptr) break;
    if (e.trajectory.rows.size() != truth->rows.size()) {
      *error = "estimate '" + e.label + "' has " + std::to_string(e.trajectory.rows.size()) +
               " rows, the truth " + std::to_string(truth->rows.size()) +
               "; they must match row for row";
      return false;
    }
    for (std::size_t k = 0; k < truth->rows.size(); ++k) {
      if (!(std::abs(e.trajectory.rows[k].t - truth->rows[k].t) <= 1e-9)) {
        *error = "estimate '" + e.label + "' data row " + std::to_string(k + 1) + " is at t = " +
                 internal::FormatNumber(e.trajectory.rows[k].t) + " s, the truth at t = " +
                 internal::FormatNumber(truth->rows[k].t) + " s";
        return false;
      }
    }
  }
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    *error = out_dir + ": cannot create directory: " + ec.message();
    return false;
  }
  const fs::path work = fs::path(out_dir) / (".cradle-plot-" + std::to_string(::getpid()));
  fs::remove_all(work, ec);
  fs::create_directories(work, ec);
  if (ec) {
    *error = work.string() + ": cannot create directory: " + ec.message();
    return false;
  }
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ignored;
      fs::remove_all(dir, ignored);
    }
  } cleanup{work};

  std::vector<Input> inputs;
  if (truth != nullptr) {
    inputs.push_back({(work / "truth.dat").string(), "truth", "#000000", true, false, {}, {}});
    if (!WriteSeriesData(*truth, nullptr, model.arm_radius, &inputs.back(), error)) return false;
  }
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    inputs.push_back({(work / ("estimate" + std::to_string(i) + ".dat")).string(),
                      estimates[i].label, Colour(i), false, estimates[i].trajectory.has_std, {},
                      {}});
    if (!WriteSeriesData(estimates[i].trajectory, truth, model.arm_radius, &inputs.back(),
                         error)) {
      return false;
    }
  }
  // Snapshots at evenly spaced rows.
  std::vector<std::size_t> snapshot_rows;
  const int count = std::max(options.snapshots, 2);
  for (int i = 0; i < count; ++i) {
    snapshot_rows.push_back(static_cast<std::size_t>(
        std::lround(static_cast<double>(i) * static_cast<double>(reference.rows.size() - 1) /
                    (count - 1))));
  }
  const std::string snapshot_reference = (work / "snapshots_reference.dat").string();
  const std::string snapshot_estimate = (work / "snapshots_estimate.dat").string();
  if (!WriteSnapshotData(snapshot_reference, reference, snapshot_rows, model, error)) return false;
  const bool overlay_estimate = truth != nullptr && !estimates.empty();
  if (overlay_estimate && !WriteSnapshotData(snapshot_estimate, estimates.front().trajectory,
                                             snapshot_rows, model, error)) {
    return false;
  }

  // The figures' gnuplot commands, terminal-independent.
  std::vector<std::pair<std::string, std::string>> figures;
  figures.emplace_back(
      "links", TimeFigure(inputs,
                          {{kColRoll1, "roll r_a Δθ", "m"}, {kColL1, "length l", "m"},
                           {kColD1, "slip d", "m"}},
                          false, "Roll, link length and slip"));
  figures.emplace_back(
      "velocities",
      TimeFigure(inputs,
                 {{kColRollRate1, "roll velocity r_a dθ/dt", "m/s"},
                  {kColLDot1, "link velocity dl/dt", "m/s"},
                  {kColDDot1, "slip velocity dd/dt", "m/s"}},
                 false, "Roll, link and slip velocities"));
  {
    std::ostringstream path;
    path << "set title \"Path of joint 3\"\nset xlabel \"p3x (m)\"\nset ylabel \"p3y (m)\"\n"
         << "set size ratio -1\nset key outside right\nplot ";
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      path << (i ? ", " : "") << Quote(inputs[i].file) << " using " << kColP3x << ":" << kColP3y
           << " with lines lw " << (inputs[i].is_truth ? 2.5 : 1.5) << " lc rgb "
           << Quote(inputs[i].colour) << " title " << Quote(inputs[i].label);
    }
    path << "\nset size noratio\n";
    figures.emplace_back("joint_path", path.str());
  }
  {
    std::ostringstream snap;
    snap << "set title " << Quote(std::string("Configurations (") + (truth ? "truth" : estimates.front().label) +
                                  (overlay_estimate ? ", " + estimates.front().label + " dashed" : "") + ")")
         << "\nset xlabel \"x (m)\"\nset ylabel \"y (m)\"\nset size ratio -1\n"
         << "set key outside right\n";
    int object = 1;
    for (std::size_t i = 0; i < snapshot_rows.size(); ++i) {
      const StateRow& row = reference.rows[snapshot_rows[i]];
      const Eigen::Vector2d offset = ArmOffset(row, model.arm_radius);
      for (const Eigen::Vector2d& centre : {Eigen::Vector2d(0.0, 0.0), offset}) {
        snap << "set object " << object++ << " circle at " << internal::FormatNumber(centre(0))
             << "," << internal::FormatNumber(centre(1)) << " size "
             << internal::FormatNumber(model.arm_radius)
             << " fs empty border lc rgb \"#808080\" lw 1\n";
      }
    }
    snap << "plot ";
    for (std::size_t i = 0; i < snapshot_rows.size(); ++i) {
      const double shade = 0.15 + 0.7 * static_cast<double>(i) /
                                      static_cast<double>(snapshot_rows.size() - 1);
      char colour[16];
      std::snprintf(colour, sizeof(colour), "#%02x%02x%02x", static_cast<int>(255 * (1 - shade)),
                    static_cast<int>(80 * (1 - shade)), static_cast<int>(255 * shade));
      char label[48];
      std::snprintf(label, sizeof(label), "t = %.2f s", reference.rows[snapshot_rows[i]].t);
      snap << (i ? ", \\\n     " : "") << Quote(snapshot_reference) << " index " << 2 * i
           << " with lines lw 2 lc rgb " << Quote(colour) << " title " << Quote(label) << ", "
           << Quote(snapshot_reference) << " index " << 2 * i + 1
           << " with points pt 7 ps 0.8 lc rgb " << Quote(colour) << " notitle";
      if (overlay_estimate) {
        snap << ", " << Quote(snapshot_estimate) << " index " << 2 * i
             << " with lines lw 1 dt 2 lc rgb " << Quote(colour) << " notitle";
      }
    }
    snap << "\nunset object\nset size noratio\n";
    figures.emplace_back("snapshots", snap.str());
  }
  if (truth != nullptr && !estimates.empty()) {
    figures.emplace_back(
        "errors", TimeFigure(inputs,
                             {{kColL1, "l", "m"}, {kColLDot1, "dl/dt", "m/s"},
                              {kColD1, "d", "m"}, {kColDDot1, "dd/dt", "m/s"}},
                             true, "Estimation errors against the truth"));
  }

  // One script, both terminals; outputs go to temporary names first.
  const std::string script_path = (work / "figures.gp").string();
  std::ofstream script(script_path);
  script << "set encoding utf8\nset grid\nset border lw 1\n";
  std::vector<std::pair<std::string, std::string>> outputs;  // temporary, final
  for (const auto& [name, commands] : figures) {
    for (const char* extension : {"png", "svg"}) {
      const std::string final_path = (fs::path(out_dir) / (name + "." + extension)).string();
      const std::string temporary = (work / (name + "." + extension)).string();
      script << (std::string(extension) == "png" ? "set terminal pngcairo" : "set terminal svg")
             << " size " << options.width_px << "," << options.height_px
             << " font \"DejaVu Sans,10\"" << (std::string(extension) == "png" ? "" : " dynamic")
             << "\nset output " << Quote(temporary) << "\n"
             << commands << "unset output\nreset\nset encoding utf8\nset grid\n";
      outputs.emplace_back(temporary, final_path);
    }
  }
  script.close();
  if (!script) {
    *error = script_path + ": cannot write the gnuplot script";
    return false;
  }
  const std::string log_path = (work / "gnuplot.log").string();
  const std::string command =
      Quote(options.gnuplot) + " " + Quote(script_path) + " > " + Quote(log_path) + " 2>&1";
  const int status = std::system(command.c_str());
  if (status != 0) {
    std::ifstream log(log_path);
    std::stringstream text;
    text << log.rdbuf();
    *error = "gnuplot failed (exit status " + std::to_string(status) + ")" +
             (status == 127 * 256 ? ": '" + options.gnuplot +
                                        "' not found; install Debian's gnuplot-nox"
                                  : ": " + text.str());
    return false;
  }
  for (const auto& [temporary, final_path] : outputs) {
    if (!fs::exists(temporary) || fs::file_size(temporary) == 0) {
      *error = "gnuplot wrote no " + fs::path(final_path).filename().string();
      return false;
    }
  }
  for (const auto& [temporary, final_path] : outputs) {
    fs::rename(temporary, final_path, ec);
    if (ec) {
      *error = final_path + ": cannot move into place: " + ec.message();
      return false;
    }
    written->push_back(final_path);
  }
  return true;
}

}  // namespace cradle
