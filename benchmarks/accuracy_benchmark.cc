// Accuracy benchmark: Monte Carlo over fixed seeds across scenarios x sensor
// noise x estimator, against ground truth.
//
//   build/benchmarks/cradle_accuracy_benchmark [--runs N] [--out DIR]
//
// Estimators: direct, online, fixed-lag, batch (cradle's modes, default
// settings) and a reference: a Kalman filter + RTS smoother on each contact
// angle (white-noise acceleration), its PSD picked per quantity on the ground
// truth from a grid (the best that smoother family can do on that data),
// mapped through eqs. 11, 12, 17, 18. The reference is a yardstick, not a
// product feature. Writes accuracy.md and accuracy.csv to DIR (default
// benchmarks/results) with the machine, build type and command beside them.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "Eigen/LU"
#include "benchmark_util.h"
#include "cradle/evaluation.h"
#include "cradle/kinematics.h"
#include "cradle/log_estimator.h"
#include "cradle/simulator.h"

#ifndef CRADLE_BUILD_TYPE
#define CRADLE_BUILD_TYPE "unknown"
#endif

namespace {

using cradle::EstimationMode;
using cradle::Scenario;
using cradle::StateTrajectory;

constexpr double kDegree = 3.14159265358979323846 / 180.0;
const char* const kGroups[] = {"l", "l_dot", "d", "d_dot", "theta_dot", "p3"};
constexpr int kNumGroups = 6;

// ---------------------------------------------------------------------------
// Scenarios

Scenario Base(double duration, double rate_hz, double noise_deg) {
  return cradle::benchmarks::SubstituteScenario(duration, rate_hz, noise_deg * kDegree);
}

Scenario Rocking(double duration, double rate_hz, double noise_deg) {
  return cradle::benchmarks::RockingScenario(duration, rate_hz, noise_deg * kDegree);
}

Scenario Paper(int which, double noise_deg) {
  Scenario s = Base(1.0, 100.0, noise_deg);
  const double r1 = -30.0 * kDegree, r2 = 40.0 * kDegree;
  if (which == 1) s.theta1_rate.constant = r1;
  if (which == 2) s.theta2_rate.constant = r2;
  if (which == 3) {
    s.theta1_rate.constant = r1;
    s.theta2_rate.constant = r2;
  }
  if (which == 4) {  // Fig. 7
    s.theta1_rate.slope = -1.5;
    s.theta2_rate.slope = 1.0;
    s.integration = cradle::Integration::kEuler;
    s.euler_step = 0.01;
  }
  return s;
}

struct Cell {
  std::string name;
  Scenario scenario;
  bool noise_only;  // Gaussian noise only: the reference is the best smoother
};

std::vector<Cell> Cells() {
  std::vector<Cell> cells;
  const char* paper[] = {"paper case 1", "paper case 2", "paper case 3", "paper velocity"};
  for (int i = 1; i <= 4; ++i) cells.push_back({std::string(paper[i - 1]) + ", 1°", Paper(i, 1.0), true});
  for (double noise : {0.5, 1.0, 3.0}) {
    char name[64];
    std::snprintf(name, sizeof(name), "rocking 100 Hz, %.1f°", noise);
    cells.push_back({name, Rocking(5.0, 100.0, noise), true});
  }
  cells.push_back({"rocking 1 kHz, 1.0°", Rocking(2.0, 1000.0, 1.0), true});
  Scenario outliers = Rocking(5.0, 100.0, 1.0);
  outliers.noise.outlier_fraction = 0.05;
  outliers.noise.outlier_amplitude = 0.3;
  cells.push_back({"rocking, 1°, 5 % outliers", outliers, false});
  Scenario dropouts = Rocking(5.0, 100.0, 1.0);
  dropouts.noise.dropout_fraction = 0.30;
  cells.push_back({"rocking, 1°, 30 % dropouts", dropouts, false});
  Scenario async = Rocking(5.0, 100.0, 1.0);
  async.sensor2 = {60.0, 0.005};
  cells.push_back({"rocking, 1°, async 100/60 Hz", async, false});
  Scenario taxels = Rocking(5.0, 100.0, 0.25);
  taxels.noise.taxel_pitch = 1.0 * kDegree;
  // The estimators are told the effective std: noise and quantization.
  taxels.model.theta_std = std::sqrt(std::pow(0.25 * kDegree, 2) + std::pow(kDegree, 2) / 12.0);
  cells.push_back({"rocking, 1° taxels + 0.25°", taxels, false});
  Scenario arms = Rocking(5.0, 100.0, 1.0);
  arms.arm_offset_moves = true;
  arms.arm_offset_x_rate.sines = {{0.03, 0.5, 0.0}};
  arms.arm_offset_y_rate.sines = {{0.02, 0.4, 1.5}};
  cells.push_back({"rocking, 1°, arms moving", arms, false});
  // Towards the flat configuration (both contacts on top of the arms), where
  // eq. 11 is singular: |sin(theta2 - theta1)| dips to 0.15 at t = 2.5 s.
  Scenario flat = Base(5.0, 100.0, 1.0);
  flat.initial_theta = Eigen::Vector2d(115.0 * kDegree, 65.0 * kDegree);
  const double amplitude = 2.0 * 3.14159265358979 * 0.2 * 0.5 * (25.0 - 4.31) * kDegree;
  flat.theta1_rate.sines = {{-amplitude, 0.2, 0.0}};
  flat.theta2_rate.sines = {{amplitude, 0.2, 0.0}};
  cells.push_back({"near singular, 1°, sin(θ2 − θ1) down to 0.15", flat, true});
  return cells;
}

// ---------------------------------------------------------------------------
// The reference: KF + RTS per angle on the row timeline, mapped through the
// kinematics.

struct AngleTrack {
  std::vector<double> theta, theta_dot;
};

// With `smooth` the RTS smoother's estimates, else the causal filter's.
AngleTrack SmoothAngle(const cradle::TactileLog& log, int sensor, double q, double r,
                       bool smooth) {
  const std::size_t n = log.samples.size();
  std::vector<Eigen::Vector2d> mean_f(n), mean_p(n);
  std::vector<Eigen::Matrix2d> cov_f(n), cov_p(n), transition(n);
  Eigen::Vector2d mean(0.0, 0.0);
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  bool started = false;
  for (std::size_t k = 0; k < n; ++k) {
    const double z = sensor == 0 ? log.samples[k].theta1 : log.samples[k].theta2;
    Eigen::Matrix2d f = Eigen::Matrix2d::Identity();
    if (k > 0 && started) {
      const double dt = log.samples[k].t - log.samples[k - 1].t;
      f(0, 1) = dt;
      Eigen::Matrix2d unit;
      unit << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
      mean = f * mean;
      cov = f * cov * f.transpose() + q * unit;
    }
    transition[k] = f;
    mean_p[k] = mean;
    cov_p[k] = cov;
    if (!std::isnan(z)) {
      if (!started) {
        mean << z, 0.0;
        cov << r, 0.0, 0.0, 9.0;
        started = true;
      } else {
        const double s = cov(0, 0) + r;
        const Eigen::Vector2d gain = cov.col(0) / s;
        mean += gain * (z - mean(0));
        cov -= gain * cov.row(0);
      }
    }
    mean_f[k] = mean;
    cov_f[k] = cov;
  }
  // Rows before the sensor's first reading take its first state.
  std::size_t first = 0;
  while (first < n && cov_f[first](0, 0) == 0.0) ++first;
  AngleTrack track;
  track.theta.resize(n);
  track.theta_dot.resize(n);
  Eigen::Vector2d smoothed = mean_f[n - 1];
  for (std::size_t k = n; k-- > 0;) {
    if (!smooth) {
      smoothed = mean_f[k];
    } else if (k + 1 < n && k >= first) {
      const Eigen::Matrix2d gain =
          cov_f[k] * transition[k + 1].transpose() * cov_p[k + 1].inverse();
      smoothed = mean_f[k] + gain * (smoothed - mean_p[k + 1]);
    }
    const Eigen::Vector2d& x = k >= first ? smoothed : mean_f[std::min(first, n - 1)];
    track.theta[k] = x(0);
    track.theta_dot[k] = x(1);
  }
  return track;
}

StateTrajectory MapThroughKinematics(const cradle::Model& model, const cradle::TactileLog& log,
                                     const AngleTrack& a1, const AngleTrack& a2,
                                     const std::vector<Eigen::Vector2d>& offset,
                                     const std::vector<Eigen::Vector2d>& offset_dot) {
  StateTrajectory out;
  const double r_a = model.arm_radius;
  Eigen::Vector2d l_previous = 0.5 * model.link_lengths, l_dot_previous = Eigen::Vector2d::Zero();
  Eigen::Vector2d theta0, l0;
  for (std::size_t k = 0; k < log.samples.size(); ++k) {
    const Eigen::Vector2d theta(a1.theta[k], a2.theta[k]);
    const Eigen::Vector2d theta_dot(a1.theta_dot[k], a2.theta_dot[k]);
    Eigen::Vector2d l = l_previous, l_dot = l_dot_previous;
    if (cradle::SolveLinkLengths<double>(theta(0), theta(1), r_a, offset[k], model.min_abs_sin,
                                         &l)) {
      cradle::SolveLinkVelocities<double>(theta(0), theta(1), l(0), l(1), theta_dot(0),
                                          theta_dot(1), r_a, offset_dot[k], model.min_abs_sin,
                                          &l_dot);
    }
    if (k == 0) {
      theta0 = theta;
      l0 = l;
    }
    const Eigen::Vector2d d = cradle::Slip<double>(l - l0, theta - theta0, r_a);
    const Eigen::Vector2d d_dot = cradle::SlipRate<double>(l_dot, theta_dot, r_a);
    const Eigen::Vector2d p3 = cradle::JointFromRightArm(theta(0), l(0), r_a);
    cradle::StateRow row;
    row.t = log.samples[k].t;
    row.value = {theta(0), theta(1), l(0),     l(1),     theta_dot(0), theta_dot(1), l_dot(0),
                 l_dot(1), d(0),     d(1),     d_dot(0), d_dot(1),     p3(0),        p3(1)};
    out.rows.push_back(row);
    l_previous = l;
    l_dot_previous = l_dot;
  }
  return out;
}

double GroupRmse(const cradle::EvaluationReport& report, const char* group) {
  for (const cradle::ErrorMetrics& m : report.groups) {
    if (m.name == group) return m.rmse;
  }
  return std::nan("");
}

// Per group, the smallest RMSE over the PSD grid (oracle tuning on truth), of
// the smoother (`smooth`) or of the causal filter.
std::array<double, kNumGroups> ReferenceRmse(const Scenario& scenario,
                                             const cradle::SimulationResult& sim, bool smooth) {
  const cradle::TactileLog& log = sim.log;
  const std::size_t n = log.samples.size();
  std::vector<Eigen::Vector2d> offset(n, scenario.model.arm_offset), offset_dot(n);
  for (std::size_t k = 0; k < n; ++k) {
    if (log.samples[k].has_arm_offset()) offset[k] = log.samples[k].arm_offset;
  }
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t a = k == 0 ? 0 : k - 1, b = k + 1 == n ? k : k + 1;
    offset_dot[k] = (offset[b] - offset[a]) / (log.samples[b].t - log.samples[a].t);
  }
  const double r = scenario.noise.theta_std * scenario.noise.theta_std +
                   scenario.noise.taxel_pitch * scenario.noise.taxel_pitch / 12.0;
  std::array<double, kNumGroups> best;
  best.fill(std::numeric_limits<double>::infinity());
  for (double e = -4.0; e <= 4.0 + 1e-9; e += 0.25) {
    const double q = std::pow(10.0, e);
    const AngleTrack a1 = SmoothAngle(log, 0, q, r, smooth),
                     a2 = SmoothAngle(log, 1, q, r, smooth);
    const StateTrajectory mapped =
        MapThroughKinematics(scenario.model, log, a1, a2, offset, offset_dot);
    cradle::EvaluationReport report;
    std::string error;
    if (!cradle::Evaluate(sim.truth, mapped, &report, &error)) continue;
    for (int g = 0; g < kNumGroups; ++g) best[g] = std::min(best[g], GroupRmse(report, kGroups[g]));
  }
  return best;
}

