// ParallelFor: every item exactly once for any count and thread count,
// items really run side by side (the calling thread one of them), progress
// reports on the calling thread after their item, and the exception policy:
// the first exception rethrown on the caller after every thread has
// stopped, with the items not yet started skipped.
#include "util/parallel_for.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "gtest/gtest.h"

namespace cradle {
namespace internal {
namespace {

using std::chrono::milliseconds;

// Waits until flag is set; false after a timeout, so that a broken
// ParallelFor fails the test instead of hanging it.
bool WaitFor(const std::atomic<bool>& flag) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!flag) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(milliseconds(1));
  }
  return true;
}

std::vector<std::size_t> Counts() { return {0, 1, 2, 3, 7, 1000}; }

TEST(ParallelFor, ThreadCountBounds) {
  EXPECT_EQ(ThreadCount(3, 10), 3);
  EXPECT_EQ(ThreadCount(8, 2), 2);  // never more threads than items
  EXPECT_EQ(ThreadCount(1, 10), 1);
  EXPECT_EQ(ThreadCount(4, 0), 1);  // at least one
  EXPECT_EQ(ThreadCount(0, 0), 1);
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  EXPECT_EQ(ThreadCount(0, 100000), cores);
  EXPECT_EQ(ThreadCount(-2, 100000), cores);
  EXPECT_EQ(ThreadCount(0, 1), 1);
}

TEST(ParallelFor, EveryIndexExactlyOnce) {
  for (const std::size_t count : Counts()) {
    for (int threads = 1; threads <= 4; ++threads) {
      std::vector<std::atomic<int>> visits(count);
      ParallelFor(count, threads, [&](std::size_t i) {
        ASSERT_LT(i, count);
        ++visits[i];
      });
      for (std::size_t i = 0; i < count; ++i) {
        ASSERT_EQ(visits[i].load(), 1) << "item " << i << " of " << count << ", " << threads
                                << " threads";
      }
    }
  }
}

TEST(ParallelFor, WithReportsEveryIndexExactlyOnceThenItsReportOnTheCaller) {
  const std::thread::id caller = std::this_thread::get_id();
  for (const std::size_t count : Counts()) {
    for (int threads = 1; threads <= 4; ++threads) {
      std::vector<std::atomic<int>> visits(count);
      std::vector<int> reports(count, 0);  // written on the caller only
      int reports_before_visit = 0, reports_elsewhere = 0;
      ParallelFor(
          count, threads, [&](std::size_t i) { ++visits[i]; },
          [&](std::size_t i) {
            ASSERT_LT(i, count);
            if (visits[i] != 1) ++reports_before_visit;
            if (std::this_thread::get_id() != caller) ++reports_elsewhere;
            ++reports[i];
          });
      EXPECT_EQ(reports_before_visit, 0);
      EXPECT_EQ(reports_elsewhere, 0);
      for (std::size_t i = 0; i < count; ++i) {
        ASSERT_EQ(visits[i].load(), 1) << "item " << i << " of " << count << ", " << threads
                                << " threads";
        ASSERT_EQ(reports[i], 1) << "item " << i << " of " << count << ", " << threads
                                 << " threads";
      }
    }
  }
}

// Two items that each wait for the other to start can only both see it on
// two threads; without reports one of them is the caller.
TEST(ParallelFor, RunsItemsSideBySideOnTheCallerAndAnother) {
  std::atomic<bool> started[2] = {false, false};
  bool saw_other[2] = {false, false};
  std::thread::id ran_on[2];
  ParallelFor(2, 2, [&](std::size_t i) {
    ran_on[i] = std::this_thread::get_id();
    started[i] = true;
    saw_other[i] = WaitFor(started[1 - i]);
  });
  EXPECT_TRUE(saw_other[0] && saw_other[1]);
  EXPECT_NE(ran_on[0], ran_on[1]);
  EXPECT_TRUE(ran_on[0] == std::this_thread::get_id() || ran_on[1] == std::this_thread::get_id());
}

TEST(ParallelFor, WithReportsRunsItemsSideBySideOffTheCaller) {
  std::atomic<bool> started[2] = {false, false};
  bool saw_other[2] = {false, false};
  std::thread::id ran_on[2];
  int reports = 0;
  ParallelFor(
      2, 2,
      [&](std::size_t i) {
        ran_on[i] = std::this_thread::get_id();
        started[i] = true;
        saw_other[i] = WaitFor(started[1 - i]);
      },
      [&](std::size_t) { ++reports; });
  EXPECT_TRUE(saw_other[0] && saw_other[1]);
  EXPECT_NE(ran_on[0], std::this_thread::get_id());
  EXPECT_NE(ran_on[1], std::this_thread::get_id());
  EXPECT_EQ(reports, 2);
}

