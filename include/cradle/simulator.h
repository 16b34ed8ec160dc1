// Ground truth and a noisy tactile log from a scenario.
#ifndef CRADLE_SIMULATOR_H_
#define CRADLE_SIMULATOR_H_

#include <string>

#include "cradle/scenario.h"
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

}  // namespace cradle

#endif  // CRADLE_SIMULATOR_H_
