#include "cradle/tactile_log.h"

#include <cmath>
#include <tuple>

#include "atomic_file.h"
#include "csv.h"

namespace cradle {

namespace {

bool FromTable(const std::string& path, const internal::CsvTable& table, TactileLog* log,
               std::string* error) {
  const int t_col = table.ColumnIndex("t");
  const int theta1_col = table.ColumnIndex("theta1");
  const int theta2_col = table.ColumnIndex("theta2");
  const int x_col = table.ColumnIndex("x_rl");
  const int y_col = table.ColumnIndex("y_rl");
  for (const auto& [name, col] : {std::pair<const char*, int>{"t", t_col},
                                  {"theta1", theta1_col},
                                  {"theta2", theta2_col}}) {
    if (col < 0) {
      *error = path + ": missing required column '" + name + "' in the header";
      return false;
    }
  }
  if ((x_col < 0) != (y_col < 0)) {
    *error = path + ": the header has only one of 'x_rl', 'y_rl'; give both or neither";
    return false;
  }
  if (table.rows.empty()) {
    *error = path + ": no data rows after the header";
    return false;
  }
  TactileLog parsed;
  parsed.has_arm_offset_columns = x_col >= 0;
  parsed.samples.reserve(table.rows.size());
  for (const auto& row : table.rows) {
    const std::string where = path + ":" + std::to_string(row.line) + ": ";
    auto cell = [&](int col, const char* name, double* value, bool* missing) {
      std::string problem;
      if (!internal::ParseCell(row.cells[col], value, missing, &problem)) {
        *error = where + "column '" + name + "' (" + std::to_string(col + 1) +
                 "): " + problem;
        return false;
      }
      return true;
    };
    TactileSample sample;
    bool missing = false;
    if (!cell(t_col, "t", &sample.t, &missing)) return false;
    if (missing) {
      *error = where + "column 't': every row needs a time";
      return false;
    }
    if (!parsed.samples.empty() && !(sample.t > parsed.samples.back().t)) {
      using internal::FormatNumber;
      const double previous = parsed.samples.back().t;
      *error = where + "time " + FormatNumber(sample.t) +
               (sample.t == previous
                    ? " repeats the previous row's time"
                    : " is before the previous row's " + FormatNumber(previous)) +
               "; t must be strictly increasing";
      return false;
    }
    for (const auto& [col, name, value] :
         {std::tuple<int, const char*, double*>{theta1_col, "theta1", &sample.theta1},
          {theta2_col, "theta2", &sample.theta2}}) {
      if (!cell(col, name, value, &missing)) return false;
      if (!missing && std::abs(*value) > kMaxAbsTheta) {
        *error = where + "column '" + name + "': " + row.cells[col] +
                 " rad is outside +-4 pi; angles are in radians (degrees given?)";
        return false;
      }
    }
    if (parsed.has_arm_offset_columns) {
      bool x_missing = false, y_missing = false;
      if (!cell(x_col, "x_rl", &sample.arm_offset(0), &x_missing) ||
          !cell(y_col, "y_rl", &sample.arm_offset(1), &y_missing)) {
        return false;
      }
      if (x_missing != y_missing) {
        *error = where + "give both x_rl and y_rl or leave both empty";
        return false;
      }
      if (!x_missing && sample.arm_offset.norm() > 20.0) {
        *error = where + "arm offset is more than 20 m long; lengths are in metres";
        return false;
      }
    }
    parsed.samples.push_back(sample);
  }
  *log = std::move(parsed);
  return true;
}

}  // namespace

bool ReadTactileLog(const std::string& path, TactileLog* log, std::string* error) {
  internal::CsvTable table;
  return internal::ReadCsv(path, &table, error) && FromTable(path, table, log, error);
}

bool ParseTactileLog(const std::string& text, const std::string& name, TactileLog* log,
                     std::string* error) {
  internal::CsvTable table;
  return internal::ParseCsv(name, text, &table, error) && FromTable(name, table, log, error);
}

std::string FormatTactileLog(const TactileLog& log) {
  using internal::FormatNumber;
  std::string out = log.has_arm_offset_columns ? "t,theta1,theta2,x_rl,y_rl\n"
                                               : "t,theta1,theta2\n";
  auto optional = [](double v) { return std::isnan(v) ? std::string() : FormatNumber(v); };
  for (const TactileSample& s : log.samples) {
    out += FormatNumber(s.t) + "," + optional(s.theta1) + "," + optional(s.theta2);
    if (log.has_arm_offset_columns) {
      out += "," + optional(s.arm_offset(0)) + "," + optional(s.arm_offset(1));
    }
    out += "\n";
  }
  return out;
}

bool WriteTactileLog(const std::string& path, const TactileLog& log,
                     std::string* error) {
  return internal::WriteFileAtomically(path, FormatTactileLog(log), error);
}

}  // namespace cradle
