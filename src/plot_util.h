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

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_PLOT_UTIL_H_
