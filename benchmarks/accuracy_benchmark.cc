// Accuracy benchmark: Monte Carlo over fixed seeds across scenarios x sensor
// noise x estimator, against ground truth.
//
//   build/benchmarks/cradle_accuracy_benchmark [--runs N] [--consistency-runs N]
//       [--cells SUBSTRING] [--motion-model NAME] [--out DIR] [--exhaustive]
//       [--slipping-only]
//
// Two tables: the first one's cells (--runs, default 20 seeds each) and the
// consistency cells (--consistency-runs, default 50): rest-and-move motion,
// samples of the CV and CA priors, and geometry drawn from calibration
// tolerances, each beside the targets it is held to (hit or miss) and its
// NEES beside the 95 % band of a mean over that many runs (chi_square.h).
// --cells runs only the cells whose name contains SUBSTRING. The second
// table's rows are also written to accuracy_consistency.csv (accuracy.csv
// keeps the first table's, which benchmarks/output_digests.sh compares).
// Estimators: direct, online, fixed-lag, batch (cradle's modes, default
// settings) and two references tuned on the ground truth, a causal filter and
// a smoother: the best a linear Kalman filter (+ RTS smoother) per contact
// angle can do on that data, mapped through eqs. 11, 12, 17, 18 and 7. They
// are yardsticks, not product features. Writes accuracy.md and accuracy.csv
// to DIR (default benchmarks/results) with the machine, build type and
// command beside them, then the slipping cells (slipping_cells.h).
//
// The references. Each angle alone on the log's row timeline (a prediction
// at every row, an update where it has a reading), measurement variance
// sensor std² + taxel pitch²/12, with one of two motion models:
//   CV, white-noise acceleration: state (θ, θ̇), PSD q in rad²/s³;
//   CA, white-noise jerk: state (θ, θ̇, θ̈), F = [[1, dt, dt²/2], [0, 1, dt],
//     [0, 0, 1]], Q = q [[dt⁵/20, dt⁴/8, dt³/6], [dt⁴/8, dt³/3, dt²/2],
//     [dt³/6, dt²/2, dt]], q in rad²/s⁵.
// The state starts at the angle's first reading, the other components 0 with
// a loose prior (std 3 rad/s, 3 rad/s²), so that the first readings' least-
// squares fit takes over; rows before it take that state extrapolated back.
// q runs per angle over 61 log-spaced values, 1e-4 .. 1e6 for both orders.
// The CA grid is not shifted: over 20 runs of every cell, 1 CA best in 480
// (paper case 2) sat at its top. Both orders' bests in the paper's
// constant-rate cells mostly sit at the bottom (q -> 0); extending the grid
// down to 1e-8 changed those references by less than 1 %.
// Per run each angle's filtered and smoothed tracks are computed once per
// order and q (2 x 61 per angle and kind). A (q1, q2) pair is mapped through
// the kinematics, written out on the tracks' precomputed sines and cosines
// (MappedRmse, about 10 µs per pair for 500 rows), giving all groups' (l, l̇,
// d, ḋ, θ̇, p3) RMSEs at once. The search per order and kind
// (PairSearch::CoarseToFine): every second index of both angles (31 x 31
// pairs); for each group its three best local minima there, each refined on
// the full grid (the 5 x 5 pairs around it, then steps to the best of the
// 3 x 3 around until none improves). That maps about a third of the 61 x 61
// pairs; against `--exhaustive` (all of them, twice the run time) on seeds
// 1..3 of every cell it found the same minimum in 1223 of 1224 group-runs,
// the other 1.5 % above. Coordinate descent from the best common q, tried
// first, missed by up to 25 %: d, relative to the first row, is multimodal
// in (q1, q2). The winners are mapped again through cradle's own kinematics
// and cradle::Evaluate, whose RMSEs are reported (a disagreement between the
// two is reported on stderr, as are the bests at the grid's edges). A
// group's reference RMSE is the smaller of the CV and the CA best; the
// table's last column says which order won per group (CA k/N: in k of the N
// runs; ties go to CV).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "benchmark_util.h"
#include "chi_square.h"
#include "cradle/evaluation.h"
#include "cradle/kinematics.h"
#include "cradle/log_estimator.h"
#include "cradle/simulator.h"
#include "slipping_cells.h"
#include "truth_reference.h"
#include "solver/white_noise.h"
#include "util/random.h"

#ifndef CRADLE_BUILD_TYPE
#define CRADLE_BUILD_TYPE "unknown"
#endif

