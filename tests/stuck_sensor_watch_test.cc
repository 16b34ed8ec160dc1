// The stuck-sensor watch (stuck_sensor_watch.h): exactly equal readings for
// stuck_seconds flag a sensor; missing readings neither reset nor count.
#include "solver/stuck_sensor_watch.h"

#include <limits>

#include "gtest/gtest.h"

namespace cradle {
namespace internal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Stuck at exactly stuck_seconds of equal readings, not a sample before
// (a `>` for `>=`, or the clock started at the second equal reading,
// fails here). Times in binary fractions, so that the differences are exact.
TEST(StuckSensorWatch, StuckAfterExactlyStuckSecondsOfEqualReadings) {
  StuckSensorWatch watch(0.5);
  for (double t = 0.0; t < 0.5; t += 0.125) {
    EXPECT_FALSE(watch.Add(t, {1.25, 0.5 + t})) << t;
  }
  EXPECT_TRUE(watch.Add(0.5, {1.25, 2.0}));
  EXPECT_TRUE(watch.Add(0.625, {1.25, 3.0}));
}

// The second sensor on its own, the first changing.
TEST(StuckSensorWatch, EitherSensorCanBeStuck) {
  StuckSensorWatch watch(0.25);
  EXPECT_FALSE(watch.Add(0.0, {0.0, 2.0}));
  EXPECT_FALSE(watch.Add(0.125, {0.5, 2.0}));
  EXPECT_TRUE(watch.Add(0.25, {1.0, 2.0}));
}

// A missing reading is no evidence either way: it does not restart the
// clock (a NaN compared as a new value would) nor stand for a repeat
// (a reading missing for stuck_seconds is not a stuck sensor).
TEST(StuckSensorWatch, AMissingReadingNeitherResetsNorCounts) {
  StuckSensorWatch watch(0.5);
  EXPECT_FALSE(watch.Add(0.0, {1.25, kNaN}));
  EXPECT_FALSE(watch.Add(0.25, {kNaN, kNaN}));
  EXPECT_TRUE(watch.Add(0.5, {1.25, kNaN}));  // since 0.0, across the gap

  StuckSensorWatch missing(0.5);
  for (double t = 0.0; t <= 1.0; t += 0.125) {
    EXPECT_FALSE(missing.Add(t, {kNaN, kNaN})) << t;
  }
}

// A changed reading restarts the clock.
TEST(StuckSensorWatch, AChangeResets) {
  StuckSensorWatch watch(0.5);
  EXPECT_FALSE(watch.Add(0.0, {1.25, kNaN}));
  EXPECT_FALSE(watch.Add(0.375, {1.25, kNaN}));
  EXPECT_FALSE(watch.Add(0.5, {1.5, kNaN}));  // changed just in time
  EXPECT_FALSE(watch.Add(0.875, {1.5, kNaN}));
  EXPECT_TRUE(watch.Add(1.0, {1.5, kNaN}));
  EXPECT_FALSE(watch.Add(1.125, {1.25, kNaN}));  // changed back: no longer stuck
}

}  // namespace
}  // namespace internal
}  // namespace cradle
