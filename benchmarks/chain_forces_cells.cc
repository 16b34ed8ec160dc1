// The least friction coefficient of objects on three arms (the force file
// of M arms) against its truth, 20 runs a cell: data/draped.yaml (its
// masses) and data/three_arms.yaml with masses (2.0, 1.5, 2.5 kg), rocking
// (the files' sines) and rest-and-move motion at 100 Hz / 1 deg, Gaussian
// noise. Per mode (direct, batch, online) the RMSE, mean NEES and share
// inside 2 sigma of mu_least over every run's rows, its std as `cradle
// estimate --forces` reports it (ComputeChainForceRowOfEstimate: the
// estimated angles' joint covariance in the window modes, each skin's
// stated std in direct mode) and, in the window modes, with the
// correlations between the angles dropped (each angle's own std), for
// comparison. Rows where the truth or the estimate has no finite mu_least
// are left out (counted).
//
//   build/benchmarks/cradle_chain_forces_benchmark > benchmarks/results/chain_forces.md
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "benchmark_util.h"
#include "cradle/chain_state_file.h"
#include "cradle/force_file.h"
#include "cradle/ground_truth.h"
#include "cradle/log_estimator.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"

namespace {

constexpr int kRuns = 20;
constexpr int kMaxSeeds = 400;
// Near a singular configuration (three_arms.yaml's symmetric U) mu_least
// grows without bound and far from linearly in the angles: the last
// column keeps the rows whose true mu_least is at most this.
constexpr double kModerateFriction = 1.0;

struct Object {
  std::string file;
  std::string more_yaml;  // appended to the file
};

struct Cell {
  std::string name;
  bool rest_and_move;
  double duration_s;
};

}  // namespace

