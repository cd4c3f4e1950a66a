// Local order of strobed patterns: smoothing, extrema, bond order, orientation coherence, cells
// (definitions in local_order.hpp).
#include "analysis/local_order.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <iterator>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace osc::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kShell = 1.3;      // first neighbour shell: within 1.3 x the nearest distance
// The levels of the cells' side, as the fraction of the layer's area beyond them (local_order.hpp).
constexpr double kCellLevels[] = {0.25, 0.30, 0.35, 0.40, 0.45};
constexpr double kSpotLevels[] = {0.10, 0.15, 0.20};

// One-dimensional Gaussian convolution of n samples (stride apart from `first`), periodic or cut
// and renormalised at the ends.
void smooth_line(const double* in, double* out, int n, std::size_t stride, const std::vector<double>& kernel,
                 bool periodic) {
  const int r = static_cast<int>(kernel.size()) - 1;
  for (int i = 0; i < n; ++i) {
    double s = 0, w = 0;
    for (int o = -r; o <= r; ++o) {
      int j = i + o;
      if (periodic) j = ((j % n) + n) % n;
      else if (j < 0 || j >= n) continue;
      const double k = kernel[static_cast<std::size_t>(std::abs(o))];
      s += k * in[static_cast<std::size_t>(j) * stride];
      w += k;
    }
    out[static_cast<std::size_t>(i) * stride] = s / w;
  }
}

std::vector<double> kernel_of(double width_cells) {
  if (!(width_cells > 0)) return {1.0};
  const int r = std::max(1, static_cast<int>(std::ceil(3 * width_cells)));
  std::vector<double> k(static_cast<std::size_t>(r) + 1);
  for (int o = 0; o <= r; ++o) k[o] = std::exp(-0.5 * (o / width_cells) * (o / width_cells));
  return k;
}

double mean_of(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double wall_distance(double x, double y, const Grid2D& g, const Walls& walls) {
  double d = std::numeric_limits<double>::infinity();
  if (walls.x) d = std::min({d, x, g.Lx() - x});
  if (walls.y) d = std::min({d, y, g.Ly() - y});
  return d;
}

}  // namespace

Walls walls_from_string(const std::string& w) {
  if (w == "none" || w.empty()) return {};
  if (w == "x") return {true, false};
  if (w == "y") return {false, true};
  if (w == "xy") return {true, true};
  throw std::invalid_argument("walls = \"" + w + "\": not one of none, x, y, xy");
}

std::vector<double> gaussian_smooth(const std::vector<double>& f, const Grid2D& g, double width,
                                    const Walls& walls) {
  if (f.size() != g.size()) throw std::invalid_argument("gaussian_smooth: field size does not match its grid");
  std::vector<double> tmp(f.size()), out(f.size());
  const auto kx = kernel_of(width / g.dx), ky = kernel_of(width / g.dy);
  for (int iy = 0; iy < g.ny; ++iy)
    smooth_line(&f[g.index(0, iy)], &tmp[g.index(0, iy)], g.nx, 1, kx, !walls.x);
  if (g.ny == 1) return tmp;
  for (int ix = 0; ix < g.nx; ++ix)
    smooth_line(&tmp[g.index(ix, 0)], &out[g.index(ix, 0)], g.ny, static_cast<std::size_t>(g.nx), ky, !walls.y);
  return out;
}

