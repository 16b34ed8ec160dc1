#include "slipping_cells.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "benchmark_util.h"
#include "cradle/evaluation.h"
#include "cradle/force_file.h"
#include "cradle/ground_truth.h"
#include "cradle/log_estimator.h"
#include "cradle/simulator.h"
#include "cradle/slip_events.h"
#include "util/median.h"

#ifndef CRADLE_BUILD_TYPE
#define CRADLE_BUILD_TYPE "unknown"
#endif

namespace cradle {
namespace benchmarks {
namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;
const char* const kSectionTitle = "## Slipping cells: contact forces and slip episodes";

// The targets the slipping cells are held to.
constexpr double kNeesLow = 0.7, kNeesHigh = 1.4;
constexpr double kCoverageLow = 0.90, kCoverageHigh = 0.98;
constexpr double kBatchHitRate = 0.95;
constexpr double kFalsePerMinute = 1.0;
constexpr double kOnlineOnsetDelay_s = 0.1;

struct SlippingCell {
  std::string name;
  Scenario scenario;
};

// data/slipping.yaml at `noise_deg` of Gaussian angle noise, known to the
// model. The masses are known exactly (tolerances 0): the simulation's
// object is the nominal one, so a mass tolerance would widen every force
// std without any error behind it and the NEES would say nothing of the
// kinematics' propagation.
bool Cells(std::vector<SlippingCell>* cells) {
  Scenario base;
  std::string error;
  if (!LoadScenario(std::string(CRADLE_SOURCE_DIR) + "/data/slipping.yaml", &base, &error)) {
    std::fprintf(stderr, "slipping cells: %s\n", error.c_str());
    return false;
  }
  base.model.object.link_masses_std_kg.setZero();
  base.model.object.centers_of_mass_std_m.setZero();
  for (const double noise_deg : {1.0, 0.5}) {
    SlippingCell cell;
    char name[64];
    std::snprintf(name, sizeof(name), "slipping, 100 Hz, %g°", noise_deg);
    cell.name = name;
    cell.scenario = base;
    // 1° (0.01745 rad), and 0.5°.
    const double theta_std = noise_deg == 1.0 ? 0.01745 : 0.5 * 0.01745;
    cell.scenario.noise.theta_std = theta_std;
    cell.scenario.model.theta_std = theta_std;
    cells->push_back(cell);
  }
  return true;
}

// ErrorMetrics pooled over runs.
struct Pooled {
  double sum_squared = 0.0, sum_nees = 0.0, inside = 0.0;
  int count = 0, consistency = 0;
  void Add(const ErrorMetrics& m) {
    if (m.count > 0) sum_squared += m.rmse * m.rmse * m.count;
    count += m.count;
    if (m.consistency_count > 0) {
      sum_nees += m.mean_nees * m.consistency_count;
      inside += m.coverage_2sigma * m.consistency_count;
    }
    consistency += m.consistency_count;
  }
  double Rmse() const { return count > 0 ? std::sqrt(sum_squared / count) : std::nan(""); }
  double Nees() const { return consistency > 0 ? sum_nees / consistency : std::nan(""); }
  double Coverage() const { return consistency > 0 ? inside / consistency : std::nan(""); }
};

// One estimator in one cell, over the runs.
struct Totals {
  int runs = 0, failures = 0;
  Pooled n, f, forces, mu;
  int skipped = 0, rows = 0;
  int scored = 0, hits = 0, false_episodes = 0, merged_onsets = 0;
  double duration_s = 0.0;
  std::vector<double> onset_delays_s, distance_errors_m;
  double seconds = 0.0;

