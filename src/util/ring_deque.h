// Internal: a double-ended queue in one contiguous ring of storage, for the
// chain's per-sample blocks. std::deque allocates its storage in nodes of
// 512 bytes, so every 12 x 12 block (1152 bytes) of the normal equations
// and their factorization was an allocation of its own, freed again as the
// window moved or a batch segment ended: about a quarter of a batch solve's
// time went to the allocator and to first touches of fresh pages. The ring
// keeps its storage: a sliding window reuses the slots its oldest samples
// leave, and a batch allocates each block array once.
//
// What differs from std::deque: growing (push_back / push_front / resize /
// append beyond the capacity) moves the elements, so references to them do
// not survive it; an iterator is a position from the front (it survives
// growth, and shifts with push_front / pop_front); a popped element of a
// trivially destructible type stays in its slot until overwritten. Only
// the operations the chain uses are provided.
#ifndef CRADLE_SRC_RING_DEQUE_H_
#define CRADLE_SRC_RING_DEQUE_H_

#include <algorithm>
#include <cstddef>
#include <iterator>
#include <type_traits>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "util/huge_pages.h"

namespace cradle {
namespace internal {

template <typename T>
class RingDeque {
 public:
  template <bool kConst>
  class Iterator {
   public:
    using iterator_category = std::random_access_iterator_tag;
    using value_type = T;
    using difference_type = std::ptrdiff_t;
    using pointer = std::conditional_t<kConst, const T*, T*>;
    using reference = std::conditional_t<kConst, const T&, T&>;
    using Container = std::conditional_t<kConst, const RingDeque, RingDeque>;

    Iterator() = default;
    Iterator(Container* ring, std::size_t index) : ring_(ring), index_(index) {}
    // iterator -> const_iterator
    template <bool kOther, typename = std::enable_if_t<kConst && !kOther>>
    Iterator(const Iterator<kOther>& other) : ring_(other.ring_), index_(other.index_) {}

    reference operator*() const { return (*ring_)[index_]; }
    pointer operator->() const { return &(*ring_)[index_]; }
    reference operator[](difference_type n) const { return *(*this + n); }
    Iterator& operator++() { return ++index_, *this; }
    Iterator& operator--() { return --index_, *this; }
    Iterator operator++(int) { Iterator old = *this; ++index_; return old; }
    Iterator operator--(int) { Iterator old = *this; --index_; return old; }
    Iterator& operator+=(difference_type n) {
      index_ = static_cast<std::size_t>(static_cast<difference_type>(index_) + n);
      return *this;
    }
    Iterator& operator-=(difference_type n) { return *this += -n; }
    friend Iterator operator+(Iterator it, difference_type n) { return it += n; }
    friend Iterator operator+(difference_type n, Iterator it) { return it += n; }
    friend Iterator operator-(Iterator it, difference_type n) { return it -= n; }
    friend difference_type operator-(const Iterator& a, const Iterator& b) {
      return static_cast<difference_type>(a.index_) - static_cast<difference_type>(b.index_);
    }
    friend bool operator==(const Iterator& a, const Iterator& b) { return a.index_ == b.index_; }
    friend bool operator!=(const Iterator& a, const Iterator& b) { return a.index_ != b.index_; }
    friend bool operator<(const Iterator& a, const Iterator& b) { return a.index_ < b.index_; }
    friend bool operator>(const Iterator& a, const Iterator& b) { return a.index_ > b.index_; }
    friend bool operator<=(const Iterator& a, const Iterator& b) { return a.index_ <= b.index_; }
    friend bool operator>=(const Iterator& a, const Iterator& b) { return a.index_ >= b.index_; }

   private:
    friend class Iterator<!kConst>;
    Container* ring_ = nullptr;
    std::size_t index_ = 0;  // from the front
  };
  using iterator = Iterator<false>;
  using const_iterator = Iterator<true>;
  using value_type = T;
  using size_type = std::size_t;