std::vector<Point2> find_extrema(const std::vector<double>& g0, const Grid2D& grid, int sign, double radius,
                                 double threshold_std, double edge, const Walls& walls) {
  std::vector<double> g(g0);
  if (sign < 0)
    for (double& v : g) v = -v;
  const double m = mean_of(g);
  double var = 0;
  for (double v : g) var += (v - m) * (v - m);
  const double level = m + threshold_std * std::sqrt(var / static_cast<double>(std::max<std::size_t>(g.size(), 1)));
  const int rx = static_cast<int>(radius / grid.dx), ry = grid.ny > 1 ? static_cast<int>(radius / grid.dy) : 0;
  std::vector<Point2> pts;
  for (int iy = 0; iy < grid.ny; ++iy) {
    for (int ix = 0; ix < grid.nx; ++ix) {
      const double v = g[grid.index(ix, iy)];
      if (!(v > level)) continue;
      const double x = grid.x(ix), y = grid.y(iy);
      if (wall_distance(x, y, grid, walls) < edge) continue;
      bool is_max = true;
      for (int oy = -ry; oy <= ry && is_max; ++oy) {
        for (int ox = -rx; ox <= rx; ++ox) {
          if ((ox == 0 && oy == 0) || std::pow(ox * grid.dx, 2) + std::pow(oy * grid.dy, 2) > radius * radius)
            continue;
          int jx = ix + ox, jy = iy + oy;
          if (walls.x ? (jx < 0 || jx >= grid.nx) : false) continue;
          if (walls.y ? (jy < 0 || jy >= grid.ny) : false) continue;
          jx = ((jx % grid.nx) + grid.nx) % grid.nx;
          jy = ((jy % grid.ny) + grid.ny) % grid.ny;
          const double u = g[grid.index(jx, jy)];
          // A plateau of equal values keeps one cell: strictly above the neighbours of one half.
          const bool later = oy > 0 || (oy == 0 && ox > 0);
          if (later ? !(v > u) : !(v >= u)) {
            is_max = false;
            break;
          }
        }
      }
      if (is_max) pts.push_back({x, y});
    }
  }
  return pts;
}

BondOrder bond_order(const std::vector<Point2>& p, const Grid2D& grid, int m, const Walls& walls, double margin) {
  BondOrder b{kNaN, kNaN, 0};
  const std::size_t n = p.size();
  if (n < 4) return b;
  const double Lx = grid.Lx(), Ly = grid.Ly();
  std::vector<std::pair<double, std::size_t>> d2(n);
  double psi = 0, nn = 0;
  int count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (wall_distance(p[i].x, p[i].y, grid, walls) < margin) continue;
    auto delta = [&](std::size_t j) {
      double dx = p[j].x - p[i].x, dy = p[j].y - p[i].y;
      if (!walls.x) dx -= Lx * std::round(dx / Lx);
      if (!walls.y) dy -= Ly * std::round(dy / Ly);
      return std::pair{dx, dy};
    };
    for (std::size_t j = 0; j < n; ++j) {
      const auto [dx, dy] = delta(j);
      d2[j] = {j == i ? std::numeric_limits<double>::infinity() : dx * dx + dy * dy, j};
    }
    const int mm = std::min<int>(m, static_cast<int>(n) - 1);
    std::partial_sort(d2.begin(), d2.begin() + mm, d2.end());
    // A shell cut by a wall (or a set too small to hold m neighbours): only the neighbours of the
    // first shell (<= 1.3 x the nearest).
    const double d1 = std::sqrt(d2[0].first);
    const bool cut = mm < m || wall_distance(p[i].x, p[i].y, grid, walls) < kShell * d1;
    std::complex<double> z;
    int used = 0;
    for (int k = 0; k < mm; ++k) {
      if (cut && std::sqrt(d2[k].first) > kShell * d1) break;
      const auto [dx, dy] = delta(d2[k].second);
      z += std::polar(1.0, m * std::atan2(dy, dx));
      ++used;
    }
    if (used < 3) continue;
    psi += std::abs(z) / used;
    nn += std::sqrt(d2[0].first);
    ++count;
  }
  if (count == 0) return b;
  return {psi / count, nn / count, count};
}