  void Add(const ForceEvaluationReport& forces_report, const SlipEventEvaluationReport& events) {
    ++runs;
    for (const ErrorMetrics& m : forces_report.groups) {
      if (m.name == "N") n.Add(m);
      if (m.name == "F") f.Add(m);
      if (m.name == "forces") forces.Add(m);
      if (m.name == "mu_required") mu.Add(m);
    }
    rows += forces_report.rows;
    skipped += forces_report.skipped_singular + forces_report.skipped_opening +
               forces_report.skipped_non_finite;
    scored += events.scored_episodes;
    hits += events.hits;
    false_episodes += events.false_episodes;
    merged_onsets += events.merged_onsets;
    duration_s += events.log_duration_s;
    onset_delays_s.insert(onset_delays_s.end(), events.onset_delays_s.begin(),
                          events.onset_delays_s.end());
    distance_errors_m.insert(distance_errors_m.end(), events.distance_errors_m.begin(),
                             events.distance_errors_m.end());
  }
  double HitRate() const { return scored > 0 ? static_cast<double>(hits) / scored : std::nan(""); }
  double FalsePerMinute() const {
    return duration_s > 0.0 ? 60.0 * false_episodes / duration_s : std::nan("");
  }
  double DistanceRmse() const {
    double sum = 0.0;
    for (double e : distance_errors_m) sum += e * e;
    const double errors = static_cast<double>(distance_errors_m.size());
    return distance_errors_m.empty() ? std::nan("") : std::sqrt(sum / errors);
  }
};

std::string Number(double v, const char* format) {
  if (!std::isfinite(v)) return "-";
  char text[32];
  std::snprintf(text, sizeof(text), format, v);
  return text;
}

std::string Verdict(bool hit) { return hit ? "hit" : "**missed**"; }

bool InRange(double v, double low, double high) { return v >= low && v <= high; }

// One estimator's run: its estimate with forces, scored.
bool RunOne(const Scenario& scenario, const SimulationResult& sim, EstimationMode mode,
            const ForceFile& forces_truth, const std::vector<SlipEpisode>& events_truth,
            ForceEvaluationReport* forces_report, SlipEventEvaluationReport* events_report,
            double* seconds) {
  const Model& model = scenario.model;
  ForceFile forces;
  forces.has_slip_probability = ForceFileHasSlipProbability(model);
  forces.rows.resize(sim.log.samples.size());
  const RowStateObserver observer = [&](std::size_t k, double t, const StateVector& x,
                                        const StateMatrix& covariance) {
    forces.rows[k] = ComputeForceRow(model, t, x, covariance);
  };
  const auto t0 = std::chrono::steady_clock::now();
  StateTrajectory estimate;
  LogEstimationReport report;
  std::string error;
  std::vector<SlipEpisode> events;
  // The online rows are each the causal estimate of its newest sample, so
  // the detector over them is the online detector.
  const bool ok =
      EstimateLog(model, sim.log, mode, EstimatorOptions(), &estimate, &report, &error,
                  ProgressCallback(), observer) &&
      DetectSlipEpisodes(SlipSamplesFromStateRows(estimate.rows, estimate.has_std),
                         SlipEventOptionsFor(model), SlipCrossCovariance(), &events, &error);
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double duration_s = sim.truth.rows.back().t - sim.truth.rows.front().t;
  return ok && EvaluateForces(forces_truth, forces, forces_report, &error) &&
         EvaluateSlipEvents(events_truth, events, duration_s, SlipEventEvaluationOptions(),
                            events_report, &error);
}

// The section's targets table: each target beside the figure it is about.
void Targets(const std::string& cell, const std::vector<EstimationMode>& modes,
             const std::vector<Totals>& totals, std::ostringstream* out) {
  for (std::size_t m = 0; m < modes.size(); ++m) {
    const Totals& a = totals[m];
    const bool batch = modes[m] == EstimationMode::kBatch;
    const bool online = modes[m] == EstimationMode::kOnline;
    if (!batch && !online) continue;
    const std::string who = std::string("| ") + cell + " | " + EstimationModeName(modes[m]) + " | ";
    const auto nees = [&](const char* what, const Pooled& p) {
      *out << who << what << " NEES in [0.7, 1.4] | " << Number(p.Nees(), "%.2f") << " | "
           << Verdict(InRange(p.Nees(), kNeesLow, kNeesHigh)) << " |\n"
           << who << what << " in 2σ 90–98 % | " << Number(100 * p.Coverage(), "%.1f") << " % | "
           << Verdict(InRange(p.Coverage(), kCoverageLow, kCoverageHigh)) << " |\n";
    };
    nees("forces (N, F)", a.forces);
    nees("required friction", a.mu);
    if (batch) {
      *out << who << "hit rate ≥ 95 % (true episodes > 0.2 s) | "
           << Number(100 * a.HitRate(), "%.1f") << " % | " << Verdict(a.HitRate() >= kBatchHitRate)
           << " |\n";
    }
    *out << who << "false episodes ≤ 1 / min | " << Number(a.FalsePerMinute(), "%.2f") << " | "
         << Verdict(a.FalsePerMinute() <= kFalsePerMinute) << " |\n";
    if (online) {
      const double median = internal::Median(a.onset_delays_s);
      *out << who << "onset delay median within 0.1 s | " << Number(median, "%.3f") << " s ("
           << a.onset_delays_s.size() << " onsets, " << a.merged_onsets << " merged) | "
           << Verdict(std::abs(median) <= kOnlineOnsetDelay_s) << " |\n";
    }
  }
}

// accuracy.md without an earlier slipping section, then this one.
void ReplaceSection(const std::string& path, const std::string& section) {
  std::string text;
  {
    std::ifstream in(path);
    std::stringstream buffer;
    buffer << in.rdbuf();
    text = buffer.str();
  }
  const std::size_t at = text.find(kSectionTitle);
  if (at != std::string::npos) text.erase(at);
  if (!text.empty() && text.back() != '\n') text += '\n';
  if (!text.empty()) text += '\n';
  std::ofstream(path) << text << section;
}

}  // namespace

bool RunSlippingCells(int runs, const std::string& out_dir, const std::string& command) {
  std::vector<SlippingCell> cells;
  if (!Cells(&cells)) return false;
  // Before any results file is written (a written one would make it dirty).
  const std::string commit = SourceCommit();
  const auto start = std::chrono::steady_clock::now();
  const std::vector<EstimationMode> modes = {EstimationMode::kDirect, EstimationMode::kOnline,
                                             EstimationMode::kFixedLag, EstimationMode::kBatch};
  std::ostringstream csv, table, targets;
  csv << "cell,estimator,runs,failures,rows,skipped_rows,rmse_N,rmse_F,rmse_forces,nees_N,"
         "nees_F,nees_forces,coverage_N,coverage_F,coverage_forces,rmse_mu,nees_mu,coverage_mu,"
         "scored_episodes,hits,hit_rate,false_episodes,false_per_minute,onset_delay_median_s,"
         "onset_delay_max_s,merged_onsets,distance_errors,distance_rmse_m,seconds\n";
  table << "| cell | estimator | RMSE N, F (N) | NEES N / F / both | in 2σ N / F / both | "
           "RMSE μ | NEES μ | in 2σ μ | hit (> 0.2 s) | false / min | onset median, max (s) "
           "[merged] | distance RMSE (mm) [matched] | failures |\n"
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  targets << "| cell | estimator | target | measured | |\n| --- | --- | --- | --- | --- |\n";
  for (const SlippingCell& cell : cells) {
    std::vector<Totals> totals(modes.size());
    for (int run = 1; run <= runs; ++run) {
      SimulationResult sim;
      std::string error;
      if (!Simulate(cell.scenario, static_cast<unsigned long long>(run), &sim, &error)) {
        std::fprintf(stderr, "%s, seed %d: %s\n", cell.name.c_str(), run, error.c_str());
        return false;
      }
      ForceFile forces_truth;
      forces_truth.rows = TrueForceRows(cell.scenario.model, sim.truth);
      const std::vector<SlipEpisode> events_truth =
          TrueSlipEpisodes(cell.scenario.model, sim.truth);
      for (std::size_t m = 0; m < modes.size(); ++m) {
        ForceEvaluationReport forces_report;
        SlipEventEvaluationReport events_report;
        double seconds = 0.0;
        if (!RunOne(cell.scenario, sim, modes[m], forces_truth, events_truth, &forces_report,
                    &events_report, &seconds)) {
          ++totals[m].failures;
          continue;
        }
        totals[m].seconds += seconds;
        totals[m].Add(forces_report, events_report);
      }
    }
    for (std::size_t m = 0; m < modes.size(); ++m) {
      const Totals& a = totals[m];
      const double median = internal::Median(a.onset_delays_s);
      double max_delay = std::nan("");
      for (double d : a.onset_delays_s) {
        max_delay = std::isnan(max_delay) ? d : std::max(max_delay, d);
      }
      csv << '"' << cell.name << "\"," << EstimationModeName(modes[m]) << "," << a.runs << ","
          << a.failures << "," << a.rows << "," << a.skipped << "," << a.n.Rmse() << ","
          << a.f.Rmse() << "," << a.forces.Rmse() << "," << a.n.Nees() << "," << a.f.Nees() << ","
          << a.forces.Nees() << "," << a.n.Coverage() << "," << a.f.Coverage() << ","
          << a.forces.Coverage() << "," << a.mu.Rmse() << "," << a.mu.Nees() << ","
          << a.mu.Coverage() << "," << a.scored << "," << a.hits << "," << a.HitRate() << ","
          << a.false_episodes << "," << a.FalsePerMinute() << "," << median << "," << max_delay
          << "," << a.merged_onsets << "," << a.distance_errors_m.size() << ","
          << a.DistanceRmse() << "," << a.seconds << "\n";
      table << "| " << cell.name << " | " << EstimationModeName(modes[m]) << " | "
            << Number(a.n.Rmse(), "%.3g") << ", " << Number(a.f.Rmse(), "%.3g") << " | "
            << Number(a.n.Nees(), "%.2f") << " / " << Number(a.f.Nees(), "%.2f") << " / "
            << Number(a.forces.Nees(), "%.2f") << " | " << Number(100 * a.n.Coverage(), "%.1f")
            << " / " << Number(100 * a.f.Coverage(), "%.1f") << " / "
            << Number(100 * a.forces.Coverage(), "%.1f") << " % | " << Number(a.mu.Rmse(), "%.3g")
            << " | " << Number(a.mu.Nees(), "%.2f") << " | "
            << Number(100 * a.mu.Coverage(), "%.1f") << " % | " << a.hits << " / " << a.scored
            << " (" << Number(100 * a.HitRate(), "%.1f") << " %) | " << Number(a.FalsePerMinute(), "%.2f") << " | " << Number(median, "%.3f")
            << ", " << Number(max_delay, "%.3f") << " [" << a.merged_onsets << "] | "
            << Number(1e3 * a.DistanceRmse(), "%.3g") << " [" << a.distance_errors_m.size()
            << "] | " << a.failures << " |\n";
    }
    Targets(cell.name, modes, totals, &targets);
    std::fprintf(stderr, "done: %s\n", cell.name.c_str());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::ostringstream section;
  section
      << kSectionTitle << "\n\nMachine: " << MachineDescription() << "\n\nCommit: "
      << commit << "\n\nBuild type: " << CRADLE_BUILD_TYPE << "\n\nCommand: `" << command
      << "` (" << runs << " runs per cell, seeds 1.." << runs << ", " << Number(seconds, "%.0f")
      << " s)\n\n"
      << "data/slipping.yaml (5 s at 100 Hz; both contacts rest, slide out and back, and rest, "
         "twice, sliding where the friction cannot hold them) with its object, the masses known "
         "exactly (the simulation's masses are the nominal ones), at the given Gaussian angle "
         "noise, known to the model. "
         "Truth: the quasi-static forces at the true θ, l and the maximal runs of rows with true "
         "|ḋ_i| > 0.01 m/s (cradle simulate --forces-truth, --events-truth). Forces: RMSE, mean "
         "NEES and share inside ±2σ of N1, N2 (N), F1, F2 (F) and both kinds together, pooled "
         "over the runs; rows singular or with an opening contact left out. Episodes: each "
         "estimator's rows through the slip detector (online: the causal one), a hit an "
         "estimated episode of the same contact overlapping a true episode longer than 0.2 s, a "
         "false episode one overlapping no true episode of its contact, the onset delay the "
         "estimated start minus the true start of each hit (merged: hits whose estimated episode "
         "began in an earlier true episode and held on through the brief true hold between "
         "them: no onset of their own), the distance error the estimated minus the true "
         "distance slid of the hits matched one to one (matched). The episodes' distance std "
         "is a bound (no cross-covariance), so no distance NEES. The scenario holds about "
         "0.5 s at each rest and pauses a slide for a single row where the rates reverse (two "
         "true episodes, the second merged, unless the estimate sees that row). Where the std "
         "of ḋ is several times the 0.01 m/s threshold (direct, and online at 1°), P(|ḋ| > v) "
         "stays near 1 even at ḋ = 0, so the detector opens at the log's start, before the "
         "true onset, and holds on through the reversal (merged).\n\n"
      << table.str() << "\nTargets:\n\n" << targets.str();
  std::printf("\n%s", section.str().c_str());
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  ReplaceSection(out_dir + "/accuracy.md", section.str());
  std::ofstream(out_dir + "/slipping.csv") << "# machine: " << MachineDescription()
                                           << "\n# commit: " << commit
                                           << "\n# build type: " << CRADLE_BUILD_TYPE
                                           << "\n# command: " << command << "\n" << csv.str();
  return true;
}

}  // namespace benchmarks
}  // namespace cradle