namespace {

using cradle::EstimationMode;
using cradle::Scenario;
using cradle::StateTrajectory;

constexpr double kDegree = 3.14159265358979323846 / 180.0;
using cradle::benchmarks::kGridSize;
using cradle::benchmarks::kGroups;
using cradle::benchmarks::kNumGroups;
using cradle::benchmarks::kNumOrders;
using cradle::benchmarks::kOrderNames;
using cradle::benchmarks::kThetaDotGroup;
using cradle::benchmarks::Reference;
using cradle::benchmarks::ReferenceResult;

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

// Calibration tolerances: per run the true geometry is drawn around the
// cell's model (the nominal) with these stds, while every estimator and the
// references are given the nominal model. Named as cradle::Model's fields
// that state them (GivenModel).
struct Tolerances {
  double arm_radius_std = 0.0;                               // m
  Eigen::Vector2d arm_offset_std = Eigen::Vector2d::Zero();  // m, per axis
  double theta_bias_std = 0.0;                               // rad, per skin
  bool Any() const {
    return arm_radius_std > 0.0 || arm_offset_std.maxCoeff() > 0.0 || theta_bias_std > 0.0;
  }
};

// The targets a consistency cell is held to (ConsistencyTargets).
enum class Targets {
  kNone,
  kGap,  // online l_dot after a sensor's gap
  kRestAndMove,
  kRestAndMoveFast,  // 1 kHz: kRestAndMove's and the model choice's
  kCvPriorSample,
  kCaPriorSample,
  kGeometry,
  kOutliers,
};

struct Cell {
  Cell(std::string name_, Scenario scenario_, bool noise_only_, Targets targets_ = Targets::kNone,
       Tolerances tolerances_ = Tolerances())
      : name(std::move(name_)),
        scenario(std::move(scenario_)),
        noise_only(noise_only_),
        targets(targets_),
        tolerances(tolerances_) {}
  std::string name;
  Scenario scenario;
  // theta1 silent over [gap_start, gap_start + gap_seconds) (0: no gap);
  // the cell's after-gap figures are over the next kAfterGapSeconds.
  double gap_start = 0.0, gap_seconds = 0.0;
  bool noise_only;  // Gaussian noise only: the reference is the best smoother
  Targets targets;  // kNone: the first table's cells
  Tolerances tolerances;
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
  // Slower, single sines (periods 4 and 5 s): theta1 in [117°, 135°], theta2
  // in [45°, 72°], so |sin(theta2 - theta1)| >= 0.7.
  Scenario slow = Base(10.0, 200.0, 1.5);
  slow.theta1_rate.sines = {{0.25, 0.25, 3.14159}};
  slow.theta2_rate.sines = {{0.3, 0.2, 0.0}};
  cells.push_back({"slow sines 200 Hz, 1.5°", slow, true});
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
  taxels.model.taxel_pitch = 1.0 * kDegree;  // the estimators know the skin's pitch
  // The estimators are told the effective std: noise and quantization.
  taxels.model.theta_std = std::sqrt(std::pow(0.25 * kDegree, 2) + std::pow(kDegree, 2) / 12.0);
  cells.push_back({"rocking, 1° taxels + 0.25°", taxels, false});
  Scenario coarse_taxels = Rocking(5.0, 100.0, 0.1);
  coarse_taxels.noise.taxel_pitch = 2.0 * kDegree;
  coarse_taxels.model.taxel_pitch = 2.0 * kDegree;
  coarse_taxels.model.theta_std =
      std::sqrt(std::pow(0.1 * kDegree, 2) + std::pow(2.0 * kDegree, 2) / 12.0);
  cells.push_back({"rocking, 2° taxels + 0.1°", coarse_taxels, false});
  Scenario async_dropouts = Rocking(5.0, 100.0, 1.0);
  async_dropouts.sensor2 = {70.0, 0.005};
  async_dropouts.noise.dropout_fraction = 0.10;
  cells.push_back({"rocking, 1°, async 100/70 Hz + 10 % dropouts", async_dropouts, false});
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

// The consistency cells (run --consistency-runs times, 50 by default): motion
// that is not a sum of sines, and geometry known only to a tolerance.
std::vector<Cell> ConsistencyCells() {
  std::vector<Cell> cells;
  // Both angles rest (0.4-1.2 s) and make minimum-jerk moves (3-12°, 0.6-1.4
  // s) within ±20° of θ(0): about 10 moves per angle in 20 s, 4 in 8 s.
  for (const auto& [duration, rate_hz, noise_deg, name] :
       {std::tuple<double, double, double, const char*>{20.0, 100.0, 1.0,
                                                         "rest-and-move 100 Hz, 1°, 20 s"},
        {8.0, 1000.0, 0.5, "rest-and-move 1 kHz, 0.5°, 8 s"}}) {
    Scenario s = Base(duration, rate_hz, noise_deg);
    s.theta1_rate.rest_and_move.enabled = true;
    s.theta2_rate.rest_and_move.enabled = true;
    cells.push_back({name, s, true, rate_hz > 500.0 ? Targets::kRestAndMoveFast : Targets::kRestAndMove});
  }
  // Samples of the priors themselves, started at rest. The PSDs keep every
  // seed's 4 s clear of the singular configuration and of the link ends: θ's
  // std at 4 s is sqrt(q t³/3) = 0.21 rad (CV) and sqrt(q t⁵/20) = 0.23 rad
  // (CA); at 2.5× (CV) and 3× (CA) these PSDs 2 and 8 of seeds 1..50 fail.
  Scenario cv = Base(4.0, 100.0, 1.0);
  cv.theta1_rate.random_psd = cv.theta2_rate.random_psd = 2e-3;  // rad²/s³
  cells.push_back({"CV prior sample, q = 2e-3 rad²/s³, 100 Hz, 1°, 4 s", cv, true,
                   Targets::kCvPriorSample});
  Scenario ca = Base(4.0, 100.0, 1.0);
  ca.theta1_rate.random_jerk_psd = ca.theta2_rate.random_jerk_psd = 1e-3;  // rad²/s⁵
  cells.push_back({"CA prior sample, q = 1e-3 rad²/s⁵, 100 Hz, 1°, 4 s", ca, true,
                   Targets::kCaPriorSample});
  // The rocking motion on a geometry drawn per run from the tolerances of a
  // robot's arm kinematics and a skin's mounting, together and one at a time
  // (the same draws).
  Tolerances all;
  all.arm_radius_std = 0.002;
  all.arm_offset_std = Eigen::Vector2d(0.005, 0.005);
  all.theta_bias_std = 0.5 * kDegree;
  Tolerances radius, offset, bias;
  radius.arm_radius_std = all.arm_radius_std;
  offset.arm_offset_std = all.arm_offset_std;
  bias.theta_bias_std = all.theta_bias_std;
  const Scenario rocking = Rocking(5.0, 100.0, 1.0);
  cells.push_back({"rocking 100 Hz, 1°, geometry drawn: r_a ± 2 mm, offset ± 5 mm, θ bias ± 0.5°",
                   rocking, true, Targets::kGeometry, all});
  cells.push_back({"rocking 100 Hz, 1°, r_a ± 2 mm", rocking, true, Targets::kGeometry, radius});
  cells.push_back({"rocking 100 Hz, 1°, arm offset ± 5 mm per axis", rocking, true,
                   Targets::kGeometry, offset});
  cells.push_back({"rocking 100 Hz, 1°, θ bias ± 0.5° per skin", rocking, true, Targets::kGeometry,
                   bias});
  // Gross outliers on moving arms: 5 % of the readings uniform within ±0.3
  // and ±0.5 rad of the truth. The references are not robust.
  for (const double amplitude : {0.3, 0.5}) {
    Scenario outliers = Rocking(5.0, 100.0, 1.0);
    outliers.arm_offset_moves = true;
    outliers.arm_offset_x_rate.sines = {{0.03, 0.5, 0.0}};
    outliers.arm_offset_y_rate.sines = {{0.02, 0.4, 1.5}};
    outliers.noise.outlier_fraction = 0.05;
    outliers.noise.outlier_amplitude = amplitude;
    char name[96];
    std::snprintf(name, sizeof(name), "rocking, 1°, arms moving, 5 %% outliers ±%.1f rad", amplitude);
    cells.push_back({name, outliers, false, Targets::kOutliers});
  }
  // A sensor that goes silent for 4 s and returns: theta1 from 3 to 7 s.
  Cell gap("rocking 100 Hz, 1°, θ1 silent 3–7 s, 10 s", Rocking(10.0, 100.0, 1.0), false,
           Targets::kGap);
  gap.gap_start = 3.0;
  gap.gap_seconds = 4.0;
  cells.push_back(gap);
  return cells;
}

// The scenario run `run` simulates: the cell's, its geometry drawn from the
// cell's tolerances (five draws per run from a stream of the run's own,
// whichever tolerances are set, so that cells of one tolerance each share the
// draws of the cell of all three). A biased skin reads θ_true + bias; the
// truth holds the true state.
Scenario TrueScenario(const Cell& cell, int run) {
  Scenario s = cell.scenario;
  const Tolerances& t = cell.tolerances;
  if (!t.Any()) return s;
  cradle::internal::Random random(static_cast<std::uint64_t>(run) ^ 0x2545F4914F6CDD1Dull);
  const double radius = random.Gaussian(), x = random.Gaussian(), y = random.Gaussian();
  const double bias1 = random.Gaussian(), bias2 = random.Gaussian();
  s.model.arm_radius += t.arm_radius_std * radius;
  s.model.arm_offset += t.arm_offset_std.cwiseProduct(Eigen::Vector2d(x, y));
  s.noise.theta_bias = t.theta_bias_std * Eigen::Vector2d(bias1, bias2);
  return s;
}

// The model every estimator and the references are given: the nominal
// geometry, with the cell's tolerances stated (the estimators' σ includes
// them; the references ignore them).
cradle::Model GivenModel(const Cell& cell) {
  cradle::Model model = cell.scenario.model;
  model.arm_radius_std = cell.tolerances.arm_radius_std;
  model.arm_offset_std = cell.tolerances.arm_offset_std;
  model.theta_bias_std = cell.tolerances.theta_bias_std;
  return model;
}


// ---------------------------------------------------------------------------

constexpr double kAfterGapSeconds = 0.5;

struct Accumulator {
  // l_dot's NEES and share inside 2 sigma over the rows in the
  // kAfterGapSeconds after a gap, pooled over runs (a gap cell's).
  double after_gap_nees = 0.0, after_gap_inside = 0.0;
  int after_gap_entries = 0;
  void AddAfterGap(const StateTrajectory& truth, const StateTrajectory& estimate, double begin) {
    for (std::size_t k = 0; k < estimate.rows.size() && k < truth.rows.size(); ++k) {
      const double t = estimate.rows[k].t;
      if (t < begin || t >= begin + kAfterGapSeconds) continue;
      for (const int c : {cradle::StateColumn::kL1Dot, cradle::StateColumn::kL2Dot}) {
        const double std = estimate.rows[k].std[c];
        const double error = estimate.rows[k].value[c] - truth.rows[k].value[c];
        if (!(std > 0.0) || !std::isfinite(error)) continue;
        after_gap_nees += (error / std) * (error / std);
        after_gap_inside += std::abs(error) <= 2.0 * std;
        ++after_gap_entries;
      }
    }
  }
  double AfterGapNees() const {
    return after_gap_entries > 0 ? after_gap_nees / after_gap_entries : std::nan("");
  }
  double AfterGapCoverage() const {
    return after_gap_entries > 0 ? after_gap_inside / after_gap_entries : std::nan("");
  }
  std::array<double, kNumGroups> sum_squared_rmse{};  // mean of per-run MSE -> RMSE
  std::array<double, kNumGroups> nees{}, coverage{};
  std::array<int, kNumGroups> consistency_runs{};  // runs with a NEES of group g
  int runs = 0, failures = 0;
  double seconds = 0.0;

