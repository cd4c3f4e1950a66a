#include "sim/initial.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <pcg_random.hpp>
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

Snapshot random_initial_state(const Geometry& geo, std::int64_t n, std::uint64_t seed,
                              double rms_speed, double plate_reach) {
  if (n <= 0) throw std::invalid_argument("the number of grains must be positive");
  const double s = geo.sigma;
  const bool bulk = geo.Lz > 0;
  // Lattice sites per axis and their spacing: 5% above contact for layers (stacked as high as
  // needed); for a periodic bulk box, as spread out as the box allows.
  auto sites = [&](double L, bool walls, double spacing) {
    const double usable = walls ? L - s : L;
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(usable / spacing)) + (walls ? 1 : 0));
  };
  const double a0 = bulk ? std::cbrt(geo.Lx * geo.Ly * geo.Lz / static_cast<double>(n)) : 1.05 * s;
  std::int64_t nx = sites(geo.Lx, geo.walls_x, a0), ny = sites(geo.Ly, geo.walls_y, a0);
  std::int64_t nz = bulk ? sites(geo.Lz, false, a0) : (n + nx * ny - 1) / (nx * ny);
  if (bulk)
    while (nx * ny * nz < n) {  // grow the axis with the widest spacing
      const double sx = geo.Lx / nx, sy = geo.Ly / ny, sz = geo.Lz / nz;
      if (sx >= sy && sx >= sz) ++nx;
      else if (sy >= sz) ++ny;
      else ++nz;
    }
  auto spacing = [&](double L, bool walls, std::int64_t m) {
    return walls ? (m > 1 ? (L - s) / (m - 1) : 0.0) : L / m;
  };
  const double sx = spacing(geo.Lx, geo.walls_x, nx), sy = spacing(geo.Ly, geo.walls_y, ny);
  const double sz = bulk ? geo.Lz / nz : 1.05 * s;
  if ((nx > 1 && sx < s) || (ny > 1 && sy < s) || (nz > 1 && sz < s) ||
      (!geo.walls_x && sx < s) || (!geo.walls_y && sy < s))
    throw std::invalid_argument(fmt::format(
        "{} grains do not fit without overlap in the {} x {} box", n, geo.Lx, geo.Ly));
  const double z0 = bulk ? 0.5 * sz : plate_reach + 0.5 * s + 0.05 * s;
  if (geo.lid > 0 && z0 + (nz - 1) * sz + 0.5 * s > geo.lid - plate_reach)
    throw std::invalid_argument(fmt::format(
        "{} grains do not fit below the lid at height {} (they need {:.2f})", n, geo.lid,
        z0 + (nz - 1) * sz + 0.5 * s + plate_reach));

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