// ---------------------------------------------------------------------------

struct Accumulator {
  std::array<double, kNumGroups> sum_squared_rmse{};  // mean of per-run MSE -> RMSE
  std::array<double, kNumGroups> nees{}, coverage{};
  int runs = 0, failures = 0, consistency_runs = 0;
  double seconds = 0.0;

  void Add(const cradle::EvaluationReport& report) {
    ++runs;
    bool has_consistency = true, failed = false;
    for (int g = 0; g < kNumGroups; ++g) {
      for (const cradle::ErrorMetrics& m : report.groups) {
        if (m.name != kGroups[g]) continue;
        failed = failed || m.non_finite > 0;
        sum_squared_rmse[g] += m.rmse * m.rmse;
        if (std::isfinite(m.mean_nees)) {
          nees[g] += m.mean_nees;
          coverage[g] += m.coverage_2sigma;
        } else {
          has_consistency = false;
        }
      }
    }
    if (has_consistency) ++consistency_runs;
    if (failed) ++failures;  // non-finite outputs in this run
  }
  double Rmse(int g) const { return runs > 0 ? std::sqrt(sum_squared_rmse[g] / runs) : std::nan(""); }
  double Nees(int g) const { return consistency_runs > 0 ? nees[g] / consistency_runs : std::nan(""); }
  double Coverage(int g) const {
    return consistency_runs > 0 ? coverage[g] / consistency_runs : std::nan("");
  }
};