  void Add(const cradle::EvaluationReport& report) {
    ++runs;
    bool failed = false;
    for (int g = 0; g < kNumGroups; ++g) {
      for (const cradle::ErrorMetrics& m : report.groups) {
        if (m.name != kGroups[g]) continue;
        failed = failed || m.non_finite > 0;
        sum_squared_rmse[g] += m.rmse * m.rmse;
        AddConsistency(g, m);
      }
    }
    if (failed) ++failures;  // non-finite outputs in this run
  }
  void AddConsistency(int g, const cradle::ErrorMetrics& m) {
    if (!std::isfinite(m.mean_nees)) return;
    nees[g] += m.mean_nees;
    coverage[g] += m.coverage_2sigma;
    ++consistency_runs[g];
  }
  double Rmse(int g) const { return runs > 0 ? std::sqrt(sum_squared_rmse[g] / runs) : std::nan(""); }
  double Nees(int g) const {
    return consistency_runs[g] > 0 ? nees[g] / consistency_runs[g] : std::nan("");
  }
  double Coverage(int g) const {
    return consistency_runs[g] > 0 ? coverage[g] / consistency_runs[g] : std::nan("");
  }
};

std::string Number(double v, const char* format) {
  if (!std::isfinite(v)) return "-";
  char text[32];
  std::snprintf(text, sizeof(text), format, v);
  return text;
}

// One target for one estimator: each listed group's figure
// (its RMSE divided by the reference's, its NEES, or its share inside 2σ)
// within [low, high].
struct Target {
  enum Figure { kRatio, kNees, kCoverage, kNeesAfterGap, kCoverageAfterGap };
  EstimationMode mode;
  Figure figure;
  std::vector<int> groups;  // kGroups indices
  double low, high;
  std::string text;
};

std::vector<Target> ConsistencyTargets(Targets kind) {
  constexpr double kNone = std::numeric_limits<double>::infinity();
  std::vector<Target> targets;
  for (const EstimationMode mode : {EstimationMode::kBatch, EstimationMode::kOnline}) {
    const bool batch = mode == EstimationMode::kBatch;
    switch (kind) {
      case Targets::kNone:
        break;
      case Targets::kGap:
        if (!batch) {
          targets.push_back({mode, Target::kNeesAfterGap, {1}, 0.0, 1.5,
                             "l̇ NEES over the 0.5 s after the gap ≤ 1.5"});
          targets.push_back({mode, Target::kCoverageAfterGap, {1}, 0.0, kNone,
                             "l̇ in 2σ over the 0.5 s after the gap (no target)"});
        }
        break;
      case Targets::kRestAndMove:
      case Targets::kRestAndMoveFast:
        if (batch && kind == Targets::kRestAndMoveFast) {
          targets.push_back(
              {mode, Target::kRatio, {1, 3}, 0.0, 1.35, "l̇, ḋ ÷ reference smoother ≤ 1.35"});
          targets.push_back(
              {mode, Target::kNees, {1, 3, 4}, 0.4, 1.33, "rate NEES l̇ / ḋ / θ̇ in [0.4, 1.33]"});
        }
        if (batch) {
          targets.push_back({mode, Target::kRatio, {0}, 0.0, 1.10, "l ÷ reference smoother ≤ 1.10"});
          targets.push_back(
              {mode, Target::kRatio, {1, 3}, 0.0, 1.25, "l̇, ḋ ÷ reference smoother ≤ 1.25"});
        } else {
          targets.push_back(
              {mode, Target::kRatio, {0, 1}, 0.0, 1.05, "l, l̇ ÷ reference filter ≤ 1.05"});
        }
        targets.push_back(
            {mode, Target::kNees, {1, 3, 4}, 0.5, 1.33, "rate NEES l̇ / ḋ / θ̇ in [0.5, 1.33]"});
        targets.push_back(
            {mode, Target::kCoverage, {1, 3, 4}, 0.92, kNone, "rates in 2σ l̇ / ḋ / θ̇ ≥ 92 %"});
        break;
      case Targets::kCvPriorSample:
        targets.push_back(
            {mode, Target::kNees, {0, 1, 3, 4}, 0.0, 1.33, "NEES l / l̇ / ḋ / θ̇ ≤ 1.33"});
        targets.push_back(
            {mode, Target::kCoverage, {0, 1, 3, 4}, 0.92, kNone, "in 2σ l / l̇ / ḋ / θ̇ ≥ 92 %"});
        break;
      case Targets::kOutliers:
        if (batch) {
          targets.push_back({mode, Target::kRatio, {1}, 0.0, 0.9,
                             "l̇ ÷ truth-tuned smoother (not robust) ≤ 0.9"});
        }
        break;
      case Targets::kCaPriorSample:
        if (batch) {
          targets.push_back({mode, Target::kRatio, {4}, 0.0, 1.4, "θ̇ ÷ reference smoother ≤ 1.4"});
        }
        targets.push_back(
            {mode, Target::kNees, {0, 1, 3, 4}, 0.75, 1.33, "NEES l / l̇ / ḋ / θ̇ in [0.75, 1.33]"});
        targets.push_back({mode, Target::kCoverage, {0, 1, 3, 4}, 0.92, 0.98,
                           "in 2σ l / l̇ / ḋ / θ̇ in [92, 98] %"});
        break;
      case Targets::kGeometry:
        targets.push_back({mode, Target::kNees, {0, 5}, 0.0, 1.33, "NEES l / p3 ≤ 1.33"});
        targets.push_back({mode, Target::kCoverage, {0, 5}, 0.92, kNone, "in 2σ l / p3 ≥ 92 %"});
        break;
    }
  }
  return targets;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 20, consistency_runs = 50;
  std::string out_dir = "benchmarks/results", only_cells;
  bool exhaustive = false;
  bool slipping_only = false;  // only the slipping cells (slipping_cells.h)
  cradle::EstimatorOptions estimator_options;  // cradle's modes' settings
  std::string command = argv[0];
  for (int i = 1; i < argc; ++i) {
    command += std::string(" ") + argv[i];
    if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
      command += std::string(" ") + argv[i];
    } else if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
      out_dir = argv[++i];
      command += std::string(" ") + argv[i];
    } else if (std::strcmp(argv[i], "--consistency-runs") == 0 && i + 1 < argc) {
      consistency_runs = std::max(2, std::atoi(argv[++i]));
      command += std::string(" ") + argv[i];
    } else if (std::strcmp(argv[i], "--cells") == 0 && i + 1 < argc) {
      only_cells = argv[++i];  // the cells whose name contains it
      command += std::string(" '") + argv[i] + "'";
    } else if (std::strcmp(argv[i], "--motion-model") == 0 && i + 1 < argc) {
      // cradle's modes with another motion_model than the default (the
      // references are unchanged).
      if (!cradle::ParseMotionModelChoice(argv[++i], &estimator_options.prior.motion_model)) {
        std::fprintf(stderr, "unknown motion model '%s'\n", argv[i]);
        return 2;
      }
      command += std::string(" ") + argv[i];
    } else if (std::strcmp(argv[i], "--exhaustive") == 0) {
      exhaustive = true;  // the references' PSDs: every pair of the grid
    } else if (std::strcmp(argv[i], "--slipping-only") == 0) {
      slipping_only = true;
    } else {
      std::fprintf(stderr,
                   "usage: %s [--runs N] [--consistency-runs N] [--cells SUBSTRING] "
                   "[--motion-model NAME] [--out DIR] [--exhaustive] [--slipping-only]\n",
                   argv[0]);
      return 2;
    }
  }
  if (slipping_only) return cradle::benchmarks::RunSlippingCells(runs, out_dir, command) ? 0 : 1;
  const auto start = std::chrono::steady_clock::now();
  const std::vector<EstimationMode> modes = {EstimationMode::kDirect, EstimationMode::kOnline,
                                             EstimationMode::kFixedLag, EstimationMode::kBatch};
  std::ostringstream csv, markdown;
  csv << "cell,estimator,runs,failures";
  for (const char* g : kGroups) csv << ",rmse_" << g;
  for (const char* g : kGroups) csv << ",ratio_direct_" << g << ",ratio_reference_" << g;
  for (const char* g : kGroups) csv << ",nees_" << g << ",coverage_" << g;
  csv << ",seconds";
  for (const char* g : kGroups) csv << ",ca_share_" << g;
  for (const char* g : kGroups) csv << ",rmse_cv_" << g << ",rmse_ca_" << g;
  csv << "\n";
  markdown << "| cell | estimator | l (mm) | l̇ (mm/s) | d (mm) | ḋ (mm/s) | θ̇ (mrad/s) | p3 (mm) "
              "| ÷ direct l, l̇, d, ḋ | ÷ reference l, l̇, d, ḋ | NEES l / l̇ / d | in 2σ l / l̇ / d "
              "| NEES θ̇, in 2σ | failures | reference order l, l̇, d, ḋ, θ̇, p3 |\n"
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- "
              "| --- |\n";
  const double scale[kNumGroups] = {1e3, 1e3, 1e3, 1e3, 1e3, 1e3};
  // The consistency cells' table, its targets and its CSV rows (the first
  // table's columns, then the simulations that failed and the NEES band).
  std::ostringstream consistency_csv, consistency_markdown, targets_markdown;
  consistency_csv << csv.str().substr(0, csv.str().size() - 1)
                  << ",simulation_failures,nees_band_low,nees_band_high\n";
  consistency_markdown
      << "| cell | estimator | runs | l (mm) | l̇ (mm/s) | d (mm) | ḋ (mm/s) | θ̇ (mrad/s) | p3 (mm) "
         "| ÷ reference l, l̇, ḋ, θ̇ | NEES l / l̇ / d / ḋ / θ̇ / p3 | in 2σ l / l̇ / d / ḋ / θ̇ / p3 "
         "(%) | failures |\n"
         "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  targets_markdown << "| cell | estimator | target | measured | NEES 95 % band | |\n"
                      "| --- | --- | --- | --- | --- | --- |\n";
  int targets_hit = 0, targets_missed = 0;
  std::vector<Cell> cells = Cells();
  for (const Cell& cell : ConsistencyCells()) cells.push_back(cell);
  for (const Cell& cell : cells) {
    if (!only_cells.empty() && cell.name.find(only_cells) == std::string::npos) continue;
    const bool consistency = cell.targets != Targets::kNone;
    const int cell_runs = consistency ? consistency_runs : runs;
    int simulation_failures = 0;
    // After the modes: the reference smoother, then the reference filter.
    std::vector<Accumulator> acc(modes.size() + 2);
    // Per reference (smoother, filter) and group: runs in which CA won. Per
    // order: best PSDs (per run, reference, group and angle) at the grid's
    // bottom and top.
    std::array<std::array<int, kNumGroups>, 2> ca_wins{};
    std::array<int, kNumOrders> at_bottom{}, at_top{};
    // Per reference, order and group: the sum over runs of that order's
    // squared best RMSE alone.
    std::array<std::array<std::array<double, kNumGroups>, kNumOrders>, 2> order_squared{};
    for (int run = 1; run <= cell_runs; ++run) {
      cradle::SimulationResult sim;
      std::string error;
      const Scenario truth = TrueScenario(cell, run);
      Scenario given = truth;  // what the estimators and the references know
      given.model = GivenModel(cell);
      if (!cradle::Simulate(truth, static_cast<unsigned long long>(run), &sim, &error)) {
        std::fprintf(stderr, "%s, seed %d: %s\n", cell.name.c_str(), run, error.c_str());
        if (!consistency) return 1;
        ++simulation_failures;  // counted and reported in the table
        continue;
      }
      if (cell.gap_seconds > 0.0) {
        for (cradle::TactileSample& sample : sim.log.samples) {
          if (sample.t >= cell.gap_start && sample.t < cell.gap_start + cell.gap_seconds) {
            sample.theta1 = std::nan("");
          }
        }
      }
      for (std::size_t m = 0; m < modes.size(); ++m) {
        const auto t0 = std::chrono::steady_clock::now();
        StateTrajectory estimate;
        cradle::LogEstimationReport log_report;
        cradle::EvaluationReport report;
        if (!cradle::EstimateLog(given.model, sim.log, modes[m],
                                 estimator_options, &estimate, &log_report, &error) ||
            !cradle::Evaluate(sim.truth, estimate, &report, &error)) {
          ++acc[m].failures;  // a failed solve counts, and the run is left out
          continue;
        }
        acc[m].seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        acc[m].Add(report);
        if (cell.gap_seconds > 0.0) {
          acc[m].AddAfterGap(sim.truth, estimate, cell.gap_start + cell.gap_seconds);
        }
      }
      const std::array<ReferenceResult, 2> reference = Reference(given, sim, exhaustive);
      for (int kind = 0; kind < 2; ++kind) {  // the smoother, then the filter
        Accumulator& ref = acc[modes.size() + kind];
        ++ref.runs;
        ref.AddConsistency(kThetaDotGroup, reference[kind].theta_dot);
        for (int g = 0; g < kNumGroups; ++g) {
          const ReferenceResult& result = reference[kind];
          ref.sum_squared_rmse[g] += result.rmse[g] * result.rmse[g];
          ca_wins[kind][g] += result.order[g];
          for (int order = 0; order < kNumOrders; ++order) {
            order_squared[kind][order][g] += result.order_rmse[order][g] * result.order_rmse[order][g];
            for (int i : result.index[order][g]) {
              if (i == 0) ++at_bottom[order];
              if (i == kGridSize - 1) ++at_top[order];
            }
          }
        }
      }
    }
    for (std::size_t m = 0; m < acc.size(); ++m) {
      const Accumulator& a = acc[m];
      const bool geometry = cell.tolerances.Any();
      const std::string name =
          m < modes.size()    ? cradle::EstimationModeName(modes[m])
          : m == modes.size() ? (geometry ? "reference smoother (truth-tuned CV/CA KF+RTS, nominal geometry)"
                                 : cell.noise_only ? "reference smoother (truth-tuned CV/CA KF+RTS)"
                                                   : "truth-tuned CV/CA KF+RTS (not robust)")
                              : (geometry ? "reference filter (truth-tuned CV/CA KF, nominal geometry)"
                                 : cell.noise_only ? "reference filter (truth-tuned CV/CA KF)"
                                                   : "truth-tuned CV/CA KF (not robust)");
      // The references' winning order per group: CV or CA if unanimous over
      // the runs, else how many runs CA won.
      std::string orders = "-";
      std::array<double, kNumGroups> ca_share;
      std::array<std::array<double, kNumGroups>, kNumOrders> order_rmse;
      ca_share.fill(std::nan(""));
      for (auto& row : order_rmse) row.fill(std::nan(""));
      if (m >= modes.size()) {
        orders.clear();
        for (int g = 0; g < kNumGroups; ++g) {
          const int wins = ca_wins[m - modes.size()][g];
          for (int order = 0; order < kNumOrders; ++order) {
            order_rmse[order][g] = std::sqrt(order_squared[m - modes.size()][order][g] / a.runs);
          }
          ca_share[g] = static_cast<double>(wins) / a.runs;
          orders += g ? ", " : "";
          orders += wins == 0        ? std::string(kOrderNames[0])
                    : wins == a.runs ? std::string(kOrderNames[1])
                                     : std::string(kOrderNames[1]) + " " + std::to_string(wins) +
                                           "/" + std::to_string(a.runs);
        }
      }
      // Smoothers are measured against the reference smoother; online (and
      // the filter itself) against the reference filter.
      const bool causal = (m < modes.size() && modes[m] == EstimationMode::kOnline) ||
                          m == modes.size() + 1;
      const std::size_t reference_index = modes.size() + (causal ? 1 : 0);
      auto ratio = [&](std::size_t other, int g) { return a.Rmse(g) / acc[other].Rmse(g); };
      std::ostringstream& row_csv = consistency ? consistency_csv : csv;
      row_csv << '"' << cell.name << "\"," << name << "," << a.runs << "," << a.failures;
      for (int g = 0; g < kNumGroups; ++g) row_csv << "," << a.Rmse(g);
      for (int g = 0; g < kNumGroups; ++g) {
        row_csv << "," << ratio(0, g) << "," << ratio(reference_index, g);
      }
      for (int g = 0; g < kNumGroups; ++g) row_csv << "," << a.Nees(g) << "," << a.Coverage(g);
      row_csv << "," << a.seconds;
      for (int g = 0; g < kNumGroups; ++g) row_csv << "," << ca_share[g];
      for (int g = 0; g < kNumGroups; ++g) row_csv << "," << order_rmse[0][g] << "," << order_rmse[1][g];
      if (consistency) {
        const cradle::benchmarks::NeesBand band = cradle::benchmarks::NeesBand95(a.runs);
        row_csv << "," << simulation_failures << "," << band.low << "," << band.high;
        consistency_markdown << "| " << cell.name << " | " << name << " | " << a.runs;
        if (simulation_failures > 0) {
          consistency_markdown << " (" << simulation_failures << " simulations failed)";
        }
        for (int g = 0; g < kNumGroups; ++g) {
          consistency_markdown << " | " << Number(scale[g] * a.Rmse(g), "%.3g");
        }
        consistency_markdown << " | ";
        for (int g : {0, 1, 3, 4}) {
          consistency_markdown << (g ? ", " : "") << Number(ratio(reference_index, g), "%.2f");
        }
        consistency_markdown << " | ";
        for (int g = 0; g < kNumGroups; ++g) {
          consistency_markdown << (g ? " / " : "") << Number(a.Nees(g), "%.2f");
        }
        consistency_markdown << " | ";
        for (int g = 0; g < kNumGroups; ++g) {
          consistency_markdown << (g ? " / " : "") << Number(100 * a.Coverage(g), "%.0f");
        }
        consistency_markdown << " | " << a.failures << " |\n";
      }
      row_csv << "\n";
      if (consistency) continue;
      markdown << "| " << cell.name << " | " << name;
      for (int g = 0; g < kNumGroups; ++g) markdown << " | " << Number(scale[g] * a.Rmse(g), "%.3g");
      markdown << " | ";
      for (int g : {0, 1, 2, 3}) markdown << (g ? ", " : "") << Number(ratio(0, g), "%.2f");
      markdown << " | ";
      for (int g : {0, 1, 2, 3}) markdown << (g ? ", " : "") << Number(ratio(reference_index, g), "%.2f");
      markdown << " | " << Number(a.Nees(0), "%.2f") << " / " << Number(a.Nees(1), "%.2f") << " / "
               << Number(a.Nees(2), "%.2f") << " | " << Number(100 * a.Coverage(0), "%.0f") << " / "
               << Number(100 * a.Coverage(1), "%.0f") << " / " << Number(100 * a.Coverage(2), "%.0f")
               << " | " << Number(a.Nees(kThetaDotGroup), "%.2f") << ", "
               << Number(100 * a.Coverage(kThetaDotGroup), "%.0f") << " %"
               << " | " << a.failures << " | " << orders << " |\n";
    }
    // The targets: batch against the reference smoother, online against the
    // reference filter.
    for (const Target& target : ConsistencyTargets(cell.targets)) {
      const std::size_t m = static_cast<std::size_t>(
          std::find(modes.begin(), modes.end(), target.mode) - modes.begin());
      const std::size_t reference_index =
          modes.size() + (target.mode == EstimationMode::kOnline ? 1 : 0);
      std::string measured;
      bool hit = true;
      for (int g : target.groups) {
        const double value =
            target.figure == Target::kRatio ? acc[m].Rmse(g) / acc[reference_index].Rmse(g)
            : target.figure == Target::kNees ? acc[m].Nees(g)
            : target.figure == Target::kNeesAfterGap ? acc[m].AfterGapNees()
            : target.figure == Target::kCoverageAfterGap ? acc[m].AfterGapCoverage()
                                                         : acc[m].Coverage(g);
        hit = hit && value >= target.low && value <= target.high;
        measured += (measured.empty() ? "" : " / ") +
                    (target.figure == Target::kCoverage || target.figure == Target::kCoverageAfterGap
                         ? Number(100 * value, "%.1f")
                         : Number(value, "%.3f"));
      }
      const cradle::benchmarks::NeesBand band = cradle::benchmarks::NeesBand95(acc[m].runs);
      (hit ? targets_hit : targets_missed) += 1;
      targets_markdown << "| " << cell.name << " | " << cradle::EstimationModeName(target.mode)
                       << " | " << target.text << " | " << measured
                       << (target.figure == Target::kCoverage ||
                                   target.figure == Target::kCoverageAfterGap
                               ? " %"
                               : "")
                       << " | "
                       << (target.figure == Target::kNees ? "[" + Number(band.low, "%.2f") + ", " +
                                                                Number(band.high, "%.2f") + "]"
                                                          : std::string())
                       << " | " << (hit ? "hit" : "**miss**") << " |\n";
    }
    std::fprintf(stderr, "done: %s (best PSDs at the grid's bottom / top: CV %d / %d, CA %d / %d of %d)\n",
                 cell.name.c_str(), at_bottom[0], at_top[0], at_bottom[1], at_top[1],
                 cell_runs * 2 * kNumGroups * 2);
  }
  if (cradle::benchmarks::FastMappingMismatches() > 0) {
    std::fprintf(stderr, "warning: the reference search's mapping and cradle's disagreed %d times\n",
                 cradle::benchmarks::FastMappingMismatches());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::ostringstream header;
  header << "Machine: " << cradle::benchmarks::MachineDescription() << "\n\nCommit: "
         << cradle::benchmarks::SourceCommit() << "\n\nBuild type: " << CRADLE_BUILD_TYPE
         << "\n\nCommand: `" << command << "` (" << runs << " runs per cell, seeds 1.." << runs
         << "; " << consistency_runs << " in the consistency cells; " << Number(seconds, "%.0f")
         << " s)\n\n"
         << "RMSE over all runs; ÷ columns are RMSE ratios; NEES is the mean per component "
            "(1 if consistent), 2σ the share of errors inside ±2σ (95 % if consistent); for the "
            "references only θ̇'s, by the winning (θ̇-best) filter's or smoother's own covariance, "
            "what its model claims of its error. The "
            "references are a Kalman filter (causal) and a Kalman filter + RTS smoother per angle, "
            "constant-velocity (CV, white-noise acceleration) or constant-acceleration (CA, "
            "white-noise jerk), whose order and per-angle PSDs (61 log-spaced values from 1e-4 to "
            "1e6, every pair) are picked on the ground truth per quantity and run, mapped through "
            "eqs. 11, 12, 17, 18; the last column says which order won per quantity (CA k/N: in k "
            "of N runs). `online` is divided by the filter, the other estimators by the smoother. "
            "In cells with more than Gaussian noise they are not the best possible and are "
            "labelled not robust. Every estimator is given the same sensor std (in the taxel "
            "cells: the noise and the quantization together).\n\n";
  const cradle::benchmarks::NeesBand band = cradle::benchmarks::NeesBand95(consistency_runs);
  std::ostringstream consistency;
  consistency
      << "\n## Consistency cells\n\n"
      << "Motion that is not a sum of sines, and geometry known only to a tolerance, "
      << consistency_runs << " runs per cell (seeds 1.." << consistency_runs
      << "; a run whose simulation fails is counted in the runs column and left out). "
         "Rest-and-move: each angle rests 0.4-1.2 s, then makes a minimum-jerk move of 3-12° "
         "(random sign, within ±20° of θ(0)) over 0.6-1.4 s, and so on. Prior samples: θ̇ a "
         "random walk (white-noise acceleration, exactly the CV prior) or θ̈ one (white-noise "
         "jerk, exactly the CA prior), started at rest. Geometry: the rocking motion, per run "
         "the true arm radius, arm offset (per axis) and a constant bias of each skin's angle "
         "drawn from Gaussians of the stds in the cell's name (the same draws in the four "
         "cells), the log reading θ_true + bias; every estimator and both references are given "
         "the nominal geometry. The references are those of the first table; ÷ reference "
         "divides `online` by the filter, the others by the smoother.\n\n"
         "NEES is the mean of (error / σ)² over runs × rows × both components, as in the first "
         "table. Its 95 % band, ["
      << Number(band.low, "%.2f") << ", " << Number(band.high, "%.2f")
      << "] for " << consistency_runs
      << " runs, is [χ²_N(0.025) / N, χ²_N(0.975) / N] with N the runs: the rows within a run "
         "are correlated (a geometry's error is one draw for the whole log), so a run counts "
         "as one independent draw, not its rows. A consistent σ gives a NEES inside it 95 % of "
         "the time; outside it the σ is wrong.\n\n"
      << consistency_markdown.str() << "\nTargets (rates: l̇, ḋ, θ̇; hit " << targets_hit << " of "
      << targets_hit + targets_missed << "):\n\n"
      << targets_markdown.str();
  std::printf("%s%s%s", header.str().c_str(), markdown.str().c_str(), consistency.str().c_str());
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  std::ofstream(out_dir + "/accuracy.md") << "# Accuracy benchmark\n\n" << header.str() << markdown.str()
                                          << consistency.str();
  std::ofstream(out_dir + "/accuracy_consistency.csv")
      << "# machine: " << cradle::benchmarks::MachineDescription()
      << "\n# commit: " << cradle::benchmarks::SourceCommit() << "\n# build type: " << CRADLE_BUILD_TYPE
      << "\n# command: " << command << "\n" << consistency_csv.str();
  std::ofstream(out_dir + "/accuracy.csv") << "# machine: " << cradle::benchmarks::MachineDescription() << "\n# commit: "
                                                << cradle::benchmarks::SourceCommit() << "\n# build type: "
                                           << CRADLE_BUILD_TYPE << "\n# command: " << command
                                           << "\n" << csv.str();
  // (With --cells, only when it names slipping cells.)
  if (!only_cells.empty() && std::string("slipping").find(only_cells) == std::string::npos) {
    return 0;
  }
  return cradle::benchmarks::RunSlippingCells(runs, out_dir, command) ? 0 : 1;
}
