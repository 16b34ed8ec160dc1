#include "plot_contacts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "cradle/slip_events.h"
#include "plot_util.h"

namespace cradle {
namespace internal {
namespace {

// Columns of contacts.dat and contacts_truth.dat (1-based, as gnuplot
// counts): t, then per quantity contact 1's value and std, contact 2's.
enum ContactColumn {
  kColN = 2,    // N1 at 2 (std 3), N2 at 4 (std 5)
  kColMu = 10,  // mu1 at 10 (std 11), mu2 at 12 (std 13)
  kColP = 14,   // P1 at 14, P2 at 15 (no std)
};

const char* const kEstimateColour = "#1f77b4";
const char* const kEpisodeColour = "#ff7f0e";
const char* const kAvailableColour = "#d62728";

// One row: t, N1, sN1, N2, sN2, F1, sF1, F2, sF2, mu1, smu1, mu2, smu2 (the
// force file's order) and the two probabilities.
std::string Row(const ForceRow& row, double p1, double p2) {
  std::vector<double> values = ForceRowValues(row, false);
  std::string out = TimeNum(values[0]);
  for (std::size_t i = 1; i < values.size(); ++i) out += ' ' + Num(values[i]);
  return out + ' ' + Num(p1) + ' ' + Num(p2) + '\n';
}

// The probability of each force row: from the estimate's row at the same
// time when it has one, else the force file's p_slip.
std::vector<Eigen::Vector2d> Probabilities(const ForceFile& forces, const StateTrajectory* rates,
                                           bool rates_have_std, double threshold) {
  std::vector<Eigen::Vector2d> p(forces.rows.size(),
                                 Eigen::Vector2d::Constant(std::nan("")));
  std::size_t j = 0;
  for (std::size_t k = 0; k < forces.rows.size(); ++k) {
    const double t = forces.rows[k].t_s;
    if (rates == nullptr) {
      if (forces.has_slip_probability) p[k] = forces.rows[k].estimate.slip_probability;
      continue;
    }
    while (j < rates->rows.size() && rates->rows[j].t < t - 1e-9) ++j;
    if (j == rates->rows.size() || std::abs(rates->rows[j].t - t) > 1e-9) continue;
    const StateRow& row = rates->rows[j];
    const int columns[2] = {StateColumn::kD1Dot, StateColumn::kD2Dot};
    for (int i = 0; i < 2; ++i) {
      const double sigma = rates_have_std ? row.std[columns[i]] : 0.0;
      p[k](i) = SlipProbability(row.value[columns[i]], sigma, threshold);
    }
  }
  return p;
}

std::string Data(const ForceFile& forces, const std::vector<Eigen::Vector2d>& p) {
  std::string out;
  for (std::size_t k = 0; k < forces.rows.size(); ++k) out += Row(forces.rows[k], p[k](0), p[k](1));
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

struct PanelSpec {
  std::string title, ylabel;
  int column;        // contact 1's value column; contact 2's is column + 2 (P: + 1)
  bool has_std;
};

}  // namespace

std::vector<std::string> ContactDataNames(const ContactPlotInputs& contacts, bool has_truth) {
  if (contacts.forces == nullptr) return {};
  std::vector<std::string> names = {"contacts.dat"};
  if (contacts.forces_truth != nullptr || has_truth) names.push_back("contacts_truth.dat");
  return names;
}

ContactFigure MakeContactFigure(const Model& model, const ContactPlotInputs& contacts,
                                const StateTrajectory* truth, const PlotSeries* estimate,
                                int height_px) {
  ContactFigure figure;
  const ForceFile& forces = *contacts.forces;
  const double v = model.slip_speed_threshold_mps;
  const bool from_rates = estimate != nullptr && estimate->trajectory.has_std;
  const std::vector<Eigen::Vector2d> p =
      Probabilities(forces, from_rates ? &estimate->trajectory : nullptr, true, v);
  figure.files.emplace_back("contacts.dat", Data(forces, p));
  const bool has_truth_file = contacts.forces_truth != nullptr || truth != nullptr;
  if (has_truth_file) {
    // The truth's forces where given, else only its [|d'| > v] on the
    // estimate's rows (NaN forces are not drawn).
    ForceFile empty;
    for (const ForceRow& row : forces.rows) {
      ForceRow blank;
      blank.t_s = row.t_s;
      empty.rows.push_back(blank);
    }
    const ForceFile& base = contacts.forces_truth != nullptr ? *contacts.forces_truth : empty;
    // The same probability as the estimate's: the true [|d'| > v] beside
    // P(|d'| > v), the true forces' p_slip beside the force file's.
    const std::vector<Eigen::Vector2d> truth_p =
        Probabilities(base, from_rates ? truth : nullptr, false, v);
    figure.files.emplace_back("contacts_truth.dat", Data(base, truth_p));
  }

  const Eigen::Vector2d available = model.has_object ? model.object.friction_coefficients
                                                     : Eigen::Vector2d::Constant(std::nan(""));
  const std::string p_label = from_rates ? "P(|dd/dt| > " + Num(v) + " m/s)"
                                         : "P(|F| > μ N) (force file)";
  const std::vector<PanelSpec> panels = {
      {"normal force N", "N (N)", kColN, true},
      {"required friction μ (available: red line)", "μ", kColMu, true},
      {"slip probability " + p_label, "probability", kColP, false},
  };
  const double t0 = forces.rows.front().t_s, t1 = forces.rows.back().t_s;
  const double px = 1.0 / height_px;
  const double left = 0.07, right = 0.98, gap = 0.08;
  const double bottom = 50 * px, top = 1.0 - 92 * px, vgap = 62 * px;
  const double width = (right - left - gap) / 2;
  const double height = (top - bottom - 2 * vgap) / 3;
  std::ostringstream out;
  std::string title = "Contact forces, required friction and slip";
  if (estimate != nullptr) title += " (" + estimate->label + ")";
  out << "set multiplot title " << Quote(title) << " noenhanced\n"
      << "set xrange [" << Num(t0) << ":" << Num(t1) << "]\n";
  for (std::size_t r = 0; r < panels.size(); ++r) {
    const PanelSpec& panel = panels[r];
    out << (r + 1 == panels.size() ? "set xlabel \"t (s)\"\n" : "unset xlabel\n");
    for (int contact = 0; contact < 2; ++contact) {
      const double x0 = left + contact * (width + gap);
      const double y1 = top - static_cast<double>(r) * (height + vgap);
      out << "set lmargin at screen " << Num(x0) << "\nset rmargin at screen " << Num(x0 + width)
          << "\nset bmargin at screen " << Num(y1 - height) << "\nset tmargin at screen "
          << Num(y1) << "\n";
      const int value = panel.has_std ? panel.column + 2 * contact : panel.column + contact;
      double low = -0.05, high = 1.05;
      const double line = panel.column == kColMu ? available(contact) : std::nan("");
      if (panel.has_std) {
        ValueRange(forces, contacts.forces_truth, value, line, &low, &high);
      }
      out << "set title " << Quote(panel.title + ", contact " + std::to_string(contact + 1))
          << " noenhanced\nset ylabel " << Quote(panel.ylabel) << "\nset yrange [" << Num(low)
          << ":" << Num(high) << "]\n";
      int object = 1;
      out << Episodes(contacts.events, contact, false, &object)
          << Episodes(contacts.events_truth, contact, true, &object);
      std::vector<std::string> items;
      if (panel.has_std) {
        items.push_back("\"contacts.dat\" using 1:($" + std::to_string(value) + "-2*$" +
                        std::to_string(value + 1) + "):($" + std::to_string(value) + "+2*$" +
                        std::to_string(value + 1) + ") with filledcurves fc rgb " +
                        Quote(kEstimateColour) + " fs transparent solid 0.18 noborder notitle");
      }
      if (std::isfinite(line)) {
        items.push_back(Num(line) + " with lines lw 1.5 lc rgb " + Quote(kAvailableColour) +
                        " notitle");
      }
      items.push_back("\"contacts.dat\" using 1:" + std::to_string(value) +
                      " with lines lw 1.5 lc rgb " + Quote(kEstimateColour) + " notitle");
      // The truth over the estimate, dashed, so that both stay visible.
      const bool true_p_slip =
          contacts.forces_truth != nullptr && contacts.forces_truth->has_slip_probability;
      const bool truth_drawn = panel.has_std ? contacts.forces_truth != nullptr
                               : from_rates  ? truth != nullptr
                                             : true_p_slip;
      if (has_truth_file && truth_drawn) {
        items.push_back("\"contacts_truth.dat\" using 1:" + std::to_string(value) +
                        " with lines lw 1.5 dt 2 lc rgb \"#000000\" notitle");
      }
      out << "plot ";
      for (std::size_t i = 0; i < items.size(); ++i) out << (i ? ", \\\n     " : "") << items[i];
      out << "\nunset object\n";
    }
  }
  // The key on a line of its own beneath the title.
  out << "set lmargin at screen 0.02\nset rmargin at screen 0.98\nset bmargin at screen "
      << Num(top + 34 * px) << "\nset tmargin at screen " << Num(top + 54 * px)
      << "\nunset title\nunset xlabel\nunset ylabel\nunset border\nunset tics\nunset grid\n"
         "set xrange [0:1]\nset yrange [0:1]\nset key at screen 0.5,"
      << Num(top + 44 * px) << " center center horizontal noenhanced samplen 3\nplot "
      << "NaN with lines lw 1.5 lc rgb " << Quote(kEstimateColour) << " title "
      << Quote(std::string(estimate != nullptr ? estimate->label : "estimate") + " (±2σ)");
  if (has_truth_file) out << ", NaN with lines lw 1.5 dt 2 lc rgb \"#000000\" title \"truth\"";
  if (std::isfinite(available(0)) || std::isfinite(available(1))) {
    out << ", NaN with lines lw 1.5 lc rgb " << Quote(kAvailableColour)
        << " title \"available μ\"";
  }
  if (contacts.events != nullptr) {
    out << ", NaN with boxes fs transparent solid 0.2 noborder fc rgb " << Quote(kEpisodeColour)
        << " title \"estimated slip episode\"";
  }
  if (contacts.events_truth != nullptr) {
    out << ", NaN with boxes fs empty border lc rgb \"#000000\" lc rgb \"#000000\" dt 2 "
           "title \"true slip episode\"";
  }
  out << "\nunset multiplot\n";
  figure.commands = out.str();
  return figure;
}

}  // namespace internal
}  // namespace cradle
