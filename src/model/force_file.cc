#include "cradle/force_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "util/csv.h"

namespace cradle {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The force file's numbers: shortest round-trip, `inf` for an opening
// contact's mu, `nan` for a value the row has not.
// Written in place (internal::FormatNumber's text, without its string).
void AppendNumber(double v, std::string* out) {
  if (std::isinf(v)) {
    *out += v > 0.0 ? "inf" : "-inf";
  } else if (std::isnan(v)) {
    *out += "nan";
  } else {
    char buffer[32];
    out->append(buffer, std::to_chars(buffer, buffer + sizeof(buffer), v).ptr);
  }
}

// A cell of a force or event file: ParseCell's numbers and NaN, and `inf`,
// `-inf` where `allow_infinity`.
bool ParseValue(const std::string& cell, bool allow_infinity, double* value,
                std::string* problem) {
  if (allow_infinity && (cell == "inf" || cell == "+inf" || cell == "-inf")) {
    *value = cell == "-inf" ? -std::numeric_limits<double>::infinity()
                            : std::numeric_limits<double>::infinity();
    return true;
  }
  bool missing = false;
  return internal::ParseCell(cell, value, &missing, problem);
}

// The column indices of `names` in `table`; false naming the first missing.
bool FindColumns(const std::string& path, const internal::CsvTable& table,
                 const std::vector<std::string>& names, std::vector<int>* columns,
                 std::string* error) {
  columns->clear();
  for (const std::string& name : names) {
    columns->push_back(table.ColumnIndex(name));
    if (columns->back() < 0) {
      *error = path + ": missing required column '" + name + "' in the header";
      return false;
    }
  }
  return true;
}

}  // namespace

bool ForceFileHasSlipProbability(const Model& model) {
  if (model.is_chain()) {
    std::string why;
    return model.has_object && !model.chain.friction.empty() && ChainForcesApply(model, &why);
  }
  const Eigen::Vector2d& mu = model.object.friction_coefficients;
  return model.has_object && (std::isfinite(mu(0)) || std::isfinite(mu(1)));
}

ForceRow ComputeForceRow(const Model& model, double t_s, const StateVector& x,
                         const StateMatrix& covariance) {
  ForceRow row;
  row.t_s = t_s;
  ContactForceOptions options;
  options.min_abs_sin = model.min_abs_sin;
  row.solved = model.has_object &&
               ContactForcesWithCovariance(x, covariance, model.contact_geometry(), model.object,
                                           options, &row.estimate, nullptr);
  if (!row.solved) {
    row.estimate = ContactForceEstimate();
    row.estimate.forces.flags = ContactForceFlag::kSingular;
  }
  return row;
}

std::vector<std::string> ForceColumnNames(bool has_slip_probability) {
  std::vector<std::string> names = {"t"};
  for (const char* name : {"N1", "N2", "F1", "F2", "mu1_required", "mu2_required"}) {
    names.push_back(name);
    names.push_back(std::string(name) + "_std");
  }
  if (has_slip_probability) {
    names.push_back("p_slip1");
    names.push_back("p_slip2");
  }
  return names;
}

std::vector<double> ForceRowValues(const ForceRow& row, bool has_slip_probability) {
  const ContactForceEstimate& e = row.estimate;
  std::vector<double> values = {row.t_s};
  const auto pair = [&](double value, double std) {
    values.push_back(row.solved ? value : kNaN);
    values.push_back(row.solved ? std : kNaN);
  };
  for (int i = 0; i < 2; ++i) pair(e.forces.normal_force_n(i), e.normal_force_std_n(i));
  for (int i = 0; i < 2; ++i) pair(e.forces.friction_force_n(i), e.friction_force_std_n(i));
  for (int i = 0; i < 2; ++i) pair(e.forces.required_friction(i), e.required_friction_std(i));
  if (has_slip_probability) {
    for (int i = 0; i < 2; ++i) values.push_back(row.solved ? e.slip_probability(i) : kNaN);
  }
  return values;
}

std::string FormatForceHeader(bool has_slip_probability) {
  std::string header;
  for (const std::string& name : ForceColumnNames(has_slip_probability)) {
    header += name + ",";
  }
  return header + "flags\n";
}

