// The `cradle` command-line tool: simulate, estimate, evaluate.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "CLI/CLI.hpp"
#include "cradle/evaluation.h"
#include "cradle/log_estimator.h"
#include "cradle/model.h"
#include "cradle/plot.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"

namespace {

int Fail(const std::string& message) {
  std::cerr << "cradle: error: " << message << "\n";
  return 1;
}

struct SimulateArgs {
  std::string scenario, truth, log;
  unsigned long long seed = 0;
  bool seed_given = false;
};

int RunSimulate(const SimulateArgs& args) {
  cradle::Scenario scenario;
  std::string error;
  if (!cradle::LoadScenario(args.scenario, &scenario, &error)) return Fail(error);
  cradle::SimulationResult result;
  const unsigned long long seed = args.seed_given ? args.seed : scenario.seed;
  if (!cradle::Simulate(scenario, seed, &result, &error)) {
    return Fail(args.scenario + ": " + error);
  }
  if (!cradle::WriteSimulation(result, args.truth, args.log, &error)) {
    return Fail(error);
  }
  std::cerr << "cradle: simulated " << result.log.samples.size() << " rows (seed " << seed
            << "): truth " << args.truth << ", log " << args.log << "\n";
  return 0;
}

struct EstimateArgs {
  std::string model, log, out, mode = "batch";
  int window = 0;  // 0: the model file's estimator.window_size
  bool quiet = false;
};

int RunEstimate(const EstimateArgs& args) {
  cradle::Model model;
  cradle::TactileLog log;
  std::string error;
  if (!cradle::LoadModel(args.model, &model, &error)) return Fail(error);
  if (!cradle::ReadTactileLog(args.log, &log, &error)) return Fail(error);
  cradle::EstimationMode mode = cradle::EstimationMode::kOnline;
  cradle::ParseEstimationMode(args.mode, &mode);  // CLI11 checked the name
  cradle::EstimatorOptions options = model.estimator;
  if (args.window > 0) options.window_size = args.window;
  if (!options.IsValid(&error)) return Fail(error);
  // Long logs show their progress on stderr.
  const bool show_progress = !args.quiet && log.samples.size() >= 20000;
  cradle::ProgressCallback progress;
  if (show_progress) {
    progress = [](std::size_t done, std::size_t total) {
      std::fprintf(stderr, "\rcradle: %zu / %zu rows (%.0f %%)", done, total,
                   100.0 * static_cast<double>(done) / static_cast<double>(total));
      if (done == total) std::fprintf(stderr, "\n");
    };
  }
  cradle::StateTrajectory estimate;
  cradle::LogEstimationReport report;
  if (!cradle::EstimateLog(model, log, mode, options, &estimate, &report, &error, progress)) {
    return Fail(args.log + ": " + error);
  }
  if (!cradle::WriteStateFile(args.out, estimate, &error)) return Fail(error);
  if (!args.quiet) {
    std::cerr << "cradle: " << args.mode << " estimate of " << estimate.rows.size()
              << " rows written to " << args.out;
    if (mode != cradle::EstimationMode::kDirect) std::cerr << " (" << report.BriefReport() << ")";
    std::cerr << "\n";
  }
  return 0;
}

struct EvaluateArgs {
  std::string truth, estimate;
  bool json = false;
};

int RunEvaluate(const EvaluateArgs& args) {
  cradle::StateTrajectory truth, estimate;
  std::string error;
  if (!cradle::ReadStateFile(args.truth, &truth, &error)) return Fail(error);
  if (!cradle::ReadStateFile(args.estimate, &estimate, &error)) return Fail(error);
  cradle::EvaluationReport report;
  if (!cradle::Evaluate(truth, estimate, &report, &error)) {
    return Fail(args.estimate + " against " + args.truth + ": " + error);
  }
  std::cout << (args.json ? report.Json() : report.Table());
  return 0;
}

struct PlotArgs {
  std::string model, truth, out;
  std::vector<std::string> estimates, labels;
};

int RunPlot(const PlotArgs& args) {
  cradle::Model model;
  std::string error;
  if (!cradle::LoadModel(args.model, &model, &error)) return Fail(error);
  if (!args.labels.empty() && args.labels.size() != args.estimates.size()) {
    return Fail("give one --label per --estimate (" + std::to_string(args.estimates.size()) +
                " estimates, " + std::to_string(args.labels.size()) + " labels)");
  }
  cradle::StateTrajectory truth;
  if (!args.truth.empty() && !cradle::ReadStateFile(args.truth, &truth, &error)) {
    return Fail(error);
  }
  std::vector<cradle::PlotSeries> estimates;
  for (std::size_t i = 0; i < args.estimates.size(); ++i) {
    cradle::PlotSeries series;
    // The legend: the label given, else the file name without its extension.
    series.label = args.labels.empty() ? std::filesystem::path(args.estimates[i]).stem().string()
                                       : args.labels[i];
    if (!cradle::ReadStateFile(args.estimates[i], &series.trajectory, &error)) return Fail(error);
    estimates.push_back(std::move(series));
  }
  std::vector<std::string> written;
  if (!cradle::WriteFigures(model, args.truth.empty() ? nullptr : &truth, estimates, args.out,
                            cradle::PlotOptions(), &written, &error)) {
    return Fail(error);
  }
  std::cerr << "cradle: wrote " << written.size() << " figures to " << args.out << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "cradle: how a two-link object held in both arms lies and slips, estimated from the\n"
      "contact angles reported by the arms' tactile skins (Zyada 2009, eqs. 7-18)."};
  app.set_version_flag("--version", "cradle 0.1.0");
  app.require_subcommand(0, 1);

