#include "cradle/plot.h"

#include <fcntl.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <utility>

#include "cradle/chain_state_file.h"
#include "cradle/kinematics.h"
#include "model/chain_geometry.h"
#include "tools/chain_pair.h"
#include "tools/plot_contacts.h"
#include "tools/plot_util.h"
#include "util/atomic_file.h"

namespace cradle {
namespace {

namespace fs = std::filesystem;

// Columns of the paper's object's data files handed to gnuplot (1-based,
// as gnuplot counts).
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
// A row's plotted values (data columns 2, 3, ...), or their std or errors.
using Values = std::vector<double>;

// Where a data file's columns are: t in 1, the `width` plotted values from
// 2, their std `width` further on and, with a truth, their errors `2 width`
// further. The time figures repeat their panels per link (the paper's
// object) or per contact: panel i's quantity q is at column q + i.
struct DataColumns {
  int width = kValueColumns;
  int panels = 2;
  std::string panel = "link";  // what each column of panels is of
  int roll = kColRoll1, l = kColL1, d = kColD1;
  int roll_rate = kColRollRate1, l_dot = kColLDot1, d_dot = kColDDot1;
  const char* roll_name = "roll r_a Δθ";
  const char* roll_rate_name = "roll velocity r_a dθ/dt";
  // The joints joint_path draws, by their x and y columns; the snapshot
  // times are marked on joints[0]'s path.
  struct Joint {
    int x, y;
    std::string name;
  };
  std::vector<Joint> joints = {{kColP3x, kColP3y, "3"}};
};

// Estimates, in order (tab10); the truth is black.
const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};
// Snapshot times: seven colours at least 44 apart in CIELAB (Delta E 1976).
const char* const kSnapshotColours[] = {"#0072B2", "#E69F00", "#2ca02c", "#CC79A7",
                                        "#000000", "#d62728", "#17becf"};

// An estimate whose 99th-percentile error in a panel exceeds this multiple
// of the best estimate's, and half the panel's span without it, is drawn
// beneath the others and clipped to their scale, with a note, instead of
// flattening them.
constexpr double kFarRatio = 10.0;
constexpr double kReach = 0.99;  // the share of an error that says how far off an estimate is
// The share of each estimate's values or errors, with their +-2 sigma bands,
// that a panel shows: all but a start-up transient (an online estimate's
// first tenth of a second at 100 Hz).
constexpr double kBandShare = 0.98;

const char* Colour(std::size_t estimate) { return kColours[estimate % 6]; }

using internal::Num;
using internal::Quantile;
using internal::Quote;
using internal::TimeNum;

std::string Short(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2g", value);
  return text;
}

// The 14 plotted columns (2..15) of a row's values or std `v`: theta as arc
// length from `origin` (r_a (theta - origin)), the rates likewise scaled.
Values PlottedColumns(const std::array<double, kNumStateColumns>& v, const double origin[2],
                      double r_a) {
  return {r_a * (v[StateColumn::kTheta1] - origin[0]),
          r_a * (v[StateColumn::kTheta2] - origin[1]),
          v[StateColumn::kL1],
          v[StateColumn::kL2],
          v[StateColumn::kD1],
          v[StateColumn::kD2],
          r_a * v[StateColumn::kTheta1Dot],
          r_a * v[StateColumn::kTheta2Dot],
          v[StateColumn::kL1Dot],
          v[StateColumn::kL2Dot],
          v[StateColumn::kD1Dot],
          v[StateColumn::kD2Dot],
          v[StateColumn::kP3x],
          v[StateColumn::kP3y]};
}

// The 14 plotted values of a row (columns 2..15) and their std. The roll
// is measured from `origin`, a row shared by every curve: an origin of the
// curve's own would shift each by its own first error, and its band, of
// theta alone, would not be the band of the difference drawn.
void PlotValues(const StateRow& row, const StateRow& origin, double r_a, bool has_std,
                Values* value, Values* sd) {
  const double start[2] = {origin.value[StateColumn::kTheta1],
                           origin.value[StateColumn::kTheta2]};
  *value = PlottedColumns(row.value, start, r_a);
  if (!has_std) {
    sd->assign(kValueColumns, 0.0);
    return;
  }
  // A std is not shifted (s - 0 is s, bit for bit).
  const double none[2] = {0.0, 0.0};
  *sd = PlottedColumns(row.std, none, r_a);
}

// The arm offset at a row, from eq. 8 solved for r_rl (the state file does not
// carry it, and the arms may move).
Eigen::Vector2d ArmOffset(const StateRow& row, double r_a) {
  const double theta2 = row.value[StateColumn::kTheta2], l2 = row.value[StateColumn::kL2];
  return Eigen::Vector2d(row.value[StateColumn::kP3x], row.value[StateColumn::kP3y]) -
         r_a * Eigen::Vector2d(std::cos(theta2), std::sin(theta2)) - l2 * Link2Direction(theta2);
}

// A curve's rows as plotted: their times, values and std (zeros without).
struct PlottedRows {
  std::vector<double> t;
  std::vector<Values> values, sds;
};

// The paper's object's rows, the roll from `origin`.
PlottedRows TwoLinkRows(const StateTrajectory& trajectory, const StateRow& origin, double r_a) {
  PlottedRows rows;
  Values value, sd;
  for (const StateRow& row : trajectory.rows) {
    PlotValues(row, origin, r_a, trajectory.has_std, &value, &sd);
    rows.t.push_back(row.t);
    rows.values.push_back(value);
    rows.sds.push_back(sd);
  }
  return rows;
}

// An object of N links' rows: its state file's columns in their order,
// contact k's angle as its arm's roll r_k (theta_k - origin_k) and its rate
// as r_k theta_k_dot.
PlottedRows ChainRows(const ChainStateTrajectory& trajectory, const std::vector<double>& origin,
                      const std::vector<double>& radii) {
  const StateLayout& layout = trajectory.layout;
  PlottedRows rows;
  rows.t = trajectory.t;
  for (std::size_t row = 0; row < trajectory.t.size(); ++row) {
    Values value = trajectory.value[row];
    Values sd = trajectory.has_std ? trajectory.std[row] : Values(value.size(), 0.0);
    for (int k = 0; k < layout.contacts(); ++k) {
      value[layout.theta_column(k)] = radii[k] * (value[layout.theta_column(k)] - origin[k]);
      value[layout.theta_dot_column(k)] *= radii[k];
      sd[layout.theta_column(k)] *= radii[k];
      sd[layout.theta_dot_column(k)] *= radii[k];
    }
    rows.values.push_back(std::move(value));
    rows.sds.push_back(std::move(sd));
  }
  return rows;
}

// A series drawn in the time figures and the joint path: its data file
// (t, the plotted columns, their std and, with a truth, their errors).
struct Series {
  std::string file;  // name in the script's directory
  std::string label;
  std::string colour;
  bool is_truth = false;
  bool has_std = false;
  std::vector<Values> values, sds, errors;
};

std::string SeriesData(const PlottedRows& rows, const PlottedRows* truth, Series* series) {
  std::string out;
  for (std::size_t k = 0; k < rows.t.size(); ++k) {
    const Values& value = rows.values[k];
    out += TimeNum(rows.t[k]);
    for (double v : value) out += ' ' + Num(v);
    for (double s : rows.sds[k]) out += ' ' + Num(s);
    series->values.push_back(value);
    series->sds.push_back(rows.sds[k]);
    if (truth != nullptr) {
      Values difference(value.size());
      for (std::size_t c = 0; c < value.size(); ++c) {
        difference[c] = value[c] - truth->values[k][c];
        out += ' ' + Num(difference[c]);
      }
      series->errors.push_back(std::move(difference));
    }
    out += '\n';
  }
  return out;
}

// Polylines free end 1 - contact 1 - joint - contact 2 - free end 2, one
// gnuplot data block per snapshot, then the three marked points. Extends
// the bounding box [min x, max x, min y, max y].
// A point of a snapshot, onto `out`; extends `box` [min x, max x, min y,
// max y].
void AddPoint(const Eigen::Vector2d& p, std::string* out, std::array<double, 4>* box) {
  *out += Num(p(0)) + ' ' + Num(p(1)) + '\n';
  if (std::isfinite(p(0)) && std::isfinite(p(1))) {
    (*box)[0] = std::min((*box)[0], p(0));
    (*box)[1] = std::max((*box)[1], p(0));
    (*box)[2] = std::min((*box)[2], p(1));
    (*box)[3] = std::max((*box)[3], p(1));
  }
}

std::string SnapshotData(const StateTrajectory& trajectory, const std::vector<std::size_t>& rows,
                         const Model& model, std::array<double, 4>* box) {
  std::string out;
  auto add = [&](const Eigen::Vector2d& p) { AddPoint(p, &out, box); };
  for (std::size_t k : rows) {
    const StateRow& row = trajectory.rows[k];
    const ObjectPose pose = ComputeObjectPose(
        row.value[StateColumn::kTheta1], row.value[StateColumn::kTheta2],
        row.value[StateColumn::kL1], row.value[StateColumn::kL2], model.arm_radius,
        ArmOffset(row, model.arm_radius), model.link_lengths);
    for (const Eigen::Vector2d& p :
         {pose.free_end1, pose.contact1, pose.joint, pose.contact2, pose.free_end2}) {
      add(p);
    }
    out += "\n\n";
    for (const Eigen::Vector2d& p : {pose.contact1, pose.joint, pose.contact2}) add(p);
    out += "\n\n";
  }
  return out;
}

// An object of N links at one state file row: every link's angle (eq. 3
// of chain_geometry.h from its contact, a hanging link's from its column),
// the joints as the row gives them, the free ends and contact points on
// the links through them (eqs. 1, 2) and each arm's centre beneath its
// contact (the arms may move; the state file does not carry them).
struct ChainPose {
  std::vector<Eigen::Vector2d> joints, contacts, centres;
  Eigen::Vector2d free_end_first, free_end_last;
};

ChainPose ChainPoseAt(const internal::ChainGeometry& geometry, const StateLayout& layout,
                      const std::vector<double>& v) {
  const int n = geometry.links(), m = geometry.contact_count();
  std::vector<double> theta(m), hanging(layout.hanging_links().size()), phi(n);
  for (int k = 0; k < m; ++k) theta[k] = v[layout.theta_column(k)];
  for (std::size_t i = 0; i < hanging.size(); ++i) {
    hanging[i] = v[layout.hanging_angle_column(static_cast<int>(i))];
  }
  internal::LinkAnglesInto(geometry, theta.data(), hanging.data(), phi.data());
  ChainPose pose;
  for (int j = 0; j + 1 < n; ++j) {
    pose.joints.emplace_back(v[layout.joint_x_column(j)], v[layout.joint_y_column(j)]);
  }
  const auto e = [&](int link) { return internal::Normal(phi[link]); };
  pose.free_end_first = pose.joints.front() - geometry.link_lengths_m[0] * e(0);
  pose.free_end_last = pose.joints.back() + geometry.link_lengths_m[n - 1] * e(n - 1);
  for (int k = 0; k < m; ++k) {
    const internal::ChainContact& contact = geometry.contacts[k];
    const Eigen::Vector2d s = pose.joints[internal::ReferenceJoint(geometry, k)] -
                              v[layout.l_column(k)] * internal::ContactDirection(contact, theta[k]);
    pose.contacts.push_back(s);
    pose.centres.push_back(s - contact.radius_m * internal::Normal(theta[k]));
  }
  return pose;
}

// As SnapshotData, for an object of N links: the polyline free end, joints,
// free end; then the contacts and joints marked.
std::string ChainSnapshotData(const internal::ChainGeometry& geometry,
                              const ChainStateTrajectory& trajectory,
                              const std::vector<std::size_t>& rows, std::array<double, 4>* box) {
  std::string out;
  for (std::size_t k : rows) {
    const ChainPose pose = ChainPoseAt(geometry, trajectory.layout, trajectory.value[k]);
    AddPoint(pose.free_end_first, &out, box);
    for (const Eigen::Vector2d& p : pose.joints) AddPoint(p, &out, box);
    AddPoint(pose.free_end_last, &out, box);
    out += "\n\n";
    for (const Eigen::Vector2d& p : pose.contacts) AddPoint(p, &out, box);
    for (const Eigen::Vector2d& p : pose.joints) AddPoint(p, &out, box);
    out += "\n\n";
  }
  return out;
}

std::string Range(const char* axis, double low, double high) {
  return std::string("set ") + axis + "range [" + Num(low) + ":" + Num(high) + "]\n";
}

// How a time panel (data column `column`) is scaled: the y range, and which
// estimates are far off and how far (their 99th-percentile |error|).
struct PanelScale {
  double low = 0.0, high = 0.0;
  std::vector<bool> far;
  std::vector<double> reach;
};

// The truth's values in a panel: their extent (low > high if none is
// finite), and the span the panel's floors scale with.
struct TruthExtent {
  const Series* series = nullptr;
  double low = std::numeric_limits<double>::infinity();
  double high = -std::numeric_limits<double>::infinity();
  double span = 0.0;
};

TruthExtent FindTruthExtent(const std::vector<Series>& series, int c) {
  TruthExtent truth;
  for (const Series& s : series) {
    if (s.is_truth) truth.series = &s;
  }
  if (truth.series != nullptr) {
    for (const Values& v : truth.series->values) {
      if (!std::isfinite(v[c])) continue;
      truth.low = std::min(truth.low, v[c]);
      truth.high = std::max(truth.high, v[c]);
    }
  }
  truth.span =
      truth.high >= truth.low ? std::max(truth.high - truth.low, std::abs(truth.high)) : 0.0;
  return truth;
}

// Each estimate's reach in value column c, and which are far off.
void FindFarEstimates(const std::vector<Series>& series, int c, const TruthExtent& truth,
                      PanelScale* scale) {
  scale->far.assign(series.size(), false);
  scale->reach.assign(series.size(), std::numeric_limits<double>::quiet_NaN());
  // With a truth, each estimate's reach is its 99th-percentile |error|;
  // without one, half the spread of its central 98 % (an estimate whose
  // values scatter ten times wider than another's flattens it just as well).
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < series.size(); ++i) {
    if (series[i].is_truth) continue;
    std::vector<double> e;
    if (truth.series != nullptr) {
      for (const Values& v : series[i].errors) e.push_back(std::abs(v[c]));
      scale->reach[i] = Quantile(e, kReach);
    } else {
      for (const Values& v : series[i].values) e.push_back(v[c]);
      scale->reach[i] = 0.5 * (Quantile(e, kReach) - Quantile(e, 1.0 - kReach));
    }
    if (std::isfinite(scale->reach[i])) best = std::min(best, scale->reach[i]);
  }
  if (std::isfinite(best)) {
    const double floor = std::max(1e-3 * truth.span, 1e-12);
    for (std::size_t i = 0; i < series.size(); ++i) {
      if (series[i].is_truth) continue;
      scale->far[i] = !(scale->reach[i] <= kFarRatio * std::max(best, floor));
    }
  }
}