int main() {
  const std::vector<Object> objects = {
      {"draped.yaml", ""},
      {"three_arms.yaml", "object:\n  link_masses: [2.0, 1.5, 2.5]\n"}};
  const std::vector<Cell> cells = {{"rocking 100 Hz, 1°, 5 s", false, 5.0},
                                   {"rest-and-move 100 Hz, 1°, 8 s", true, 8.0}};
  const cradle::EstimationMode modes[] = {cradle::EstimationMode::kDirect,
                                          cradle::EstimationMode::kBatch,
                                          cradle::EstimationMode::kOnline};
  const char* const mode_names[] = {"direct", "batch", "online"};
  std::printf("# The least friction of objects on three arms\n\n");
  std::printf("Commit: %s\n\n", cradle::benchmarks::SourceCommit().c_str());
  std::printf(
      "Command: `build/benchmarks/cradle_chain_forces_benchmark > "
      "benchmarks/results/chain_forces.md`\n\n");
  std::printf(
      "mu_least (the least friction coefficient over every force distribution in equilibrium "
      "with N >= 0, the force file of M arms) against its truth at the true angles. "
      "data/draped.yaml (its masses: one degree of freedom) and data/three_arms.yaml with "
      "link masses 2.0, 1.5, 2.5 kg (two degrees of freedom), %d runs a cell (the first "
      "seeds from 1 whose motion the object can make, of at most %d), every skin at 100 Hz "
      "with 1° Gaussian noise known to the model, default estimator settings; rocking: the "
      "files' sines; rest-and-move: the driven angles rest 0.4-1.2 s, then move 3-12° "
      "(minimum jerk). Std as `cradle estimate --forces` reports it: from the estimated "
      "angles' joint covariance in batch and online, each skin's stated std in direct; "
      "\"angles alone\": the same rows with the correlations between the angles dropped (each "
      "angle's own std). Rows without a finite mu_least in the truth or the estimate are left "
      "out (the rows column counts those kept). Near a singular configuration (three_arms.yaml's "
      "symmetric U, which its rest-and-move motion approaches) mu_least grows without bound "
      "and far from linearly in the angles, and a few such rows dominate the RMSE and the NEES: "
      "the last column keeps the rows whose true mu_least is at most 1.\n\n",
      kRuns, kMaxSeeds);
  std::printf(
      "| object | cell | mode | runs | rows | RMSE mu_least | median abs. error | NEES | in 2σ "
      "(%%) | NEES, angles alone | in 2σ (%%), angles alone | true mu_least <= %.0f: rows: "
      "NEES / in 2σ (%%) |\n",
      kModerateFriction);
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const Object& object : objects) {
    for (const Cell& cell : cells) {
      const cradle::Scenario scenario = cradle::benchmarks::ChainCellScenario(
          object.file, cell.duration_s, 100.0, 1.0, cell.rest_and_move, object.more_yaml);
      int seeds = 0;
      const std::vector<cradle::ChainSimulationResult> runs =
          cradle::benchmarks::SimulatingRuns(scenario, kRuns, kMaxSeeds, &seeds);
      std::vector<std::vector<cradle::ChainForceRow>> truths;
      for (const cradle::ChainSimulationResult& run : runs) {
        truths.push_back(cradle::TrueChainForceRowsOfMArms(scenario.model, run));
      }
      for (int m = 0; m < 3; ++m) {
        cradle::benchmarks::ErrorSums reported, alone, moderate;
        std::vector<double> absolute_errors;
        for (std::size_t r = 0; r < runs.size(); ++r) {
          cradle::ChainStateTrajectory estimate;
          cradle::LogEstimationReport report;
          std::string error;
          if (!cradle::EstimateChainLog(scenario.model, cradle::benchmarks::ChainLogOf(runs[r]),
                                        modes[m], cradle::EstimatorOptions(), &estimate,
                                        &report, &error)) {
            std::fprintf(stderr, "%s %s: %s\n", object.file.c_str(), cell.name.c_str(),
                         error.c_str());
            return 1;
          }
          const cradle::StateLayout& layout = estimate.layout;
          const std::vector<cradle::ChainForceRow> forces =
              cradle::ComputeChainForceRowsOfEstimate(scenario.model, estimate);
          for (std::size_t k = 0; k < estimate.t.size(); ++k) {
            const cradle::ChainForceRow& row = forces[k];
            const double error_mu = row.least_friction - truths[r][k].least_friction;
            if (!std::isfinite(error_mu)) continue;
            reported.Add(error_mu, row.least_friction_std);
            absolute_errors.push_back(std::abs(error_mu));
            if (truths[r][k].least_friction <= kModerateFriction) {
              moderate.Add(error_mu, row.least_friction_std);
            }
            if (modes[m] == cradle::EstimationMode::kDirect) continue;
            std::vector<double> theta(layout.contacts()), theta_std(layout.contacts());
            for (int c = 0; c < layout.contacts(); ++c) {
              theta[c] = estimate.value[k][layout.theta_column(c)];
              theta_std[c] = estimate.std[k][layout.theta_column(c)];
            }
            alone.Add(error_mu, cradle::ComputeChainForceRowFromAngles(scenario.model,
                                                                       estimate.t[k], theta,
                                                                       theta_std)
                                    .least_friction_std);
          }
        }
        const bool window = modes[m] != cradle::EstimationMode::kDirect;
        char alone_nees[32] = "-", alone_inside[32] = "-";
        if (window) {
          std::snprintf(alone_nees, sizeof(alone_nees), "%.2f", alone.Nees());
          std::snprintf(alone_inside, sizeof(alone_inside), "%.1f", alone.Inside());
        }
        std::sort(absolute_errors.begin(), absolute_errors.end());
        std::printf(
            "| %s | %s | %s | %zu of %d | %ld | %.3g | %.3g | %.2f | %.1f | %s | %s | %ld: %.2f / "
            "%.1f |\n",
            object.file.c_str(), cell.name.c_str(), mode_names[m], runs.size(), seeds,
            reported.count, reported.Rmse(), absolute_errors[absolute_errors.size() / 2],
            reported.Nees(), reported.Inside(), alone_nees, alone_inside, moderate.count,
            moderate.Nees(), moderate.Inside());
        std::fflush(stdout);
      }
    }
  }
  std::printf("\nMachine: %s\n", cradle::benchmarks::MachineDescription().c_str());
  return 0;
}
