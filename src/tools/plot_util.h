// Internal: the text helpers the figures' gnuplot scripts are written with.
#ifndef CRADLE_SRC_PLOT_UTIL_H_
#define CRADLE_SRC_PLOT_UTIL_H_

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace cradle {
namespace internal {

// Plot data need no more digits than a figure can show; fewer also keep the
// script's inputs the same when an estimate changes in its last bits.
inline std::string Num(double value) {
  if (!std::isfinite(value)) return "NaN";
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", value);
  return text;
}
inline std::string TimeNum(double t) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.9g", t);
  return text;
}

// A gnuplot string literal of `text`, drawn as written when the command
// says `noenhanced` (control characters become spaces).
inline std::string Quote(const std::string& text) {
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) ? ' ' : c;
  }
  return quoted + "\"";
}

// The q-quantile of the finite entries (NaN if none).
inline double Quantile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }),
          v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// The time figures' layout: `rows` panels high and `columns` wide (link or
// contact 1 left), under a key on a line of its own beneath the title, on a
// canvas height_px high. Positions in screen units.
class PanelGrid {
 public:
  PanelGrid(std::size_t rows, int height_px, int columns = 2)
      : px_(1.0 / height_px),
        width_((kRight - kLeft - (columns - 1) * kGap) / columns),
        height_((Top() - 50 * px_ - (static_cast<double>(rows) - 1) * 62 * px_) /
                static_cast<double>(rows)) {}

  // The margins of the panel at `row` (0 at the top) and `column` (0 left).
  std::string Margins(std::size_t row, int column) const {
    const double x0 = kLeft + column * (width_ + kGap);
    const double y1 = Top() - static_cast<double>(row) * (height_ + 62 * px_);
    return MarginCommands(x0, x0 + width_, y1 - height_, y1);
  }

  // An empty plot across the figure whose key is the legend; "plot " ends
  // it, for the entries to follow.
  std::string KeyPlot() const {
    return MarginCommands(0.02, 0.98, Top() + 34 * px_, Top() + 54 * px_) +
           "unset title\nunset xlabel\nunset ylabel\nunset border\nunset tics\nunset grid\n"
           "set xrange [0:1]\nset yrange [0:1]\nset key at screen 0.5," +
           Num(Top() + 44 * px_) + " center center horizontal noenhanced samplen 3\nplot ";
  }

 private:
  static constexpr double kLeft = 0.07, kRight = 0.98, kGap = 0.08;
  double Top() const { return 1.0 - 92 * px_; }
  static std::string MarginCommands(double left, double right, double bottom, double top) {
    return "set lmargin at screen " + Num(left) + "\nset rmargin at screen " + Num(right) +
           "\nset bmargin at screen " + Num(bottom) + "\nset tmargin at screen " + Num(top) +
           "\n";
  }
  double px_;  // one pixel
  double width_, height_;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_PLOT_UTIL_H_
