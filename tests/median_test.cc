#include "util/median.h"

#include <cmath>
#include <limits>

#include "gtest/gtest.h"

namespace cradle {
namespace internal {
namespace {

TEST(Median, OddAndEvenCounts) {
  EXPECT_DOUBLE_EQ(Median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_DOUBLE_EQ(Median({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_DOUBLE_EQ(Median({-7.5}), -7.5);
  EXPECT_TRUE(std::isnan(Median({})));
}

TEST(Median, InfiniteValuesSortToTheEnds) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_DOUBLE_EQ(Median({inf, 1.0, -inf}), 1.0);
  EXPECT_DOUBLE_EQ(Median({inf, 2.0, 1.0, -inf}), 1.5);
}

}  // namespace
}  // namespace internal
}  // namespace cradle