  SimulateArgs simulate;
  CLI::App* simulate_cmd = app.add_subcommand(
      "simulate", "Simulate a scenario: write its ground truth and a noisy tactile log");
  simulate_cmd->add_option("--scenario", simulate.scenario, "Scenario file (YAML)")
      ->required()
      ->check(CLI::ExistingFile);
  simulate_cmd->add_option("--truth", simulate.truth, "Ground-truth state file to write (CSV)")
      ->required();
  simulate_cmd->add_option("--log", simulate.log, "Tactile log to write (CSV)")->required();
  simulate_cmd->add_option("--seed", simulate.seed,
                           "Seed of the sensor noise (default: the scenario's `seed`, else 1)");

  EstimateArgs estimate;
  CLI::App* estimate_cmd =
      app.add_subcommand("estimate", "Estimate configuration, velocities and slip from a log");
  estimate_cmd->add_option("--model", estimate.model, "Model file (YAML)")
      ->required()
      ->check(CLI::ExistingFile);
  estimate_cmd->add_option("--log", estimate.log, "Tactile log (CSV)")
      ->required()
      ->check(CLI::ExistingFile);
  estimate_cmd->add_option("--out", estimate.out, "Estimate to write (state CSV with _std)")
      ->required();
  estimate_cmd
      ->add_option("--mode", estimate.mode,
                   "online: each row's newest-sample estimate as it arrived (causal);\n"
                   "fixed-lag: each row as it left the window (smoothed by --window rows);\n"
                   "batch: the whole log as one least-squares problem;\n"
                   "direct: the paper's per-sample solve of eqs. 11 and 17 (baseline)")
      ->check(CLI::IsMember({"online", "fixed-lag", "batch", "direct"}))
      ->capture_default_str();
  estimate_cmd->add_option("--window", estimate.window,
                           "Samples in the online / fixed-lag window (default: the model "
                           "file's estimator.window_size, else 50)")
      ->check(CLI::Range(2, 100000));
  estimate_cmd->add_flag("--quiet", estimate.quiet, "No summary or progress on stderr");

  EvaluateArgs evaluate;
  CLI::App* evaluate_cmd = app.add_subcommand(
      "evaluate", "RMSE, NEES and 2-sigma coverage of an estimate against ground truth");
  evaluate_cmd->add_option("--truth", evaluate.truth, "Ground-truth state file (CSV)")
      ->required()
      ->check(CLI::ExistingFile);
  evaluate_cmd->add_option("--estimate", evaluate.estimate, "Estimate state file (CSV)")
      ->required()
      ->check(CLI::ExistingFile);
  evaluate_cmd->add_flag("--json", evaluate.json, "Print JSON instead of a table");

  PlotArgs plot;
  CLI::App* plot_cmd = app.add_subcommand(
      "plot", "Figures (PNG and SVG) of a truth and estimates, after the paper's Figs. 4-7");
  plot_cmd->add_option("--model", plot.model, "Model file (YAML): arm and link geometry")
      ->required()
      ->check(CLI::ExistingFile);
  plot_cmd->add_option("--truth", plot.truth, "Ground-truth state file (CSV), optional")
      ->check(CLI::ExistingFile);
  plot_cmd->add_option("--estimate", plot.estimates, "Estimate state file (CSV); repeatable")
      ->check(CLI::ExistingFile);
  plot_cmd->add_option("--label", plot.labels,
                       "Legend label of each --estimate, in order (default: the file name)");
  plot_cmd->add_option("--out", plot.out, "Directory for the figures (created if missing)")
      ->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every usage error exits 2.
    return app.exit(e) == 0 ? 0 : 2;
  }
  simulate.seed_given = simulate_cmd->count("--seed") > 0;

  if (*simulate_cmd) return RunSimulate(simulate);
  if (*estimate_cmd) return RunEstimate(estimate);
  if (*evaluate_cmd) return RunEvaluate(evaluate);
  if (*plot_cmd) return RunPlot(plot);
  std::cout << app.help();
  return 0;
}
