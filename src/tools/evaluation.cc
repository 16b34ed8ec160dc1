#include "cradle/evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <sstream>

#include "util/csv.h"
#include "util/median.h"

namespace cradle {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string Fixed(double v, const char* format) {
  if (std::isnan(v)) return "-";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, v);
  return buffer;
}

std::string JsonNumber(double v) {
  return std::isfinite(v) ? internal::FormatNumber(v) : "null";
}

// ErrorMetrics built up one (value, std, truth) triple at a time, with
// Measure's conventions.
class MetricsSum {
 public:
  // `direction`: an angle given in [-pi, pi] (a hanging link's phi), whose
  // error is taken the short way round.
  explicit MetricsSum(std::string name, bool direction = false) : direction_(direction) {
    m_.name = std::move(name);
  }
  void Add(double value, double sigma, double reference) {
    if (!std::isfinite(value)) {
      ++m_.non_finite;
      return;
    }
    if (!std::isfinite(reference)) return;
    const double error =
        direction_ ? std::remainder(value - reference, 2.0 * kPi) : value - reference;
    sum_squared_ += error * error;
    ++m_.count;
    if (!std::isfinite(sigma)) {
      ++m_.non_finite;
      return;
    }
    if (sigma <= 0.0) return;
    sum_nees_ += (error / sigma) * (error / sigma);
    inside_ += std::abs(error) <= 2.0 * sigma ? 1 : 0;
    ++m_.consistency_count;
  }
  ErrorMetrics Result() const {
    ErrorMetrics m = m_;
    const double nan = std::nan("");
    m.rmse = m.count > 0 ? std::sqrt(sum_squared_ / m.count) : nan;
    m.mean_nees = m.consistency_count > 0 ? sum_nees_ / m.consistency_count : nan;
    m.coverage_2sigma =
        m.consistency_count > 0 ? static_cast<double>(inside_) / m.consistency_count : nan;
    return m;
  }

 private:
  ErrorMetrics m_;
  bool direction_ = false;
  double sum_squared_ = 0.0, sum_nees_ = 0.0;
  int inside_ = 0;
};

ErrorMetrics Measure(const std::string& name, std::initializer_list<int> columns,
                     const StateTrajectory& truth, const StateTrajectory& estimate) {
  MetricsSum sum(name);
  for (std::size_t k = 0; k < truth.rows.size(); ++k) {
    for (int c : columns) {
      // Without _std columns no consistency: a std of 0 is left out.
      sum.Add(estimate.rows[k].value[c], estimate.has_std ? estimate.rows[k].std[c] : 0.0,
              truth.rows[k].value[c]);
    }
  }
  return sum.Result();
}

std::string MetricsTable(const std::vector<std::vector<ErrorMetrics>>& blocks) {
  std::ostringstream out;
  char line[160];
  std::snprintf(line, sizeof(line), "%-11s %8s %13s %10s %10s %9s\n", "quantity", "count",
                "rmse", "mean_nees", "in_2sigma", "nonfinite");
  out << line;
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    if (b > 0) out << "\n";
    for (const ErrorMetrics& m : blocks[b]) {
      std::snprintf(line, sizeof(line), "%-11s %8d %13s %10s %10s %9d\n", m.name.c_str(),
                    m.count, Fixed(m.rmse, "%.6g").c_str(), Fixed(m.mean_nees, "%.3f").c_str(),
                    Fixed(100.0 * m.coverage_2sigma, "%.1f%%").c_str(), m.non_finite);
      out << line;
    }
  }
  return out.str();
}

void MetricsJson(const char* title, const std::vector<ErrorMetrics>& rows, std::ostream* out) {
  *out << "  \"" << title << "\": {\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const ErrorMetrics& m = rows[i];
    *out << "    \"" << m.name << "\": {\"count\": " << m.count
         << ", \"non_finite\": " << m.non_finite << ", \"rmse\": " << JsonNumber(m.rmse)
         << ", \"mean_nees\": " << JsonNumber(m.mean_nees)
         << ", \"coverage_2sigma\": " << JsonNumber(m.coverage_2sigma) << "}"
         << (i + 1 < rows.size() ? "," : "") << "\n";
  }
  *out << "  }";
}

