// Internal: a sensor whose readings stay exactly equal for a while (a stuck
// taxel) is flagged (StateFlag::kSensorStuck); its readings are still used.
#ifndef CRADLE_SRC_STUCK_SENSOR_WATCH_H_
#define CRADLE_SRC_STUCK_SENSOR_WATCH_H_

#include <array>
#include <cmath>

namespace cradle {
namespace internal {

class StuckSensorWatch {
 public:
  explicit StuckSensorWatch(double stuck_seconds) : stuck_seconds_(stuck_seconds) {}
  // Returns whether, with this sample's readings (NaN: none), a sensor has
  // repeated the same reading for stuck_seconds or more.
  bool Add(double t, const std::array<double, 2>& reading) {
    bool stuck = false;
    for (int j = 0; j < 2; ++j) {
      if (std::isnan(reading[j])) continue;
      if (!has_[j] || reading[j] != value_[j]) {
        has_[j] = true;
        value_[j] = reading[j];
        since_[j] = t;
      }
      stuck = stuck || t - since_[j] >= stuck_seconds_;
    }
    return stuck;
  }

 private:
  double stuck_seconds_;
  std::array<bool, 2> has_{};
  std::array<double, 2> value_{};
  std::array<double, 2> since_{};
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_STUCK_SENSOR_WATCH_H_
