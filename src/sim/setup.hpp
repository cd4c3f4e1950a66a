#pragma once
// From the run's description (core/config.hpp) to the engine's terms: geometry, materials and
// drive amplitude/frequency. Pure functions.
#include <utility>

#include "core/config.hpp"
#include "sim/engine.hpp"

namespace osc::sim {

// Layer depth at rest H: the given depth, or N (pi/6) sigma^3 / (0.58 Lx Ly), the depth of N
// grains at volume fraction 0.58 (about 4 sigma for the paper's layers).
double layer_depth(const SystemSpec& s);

Geometry geometry_of(const SystemSpec& s);
Materials materials_of(const Parameters& p);

// (A, f) of a drive given as Gamma = A (2 pi f)^2 / g and f* = f sqrt(H / g), or as (A, f).
std::pair<double, double> amplitude_frequency(const DriveSpec& d, double H, double g);

}  // namespace osc::sim
