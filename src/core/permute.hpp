#pragma once
// Applying a permutation to parallel arrays in place.
#include <cstdint>
#include <tuple>
#include <vector>

namespace osc {

// Slot k of every array takes the element of slot order[k]. Follows each cycle of the
// permutation, moving one element at a time: no copy of the arrays, so the peak memory does not
// rise (a bit per slot).
template <class... Arrays>
void permute_in_place(const std::vector<std::int32_t>& order, Arrays&... arrays) {
  const auto n = static_cast<std::int32_t>(order.size());
  std::vector<bool> done(n, false);
  for (std::int32_t s = 0; s < n; ++s) {
    if (done[s]) continue;
    auto held = std::tuple{arrays[s]...};
    std::int32_t k = s;
    for (std::int32_t from = order[k]; from != s; k = from, from = order[k]) {
      ((arrays[k] = arrays[from]), ...);
      done[k] = true;
    }
    std::apply([&](const auto&... v) { ((arrays[k] = v), ...); }, held);
    done[k] = true;
  }
}

}  // namespace osc