// On one thread the items run in order: those after the throwing one never
// start, and the first exception is the one rethrown.
TEST(ParallelFor, OnOneThreadStopsAtTheFirstException) {
  for (const bool with_reports : {false, true}) {
    std::vector<int> visits(10, 0);
    const std::function<void(std::size_t)> fn = [&](std::size_t i) {
      ++visits[i];
      if (i == 4 || i == 6) throw std::runtime_error("item " + std::to_string(i));
    };
    try {
      if (with_reports) {
        ParallelFor(10, 1, fn, [](std::size_t) {});
      } else {
        ParallelFor(10, 1, fn);
      }
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), "item 4");
    }
    EXPECT_EQ(visits, std::vector<int>({1, 1, 1, 1, 1, 0, 0, 0, 0, 0}));
  }
}

// Item 0 throws while item 1 runs on the other thread: ParallelFor rethrows
// item 0's exception only after item 1 has finished, and its thread starts
// no further item.
TEST(ParallelFor, OnTwoThreadsRethrowsAfterTheOtherItemAndSkipsTheRest) {
  for (const bool with_reports : {false, true}) {
    constexpr std::size_t kCount = 100;
    std::vector<std::atomic<int>> visits(kCount);
    std::atomic<bool> second_started{false}, first_throws{false}, second_finished{false};
    std::atomic<int> reports{0};
    const std::function<void(std::size_t)> fn = [&](std::size_t i) {
      ++visits[i];
      if (i == 0) {
        if (!WaitFor(second_started)) return;
        first_throws = true;
        throw std::runtime_error("item 0");
      }
      if (i == 1) {
        second_started = true;
        if (!WaitFor(first_throws)) return;
        // Time for item 0's exception to be caught before this thread asks
        // for the next item.
        std::this_thread::sleep_for(milliseconds(200));
        second_finished = true;
      }
    };
    bool finished_before_rethrow = false;
    try {
      if (with_reports) {
        ParallelFor(kCount, 2, fn, [&](std::size_t) { ++reports; });
      } else {
        ParallelFor(kCount, 2, fn);
      }
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      finished_before_rethrow = second_finished;
      EXPECT_EQ(std::string(e.what()), "item 0");
    }
    EXPECT_TRUE(finished_before_rethrow);
    EXPECT_EQ(visits[0].load(), 1);
    EXPECT_EQ(visits[1].load(), 1);
    for (std::size_t i = 2; i < kCount; ++i) ASSERT_EQ(visits[i].load(), 0) << "item " << i;
    // Item 1 finished after the exception: not reported.
    EXPECT_EQ(reports.load(), 0);
  }
}

// A report that throws stops the loop like an item that throws: the
// workers finish the items they hold, start no other, and the report's
// exception reaches the caller after they have stopped. No report follows.
TEST(ParallelFor, AReportThatThrowsSkipsTheRest) {
  constexpr std::size_t kCount = 100;
  std::vector<std::atomic<int>> visits(kCount);
  std::atomic<bool> report_threw{false};
  std::atomic<int> running{0};
  int reports = 0, running_at_rethrow = -1;
  try {
    ParallelFor(
        kCount, 2,
        [&](std::size_t i) {
          ++running;
          ++visits[i];
          // Items 0 and 1 finish at once; the others wait for the report's
          // exception and for it to be caught, so that their worker asks
          // for its next item only after it.
          if (i >= 2 && WaitFor(report_threw)) std::this_thread::sleep_for(milliseconds(200));
          --running;
        },
        [&](std::size_t) {
          ++reports;
          report_threw = true;
          throw std::runtime_error("report");
        });
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    running_at_rethrow = running;
    EXPECT_EQ(std::string(e.what()), "report");
  }
  EXPECT_EQ(running_at_rethrow, 0);
  EXPECT_EQ(reports, 1);
  // Before the report of item 0 or 1 threw, each of the two workers took
  // at most one item beyond those two.
  for (std::size_t i = 4; i < kCount; ++i) ASSERT_EQ(visits[i].load(), 0) << "item " << i;
}

}  // namespace
}  // namespace internal
}  // namespace cradle
