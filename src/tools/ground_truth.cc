#include "cradle/ground_truth.h"

#include <cmath>

#include "tools/chain_pair.h"
#include "util/atomic_file.h"

namespace cradle {
namespace {

// A truth row's state (what libcradle's internal StateOfRow gives, which
// the tools library cannot reach). theta'' is not in the state file: 0, as
// under the constant-velocity prior (it enters only the inertial-ratio
// flag).
StateVector TruthState(const StateRow& row) {
  StateVector x = StateVector::Zero();
  const auto& v = row.value;
  x.segment<2>(StateIndex::kTheta) << v[StateColumn::kTheta1], v[StateColumn::kTheta2];
  x.segment<2>(StateIndex::kThetaDot) << v[StateColumn::kTheta1Dot], v[StateColumn::kTheta2Dot];
  x.segment<2>(StateIndex::kL) << v[StateColumn::kL1], v[StateColumn::kL2];
  x.segment<2>(StateIndex::kLDot) << v[StateColumn::kL1Dot], v[StateColumn::kL2Dot];
  x.segment<2>(StateIndex::kSlip) << v[StateColumn::kD1], v[StateColumn::kD2];
  return x;
}

}  // namespace

std::vector<ForceRow> TrueForceRows(const Model& model, const StateTrajectory& truth) {
  // The true forces are known exactly: no state error, no mass tolerance.
  Model exact = model;
  exact.object.link_masses_std_kg.setZero();
  exact.object.centers_of_mass_std_m.setZero();
  std::vector<ForceRow> rows;
  rows.reserve(truth.rows.size());
  for (const StateRow& row : truth.rows) {
    rows.push_back(ComputeForceRow(exact, row.t, TruthState(row), StateMatrix::Zero()));
  }
  return rows;
}

std::vector<SlipEpisode> TrueSlipEpisodes(const Model& model, const StateTrajectory& truth) {
  constexpr int kRate[2] = {StateColumn::kD1Dot, StateColumn::kD2Dot};
  constexpr int kSlip[2] = {StateColumn::kD1, StateColumn::kD2};
  const double v = model.slip_speed_threshold_mps;
  std::vector<SlipEpisode> episodes;
  SlipEpisode open[2];
  bool active[2] = {false, false};
  const auto close = [&](int i, bool at_end) {
    SlipEpisode& e = open[i];
    e.duration_s = e.end_time_s - e.start_time_s;
    e.distance_m = truth.rows[e.end_row].value[kSlip[i]] - truth.rows[e.start_row].value[kSlip[i]];
    e.open_at_end = at_end;
    episodes.push_back(e);
    active[i] = false;
  };
  for (std::size_t k = 0; k < truth.rows.size(); ++k) {
    const StateRow& row = truth.rows[k];
    for (int i = 0; i < 2; ++i) {
      const double rate = row.value[kRate[i]];
      if (!(std::abs(rate) > v)) {
        if (active[i]) close(i, false);
        continue;
      }
      if (!active[i]) {
        active[i] = true;
        open[i] = SlipEpisode();
        open[i].contact = i;
        open[i].start_row = k;
        open[i].start_time_s = row.t;
        open[i].peak_slip_rate_mps = rate;
        open[i].peak_probability = 1.0;
      } else if (std::abs(rate) > std::abs(open[i].peak_slip_rate_mps)) {
        open[i].peak_slip_rate_mps = rate;
      }
      open[i].end_row = k;
      open[i].end_time_s = row.t;
    }
  }
  for (int i = 0; i < 2; ++i) {
    if (active[i]) close(i, true);
  }
  return episodes;
}

namespace {

// The truth of an object on two arms as the paper's trajectory.
StateTrajectory PairTruth(const Model& model, const ChainSimulationResult& result) {
  ChainStateTrajectory chain;
  chain.layout = result.layout;
  chain.t = result.t;
  chain.value = result.truth;
  return internal::PairTrajectory(model, chain);
}

}  // namespace

bool CanWriteChainGroundTruth(const Model& model, const GroundTruthPaths& extra,
                              std::string* why) {
  const ModelChain& chain = model.chain;
  if (!extra.events.empty() && chain.contact_count() != 2) {
    *why = "the true slip episodes are for objects on two arms; this one rests on " +
           std::to_string(chain.contact_count()) + " (nothing was written)";
    return false;
  }
  if (!extra.forces.empty() && !model.has_object) {
    *why = "the true forces need the model's 'object:' section (link_masses, optionally "
           "centers_of_mass, gravity; nothing was written)";
    return false;
  }
  return true;
}

std::vector<ChainForceRow> TrueChainForceRowsOfMArms(const Model& model,
                                                     const ChainSimulationResult& result) {
  std::vector<ChainForceRow> rows;
  std::vector<double> theta(result.layout.contacts());
  for (std::size_t k = 0; k < result.t.size(); ++k) {
    for (int c = 0; c < result.layout.contacts(); ++c) {
      theta[c] = result.truth[k][result.layout.theta_column(c)];
    }
    rows.push_back(ComputeChainForceRowFromAngles(model, result.t[k], theta, 0.0));
  }
  return rows;
}

std::vector<ForceRow> TrueChainForceRows(const Model& model, const ChainSimulationResult& result) {
  std::vector<ForceRow> rows;
  if (model.chain.contact_count() != 2) return rows;
  for (const StateRow& row : PairTruth(model, result).rows) {
    rows.push_back(ComputeChainForceRow(model, row.t, TruthState(row), StateMatrix::Zero()));
  }
  return rows;
}

std::vector<SlipEpisode> TrueChainSlipEpisodes(const Model& model,
                                               const ChainSimulationResult& result) {
  if (model.chain.contact_count() != 2) return {};
  return TrueSlipEpisodes(model, PairTruth(model, result));
}

bool WriteChainSimulation(const Model& model, const ChainSimulationResult& result,
                          const std::string& truth_path, const std::string& log_path,
                          const GroundTruthPaths& extra, std::string* error) {
  if (!CanWriteChainGroundTruth(model, extra, error)) return false;
  std::vector<std::string> paths = {truth_path, log_path};
  std::vector<std::string> contents = {FormatChainTruth(result), FormatChainLog(result)};
  if (!extra.forces.empty()) {
    paths.push_back(extra.forces);
    std::string why;
    if (ChainForcesApply(model, &why)) {
      contents.push_back(FormatForceFile(TrueChainForceRows(model, result),
                                                ForceFileHasSlipProbability(model)));
    } else {
      // Any other layout: the force file of M arms at the true angles.
      std::string text = FormatChainForceHeader(result.layout.contacts());
      for (const ChainForceRow& row : TrueChainForceRowsOfMArms(model, result)) {
        AppendChainForceRow(row, &text);
      }
      contents.push_back(std::move(text));
    }
  }
  if (!extra.events.empty()) {
    paths.push_back(extra.events);
    contents.push_back(FormatSlipEpisodeFile(TrueChainSlipEpisodes(model, result)));
  }
  return internal::WriteFilesAtomically(paths, contents, error);
}

bool WriteSimulation(const Model& model, const SimulationResult& result,
                     const std::string& truth_path, const std::string& log_path,
                     const GroundTruthPaths& extra, std::string* error) {
  std::vector<std::string> paths = {truth_path, log_path};
  std::vector<std::string> contents = {FormatStateFile(result.truth),
                                       FormatTactileLog(result.log)};
  if (!extra.forces.empty()) {
    if (!model.has_object) {
      *error = "the true forces need the model's 'object:' section (nothing was written)";
      return false;
    }
    paths.push_back(extra.forces);
    contents.push_back(FormatForceFile(TrueForceRows(model, result.truth),
                                       ForceFileHasSlipProbability(model)));
  }
  if (!extra.events.empty()) {
    paths.push_back(extra.events);
    contents.push_back(FormatSlipEpisodeFile(TrueSlipEpisodes(model, result.truth)));
  }
  return internal::WriteFilesAtomically(paths, contents, error);
}

}  // namespace cradle
