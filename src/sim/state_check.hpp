#pragma once
// Validation of a state loaded from a file (a checkpoint, another run's
// initial_state) before an engine is built from it: the engine assumes a
// physical state and would run a wrong one to the end without a word. Pure
// function over a Snapshot; it never touches the engine's event loop.
#include <string>
#include <vector>

#include "core/snapshot.hpp"
#include "sim/engine.hpp"

namespace osc::sim {

struct StateCheck {
  double plate_z = 0.0;         // the plate's height at the snapshot's time (the lid is
                                // at plate_z + lid)
  double tolerance = 1e-6;      // [sigma]: overlaps and wall penetrations up to this are rounding
  std::size_t max_reports = 5;  // problems listed (the count is always complete)
};

// Everything wrong with `s` for `geo`, one line each (up to max_reports, then
// "... and N more"): r, v, w of the same length; finite values; the snapshot's
// box and diameter those of geo; grains inside the box (x in [0, Lx) when
// periodic, at least a radius from a sidewall), above the plate and below the
// lid by a radius; no two grains closer than a diameter. Empty: the state is
// sound. Overlaps are found with a cell hash (O(N)).
std::vector<std::string> state_problems(const Snapshot &s, const Geometry &geo, const StateCheck &opt = {});

}  // namespace osc::sim
