#include "util/median.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace cradle {
namespace internal {

double Median(std::vector<double> values) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

}  // namespace internal
}  // namespace cradle