// The rows' times must agree, as Evaluate requires of state files.
template <typename TimeOf>
bool RowsMatch(std::size_t truth_rows, std::size_t estimate_rows, const TimeOf& time_of,
               std::string* error) {
  if (truth_rows != estimate_rows) {
    *error = "the truth has " + std::to_string(truth_rows) + " rows, the estimate " +
             std::to_string(estimate_rows) + "; they must match row for row";
    return false;
  }
  for (std::size_t k = 0; k < truth_rows; ++k) {
    double t_truth = 0.0, t_estimate = 0.0;
    time_of(k, &t_truth, &t_estimate);
    if (!(std::abs(t_truth - t_estimate) <= 1e-9)) {
      *error = "data row " + std::to_string(k + 1) + ": the truth is at t = " +
               internal::FormatNumber(t_truth) + " s, the estimate at t = " +
               internal::FormatNumber(t_estimate) + " s";
      return false;
    }
  }
  return true;
}

// The six scored force quantities of a row: values and stds, in the order
// N1, N2, F1, F2, mu1, mu2.
void ForceValues(const ForceRow& row, double value[6], double sigma[6]) {
  const ContactForceEstimate& e = row.estimate;
  for (int i = 0; i < 2; ++i) {
    value[i] = e.forces.normal_force_n(i);
    sigma[i] = e.normal_force_std_n(i);
    value[2 + i] = e.forces.friction_force_n(i);
    sigma[2 + i] = e.friction_force_std_n(i);
    value[4 + i] = e.forces.required_friction(i);
    sigma[4 + i] = e.required_friction_std(i);
  }
}

bool Overlap(const SlipEpisode& a, const SlipEpisode& b) {
  return a.contact == b.contact && a.start_time_s <= b.end_time_s &&
         b.start_time_s <= a.end_time_s;
}

}  // namespace

bool Evaluate(const StateTrajectory& truth, const StateTrajectory& estimate,
              EvaluationReport* report, std::string* error) {
  if (!RowsMatch(truth.rows.size(), estimate.rows.size(),
                 [&](std::size_t k, double* t_truth, double* t_estimate) {
                   *t_truth = truth.rows[k].t;
                   *t_estimate = estimate.rows[k].t;
                 },
                 error)) {
    return false;
  }
  EvaluationReport out;
  for (int c = 0; c < kNumStateColumns; ++c) {
    out.columns.push_back(Measure(StateColumnName(c), {c}, truth, estimate));
  }
  out.groups = {Measure("theta_dot", {StateColumn::kTheta1Dot, StateColumn::kTheta2Dot}, truth, estimate),
                Measure("l", {StateColumn::kL1, StateColumn::kL2}, truth, estimate),
                Measure("l_dot", {StateColumn::kL1Dot, StateColumn::kL2Dot}, truth, estimate),
                Measure("d", {StateColumn::kD1, StateColumn::kD2}, truth, estimate),
                Measure("d_dot", {StateColumn::kD1Dot, StateColumn::kD2Dot}, truth, estimate),
                Measure("p3", {StateColumn::kP3x, StateColumn::kP3y}, truth, estimate)};
  *report = std::move(out);
  return true;
}

std::string EvaluationReport::Table() const { return MetricsTable({groups, columns}); }

std::string EvaluationReport::Json() const {
  std::ostringstream out;
  out << "{\n";
  MetricsJson("groups", groups, &out);
  out << ",\n";
  MetricsJson("columns", columns, &out);
  out << "\n}\n";
  return out.str();
}

namespace {

// A state file's columns by name: the values of each, per row.
struct NamedColumns {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;  // per row, names.size() values
  int Index(const std::string& name) const {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return static_cast<int>(i);
    }
    return -1;
  }
};

bool ReadNamedColumns(const std::string& path, bool infinite_allowed, NamedColumns* out,
                      std::string* error) {
  internal::CsvTable table;
  if (!internal::ReadCsv(path, &table, error)) return false;
  if (table.ColumnIndex("t") != 0) {
    *error = path + ": the state file's first column must be 't'";
    return false;
  }
  if (table.rows.empty()) {
    *error = path + ": no data rows after the header";
    return false;
  }
  NamedColumns parsed;
  parsed.names = table.header;
  for (const internal::CsvTable::Row& row : table.rows) {
    std::vector<double> values(table.header.size());
    for (std::size_t col = 0; col < values.size(); ++col) {
      bool missing = false;
      std::string problem;
      // A force file's infinite demand (a contact that would open) reads as
      // such, and is scored as not finite.
      if (infinite_allowed && col > 0 && (row.cells[col] == "inf" || row.cells[col] == "-inf")) {
        values[col] = (row.cells[col][0] == '-' ? -1.0 : 1.0) *
                      std::numeric_limits<double>::infinity();
        continue;
      }
      if (!internal::ParseCell(row.cells[col], &values[col], &missing, &problem)) {
        *error = path + ":" + std::to_string(row.line) + ": column '" + table.header[col] +
                 "' (" + std::to_string(col + 1) + "): " + problem;
        return false;
      }
    }
    parsed.rows.push_back(std::move(values));
  }
  *out = std::move(parsed);
  return true;
}