// The range covers the near estimates' values or errors with their bands
// (and the truth's values).
void SetPanelRange(const std::vector<Series>& series, int c, bool error, const TruthExtent& truth,
                   PanelScale* scale) {
  // Each near estimate's own 1st and 99th percentiles (pooled ones would
  // let one estimate's wide band be outvoted by another's narrow one).
  std::vector<double> lows, highs;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const Series& s = series[i];
    if (s.is_truth || scale->far[i]) continue;
    const std::vector<Values>& v = error ? s.errors : s.values;
    std::vector<double> low_edge, high_edge;
    for (std::size_t k = 0; k < v.size(); ++k) {
      const double band = 2.0 * s.sds[k][c];
      if (error) {
        high_edge.push_back(std::abs(v[k][c]) + band);
      } else {
        low_edge.push_back(v[k][c] - band);
        high_edge.push_back(v[k][c] + band);
      }
    }
    if (!low_edge.empty()) lows.push_back(Quantile(low_edge, 1.0 - kBandShare));
    if (!high_edge.empty()) highs.push_back(Quantile(high_edge, kBandShare));
  }
  double low, high;
  if (error) {
    high = Quantile(highs, 1.0);
    if (!std::isfinite(high) || high <= 0.0) high = std::max(1e-3 * truth.span, 1e-9);
    low = -high;
  } else {
    low = Quantile(lows, 0.0);
    high = Quantile(highs, 1.0);
    if (truth.series != nullptr && truth.high >= truth.low) {
      low = std::isfinite(low) ? std::min(low, truth.low) : truth.low;
      high = std::isfinite(high) ? std::max(high, truth.high) : truth.high;
    }
    if (!std::isfinite(low) || !std::isfinite(high)) {
      low = -1.0;
      high = 1.0;
    }
  }
  const double margin = std::max(0.08 * (high - low), 1e-6 * std::max(1.0, std::abs(high)));
  scale->low = low - margin;
  scale->high = high + margin;
}

