// Accuracy and consistency on the bundled four-link person (data/person.yaml:
// the shank hanging from the knee, the thigh on arm 1, the torso on arm 2,
// the head held by a stiff neck), 20 runs a cell (seeds 1..20): rocking
// (the bundled sines) and rest-and-move motion of both driven angles, at
// 100 Hz / 1 deg and 1 kHz / 0.5 deg, Gaussian noise. Per mode (direct,
// online, batch) the RMSE, the mean NEES and the share inside 2 sigma of
// l, d, the knee and the neck, and the head's angle, over every run's rows;
// then the consistency target (l and d NEES in [0.7, 1.33] and at
// least 92 % inside 2 sigma, batch and online) per cell, hit or miss. A run
// whose simulation fails (a contact off its link) is counted and left out.
// Then the contact forces of the window modes (ComputeChainForceRow on each
// row's state and covariance) against the true forces at the truth's rows
// (TrueChainForceRows): RMSE, NEES and the share inside 2 sigma of N and F.
// Last, the window modes' RMSE of the contacted part's l, l_dot, d, d_dot,
// theta_dot against the truth-tuned references of the accuracy benchmark
// (truth_reference.h) run on the same readings: online divided by the
// filter, batch by the smoother, each RMSE over every run's rows.
//
//   build/benchmarks/cradle_person_benchmark > benchmarks/results/person.md
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "benchmark_util.h"
#include "cradle/evaluation.h"
#include "cradle/force_file.h"
#include "cradle/ground_truth.h"
#include "cradle/log_estimator.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"
#include "estimators/contacted_pair.h"
#include "tools/chain_pair.h"
#include "truth_reference.h"

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kRuns = 20;

struct Cell {
  std::string name;
  bool rest_and_move;
  double rate_hz, noise_deg, duration_s;
};

cradle::Scenario CellScenario(const Cell& cell) {
  return cradle::benchmarks::ChainCellScenario("person.yaml", cell.duration_s, cell.rate_hz,
                                               cell.noise_deg, cell.rest_and_move);
}

using Sums = cradle::benchmarks::ErrorSums;

enum Group { kL, kD, kKneeNeck, kHead, kGroups };
const char* const kGroupNames[kGroups] = {"l (mm)", "d (mm)", "knee, neck (mm)", "head (mrad)"};
const double kGroupScale[kGroups] = {1e3, 1e3, 1e3, 1e3};

}  // namespace

