// Internal: the `contacts` figure of cradle plot (cradle/plot.h), as gnuplot
// commands and the data files they read, for plot.cc to draw with its other
// figures (all in one script, installed together).
#ifndef CRADLE_SRC_PLOT_CONTACTS_H_
#define CRADLE_SRC_PLOT_CONTACTS_H_

#include <string>
#include <utility>
#include <vector>

#include "cradle/force_file.h"
#include "cradle/model.h"
#include "cradle/plot_inputs.h"
#include "cradle/state_file.h"

namespace cradle {
namespace internal {

struct ContactFigure {
  std::string commands;  // terminal-independent, ending with "unset multiplot"
  // The data files the commands read, by name (DataNames order).
  std::vector<std::pair<std::string, std::string>> files;
};

// The data files' names for these inputs (none without contacts.forces).
std::vector<std::string> ContactDataNames(const ContactPlotInputs& contacts, bool has_truth,
                                          bool has_estimate);

// `estimate` (may be null): the series whose d_dot and std give the slip
// probability P(|d_i'| > v), a panel of its own; `truth` (may be null): the
// true [|d_i'| > v] beside it. The force file's P(|F_i| > mu_i N_i), where
// it has it, is another panel, the true forces' beside it. Laid out for a
// canvas height_px high.
ContactFigure MakeContactFigure(const Model& model, const ContactPlotInputs& contacts,
                                const StateTrajectory* truth, const PlotSeries* estimate,
                                int height_px);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_PLOT_CONTACTS_H_
