#pragma once
// Event calendar: an indexed binary min-heap of grains keyed by the time of their one pending
// event. update() moves a grain's entry in O(log N); top() is O(1).
#include <cstdint>
#include <vector>

namespace osc::events {

class Calendar {
 public:
  // All n grains, every key +infinity until updated.
  void reset(std::int32_t n);

  std::int32_t top() const { return heap_[0]; }
  double top_time() const { return key_[heap_[0]]; }
  double time_of(std::int32_t i) const { return key_[i]; }
  std::int32_t size() const { return static_cast<std::int32_t>(heap_.size()); }
  std::size_t memory_bytes() const {
    return (heap_.capacity() + pos_.capacity()) * sizeof(std::int32_t) + key_.capacity() * sizeof(double);
  }

  void update(std::int32_t i, double t) {
    const double old = key_[i];
    key_[i] = t;
    if (t < old) sift_up(pos_[i]);
    else sift_down(pos_[i]);
  }

 private:
  void sift_up(std::int32_t k);
  void sift_down(std::int32_t k);
  void place(std::int32_t k, std::int32_t i) {
    heap_[k] = i;
    pos_[i] = k;
  }

  std::vector<std::int32_t> heap_;  // heap position -> grain
  std::vector<std::int32_t> pos_;   // grain -> heap position
  std::vector<double> key_;         // grain -> event time
};

}  // namespace osc::events