PanelScale ScalePanel(const std::vector<Series>& series, int column, bool error) {
  const int c = column - 2;
  const TruthExtent truth = FindTruthExtent(series, c);
  PanelScale scale;
  FindFarEstimates(series, c, truth, &scale);
  SetPanelRange(series, c, error, truth, &scale);
  // An estimate far worse than the best whose errors still fit the panel
  // flattens nothing: it is drawn like the others.
  bool readmitted = false;
  for (std::size_t i = 0; i < series.size(); ++i) {
    if (scale.far[i] && scale.reach[i] <= 0.5 * (scale.high - scale.low)) {
      scale.far[i] = false;
      readmitted = true;
    }
  }
  if (readmitted) SetPanelRange(series, c, error, truth, &scale);
  return scale;
}

// The order in which estimates are drawn: the worst (largest reach) first,
// so the best lie on top; series without a reach keep their order.
std::vector<std::size_t> DrawOrder(const std::vector<double>& reach) {
  std::vector<std::size_t> order(reach.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const double ra = std::isfinite(reach[a]) ? reach[a] : -1.0;
    const double rb = std::isfinite(reach[b]) ? reach[b] : -1.0;
    return ra > rb;
  });
  return order;
}

// One panel: the value (or, with `error`, each estimate's error) of data
// column `column` over time, with +-2 sigma bands; estimates far off are
// drawn first, without bands, and noted.
std::string TimePanel(const std::vector<Series>& series, int width, int column,
                      const std::string& title, const std::string& ylabel,
                      const std::string& unit, bool error) {
  const PanelScale scale = ScalePanel(series, column, error);
  std::ostringstream plot;
  plot << "set title " << Quote(title) << "\nset ylabel " << Quote(ylabel) << "\n"
       << Range("y", scale.low, scale.high);
  int note = 0;
  for (std::size_t i = 0; i < series.size(); ++i) {
    if (!scale.far[i] || series[i].is_truth) continue;
    ++note;
    const std::string how = !series[i].errors.empty()
                                ? "99 % of |error| < " + Short(scale.reach[i])
                                : "its central 98 % spans " + Short(2 * scale.reach[i]);
    plot << "set label " << note << " "
         << Quote(series[i].label + ": off scale, " + how + " " + unit)
         << " at graph 0.99," << 0.93 - 0.1 * (note - 1) << " right front noenhanced boxed tc rgb "
         << Quote(series[i].colour) << "\n";
  }
  const int value_column = error ? column + 2 * width : column;
  const int std_column = column + width;
  std::vector<std::string> items;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const Series& s = series[i];
    if (s.is_truth || !s.has_std || scale.far[i]) continue;
    std::ostringstream band;
    band << Quote(s.file) << " using 1:($" << value_column << "-2*$" << std_column << "):($"
         << value_column << "+2*$" << std_column << ") with filledcurves fc rgb "
         << Quote(s.colour) << " fs transparent solid 0.18 noborder notitle";
    items.push_back(band.str());
  }
  // Far-off estimates beneath, half transparent (gnuplot's #AARRGGBB).
  for (std::size_t i = 0; i < series.size(); ++i) {
    if (!scale.far[i] || series[i].is_truth) continue;
    items.push_back(Quote(series[i].file) + " using 1:" + std::to_string(value_column) +
                    " with lines lw 1 lc rgb " + Quote("#80" + series[i].colour.substr(1)) +
                    " notitle");
  }
  if (error) items.push_back("0 with lines lc rgb \"#000000\" dt 3 notitle");
  // The truth first; each estimate over the worse ones.
  std::vector<std::size_t> order = DrawOrder(scale.reach);
  std::stable_partition(order.begin(), order.end(),
                        [&](std::size_t i) { return series[i].is_truth; });
  for (std::size_t i : order) {
    const Series& s = series[i];
    if ((error && s.is_truth) || scale.far[i]) continue;
    items.push_back(Quote(s.file) + " using 1:" + std::to_string(value_column) + " with lines lw " +
                    (s.is_truth ? "2.5" : "1.5") + " lc rgb " + Quote(s.colour) + " notitle");
  }
  plot << "plot ";
  for (std::size_t i = 0; i < items.size(); ++i) plot << (i ? ", \\\n     " : "") << items[i];
  plot << "\n";
  for (int n = 1; n <= note; ++n) plot << "unset label " << n << "\n";
  return plot.str();
}

struct Quantity {
  int column;  // link or contact 1's; the next's is the next
  const char* name;
  const char* unit;
};

struct Figure {
  std::string name, commands;
  int width = 0, height = 0;
};

