#pragma once

// A bounded delay line keyed by release time: holds samples until their release time [ns] and
// gives them back earliest release first (ties in the order pushed). Memory is reserved once, in
// the constructor; push and pop never allocate. A push into a full line is refused (the caller
// counts it as an overflow). Not thread-safe.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <utility>
#include <vector>

namespace quad::impair {

template <typename T>
class DelayLine {
 public:
  /// @throws std::invalid_argument if capacity is 0.
  explicit DelayLine(std::size_t capacity) : capacity_(capacity) {
    if (capacity == 0) throw std::invalid_argument("DelayLine: capacity must be >= 1");
    heap_.reserve(capacity);
  }

  /// Holds `item` until release_ns. Returns false (item not held) if the line is full.
  bool push(int64_t release_ns, const T& item) {
    if (heap_.size() >= capacity_) return false;
    heap_.push_back(Entry{release_ns, next_order_++, item});
    std::push_heap(heap_.begin(), heap_.end(), later);
    return true;
  }

  bool empty() const { return heap_.empty(); }
  std::size_t size() const { return heap_.size(); }
  std::size_t capacity() const { return capacity_; }
  /// Release time of the next sample [ns]. Precondition: !empty().
  int64_t nextRelease() const { return heap_.front().release_ns; }

  /// Moves the next sample (earliest release) into *out and removes it. Precondition: !empty().
  void pop(T* out) {
    std::pop_heap(heap_.begin(), heap_.end(), later);
    *out = std::move(heap_.back().item);
    heap_.pop_back();
  }

 private:
  struct Entry {
    int64_t release_ns;
    uint64_t order;
    T item;
  };
  // std heaps are max-heaps: "later" puts the earliest (release, order) on top.
  static bool later(const Entry& a, const Entry& b) {
    return a.release_ns != b.release_ns ? a.release_ns > b.release_ns : a.order > b.order;
  }

  std::size_t capacity_;
  std::vector<Entry> heap_;
  uint64_t next_order_ = 0;
};

}  // namespace quad::impair
