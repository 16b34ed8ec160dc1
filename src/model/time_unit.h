// Internal: a log whose times are not in seconds (milliseconds,
// microseconds) still increases, so every check of a row passes; its sample
// rate gives it away. Tactile skins read at 10 Hz and faster, so a median
// step of a second or more over a log's first steps is a wrong unit, not a
// slow skin.
#ifndef CRADLE_SRC_TIME_UNIT_H_
#define CRADLE_SRC_TIME_UNIT_H_

#include <cstddef>
#include <string>
#include <vector>

namespace cradle {
namespace internal {

// The steps judged: a log's first ones, so that a stream is judged as early
// as a whole log and by the same rows.
inline constexpr std::size_t kTimeUnitSteps = 10;

// "" when the median of steps_s (the differences of consecutive times, as
// given) is below 1 or there are none; else what the unit looks like.
std::string TimeUnitError(std::vector<double> steps_s);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_TIME_UNIT_H_