// Panels of `rows` quantities, link or contact 1 left, under one key on a
// line of its own beneath the title.
Figure TimeFigure(const std::string& name, const std::vector<Series>& series,
                  const DataColumns& columns, const std::vector<Quantity>& rows, bool error,
                  const std::string& title, const PlotOptions& options) {
  Figure figure{name, "", options.width_px, options.height_px};
  const internal::PanelGrid grid(rows.size(), options.height_px, columns.panels);
  std::ostringstream out;
  out << "set multiplot title " << Quote(title) << "\n";
  for (std::size_t r = 0; r < rows.size(); ++r) {
    // Time runs along every panel; the bottom row says so.
    out << (r + 1 == rows.size() ? "set xlabel \"t (s)\"\n" : "unset xlabel\n");
    for (int link = 0; link < columns.panels; ++link) {
      out << grid.Margins(r, link);
      const std::string what =
          std::string(rows[r].name) + ", " + columns.panel + " " + std::to_string(link + 1);
      out << TimePanel(series, columns.width, rows[r].column + link,
                       error ? "error of " + what : what,
                       std::string(error ? "error (" : "") + rows[r].unit + (error ? ")" : ""),
                       rows[r].unit, error);
    }
  }
  // The key's entries in the series' order.
  out << grid.KeyPlot();
  bool first = true;
  for (const Series& s : series) {
    if (error && s.is_truth) continue;
    out << (first ? "" : ", ") << "NaN with lines lw " << (s.is_truth ? "2.5" : "1.5")
        << " lc rgb " << Quote(s.colour) << " title "
        << Quote(s.label + (s.has_std ? " (±2σ)" : ""));
    first = false;
  }
  out << "\nunset multiplot\n";
  figure.commands = out.str();
  return figure;
}

// A figure drawn to scale (x and y in the same unit): the canvas takes the
// data's proportions, so the plot fills it.
void FitCanvas(double dx, double dy, const PlotOptions& options, Figure* figure) {
  const double plot_width = options.width_px - 120.0;
  const double height = plot_width * dy / std::max(dx, 1e-12) + 170.0;
  figure->width = options.width_px;
  figure->height = static_cast<int>(std::lround(
      std::clamp(height, 0.4 * options.width_px, 1.25 * options.width_px)));
}

// Each file WriteFigures hands to gnuplot, by name.
using Files = std::vector<std::pair<std::string, std::string>>;

// The figures drawn: those of the states where there are any (a truth or
// an estimate), the errors where there are both, the contacts with forces.
std::vector<std::string> FigureNames(bool has_truth, std::size_t estimates, bool contacts) {
  std::vector<std::string> names;
  if (has_truth || estimates > 0) names = {"links", "velocities", "joint_path", "snapshots"};
  if (has_truth && estimates > 0) names.push_back("errors");
  if (contacts) names.push_back("contacts");
  return names;
}

std::vector<std::string> DataNames(bool has_truth, std::size_t estimates,
                                   const ContactPlotInputs& contacts) {
  std::vector<std::string> names;
  if (has_truth) names.push_back("truth.dat");
  for (std::size_t i = 0; i < estimates; ++i) names.push_back("estimate" + std::to_string(i) + ".dat");
  if (has_truth || estimates > 0) {
    names.push_back("snapshots_reference.dat");
    if (has_truth && estimates > 0) names.push_back("snapshots_estimate.dat");
    names.push_back("time_marks.dat");
  }
  for (const std::string& name : internal::ContactDataNames(contacts, has_truth, estimates > 0)) {
    names.push_back(name);
  }
  return names;
}

// Runs gnuplot on `script` in `directory`, its output into gnuplot.log there.
bool RunGnuplot(const std::string& gnuplot, const std::string& directory,
                const std::string& script, std::string* error) {
  const std::string log_path = directory + "/gnuplot.log";
  std::vector<char> program(gnuplot.begin(), gnuplot.end()), name(script.begin(), script.end());
  program.push_back('\0');
  name.push_back('\0');
  char* const argv[] = {program.data(), name.data(), nullptr};
  const pid_t pid = ::fork();
  if (pid < 0) {
    *error = "cannot start gnuplot: fork failed";
    return false;
  }
  if (pid == 0) {
    const int log = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int null = ::open("/dev/null", O_RDONLY);
    if (log < 0 || null < 0 || ::chdir(directory.c_str()) != 0) ::_exit(126);
    ::dup2(null, 0);
    ::dup2(log, 1);
    ::dup2(log, 2);
    ::execvp(argv[0], argv);
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      *error = "gnuplot: cannot wait for it";
      return false;
    }
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return true;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    *error = "gnuplot failed: '" + gnuplot + "' not found; install Debian's gnuplot-nox";
    return false;
  }
  std::ifstream log(log_path);
  std::stringstream text;
  text << log.rdbuf();
  *error = "gnuplot failed (" +
           (WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                              : std::string("killed by a signal")) +
           "): " + text.str();
  return false;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// Every estimate must have the truth's rows: the same count at the same times.
bool CheckRowsMatchTruth(const std::vector<double>& truth_t, const std::string& label,
                         const std::vector<double>& t, std::string* error) {
  if (t.size() != truth_t.size()) {
    *error = "estimate '" + label + "' has " + std::to_string(t.size()) + " rows, the truth " +
             std::to_string(truth_t.size()) + "; they must match row for row";
    return false;
  }
  for (std::size_t k = 0; k < truth_t.size(); ++k) {
    if (!(std::abs(t[k] - truth_t[k]) <= 1e-9)) {
      *error = "estimate '" + label + "' data row " + std::to_string(k + 1) + " is at t = " +
               TimeNum(t[k]) + " s, the truth at t = " + TimeNum(truth_t[k]) + " s";
      return false;
    }
  }
  return true;
}

// The truth (if any), then each estimate (its label, rows and whether it
// has std), each with its data file in `files`.
struct Curve {
  std::string label;
  PlottedRows rows;
  bool has_std = false;
};

std::vector<Series> GatherSeries(const PlottedRows* truth, const std::vector<Curve>& estimates,
                                 Files* files) {
  std::vector<Series> series;
  if (truth != nullptr) {
    series.push_back({"truth.dat", "truth", "#000000", true, false, {}, {}, {}});
    files->emplace_back("truth.dat", SeriesData(*truth, nullptr, &series.back()));
  }
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const std::string name = "estimate" + std::to_string(i) + ".dat";
    series.push_back({name, estimates[i].label, Colour(i), false, estimates[i].has_std, {}, {}, {}});
    files->emplace_back(name, SeriesData(estimates[i].rows, truth, &series.back()));
  }
  return series;
}

// Snapshots at evenly spaced rows of `count`; the joint path marks the same
// times.
std::vector<std::size_t> SnapshotRows(std::size_t count, int snapshots) {
  std::vector<std::size_t> rows;
  const int shots = std::max(snapshots, 2);
  for (int i = 0; i < shots; ++i) {
    rows.push_back(static_cast<std::size_t>(std::lround(
        static_cast<double>(i) * static_cast<double>(count - 1) / (shots - 1))));
  }
  return rows;
}

std::string SnapshotTime(double t) {
  char label[48];
  std::snprintf(label, sizeof(label), "%.2f s", t);
  return label;
}

// An arm drawn in the snapshots: its centre and radius.
struct ArmCircle {
  Eigen::Vector2d centre;
  double radius_m;
};

