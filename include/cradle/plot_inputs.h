// What the figures of plot.h are drawn from: the estimates with their
// labels, and the contact forces and slip episodes of the `contacts` figure.
#ifndef CRADLE_PLOT_INPUTS_H_
#define CRADLE_PLOT_INPUTS_H_

#include <string>
#include <vector>

#include "cradle/chain_state_file.h"
#include "cradle/state_file.h"

namespace cradle {

// force_file.h, slip_events.h: the contact inputs are pointers to them.
struct ForceFile;
struct SlipEpisode;

struct PlotSeries {
  std::string label;  // legend text, e.g. the estimation mode
  StateTrajectory trajectory;
};

// An estimate of an object of N links on M arms (chain_state_file.h).
struct ChainPlotSeries {
  std::string label;
  ChainStateTrajectory trajectory;
};

// What the `contacts` figure is drawn from; without `forces`, no figure.
// The pointers are not owned and must outlive the call.
struct ContactPlotInputs {
  const ForceFile* forces = nullptr;        // an estimate's (cradle estimate --forces)
  const ForceFile* forces_truth = nullptr;  // optional: drawn dashed
  const std::vector<SlipEpisode>* events = nullptr;        // optional: shaded
  const std::vector<SlipEpisode>* events_truth = nullptr;  // optional: dashed outlines
};

}  // namespace cradle

#endif  // CRADLE_PLOT_INPUTS_H_
