#include "sim/cell_grid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace osc::sim {

void CellGrid::build(const Spec& spec, std::int32_t n_grains) {
  periodic_ = spec.periodic;
  origin_ = {0.0, 0.0, spec.z_origin};
  for (int a = 0; a < 3; ++a) {
    const double len = spec.length[a];
    n_[a] = std::max<std::int32_t>(1, static_cast<std::int32_t>(std::floor(len / spec.min_side)));
    if (periodic_[a] && n_[a] < 3)
      throw std::invalid_argument("a periodic box side must be at least 3 grain diameters");
    w_[a] = len / n_[a];
    if (!periodic_[a] && a == 2) w_[a] = std::max(w_[a], spec.min_side);
  }
  // Keep the grid within memory: coarsen z (an open top layer catches the rest).
  while (static_cast<std::int64_t>(n_[0]) * n_[1] * n_[2] > spec.max_cells && n_[2] > 2) {
    n_[2] /= 2;
    w_[2] = spec.length[2] / n_[2];
  }
  int k = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      rows_[k++] = (dz * n_[1] + dy) * n_[0];
  for (int a = 0; a < 3; ++a) {
    near_[a].assign(n_[a], Neighbours{});
    for (std::int32_t k = 0; k < n_[a]; ++k) {
      Neighbours& nb = near_[a][k];
      nb.n = 0;
      for (int d = -1; d <= 1; ++d) {
        std::int32_t q = k + d;
        if (q < 0 || q >= n_[a]) {
          if (!periodic_[a]) continue;
          q = (q + n_[a]) % n_[a];
        }
        nb.k[nb.n++] = q;
      }
    }
  }
  head_.assign(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2], -1);
  next_.assign(n_grains, -1);
  prev_.assign(n_grains, -1);
  where_.assign(n_grains, CellCoord{});
}

CellCoord CellGrid::locate(const Vec3& r) const {
  const double p[3] = {r.x, r.y, r.z};
  std::int32_t k[3];
  for (int a = 0; a < 3; ++a) {
    const double u = (p[a] - origin_[a]) / w_[a];
    k[a] = std::clamp(static_cast<std::int32_t>(std::floor(u)), 0, n_[a] - 1);
  }
  return coord(k[0], k[1], k[2]);
}

void CellGrid::clear_members() {
  std::fill(head_.begin(), head_.end(), -1);
  std::fill(next_.begin(), next_.end(), -1);
  std::fill(prev_.begin(), prev_.end(), -1);
}

void CellGrid::insert(std::int32_t i, const CellCoord& cc) {
  where_[i] = cc;
  prev_[i] = -1;
  next_[i] = head_[cc.c];
  if (next_[i] >= 0) prev_[next_[i]] = i;
  head_[cc.c] = i;
}

void CellGrid::remove(std::int32_t i) {
  const std::int32_t c = where_[i].c;
  if (prev_[i] >= 0) next_[prev_[i]] = next_[i];
  else head_[c] = next_[i];
  if (next_[i] >= 0) prev_[next_[i]] = prev_[i];
  next_[i] = prev_[i] = -1;
}

}  // namespace osc::sim