// What the state figures draw, for either object: the series, where their
// columns are, and the snapshots' rows, configurations' bounding box
// [min x, max x, min y, max y], arms and title.
struct StateScene {
  std::vector<Series> series;
  DataColumns columns;
  bool has_truth = false;
  bool with_errors = false;  // a truth and an estimate: the first estimate dashed
  std::vector<double> reference_t;
  std::vector<std::size_t> snapshot_rows;
  std::array<double, 4> box = {std::numeric_limits<double>::infinity(),
                               -std::numeric_limits<double>::infinity(),
                               std::numeric_limits<double>::infinity(),
                               -std::numeric_limits<double>::infinity()};
  std::vector<ArmCircle> arms;
  std::string title;
};

// The joint path's time marks: joints[0] of the reference (the truth, else
// the first estimate) at the snapshot rows.
std::string TimeMarks(const StateScene& scene) {
  const Series& reference = scene.series.front();
  const DataColumns::Joint& joint = scene.columns.joints.front();
  std::string marks;
  for (std::size_t k : scene.snapshot_rows) {
    marks += Num(reference.values[k][joint.x - 2]) + ' ' + Num(reference.values[k][joint.y - 2]) +
             " \"" + SnapshotTime(scene.reference_t[k]) + "\"\n";
  }
  return marks;
}

// The configurations' title: the reference's, the first estimate dashed.
std::string SceneTitle(bool has_truth, bool with_errors, const std::string& first_label) {
  return std::string("Configurations (") + (has_truth ? "truth" : first_label) +
         (with_errors ? "; " + first_label + " dashed" : "") + ")";
}

// Each arm once, where it is at each snapshot (arms may move).
void AddArm(const Eigen::Vector2d& centre, double radius_m, std::vector<ArmCircle>* arms) {
  bool known = false;
  for (const ArmCircle& a : *arms) {
    known = known || ((a.centre - centre).norm() < 1e-6 && a.radius_m == radius_m);
  }
  if (!known && centre.allFinite()) arms->push_back({centre, radius_m});
}

// The paper's object: both arms, the right one's centre the origin, the
// left one's from eq. 8 at each snapshot.
StateScene TwoLinkScene(const Model& model, const StateTrajectory* truth,
                        const std::vector<PlotSeries>& estimates, const PlotOptions& options,
                        Files* files) {
  StateScene scene;
  const StateTrajectory& reference = truth != nullptr ? *truth : estimates.front().trajectory;
  scene.has_truth = truth != nullptr;
  scene.with_errors = truth != nullptr && !estimates.empty();
  // Every roll from one origin: the reference's first row.
  const StateRow& origin = reference.rows.front();
  const double r_a = model.arm_radius;
  PlottedRows truth_rows;
  if (truth != nullptr) truth_rows = TwoLinkRows(*truth, origin, r_a);
  std::vector<Curve> curves;
  for (const PlotSeries& e : estimates) {
    curves.push_back({e.label, TwoLinkRows(e.trajectory, origin, r_a), e.trajectory.has_std});
  }
  scene.series = GatherSeries(truth != nullptr ? &truth_rows : nullptr, curves, files);
  for (const StateRow& row : reference.rows) scene.reference_t.push_back(row.t);
  scene.snapshot_rows = SnapshotRows(reference.rows.size(), options.snapshots);
  files->emplace_back("snapshots_reference.dat",
                      SnapshotData(reference, scene.snapshot_rows, model, &scene.box));
  if (scene.with_errors) {
    files->emplace_back("snapshots_estimate.dat", SnapshotData(estimates.front().trajectory,
                                                               scene.snapshot_rows, model,
                                                               &scene.box));
  }
  files->emplace_back("time_marks.dat", TimeMarks(scene));
  scene.arms.push_back({Eigen::Vector2d(0.0, 0.0), r_a});
  for (std::size_t k : scene.snapshot_rows) AddArm(ArmOffset(reference.rows[k], r_a), r_a, &scene.arms);
  scene.title = SceneTitle(scene.has_truth, scene.with_errors,
                           estimates.empty() ? "" : estimates.front().label);
  return scene;
}

// An object of N links on M arms: the time figures' panels per contact,
// every joint's path, every link and arm in the snapshots.
StateScene ChainScene(const Model& model, const ChainStateTrajectory* truth,
                      const std::vector<ChainPlotSeries>& estimates, const PlotOptions& options,
                      Files* files) {
  const internal::ChainGeometry geometry = internal::ChainGeometryOfModel(model);
  const ChainStateTrajectory& reference =
      truth != nullptr ? *truth : estimates.front().trajectory;
  const StateLayout& layout = reference.layout;
  StateScene scene;
  scene.has_truth = truth != nullptr;
  scene.with_errors = truth != nullptr && !estimates.empty();
  DataColumns& columns = scene.columns;
  columns.width = layout.columns();
  columns.panels = layout.contacts();
  columns.panel = "contact";
  columns.roll = 2 + layout.theta_column(0);
  columns.l = 2 + layout.l_column(0);
  columns.d = 2 + layout.d_column(0);
  columns.roll_rate = 2 + layout.theta_dot_column(0);
  columns.l_dot = 2 + layout.l_dot_column(0);
  columns.d_dot = 2 + layout.d_dot_column(0);
  columns.roll_name = "roll r Δθ";
  columns.roll_rate_name = "roll velocity r dθ/dt";
  // Contact 1's joint (the paper's joint 3) first: it carries the times.
  const int marked = internal::ReferenceJoint(geometry, 0);
  columns.joints.clear();
  for (int j = -1; j + 1 < layout.links(); ++j) {
    const int joint = j < 0 ? marked : j;
    if (j >= 0 && j == marked) continue;
    columns.joints.push_back({2 + layout.joint_x_column(joint), 2 + layout.joint_y_column(joint),
                              std::to_string(joint + 1)});
  }
  std::vector<double> origin(layout.contacts()), radii(layout.contacts());
  for (int k = 0; k < layout.contacts(); ++k) {
    origin[k] = reference.value.front()[layout.theta_column(k)];
    radii[k] = geometry.contacts[k].radius_m;
  }
  PlottedRows truth_rows;
  if (truth != nullptr) truth_rows = ChainRows(*truth, origin, radii);
  std::vector<Curve> curves;
  for (const ChainPlotSeries& e : estimates) {
    curves.push_back({e.label, ChainRows(e.trajectory, origin, radii), e.trajectory.has_std});
  }
  scene.series = GatherSeries(truth != nullptr ? &truth_rows : nullptr, curves, files);
  scene.reference_t = reference.t;
  scene.snapshot_rows = SnapshotRows(reference.t.size(), options.snapshots);
  files->emplace_back("snapshots_reference.dat",
                      ChainSnapshotData(geometry, reference, scene.snapshot_rows, &scene.box));
  if (scene.with_errors) {
    files->emplace_back("snapshots_estimate.dat",
                        ChainSnapshotData(geometry, estimates.front().trajectory,
                                          scene.snapshot_rows, &scene.box));
  }
  files->emplace_back("time_marks.dat", TimeMarks(scene));
  // The arms where the truth has them at each snapshot (arms may move);
  // without a truth, at the model's offsets: an estimate that meets its
  // contacts' closures only in the least-squares sense (three arms, direct)
  // would scatter copies of each arm.
  for (std::size_t row : scene.snapshot_rows) {
    const ChainPose pose = ChainPoseAt(geometry, layout, reference.value[row]);
    for (int k = 0; k < layout.contacts(); ++k) {
      const internal::ChainContact& contact = geometry.contacts[k];
      AddArm(truth != nullptr ? pose.centres[k] : contact.centre_m, contact.radius_m, &scene.arms);
    }
  }
  scene.title = SceneTitle(scene.has_truth, scene.with_errors,
                           estimates.empty() ? "" : estimates.front().label);
  return scene;
}

