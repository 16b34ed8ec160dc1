// The accuracy benchmark's slipping cells: data/slipping.yaml's motion (both
// contacts sliding, then holding, in turn) with its object, scored on the
// contact forces and the slip episodes against the simulation's ground
// truth (cradle::TrueForceRows, cradle::TrueSlipEpisodes).
#ifndef CRADLE_BENCHMARKS_SLIPPING_CELLS_H_
#define CRADLE_BENCHMARKS_SLIPPING_CELLS_H_

#include <string>

namespace cradle {
namespace benchmarks {

// Runs every slipping cell over seeds 1..runs with each of cradle's modes,
// writes DIR/slipping.csv and replaces the "Slipping cells" section at the
// end of DIR/accuracy.md (appending it when there is none), and prints the
// section. false with a message on stderr when a simulation fails.
bool RunSlippingCells(int runs, const std::string& out_dir, const std::string& command);

}  // namespace benchmarks
}  // namespace cradle

#endif  // CRADLE_BENCHMARKS_SLIPPING_CELLS_H_
