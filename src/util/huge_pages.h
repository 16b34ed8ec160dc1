// Internal: asks the kernel to back a large buffer with transparent huge
// pages (2 MB) where it allows them on request (Linux's
// /sys/kernel/mm/transparent_hugepage/enabled set to "madvise", Debian's
// default, or "always"). A batch solve's per-sample arrays are tens of
// megabytes written once from start to end: in 4 kB pages every first
// touch was a page fault, 25 000 of them on a 60 s, 1 kHz log, about a
// seventh of its CPU time on a virtual machine. A hint only: where huge
// pages are off or the call fails, nothing changes, and no value does.
#ifndef CRADLE_SRC_HUGE_PAGES_H_
#define CRADLE_SRC_HUGE_PAGES_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace cradle {
namespace internal {

// Buffers smaller than this are left alone: they hold no whole aligned
// huge page.
inline constexpr std::size_t kHugePageBufferBytes = std::size_t{2} << 20;

// For a buffer of `bytes` at `data` not yet written (its pages not yet
// touched: the hint applies to the faults to come).
inline void AdviseHugePages(void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (data == nullptr || bytes < kHugePageBufferBytes) return;
  // madvise wants a start on a page boundary: the buffer's pages within it.
  static const long page_bytes = sysconf(_SC_PAGESIZE);
  if (page_bytes <= 0) return;
  const std::uintptr_t page = static_cast<std::uintptr_t>(page_bytes);
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + page - 1) & ~(page - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(page - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

// Fresh storage for n elements in *v (emptied), asked for huge pages
// before anything is written to it.
template <typename T, typename Allocator>
void ReserveOnHugePages(std::size_t n, std::vector<T, Allocator>* v) {
  *v = std::vector<T, Allocator>();
  v->reserve(n);
  AdviseHugePages(v->data(), n * sizeof(T));
}

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_HUGE_PAGES_H_