double orientation_coherence(const std::vector<double>& g, const Grid2D& grid, double window, double margin,
                             const Walls& walls) {
  if (grid.nx < 3 || grid.ny < 3) return kNaN;
  // Central differences (one-sided at walls).
  std::vector<double> jxx(g.size()), jyy(g.size()), jxy(g.size());
  auto at = [&](int ix, int iy) { return g[grid.index(ix, iy)]; };
  for (int iy = 0; iy < grid.ny; ++iy) {
    for (int ix = 0; ix < grid.nx; ++ix) {
      int xm = ix - 1, xp = ix + 1, ym = iy - 1, yp = iy + 1;
      if (walls.x) xm = std::max(xm, 0), xp = std::min(xp, grid.nx - 1);
      else xm = (xm + grid.nx) % grid.nx, xp = xp % grid.nx;
      if (walls.y) ym = std::max(ym, 0), yp = std::min(yp, grid.ny - 1);
      else ym = (ym + grid.ny) % grid.ny, yp = yp % grid.ny;
      const double gx = (at(xp, iy) - at(xm, iy)) / ((xp - xm + (xp < xm ? grid.nx : 0)) * grid.dx);
      const double gy = (at(ix, yp) - at(ix, ym)) / ((yp - ym + (yp < ym ? grid.ny : 0)) * grid.dy);
      const std::size_t k = grid.index(ix, iy);
      jxx[k] = gx * gx;
      jyy[k] = gy * gy;
      jxy[k] = gx * gy;
    }
  }
  jxx = gaussian_smooth(jxx, grid, window, walls);
  jyy = gaussian_smooth(jyy, grid, window, walls);
  jxy = gaussian_smooth(jxy, grid, window, walls);
  double num = 0, den = 0;
  for (int iy = 0; iy < grid.ny; ++iy) {
    for (int ix = 0; ix < grid.nx; ++ix) {
      if (wall_distance(grid.x(ix), grid.y(iy), grid, walls) < margin) continue;
      const std::size_t k = grid.index(ix, iy);
      num += std::hypot(jxx[k] - jyy[k], 2 * jxy[k]);  // = c (Jxx + Jyy)
      den += jxx[k] + jyy[k];
    }
  }
  return den > 0 ? num / den : kNaN;
}

