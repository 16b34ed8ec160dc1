// Ground truth and a noisy tactile log from a scenario.
#ifndef CRADLE_SIMULATOR_H_
#define CRADLE_SIMULATOR_H_

#include <string>
#include <vector>

#include "cradle/scenario.h"
#include "cradle/state.h"
#include "cradle/state_file.h"
#include "cradle/tactile_log.h"
#include "cradle/tools_export.h"

namespace cradle {

struct SimulationResult {
  StateTrajectory truth;  // one row per log row, no _std columns
  TactileLog log;
};

// Simulates `scenario` with random draws seeded by `seed` (the same seed gives
// the same log on every platform). Log rows are the union of both sensors'
// sample times; a sensor that does not sample at a row's time leaves its cell
// empty. The truth satisfies eqs. 11 and 17 to round-off at every row.
// Fails, naming the time, if the motion reaches the singular configuration
// (|sin(theta2 - theta1)| < min_abs_sin) or a contact runs off its link
// (l_i outside [0, a_i]).
CRADLE_TOOLS_EXPORT bool Simulate(const Scenario& scenario, unsigned long long seed,
                                  SimulationResult* result, std::string* error);

// Writes the truth and the log; either both files are replaced or neither.
CRADLE_TOOLS_EXPORT bool WriteSimulation(const SimulationResult& result,
                                         const std::string& truth_path, const std::string& log_path,
                                         std::string* error);

// An object of N links on M arms (scenario.model.is_chain()): the truth of
// every row in StateLayout's columns (contact angles, lengths and slips
// with their rates, joints, hanging links' angles) and the readings.
struct ChainSimulationResult {
  StateLayout layout;
  std::vector<double> t;                   // s, per row
  std::vector<std::vector<double>> truth;  // per row, layout.columns() values
  std::vector<std::vector<double>> theta;  // per row, M readings (NaN: none)
};

// Simulates an object of N links as Simulate does the paper's (the same
// noise model, one stream of draws, a reading drawn for every skin at every
// row): the driven angles (Scenario::Chain) move, the other angles and the
// lengths solve the closures (chain_geometry.h, eq. 11 per pair of
// contacts) by Newton's method from the previous row, their rates the
// closures' derivatives (eq. 17). A hanging link hangs along gravity from
// its joint when the joint is frictionless; a stiff joint holds it where
// its stiffness moment balances the weight beyond it. Fails, naming the
// time, where the closures become singular (smallest singular value of
// their Jacobian below min_abs_sin), do not converge, or a contact runs off
// its link (l_k outside [0, a]).
CRADLE_TOOLS_EXPORT bool SimulateChain(const Scenario& scenario, unsigned long long seed,
                                       ChainSimulationResult* result, std::string* error);

// The truth (t and the layout's columns, as StateLayout::Header names
// them) and the log (t, theta1..thetaM; an empty cell for no reading).
CRADLE_TOOLS_EXPORT std::string FormatChainTruth(const ChainSimulationResult& result);
CRADLE_TOOLS_EXPORT std::string FormatChainLog(const ChainSimulationResult& result);
// Writes both; either both files are replaced or neither.
CRADLE_TOOLS_EXPORT bool WriteChainSimulation(const ChainSimulationResult& result,
                                              const std::string& truth_path,
                                              const std::string& log_path, std::string* error);

}  // namespace cradle

#endif  // CRADLE_SIMULATOR_H_
