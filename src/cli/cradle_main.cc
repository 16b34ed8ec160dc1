// The `cradle` command-line tool: simulate, estimate, evaluate, plot.
#include <malloc.h>
#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "CLI/CLI.hpp"
#include "cradle/direct_estimator.h"
#include "cradle/evaluation.h"
#include "cradle/force_file.h"
#include "cradle/ground_truth.h"
#include "cradle/log_estimator.h"
#include "cradle/model.h"
#include "cradle/plot.h"
#include "cradle/scenario.h"
#include "cradle/simulator.h"
#include "cradle/slip_events.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"
#include "cradle/version.h"
#include "estimators/contacted_pair.h"
#include "tools/chain_pair.h"
#include "util/atomic_file.h"
#include "util/output_checks.h"
#include "util/output_stream.h"

namespace {

// Bad input (a file's contents, an output that cannot be written): exit 1.
// A pipe output whose reader has gone (`cradle estimate --out - | head`) is
// no error: the run ends quietly, killed by SIGPIPE as `seq` would be (exit
// status 141 in a shell), its temporary files removed.
int Fail(const std::string& message) {
  if (cradle::internal::OutputReaderGone()) {
    cradle::internal::RemoveTemporaryFiles();
    ::signal(SIGPIPE, SIG_DFL);
    ::raise(SIGPIPE);
  }
  std::cerr << "cradle: error: " << message << "\n";
  return 1;
}

// A bad command line: exit 2, with where to look.
int UsageError(const std::string& message, const std::string& subcommand) {
  std::cerr << "cradle: error: " << message << " (see 'cradle"
            << (subcommand.empty() ? "" : " " + subcommand) << " --help')\n";
  return 2;
}

void Warn(const std::string& message) { std::cerr << "cradle: warning: " << message << "\n"; }

std::string Shown(const std::string& path) { return path == "-" ? "stdout" : path; }

// An input file must exist and not be a directory (a FIFO or /dev/stdin is
// fine: it is read as a stream).
const CLI::Validator kInputFile(
    [](std::string& path) {
      struct stat st {};
      if (::stat(path.c_str(), &st) != 0) return path + ": no such file";
      if (S_ISDIR(st.st_mode)) return path + ": is a directory, not a file";
      return std::string();
    },
    "FILE");

// The same, or "-" for standard input.
const CLI::Validator kInputFileOrStdin(
    [](std::string& path) {
      if (path == "-") return std::string();
      struct stat st {};
      if (::stat(path.c_str(), &st) != 0) return path + ": no such file";
      if (S_ISDIR(st.st_mode)) return path + ": is a directory, not a file";
      return std::string();
    },
    "FILE|-");

using cradle::internal::NamedPath;

// The shared output checks (output_checks.h), failing the run with their
// message.
bool RefuseOverwritingInputs(const std::vector<NamedPath>& inputs,
                             const std::vector<NamedPath>& outputs, int* exit_code) {
  std::string error;
  if (cradle::internal::CheckOutputsAreNotInputs(inputs, outputs, &error)) return false;
  *exit_code = Fail(error);
  return true;
}

// All of the tool's checks (CheckOutputs), in its order.
bool RefuseUnsafeOutputs(const std::vector<NamedPath>& inputs,
                         const std::vector<NamedPath>& outputs, int* exit_code) {
  std::string error;
  if (cradle::internal::CheckOutputs(inputs, outputs, &error)) return false;
  *exit_code = Fail(error);
  return true;
}

struct SimulateArgs {
  std::string scenario, truth, log;
  std::string forces_truth, events_truth;  // optional outputs; empty: not written
  unsigned long long seed = 0;
  bool seed_given = false;
};

// An object of N links on M arms: its truth and log and, on two arms, its
// true forces and slip episodes.
int RunSimulateChain(const SimulateArgs& args, const cradle::Scenario& scenario) {
  const cradle::Model& model = scenario.model;
  cradle::ChainSimulationResult result;
  std::string error;
  const unsigned long long seed = args.seed_given ? args.seed : scenario.seed;
  // What the ground truth cannot hold is refused before simulating.
  cradle::GroundTruthPaths extra;
  extra.forces = args.forces_truth;
  extra.events = args.events_truth;
  if (!cradle::CanWriteChainGroundTruth(model, extra, &error)) {
    return UsageError(args.scenario + ": " + error, "simulate");
  }
  if (!cradle::SimulateChain(scenario, seed, &result, &error)) {
    return Fail(args.scenario + ": " + error);
  }
  if (!cradle::WriteChainSimulation(model, result, args.truth, args.log, extra, &error)) {
    return Fail(error);
  }
  std::cerr << "cradle: simulated " << result.t.size() << " rows of an object of "
            << model.chain.links() << " links on " << model.chain.contact_count()
            << " arms (seed " << seed << "): truth " << Shown(args.truth) << ", log "
            << Shown(args.log);
  if (!args.forces_truth.empty()) std::cerr << ", true forces " << Shown(args.forces_truth);
  if (!args.events_truth.empty()) std::cerr << ", true slip episodes " << Shown(args.events_truth);
  std::cerr << "\n";
  return 0;
}

int RunSimulate(const SimulateArgs& args) {
  if (cradle::internal::SameFile(args.truth, args.log)) {
    return Fail("--truth " + args.truth + " and --log " + args.log +
                " are the same file; give each output its own path (nothing was written)");
  }
  std::vector<NamedPath> inputs(1), outputs(2);
  inputs[0] = {"--scenario", args.scenario};
  outputs[0] = {"--truth", args.truth};
  outputs[1] = {"--log", args.log};
  if (!args.forces_truth.empty()) outputs.push_back({"--forces-truth", args.forces_truth});
  if (!args.events_truth.empty()) outputs.push_back({"--events-truth", args.events_truth});
  int code = 0;
  if (RefuseUnsafeOutputs(inputs, outputs, &code)) return code;
  cradle::Scenario scenario;
  std::string error;
  if (!cradle::LoadScenario(args.scenario, &scenario, &error)) return Fail(error);
  if (scenario.model.is_chain()) return RunSimulateChain(args, scenario);
  if (!args.forces_truth.empty() && !scenario.model.has_object) {
    return UsageError("--forces-truth needs the scenario's 'object:' section (link_masses, "
                      "optionally centers_of_mass, gravity, friction), which " + args.scenario +
                          " does not have (nothing was written)",
                      "simulate");
  }
  cradle::SimulationResult result;
  const unsigned long long seed = args.seed_given ? args.seed : scenario.seed;
  if (!cradle::Simulate(scenario, seed, &result, &error)) {
    return Fail(args.scenario + ": " + error);
  }
  cradle::GroundTruthPaths extra;
  extra.forces = args.forces_truth;
  extra.events = args.events_truth;
  if (!cradle::WriteSimulation(scenario.model, result, args.truth, args.log, extra, &error)) {
    return Fail(error);
  }
  std::cerr << "cradle: simulated " << result.log.samples.size() << " rows (seed " << seed
            << "): truth " << Shown(args.truth) << ", log " << Shown(args.log);
  if (!args.forces_truth.empty()) std::cerr << ", true forces " << Shown(args.forces_truth);
  if (!args.events_truth.empty()) std::cerr << ", true slip episodes " << Shown(args.events_truth);
  std::cerr << "\n";
  return 0;
}

struct EstimateArgs {
  std::string model, log, out, mode = "batch";
  std::string forces, events;  // optional outputs; empty: not written
  int window = 0;  // 0: the model file's estimator.window.size
  bool window_given = false;
  int threads = 0;  // 0: the model file's estimator.batch.threads
  bool threads_given = false;
  bool quiet = false;
};

// A window longer than the log keeps every sample: what the whole log
// allows, which the user may not expect of a window.
void WarnIfWindowCoversTheLog(const EstimateArgs& args, const cradle::LogEstimationReport& report,
                              std::size_t rows) {
  if (static_cast<std::size_t>(report.window_samples) <= rows) return;
  const std::string from =
      args.window_given       ? std::string("from --window")
      : report.window_derived ? "derived from the prior"
      : report.window_default ? "the online default"
                              : "from estimator.window_size in " + args.model;
  Warn("the window (" + std::to_string(report.window_samples) + " samples, " + from +
       ") is longer than the log (" + std::to_string(rows) +
       " rows): every sample stays in the window");
}

// A row's forces from its state: the paper's object's, or those of the
// contacted part of an object of N links (the state is that part's).
cradle::ForceRow ForceRowOf(const cradle::Model& model, double t, const cradle::StateVector& x,
                            const cradle::StateMatrix& covariance) {
  return model.is_chain() ? cradle::ComputeChainForceRow(model, t, x, covariance)
                          : cradle::ComputeForceRow(model, t, x, covariance);
}

// Whether `model`'s force file is that of M arms: an object of N links whose
// contacted part is not the paper's object.
bool HasForcesOfMArms(const cradle::Model& model) {
  std::string why_not;
  return model.is_chain() && !cradle::ChainForcesApply(model, &why_not);
}

// The --forces and --events files of an estimate, written through the same
// machinery as --out: a regular file appears whole when Commit succeeds and
// not at all otherwise; a pipe gets each row as it is computed.
class ForceAndEventFiles {
 public:
  ForceAndEventFiles(const EstimateArgs& args, const cradle::Model& model)
      : args_(args),
        model_(model),
        has_slip_probability_(cradle::ForceFileHasSlipProbability(model)),
        angle_forces_(HasForcesOfMArms(model)),
        detector_(cradle::SlipEventOptionsFor(model)) {}

