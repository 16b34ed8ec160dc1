#include "cradle/evaluation.h"

#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <sstream>

#include "csv.h"

namespace cradle {
namespace {

ErrorMetrics Measure(const std::string& name, std::initializer_list<int> columns,
                     const StateTrajectory& truth, const StateTrajectory& estimate) {
  ErrorMetrics m;
  m.name = name;
  double sum_squared = 0.0, sum_nees = 0.0;
  int inside = 0;
  for (std::size_t k = 0; k < truth.rows.size(); ++k) {
    for (int c : columns) {
      const double value = estimate.rows[k].value[c];
      const double reference = truth.rows[k].value[c];
      if (!std::isfinite(value)) {
        ++m.non_finite;
        continue;
      }
      if (!std::isfinite(reference)) continue;
      const double error = value - reference;
      sum_squared += error * error;
      ++m.count;
      if (!estimate.has_std) continue;
      const double sigma = estimate.rows[k].std[c];
      if (!std::isfinite(sigma)) {
        ++m.non_finite;
        continue;
      }
      if (sigma <= 0.0) continue;
      sum_nees += (error / sigma) * (error / sigma);
      inside += std::abs(error) <= 2.0 * sigma ? 1 : 0;
      ++m.consistency_count;
    }
  }
  const double nan = std::nan("");
  m.rmse = m.count > 0 ? std::sqrt(sum_squared / m.count) : nan;
  m.mean_nees = m.consistency_count > 0 ? sum_nees / m.consistency_count : nan;
  m.coverage_2sigma =
      m.consistency_count > 0 ? static_cast<double>(inside) / m.consistency_count : nan;
  return m;
}

std::string Fixed(double v, const char* format) {
  if (std::isnan(v)) return "-";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, v);
  return buffer;
}

std::string JsonNumber(double v) {
  return std::isfinite(v) ? internal::FormatNumber(v) : "null";
}

}  // namespace

bool Evaluate(const StateTrajectory& truth, const StateTrajectory& estimate,
              EvaluationReport* report, std::string* error) {
  if (truth.rows.size() != estimate.rows.size()) {
    *error = "the truth has " + std::to_string(truth.rows.size()) + " rows, the estimate " +
             std::to_string(estimate.rows.size()) + "; they must match row for row";
    return false;
  }
  for (std::size_t k = 0; k < truth.rows.size(); ++k) {
    const double t_truth = truth.rows[k].t, t_estimate = estimate.rows[k].t;
    if (!(std::abs(t_truth - t_estimate) <= 1e-9)) {
      *error = "data row " + std::to_string(k + 1) + ": the truth is at t = " +
               internal::FormatNumber(t_truth) + " s, the estimate at t = " +
               internal::FormatNumber(t_estimate) + " s";
      return false;
    }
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

std::string EvaluationReport::Table() const {
  std::ostringstream out;
  char line[160];
  std::snprintf(line, sizeof(line), "%-11s %8s %13s %10s %10s %9s\n", "quantity", "count",
                "rmse", "mean_nees", "in_2sigma", "nonfinite");
  out << line;
  auto print = [&](const std::vector<ErrorMetrics>& rows) {
    for (const ErrorMetrics& m : rows) {
      std::snprintf(line, sizeof(line), "%-11s %8d %13s %10s %10s %9d\n", m.name.c_str(),
                    m.count, Fixed(m.rmse, "%.6g").c_str(), Fixed(m.mean_nees, "%.3f").c_str(),
                    Fixed(100.0 * m.coverage_2sigma, "%.1f%%").c_str(), m.non_finite);
      out << line;
    }
  };
  print(groups);
  out << "\n";
  print(columns);
  return out.str();
}

std::string EvaluationReport::Json() const {
  std::ostringstream out;
  auto section = [&](const char* title, const std::vector<ErrorMetrics>& rows) {
    out << "  \"" << title << "\": {\n";
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const ErrorMetrics& m = rows[i];
      out << "    \"" << m.name << "\": {\"count\": " << m.count
          << ", \"non_finite\": " << m.non_finite << ", \"rmse\": " << JsonNumber(m.rmse)
          << ", \"mean_nees\": " << JsonNumber(m.mean_nees)
          << ", \"coverage_2sigma\": " << JsonNumber(m.coverage_2sigma) << "}"
          << (i + 1 < rows.size() ? "," : "") << "\n";
    }
    out << "  }";
  };
  out << "{\n";
  section("groups", groups);
  out << ",\n";
  section("columns", columns);
  out << "\n}\n";
  return out.str();
}

}  // namespace cradle