ForceFileRow MakeForceFileRow(const ForceRow& row, bool has_slip_probability) {
  ForceFileRow file_row;
  const std::vector<double> values = ForceRowValues(row, has_slip_probability);
  file_row.count = static_cast<int>(values.size());
  std::copy(values.begin(), values.end(), file_row.values.begin());
  file_row.flags = row.estimate.forces.flags;
  return file_row;
}

ForceRow ForceRowFromFileRow(const ForceFileRow& row) {
  const auto& v = row.values;
  const bool has_slip_probability = row.count == 15;
  ForceRow out;
  out.t_s = v[0];
  ContactForceEstimate& e = out.estimate;
  e.forces.flags = row.flags;
  out.solved = (e.forces.flags & ContactForceFlag::kSingular) == 0;
  for (int i = 0; i < 2; ++i) {
    e.forces.normal_force_n(i) = v[1 + 2 * i];
    e.normal_force_std_n(i) = v[2 + 2 * i];
    e.forces.friction_force_n(i) = v[5 + 2 * i];
    e.friction_force_std_n(i) = v[6 + 2 * i];
    e.forces.required_friction(i) = v[9 + 2 * i];
    e.required_friction_std(i) = v[10 + 2 * i];
    if (has_slip_probability) e.slip_probability(i) = v[13 + i];
  }
  e.has_slip_probability = has_slip_probability;
  return out;
}

void AppendForceRow(const ForceFileRow& row, std::string* out) {
  for (int i = 0; i < row.count; ++i) {
    AppendNumber(row.values[static_cast<std::size_t>(i)], out);
    *out += ',';
  }
  *out += std::to_string(row.flags) + "\n";
}

void AppendForceRow(const ForceRow& row, bool has_slip_probability, std::string* out) {
  AppendForceRow(MakeForceFileRow(row, has_slip_probability), out);
}

std::string FormatSlipEpisodeHeader() {
  return "contact,start,end,duration,peak_slip_rate,peak_slip_rate_std,distance,distance_std,"
         "distance_std_is_bound,peak_probability,open_at_end\n";
}

// A difference of two times in doubles carries their rounding (1.87 - 0 is
// 1.87, but 2.07 - 0.2 is 1.8699999999999999): rounded to 12 significant
// digits, far above the times' resolution and far below any spacing of
// rows, it reads as the person expects.
double SlipEpisodeFileDuration(double duration_s) {
  if (!std::isfinite(duration_s)) return duration_s;
  char text[32];
  std::snprintf(text, sizeof(text), "%.12g", duration_s);
  return std::strtod(text, nullptr);
}

void AppendSlipEpisode(const SlipEpisode& e, std::string* out) {
  *out += std::to_string(e.contact + 1);
  for (const double v : {e.start_time_s, e.end_time_s, SlipEpisodeFileDuration(e.duration_s),
                         e.peak_slip_rate_mps, e.peak_slip_rate_std_mps, e.distance_m,
                         e.distance_std_m}) {
    *out += ',';
    AppendNumber(v, out);
  }
  *out += e.distance_std_is_bound ? ",1," : ",0,";
  AppendNumber(e.peak_probability, out);
  *out += e.open_at_end ? ",1\n" : ",0\n";
}

std::string FormatForceFile(const std::vector<ForceRow>& rows, bool has_slip_probability) {
  std::string text = FormatForceHeader(has_slip_probability);
  for (const ForceRow& row : rows) AppendForceRow(row, has_slip_probability, &text);
  return text;
}

std::string FormatSlipEpisodeFile(const std::vector<SlipEpisode>& episodes) {
  std::string text = FormatSlipEpisodeHeader();
  for (const SlipEpisode& e : episodes) AppendSlipEpisode(e, &text);
  return text;
}

