#include "sim/setup.hpp"

#include <cmath>
#include <numbers>

namespace osc::sim {

double layer_depth(const SystemSpec& s) {
  if (s.depth > 0) return s.depth;
  const double grain_volume = std::numbers::pi / 6.0 * s.diameter * s.diameter * s.diameter;
  return static_cast<double>(s.N) * grain_volume / (0.58 * s.Lx * s.Ly);
}

Geometry geometry_of(const SystemSpec& s) {
  Geometry g;
  g.Lx = s.Lx;
  g.Ly = s.Ly;
  g.walls_x = s.walls_x;
  g.walls_y = s.walls_y;
  g.lid = s.lid;
  g.sigma = s.diameter;
  g.K = s.K;
  g.gravity = s.gravity;
  return g;
}

Materials materials_of(const Parameters& p) { return {p.grains, p.plate, p.sidewalls}; }

std::pair<double, double> amplitude_frequency(const DriveSpec& d, double H, double g) {
  if (d.by_amplitude) return {d.A, d.f};
  const double f = d.fstar / std::sqrt(H / g);
  const double omega = 2.0 * std::numbers::pi * f;
  return {d.Gamma * g / (omega * omega), f};
}

}  // namespace osc::sim