std::string Number(double v, const char* format) {
  if (!std::isfinite(v)) return "-";
  char text[32];
  std::snprintf(text, sizeof(text), format, v);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 20;
  std::string out_dir = "benchmarks/results";
  std::string command = argv[0];
  for (int i = 1; i < argc; ++i) {
    command += std::string(" ") + argv[i];
    if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
      command += std::string(" ") + argv[i];
    } else if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
      out_dir = argv[++i];
      command += std::string(" ") + argv[i];
    } else {
      std::fprintf(stderr, "usage: %s [--runs N] [--out DIR]\n", argv[0]);
      return 2;
    }
  }
  const auto start = std::chrono::steady_clock::now();
  const std::vector<EstimationMode> modes = {EstimationMode::kDirect, EstimationMode::kOnline,
                                             EstimationMode::kFixedLag, EstimationMode::kBatch};
  std::ostringstream csv, markdown;
  csv << "cell,estimator,runs,failures";
  for (const char* g : kGroups) csv << ",rmse_" << g;
  for (const char* g : kGroups) csv << ",ratio_direct_" << g << ",ratio_reference_" << g;
  for (const char* g : kGroups) csv << ",nees_" << g << ",coverage_" << g;
  csv << ",seconds\n";
  markdown << "| cell | estimator | l (mm) | l̇ (mm/s) | d (mm) | ḋ (mm/s) | θ̇ (mrad/s) | p3 (mm) "
              "| ÷ direct l, l̇, d, ḋ | ÷ reference l, l̇, d, ḋ | NEES l / l̇ / d | in 2σ l / l̇ / d "
              "| failures |\n"
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  const double scale[kNumGroups] = {1e3, 1e3, 1e3, 1e3, 1e3, 1e3};
  for (const Cell& cell : Cells()) {
    // After the modes: the reference smoother, then the reference filter.
    std::vector<Accumulator> acc(modes.size() + 2);
    for (int run = 1; run <= runs; ++run) {
      cradle::SimulationResult sim;
      std::string error;
      if (!cradle::Simulate(cell.scenario, static_cast<unsigned long long>(run), &sim, &error)) {
        std::fprintf(stderr, "%s, seed %d: %s\n", cell.name.c_str(), run, error.c_str());
        return 1;
      }
      for (std::size_t m = 0; m < modes.size(); ++m) {
        const auto t0 = std::chrono::steady_clock::now();
        StateTrajectory estimate;
        cradle::LogEstimationReport log_report;
        cradle::EvaluationReport report;
        if (!cradle::EstimateLog(cell.scenario.model, sim.log, modes[m],
                                 cradle::EstimatorOptions(), &estimate, &log_report, &error) ||
            !cradle::Evaluate(sim.truth, estimate, &report, &error)) {
          ++acc[m].failures;  // a failed solve counts, and the run is left out
          continue;
        }
        acc[m].seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        acc[m].Add(report);
      }
      for (int smooth = 1; smooth >= 0; --smooth) {
        const std::array<double, kNumGroups> reference =
            ReferenceRmse(cell.scenario, sim, smooth == 1);
        Accumulator& ref = acc[modes.size() + (smooth ? 0 : 1)];
        ++ref.runs;
        for (int g = 0; g < kNumGroups; ++g) ref.sum_squared_rmse[g] += reference[g] * reference[g];
      }
    }
    for (std::size_t m = 0; m < acc.size(); ++m) {
      const Accumulator& a = acc[m];
      const std::string name =
          m < modes.size()     ? cradle::EstimationModeName(modes[m])
          : m == modes.size()  ? (cell.noise_only ? "reference smoother (KF+RTS)" : "KF+RTS (not robust)")
                               : (cell.noise_only ? "reference filter (KF)" : "KF (not robust)");
      // Smoothers are measured against the reference smoother; online (and
      // the filter itself) against the reference filter.
      const bool causal = (m < modes.size() && modes[m] == EstimationMode::kOnline) ||
                          m == modes.size() + 1;
      const std::size_t reference_index = modes.size() + (causal ? 1 : 0);
      auto ratio = [&](std::size_t other, int g) { return a.Rmse(g) / acc[other].Rmse(g); };
      csv << '"' << cell.name << "\"," << name << "," << a.runs << "," << a.failures;
      for (int g = 0; g < kNumGroups; ++g) csv << "," << a.Rmse(g);
      for (int g = 0; g < kNumGroups; ++g) {
        csv << "," << ratio(0, g) << "," << ratio(reference_index, g);
      }
      for (int g = 0; g < kNumGroups; ++g) csv << "," << a.Nees(g) << "," << a.Coverage(g);
      csv << "," << a.seconds << "\n";
      markdown << "| " << cell.name << " | " << name;
      for (int g = 0; g < kNumGroups; ++g) markdown << " | " << Number(scale[g] * a.Rmse(g), "%.3g");
      markdown << " | ";
      for (int g : {0, 1, 2, 3}) markdown << (g ? ", " : "") << Number(ratio(0, g), "%.2f");
      markdown << " | ";
      for (int g : {0, 1, 2, 3}) markdown << (g ? ", " : "") << Number(ratio(reference_index, g), "%.2f");
      markdown << " | " << Number(a.Nees(0), "%.2f") << " / " << Number(a.Nees(1), "%.2f") << " / "
               << Number(a.Nees(2), "%.2f") << " | " << Number(100 * a.Coverage(0), "%.0f") << " / "
               << Number(100 * a.Coverage(1), "%.0f") << " / " << Number(100 * a.Coverage(2), "%.0f")
               << " | " << a.failures << " |\n";
    }
    std::fprintf(stderr, "done: %s\n", cell.name.c_str());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::ostringstream header;
  header << "Machine: " << cradle::benchmarks::MachineDescription() << "\n\nBuild type: " << CRADLE_BUILD_TYPE
         << "\n\nCommand: `" << command << "` (" << runs << " runs per cell, seeds 1.." << runs
         << ", " << Number(seconds, "%.0f") << " s)\n\n"
         << "RMSE over all runs; ÷ columns are RMSE ratios; NEES is the mean per component "
            "(1 if consistent), 2σ the share of errors inside ±2σ (95 % if consistent). The "
            "references are a Kalman filter (causal) and a Kalman filter + RTS smoother per angle "
            "whose PSD is picked per quantity on the ground truth, mapped through eqs. 11, 12, "
            "17, 18; `online` is divided by the filter, the other estimators by the smoother. In "
            "cells with more than Gaussian noise they are not the best possible and are "
            "labelled not robust. Every estimator is given the same sensor std (in the taxel "
            "cell: the noise and the quantization together).\n\n";
  std::printf("%s%s", header.str().c_str(), markdown.str().c_str());
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  std::ofstream(out_dir + "/accuracy.md") << "# Accuracy benchmark\n\n" << header.str() << markdown.str();
  std::ofstream(out_dir + "/accuracy.csv") << "# machine: " << cradle::benchmarks::MachineDescription() << "\n# build type: "
                                           << CRADLE_BUILD_TYPE << "\n# command: " << command
                                           << "\n" << csv.str();
  return 0;
}