int main() {
  const std::vector<Cell> cells = {
      {"rocking 100 Hz, 1°, 5 s", false, 100.0, 1.0, 5.0},
      {"rocking 1 kHz, 0.5°, 5 s", false, 1000.0, 0.5, 5.0},
      {"rest-and-move 100 Hz, 1°, 20 s", true, 100.0, 1.0, 20.0},
      {"rest-and-move 1 kHz, 0.5°, 8 s", true, 1000.0, 0.5, 8.0},
  };
  const cradle::EstimationMode modes[] = {cradle::EstimationMode::kDirect,
                                          cradle::EstimationMode::kOnline,
                                          cradle::EstimationMode::kBatch};
  std::printf("# The four-link person\n\n");
  std::printf("Commit: %s\n\n", cradle::benchmarks::SourceCommit().c_str());
  std::printf(
      "Command: `build/benchmarks/cradle_person_benchmark > benchmarks/results/person.md`\n\n");
  std::printf(
      "data/person.yaml (shank hanging, thigh on arm 1, torso on arm 2, head held by a stiff "
      "neck), %d runs a cell (seeds 1..%d), Gaussian noise only, the model's theta_std the "
      "noise's, default estimator settings. Rocking: the file's sines; rest-and-move: both "
      "driven angles rest 0.4-1.2 s, then move 3-12 deg (minimum jerk, 0.6-1.4 s), within "
      "20 deg of the start. The window modes estimate the thigh and torso as the paper's object "
      "and the knee, neck and head from them (docs/formats.md). RMSE, NEES (mean of (error / "
      "sigma)^2) and the share inside 2 sigma over every run's rows; the head's angle the short "
      "way round. A run whose simulation fails (a contact off its link) is counted in the runs "
      "column and left out.\n\n",
      kRuns, kRuns);
  std::printf(
      "| cell | mode | runs | RMSE l / d / knee, neck / head | NEES l / d / knee, neck / head | in "
      "2σ (%%) l / d / knee, neck / head |\n");
  std::printf("| --- | --- | --- | --- | --- | --- |\n");
  std::vector<std::string> targets, force_lines, reference_lines;
  for (const Cell& cell : cells) {
    const cradle::Scenario scenario = CellScenario(cell);
    std::vector<cradle::ChainSimulationResult> runs;
    int failed = 0;
    for (int seed = 1; seed <= kRuns; ++seed) {
      cradle::ChainSimulationResult result;
      std::string error;
      if (!cradle::SimulateChain(scenario, static_cast<unsigned long long>(seed), &result,
                                 &error)) {
        ++failed;
        continue;
      }
      runs.push_back(std::move(result));
    }
    // The contacted part as the paper's object, its truth and the
    // references (smoother, filter) of each run's readings.
    cradle::Scenario pair_scenario;
    pair_scenario.noise = scenario.noise;
    std::string why;
    if (!cradle::internal::ContactedPairModel(scenario.model, &pair_scenario.model, &why)) {
      std::fprintf(stderr, "%s\n", why.c_str());
      return 1;
    }
    std::vector<cradle::StateTrajectory> pair_truths;
    // Per kind (0 smoother, 1 filter) and group: the sum over runs of the
    // reference's mean squared error.
    double reference_mse[2][cradle::benchmarks::kNumGroups] = {};
    for (const cradle::ChainSimulationResult& truth : runs) {
      cradle::ChainStateTrajectory chain_truth;
      chain_truth.layout = truth.layout;
      chain_truth.t = truth.t;
      chain_truth.value = truth.truth;
      cradle::SimulationResult pair_sim;
      pair_sim.truth = cradle::internal::PairTrajectory(scenario.model, chain_truth);
      for (std::size_t k = 0; k < truth.t.size(); ++k) {
        cradle::TactileSample sample;
        sample.t = truth.t[k];
        sample.theta1 = truth.theta[k][0];
        sample.theta2 = truth.theta[k][1];
        pair_sim.log.samples.push_back(sample);
      }
      const std::array<cradle::benchmarks::ReferenceResult, 2> reference =
          cradle::benchmarks::Reference(pair_scenario, pair_sim, false);
      for (int kind = 0; kind < 2; ++kind) {
        for (int g = 0; g < cradle::benchmarks::kNumGroups; ++g) {
          reference_mse[kind][g] += reference[kind].rmse[g] * reference[kind].rmse[g];
        }
      }
      pair_truths.push_back(std::move(pair_sim.truth));
    }
    for (cradle::EstimationMode mode : modes) {
      Sums sums[kGroups];
      Sums normal, friction;  // over both contacts
      const bool forces = mode != cradle::EstimationMode::kDirect;
      double mse[cradle::benchmarks::kNumGroups] = {};  // summed over runs
      for (std::size_t run = 0; run < runs.size(); ++run) {
        const cradle::ChainSimulationResult& truth = runs[run];
        cradle::TactileLog log;
        for (std::size_t k = 0; k < truth.t.size(); ++k) {
          cradle::TactileSample sample;
          sample.t = truth.t[k];
          sample.theta1 = truth.theta[k][0];
          sample.theta2 = truth.theta[k][1];
          log.samples.push_back(sample);
        }
        cradle::ChainStateTrajectory estimate;
        cradle::LogEstimationReport report;
        std::string error;
        std::vector<cradle::ForceRow> force_rows(log.samples.size());
        cradle::RowStateObserver observer;
        if (forces) {
          observer = [&](std::size_t k, double t, const cradle::StateVector& x,
                         const cradle::StateMatrix& covariance) {
            force_rows[k] = cradle::ComputeChainForceRow(scenario.model, t, x, covariance);
          };
        }
        if (!cradle::EstimateChainLog(scenario.model, log, mode, cradle::EstimatorOptions(),
                                      &estimate, &report, &error, cradle::ProgressCallback(),
                                      observer)) {
          std::fprintf(stderr, "%s: %s\n", cell.name.c_str(), error.c_str());
          return 1;
        }
        if (forces) {
          cradle::EvaluationReport evaluation;
          if (!cradle::Evaluate(pair_truths[run],
                                cradle::internal::PairTrajectory(scenario.model, estimate),
                                &evaluation, &error)) {
            std::fprintf(stderr, "%s: %s\n", cell.name.c_str(), error.c_str());
            return 1;
          }
          for (int g = 0; g < cradle::benchmarks::kNumGroups; ++g) {
            for (const cradle::ErrorMetrics& m : evaluation.groups) {
              if (m.name == cradle::benchmarks::kGroups[g]) mse[g] += m.rmse * m.rmse;
            }
          }
        }
        const cradle::StateLayout& layout = estimate.layout;
        for (std::size_t k = 0; k < truth.t.size(); ++k) {
          const auto add = [&](Group g, int column, bool angle) {
            double e = estimate.value[k][column] - truth.truth[k][column];
            if (angle) e = std::remainder(e, 2.0 * kPi);
            sums[g].Add(e, estimate.std[k][column]);
          };
          for (int c = 0; c < 2; ++c) {
            add(kL, layout.l_column(c), false);
            add(kD, layout.d_column(c), false);
          }
          for (int j : {0, 2}) {
            add(kKneeNeck, layout.joint_x_column(j), false);
            add(kKneeNeck, layout.joint_y_column(j), false);
          }
          add(kHead, layout.hanging_angle_column(1), true);
        }
        if (!forces) continue;
        const std::vector<cradle::ForceRow> true_rows =
            cradle::TrueChainForceRows(scenario.model, truth);
        for (std::size_t k = 0; k < true_rows.size(); ++k) {
          if (!force_rows[k].solved || !true_rows[k].solved) continue;
          const cradle::ContactForceEstimate& e = force_rows[k].estimate;
          const cradle::ContactForces& t = true_rows[k].estimate.forces;
          for (int c = 0; c < 2; ++c) {
            normal.Add(e.forces.normal_force_n(c) - t.normal_force_n(c), e.normal_force_std_n(c));
            friction.Add(e.forces.friction_force_n(c) - t.friction_force_n(c),
                         e.friction_force_std_n(c));
          }
        }
      }
      if (forces) {
        // l, l_dot, d, d_dot, theta_dot: online against the filter, batch
        // against the smoother.
        const int kind = mode == cradle::EstimationMode::kOnline ? 1 : 0;
        std::string ratios;
        for (int g = 0; g < cradle::benchmarks::kThetaDotGroup + 1; ++g) {
          char buffer[32];
          std::snprintf(buffer, sizeof(buffer), "%s%.2f", g ? ", " : "",
                        std::sqrt(mse[g] / reference_mse[kind][g]));
          ratios += buffer;
        }
        reference_lines.push_back("| " + cell.name + " | " + cradle::EstimationModeName(mode) +
                                  " | " + ratios + " |");
        char line[256];
        std::snprintf(line, sizeof(line), "| %s | %s | %.3g / %.3g | %.2f / %.2f | %.1f / %.1f |",
                      cell.name.c_str(), cradle::EstimationModeName(mode), normal.Rmse(),
                      friction.Rmse(), normal.Nees(), friction.Nees(), normal.Inside(),
                      friction.Inside());
        force_lines.push_back(line);
      }
      std::string rmse, nees, inside;
      for (int g = 0; g < kGroups; ++g) {
        char buffer[64];
        std::snprintf(buffer, sizeof(buffer), "%s%.3g", g ? " / " : "",
                      kGroupScale[g] * sums[g].Rmse());
        rmse += buffer;
        std::snprintf(buffer, sizeof(buffer), "%s%.2f", g ? " / " : "", sums[g].Nees());
        nees += buffer;
        std::snprintf(buffer, sizeof(buffer), "%s%.1f", g ? " / " : "", sums[g].Inside());
        inside += buffer;
      }
      std::printf("| %s | %s | %zu of %d | %s | %s | %s |\n", cell.name.c_str(),
                  cradle::EstimationModeName(mode), runs.size(), kRuns, rmse.c_str(), nees.c_str(),
                  inside.c_str());
      if (mode == cradle::EstimationMode::kDirect) continue;
      const bool hit = sums[kL].Nees() >= 0.7 && sums[kL].Nees() <= 1.33 &&
                       sums[kD].Nees() >= 0.7 && sums[kD].Nees() <= 1.33 &&
                       sums[kL].Inside() >= 92.0 && sums[kD].Inside() >= 92.0;
      char line[256];
      std::snprintf(line, sizeof(line), "| %s | %s | %.2f / %.2f | %.1f / %.1f | %s |",
                    cell.name.c_str(), cradle::EstimationModeName(mode), sums[kL].Nees(),
                    sums[kD].Nees(), sums[kL].Inside(), sums[kD].Inside(),
                    hit ? "hit" : "**miss**");
      targets.push_back(line);
    }
    (void)failed;
  }
  std::printf(
      "\nTarget: l and d NEES in [0.7, 1.33] and at least 92 %% inside 2σ, batch and online.\n\n");
  std::printf(
      "| cell | mode | NEES l / d | in 2σ (%%) l / d | |\n| --- | --- | --- | --- | --- |\n");
  for (const std::string& line : targets) std::printf("%s\n", line.c_str());
  std::printf(
      "\nContact forces of the window modes (both contacts; the hanging links' weights as "
      "loads) against the true forces at the truth's rows: RMSE (N), NEES and the share inside "
      "2σ of the normal force N and the friction force F.\n\n");
  std::printf(
      "| cell | mode | RMSE N / F (N) | NEES N / F | in 2σ (%%) N / F |\n| --- | --- | --- | --- "
      "| --- |\n");
  for (const std::string& line : force_lines) std::printf("%s\n", line.c_str());
  std::printf(
      "\nAgainst the truth-tuned references of the accuracy benchmark "
      "(benchmarks/truth_reference.h), run on the same readings of the contacted part "
      "(thigh and torso as the paper's object): per angle a constant-velocity or "
      "constant-acceleration Kalman filter (+ RTS smoother), order and PSDs picked on the "
      "truth per quantity and run, mapped through eqs. 11, 12, 17, 18. RMSE ratio over every "
      "run's rows; online ÷ the filter, batch ÷ the smoother.\n\n");
  std::printf("| cell | mode | ÷ reference l, l̇, d, ḋ, θ̇ |\n| --- | --- | --- |\n");
  for (const std::string& line : reference_lines) std::printf("%s\n", line.c_str());
  return 0;
}
