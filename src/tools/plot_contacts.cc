#include "tools/plot_contacts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "cradle/slip_events.h"
#include "tools/plot_util.h"

namespace cradle {
namespace internal {
namespace {

// Columns of contacts.dat and contacts_truth.dat (1-based, as gnuplot
// counts): t, then per quantity contact 1's value and std, contact 2's
// (the force file's order), then the two probabilities of each kind.
enum ContactColumn {
  kColN = 2,       // N1 at 2 (std 3), N2 at 4 (std 5)
  kColMu = 10,     // mu1 at 10 (std 11), mu2 at 12 (std 13)
  kColPForce = 14, // P(|F_i| > mu_i N_i) at 14, 15 (no std)
  kColPRate = 16,  // P(|d_i'| > v) at 16, 17 (no std)
};

const char* const kEstimateColour = "#1f77b4";
const char* const kEpisodeColour = "#ff7f0e";
const char* const kAvailableColour = "#d62728";

using Probabilities = std::vector<Eigen::Vector2d>;

std::string Row(const ForceRow& row, const Eigen::Vector2d& p_force,
                const Eigen::Vector2d& p_rate) {
  std::vector<double> values = ForceRowValues(row, false);
  std::string out = TimeNum(values[0]);
  for (std::size_t i = 1; i < values.size(); ++i) out += ' ' + Num(values[i]);
  for (const Eigen::Vector2d* p : {&p_force, &p_rate}) out += ' ' + Num((*p)(0)) + ' ' + Num((*p)(1));
  return out + '\n';
}

// The force file's P(|F_i| > mu_i N_i) per row (NaN without it).
Probabilities ForceProbabilities(const ForceFile& forces) {
  Probabilities p(forces.rows.size(), Eigen::Vector2d::Constant(std::nan("")));
  if (!forces.has_slip_probability) return p;
  for (std::size_t k = 0; k < forces.rows.size(); ++k) {
    p[k] = forces.rows[k].estimate.slip_probability;
  }
  return p;
}

// P(|d_i'| > v) at each force row's time from the state row at that time
// (NaN where none; with `with_std` false, or no std, the indicator).
Probabilities RateProbabilities(const ForceFile& forces, const StateTrajectory* rates,
                                bool with_std, double threshold) {
  Probabilities p(forces.rows.size(), Eigen::Vector2d::Constant(std::nan("")));
  if (rates == nullptr) return p;
  const bool has_std = with_std && rates->has_std;
  std::size_t j = 0;
  for (std::size_t k = 0; k < forces.rows.size(); ++k) {
    const double t = forces.rows[k].t_s;
    while (j < rates->rows.size() && rates->rows[j].t < t - 1e-9) ++j;
    if (j == rates->rows.size() || std::abs(rates->rows[j].t - t) > 1e-9) continue;
    const StateRow& row = rates->rows[j];
    const int columns[2] = {StateColumn::kD1Dot, StateColumn::kD2Dot};
    for (int i = 0; i < 2; ++i) {
      p[k](i) = SlipProbability(row.value[columns[i]], has_std ? row.std[columns[i]] : 0.0,
                                threshold);
    }
  }
  return p;
}

std::string Data(const ForceFile& forces, const Probabilities& p_force,
                 const Probabilities& p_rate) {
  std::string out;
  for (std::size_t k = 0; k < forces.rows.size(); ++k) {
    out += Row(forces.rows[k], p_force[k], p_rate[k]);
  }
  return out;
}

// A panel's y range: the central 98 % of the estimate's values with their
// +-2 sigma bands, the truth's values and `extra`, with a margin.
void ValueRange(const ForceFile& forces, const ForceFile* truth, int column, double extra,
                double* low, double* high) {
  std::vector<double> lows, highs, reference;
  const auto value = [&](const ForceRow& row, bool std) {
    return ForceRowValues(row, false)[static_cast<std::size_t>(column - 1 + (std ? 1 : 0))];
  };
  for (const ForceRow& row : forces.rows) {
    const double v = value(row, false), s = value(row, true);
    lows.push_back(v - 2.0 * s);
    highs.push_back(v + 2.0 * s);
  }
  *low = Quantile(lows, 0.01);
  *high = Quantile(highs, 0.99);
  if (truth != nullptr) {
    for (const ForceRow& row : truth->rows) reference.push_back(value(row, false));
    const double t_low = Quantile(reference, 0.0), t_high = Quantile(reference, 1.0);
    if (std::isfinite(t_low)) *low = std::isfinite(*low) ? std::min(*low, t_low) : t_low;
    if (std::isfinite(t_high)) *high = std::isfinite(*high) ? std::max(*high, t_high) : t_high;
  }
  if (std::isfinite(extra)) {
    *low = std::isfinite(*low) ? std::min(*low, extra) : extra;
    *high = std::isfinite(*high) ? std::max(*high, extra) : extra;
  }
  if (!std::isfinite(*low) || !std::isfinite(*high)) {
    *low = 0.0;
    *high = 1.0;
  }
  const double margin = std::max(0.08 * (*high - *low), 1e-6 * std::max(1.0, std::abs(*high)));
  *low -= margin;
  *high += margin;
}

bool HasEpisodes(const std::vector<SlipEpisode>* episodes) {
  if (episodes == nullptr) return false;
  for (const SlipEpisode& e : *episodes) {
    if (e.contact == 0 || e.contact == 1) return true;
  }
  return false;
}

// The episodes of `contact` as rectangles behind the panel's curves.
std::string Episodes(const std::vector<SlipEpisode>* episodes, int contact, bool truth,
                     int* object) {
  std::ostringstream out;
  if (episodes == nullptr) return "";
  for (const SlipEpisode& e : *episodes) {
    if (e.contact != contact) continue;
    out << "set object " << (*object)++ << " rect from " << Num(e.start_time_s)
        << ", graph 0 to " << Num(e.end_time_s) << ", graph 1 ";
    if (truth) {
      out << "fs empty border lc rgb \"#000000\" lw 1 dt 2 front\n";
    } else {
      out << "fc rgb " << Quote(kEpisodeColour) << " fs transparent solid 0.2 noborder behind\n";
    }
  }
  return out.str();
}

// One quantity, in a row of two panels (contact 1 left).
struct PanelSpec {
  std::string title, ylabel;
  int column;            // contact 1's value column; contact 2's is column + 2 (P: + 1)
  bool has_std;          // drawn with a +-2 sigma band
  bool truth_drawn;      // contacts_truth.dat's column drawn dashed beside it
  Eigen::Vector2d line;  // a horizontal line per contact (NaN: none)
};

// Whether a truth is drawn: the true forces, or with an estimate's rates
// the truth's [|d_i'| > v].
bool DrawsTruth(const ContactPlotInputs& contacts, bool has_truth, bool has_estimate) {
  return contacts.forces_truth != nullptr || (has_truth && has_estimate);
}

// The panels, each one quantity: N; the required friction with the
// available one; the force file's P(|F| > mu N) where it has it; the
// estimate's P(|d'| > v) where one is given.
std::vector<PanelSpec> ContactPanels(const Model& model, const ContactPlotInputs& contacts,
                                     const StateTrajectory* truth, const PlotSeries* estimate) {
  const Eigen::Vector2d none = Eigen::Vector2d::Constant(std::nan(""));
  const Eigen::Vector2d available =
      model.has_object ? model.object.friction_coefficients : none;
  const bool true_forces = contacts.forces_truth != nullptr;
  std::vector<PanelSpec> panels = {
      {"normal force N", "N (N)", kColN, true, true_forces, none},
      {"required friction μ", "μ", kColMu, true, true_forces, available},
  };
  if (contacts.forces->has_slip_probability) {
    panels.push_back({"friction exceeded, P(|F| > μ N)", "probability", kColPForce, false,
                      true_forces && contacts.forces_truth->has_slip_probability, none});
  }
  if (estimate != nullptr) {
    panels.push_back({"slip, P(|dd/dt| > " + Num(model.slip_speed_threshold_mps) + " m/s) of " +
                          estimate->label,
                      "probability", kColPRate, false, truth != nullptr, none});
  }
  return panels;
}

// The data files: the estimate's forces and probabilities, and where a
// truth is drawn the truth's in the same columns (NaN where it has none).
std::vector<std::pair<std::string, std::string>> ContactFiles(const Model& model,
                                                              const ContactPlotInputs& contacts,
                                                              const StateTrajectory* truth,
                                                              const PlotSeries* estimate) {
  const ForceFile& forces = *contacts.forces;
  const double v = model.slip_speed_threshold_mps;
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back(
      "contacts.dat",
      Data(forces, ForceProbabilities(forces),
           RateProbabilities(forces, estimate ? &estimate->trajectory : nullptr, true, v)));
  if (!DrawsTruth(contacts, truth != nullptr, estimate != nullptr)) return files;
  ForceFile blank;  // the estimate's times, no forces
  for (const ForceRow& row : forces.rows) {
    blank.rows.emplace_back();
    blank.rows.back().t_s = row.t_s;
  }
  const ForceFile& base = contacts.forces_truth != nullptr ? *contacts.forces_truth : blank;
  files.emplace_back("contacts_truth.dat",
                     Data(base, ForceProbabilities(base),
                          RateProbabilities(base, estimate ? truth : nullptr, false, v)));
  return files;
}

// The commands of one panel: its range, episodes and curves.
std::string PanelCommands(const PanelSpec& panel, int contact, const ContactPlotInputs& contacts) {
  const int value = panel.has_std ? panel.column + 2 * contact : panel.column + contact;
  const double line = panel.line(contact);
  double low = -0.05, high = 1.05;
  if (panel.has_std) ValueRange(*contacts.forces, contacts.forces_truth, value, line, &low, &high);
  std::ostringstream out;
  out << "set title " << Quote(panel.title + ", contact " + std::to_string(contact + 1))
      << " noenhanced\nset ylabel " << Quote(panel.ylabel) << "\nset yrange [" << Num(low) << ":"
      << Num(high) << "]\n";
  int object = 1;
  out << Episodes(contacts.events, contact, false, &object)
      << Episodes(contacts.events_truth, contact, true, &object);
  const std::string v = std::to_string(value), s = std::to_string(value + 1);
  std::vector<std::string> items;
  if (panel.has_std) {
    items.push_back("\"contacts.dat\" using 1:($" + v + "-2*$" + s + "):($" + v + "+2*$" + s +
                    ") with filledcurves fc rgb " + Quote(kEstimateColour) +
                    " fs transparent solid 0.18 noborder notitle");
  }
  if (std::isfinite(line)) {
    items.push_back(Num(line) + " with lines lw 1.5 lc rgb " + Quote(kAvailableColour) +
                    " notitle");
  }
  items.push_back("\"contacts.dat\" using 1:" + v + " with lines lw 1.5 lc rgb " +
                  Quote(kEstimateColour) + " notitle");
  // The truth over the estimate, dashed, so that both stay visible.
  if (panel.truth_drawn) {
    items.push_back("\"contacts_truth.dat\" using 1:" + v +
                    " with lines lw 1.5 dt 2 lc rgb \"#000000\" notitle");
  }
  out << "plot ";
  for (std::size_t i = 0; i < items.size(); ++i) out << (i ? ", \\\n     " : "") << items[i];
  out << "\nunset object\n";
  return out.str();
}

// The legend: what the panels draw, and nothing they do not.
std::string ContactKey(const std::vector<PanelSpec>& panels, const ContactPlotInputs& contacts,
                       const PlotSeries* estimate) {
  std::ostringstream out;
  out << "NaN with lines lw 1.5 lc rgb " << Quote(kEstimateColour) << " title "
      << Quote(std::string(estimate != nullptr ? estimate->label : "estimate") + " (±2σ)");
  bool truth = false, available = false;
  for (const PanelSpec& panel : panels) {
    truth = truth || panel.truth_drawn;
    available = available || std::isfinite(panel.line(0)) || std::isfinite(panel.line(1));
  }
  if (truth) out << ", NaN with lines lw 1.5 dt 2 lc rgb \"#000000\" title \"truth\"";
  if (available) {
    out << ", NaN with lines lw 1.5 lc rgb " << Quote(kAvailableColour)
        << " title \"available μ\"";
  }
  if (HasEpisodes(contacts.events)) {
    out << ", NaN with boxes fs transparent solid 0.2 noborder fc rgb " << Quote(kEpisodeColour)
        << " title \"estimated slip episode\"";
  }
  if (HasEpisodes(contacts.events_truth)) {
    out << ", NaN with boxes fs empty border lc rgb \"#000000\" lc rgb \"#000000\" dt 2 "
           "title \"true slip episode\"";
  }
  return out.str();
}

}  // namespace

std::vector<std::string> ContactDataNames(const ContactPlotInputs& contacts, bool has_truth,
                                          bool has_estimate) {
  if (contacts.forces == nullptr) return {};
  std::vector<std::string> names = {"contacts.dat"};
  if (DrawsTruth(contacts, has_truth, has_estimate)) names.push_back("contacts_truth.dat");
  return names;
}

ContactFigure MakeContactFigure(const Model& model, const ContactPlotInputs& contacts,
                                const StateTrajectory* truth, const PlotSeries* estimate,
                                int height_px) {
  ContactFigure figure;
  figure.files = ContactFiles(model, contacts, truth, estimate);
  const std::vector<PanelSpec> panels = ContactPanels(model, contacts, truth, estimate);
  const PanelGrid grid(panels.size(), height_px);
  std::string title = "Contact forces, required friction and slip";
  if (estimate != nullptr) title += " (" + estimate->label + ")";
  std::ostringstream out;
  out << "set multiplot title " << Quote(title) << " noenhanced\nset xrange ["
      << Num(contacts.forces->rows.front().t_s) << ":" << Num(contacts.forces->rows.back().t_s)
      << "]\n";
  for (std::size_t r = 0; r < panels.size(); ++r) {
    out << (r + 1 == panels.size() ? "set xlabel \"t (s)\"\n" : "unset xlabel\n");
    for (int contact = 0; contact < 2; ++contact) {
      out << grid.Margins(r, contact) << PanelCommands(panels[r], contact, contacts);
    }
  }
  out << grid.KeyPlot() << ContactKey(panels, contacts, estimate) << "\nunset multiplot\n";
  figure.commands = out.str();
  return figure;
}

}  // namespace internal
}  // namespace cradle