  RingDeque() = default;
  RingDeque(const RingDeque& other) { *this = other; }
  RingDeque(RingDeque&& other) noexcept { swap(other); }
  RingDeque& operator=(const RingDeque& other) {
    if (this != &other) assign(other.begin(), other.end());
    return *this;
  }
  RingDeque& operator=(RingDeque&& other) noexcept {
    RingDeque moved(std::move(other));
    swap(moved);
    return *this;
  }
  void swap(RingDeque& other) noexcept {
    slots_.swap(other.slots_);
    std::swap(head_, other.head_);
    std::swap(size_, other.size_);
  }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::size_t capacity() const { return slots_.size(); }

  T& operator[](std::size_t i) { return slots_[Slot(i)]; }
  const T& operator[](std::size_t i) const { return slots_[Slot(i)]; }
  T& front() { return slots_[head_]; }
  const T& front() const { return slots_[head_]; }
  T& back() { return (*this)[size_ - 1]; }
  const T& back() const { return (*this)[size_ - 1]; }

  iterator begin() { return iterator(this, 0); }
  iterator end() { return iterator(this, size_); }
  const_iterator begin() const { return const_iterator(this, 0); }
  const_iterator end() const { return const_iterator(this, size_); }

  void push_back(T value) {
    Reserve(size_ + 1);
    slots_[Slot(size_)] = std::move(value);
    ++size_;
  }
  void push_front(T value) {
    Reserve(size_ + 1);
    head_ = head_ == 0 ? slots_.size() - 1 : head_ - 1;
    slots_[head_] = std::move(value);
    ++size_;
  }
  void pop_front() {
    Release(head_);
    head_ = head_ + 1 == slots_.size() ? 0 : head_ + 1;
    --size_;
  }
  void pop_back() {
    Release(Slot(size_ - 1));
    --size_;
  }
  void clear() { resize(0); }

  // New elements are value-initialized, as std::deque's: for an Eigen
  // matrix that leaves them uninitialized, so its slots are left as they are.
  void resize(std::size_t n) {
    Reserve(n);
    while (size_ > n) pop_back();
    if constexpr (std::is_base_of_v<Eigen::PlainObjectBase<T>, T>) {
      size_ = n;
    } else {
      for (; size_ < n; ++size_) slots_[Slot(size_)] = T();
    }
  }
  void assign(std::size_t n, const T& value) {
    Reserve(n);
    while (size_ > n) pop_back();
    for (std::size_t i = 0; i < size_; ++i) (*this)[i] = value;
    for (; size_ < n; ++size_) slots_[Slot(size_)] = value;
  }
  template <typename It>
  void assign(It first, It last) {
    clear();
    append(first, last);
  }
  // Appends [first, last) (std::deque's insert(end(), first, last)).
  template <typename It>
  void append(It first, It last) {
    Reserve(size_ + static_cast<std::size_t>(std::distance(first, last)));
    for (; first != last; ++first, ++size_) slots_[Slot(size_)] = *first;
  }

  // Capacity for n elements (at least doubling when it grows, so that a
  // sequence of push_backs costs O(1) each).
  void Reserve(std::size_t n) {
    if (n <= slots_.size()) return;
    const std::size_t capacity = std::max(n, 2 * slots_.size());
    std::vector<T> grown;
    ReserveOnHugePages(capacity, &grown);
    grown.resize(capacity);
    for (std::size_t i = 0; i < size_; ++i) grown[i] = std::move((*this)[i]);
    slots_.swap(grown);
    head_ = 0;
  }

 private:
  std::size_t Slot(std::size_t i) const {
    const std::size_t slot = head_ + i;
    return slot < slots_.size() ? slot : slot - slots_.size();
  }
  // A removed element's resources are freed at once, as std::deque's would
  // be; a trivially destructible one is left to be overwritten.
  void Release(std::size_t slot) {
    if constexpr (!std::is_trivially_destructible_v<T>) slots_[slot] = T();
  }

  std::vector<T> slots_;  // the ring; element i at Slot(i)
  std::size_t head_ = 0;  // slot of the front
  std::size_t size_ = 0;
};

}  // namespace internal
}  // namespace cradle

#endif  // CRADLE_SRC_RING_DEQUE_H_