// A column's group: its name without the contact's or joint's number
// (theta2_dot: theta_dot; joint3_x: joints; phi4: phi).
std::string GroupOf(const std::string& name) {
  if (name.rfind("joint", 0) == 0) return "joints";
  std::string group;
  for (char c : name) {
    if (c < '0' || c > '9') group += c;
  }
  return group;
}

}  // namespace

bool IsChainStateFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string header;
  while (std::getline(in, header)) {
    if (!header.empty() && header[0] != '#') break;
  }
  const std::string needle = "joint1_x";
  for (std::size_t at = header.find(needle); at != std::string::npos;
       at = header.find(needle, at + 1)) {
    const bool starts = at == 0 || header[at - 1] == ',';
    const std::size_t end = at + needle.size();
    const bool ends = end == header.size() || header[end] == ',' || header[end] == '\r';
    if (starts && ends) return true;
  }
  return false;
}

bool EvaluateChainStateFiles(const std::string& truth_path, const std::string& estimate_path,
                             EvaluationReport* report, std::string* error, double* duration_s,
                             bool infinite_allowed) {
  NamedColumns truth, estimate;
  if (!ReadNamedColumns(truth_path, infinite_allowed, &truth, error) ||
      !ReadNamedColumns(estimate_path, infinite_allowed, &estimate, error)) {
    return false;
  }
  if (!RowsMatch(truth.rows.size(), estimate.rows.size(),
                 [&](std::size_t k, double* t_truth, double* t_estimate) {
                   *t_truth = truth.rows[k][0];
                   *t_estimate = estimate.rows[k][0];
                 },
                 error)) {
    *error = estimate_path + " against " + truth_path + ": " + *error;
    return false;
  }
  EvaluationReport out;
  std::vector<std::string> group_names;
  std::vector<MetricsSum> groups;
  for (std::size_t col = 1; col < truth.names.size(); ++col) {
    const std::string& name = truth.names[col];
    if (name == "flags" || (name.size() > 4 && name.compare(name.size() - 4, 4, "_std") == 0)) {
      continue;
    }
    const int value = estimate.Index(name), sigma = estimate.Index(name + "_std");
    if (value < 0) {
      *error = estimate_path + ": missing column '" + name + "' that " + truth_path + " has";
      return false;
    }
    const std::string group = GroupOf(name);
    std::size_t g = 0;
    while (g < group_names.size() && group_names[g] != group) ++g;
    const bool direction = group == "phi";
    if (g == group_names.size()) {
      group_names.push_back(group);
      groups.emplace_back(group, direction);
    }
    MetricsSum sum(name, direction);
    for (std::size_t k = 0; k < truth.rows.size(); ++k) {
      const double s = sigma >= 0 ? estimate.rows[k][sigma] : 0.0;
      sum.Add(estimate.rows[k][value], s, truth.rows[k][col]);
      groups[g].Add(estimate.rows[k][value], s, truth.rows[k][col]);
    }
    out.columns.push_back(sum.Result());
  }
  for (const MetricsSum& g : groups) out.groups.push_back(g.Result());
  *report = std::move(out);
  if (duration_s != nullptr) *duration_s = truth.rows.back()[0] - truth.rows.front()[0];
  return true;
}

