// What a simulation's ground truth says of the contact forces and of the
// slip episodes, in the files `cradle estimate --forces` and `--events`
// write, so that an estimate's can be scored against them (evaluation.h).
#ifndef CRADLE_GROUND_TRUTH_H_
#define CRADLE_GROUND_TRUTH_H_

#include <string>
#include <vector>

#include "cradle/force_file.h"
#include "cradle/model.h"
#include "cradle/simulator.h"
#include "cradle/slip_events.h"
#include "cradle/state_file.h"
#include "cradle/tools_export.h"

namespace cradle {

// The quasi-static forces at each truth row's (theta, l), with the model's
// geometry and object (ComputeForceRow with a zero covariance and the
// object's tolerances set to zero: every _std is 0, and p_slip_i is 1 where
// the available friction cannot hold contact i, else 0). The model must
// have an object (has_object); a singular row has solved = false.
CRADLE_TOOLS_EXPORT std::vector<ForceRow> TrueForceRows(const Model& model,
                                                        const StateTrajectory& truth);

// The maximal runs of rows in which the true |d_i'| exceeds
// model.slip_speed_threshold_mps, per contact, in the order they end (as
// the estimate's episodes are listed: in the order they close). Start and
// end are the first and last rows of the run, the distance is d_i(end) -
// d_i(start) from the truth's d, its std 0 (not a bound), the peak the
// signed d_i' of largest magnitude with std 0, peak_probability 1, and
// open_at_end where the run reaches the last row.
CRADLE_TOOLS_EXPORT std::vector<SlipEpisode> TrueSlipEpisodes(const Model& model,
                                                              const StateTrajectory& truth);

// The same for an object of N links on two arms (Model::is_chain()): the
// forces of ComputeChainForceRow at each truth row (zero covariance: every
// _std 0; no p_slip), for a model whose contacted part is the paper's
// object and that has masses (else every row solved = false), and the
// episodes of its contacts 1 and 2 by the rule above. Empty unless the
// object rests on two arms.
CRADLE_TOOLS_EXPORT std::vector<ForceRow> TrueChainForceRows(const Model& model,
                                                             const ChainSimulationResult& result);
CRADLE_TOOLS_EXPORT std::vector<SlipEpisode> TrueChainSlipEpisodes(
    const Model& model, const ChainSimulationResult& result);

// Paths of the ground-truth files a simulation also writes; empty: not
// written.
struct GroundTruthPaths {
  std::string forces;  // TrueForceRows, in the force file's format
  std::string events;  // TrueSlipEpisodes, in the slip-event file's format
};

// Writes the truth, the log and the files `extra` names, all or none
// (internal/atomic_file). Fails without writing anything when `extra`
// asks for the forces and the model has no object.
CRADLE_TOOLS_EXPORT bool WriteSimulation(const Model& model, const SimulationResult& result,
                                         const std::string& truth_path, const std::string& log_path,
                                         const GroundTruthPaths& extra, std::string* error);

// The true forces of M arms of an object of N links whose contacted part
// is not the paper's object (ComputeChainForceRowFromAngles at each row's
// true angles, std 0): what `cradle simulate --forces-truth` writes for it.
CRADLE_TOOLS_EXPORT std::vector<ChainForceRow> TrueChainForceRowsOfMArms(
    const Model& model, const ChainSimulationResult& result);

// Whether an object of N links has the files `extra` names: the slip
// episodes on two arms, the forces with masses (the paper's force file for
// a layout whose contacted part is the paper's object, that of M arms,
// ComputeChainForceRowFromAngles at the true angles, for the others).
// False with why not.
CRADLE_TOOLS_EXPORT bool CanWriteChainGroundTruth(const Model& model,
                                                  const GroundTruthPaths& extra,
                                                  std::string* why);

// WriteSimulation for an object of N links (WriteChainSimulation's truth
// and log): fails without writing anything where CanWriteChainGroundTruth
// does.
CRADLE_TOOLS_EXPORT bool WriteChainSimulation(const Model& model,
                                              const ChainSimulationResult& result,
                                              const std::string& truth_path,
                                              const std::string& log_path,
                                              const GroundTruthPaths& extra, std::string* error);

}  // namespace cradle

#endif  // CRADLE_GROUND_TRUTH_H_
