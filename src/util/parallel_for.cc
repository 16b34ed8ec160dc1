#include "util/parallel_for.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace cradle {
namespace internal {
namespace {

// The state the threads of one loop share: the next item to hand out and
// the first exception caught.
class Loop {
 public:
  Loop(std::size_t count, const std::function<void(std::size_t)>& fn) : count_(count), fn_(fn) {}

  // Runs items until none is left or one has failed, after_item(i) after
  // each. Never throws: an exception of fn is kept for Rethrow.
  template <typename AfterItem>
  void Run(const AfterItem& after_item) {
    while (!failed()) {
      const std::size_t i = next_++;
      if (i >= count_) return;
      try {
        fn_(i);
      } catch (...) {
        Fail(std::current_exception());
        return;
      }
      after_item(i);
    }
  }

  void Fail(std::exception_ptr exception) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!exception_) exception_ = std::move(exception);
    failed_ = true;
  }

  bool failed() const { return failed_; }

  // Call once no thread runs items any more.
  void RethrowIfFailed() const {
    if (exception_) std::rethrow_exception(exception_);
  }

 private:
  const std::size_t count_;
  const std::function<void(std::size_t)>& fn_;
  std::atomic<std::size_t> next_{0};
  std::atomic<bool> failed_{false};
  std::mutex mutex_;
  std::exception_ptr exception_;
};

// Up to `threads` threads running body; fewer (none) where creating one
// fails. Never throws.
std::vector<std::thread> StartThreads(int threads, const std::function<void()>& body) {
  std::vector<std::thread> started;
  try {
    // Reserved first, so that adding a started thread cannot fail.
    started.reserve(static_cast<std::size_t>(threads));
    for (int t = 0; t < threads; ++t) started.emplace_back(body);
  } catch (...) {
  }
  return started;
}

void JoinAll(std::vector<std::thread>* threads) {
  for (std::thread& thread : *threads) thread.join();
}

// Threads worth starting for `count` items: at most one per item.
int UsefulThreads(std::size_t count, int threads) {
  return static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)),
                                                count));
}

}  // namespace

int ThreadCount(int requested, std::size_t work_items) {
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const int threads = requested > 0 ? requested : static_cast<int>(cores);
  return std::max(1, UsefulThreads(work_items, threads));
}

void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& fn) {
  threads = UsefulThreads(count, threads);
  if (threads <= 1) {
    for (std::size_t i = 0; i < count; ++i) fn(i);
    return;
  }
  Loop loop(count, fn);
  const std::function<void()> body = [&loop] { loop.Run([](std::size_t) {}); };
  std::vector<std::thread> others = StartThreads(threads - 1, body);
  body();
  JoinAll(&others);
  loop.RethrowIfFailed();
}

void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& fn,
                 const std::function<void(std::size_t)>& on_item_done) {
  const auto serially = [&] {
    for (std::size_t i = 0; i < count; ++i) {
      fn(i);
      on_item_done(i);
    }
  };
  threads = UsefulThreads(count, threads);
  if (threads <= 1) return serially();
  // The items finished and not yet reported. Both buffers hold every item,
  // so that no worker allocates (and fails) while reporting one.
  std::vector<std::size_t> finished, reporting;
  finished.reserve(count);
  reporting.reserve(count);
  std::mutex mutex;
  std::condition_variable changed;
  int exited = 0;
  Loop loop(count, fn);
  const std::function<void()> body = [&] {
    loop.Run([&](std::size_t i) {
      std::lock_guard<std::mutex> lock(mutex);
      finished.push_back(i);
      changed.notify_one();
    });
    std::lock_guard<std::mutex> lock(mutex);
    ++exited;
    changed.notify_one();
  };
  std::vector<std::thread> workers = StartThreads(threads, body);
  if (workers.empty()) return serially();
  const int started = static_cast<int>(workers.size());
  {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      changed.wait(lock, [&] { return !finished.empty() || exited == started; });
      if (finished.empty()) break;  // every worker has stopped
      std::swap(finished, reporting);
      lock.unlock();
      for (const std::size_t i : reporting) {
        if (loop.failed()) break;
        try {
          on_item_done(i);
        } catch (...) {
          loop.Fail(std::current_exception());  // the workers skip what is left
        }
      }
      reporting.clear();
      lock.lock();
    }
  }
  JoinAll(&workers);
  loop.RethrowIfFailed();
}

}  // namespace internal
}  // namespace cradle