bool EvaluateForces(const ForceFile& truth, const ForceFile& estimate,
                    ForceEvaluationReport* report, std::string* error) {
  if (!RowsMatch(truth.rows.size(), estimate.rows.size(),
                 [&](std::size_t k, double* t_truth, double* t_estimate) {
                   *t_truth = truth.rows[k].t_s;
                   *t_estimate = estimate.rows[k].t_s;
                 },
                 error)) {
    return false;
  }
  static const char* const kNames[6] = {"N1", "N2", "F1", "F2", "mu1_required", "mu2_required"};
  std::vector<MetricsSum> columns;
  for (const char* name : kNames) columns.emplace_back(name);
  // Groups: N, F, mu_required, forces (N and F).
  std::vector<MetricsSum> groups = {MetricsSum("N"), MetricsSum("F"), MetricsSum("mu_required"),
                                    MetricsSum("forces")};
  ForceEvaluationReport out;
  constexpr std::uint32_t kOpening =
      ContactForceFlag::kContact1Opening | ContactForceFlag::kContact2Opening;
  for (std::size_t k = 0; k < truth.rows.size(); ++k) {
    const ForceRow& t = truth.rows[k];
    const ForceRow& e = estimate.rows[k];
    const std::uint32_t flags = t.estimate.forces.flags | e.estimate.forces.flags;
    if (!t.solved || !e.solved || (flags & ContactForceFlag::kSingular) != 0) {
      ++out.skipped_singular;
      continue;
    }
    if ((flags & kOpening) != 0) {
      ++out.skipped_opening;
      continue;
    }
    double value[6], sigma[6], reference[6], reference_sigma[6];
    ForceValues(e, value, sigma);
    ForceValues(t, reference, reference_sigma);
    bool finite = true;
    for (int c = 0; c < 6; ++c) {
      finite = finite && std::isfinite(value[c]) && std::isfinite(sigma[c]) &&
               std::isfinite(reference[c]);
    }
    if (!finite) {
      ++out.skipped_non_finite;
      continue;
    }
    ++out.rows;
    for (int c = 0; c < 6; ++c) {
      columns[c].Add(value[c], sigma[c], reference[c]);
      groups[c / 2].Add(value[c], sigma[c], reference[c]);
      if (c < 4) groups[3].Add(value[c], sigma[c], reference[c]);
    }
  }
  for (const MetricsSum& m : columns) out.columns.push_back(m.Result());
  for (const MetricsSum& m : groups) out.groups.push_back(m.Result());
  *report = std::move(out);
  return true;
}

std::string ForceEvaluationReport::Table() const {
  return MetricsTable({groups, columns}) + "rows compared: " + std::to_string(rows) +
         "; left out: " + std::to_string(skipped_singular) + " singular, " +
         std::to_string(skipped_opening) + " opening, " + std::to_string(skipped_non_finite) +
         " not finite\n";
}

std::string ForceEvaluationReport::Json() const {
  std::ostringstream out;
  out << "{\n  \"rows\": " << rows << ",\n  \"skipped\": {\"singular\": " << skipped_singular
      << ", \"opening\": " << skipped_opening << ", \"non_finite\": " << skipped_non_finite
      << "},\n";
  MetricsJson("groups", groups, &out);
  out << ",\n";
  MetricsJson("columns", columns, &out);
  out << "\n}\n";
  return out.str();
}

bool SlipEventEvaluationOptions::IsValid(std::string* error) const {
  if (!(min_duration_s >= 0.0) || !std::isfinite(min_duration_s)) {
    *error = "the minimum episode duration must be finite and >= 0 s";
    return false;
  }
  return true;
}

bool EvaluateSlipEvents(const std::vector<SlipEpisode>& truth,
                        const std::vector<SlipEpisode>& estimate, double log_duration_s,
                        const SlipEventEvaluationOptions& options,
                        SlipEventEvaluationReport* report, std::string* error) {
  if (!options.IsValid(error)) return false;
  if (!(log_duration_s >= 0.0) || !std::isfinite(log_duration_s)) {
    *error = "the log's duration must be finite and >= 0 s";
    return false;
  }
  SlipEventEvaluationReport out;
  out.min_duration_s = options.min_duration_s;
  out.log_duration_s = log_duration_s;
  out.true_episodes = static_cast<int>(truth.size());
  out.estimated_episodes = static_cast<int>(estimate.size());
  // How many true episodes (of any duration) each estimated one overlaps.
  std::vector<int> true_overlaps(estimate.size(), 0);
  for (std::size_t j = 0; j < estimate.size(); ++j) {
    for (const SlipEpisode& t : truth) true_overlaps[j] += Overlap(t, estimate[j]) ? 1 : 0;
    out.false_episodes += true_overlaps[j] == 0 ? 1 : 0;
  }
  double sum_nees = 0.0;
  for (const SlipEpisode& t : truth) {
    if (!(t.duration_s > options.min_duration_s)) continue;
    ++out.scored_episodes;
    std::size_t first = estimate.size(), overlapping = 0;
    for (std::size_t j = 0; j < estimate.size(); ++j) {
      if (!Overlap(t, estimate[j])) continue;
      ++overlapping;
      if (first == estimate.size() || estimate[j].start_time_s < estimate[first].start_time_s) {
        first = j;
      }
    }
    if (overlapping == 0) continue;
    ++out.hits;
    const SlipEpisode& e = estimate[first];
    bool merged = false;
    for (const SlipEpisode& earlier : truth) {
      merged = merged || (earlier.start_time_s < t.start_time_s && Overlap(earlier, e));
    }
    if (merged) {
      ++out.merged_onsets;
    } else {
      out.onset_delays_s.push_back(e.start_time_s - t.start_time_s);
    }
    if (overlapping != 1 || true_overlaps[first] != 1) continue;
    const double distance_error = e.distance_m - t.distance_m;
    out.distance_errors_m.push_back(distance_error);
    if (!e.distance_std_is_bound && e.distance_std_m > 0.0 && std::isfinite(distance_error)) {
      sum_nees += distance_error * distance_error / (e.distance_std_m * e.distance_std_m);
      ++out.distance_nees_count;
    }
  }
  const double nan = std::nan("");
  out.hit_rate =
      out.scored_episodes > 0 ? static_cast<double>(out.hits) / out.scored_episodes : nan;
  out.false_per_minute = log_duration_s > 0.0 ? 60.0 * out.false_episodes / log_duration_s : nan;
  out.onset_delay_median_s = internal::Median(out.onset_delays_s);
  out.onset_delay_max_s =
      out.onset_delays_s.empty()
          ? nan
          : *std::max_element(out.onset_delays_s.begin(), out.onset_delays_s.end());
  double sum_squared = 0.0;
  int finite_errors = 0;
  for (double e : out.distance_errors_m) {
    if (!std::isfinite(e)) continue;
    sum_squared += e * e;
    ++finite_errors;
  }
  out.distance_rmse_m = finite_errors > 0 ? std::sqrt(sum_squared / finite_errors) : nan;
  out.distance_mean_nees = out.distance_nees_count > 0 ? sum_nees / out.distance_nees_count : nan;
  *report = std::move(out);
  return true;
}

