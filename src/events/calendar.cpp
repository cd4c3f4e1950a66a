#include "events/calendar.hpp"

#include <limits>

namespace osc::events {

void Calendar::reset(std::int32_t n) {
  heap_.resize(n);
  pos_.resize(n);
  for (std::int32_t i = 0; i < n; ++i) place(i, {std::numeric_limits<double>::infinity(), i});
}

void Calendar::sift_up(std::int32_t k) {
  const Slot s = heap_[k];
  while (k > 0) {
    const std::int32_t parent = (k - 1) >> 1;
    if (!(s.time < heap_[parent].time)) break;
    place(k, heap_[parent]);
    k = parent;
  }
  place(k, s);
}

void Calendar::sift_down(std::int32_t k) {
  // Bottom-up (Wegener): a later key usually sinks to the bottom, so move the earlier child up
  // all the way to a leaf (one comparison per level), then climb back to where the key belongs
  // (usually a step or two).
  const std::int32_t n = size(), start = k;
  const Slot s = heap_[k];
  for (std::int32_t child = 2 * k + 1; child < n; child = 2 * k + 1) {
    if (child + 1 < n && heap_[child + 1].time < heap_[child].time) ++child;
    place(k, heap_[child]);
    k = child;
  }
  while (k > start) {
    const std::int32_t parent = (k - 1) >> 1;
    if (!(s.time < heap_[parent].time)) break;
    place(k, heap_[parent]);
    k = parent;
  }
  place(k, s);
}

}  // namespace osc::events