  bool wants_forces() const { return !args_.forces.empty(); }
  bool wants_events() const { return !args_.events.empty(); }

  // Opens the files asked for and writes their headers.
  bool Open(std::string* error) {
    return (!wants_forces() ||
            (forces_.Open(args_.forces, error) &&
             forces_.Write(angle_forces_
                               ? cradle::FormatChainForceHeader(model_.chain.contact_count())
                               : cradle::FormatForceHeader(has_slip_probability_),
                           error))) &&
           (!wants_events() || (events_.Open(args_.events, error) &&
                                events_.Write(cradle::FormatSlipEpisodeHeader(), error)));
  }

  // One row's forces, computed from its state and covariance.
  bool AddForces(std::size_t, double t, const cradle::StateVector& x,
                 const cradle::StateMatrix& covariance, std::string* error) {
    text_.clear();
    cradle::AppendForceRow(ForceRowOf(model_, t, x, covariance), has_slip_probability_, &text_);
    return forces_.Write(text_, error);
  }

  // One row's forces of M arms (ComputeChainForceRowOfEstimate).
  bool AddAngleForces(const cradle::StateLayout& layout, const cradle::ChainStateRow& row,
                      std::string* error) {
    text_.clear();
    cradle::AppendChainForceRow(
        cradle::ComputeChainForceRowOfEstimate(model_, layout, row.t, row.value,
                                               row.theta_covariance),
        &text_);
    return forces_.Write(text_, error);
  }

  // Online: the causal detector on each row as it arrives; an episode is
  // written when the row that closes it arrives.
  bool AddRow(const cradle::StateRow& row, std::string* error) {
    cradle::SlipDetectorUpdate update;
    if (!detector_.Add(cradle::SlipSamplesFromStateRows({row}, true).front(), &update, error)) {
      return false;
    }
    return WriteEpisodes(update.closed, error);
  }

  // Online, at the end of the log: the episodes still open.
  bool FinishRows(std::string* error) {
    std::vector<cradle::SlipEpisode> open;
    detector_.Finish(&open);
    return WriteEpisodes(open, error);
  }

  // Offline: every row's forces (observed while estimating; of M arms:
  // `arm_force_rows`) and the episodes of the whole estimate
  // (DetectSlipEpisodes, the same detector).
  bool WriteAll(const std::vector<cradle::ForceFileRow>& force_rows,
                const std::vector<cradle::ChainForceRow>& arm_force_rows,
                const cradle::StateTrajectory& estimate, std::string* error) {
    const std::size_t n = angle_forces_ ? arm_force_rows.size() : force_rows.size();
    for (std::size_t k = 0; wants_forces() && k < n; ++k) {
      if (text_.size() > (std::size_t{1} << 20)) {
        if (!forces_.Write(text_, error)) return false;
        text_.clear();
      }
      if (angle_forces_) {
        cradle::AppendChainForceRow(arm_force_rows[k], &text_);
      } else {
        cradle::AppendForceRow(force_rows[k], &text_);
      }
    }
    if (wants_forces() && !forces_.Write(text_, error)) return false;
    if (!wants_events()) return true;
    std::vector<cradle::SlipEpisode> episodes;
    return cradle::DetectSlipEpisodes(
               cradle::SlipSamplesFromStateRows(estimate.rows, estimate.has_std),
               cradle::SlipEventOptionsFor(model_), cradle::SlipCrossCovariance(), &episodes,
               error) &&
           WriteEpisodes(episodes, error);
  }

  bool Commit(std::string* error) {
    return (!wants_forces() || forces_.Commit(error)) &&
           (!wants_events() || events_.Commit(error));
  }

  std::size_t episodes() const { return episodes_; }

 private:
  bool WriteEpisodes(const std::vector<cradle::SlipEpisode>& episodes, std::string* error) {
    if (episodes.empty()) return true;
    text_.clear();
    for (const cradle::SlipEpisode& e : episodes) cradle::AppendSlipEpisode(e, &text_);
    episodes_ += episodes.size();
    return events_.Write(text_, error);
  }

