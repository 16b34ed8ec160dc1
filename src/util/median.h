// Internal: the median of a sample (the slip-event evaluation's onset
// delays, the accuracy benchmark's tables).
#ifndef CRADLE_SRC_MEDIAN_H_
#define CRADLE_SRC_MEDIAN_H_

#include <vector>

namespace cradle {
namespace internal {

// The median of `values` (NaN if empty; the mean of the middle two for an
// even count).
double Median(std::vector<double> values);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_MEDIAN_H_
