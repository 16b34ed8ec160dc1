#include "cradle/force_file.h"

#include <cmath>
#include <limits>

#include "csv.h"

namespace cradle {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The force file's numbers: shortest round-trip, `inf` for an opening
// contact's mu, `nan` for a value the row has not.
void AppendNumber(double v, std::string* out) {
  if (std::isinf(v)) {
    *out += v > 0.0 ? "inf" : "-inf";
  } else {
    *out += internal::FormatNumber(v);
  }
}

}  // namespace

bool ForceFileHasSlipProbability(const Model& model) {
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

void AppendForceRow(const ForceRow& row, bool has_slip_probability, std::string* out) {
  for (const double v : ForceRowValues(row, has_slip_probability)) {
    AppendNumber(v, out);
    *out += ',';
  }
  *out += std::to_string(row.estimate.forces.flags) + "\n";
}

std::string FormatSlipEpisodeHeader() {
  return "contact,start,end,duration,peak_slip_rate,peak_slip_rate_std,distance,distance_std,"
         "distance_std_is_bound,peak_probability,open_at_end\n";
}

void AppendSlipEpisode(const SlipEpisode& e, std::string* out) {
  *out += std::to_string(e.contact + 1);
  for (const double v : {e.start_time_s, e.end_time_s, e.duration_s, e.peak_slip_rate_mps,
                         e.peak_slip_rate_std_mps, e.distance_m, e.distance_std_m}) {
    *out += ',';
    AppendNumber(v, out);
  }
  *out += e.distance_std_is_bound ? ",1," : ",0,";
  AppendNumber(e.peak_probability, out);
  *out += e.open_at_end ? ",1\n" : ",0\n";
}

SlipEventOptions SlipEventOptionsFor(const Model& model) {
  SlipEventOptions options;
  options.slip_speed_threshold_mps = model.slip_speed_threshold_mps;
  return options;
}

}  // namespace cradle
