#include "model/time_unit.h"

#include <string>
#include <vector>

#include "gtest/gtest.h"

namespace cradle {
namespace internal {
namespace {

TEST(TimeUnit, SecondsPassAndMillisecondsOrMicrosecondsAreNamed) {
  EXPECT_EQ(TimeUnitError({}), "");
  EXPECT_EQ(TimeUnitError({0.01, 0.01, 0.02}), "");    // 100 Hz with a dropout
  EXPECT_EQ(TimeUnitError({0.999, 0.5, 0.2}), "");     // slow, but not a second
  // One long pause among short steps is not a unit.
  EXPECT_EQ(TimeUnitError({5.0, 0.01, 0.01}), "");
  const std::string ms = TimeUnitError({10, 10, 10, 20});
  EXPECT_NE(ms.find("milliseconds (divide it by 1000)"), std::string::npos) << ms;
  EXPECT_NE(ms.find("t steps by 10 between rows (the median of its first 4 steps)"),
            std::string::npos)
      << ms;
  EXPECT_NE(ms.find("0.1 Hz"), std::string::npos) << ms;
  EXPECT_NE(TimeUnitError({1.0}).find("its first step)"), std::string::npos);
  const std::string us = TimeUnitError({1000, 1000, 1000});
  EXPECT_NE(us.find("microseconds (divide it by 1e6)"), std::string::npos) << us;
  EXPECT_NE(TimeUnitError({1.5, 1.5, 1.5}).find("0.667 Hz"), std::string::npos);
}

}  // namespace
}  // namespace internal
}  // namespace cradle