// The joint path's frame [x0, x1] x [y0, y1]: the truth's extent, else the
// central 98 % of the estimates', padded.
struct Frame {
  double x0, x1, y0, y1;
};

Frame JointPathFrame(const std::vector<Series>& series, const DataColumns& columns,
                     bool has_truth) {
  std::vector<double> xs, ys;
  for (const Series& s : series) {
    if (has_truth && !s.is_truth) continue;
    for (const DataColumns::Joint& joint : columns.joints) {
      for (const Values& v : s.values) {
        xs.push_back(v[joint.x - 2]);
        ys.push_back(v[joint.y - 2]);
      }
    }
  }
  const double q = has_truth ? 0.0 : 0.01;
  Frame frame{Quantile(xs, q), Quantile(xs, 1.0 - q), Quantile(ys, q), Quantile(ys, 1.0 - q)};
  const double pad = 0.08 * std::max({frame.x1 - frame.x0, frame.y1 - frame.y0, 1e-6});
  frame.x0 -= pad, frame.x1 += pad, frame.y0 -= pad, frame.y1 += pad;
  return frame;
}

bool LeavesFrame(const Series& s, const DataColumns& columns, const Frame& frame) {
  bool clipped = false;
  for (const DataColumns::Joint& joint : columns.joints) {
    for (const Values& v : s.values) {
      const double x = v[joint.x - 2], y = v[joint.y - 2];
      clipped = clipped || x < frame.x0 || x > frame.x1 || y < frame.y0 || y > frame.y1;
    }
  }
  return clipped;
}

// The joint paths' curves, far-off estimates (by their 99th-percentile
// distance from the truth, over every joint) beneath the others, then the
// time marks.
std::vector<std::string> JointPathCurves(const std::vector<Series>& series,
                                         const DataColumns& columns) {
  std::vector<double> reach(series.size(), std::numeric_limits<double>::quiet_NaN());
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < series.size(); ++i) {
    if (series[i].errors.empty()) continue;
    std::vector<double> d;
    for (const DataColumns::Joint& joint : columns.joints) {
      for (const Values& e : series[i].errors) d.push_back(std::hypot(e[joint.x - 2], e[joint.y - 2]));
    }
    reach[i] = Quantile(d, kReach);
    if (std::isfinite(reach[i])) best = std::min(best, reach[i]);
  }
  std::vector<std::string> far_items, near_items;
  std::vector<std::size_t> order = DrawOrder(reach);
  std::stable_partition(order.begin(), order.end(),
                        [&](std::size_t i) { return series[i].is_truth; });
  for (std::size_t i : order) {
    const Series& s = series[i];
    const bool far = std::isfinite(best) && !s.is_truth &&
                     !(reach[i] <= kFarRatio * std::max(best, 1e-12));
    for (const DataColumns::Joint& joint : columns.joints) {
      const std::string item = Quote(s.file) + " using " + std::to_string(joint.x) + ":" +
                               std::to_string(joint.y) + " with lines lw " +
                               (s.is_truth ? "2.5" : far ? "1" : "1.5") + " lc rgb " +
                               Quote(far ? "#80" + s.colour.substr(1) : s.colour) + " notitle";
      (far ? far_items : near_items).push_back(item);
    }
  }
  std::vector<std::string> items = far_items;
  items.insert(items.end(), near_items.begin(), near_items.end());
  items.push_back(
      "\"time_marks.dat\" using 1:2:3 with labels point pt 7 ps 1.2 lc rgb \"#000000\" "
      "offset char 0.7,0.7 left boxed font \",9\" notitle");
  return items;
}

Figure JointPathFigure(const std::vector<Series>& series, const DataColumns& columns,
                       bool has_truth, const PlotOptions& options) {
  const Frame frame = JointPathFrame(series, columns, has_truth);
  std::vector<std::string> items = JointPathCurves(series, columns);
  // The key in the series' order; a series leaving the frame says so.
  for (const Series& s : series) {
    items.push_back(std::string("NaN with lines lw ") + (s.is_truth ? "2.5" : "1.5") +
                    " lc rgb " + Quote(s.colour) + " title " +
                    Quote(s.label + (LeavesFrame(s, columns, frame) ? " (partly off scale)" : "")));
  }
  std::ostringstream path;
  if (columns.joints.size() == 1) {
    const std::string& name = columns.joints.front().name;
    path << "set title \"Path of joint " << name << "\"\nset xlabel \"p" << name
         << "x (m)\"\nset ylabel \"p" << name << "y (m)\"\n";
  } else {
    // Each path named where the reference's starts.
    path << "set title \"Paths of the joints (times on joint " << columns.joints.front().name
         << ")\"\nset xlabel \"x (m)\"\nset ylabel \"y (m)\"\n";
    const Series& reference = series.front();
    for (std::size_t j = 0; j < columns.joints.size(); ++j) {
      const DataColumns::Joint& joint = columns.joints[j];
      path << "set label " << j + 1 << " " << Quote("joint " + joint.name) << " at "
           << Num(reference.values.front()[joint.x - 2]) << ","
           << Num(reference.values.front()[joint.y - 2])
           << " offset char -0.7,-0.9 right front noenhanced font \",9\"\n";
    }
  }
  path << "set size ratio -1\n" << Range("x", frame.x0, frame.x1) << Range("y", frame.y0, frame.y1)
       << "set key outside below center horizontal noenhanced\nplot ";
  for (std::size_t i = 0; i < items.size(); ++i) path << (i ? ", \\\n     " : "") << items[i];
  path << "\nset size noratio\n";
  if (columns.joints.size() > 1) path << "unset label\n";
  Figure figure{"joint_path", path.str(), 0, 0};
  FitCanvas(frame.x1 - frame.x0, frame.y1 - frame.y0, options, &figure);
  return figure;
}

