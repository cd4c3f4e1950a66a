// Column density, coarse-grained volume fraction and envelope height (Moon, Swift & Swinney
// 2004, Sec. IV A and Figs. 1-4). See fields.hpp for definitions and units.
#include "analysis/fields.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace osc::analysis {
namespace {

// Index of the cell of width d holding coordinate u in a periodic box of n cells.
int wrapped_cell(double u, double d, int n) {
  const double L = n * d;
  double w = std::fmod(u, L);
  if (w < 0) w += L;
  int i = static_cast<int>(std::floor(w / d));
  if (i >= n) i = n - 1;  // w == L after round-off
  if (i < 0) i = 0;
  return i;
}

void check_grid(const Grid2D& g) {
  if (g.nx <= 0 || g.ny <= 0 || !(g.dx > 0) || !(g.dy > 0))
    throw std::invalid_argument("analysis: grid needs nx, ny >= 1 and dx, dy > 0");
}

}  // namespace

int Grid2D::cell_x(double x) const { return wrapped_cell(x, dx, nx); }
int Grid2D::cell_y(double y) const { return wrapped_cell(y, dy, ny); }

Grid2D make_grid(double Lx, double Ly, double spacing_x, double spacing_y) {
  if (!(Lx > 0) || !(Ly > 0) || !(spacing_x > 0) || !(spacing_y > 0))
    throw std::invalid_argument("analysis: make_grid needs positive box lengths and spacings");
  Grid2D g;
  g.nx = std::max(1, static_cast<int>(std::lround(Lx / spacing_x)));
  g.ny = std::max(1, static_cast<int>(std::lround(Ly / spacing_y)));
  g.dx = Lx / g.nx;
  g.dy = Ly / g.ny;
  return g;
}

Field2D column_density(const Snapshot& s, const Grid2D& grid) {
  check_grid(grid);
  Field2D f{grid, std::vector<double>(grid.size(), 0.0)};
  for (const Vec3& r : s.r) f.at(grid.cell_x(r.x), grid.cell_y(r.y)) += 1.0;
  return f;
}

Field2D column_density(const Snapshot& s, double spacing) {
  return column_density(s, make_grid(s.Lx, s.Ly, spacing));
}

Field2D y_average(const Field2D& field) {
  const Grid2D& g = field.grid;
  Field2D out{Grid2D{g.nx, 1, g.dx, g.ny * g.dy}, std::vector<double>(g.nx, 0.0)};
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix) out.data[ix] += field.at(ix, iy);
  for (double& v : out.data) v /= g.ny;
  return out;
}

ColumnVolumeFraction column_volume_fraction(const Snapshot& s, const Grid2D& grid, double dz) {
  check_grid(grid);
  if (!(dz > 0)) throw std::invalid_argument("analysis: column_volume_fraction needs dz > 0");
  double top = 0.0;
  for (const Vec3& r : s.r) top = std::max(top, r.z - s.plate_z);
  ColumnVolumeFraction c;
  c.grid = grid;
  c.dz = dz;
  c.nz = static_cast<int>(std::floor(top / dz)) + 2;  // at least one empty bin on top
  c.nu.assign(grid.size() * static_cast<std::size_t>(c.nz), 0.0);
  for (const Vec3& r : s.r) {
    const int k = std::clamp(static_cast<int>(std::floor((r.z - s.plate_z) / dz)), 0, c.nz - 1);
    c.nu[grid.index(grid.cell_x(r.x), grid.cell_y(r.y)) * c.nz + k] += 1.0;
  }
  const double grain_volume = std::numbers::pi * s.diameter * s.diameter * s.diameter / 6.0;
  const double per_grain = grain_volume / (grid.dx * grid.dy * dz);
  for (double& v : c.nu) v *= per_grain;
  return c;
}

Field2D envelope_height(const ColumnVolumeFraction& c, double threshold) {
  if (!(threshold > 0)) throw std::invalid_argument("analysis: envelope_height needs threshold > 0");
  Field2D h{c.grid, std::vector<double>(c.grid.size(), 0.0)};
  for (int iy = 0; iy < c.grid.ny; ++iy) {
    for (int ix = 0; ix < c.grid.nx; ++ix) {
      // Scan from the top down for the first bin at or above the threshold.
      for (int k = c.nz - 1; k >= 0; --k) {
        const double nk = c.at(ix, iy, k);
        if (nk < threshold) continue;
        const double above = (k + 1 < c.nz) ? c.at(ix, iy, k + 1) : 0.0;
        h.at(ix, iy) = c.z_centre(k) + c.dz * (nk - threshold) / (nk - above);
        break;
      }
    }
  }
  return h;
}

Field2D envelope_height(const Snapshot& s, const Grid2D& grid, double dz, double threshold) {
  return envelope_height(column_volume_fraction(s, grid, dz), threshold);
}

Field2D envelope_height(const Snapshot& s, double spacing, double dz, double threshold) {
  return envelope_height(s, make_grid(s.Lx, s.Ly, spacing), dz, threshold);
}

}  // namespace osc::analysis
