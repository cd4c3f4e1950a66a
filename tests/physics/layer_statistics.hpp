#pragma once
// The quasi-2D layer's collision statistics over settled cycles, for the statistical regression
// test (test_engine_layer_statistics.cpp) and for bench/layer_statistics.cpp, which measures the
// reference values and their seed-to-seed scatter with a given engine version.
//
// The system is the paper's quasi-2D layer (Moon, Swift & Swinney 2004, Sec. IV C: frictional
// grains e0 = 0.7, beta0 = 0.35, mu = 0.5 for grains and plate, Gamma = 3, f* = 0.3, H = 4.0
// grain layers, Ly = 10 sigma periodic) in a box half as long as the paper's (Lx = 100 sigma,
// 4,450 grains), so that a measurement takes seconds. Cycle by cycle as a run does: advance to
// the boundary, rebase the drive, synchronise.
#include <cmath>
#include <cstdint>
#include <numbers>

#include "core/config.hpp"
#include "physics/drive.hpp"
#include "sim/engine.hpp"
#include "sim/initial.hpp"

namespace osc::phys_test {

struct LayerStatistics {
  double collisions_per_grain = 0;  // (2 grain-grain + grain-plate) / N per cycle
  double plate_per_grain = 0;       // grain-plate collisions / N per cycle
  double rot_trans = 0;             // sum E_rot / sum E_trans over 20 phases of every cycle
};

inline LayerStatistics quasi2d_layer_statistics(std::uint64_t seed, int warmup = 10, int cycles = 20) {
  const std::int64_t n = 4450;
  sim::Geometry g;
  g.Lx = 100;
  g.Ly = 10;
  const double H = static_cast<double>(n) * std::numbers::pi / 6.0 / (0.58 * g.Lx * g.Ly);
  const double f = 0.3 / std::sqrt(H), w = 2 * std::numbers::pi * f, A = 3.0 / (w * w);
  const Material paper{0.7, 0.35, 0.5, RestitutionLaw::VelocityDependent, 0.0};
  const sim::Materials m{paper, paper, paper};
  sim::Engine e(g, m, physics::Drive(A, f), sim::random_initial_state(g, n, seed, 5.0, A));
  const double T = 1.0 / f;
  constexpr int kPhases = 20;
  double rot = 0, trans = 0;
  auto cycle = [&](bool sample) {
    const double t0 = e.time();
    for (int k = 0; sample && k < kPhases; ++k) {
      e.advance_to(t0 + k * T / kPhases);  // samples do not change the dynamics
      const sim::Energies en = e.energies();
      rot += en.rotational;
      trans += en.translational;
    }
    e.advance_to(t0 + T);
    e.rebase_drive(0.0);
    e.synchronize();
  };
  for (int k = 0; k < warmup; ++k) cycle(false);
  const sim::Counters c0 = e.counters();
  for (int k = 0; k < cycles; ++k) cycle(true);
  const sim::Counters& c = e.counters();
  const double per = static_cast<double>(n) * cycles;
  LayerStatistics s;
  s.collisions_per_grain = (2.0 * static_cast<double>(c.pair - c0.pair) + static_cast<double>(c.plate - c0.plate)) / per;
  s.plate_per_grain = static_cast<double>(c.plate - c0.plate) / per;
  s.rot_trans = trans > 0 ? rot / trans : 0;
  return s;
}

}  // namespace osc::phys_test