// The configurations at the snapshot rows, the arms part of the scene; with
// errors, the first estimate's dashed over the reference's.
Figure SnapshotsFigure(const StateScene& scene, const PlotOptions& options) {
  std::array<double, 4> box = scene.box;
  for (const ArmCircle& arm : scene.arms) {
    box[0] = std::min(box[0], arm.centre(0) - arm.radius_m);
    box[1] = std::max(box[1], arm.centre(0) + arm.radius_m);
    box[2] = std::min(box[2], arm.centre(1) - arm.radius_m);
    box[3] = std::max(box[3], arm.centre(1) + arm.radius_m);
  }
  const double pad = 0.03 * std::max(box[1] - box[0], box[3] - box[2]);
  std::ostringstream snap;
  snap << "set title " << Quote(scene.title)
       << " noenhanced\nset xlabel \"x (m)\"\nset ylabel \"y (m)\"\nset size ratio -1\n"
       << Range("x", box[0] - pad, box[1] + pad) << Range("y", box[2] - pad, box[3] + pad)
       << "set key outside below center horizontal\n";
  int object = 1;
  for (const ArmCircle& arm : scene.arms) {
    snap << "set object " << object++ << " circle at " << Num(arm.centre(0)) << ","
         << Num(arm.centre(1)) << " size " << Num(arm.radius_m)
         << " fs empty border lc rgb \"#808080\" lw 1.5 back\n";
  }
  snap << "plot ";
  const std::vector<std::size_t>& rows = scene.snapshot_rows;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string colour = kSnapshotColours[i % 7];
    snap << (i ? ", \\\n     " : "") << "\"snapshots_reference.dat\" index " << 2 * i
         << " with lines lw 2 lc rgb " << Quote(colour) << " title "
         << Quote("t = " + SnapshotTime(scene.reference_t[rows[i]]))
         << ", \"snapshots_reference.dat\" index " << 2 * i + 1
         << " with points pt 7 ps 0.9 lc rgb " << Quote(colour) << " notitle";
    if (scene.with_errors) {
      snap << ", \"snapshots_estimate.dat\" index " << 2 * i << " with lines lw 1.2 dt 2 lc rgb "
           << Quote(colour) << " notitle";
    }
  }
  snap << "\nunset object\nset size noratio\n";
  Figure figure{"snapshots", snap.str(), 0, 0};
  FitCanvas(box[1] - box[0] + 2 * pad, box[3] - box[2] + 2 * pad, options, &figure);
  return figure;
}

// One script, both terminals, every name relative to its directory;
// `outputs` gets the files it draws.
std::string FigureScript(const std::vector<Figure>& figures, std::vector<std::string>* outputs) {
  std::ostringstream script;
  script << "# cradle plot: the figures' gnuplot script; `gnuplot figures.gp` in this\n"
            "# directory redraws them from the .dat files beside it.\n"
            "set encoding utf8\n";
  const std::string defaults = "set grid\nset border lw 1\nset style textbox opaque noborder\n";
  for (const Figure& figure : figures) {
    for (const char* extension : {"png", "svg"}) {
      const bool png = std::string(extension) == "png";
      const std::string output = figure.name + "." + extension;
      script << "\nset terminal " << (png ? "pngcairo" : "svg") << " size " << figure.width << ","
             << figure.height << " font \"DejaVu Sans,10\"" << (png ? "" : " dynamic")
             << "\nset output " << Quote(output) << "\n" << defaults
             << figure.commands << "unset output\nreset\n";
      outputs->push_back(output);
    }
  }
  return script.str();
}

bool CreateDirectories(const std::vector<std::string>& dirs, std::string* error) {
  std::error_code ec;
  for (const std::string& dir : dirs) {
    if (dir.empty()) continue;
    fs::create_directories(dir, ec);
    if (ec) {
      *error = dir + ": cannot create directory: " + ec.message();
      return false;
    }
  }
  return true;
}

// Writes `files` into a working directory in out_dir (removed when done),
// runs gnuplot on figures.gp there and reads back the `outputs` it drew.
bool DrawFigures(const Files& files, const std::vector<std::string>& outputs,
                 const std::string& out_dir, const std::string& gnuplot,
                 std::vector<std::string>* drawn, std::string* error) {
  std::string pattern = (fs::path(out_dir) / ".cradle-plot-XXXXXX").string();
  if (::mkdtemp(&pattern[0]) == nullptr) {
    *error = out_dir + ": cannot create a working directory: " + std::strerror(errno);
    return false;
  }
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ignored;
      fs::remove_all(dir, ignored);
    }
  } cleanup{pattern};
  for (const auto& [name, contents] : files) {
    std::ofstream out(fs::path(pattern) / name, std::ios::binary);
    out << contents;
    out.close();
    if (!out) {
      *error = (fs::path(pattern) / name).string() + ": cannot write plot data";
      return false;
    }
  }
  if (!RunGnuplot(gnuplot, pattern, "figures.gp", error)) return false;
  for (const std::string& output : outputs) {
    drawn->push_back(ReadBytes((fs::path(pattern) / output).string()));
    if (drawn->back().empty()) {
      *error = "gnuplot wrote no " + output;
      return false;
    }
  }
  return true;
}

// Replaces the figures in out_dir and, with a script_dir, the data there
// (in the order PlotOutputPaths lists them) and the script last, all
// together; `written` lists the figures.
bool InstallFigures(const std::vector<std::string>& outputs, std::vector<std::string> contents,
                    const Files& files, bool has_truth, std::size_t estimates,
                    const ContactPlotInputs& contacts, const std::string& out_dir,
                    const PlotOptions& options,
                    std::vector<std::string>* written, std::string* error) {
  std::vector<std::string> paths;
  for (const std::string& output : outputs) paths.push_back((fs::path(out_dir) / output).string());
  auto add_to_script_dir = [&](const std::string& name) {
    for (const auto& [file, text] : files) {
      if (file != name) continue;
      paths.push_back((fs::path(options.script_dir) / name).string());
      contents.push_back(text);
    }
  };
  if (!options.script_dir.empty()) {
    for (const std::string& name : DataNames(has_truth, estimates, contacts)) {
      add_to_script_dir(name);
    }
    add_to_script_dir("figures.gp");
  }
  if (!internal::WriteFilesAtomically(paths, contents, error)) return false;
  written->assign(paths.begin(), paths.begin() + static_cast<std::ptrdiff_t>(outputs.size()));
  return true;
}

// Something to draw, each part drawable: at least two rows of the states
// and of the forces, and every estimate on the truth's rows.
bool CheckPlotInputs(const std::vector<double>* truth_t,
                     const std::vector<std::pair<std::string, const std::vector<double>*>>& estimates,
                     const ContactPlotInputs& contacts, std::string* error) {
  if (estimates.empty() && truth_t == nullptr && contacts.forces == nullptr) {
    *error = "nothing to plot: give a truth, an estimate or a force file";
    return false;
  }
  if (truth_t != nullptr || !estimates.empty()) {
    const std::vector<double>& reference = truth_t != nullptr ? *truth_t : *estimates.front().second;
    if (reference.size() < 2) {
      *error = "a plot needs at least two rows";
      return false;
    }
    for (const auto& [label, t] : estimates) {
      if (truth_t != nullptr && !CheckRowsMatchTruth(*truth_t, label, *t, error)) return false;
    }
  }
  if (contacts.forces != nullptr && contacts.forces->rows.size() < 2) {
    *error = "the contacts figure needs at least two force rows";
    return false;
  }
  return true;
}

// The figures of the states (links, velocities, joint path, snapshots and,
// with a truth and an estimate, errors).
void AddStateFigures(const StateScene& scene, const PlotOptions& options,
                     std::vector<Figure>* figures) {
  const DataColumns& c = scene.columns;
  const std::string panel = c.panel == "link" ? "link length" : "length";
  figures->push_back(TimeFigure("links", scene.series, c,
                                {{c.roll, c.roll_name, "m"},
                                 {c.l, "length l", "m"},
                                 {c.d, "slip d", "m"}},
                                false, "Roll, " + panel + " and slip", options));
  figures->push_back(TimeFigure("velocities", scene.series, c,
                                {{c.roll_rate, c.roll_rate_name, "m/s"},
                                 {c.l_dot, "link velocity dl/dt", "m/s"},
                                 {c.d_dot, "slip velocity dd/dt", "m/s"}},
                                false, "Roll, link and slip velocities", options));
  figures->push_back(JointPathFigure(scene.series, c, scene.has_truth, options));
  figures->push_back(SnapshotsFigure(scene, options));
  if (scene.with_errors) {
    figures->push_back(TimeFigure("errors", scene.series, c,
                                  {{c.l, "l", "m"},
                                   {c.l_dot, "dl/dt", "m/s"},
                                   {c.d, "d", "m"},
                                   {c.d_dot, "dd/dt", "m/s"}},
                                  true, "Estimation errors against the truth", options));
  }
}

