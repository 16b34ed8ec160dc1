// The ring against std::deque under random operations, across wrap-around
// and growth, the release of a popped element's resources, and the
// request for huge pages of a large ring.
#include "util/ring_deque.h"

#include <cstdint>
#include <deque>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include <sys/mman.h>

#include "cradle/state.h"
#include "gtest/gtest.h"

namespace cradle {
namespace internal {
namespace {

template <typename T>
void ExpectSame(const RingDeque<T>& ring, const std::deque<T>& reference, int step) {
  ASSERT_EQ(ring.size(), reference.size()) << "step " << step;
  ASSERT_EQ(ring.empty(), reference.empty());
  for (std::size_t i = 0; i < reference.size(); ++i) {
    ASSERT_EQ(ring[i], reference[i]) << "step " << step << ", element " << i;
  }
  std::size_t i = 0;
  for (auto it = ring.begin(); it != ring.end(); ++it, ++i) ASSERT_EQ(*it, reference[i]);
  ASSERT_EQ(i, reference.size());
  ASSERT_EQ(static_cast<std::size_t>(ring.end() - ring.begin()), reference.size());
  if (!reference.empty()) {
    ASSERT_EQ(ring.front(), reference.front());
    ASSERT_EQ(ring.back(), reference.back());
  }
}

TEST(RingDeque, EveryOperationMatchesStdDeque) {
  std::mt19937 random(11);
  RingDeque<std::string> ring;
  std::deque<std::string> reference;
  int counter = 0;
  for (int step = 0; step < 20000; ++step) {
    const std::string value = std::to_string(counter++);
    switch (std::uniform_int_distribution<int>(0, 11)(random)) {
      case 0:
      case 1:
      case 2:
        ring.push_back(value);
        reference.push_back(value);
        break;
      case 3:
        ring.push_front(value);
        reference.push_front(value);
        break;
      case 4:
      case 5:
        if (!reference.empty()) {
          ring.pop_front();
          reference.pop_front();
        }
        break;
      case 6:
        if (!reference.empty()) {
          ring.pop_back();
          reference.pop_back();
        }
        break;
      case 7: {
        const std::size_t n = std::uniform_int_distribution<std::size_t>(0, 40)(random);
        ring.resize(n);
        reference.resize(n);
        break;
      }
      case 8: {
        const std::size_t n = std::uniform_int_distribution<std::size_t>(0, 40)(random);
        ring.assign(n, value);
        reference.assign(n, value);
        break;
      }
      case 9: {
        // From the middle of another ring (its iterators), wrapped around.
        RingDeque<std::string> other;
        for (int k = 0; k < 9; ++k) other.push_back(std::to_string(k));
        for (int k = 0; k < 5; ++k) other.pop_front();
        for (int k = 0; k < 6; ++k) other.push_back(value + "/" + std::to_string(k));
        ring.append(other.begin() + 2, other.end());
        reference.insert(reference.end(), other.begin() + 2, other.end());
        break;
      }
      case 10: {
        RingDeque<std::string> copy = ring;
        RingDeque<std::string> moved = std::move(copy);
        EXPECT_TRUE(copy.empty()) << "a moved-from ring is empty";
        ring = std::move(moved);
        break;
      }
      case 11:
        if (!reference.empty()) {
          const std::size_t i =
              std::uniform_int_distribution<std::size_t>(0, reference.size() - 1)(random);
          ring[i] = value;
          reference[i] = value;
        }
        break;
    }
    ExpectSame(ring, reference, step);
    if (::testing::Test::HasFatalFailure()) return;
  }
  ring.clear();
  EXPECT_TRUE(ring.empty());
}

TEST(RingDeque, GrowingWhileWrappedKeepsTheOrder) {
  RingDeque<int> ring;
  ring.Reserve(8);
  for (int k = 0; k < 8; ++k) ring.push_back(k);
  for (int k = 0; k < 5; ++k) ring.pop_front();  // head at slot 5
  for (int k = 8; k < 13; ++k) ring.push_back(k);  // wraps: slots 0..4
  ASSERT_EQ(ring.capacity(), 8u) << "no growth yet";
  ring.push_back(13);  // full: grows
  EXPECT_GE(ring.capacity(), 16u);
  ASSERT_EQ(ring.size(), 9u);
  for (int k = 0; k < 9; ++k) EXPECT_EQ(ring[static_cast<std::size_t>(k)], k + 5);
}

TEST(RingDeque, AWindowReusesItsSlots) {
  RingDeque<StateMatrix> ring;
  for (int k = 0; k < 50; ++k) ring.push_back(StateMatrix::Constant(k));
  const std::size_t capacity = ring.capacity();
  const StateMatrix* storage = &ring[0];
  for (int k = 50; k < 5000; ++k) {
    ring.pop_front();
    ring.push_back(StateMatrix::Constant(k));
  }
  EXPECT_EQ(ring.capacity(), capacity) << "a sliding window allocates nothing";
  EXPECT_EQ(ring[0](0, 0), 4950.0);
  EXPECT_EQ(ring.back()(11, 11), 4999.0);
  bool same_storage = false;
  for (std::size_t i = 0; i < ring.size(); ++i) same_storage = same_storage || &ring[i] == storage;
  EXPECT_TRUE(same_storage);
}

TEST(RingDeque, APoppedElementsResourcesAreFreed) {
  const auto shared = std::make_shared<int>(7);
  RingDeque<std::shared_ptr<int>> ring;
  ring.push_back(shared);
  ring.push_back(shared);
  ring.push_back(shared);
  EXPECT_EQ(shared.use_count(), 4);
  ring.pop_front();
  EXPECT_EQ(shared.use_count(), 3);
  ring.pop_back();
  EXPECT_EQ(shared.use_count(), 2);
  ring.resize(0);
  EXPECT_EQ(shared.use_count(), 1);
}

// The VmFlags of the mapping that holds `address` (/proc/self/smaps), or ""
// when none is found.
std::string MappingFlags(const void* address) {
  std::ifstream smaps("/proc/self/smaps");
  const auto at = reinterpret_cast<std::uintptr_t>(address);
  std::string line;
  bool inside = false;
  while (std::getline(smaps, line)) {
    unsigned long begin = 0, end = 0;
    char dash = 0;
    std::istringstream fields(line);
    if (fields >> std::hex >> begin >> dash >> end && dash == '-') {
      inside = begin <= at && at < end;
    } else if (inside && line.rfind("VmFlags:", 0) == 0) {
      return line;
    }
  }
  return "";
}

// A large ring asks for transparent huge pages before its storage is first
// written (huge_pages.h), where the kernel grants them on request.
TEST(RingDeque, LargeStorageAsksForHugePages) {
  std::ifstream setting("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  std::getline(setting, modes);
  if (modes.find("[never]") != std::string::npos || modes.empty()) {
    GTEST_SKIP() << "transparent huge pages are off here: " << modes;
  }
#if !defined(MADV_HUGEPAGE)
  GTEST_SKIP() << "no MADV_HUGEPAGE on this system";
#endif
  RingDeque<StateMatrix> ring;
  ring.Reserve(8192);  // 9 MB
  ring.resize(8192);
  const std::string flags = MappingFlags(&ring[4096]);
  if (flags.empty()) GTEST_SKIP() << "this kernel shows no VmFlags in /proc/self/smaps";
  EXPECT_NE((flags + " ").find(" hg "), std::string::npos) << flags;
}

}  // namespace
}  // namespace internal
}  // namespace cradle
