#pragma once
// Initial states: N grains placed without overlap on a jittered simple-cubic lattice, with
// random velocities (zero mean) from a seed. Above the plate's highest reach for open layers,
// between plate and lid (at t = 0, plate at its mid-point) under a lid, or
// filling a periodic box (Lz > 0). Spins start at zero. Deterministic for a given seed.
#include <cstdint>

#include "core/snapshot.hpp"
#include "sim/engine.hpp"

namespace osc::sim {

// plate_reach: the highest the plate gets (A); grains start above it. Throws
// std::invalid_argument if the grains do not fit (walls, lid or box too small).
Snapshot random_initial_state(const Geometry& geo, std::int64_t n, std::uint64_t seed,
                              double rms_speed, double plate_reach);

// The most grains random_initial_state places for this geometry: INT64_MAX without a lid (layers
// stack up), the sites of its lattice between the plate and the lid with one; 0 if not even one
// layer fits the box without overlap.
std::int64_t lattice_capacity(const Geometry& geo, double plate_reach);

}  // namespace osc::sim