// The contacts figure (plot_contacts.h) and its data; its slip probability
// from the first estimate.
void AddContactFigure(const Model& model, const StateTrajectory* truth,
                      const std::vector<PlotSeries>& estimates, const ContactPlotInputs& contacts,
                      const PlotOptions& options, Files* files, std::vector<Figure>* figures) {
  const internal::ContactFigure contact = internal::MakeContactFigure(
      model, contacts, truth, estimates.empty() ? nullptr : &estimates.front(), options.height_px);
  files->insert(files->end(), contact.files.begin(), contact.files.end());
  figures->push_back(Figure{"contacts", contact.commands, options.width_px, options.height_px});
}

// The script of `figures` into `files`, gnuplot run on it, the figures
// (and with a script_dir the script and data) installed.
bool DrawAndInstall(const std::vector<Figure>& figures, Files* files, bool has_truth,
                    std::size_t estimates, const ContactPlotInputs& contacts,
                    const std::string& out_dir, const PlotOptions& options,
                    std::vector<std::string>* written, std::string* error) {
  std::vector<std::string> outputs, drawn;
  files->emplace_back("figures.gp", FigureScript(figures, &outputs));
  return CreateDirectories({out_dir, options.script_dir}, error) &&
         DrawFigures(*files, outputs, out_dir, options.gnuplot, &drawn, error) &&
         InstallFigures(outputs, std::move(drawn), *files, has_truth, estimates, contacts, out_dir,
                        options, written, error);
}

}  // namespace

std::vector<std::string> PlotOutputPaths(const std::string& out_dir, const PlotOptions& options,
                                         bool has_truth, std::size_t estimates,
                                         const ContactPlotInputs& contacts) {
  std::vector<std::string> paths;
  for (const std::string& name : FigureNames(has_truth, estimates, contacts.forces != nullptr)) {
    for (const char* extension : {".png", ".svg"}) {
      paths.push_back((fs::path(out_dir) / (name + extension)).string());
    }
  }
  if (!options.script_dir.empty()) {
    paths.push_back((fs::path(options.script_dir) / "figures.gp").string());
    for (const std::string& name : DataNames(has_truth, estimates, contacts)) {
      paths.push_back((fs::path(options.script_dir) / name).string());
    }
  }
  return paths;
}

bool WriteFigures(const Model& model, const StateTrajectory* truth,
                  const std::vector<PlotSeries>& estimates, const std::string& out_dir,
                  const PlotOptions& options, std::vector<std::string>* written,
                  std::string* error) {
  return WriteFigures(model, truth, estimates, ContactPlotInputs(), out_dir, options, written,
                      error);
}

bool WriteFigures(const Model& model, const StateTrajectory* truth,
                  const std::vector<PlotSeries>& estimates, const ContactPlotInputs& contacts,
                  const std::string& out_dir, const PlotOptions& options,
                  std::vector<std::string>* written, std::string* error) {
  written->clear();
  std::vector<double> truth_t;
  if (truth != nullptr) {
    for (const StateRow& row : truth->rows) truth_t.push_back(row.t);
  }
  std::vector<std::vector<double>> times(estimates.size());
  std::vector<std::pair<std::string, const std::vector<double>*>> timed;
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    for (const StateRow& row : estimates[i].trajectory.rows) times[i].push_back(row.t);
    timed.emplace_back(estimates[i].label, &times[i]);
  }
  if (!CheckPlotInputs(truth != nullptr ? &truth_t : nullptr, timed, contacts, error)) {
    return false;
  }
  Files files;  // the script's inputs, by name
  std::vector<Figure> figures;  // their gnuplot commands, terminal-independent
  if (truth != nullptr || !estimates.empty()) {
    AddStateFigures(TwoLinkScene(model, truth, estimates, options, &files), options, &figures);
  }
  if (contacts.forces != nullptr) {
    AddContactFigure(model, truth, estimates, contacts, options, &files, &figures);
  }
  return DrawAndInstall(figures, &files, truth != nullptr, estimates.size(), contacts, out_dir,
                        options, written, error);
}

bool WriteChainFigures(const Model& model, const ChainStateTrajectory* truth,
                       const std::vector<ChainPlotSeries>& estimates, const std::string& out_dir,
                       const PlotOptions& options, std::vector<std::string>* written,
                       std::string* error) {
  return WriteChainFigures(model, truth, estimates, ContactPlotInputs(), out_dir, options,
                           written, error);
}

bool WriteChainFigures(const Model& model, const ChainStateTrajectory* truth,
                       const std::vector<ChainPlotSeries>& estimates,
                       const ContactPlotInputs& contacts, const std::string& out_dir,
                       const PlotOptions& options, std::vector<std::string>* written,
                       std::string* error) {
  written->clear();
  std::vector<std::pair<std::string, const std::vector<double>*>> timed;
  for (const ChainPlotSeries& e : estimates) timed.emplace_back(e.label, &e.trajectory.t);
  if (!CheckPlotInputs(truth != nullptr ? &truth->t : nullptr, timed, contacts, error)) {
    return false;
  }
  // Every file must be of the model's object.
  StateLayout layout;
  if (!StateLayout::Create(model.topology(), &layout, error)) return false;
  auto same_layout = [&](const ChainStateTrajectory& t, const std::string& what) {
    if (t.layout.Header(false, false) == layout.Header(false, false)) return true;
    *error = what + " is not of the model's object (" + std::to_string(layout.links()) +
             " links on " + std::to_string(layout.contacts()) + " arms)";
    return false;
  };
  if (truth != nullptr && !same_layout(*truth, "the truth")) return false;
  for (const ChainPlotSeries& e : estimates) {
    if (!same_layout(e.trajectory, "estimate '" + e.label + "'")) return false;
  }
  if (contacts.forces != nullptr && layout.contacts() != 2) {
    *error = "the contacts figure takes the forces of two contacts; the model's object has " +
             std::to_string(layout.contacts());
    return false;
  }
  Files files;
  std::vector<Figure> figures;
  if (truth != nullptr || !estimates.empty()) {
    AddStateFigures(ChainScene(model, truth, estimates, options, &files), options, &figures);
  }
  if (contacts.forces != nullptr) {
    // Two contacts: the contacted part's twelve columns are the paper's.
    const StateTrajectory pair_truth =
        truth != nullptr ? internal::PairTrajectory(model, *truth) : StateTrajectory();
    std::vector<PlotSeries> pair_estimates;
    for (const ChainPlotSeries& e : estimates) {
      pair_estimates.push_back({e.label, internal::PairTrajectory(model, e.trajectory)});
    }
    AddContactFigure(model, truth != nullptr ? &pair_truth : nullptr, pair_estimates, contacts,
                     options, &files, &figures);
  }
  return DrawAndInstall(figures, &files, truth != nullptr, estimates.size(), contacts, out_dir,
                        options, written, error);
}

}  // namespace cradle
