#include "sim/initial.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <pcg_random.hpp>
#include <limits>
#include <stdexcept>

namespace osc::sim {

namespace {
// Uniform in [0, 1) with 53 random bits, and a standard normal by Box-Muller: portable, so a
// seed gives the same state with any standard library.
struct Random {
  pcg64 gen;
  explicit Random(std::uint64_t seed) : gen(seed) {}
  double uniform() { return static_cast<double>(gen() >> 11) * 0x1.0p-53; }
  double normal() {
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
};
}  // namespace

namespace {
// The jittered lattice: sites per axis and their spacings, and the height of the lowest layer.
struct Lattice {
  std::int64_t nx = 1, ny = 1, nz = 1;
  double sx = 0, sy = 0, sz = 0, z0 = 0;
  std::int64_t max_layers = std::numeric_limits<std::int64_t>::max();  // that fit below the lid
};

// Layers: 5% above contact, stacked as high as needed from just above the plate's reach; under a
// lid (which moves with the plate, at plate + lid) from just above the plate at t = 0, where it
// is at its mid-point. Bulk (periodic box): as spread out as the box allows.
Lattice lattice(const Geometry& geo, std::int64_t n, double plate_reach) {
  const double s = geo.sigma;
  const bool bulk = geo.Lz > 0;
  auto sites = [&](double L, bool walls, double spacing) {
    const double usable = walls ? L - s : L;
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(usable / spacing)) + (walls ? 1 : 0));
  };
  Lattice l;
  const double a0 = bulk ? std::cbrt(geo.Lx * geo.Ly * geo.Lz / static_cast<double>(n)) : 1.05 * s;
  l.nx = sites(geo.Lx, geo.walls_x, a0);
  l.ny = sites(geo.Ly, geo.walls_y, a0);
  l.nz = bulk ? sites(geo.Lz, false, a0) : (n + l.nx * l.ny - 1) / (l.nx * l.ny);
  if (bulk)
    while (l.nx * l.ny * l.nz < n) {  // grow the axis with the widest spacing
      const double sx = geo.Lx / l.nx, sy = geo.Ly / l.ny, sz = geo.Lz / l.nz;
      if (sx >= sy && sx >= sz) ++l.nx;
      else if (sy >= sz) ++l.ny;
      else ++l.nz;
    }
  auto spacing = [&](double L, bool walls, std::int64_t m) {
    return walls ? (m > 1 ? (L - s) / (m - 1) : 0.0) : L / m;
  };
  l.sx = spacing(geo.Lx, geo.walls_x, l.nx);
  l.sy = spacing(geo.Ly, geo.walls_y, l.ny);
  l.sz = bulk ? geo.Lz / l.nz : 1.05 * s;
  l.z0 = bulk ? 0.5 * l.sz : (geo.lid > 0 ? 0.55 * s : plate_reach + 0.55 * s);
  if (!bulk && geo.lid > 0) {
    const double room = geo.lid - 0.55 * s - l.z0;  // the top layer's centre at most this above z0
    l.max_layers = room < 0 ? 0 : static_cast<std::int64_t>(std::floor(room / l.sz)) + 1;
  }
  return l;
}

bool overlapping(const Geometry& geo, const Lattice& l) {
  const double s = geo.sigma;
  return (l.nx > 1 && l.sx < s) || (l.ny > 1 && l.sy < s) || (l.nz > 1 && l.sz < s) ||
         (!geo.walls_x && l.sx < s) || (!geo.walls_y && l.sy < s);
}
}  // namespace

std::int64_t lattice_capacity(const Geometry& geo, double plate_reach) {
  const Lattice l = lattice(geo, 1, plate_reach);
  if (overlapping(geo, l)) return 0;
  if (l.max_layers == std::numeric_limits<std::int64_t>::max()) return l.max_layers;
  return l.nx * l.ny * l.max_layers;
}

Snapshot random_initial_state(const Geometry& geo, std::int64_t n, std::uint64_t seed,
                              double rms_speed, double plate_reach) {
  if (n <= 0) throw std::invalid_argument("the number of grains must be positive");
  const double s = geo.sigma;
  const Lattice l = lattice(geo, n, plate_reach);
  const std::int64_t nx = l.nx, ny = l.ny, nz = l.nz;
  const double sx = l.sx, sy = l.sy, sz = l.sz, z0 = l.z0;
  if (overlapping(geo, l))
    throw std::invalid_argument(fmt::format(
        "{} grains do not fit without overlap in the {} x {} box", n, geo.Lx, geo.Ly));
  if (geo.Lz <= 0 && nz > l.max_layers)
    throw std::invalid_argument(fmt::format(
        "{} grains do not fit between the plate and the lid at height {}: at most {} ({} layers of {} x {})",
        n, geo.lid, l.nx * l.ny * l.max_layers, l.max_layers, nx, ny));

  Random rng(seed);
  auto jitter = [&](double sp) { return std::max(0.0, 0.5 * (sp - s) * 0.95); };
  const double jx = jitter(sx), jy = jitter(sy), jz = jitter(sz);
  Snapshot st;
  st.Lx = geo.Lx;
  st.Ly = geo.Ly;
  st.diameter = s;
  st.K = geo.K;
  st.r.reserve(n);
  st.v.reserve(n);
  for (std::int64_t k = 0; k < n; ++k) {
    const std::int64_t layer = k / (nx * ny), in = k % (nx * ny);
    const std::int64_t ix = in % nx, iy = in / nx;
    const double cx = geo.walls_x ? 0.5 * s + ix * sx : (ix + 0.5) * sx;
    const double cy = geo.walls_y ? 0.5 * s + iy * sy : (iy + 0.5) * sy;
    const double cz = z0 + layer * sz;
    auto inside = [&](double x, double L, bool walls) {
      return walls ? std::clamp(x, 0.5 * s, L - 0.5 * s) : x;
    };
    const double px = cx + jx * (2 * rng.uniform() - 1), py = cy + jy * (2 * rng.uniform() - 1);
    st.r.push_back({inside(px, geo.Lx, geo.walls_x), inside(py, geo.Ly, geo.walls_y),
                    cz + jz * (2 * rng.uniform() - 1)});
  }
  const double sd = rms_speed / std::sqrt(3.0);
  Vec3 mean;
  for (std::int64_t k = 0; k < n; ++k) {
    st.v.push_back({sd * rng.normal(), sd * rng.normal(), sd * rng.normal()});
    mean += st.v.back();
  }
  mean *= 1.0 / static_cast<double>(n);
  for (auto& v : st.v) v -= mean;  // no net drift
  st.w.assign(n, Vec3{});
  return st;
}

}  // namespace osc::sim
