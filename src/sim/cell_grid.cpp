#include "sim/cell_grid.hpp"

#include "core/permute.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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
    faces_[a].resize(n_[a] + 1);
    for (std::int32_t k = 0; k <= n_[a]; ++k) faces_[a][k] = origin_[a] + k * w_[a];
    if (!periodic_[a]) {
      faces_[a].front() = -std::numeric_limits<double>::infinity();
      faces_[a].back() = std::numeric_limits<double>::infinity();
    }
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
  const auto cells = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
  // Free the old arrays before the new ones are allocated (a rebuild does not double the peak).
  entry_ = {};
  pool_ = {};
  where_ = {};
  entry_.resize(cells);
  pool_.resize(static_cast<std::size_t>(n_grains) + 1);  // at most one occupied cell per grain
  where_.resize(n_grains);
  clear_members();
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
  std::fill(entry_.begin(), entry_.end(), 0u);
  pool_[0] = Slots{{-1, -1, -1, -1}};
  free_ = -1;
  for (auto r = static_cast<std::int32_t>(pool_.size()) - 1; r >= 1; --r) {
    pool_[r].member[0] = free_;
    free_ = r;
  }
  spill_.clear();
}

void CellGrid::move_members(const std::vector<std::int32_t>& order) {
  permute_in_place(order, where_);
  clear_members();
  for (std::int32_t k = 0; k < static_cast<std::int32_t>(order.size()); ++k) insert(k, where_[k]);
}

void CellGrid::insert(std::int32_t i, const CellCoord& cc) {
  where_[i] = cc;
  std::uint32_t& e = entry_[cc.c];
  if (e == 0) {  // the cell takes a record
    e = static_cast<std::uint32_t>(free_) << 4;
    free_ = pool_[free_].member[0];
  }
  if ((e & kFill) < kSlots) {
    pool_[e >> 4].member[e & kFill] = i;
    ++e;
  } else {
    spill_.push_back({cc, i});
  }
}

void CellGrid::remove(std::int32_t i) {
  const std::int32_t c = where_[i].c;
  std::uint32_t& e = entry_[c];
  Slots& s = pool_[e >> 4];
  const auto used = static_cast<std::int32_t>(e & kFill);
  std::int32_t p = 0;
  while (p < used && s.member[p] != i) ++p;
  if (p < used) {
    s.member[p] = s.member[used - 1];  // the last member fills the hole
    --e;
    if (!spill_.empty()) {             // and a spilled member of the cell, if any, the last slot
      const auto x = std::find_if(spill_.begin(), spill_.end(), [&](const Spill& y) { return y.cell.c == c; });
      if (x != spill_.end()) {
        s.member[used - 1] = x->grain;
        ++e;
        spill_.erase(x);
      }
    }
    if ((e & kFill) == 0) {  // the cell is empty: its record goes back to the pool
      const auto r = static_cast<std::int32_t>(e >> 4);
      pool_[r].member[0] = free_;
      free_ = r;
      e = 0;
    }
  } else {  // i is a spilled member
    const auto x = std::find_if(spill_.begin(), spill_.end(),
                                [&](const Spill& y) { return y.cell.c == c && y.grain == i; });
    if (x == spill_.end()) throw std::logic_error("CellGrid::remove: the grain is not in its cell");
    spill_.erase(x);
  }
  where_[i] = CellCoord{};
}

std::vector<std::int32_t> CellGrid::members(std::int32_t c) const {
  const Slots& s = record(c);
  std::vector<std::int32_t> out(s.member, s.member + fill(c));
  for (const Spill& e : spill_)
    if (e.cell.c == c) out.push_back(e.grain);
  return out;
}

}  // namespace osc::sim
