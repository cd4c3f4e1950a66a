#include "sim/state_check.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace osc::sim {

namespace {
bool finite(const Vec3 &a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }
std::string show(const Vec3 &a) { return fmt::format("({:.6g}, {:.6g}, {:.6g})", a.x, a.y, a.z); }

// Collects problems, keeping the first max_reports.
struct Problems {
  std::size_t max, count = 0;
  std::vector<std::string> lines;
  void add(std::string line) {
    if (count++ < max) lines.push_back(std::move(line));
  }
  std::vector<std::string> done() {
    if (count > lines.size()) lines.push_back(fmt::format("... and {} more", count - lines.size()));
    return std::move(lines);
  }
};
}  // namespace

std::vector<std::string> state_problems(const Snapshot &s, const Geometry &geo, const StateCheck &opt) {
  Problems p{opt.max_reports};
  const std::size_t n = s.r.size();
  if (s.v.size() != n || (!s.w.empty() && s.w.size() != n)) {
    p.add(fmt::format("{} positions but {} velocities and {} angular velocities", n, s.v.size(), s.w.size()));
    return p.done();
  }
  if (s.Lx > 0 && (s.Lx != geo.Lx || s.Ly != geo.Ly))  // 0: not recorded (checkpoints keep only r, v, w)
    p.add(fmt::format("the state's box is {} x {}, the run's {} x {}", s.Lx, s.Ly, geo.Lx, geo.Ly));
  if (s.Lx > 0 && s.diameter != geo.sigma)
    p.add(fmt::format("the state's grain diameter is {}, the run's {}", s.diameter, geo.sigma));
  if (!std::isfinite(s.time)) p.add(fmt::format("time = {} is not finite", s.time));

  const double radius = 0.5 * geo.sigma, tol = opt.tolerance * geo.sigma;
  bool positions_ok = true;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 &r = s.r[i];
    if (!finite(r) || !finite(s.v[i]) || (!s.w.empty() && !finite(s.w[i]))) {
      p.add(fmt::format("grain {}: a value is not finite (r = {}, v = {})", i, show(r), show(s.v[i])));
      positions_ok = false;
      continue;
    }
    const auto inside = [&](double x, double L, bool walls, char axis) {
      const bool ok = walls ? (x >= radius - tol && x <= L - radius + tol) : (x >= 0.0 && x < L);
      if (!ok) {
        p.add(fmt::format("grain {} at {} is outside the box: {} must be in {}", i, show(r), axis,
                          walls ? fmt::format("[{}, {}] (sidewalls)", radius, L - radius)
                                : fmt::format("[0, {}) (periodic)", L)));
        positions_ok = false;
      }
    };
    inside(r.x, geo.Lx, geo.walls_x, 'x');
    inside(r.y, geo.Ly, geo.walls_y, 'y');
    if (geo.Lz > 0) {
      inside(r.z, geo.Lz, false, 'z');
      continue;
    }
    if (r.z < opt.plate_z + radius - tol)
      p.add(
          fmt::format("grain {} at {} is below the plate: z must be >= "
                      "{:.6g} (plate at {:.6g})",
                      i, show(r), opt.plate_z + radius, opt.plate_z));
    if (geo.lid > 0 && r.z > opt.plate_z + geo.lid - radius + tol)
      p.add(
          fmt::format("grain {} at {} is above the lid: z must be <= {:.6g} "
                      "(lid at {:.6g})",
                      i, show(r), opt.plate_z + geo.lid - radius, opt.plate_z + geo.lid));
  }
  if (!positions_ok) return p.done();  // the overlap search needs grains inside the box

  // Overlaps: cells of one diameter (x, y wrapped when periodic), the 27
  // neighbours of each grain.
  const double c = geo.sigma;
  const auto cells = [&](double L) {
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(L / c)));
  };
  const std::int64_t nx = cells(geo.Lx), ny = cells(geo.Ly);
  const auto cx = [&](double x) {
    return std::min(nx - 1, std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(x / (geo.Lx / nx)))));
  };
  const auto cy = [&](double y) {
    return std::min(ny - 1, std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(y / (geo.Ly / ny)))));
  };
  const auto cz = [&](double z) { return static_cast<std::int64_t>(std::floor(z / c)); };
  const auto key = [&](std::int64_t x, std::int64_t y, std::int64_t z) { return (z * ny + y) * nx + x; };
  std::unordered_multimap<std::int64_t, std::size_t> grid;
  grid.reserve(n);
  for (std::size_t i = 0; i < n; ++i) grid.emplace(key(cx(s.r[i].x), cy(s.r[i].y), cz(s.r[i].z)), i);
  const auto wrap = [](double d, double L, bool periodic) {
    if (!periodic) return d;
    if (d > 0.5 * L) return d - L;
    if (d < -0.5 * L) return d + L;
    return d;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t ix = cx(s.r[i].x), iy = cy(s.r[i].y), iz = cz(s.r[i].z);
    std::vector<std::int64_t> near;  // the neighbour cells, each once (a narrow box wraps onto itself)
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          std::int64_t jx = ix + dx, jy = iy + dy;
          if (jx < 0 || jx >= nx) {
            if (geo.walls_x) continue;
            jx = (jx + nx) % nx;
          }
          if (jy < 0 || jy >= ny) {
            if (geo.walls_y) continue;
            jy = (jy + ny) % ny;
          }
          near.push_back(key(jx, jy, iz + dz));
        }
    std::sort(near.begin(), near.end());
    near.erase(std::unique(near.begin(), near.end()), near.end());
    for (const std::int64_t cell : near) {
      const auto [first, last] = grid.equal_range(cell);
      for (auto it = first; it != last; ++it) {
        const std::size_t j = it->second;
        if (j <= i) continue;
        const Vec3 d{wrap(s.r[j].x - s.r[i].x, geo.Lx, !geo.walls_x),
                     wrap(s.r[j].y - s.r[i].y, geo.Ly, !geo.walls_y), s.r[j].z - s.r[i].z};
        const double dist = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
        if (dist < geo.sigma - tol)
          p.add(fmt::format("grains {} at {} and {} at {} overlap by {:.3g} diameters", i, show(s.r[i]), j,
                            show(s.r[j]), (geo.sigma - dist) / geo.sigma));
      }
    }
  }
  return p.done();
}

}  // namespace osc::sim
