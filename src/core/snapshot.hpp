#pragma once
// A snapshot of the running state at one instant (OpenMM's State): what observers, writers and
// analysis read. Positions are in the lab frame: x in [0, Lx), y in [0, Ly), z absolute
// (the plate's mid-position is z = 0).
#include <cstdint>
#include <vector>

#include "core/vec3.hpp"

namespace osc {

struct Snapshot {
  double time = 0.0;        // [sqrt(sigma/g)]
  std::int64_t cycle = 0;   // completed drive cycles since the start of the run
  double phase = 0.0;       // drive phase in [0, 2 pi); 0 = plate at mid-point moving up
  double plate_z = 0.0;     // plate height A sin(phase)
  double plate_v = 0.0;     // plate velocity
  double amplitude = 0.0;   // A
  double frequency = 0.0;   // f
  double Lx = 0.0, Ly = 0.0;
  double diameter = 1.0;
  double K = 0.4;
  std::vector<Vec3> r, v, w;  // position, velocity, angular velocity per grain
};

}  // namespace osc