bool ReadForceFile(const std::string& path, ForceFile* file, std::string* error) {
  internal::CsvTable table;
  if (!internal::ReadCsv(path, &table, error)) return false;
  const bool p1 = table.ColumnIndex("p_slip1") >= 0, p2 = table.ColumnIndex("p_slip2") >= 0;
  if (p1 != p2) {
    *error = path + ": the header has only one of 'p_slip1' and 'p_slip2'; give both or none";
    return false;
  }
  std::vector<std::string> names = ForceColumnNames(p1);
  std::vector<int> columns;
  names.push_back("flags");
  if (!FindColumns(path, table, names, &columns, error)) return false;
  ForceFile parsed;
  parsed.has_slip_probability = p1;
  for (const internal::CsvTable::Row& row : table.rows) {
    const auto where = [&](std::size_t c) {
      return path + ":" + std::to_string(row.line) + ": column '" + names[c] + "': ";
    };
    std::vector<double> v(names.size() - 1);
    std::string problem;
    for (std::size_t c = 0; c + 1 < names.size(); ++c) {
      // Only mu and its std may be infinite (an opening contact).
      const bool mu = names[c].compare(0, 2, "mu") == 0;
      if (!ParseValue(row.cells[columns[c]], mu, &v[c], &problem)) {
        *error = where(c) + problem;
        return false;
      }
    }
    const std::string& flags_cell = row.cells[columns.back()];
    double flags = 0.0;
    if (!ParseValue(flags_cell, false, &flags, &problem) || !(flags >= 0.0) ||
        flags > 4294967295.0 || flags != std::floor(flags)) {
      *error = where(names.size() - 1) + "'" + flags_cell +
               "' is not an unsigned 32-bit integer";
      return false;
    }
    if (std::isnan(v[0])) {
      *error = where(0) + "every row needs a time";
      return false;
    }
    if (!parsed.rows.empty() && !(v[0] > parsed.rows.back().t_s)) {
      *error = path + ":" + std::to_string(row.line) + ": t must be strictly increasing";
      return false;
    }
    ForceFileRow file_row;
    file_row.count = static_cast<int>(v.size());
    std::copy(v.begin(), v.end(), file_row.values.begin());
    file_row.flags = static_cast<std::uint32_t>(flags);
    parsed.rows.push_back(ForceRowFromFileRow(file_row));
  }
  *file = std::move(parsed);
  return true;
}

bool ReadSlipEpisodeFile(const std::string& path, std::vector<SlipEpisode>* episodes,
                         std::string* error) {
  internal::CsvTable table;
  if (!internal::ReadCsv(path, &table, error)) return false;
  const std::vector<std::string> names = {
      "contact",  "start",        "end",
      "duration", "peak_slip_rate", "peak_slip_rate_std",
      "distance", "distance_std", "distance_std_is_bound",
      "peak_probability", "open_at_end"};
  std::vector<int> columns;
  if (!FindColumns(path, table, names, &columns, error)) return false;
  std::vector<SlipEpisode> parsed;
  for (const internal::CsvTable::Row& row : table.rows) {
    const auto where = [&](std::size_t c) {
      return path + ":" + std::to_string(row.line) + ": column '" + names[c] + "': ";
    };
    std::vector<double> v(names.size());
    std::string problem;
    for (std::size_t c = 0; c < names.size(); ++c) {
      if (!ParseValue(row.cells[columns[c]], true, &v[c], &problem)) {
        *error = where(c) + problem;
        return false;
      }
    }
    for (std::size_t c : {std::size_t{0}, std::size_t{8}, std::size_t{10}}) {
      const bool ok = c == 0 ? (v[c] == 1.0 || v[c] == 2.0) : (v[c] == 0.0 || v[c] == 1.0);
      if (!ok) {
        *error = where(c) + "'" + row.cells[columns[c]] + "' is not " +
                 (c == 0 ? "1 or 2" : "0 or 1");
        return false;
      }
    }
    if (!std::isfinite(v[1]) || !std::isfinite(v[2])) {
      *error = where(std::isfinite(v[1]) ? 2 : 1) + "an episode needs a finite start and end";
      return false;
    }
    if (v[2] < v[1]) {
      *error = where(2) + "the episode ends before it starts";
      return false;
    }
    SlipEpisode e;
    e.contact = static_cast<int>(v[0]) - 1;
    e.start_time_s = v[1];
    e.end_time_s = v[2];
    e.duration_s = v[3];
    e.peak_slip_rate_mps = v[4];
    e.peak_slip_rate_std_mps = v[5];
    e.distance_m = v[6];
    e.distance_std_m = v[7];
    e.distance_std_is_bound = v[8] == 1.0;
    e.peak_probability = v[9];
    e.open_at_end = v[10] == 1.0;
    parsed.push_back(e);
  }
  *episodes = std::move(parsed);
  return true;
}

SlipEventOptions SlipEventOptionsFor(const Model& model) {
  SlipEventOptions options;
  options.slip_speed_threshold_mps = model.slip_speed_threshold_mps;
  return options;
}

}  // namespace cradle
