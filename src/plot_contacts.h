// Internal: the `contacts` figure of cradle plot (plot.h), as gnuplot
// commands and the data files they read, for plot.cc to draw with its other
// figures (all in one script, installed together).
#ifndef CRADLE_SRC_PLOT_CONTACTS_H_
#define CRADLE_SRC_PLOT_CONTACTS_H_

#include <string>
#include <utility>
#include <vector>

#include "cradle/model.h"
#include "cradle/plot.h"
#include "cradle/state_file.h"

namespace cradle {
namespace internal {

struct ContactFigure {
  std::string commands;  // terminal-independent, ending with "unset multiplot"
  // The data files the commands read, by name (DataNames order).
  std::vector<std::pair<std::string, std::string>> files;
};

// The data files' names for these inputs (none without contacts.forces).
std::vector<std::string> ContactDataNames(const ContactPlotInputs& contacts, bool has_truth);

// `estimate` (may be null): the series whose d_dot and std give the slip
// probability; `truth` (may be null): the true [|d_i'| > v] beside it (with
// an estimate's rates; else the true forces' p_slip is). Laid out for a
// canvas height_px high.
ContactFigure MakeContactFigure(const Model& model, const ContactPlotInputs& contacts,
                                const StateTrajectory* truth, const PlotSeries* estimate,
                                int height_px);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_PLOT_CONTACTS_H_
