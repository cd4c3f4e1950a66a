#pragma once
// Initial states: N grains placed without overlap on a jittered simple-cubic lattice, with
// random velocities (zero mean) from a seed. Above the plate's highest reach for layers, or
// filling a periodic box (Lz > 0). Spins start at zero. Deterministic for a given seed.
#include <cstdint>

#include "core/snapshot.hpp"
#include "sim/engine.hpp"

namespace osc::sim {

// plate_reach: the highest the plate gets (A); grains start above it. Throws
// std::invalid_argument if the grains do not fit (walls, lid or box too small).
Snapshot random_initial_state(const Geometry& geo, std::int64_t n, std::uint64_t seed,
                              double rms_speed, double plate_reach);

}  // namespace osc::sim
