#include "cradle/chain_state_file.h"

#include <cmath>
#include <utility>

#include "util/atomic_file.h"
#include "util/csv.h"

namespace cradle {

namespace {

void AppendRow(double t, const std::vector<double>& value, const std::vector<double>* std,
               const std::uint32_t* flags, std::string* out) {
  using internal::FormatNumber;
  *out += FormatNumber(t);
  for (double v : value) *out += "," + FormatNumber(v);
  if (std != nullptr) {
    for (double v : *std) *out += "," + FormatNumber(v);
  }
  if (flags != nullptr) *out += "," + std::to_string(*flags);
  *out += "\n";
}

}  // namespace

std::string FormatChainStateFile(const ChainStateTrajectory& trajectory) {
  std::string text = trajectory.layout.Header(trajectory.has_std, trajectory.has_flags) + "\n";
  for (std::size_t row = 0; row < trajectory.t.size(); ++row) {
    AppendRow(trajectory.t[row], trajectory.value[row],
              trajectory.has_std ? &trajectory.std[row] : nullptr,
              trajectory.has_flags ? &trajectory.flags[row] : nullptr, &text);
  }
  return text;
}

void AppendChainStateRow(const ChainStateRow& row, bool has_std, bool has_flags,
                         std::string* out) {
  AppendRow(row.t, row.value, has_std ? &row.std : nullptr, has_flags ? &row.flags : nullptr,
            out);
}

Eigen::MatrixXd ThetaCovarianceOf(const std::vector<double>& theta_covariance) {
  Eigen::Index m = 0;
  while (static_cast<std::size_t>((m + 1) * (m + 1)) <= theta_covariance.size()) ++m;
  if (static_cast<std::size_t>(m * m) != theta_covariance.size()) return Eigen::MatrixXd();
  Eigen::MatrixXd p(m, m);
  for (Eigen::Index i = 0; i < m; ++i) {
    for (Eigen::Index j = 0; j < m; ++j) p(i, j) = theta_covariance[i * m + j];
  }
  return p;
}

bool ReadChainStateFile(const std::string& path, const StateLayout& layout,
                        ChainStateTrajectory* trajectory, std::string* error) {
  internal::CsvTable table;
  if (!internal::ReadCsv(path, &table, error)) return false;
  const int t_col = table.ColumnIndex("t");
  if (t_col < 0) {
    *error = path + ": missing required column 't' in the header";
    return false;
  }
  const int columns = layout.columns();
  std::vector<int> value_col(columns), std_col(columns);
  int std_count = 0;
  for (int c = 0; c < columns; ++c) {
    value_col[c] = table.ColumnIndex(layout.column_name(c));
    std_col[c] = table.ColumnIndex(layout.column_name(c) + "_std");
    if (value_col[c] < 0) {
      *error = path + ": missing required column '" + layout.column_name(c) +
               "' in the header (the model's object has " + std::to_string(layout.links()) +
               " links on " + std::to_string(layout.contacts()) + " arms)";
      return false;
    }
    std_count += std_col[c] >= 0 ? 1 : 0;
  }
  if (std_count != 0 && std_count != columns) {
    *error = path + ": the header has " + std::to_string(std_count) + " of the " +
             std::to_string(columns) + " '_std' columns; give all or none";
    return false;
  }
  if (table.rows.empty()) {
    *error = path + ": no data rows after the header";
    return false;
  }
  const int flags_col = table.ColumnIndex("flags");
  ChainStateTrajectory parsed;
  parsed.layout = layout;
  parsed.has_std = std_count == columns;
  parsed.has_flags = flags_col >= 0;
  for (const internal::CsvTable::Row& row : table.rows) {
    const auto where = [&]() { return path + ":" + std::to_string(row.line) + ": "; };
    auto cell = [&](int col, double* value) {
      bool missing = false;
      std::string problem;
      if (!internal::ParseCell(row.cells[col], value, &missing, &problem)) {
        *error = where() + "column '" + table.header[col] + "' (" + std::to_string(col + 1) +
                 "): " + problem;
        return false;
      }
      return true;
    };
    double t = 0.0;
    if (!cell(t_col, &t)) return false;
    if (std::isnan(t)) {
      *error = where() + "column 't': every row needs a time";
      return false;
    }
    if (!parsed.t.empty() && !(t > parsed.t.back())) {
      *error = where() + "t must be strictly increasing";
      return false;
    }
    std::vector<double> value(columns), sd(parsed.has_std ? columns : 0);
    for (int c = 0; c < columns; ++c) {
      if (!cell(value_col[c], &value[c])) return false;
      if (parsed.has_std && !cell(std_col[c], &sd[c])) return false;
    }
    if (parsed.has_flags) {
      const std::string& text = row.cells[flags_col];
      if (text.empty() || text.size() > 9 ||
          text.find_first_not_of("0123456789") != std::string::npos) {
        *error = where() + "column 'flags': '" + text.substr(0, 40) +
                 "' is not a non-negative integer";
        return false;
      }
      parsed.flags.push_back(static_cast<std::uint32_t>(std::stoul(text)));
    }
    parsed.t.push_back(t);
    parsed.value.push_back(std::move(value));
    if (parsed.has_std) parsed.std.push_back(std::move(sd));
  }
  *trajectory = std::move(parsed);
  return true;
}

bool WriteChainStateFile(const std::string& path, const ChainStateTrajectory& trajectory,
                         std::string* error) {
  return internal::WriteFileAtomically(path, FormatChainStateFile(trajectory), error);
}

}  // namespace cradle
