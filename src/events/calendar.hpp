#pragma once
// Event calendar: an indexed binary min-heap of grains keyed by the time of their one pending
// event. Each heap slot holds its key next to the grain index, so sifting reads one array.
// update() moves a grain's entry in O(log N); top() is O(1).
#include <cstdint>
#include <vector>

#include "core/huge_pages.hpp"

namespace osc::events {

class Calendar {
 public:
  // All n grains, every key +infinity until updated.
  void reset(std::int32_t n);

  std::int32_t top() const { return heap_[0].grain; }
  double top_time() const { return heap_[0].time; }
  double time_of(std::int32_t i) const { return heap_[pos_[i]].time; }
  std::int32_t size() const { return static_cast<std::int32_t>(heap_.size()); }
  std::size_t memory_bytes() const {
    return heap_.capacity() * sizeof(Slot) + pos_.capacity() * sizeof(std::int32_t);
  }

  void update(std::int32_t i, double t) {
    const std::int32_t k = pos_[i];
    const double old = heap_[k].time;
    heap_[k].time = t;
    if (t < old) sift_up(k);
    else sift_down(k);
  }

 private:
  struct Slot {
    double time;
    std::int32_t grain;
  };
  void sift_up(std::int32_t k);
  void sift_down(std::int32_t k);
  void place(std::int32_t k, const Slot& s) {
    heap_[k] = s;
    pos_[s.grain] = k;
  }

  HugeVector<Slot> heap_;         // heap position -> (time, grain)
  HugeVector<std::int32_t> pos_;  // grain -> heap position
};

}  // namespace osc::events