  const EstimateArgs& args_;
  const cradle::Model& model_;
  const bool has_slip_probability_;
  const bool angle_forces_;  // the force file of M arms (AddAngleForces)
  cradle::SlipEventDetector detector_;
  cradle::internal::OutputStream forces_, events_;
  std::string text_;
  std::size_t episodes_ = 0;
};

// What the summary line adds for the extra files.
std::string ExtraOutputsNote(const EstimateArgs& args, const ForceAndEventFiles& files) {
  std::string note;
  if (!args.forces.empty()) note += ", forces to " + Shown(args.forces);
  if (!args.events.empty()) {
    note += ", " + std::to_string(files.episodes()) + " slip episodes to " + Shown(args.events);
  }
  return note;
}

// Online: each row read is estimated and written at once, so a process on
// the other end of a pipe sees the estimate of a reading as soon as it is
// computed (a regular output file still appears whole, at the end).
int RunOnlineStream(const EstimateArgs& args, const cradle::Model& model,
                    const cradle::EstimatorOptions& options, std::istream* log_in) {
  const std::string log_name = args.log == "-" ? "stdin" : args.log;
  cradle::internal::OutputStream out;
  std::string error;
  if (!out.Open(args.out, &error)) return Fail(error);
  if (!out.Write(cradle::FormatStateHeader(true, true), &error)) return Fail(error);
  ForceAndEventFiles extra(args, model);
  if (!extra.Open(&error)) return Fail(error);
  cradle::TactileLogStream stream(log_in, log_name);
  std::size_t rows = 0;
  const cradle::SampleSource next = [&](cradle::TactileSample* sample, bool* end,
                                        std::string* problem) {
    return stream.Next(sample, end, problem);
  };
  std::string text;
  bool write_failed = false;
  // The forces of a row go out before its state row, the episodes it closes
  // after it.
  std::string force_error;
  cradle::RowStateObserver observer;
  if (extra.wants_forces()) {
    observer = [&](std::size_t k, double t, const cradle::StateVector& x,
                   const cradle::StateMatrix& covariance) {
      if (force_error.empty() && !extra.AddForces(k, t, x, covariance, &force_error) &&
          force_error.empty()) {
        force_error = "cannot write " + args.forces;
      }
    };
  }
  const cradle::RowSink sink = [&](const cradle::StateRow& row, std::string* problem) {
    text.clear();
    cradle::AppendStateRow(row, true, true, &text);
    ++rows;
    write_failed = !force_error.empty() || !out.Write(text, problem) ||
                   (extra.wants_events() && !extra.AddRow(row, problem));
    if (!force_error.empty()) *problem = force_error;
    return !write_failed;
  };
  cradle::LogEstimationReport report;
  if (!cradle::EstimateOnlineStream(model, options, next, sink, &report, &error, observer)) {
    // A parse error names its line already and a write error its output; an
    // estimation error gets the log's name.
    if (write_failed || error.compare(0, log_name.size(), log_name) == 0) return Fail(error);
    return Fail(log_name + ": " + error);
  }
  if ((extra.wants_events() && !extra.FinishRows(&error)) || !out.Commit(&error) ||
      !extra.Commit(&error)) {
    return Fail(error);
  }
  for (const std::string& warning : report.theta_std_warnings) Warn(log_name + ": " + warning);
  WarnIfWindowCoversTheLog(args, report, rows);
  if (!args.quiet) {
    std::cerr << "cradle: online estimate of " << rows << " rows written to " << Shown(args.out)
              << ExtraOutputsNote(args, extra) << " (" << report.BriefReport() << ")\n";
  }
  return 0;
}

// The log an online run reads row by row: stdin for '-', else the file
// opened into `file`; nullptr when it cannot be opened.
std::istream* OpenLogStream(const EstimateArgs& args, std::ifstream* file) {
  if (args.log == "-") return &std::cin;
  file->open(args.log, std::ios::binary);
  return *file ? file : nullptr;
}

// An object of N links on M arms: its own state file
// (cradle/chain_state_file.h), every mode through EstimateChainLog (online
// row by row, as for the paper's object).
int RunChainEstimate(const EstimateArgs& args, const cradle::Model& model,
                     const cradle::EstimatorOptions& options, cradle::EstimationMode mode) {
  if (!args.events.empty() && model.chain.contact_count() != 2) {
    return UsageError("--events is for objects on two arms; " + args.model + "'s rests on " +
                          std::to_string(model.chain.contact_count()) + " (nothing was written)",
                      "estimate");
  }
  // The forces of the person's layout come from the window modes' state
  // and covariance (the paper's force file); those of other layouts from
  // each row's angles in every mode (the force file of M arms, with the
  // least friction where the split is indeterminate).
  std::string why;
  const bool pair_forces = cradle::ChainForcesApply(model, &why);
  if (!args.forces.empty() && !model.has_object) {
    return UsageError("--forces: " + args.model + ": " + why + " (nothing was written)",
                      "estimate");
  }
  if (!args.forces.empty() && pair_forces && mode == cradle::EstimationMode::kDirect) {
    return UsageError("--forces for an object of " + std::to_string(model.chain.links()) +
                          " links takes the window modes (online, fixed-lag, batch: the "
                          "covariance of its contacted part); nothing was written",
                      "estimate");
  }
  ForceAndEventFiles extra(args, model);
  const int contacts = model.chain.contact_count();
  const std::string log_name = args.log == "-" ? "stdin" : args.log;
  std::string error;
  cradle::LogEstimationReport report;
  std::size_t rows = 0;
  if (mode == cradle::EstimationMode::kOnline) {
    cradle::StateLayout layout;
    if (!cradle::StateLayout::Create(model.topology(), &layout, &error)) {
      return Fail(args.model + ": " + error);
    }
    std::ifstream log_file;
    std::istream* log_in = OpenLogStream(args, &log_file);
    if (log_in == nullptr) return Fail(args.log + ": cannot open file for reading");
    // The header goes out with the first row: a model the window modes
    // refuse writes nothing, not even to stdout.
    cradle::internal::OutputStream out;
    if (!out.Open(args.out, &error)) return Fail(error);
    cradle::TactileLogStream stream(log_in, log_name, contacts);
    // The M-contact smoothers take the arms from the model only: a log with
    // arm offset columns is refused at its header, as batch refuses it.
    cradle::Model pair;
    std::string pair_why;
    const bool takes_offsets = cradle::internal::ContactedPairModel(model, &pair, &pair_why);
    const cradle::SampleSource next = [&](cradle::TactileSample* sample, bool* end,
                                          std::string* problem) {
      if (!stream.Next(sample, end, problem)) return false;
      if (!takes_offsets && stream.has_arm_offset_columns()) {
        *problem = log_name + ":1: the log has arm offset columns (x_rl, y_rl); online mode for "
                   "this layout takes the arms' centres from the model only, for now (on two "
                   "arms --mode direct takes them)";
        return false;
      }
      return true;
    };
    std::string text;
    bool write_failed = false;
    // The forces of a row go out before its state row and the episodes it
    // closes after it, as for the paper's object; the files are opened with
    // the first row.
    std::string force_error;
    bool extra_open = false;
    const auto open_extra = [&]() {
      if (!extra_open && force_error.empty()) extra_open = extra.Open(&force_error);
      return extra_open;
    };
    cradle::RowStateObserver observer;
    if (extra.wants_forces()) {
      observer = [&](std::size_t k, double t, const cradle::StateVector& x,
                     const cradle::StateMatrix& covariance) {
        if (open_extra() && !extra.AddForces(k, t, x, covariance, &force_error) &&
            force_error.empty()) {
          force_error = "cannot write " + args.forces;
        }
      };
    }
    const int pair_joint = cradle::internal::PairJoint(model);
    const cradle::ChainRowSink sink = [&](const cradle::ChainStateRow& row, std::string* problem) {
      text = rows == 0 ? layout.Header(true, true) + "\n" : std::string();
      cradle::AppendChainStateRow(row, true, true, &text);
      ++rows;
      // The forces of M arms from the row itself, before it goes out.
      if (extra.wants_forces() && !pair_forces && open_extra() &&
          !extra.AddAngleForces(layout, row, &force_error) && force_error.empty()) {
        force_error = "cannot write " + args.forces;
      }
      const bool extra_ready = !extra.wants_events() || open_extra();
      write_failed = !force_error.empty() || !extra_ready || !out.Write(text, problem) ||
                     (extra.wants_events() &&
                      !extra.AddRow(cradle::internal::PairRow(layout, pair_joint, row.t,
                                                              row.value, &row.std, row.flags),
                                    problem));
      if (!force_error.empty()) *problem = force_error;
      return !write_failed;
    };
    if (!cradle::EstimateChainOnlineStream(model, options, next, sink, nullptr, &report,
                                           &error, observer)) {
      if (write_failed || error.compare(0, log_name.size(), log_name) == 0 ||
          error.compare(0, model.chain.where.size(), model.chain.where) == 0) {
        return Fail(error);
      }
      return Fail(log_name + ": " + error);
    }
    if ((extra_open && extra.wants_events() && !extra.FinishRows(&error)) ||
        !out.Commit(&error) || (extra_open && !extra.Commit(&error))) {
      return Fail(error);
    }
  } else {
    cradle::TactileLog log;
    const bool read = args.log == "-"
                          ? cradle::ReadTactileLog(&std::cin, "stdin", contacts, &log, &error)
                          : cradle::ReadTactileLog(args.log, contacts, &log, &error);
    if (!read) return Fail(error);
    // Each row's forces into a slot per row (batch observes from several
    // threads).
    std::vector<cradle::ForceFileRow> force_rows;
    cradle::RowStateObserver observer;
    if (extra.wants_forces()) {
      force_rows.resize(log.samples.size());
      observer = [&](std::size_t k, double t, const cradle::StateVector& x,
                     const cradle::StateMatrix& covariance) {
        force_rows[k] = cradle::MakeForceFileRow(ForceRowOf(model, t, x, covariance),
                                                 cradle::ForceFileHasSlipProbability(model));
      };
    }
    cradle::ChainStateTrajectory estimate;
    if (!cradle::EstimateChainLog(model, log, mode, options, &estimate, &report, &error,
                                  cradle::ProgressCallback(), observer)) {
      if (error.compare(0, model.chain.where.size(), model.chain.where) == 0) return Fail(error);
      return Fail(args.log + ": " + error);
    }
    // The force file first to its temporary name, renamed after --out.
    const cradle::StateTrajectory pair = extra.wants_events()
                                             ? cradle::internal::PairTrajectory(model, estimate)
                                             : cradle::StateTrajectory();
    // Of M arms: each row's forces at its estimated angles.
    const std::vector<cradle::ChainForceRow> arm_force_rows =
        extra.wants_forces() && !pair_forces
            ? cradle::ComputeChainForceRowsOfEstimate(model, estimate)
            : std::vector<cradle::ChainForceRow>();
    if (!extra.Open(&error) || !extra.WriteAll(force_rows, arm_force_rows, pair, &error) ||
        !cradle::WriteChainStateFile(args.out, estimate, &error) || !extra.Commit(&error)) {
      return Fail(error);
    }
    rows = estimate.t.size();
  }
  for (const std::string& warning : report.theta_std_warnings) Warn(log_name + ": " + warning);
  for (const std::string& warning : report.warnings) Warn(log_name + ": " + warning);
  if (mode == cradle::EstimationMode::kOnline || mode == cradle::EstimationMode::kFixedLag) {
    WarnIfWindowCoversTheLog(args, report, rows);
  }
  if (!args.quiet) {
    std::cerr << "cradle: " << args.mode << " estimate of " << rows << " rows of an object of "
              << model.chain.links() << " links on " << contacts << " arms written to "
              << Shown(args.out) << ExtraOutputsNote(args, extra);
    if (mode != cradle::EstimationMode::kDirect) std::cerr << " (" << report.BriefReport() << ")";
    std::cerr << "\n";
  }
  return 0;
}

int RunEstimate(const EstimateArgs& args) {
  cradle::EstimationMode mode = cradle::EstimationMode::kOnline;
  cradle::ParseEstimationMode(args.mode, &mode);  // CLI11 checked the name
  const bool windowed =
      mode == cradle::EstimationMode::kOnline || mode == cradle::EstimationMode::kFixedLag;
  if (args.window_given && !windowed) {
    return UsageError("--window applies to --mode online and fixed-lag; --mode " + args.mode +
                          (mode == cradle::EstimationMode::kBatch
                               ? " solves the whole log at once"
                               : " solves each row on its own"),
                      "estimate");
  }
  std::vector<NamedPath> inputs(2), outputs(1);
  inputs[0] = {"--model", args.model};
  inputs[1] = {"--log", args.log == "-" ? std::string() : args.log};
  outputs[0] = {"--out", args.out};
  if (!args.forces.empty()) outputs.push_back({"--forces", args.forces});
  if (!args.events.empty()) outputs.push_back({"--events", args.events});
  int code = 0;
  if (RefuseUnsafeOutputs(inputs, outputs, &code)) return code;
  cradle::Model model;
  cradle::TactileLog log;
  std::string error;
  cradle::EstimatorOptions options;
  if (!cradle::LoadModel(args.model, &model, &options, &error)) return Fail(error);
  if (model.is_chain()) {
    if (args.window_given) options.window.size = args.window;
    if (args.threads_given) options.batch.threads = args.threads;
    if (!options.IsValid(&error)) return Fail(args.model + ": " + error);
    return RunChainEstimate(args, model, options, mode);
  }
  if (!args.forces.empty() && !model.has_object) {
    return UsageError("--forces needs the model's 'object:' section (link_masses, optionally "
                      "centers_of_mass, gravity, friction), which " + args.model +
                          " does not have (nothing was written)",
                      "estimate");
  }
  if (args.window_given) options.window.size = args.window;
  if (args.threads_given) options.batch.threads = args.threads;
  if (!options.IsValid(&error)) return Fail(args.model + ": " + error);
  if (mode == cradle::EstimationMode::kOnline) {
    std::ifstream log_file;
    std::istream* log_in = OpenLogStream(args, &log_file);
    if (log_in == nullptr) return Fail(args.log + ": cannot open file for reading");
    return RunOnlineStream(args, model, options, log_in);
  }
  // The other modes need the whole log: batch and fixed-lag choose the
  // motion prior from it, direct's first rows use the second reading.
  const bool read = args.log == "-" ? cradle::ReadTactileLog(&std::cin, "stdin", &log, &error)
                                    : cradle::ReadTactileLog(args.log, &log, &error);
  if (!read) return Fail(error);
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
  // The forces of each row from its state and full covariance, into a slot
  // per row (batch and direct observe from several threads). A slot holds
  // only what the file needs: 128 bytes, not a ForceRow's 512 (8 MB for a
  // 60 s, 1 kHz log, not 31 MB).
  std::vector<cradle::ForceFileRow> force_rows;
  cradle::RowStateObserver observer;
  const bool has_slip_probability = cradle::ForceFileHasSlipProbability(model);
  if (!args.forces.empty()) {
    force_rows.resize(log.samples.size());
    observer = [&](std::size_t k, double t, const cradle::StateVector& x,
                   const cradle::StateMatrix& covariance) {
      force_rows[k] = cradle::MakeForceFileRow(cradle::ComputeForceRow(model, t, x, covariance),
                                               has_slip_probability);
    };
  }
  cradle::StateTrajectory estimate;
  cradle::LogEstimationReport report;
  if (!cradle::EstimateLog(model, log, mode, options, &estimate, &report, &error, progress,
                           observer)) {
    return Fail(args.log + ": " + error);
  }
  // The extra files are written to their temporary names first and renamed
  // into place after --out, so that a failure leaves none of them.
  ForceAndEventFiles extra(args, model);
  if (!extra.Open(&error) || !extra.WriteAll(force_rows, {}, estimate, &error) ||
      !cradle::WriteStateFile(args.out, estimate, options.batch.threads, &error) ||
      !extra.Commit(&error)) {
    return Fail(error);
  }
  for (const std::string& warning : report.theta_std_warnings) Warn(args.log + ": " + warning);
  for (const std::string& warning : report.warnings) Warn(args.log + ": " + warning);
  if (windowed) WarnIfWindowCoversTheLog(args, report, log.samples.size());
  if (!args.quiet) {
    std::cerr << "cradle: " << args.mode << " estimate of " << estimate.rows.size()
              << " rows written to " << Shown(args.out) << ExtraOutputsNote(args, extra);
    if (mode != cradle::EstimationMode::kDirect) std::cerr << " (" << report.BriefReport() << ")";
    std::cerr << "\n";
  }
  return 0;
}

struct EvaluateArgs {
  std::string truth, estimate;
  std::string forces_truth, forces, events_truth, events;  // optional pairs
  double min_episode_duration_s = 0.2;
  bool json = false;
};

// The state report's JSON object with the force and event reports' objects
// added as members "forces" and "events".
std::string JoinedJson(const std::string& state, const std::string& forces,
                       const std::string& events) {
  const auto body = [](const std::string& object) {  // without its last "\n"
    return object.substr(0, object.size() - 1);
  };
  std::string joined = state.substr(0, state.size() - 3);  // drop "\n}\n"
  if (!forces.empty()) joined += ",\n  \"forces\": " + body(forces);
  if (!events.empty()) joined += ",\n  \"events\": " + body(events);
  return joined + "\n}\n";
}

// Whether the first line of `path` that is not a comment names `column`.
bool HeaderHas(const std::string& path, const std::string& column) {
  std::ifstream in(path, std::ios::binary);
  std::string header;
  while (std::getline(in, header)) {
    if (!header.empty() && header[0] != '#') break;
  }
  if (!header.empty() && header.back() == '\r') header.pop_back();
  return ("," + header + ",").find("," + column + ",") != std::string::npos;
}

// The force and slip-episode reports evaluate adds, when asked: the text
// (or JSON) of each; false after printing the error. `duration_s`: the span
// the truth covers, for the false-episode rate.
bool EvaluateForcesAndEvents(const EvaluateArgs& args,
                             const cradle::SlipEventEvaluationOptions& event_options,
                             double duration_s, std::string* forces_text,
                             std::string* events_text, int* code) {
  std::string error;
  if (!args.forces.empty() && HeaderHas(args.forces_truth, "mu_least")) {
    // An object on M arms' force files: every column by name.
    cradle::EvaluationReport forces_report;
    if (!cradle::EvaluateChainStateFiles(args.forces_truth, args.forces, &forces_report, &error,
                                         nullptr, /*infinite_allowed=*/true)) {
      *code = Fail(error);
      return false;
    }
    *forces_text = args.json ? forces_report.Json() : "\nContact forces\n" + forces_report.Table();
  } else if (!args.forces.empty()) {
    cradle::ForceFile forces_truth, forces;
    if (!cradle::ReadForceFile(args.forces_truth, &forces_truth, &error) ||
        !cradle::ReadForceFile(args.forces, &forces, &error)) {
      *code = Fail(error);
      return false;
    }
    cradle::ForceEvaluationReport forces_report;
    if (!cradle::EvaluateForces(forces_truth, forces, &forces_report, &error)) {
      *code = Fail(args.forces + " against " + args.forces_truth + ": " + error);
      return false;
    }
    *forces_text = args.json ? forces_report.Json() : "\nContact forces\n" + forces_report.Table();
  }
  if (!args.events.empty()) {
    std::vector<cradle::SlipEpisode> events_truth, events;
    if (!cradle::ReadSlipEpisodeFile(args.events_truth, &events_truth, &error) ||
        !cradle::ReadSlipEpisodeFile(args.events, &events, &error)) {
      *code = Fail(error);
      return false;
    }
    cradle::SlipEventEvaluationReport events_report;
    if (!cradle::EvaluateSlipEvents(events_truth, events, duration_s, event_options,
                                    &events_report, &error)) {
      *code = Fail(args.events + " against " + args.events_truth + ": " + error);
      return false;
    }
    *events_text = args.json ? events_report.Json() : "\nSlip episodes\n" + events_report.Table();
  }
  return true;
}

// The state report and the extra ones, as text or one JSON document.
void PrintEvaluation(const EvaluateArgs& args, const cradle::EvaluationReport& report,
                     const std::string& forces_text, const std::string& events_text) {
  if (args.json) {
    const std::string state = report.Json();
    std::cout << (forces_text.empty() && events_text.empty()
                      ? state
                      : JoinedJson(state, forces_text, events_text));
  } else {
    std::cout << report.Table() << forces_text << events_text;
  }
}

int RunEvaluate(const EvaluateArgs& args) {
  if (args.forces_truth.empty() != args.forces.empty()) {
    return UsageError("give --forces-truth and --forces together", "evaluate");
  }
  if (args.events_truth.empty() != args.events.empty()) {
    return UsageError("give --events-truth and --events together", "evaluate");
  }
  cradle::SlipEventEvaluationOptions event_options;
  event_options.min_duration_s = args.min_episode_duration_s;
  std::string error;
  if (!event_options.IsValid(&error)) {
    return UsageError("--min-episode-duration: " + error, "evaluate");
  }
  cradle::EvaluationReport report;
  double duration_s = 0.0;
  if (cradle::IsChainStateFile(args.truth)) {
    // An object of N links: its columns by name.
    if (!cradle::EvaluateChainStateFiles(args.truth, args.estimate, &report, &error,
                                         &duration_s)) {
      return Fail(error);
    }
  } else {
    cradle::StateTrajectory truth, estimate;
    if (!cradle::ReadStateFile(args.truth, &truth, &error)) return Fail(error);
    if (!cradle::ReadStateFile(args.estimate, &estimate, &error)) return Fail(error);
    if (!cradle::Evaluate(truth, estimate, &report, &error)) {
      return Fail(args.estimate + " against " + args.truth + ": " + error);
    }
    duration_s = truth.rows.back().t - truth.rows.front().t;
  }
  std::string forces_text, events_text;
  int code = 0;
  if (!EvaluateForcesAndEvents(args, event_options, duration_s, &forces_text, &events_text,
                               &code)) {
    return code;
  }
  PrintEvaluation(args, report, forces_text, events_text);
  return 0;
}

struct PlotArgs {
  std::string model, truth, out, script_dir;
  std::string forces, forces_truth, events, events_truth;  // the contacts figure
  std::vector<std::string> estimates, labels;
};

// The legend of estimate i: the label given, else the file name without
// its extension.
std::string PlotLabel(const PlotArgs& args, std::size_t i) {
  return args.labels.empty() ? std::filesystem::path(args.estimates[i]).stem().string()
                             : args.labels[i];
}

int ReportFigures(const PlotArgs& args, const std::vector<std::string>& written) {
  std::cerr << "cradle: wrote " << written.size() << " figures to " << args.out;
  if (!args.script_dir.empty()) std::cerr << ", their gnuplot script and data to " << args.script_dir;
  std::cerr << "\n";
  return 0;
}

// cradle plot for an object of N links on M arms: its state files.
int PlotChain(const PlotArgs& args, const cradle::Model& model,
              const cradle::PlotOptions& options, const cradle::ContactPlotInputs& contacts) {
  if (contacts.forces != nullptr && model.chain.contact_count() != 2) {
    return Fail(model.chain.where + "--forces: the contacts figure draws the force file of two "
                "contacts (cradle estimate --forces); that of " +
                std::to_string(model.chain.contact_count()) + " arms is not drawn yet");
  }
  std::string error;
  cradle::StateLayout layout;
  if (!cradle::StateLayout::Create(model.topology(), &layout, &error)) return Fail(error);
  cradle::ChainStateTrajectory truth;
  if (!args.truth.empty() && !cradle::ReadChainStateFile(args.truth, layout, &truth, &error)) {
    return Fail(error);
  }
  std::vector<cradle::ChainPlotSeries> estimates(args.estimates.size());
  for (std::size_t i = 0; i < args.estimates.size(); ++i) {
    estimates[i].label = PlotLabel(args, i);
    if (!cradle::ReadChainStateFile(args.estimates[i], layout, &estimates[i].trajectory,
                                    &error)) {
      return Fail(error);
    }
  }
  cradle::ForceFile forces, forces_truth;
  std::vector<cradle::SlipEpisode> events, events_truth;
  cradle::ContactPlotInputs read = contacts;
  if ((read.forces != nullptr && !cradle::ReadForceFile(args.forces, &forces, &error)) ||
      (read.forces_truth != nullptr &&
       !cradle::ReadForceFile(args.forces_truth, &forces_truth, &error)) ||
      (read.events != nullptr && !cradle::ReadSlipEpisodeFile(args.events, &events, &error)) ||
      (read.events_truth != nullptr &&
       !cradle::ReadSlipEpisodeFile(args.events_truth, &events_truth, &error))) {
    return Fail(error);
  }
  if (read.forces != nullptr) read.forces = &forces;
  if (read.forces_truth != nullptr) read.forces_truth = &forces_truth;
  if (read.events != nullptr) read.events = &events;
  if (read.events_truth != nullptr) read.events_truth = &events_truth;
  std::vector<std::string> written;
  if (!cradle::WriteChainFigures(model, args.truth.empty() ? nullptr : &truth, estimates, read,
                                 args.out, options, &written, &error)) {
    return Fail(error);
  }
  return ReportFigures(args, written);
}

int RunPlot(const PlotArgs& args) {
  if (args.truth.empty() && args.estimates.empty() && args.forces.empty()) {
    return UsageError("nothing to plot: give --truth, --estimate or --forces", "plot");
  }
  if (!args.labels.empty() && args.labels.size() != args.estimates.size()) {
    return UsageError("give one --label per --estimate (" + std::to_string(args.estimates.size()) +
                          " estimates, " + std::to_string(args.labels.size()) + " labels)",
                      "plot");
  }
  if (args.forces.empty() &&
      !(args.forces_truth.empty() && args.events.empty() && args.events_truth.empty())) {
    return UsageError("--forces-truth, --events and --events-truth go with --forces (the "
                      "contacts figure)",
                      "plot");
  }
  cradle::PlotOptions options;
  options.script_dir = args.script_dir;
  std::vector<NamedPath> inputs(2);
  inputs[0] = {"--model", args.model};
  inputs[1] = {"--truth", args.truth};
  for (const std::string& e : args.estimates) inputs.push_back(NamedPath{"--estimate", e});
  inputs.push_back({"--forces", args.forces});
  inputs.push_back({"--forces-truth", args.forces_truth});
  inputs.push_back({"--events", args.events});
  inputs.push_back({"--events-truth", args.events_truth});
  // Which contact inputs there are, for the paths (read below).
  cradle::ForceFile forces, forces_truth;
  std::vector<cradle::SlipEpisode> events, events_truth;
  cradle::ContactPlotInputs contacts;
  if (!args.forces.empty()) contacts.forces = &forces;
  if (!args.forces_truth.empty()) contacts.forces_truth = &forces_truth;
  if (!args.events.empty()) contacts.events = &events;
  if (!args.events_truth.empty()) contacts.events_truth = &events_truth;
  // Every file the run writes: the figures, then the script and its data.
  const std::size_t figures =
      cradle::PlotOutputPaths(args.out, cradle::PlotOptions(), !args.truth.empty(),
                              args.estimates.size(), contacts)
          .size();
  std::vector<NamedPath> outputs;
  for (const std::string& path : cradle::PlotOutputPaths(args.out, options, !args.truth.empty(),
                                                         args.estimates.size(), contacts)) {
    outputs.push_back({outputs.size() < figures ? "--out" : "--script-dir", path});
  }
  int code = 0;
  if (RefuseOverwritingInputs(inputs, outputs, &code)) return code;
  cradle::Model model;
  std::string error;
  if (!cradle::LoadModel(args.model, &model, &error)) return Fail(error);
  if (model.is_chain()) return PlotChain(args, model, options, contacts);
  cradle::StateTrajectory truth;
  if (!args.truth.empty() && !cradle::ReadStateFile(args.truth, &truth, &error)) {
    return Fail(error);
  }
  std::vector<cradle::PlotSeries> estimates;
  for (std::size_t i = 0; i < args.estimates.size(); ++i) {
    cradle::PlotSeries series;
    series.label = PlotLabel(args, i);
    if (!cradle::ReadStateFile(args.estimates[i], &series.trajectory, &error)) return Fail(error);
    estimates.push_back(std::move(series));
  }
  if ((contacts.forces != nullptr && !cradle::ReadForceFile(args.forces, &forces, &error)) ||
      (contacts.forces_truth != nullptr &&
       !cradle::ReadForceFile(args.forces_truth, &forces_truth, &error)) ||
      (contacts.events != nullptr && !cradle::ReadSlipEpisodeFile(args.events, &events, &error)) ||
      (contacts.events_truth != nullptr &&
       !cradle::ReadSlipEpisodeFile(args.events_truth, &events_truth, &error))) {
    return Fail(error);
  }
  std::vector<std::string> written;
  if (!cradle::WriteFigures(model, args.truth.empty() ? nullptr : &truth, estimates, contacts,
                            args.out, options, &written, &error)) {
    return Fail(error);
  }
  return ReportFigures(args, written);
}

// The subcommand named on the command line, for the usage hint.
std::string SubcommandIn(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    for (const char* name : {"simulate", "estimate", "evaluate", "plot"}) {
      if (arg == name) return arg;
    }
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  // A closed pipe is a write error where it happens (temporary files
  // removed, a gnuplot that died reported), not a death in mid-write; Fail
  // ends a run whose output's reader left as SIGPIPE would. SIGINT, SIGTERM
  // and SIGHUP remove the temporary files, then end the run by the signal.
  ::signal(SIGPIPE, SIG_IGN);
  cradle::internal::RemoveTemporaryFilesOnSignals();
  // batch solves its segments one after another on each thread, each
  // allocating and freeing the blocks of 10^4 samples (about 100 MB, in
  // arrays of up to 15 MB). By default glibc maps such arrays afresh and
  // hands the freed top of the heap back to the system after each segment,
  // and the next one faults every page in again (a fault costs about 5 us
  // on a virtual machine). Here the heap keeps up to 256 MB, grows in 64 MB
  // steps, and serves buffers below 32 MB (glibc's largest threshold): the
  // segments after the first reuse the first one's pages. Batch on a 60 s,
  // 1 kHz log: 77k -> 26k page faults on one thread, 215 MB peak memory.
  // A program's choice: the library leaves the allocator alone.
  ::mallopt(M_TRIM_THRESHOLD, 256 << 20);
  ::mallopt(M_TOP_PAD, 64 << 20);
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);

