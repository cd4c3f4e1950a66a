#pragma once
// The closed set of event kinds. Each grain has exactly one pending event (Smallenburg 2022);
// events made stale by a partner's later collision are detected lazily by the partner's counter.
#include <cstdint>
#include <limits>

namespace osc::events {

enum class EventKind : std::uint8_t {
  None,          // nothing ahead (time = +infinity)
  Collision,     // with grain `partner`
  Plate,         // with the oscillating bottom plate
  Lid,           // with the lid (moves with the plate)
  Sidewall,      // with the rigid sidewall normal to `axis` (x = 0, y = 1), at the upper end if `upper`
  CellCrossing,  // leaves its cell across the face normal to `axis`, the upper face if `upper`
};

struct Event {
  double time = std::numeric_limits<double>::infinity();
  std::int32_t partner = -1;         // the other grain of a Collision
  std::uint32_t partner_count = 0;   // partner's event counter when predicted
  EventKind kind = EventKind::None;
  std::uint8_t axis = 0;             // 0 = x, 1 = y, 2 = z
  bool upper = false;
};

}  // namespace osc::events