std::vector<Component> components(const std::vector<char>& mask, const Grid2D& grid, const Walls& walls) {
  if (mask.size() != grid.size()) throw std::invalid_argument("components: mask size does not match its grid");
  const std::size_t n = mask.size();
  const int nx = grid.nx, ny = grid.ny;
  std::vector<char> seen(n, 0);
  std::vector<int> ux(n), uy(n);  // unwrapped position of each visited cell [cells]
  std::vector<std::size_t> stack;
  std::vector<Component> out;
  for (std::size_t start = 0; start < n; ++start) {
    if (seen[start] || !mask[start]) continue;
    Component c;
    bool lo_x = false, hi_x = false, lo_y = false, hi_y = false;
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    seen[start] = 1;
    ux[start] = static_cast<int>(start % static_cast<std::size_t>(nx));
    uy[start] = static_cast<int>(start / static_cast<std::size_t>(nx));
    stack.assign(1, start);
    while (!stack.empty()) {
      const std::size_t k = stack.back();
      stack.pop_back();
      ++c.cells;
      const int ix = static_cast<int>(k % static_cast<std::size_t>(nx));
      const int iy = static_cast<int>(k / static_cast<std::size_t>(nx));
      const double x = ux[k] * grid.dx, y = uy[k] * grid.dy;
      sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y;
      lo_x = lo_x || ix == 0, hi_x = hi_x || ix == nx - 1;
      lo_y = lo_y || iy == 0, hi_y = hi_y || iy == ny - 1;
      const int step[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
      for (const auto& d : step) {
        int jx = ix + d[0], jy = iy + d[1];
        if (jx < 0 || jx >= nx) {
          if (walls.x) continue;
          jx = (jx + nx) % nx;
        }
        if (jy < 0 || jy >= ny) {
          if (walls.y) continue;
          jy = (jy + ny) % ny;
        }
        const std::size_t j = grid.index(jx, jy);
        if (!mask[j]) continue;
        const int vx = ux[k] + d[0], vy = uy[k] + d[1];
        if (seen[j]) {  // reached again with another unwrapped position: the component wraps
          if (ux[j] != vx || uy[j] != vy) c.spans = true;
          continue;
        }
        seen[j] = 1;
        ux[j] = vx, uy[j] = vy;
        stack.push_back(j);
      }
    }
    c.spans = c.spans || (walls.x && lo_x && hi_x) || (walls.y && lo_y && hi_y);
    c.at_wall = (walls.x && (lo_x || hi_x)) || (walls.y && (lo_y || hi_y));
    const double m = static_cast<double>(c.cells);
    c.area = m * grid.dx * grid.dy;
    const double cxx = sxx / m - (sx / m) * (sx / m), cyy = syy / m - (sy / m) * (sy / m);
    const double cxy = sxy / m - (sx / m) * (sy / m);
    const double mid = 0.5 * (cxx + cyy), half = std::sqrt(0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy);
    c.elongation = mid + half > 0 ? 1 - std::sqrt(std::max(mid - half, 0.0) / (mid + half)) : 0.0;
    out.push_back(c);
  }
  return out;
}

namespace {

// The set {s > t} covering the fraction phi of the cells: t = the (1 - phi) quantile of s.
std::vector<char> upper_set(const std::vector<double>& s, double phi) {
  std::vector<double> v(s);
  const auto q = static_cast<std::ptrdiff_t>(std::clamp((1 - phi) * static_cast<double>(v.size()), 0.0,
                                                        static_cast<double>(v.size()) - 1));
  std::nth_element(v.begin(), v.begin() + q, v.end());
  const double t = v[static_cast<std::size_t>(q)];
  std::vector<char> mask(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) mask[i] = s[i] > t;
  return mask;
}

}  // namespace

CellNetwork cell_network(const std::vector<double>& g, const Grid2D& grid, double min_cell_area, double max_cell_area,
                         const Walls& walls) {
  CellNetwork out;
  const std::size_t n = g.size();
  const double m = mean_of(g);
  double m2 = 0, m3 = 0;
  for (double v : g) m2 += (v - m) * (v - m), m3 += (v - m) * (v - m) * (v - m);
  m2 /= static_cast<double>(n);
  m3 /= static_cast<double>(n);
  if (!(m2 > 0)) return out;
  out.skewness = m3 / (m2 * std::sqrt(m2));
  const double side = out.skewness >= 0 ? -1.0 : 1.0;  // the cells: dark under bright ridges
  std::vector<double> s(n);
  for (std::size_t i = 0; i < n; ++i) s[i] = side * g[i];
  std::vector<int> counts;
  double fraction = 0;
  for (double phi : kCellLevels) {
    double cells_area = 0, decided = 0;
    int cells = 0;
    for (const Component& c : components(upper_set(s, phi), grid, walls)) {
      if (c.at_wall && !c.spans) continue;  // cut by a wall: enclosed or not, unknown
      decided += c.area;
      if (!c.spans && c.area >= min_cell_area && c.area <= max_cell_area) ++cells, cells_area += c.area;
    }
    counts.push_back(cells);
    fraction += decided > 0 ? cells_area / decided : 0.0;
  }
  std::sort(counts.begin(), counts.end());
  out.cells = counts[counts.size() / 2];
  out.cell_fraction = fraction / static_cast<double>(std::size(kCellLevels));
  return out;
}

double spot_elongation(const std::vector<double>& g, const Grid2D& grid, int sign, double min_area,
                       const Walls& walls) {
  std::vector<double> s(g);
  if (sign < 0)
    for (double& v : s) v = -v;
  double sum = 0;
  int levels = 0;
  for (double phi : kSpotLevels) {
    double e = 0;
    int spots = 0;
    for (const Component& c : components(upper_set(s, phi), grid, walls))
      if (!c.at_wall && !c.spans && c.area >= min_area) e += c.elongation, ++spots;
    if (spots > 0) sum += e / spots, ++levels;
  }
  return levels > 0 ? sum / levels : kNaN;
}

}  // namespace osc::analysis