  CLI::App app{
      "cradle: how a two-link object held in both arms lies and slips, estimated from the\n"
      "contact angles reported by the arms' tactile skins (Zyada 2009, eqs. 7-18)."};
  app.set_version_flag("--version", std::string("cradle ") + CRADLE_VERSION_STRING);
  app.require_subcommand(0, 1);
  app.footer(
      "Units: angles in rad, lengths in m, times in s. Every output is written whole or not at\n"
      "all; '-' is stdout, and a symbolic link, a FIFO or /dev/stdout is written through.\n"
      "Errors: 'cradle: error: FILE:LINE: problem', exit 1; usage errors exit 2.\n"
      "Run 'cradle SUBCOMMAND --help' for each subcommand's options and examples.");

  SimulateArgs simulate;
  CLI::App* simulate_cmd = app.add_subcommand(
      "simulate", "Simulate a scenario: write its ground truth and a noisy tactile log");
  simulate_cmd->add_option("--scenario", simulate.scenario, "Scenario file (YAML)")
      ->required()
      ->check(kInputFile);
  simulate_cmd->add_option("--truth", simulate.truth, "Ground-truth state file to write (CSV)")
      ->required();
  simulate_cmd->add_option("--log", simulate.log, "Tactile log to write (CSV)")->required();
  simulate_cmd->add_option("--forces-truth", simulate.forces_truth,
                           "Also write the true quasi-static contact forces (the force file's "
                           "columns, every _std 0); needs the scenario's 'object:' section");
  simulate_cmd->add_option("--events-truth", simulate.events_truth,
                           "Also write the true slip episodes (the slip-event file's columns): "
                           "the runs of rows with true |d_dot| > slip_speed_threshold");
  simulate_cmd->add_option("--seed", simulate.seed,
                           "Seed of the sensor noise (default: the scenario's `seed`, else 1)");
  simulate_cmd->footer(
      "Examples:\n"
      "  cradle simulate --scenario data/sample.yaml --truth truth.csv --log log.csv\n"
      "  cradle simulate --scenario data/sample.yaml --truth truth.csv --log log.csv --seed 3\n"
      "  cradle simulate --scenario data/slipping.yaml --truth slip_truth.csv --log slip_log.csv \\\n"
      "      --forces-truth forces_truth.csv --events-truth events_truth.csv\n"
      "The scenario gives lengths in m, angles in rad, rates in rad/s, sensor rates in Hz and\n"
      "the duration in s. The log has t (s), theta1, theta2 (rad; empty: no reading) and, when\n"
      "the arms move, x_rl, y_rl (m); the truth has every state column (rad, m, rad/s, m/s).\n"
      "--forces-truth: the forces at the true theta, l (every _std 0; p_slip 1 where the\n"
      "available friction cannot hold the contact, else 0). --events-truth: per contact, each\n"
      "maximal run of rows with true |d_dot| > slip_speed_threshold (distance from the true\n"
      "d, std 0). Every file is replaced or none is; they must be different files.");