std::string SlipEventEvaluationReport::Table() const {
  std::ostringstream out;
  char line[160];
  const auto row = [&](const char* name, const std::string& value) {
    std::snprintf(line, sizeof(line), "%-34s %s\n", name, value.c_str());
    out << line;
  };
  row("true episodes", std::to_string(true_episodes));
  row(("scored (longer than " + Fixed(min_duration_s, "%g") + " s)").c_str(),
      std::to_string(scored_episodes));
  row("hit", std::to_string(hits) + " (" + Fixed(100.0 * hit_rate, "%.1f%%") + ")");
  row("estimated episodes", std::to_string(estimated_episodes));
  row("false episodes", std::to_string(false_episodes) + " (" +
                            Fixed(false_per_minute, "%.2f") + " per minute over " +
                            Fixed(log_duration_s, "%g") + " s)");
  row("onset delay median, max (s)",
      Fixed(onset_delay_median_s, "%.4g") + ", " + Fixed(onset_delay_max_s, "%.4g") + " (" +
          std::to_string(onset_delays_s.size()) + " hits; " + std::to_string(merged_onsets) +
          " merged into an earlier episode)");
  row("distance rmse (m)", Fixed(distance_rmse_m, "%.6g") + " (" +
                               std::to_string(distance_errors_m.size()) + " matched one to one)");
  row("distance mean_nees", Fixed(distance_mean_nees, "%.3f") + " (" +
                                std::to_string(distance_nees_count) + " with a known std)");
  return out.str();
}

std::string SlipEventEvaluationReport::Json() const {
  std::ostringstream out;
  out << "{\"min_duration_s\": " << JsonNumber(min_duration_s)
      << ", \"log_duration_s\": " << JsonNumber(log_duration_s)
      << ", \"true_episodes\": " << true_episodes << ", \"scored_episodes\": " << scored_episodes
      << ", \"hits\": " << hits << ", \"hit_rate\": " << JsonNumber(hit_rate)
      << ", \"estimated_episodes\": " << estimated_episodes
      << ", \"false_episodes\": " << false_episodes
      << ", \"false_per_minute\": " << JsonNumber(false_per_minute)
      << ", \"onset_delay_median_s\": " << JsonNumber(onset_delay_median_s)
      << ", \"onset_delay_max_s\": " << JsonNumber(onset_delay_max_s)
      << ", \"onset_delays\": " << onset_delays_s.size()
      << ", \"merged_onsets\": " << merged_onsets
      << ", \"distance_errors\": " << distance_errors_m.size()
      << ", \"distance_rmse_m\": " << JsonNumber(distance_rmse_m)
      << ", \"distance_nees_count\": " << distance_nees_count
      << ", \"distance_mean_nees\": " << JsonNumber(distance_mean_nees) << "}\n";
  return out.str();
}

}  // namespace cradle
