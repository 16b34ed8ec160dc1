// Internal: runs independent work items on several threads, after Ceres'
// internal/ceres/parallel_for.h. The one place where cradle starts threads
// (batch segments, direct's pieces of rows, the offline prior choice's
// sensors, the state file's pieces of text) and asks for the number of
// cores, with one policy for both failures a thread can meet:
//
// - A thread that cannot be created (std::system_error, or no memory for
//   the handles) is not an error: the items run on the threads that did
//   start, at worst all on the calling thread.
// - An exception thrown by an item (out of memory) stops the loop: items
//   not yet started when it is caught are skipped, items running on other
//   threads finish, and the first exception caught is rethrown on the
//   calling thread once every thread started here has been joined.
//
// Items are handed out in increasing index order to whichever thread is
// free, so which thread runs an item, and when, depends on the timing: an
// item must not depend on another item's result.
#ifndef CRADLE_SRC_PARALLEL_FOR_H_
#define CRADLE_SRC_PARALLEL_FOR_H_

#include <cstddef>
#include <functional>

namespace cradle {
namespace internal {

// The threads to run `work_items` items on: `requested`, or one per core
// when requested <= 0; never more than the items, and at least 1.
int ThreadCount(int requested, std::size_t work_items);

// Runs fn(i) for every i in [0, count) on up to `threads` threads, the
// calling thread one of them (threads <= 1: all on the calling thread, in
// index order).
void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& fn);

// As above, and on_item_done(i) on the calling thread after fn(i) has
// returned, for every item, in the order the items finish, until an
// exception is caught (by fn or on_item_done; none is called after it). So
// that the calls are not held up by an item of its own, the calling thread
// only reports while up to `threads` other threads run the items; threads
// <= 1, or when no thread can be started: fn(i) then on_item_done(i) on the
// calling thread, in index order.
void ParallelFor(std::size_t count, int threads, const std::function<void(std::size_t)>& fn,
                 const std::function<void(std::size_t)>& on_item_done);

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_PARALLEL_FOR_H_
