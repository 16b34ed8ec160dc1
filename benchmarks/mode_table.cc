// Prints, as a Markdown table, the accuracy of every estimation mode on the
// bundled scenarios: each scenario is simulated with its own seed, estimated
// in each mode with default settings, and evaluated against its truth.
//
//   build/benchmarks/cradle_mode_table [DATA_DIR [SCENARIO ...]]
//
// DATA_DIR defaults to data; naming scenarios prints their rows only (the
// README's table is `cradle_mode_table data sample`).
#include <cstdio>
#include <string>
#include <vector>

#include "cradle/evaluation.h"
#include "cradle/log_estimator.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"

namespace {

const cradle::ErrorMetrics* Group(const cradle::EvaluationReport& report, const char* name) {
  for (const cradle::ErrorMetrics& m : report.groups) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string data = argc > 1 ? argv[1] : "data";
  std::vector<std::string> scenarios = {"sample",      "sample_async", "paper_case1",
                                        "paper_case2", "paper_case3",  "paper_velocity"};
  if (argc > 2) scenarios.assign(argv + 2, argv + argc);
  std::printf(
      "| scenario | mode | l RMSE (mm) | l_dot RMSE (mm/s) | d RMSE (mm) | d_dot RMSE (mm/s) | "
      "NEES l / l_dot / d | inside 2 sigma l / l_dot / d |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const std::string& name : scenarios) {
    cradle::Scenario scenario;
    std::string error;
    cradle::SimulationResult sim;
    if (!cradle::LoadScenario(data + "/" + name + ".yaml", &scenario, &error) ||
        !cradle::Simulate(scenario, scenario.seed, &sim, &error)) {
      std::fprintf(stderr, "cradle_mode_table: %s\n", error.c_str());
      return 1;
    }
    for (cradle::EstimationMode mode :
         {cradle::EstimationMode::kDirect, cradle::EstimationMode::kOnline,
          cradle::EstimationMode::kFixedLag, cradle::EstimationMode::kBatch}) {
      cradle::StateTrajectory estimate;
      cradle::LogEstimationReport log_report;
      cradle::EvaluationReport report;
      if (!cradle::EstimateLog(scenario.model, sim.log, mode, scenario.estimator, &estimate,
                               &log_report, &error) ||
          !cradle::Evaluate(sim.truth, estimate, &report, &error)) {
        std::fprintf(stderr, "cradle_mode_table: %s %s: %s\n", name.c_str(),
                     cradle::EstimationModeName(mode), error.c_str());
        return 1;
      }
      const cradle::ErrorMetrics *l = Group(report, "l"), *l_dot = Group(report, "l_dot"),
                                 *d = Group(report, "d"), *d_dot = Group(report, "d_dot");
      std::printf("| %s | %s | %.2f | %.1f | %.2f | %.1f | %.2f / %.2f / %.2f | %.0f / %.0f / %.0f %% |\n",
                  name.c_str(), cradle::EstimationModeName(mode), 1e3 * l->rmse,
                  1e3 * l_dot->rmse, 1e3 * d->rmse, 1e3 * d_dot->rmse, l->mean_nees,
                  l_dot->mean_nees, d->mean_nees, 100 * l->coverage_2sigma,
                  100 * l_dot->coverage_2sigma, 100 * d->coverage_2sigma);
    }
  }
  return 0;
}
