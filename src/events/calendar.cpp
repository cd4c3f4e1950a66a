#include "events/calendar.hpp"

#include <limits>

namespace osc::events {

void Calendar::reset(std::int32_t n) {
  heap_.resize(n);
  pos_.resize(n);
  key_.assign(n, std::numeric_limits<double>::infinity());
  for (std::int32_t i = 0; i < n; ++i) place(i, i);
}

void Calendar::sift_up(std::int32_t k) {
  const std::int32_t i = heap_[k];
  const double t = key_[i];
  while (k > 0) {
    const std::int32_t parent = (k - 1) >> 1;
    if (!(t < key_[heap_[parent]])) break;
    place(k, heap_[parent]);
    k = parent;
  }
  place(k, i);
}

void Calendar::sift_down(std::int32_t k) {
  const std::int32_t n = size();
  const std::int32_t i = heap_[k];
  const double t = key_[i];
  while (true) {
    std::int32_t child = 2 * k + 1;
    if (child >= n) break;
    if (child + 1 < n && key_[heap_[child + 1]] < key_[heap_[child]]) ++child;
    if (!(key_[heap_[child]] < t)) break;
    place(k, heap_[child]);
    k = child;
  }
  place(k, i);
}

}  // namespace osc::events