  EstimateArgs estimate;
  CLI::App* estimate_cmd =
      app.add_subcommand("estimate", "Estimate configuration, velocities and slip from a log");
  estimate_cmd->add_option("--model", estimate.model, "Model file (YAML)")
      ->required()
      ->check(kInputFile);
  estimate_cmd->add_option("--log", estimate.log, "Tactile log (CSV); '-': stdin")
      ->required()
      ->check(kInputFileOrStdin);
  estimate_cmd
      ->add_option("--out", estimate.out,
                   "Estimate to write (state CSV with _std and flags); '-': stdout")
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
                           "Samples (log rows, not seconds) in the online / fixed-lag window "
                           "(default: the model file's estimator.window_size; 0 or none: online 50, "
                           "fixed-lag 4 time constants of the chosen prior, 50 to 2000)")
      ->check(CLI::Range(2, 100000));
  estimate_cmd->add_option("--threads", estimate.threads,
                           "Threads for --mode batch, fixed-lag and direct (0: one per core; default: "
                           "the model file's estimator.batch_threads, else 0); the estimate "
                           "does not depend on it")
      ->check(CLI::Range(0, 1024));
  estimate_cmd
      ->add_option("--forces", estimate.forces,
                   "Also write each row's contact forces, required friction and slip "
                   "probability (CSV, below); needs the model's 'object:' section; '-': stdout");
  estimate_cmd
      ->add_option("--events", estimate.events,
                   "Also write the slip episodes (CSV, below), from the model's "
                   "slip_speed_threshold (default 0.01 m/s); '-': stdout");
  estimate_cmd->add_flag("--quiet", estimate.quiet, "No summary or progress on stderr");
  estimate_cmd->footer(
      "Examples:\n"
      "  cradle estimate --model data/sample.yaml --log data/sample_log.csv --out batch.csv\n"
      "  cradle estimate --model data/sample.yaml --log data/sample_log.csv --out online.csv \\\n"
      "      --mode online --window 25        # 25 rows: 0.25 s of a 100 Hz log\n"
      "  cradle estimate --model data/sample.yaml --log data/sample_log.csv --out - --mode direct\n"
      "  cradle estimate --model data/slipping.yaml --log slip_log.csv --out slip_batch.csv \\\n"
      "      --forces forces.csv --events events.csv\n"
      "  sensor_driver | cradle estimate --model data/sample.yaml --log - --out - --mode online\n"
      "      # live: each row's estimate is written as soon as that row has been read\n"
      "The log has t (s), theta1, theta2 (rad) and optionally x_rl, y_rl (m). The estimate has\n"
      "theta (rad), l (m), theta_dot (rad/s), l_dot (m/s), slip d (m), d_dot (m/s), joint p3x,\n"
      "p3y (m), each with its 1-sigma '_std', then 'flags'. --window is for online and\n"
      "fixed-lag only; one longer than the log keeps every sample (a warning says so).\n"
      "A model of N links on M arms ('contacts:'): its log has theta1..thetaM, its estimate\n"
      "the columns of its truth, in every mode (where its contacted part is not the paper's\n"
      "object, as on three arms, the M-contact smoothers: docs/design.md).\n"
      "Batch solves a log longer than estimator.batch_segment_samples (10000) in overlapping\n"
      "segments on every core, equal to one whole-log solve to 1 % of the std (the summary\n"
      "gives the segments and how closely they joined); on the other layouts of N links it\n"
      "is one whole-log solve on one thread, of at most 100000 rows.\n"
      "--forces: one row per log row: t (s), N1, N2 (N, normal, > 0 while the contact holds),\n"
      "F1, F2 (N, friction along the link towards joint 3), mu1_required, mu2_required, each\n"
      "followed by its _std (first order, from the row's full covariance and the object's\n"
      "tolerances), then p_slip1, p_slip2 (only when the object gives friction) and flags\n"
      "(1, 2: contact 1, 2 opening; 4: singular; 8, 16: friction 1, 2 exceeded; 32: inertial\n"
      "terms not negligible; 64: contact past a free end). 'inf': an opening contact's mu;\n"
      "'nan': no value (singular row). A layout of N links other than the person's (three\n"
      "arms): the force file of M arms, t, N1..NM, F1..FM, mu1_required..muM_required,\n"
      "mu_least (the least friction that holds the object) and its std (from the estimated\n"
      "angles' covariance; direct: the skins' std), flags (docs/formats.md).\n"
      "--events: one slip episode per row, in the order they closed: contact (1, 2), start,\n"
      "end, duration (s), peak_slip_rate and _std (m/s), distance and _std (m),\n"
      "distance_std_is_bound, peak_probability, open_at_end (0/1). An episode opens when\n"
      "P(|d_dot| > slip_speed_threshold) >= 0.9 and closes below 0.5; online, from the causal\n"
      "detector, each episode is written when the row that closes it arrives.");

  EvaluateArgs evaluate;
  CLI::App* evaluate_cmd = app.add_subcommand(
      "evaluate", "RMSE, NEES and 2-sigma coverage of an estimate against ground truth");
  evaluate_cmd->add_option("--truth", evaluate.truth, "Ground-truth state file (CSV)")
      ->required()
      ->check(kInputFile);
  evaluate_cmd->add_option("--estimate", evaluate.estimate, "Estimate state file (CSV)")
      ->required()
      ->check(kInputFile);
  evaluate_cmd
      ->add_option("--forces-truth", evaluate.forces_truth,
                   "True forces (cradle simulate --forces-truth), with --forces")
      ->check(kInputFile);
  evaluate_cmd
      ->add_option("--forces", evaluate.forces,
                   "Estimated forces (cradle estimate --forces) to score against them")
      ->check(kInputFile);
  evaluate_cmd
      ->add_option("--events-truth", evaluate.events_truth,
                   "True slip episodes (cradle simulate --events-truth), with --events")
      ->check(kInputFile);
  evaluate_cmd
      ->add_option("--events", evaluate.events,
                   "Estimated slip episodes (cradle estimate --events) to score against them")
      ->check(kInputFile);
  evaluate_cmd
      ->add_option("--min-episode-duration", evaluate.min_episode_duration_s,
                   "True episodes longer than this (s) are scored for hits, onset delay and "
                   "distance")
      ->capture_default_str();
  evaluate_cmd->add_flag("--json", evaluate.json, "Print JSON instead of a table");
  evaluate_cmd->footer(
      "Examples:\n"
      "  cradle evaluate --truth data/sample_truth.csv --estimate batch.csv\n"
      "  cradle evaluate --truth data/sample_truth.csv --estimate batch.csv --json\n"
      "  cradle evaluate --truth slip_truth.csv --estimate slip_batch.csv \\\n"
      "      --forces-truth forces_truth.csv --forces forces.csv \\\n"
      "      --events-truth events_truth.csv --events events.csv\n"
      "RMSE is in the column's unit: rad/s for theta_dot, m for l, d and p3, m/s for l_dot and\n"
      "d_dot. Mean NEES is unitless (1 for a consistent estimator); coverage is the share of\n"
      "errors inside +-2 sigma (95.4 % expected). Prints to stdout; writes no file.\n"
      "--forces: RMSE (N; mu unitless), NEES and coverage of N1, N2, F1, F2, mu1_required,\n"
      "mu2_required; rows singular or opening in either file, or not finite, are left out and\n"
      "counted. --events: the share of true episodes longer than --min-episode-duration that\n"
      "an estimated episode of the same contact overlaps (hit), estimated episodes overlapping\n"
      "no true one (false, per minute of log), onset delay of each hit (estimated start - true\n"
      "start, s), and the error of the distance slid (m; NEES where its std is not a bound).");

  PlotArgs plot;
  CLI::App* plot_cmd = app.add_subcommand(
      "plot", "Figures (PNG and SVG) of a truth and estimates, after the paper's Figs. 4-7");
  plot_cmd->add_option("--model", plot.model, "Model file (YAML): arm and link geometry")
      ->required()
      ->check(kInputFile);
  plot_cmd->add_option("--truth", plot.truth, "Ground-truth state file (CSV), optional")
      ->check(kInputFile);
  plot_cmd->add_option("--estimate", plot.estimates, "Estimate state file (CSV); repeatable")
      ->check(kInputFile);
  plot_cmd->add_option("--label", plot.labels,
                       "Legend label of each --estimate, in order (default: the file name), "
                       "drawn as written");
  plot_cmd
      ->add_option("--forces", plot.forces,
                   "Force file (cradle estimate --forces): adds the contacts figure")
      ->check(kInputFile);
  plot_cmd->add_option("--forces-truth", plot.forces_truth, "True forces, drawn dashed")
      ->check(kInputFile);
  plot_cmd->add_option("--events", plot.events, "Slip episodes (cradle estimate --events), shaded")
      ->check(kInputFile);
  plot_cmd->add_option("--events-truth", plot.events_truth, "True slip episodes, outlined dashed")
      ->check(kInputFile);
  plot_cmd->add_option("--out", plot.out, "Directory for the figures (created if missing)")
      ->required();
  plot_cmd->add_option("--script-dir", plot.script_dir,
                       "Also write the gnuplot script and data the figures are drawn from "
                       "into this directory ('gnuplot figures.gp' there redraws them)");
  plot_cmd->footer(
      "Examples:\n"
      "  cradle plot --model data/sample.yaml --truth data/sample_truth.csv \\\n"
      "      --estimate batch.csv --estimate online.csv --label batch --label online --out figures\n"
      "  cradle plot --model data/sample.yaml --estimate online.csv --out figures\n"
      "  cradle plot --model data/slipping.yaml --truth slip_truth.csv --estimate slip_batch.csv \\\n"
      "      --forces forces.csv --forces-truth forces_truth.csv --events events.csv \\\n"
      "      --events-truth events_truth.csv --out slip_figures\n"
      "Writes links, velocities, joint_path, snapshots, (with --truth and an estimate)\n"
      "errors and (with --forces) contacts, each as .png and .svg. contacts: per contact N\n"
      "(N), required friction mu against the available one, P(|d_dot| > slip_speed_threshold)\n"
      "from the first estimate, +-2 sigma bands, episodes shaded, truth dashed. Axes: t in s,\n"
      "roll r_a*dtheta, l, d and p3 in m, their rates in m/s. Every estimate must have the\n"
      "truth's rows. A model of N links on M arms (contacts:) takes its own state files:\n"
      "a column of panels per contact (roll r_k*dtheta_k on arm k), every joint's path,\n"
      "every link, joint and arm in the snapshots; with --forces (two arms) contacts.");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version print and exit 0; every usage error exits 2.
    if (e.get_exit_code() == 0) return app.exit(e);
    return UsageError(e.what(), SubcommandIn(argc, argv));
  }
  simulate.seed_given = simulate_cmd->count("--seed") > 0;
  estimate.window_given = estimate_cmd->count("--window") > 0;
  estimate.threads_given = estimate_cmd->count("--threads") > 0;

  if (*simulate_cmd) return RunSimulate(simulate);
  if (*estimate_cmd) return RunEstimate(estimate);
  if (*evaluate_cmd) return RunEvaluate(evaluate);
  if (*plot_cmd) return RunPlot(plot);
  std::cout << app.help();
  return 0;
}
