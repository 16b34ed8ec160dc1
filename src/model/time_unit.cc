#include "model/time_unit.h"

#include <algorithm>
#include <cstdio>

#include "util/csv.h"

namespace cradle {
namespace internal {

std::string TimeUnitError(std::vector<double> steps_s) {
  if (steps_s.empty()) return "";
  std::nth_element(steps_s.begin(), steps_s.begin() + steps_s.size() / 2, steps_s.end());
  const double median_s = steps_s[steps_s.size() / 2];
  if (!(median_s >= 1.0)) return "";
  const std::string steps = steps_s.size() == 1 ? "its first step"
                                                : "the median of its first " +
                                                      std::to_string(steps_s.size()) + " steps";
  char rate_hz[32];
  std::snprintf(rate_hz, sizeof(rate_hz), "%.3g", 1.0 / median_s);
  return "t steps by " + FormatNumber(median_s) + " between rows (" + steps +
         "): in seconds, as cradle reads t, a sample rate of " + rate_hz +
         " Hz, where tactile skins read at 10 Hz and faster; t looks like it is in " +
         (median_s >= 1000.0 ? "microseconds (divide it by 1e6)"
                             : "milliseconds (divide it by 1000)");
}

}  // namespace internal
}  // namespace cradle
