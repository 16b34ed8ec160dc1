// Figures of a log's truth and estimates, drawn by gnuplot (cairo PNG and
// SVG), after the paper's Figs. 4-7.
#ifndef CRADLE_PLOT_H_
#define CRADLE_PLOT_H_

#include <string>
#include <vector>

#include "cradle/force_file.h"
#include "cradle/model.h"
#include "cradle/plot_inputs.h"
#include "cradle/slip_events.h"
#include "cradle/state_file.h"
#include "cradle/tools_export.h"

namespace cradle {

struct PlotOptions {
  int snapshots = 6;        // configurations drawn in snapshots.*
  int width_px = 1200;      // PNG size; the SVGs have the same proportions
  int height_px = 900;
  std::string gnuplot = "gnuplot";  // the executable
  // If not empty, the gnuplot script and the data files the figures are
  // drawn from are also written into this directory (created if missing);
  // `gnuplot figures.gp` run there redraws the figures. They hold only what
  // cradle computes (no paths, no gnuplot or font versions).
  std::string script_dir;
};

// Writes into out_dir (created if missing), each as .png and .svg:
//   links       per link, as in Figs. 4a/b-6a/b: roll r_a (theta_i - theta_i(0)),
//               theta_i(0) the truth's first row (else the first estimate's)
//               for every curve, length l_i and slip d_i over time;
//   velocities  as in Fig. 7a/b: roll velocity r_a theta_dot_i, l_dot_i, d_dot_i;
//   joint_path  the path of joint 3 (Figs. 4c-7c);
//   snapshots   the arms to scale, both links with their free ends, the
//               contacts and the joint at evenly spaced times (Figs. 4d-7d),
//               from the truth (or the first estimate), the first estimate
//               dashed;
//   errors      with a truth: each estimate's error in l, l_dot, d, d_dot.
// Estimates with _std columns get +-2 sigma bands. With a truth, an estimate
// whose errors in a panel are far larger than the best estimate's is drawn
// beneath the others, clipped to their scale and noted in the panel. Labels
// are drawn as written. Every estimate must have the truth's rows (same
// count, same times). Files appear only when all figures were drawn, each
// replaced atomically (or written through: see docs/cli.md);
// `written` lists the figures.
CRADLE_TOOLS_EXPORT bool WriteFigures(const Model& model, const StateTrajectory* truth,
                                      const std::vector<PlotSeries>& estimates,
                                      const std::string& out_dir, const PlotOptions& options,
                                      std::vector<std::string>* written, std::string* error);

// WriteFigures above, and with contacts.forces also
//   contacts    per contact (contact 1 left, contact 2 right), one quantity
//               per row of panels: the normal force N_i; the required
//               friction mu_i with the available friction (a horizontal
//               line, when the object gives it); the force file's p_slip_i =
//               P(|F_i| > mu_i N_i) if it has it; with an estimate,
//               P(|d_i'| > slip_speed_threshold) from the first estimate's
//               d_dot and its std (SlipProbability). Estimates with +-2 sigma
//               bands, the truth dashed where there is one (the true forces
//               and their p_slip; with a truth, its [|d_i'| > v]), estimated
//               episodes shaded and true episodes outlined dashed; the key
//               lists only what is drawn. With neither a truth nor an
//               estimate, the contacts figure alone.
CRADLE_TOOLS_EXPORT bool WriteFigures(const Model& model, const StateTrajectory* truth,
                                      const std::vector<PlotSeries>& estimates,
                                      const ContactPlotInputs& contacts, const std::string& out_dir,
                                      const PlotOptions& options, std::vector<std::string>* written,
                                      std::string* error);

// The figures of an object of N links on M arms (Model::is_chain()), from
// its state files (ReadChainStateFile), as WriteFigures draws the paper's
// object's: links and velocities with a column of panels per contact (the
// roll r_k (theta_k - theta_k(0)) on arm k of radius r_k), joint_path with
// every joint's path (the snapshot times on contact 1's joint), snapshots
// with every link from free end to free end, its joints, contacts and
// arms, and errors. Every file must be of the model's layout. With
// contacts.forces (an object on two arms: ComputeChainForceRow's force
// file), also the contacts figure, as WriteFigures draws it.
CRADLE_TOOLS_EXPORT bool WriteChainFigures(const Model& model, const ChainStateTrajectory* truth,
                                           const std::vector<ChainPlotSeries>& estimates,
                                           const std::string& out_dir, const PlotOptions& options,
                                           std::vector<std::string>* written, std::string* error);
CRADLE_TOOLS_EXPORT bool WriteChainFigures(const Model& model, const ChainStateTrajectory* truth,
                                           const std::vector<ChainPlotSeries>& estimates,
                                           const ContactPlotInputs& contacts,
                                           const std::string& out_dir, const PlotOptions& options,
                                           std::vector<std::string>* written, std::string* error);

// Every file WriteFigures writes for this truth (or none), number of
// estimates and contact inputs: the figures in out_dir and, with
// options.script_dir, the script and data files there.
CRADLE_TOOLS_EXPORT std::vector<std::string> PlotOutputPaths(
    const std::string& out_dir, const PlotOptions& options, bool has_truth, std::size_t estimates,
    const ContactPlotInputs& contacts = ContactPlotInputs());

}  // namespace cradle

#endif  // CRADLE_PLOT_H_
