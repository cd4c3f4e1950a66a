#pragma once
// Axis-aligned cell lists of side >= sigma over the box. x and y are periodic or walled; z is
// either periodic (bulk tests) or open: the lowest layer extends down to -infinity and the top
// layer up to +infinity, so a grain may fly arbitrarily high and is still found.
// Membership is a doubly linked list per cell (O(1) moves).
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/huge_pages.hpp"
#include "core/vec3.hpp"

namespace osc::sim {

struct CellCoord {
  std::int32_t c = -1;          // linear index
  std::int16_t ix = 0, iy = 0, iz = 0;
};

class CellGrid {
 public:
  struct Spec {
    std::array<double, 3> length{1, 1, 1};   // box lengths; length[2] = layer span if open in z
    std::array<bool, 3> periodic{true, true, true};
    double z_origin = 0.0;                   // bottom of layer 0 (its lower face is -inf if open)
    double min_side = 1.0;                   // sigma
    std::int64_t max_cells = 1 << 24;
  };

  void build(const Spec& spec, std::int32_t n_grains);

  std::int32_t count(int axis) const { return n_[axis]; }
  double side(int axis) const { return w_[axis]; }
  bool periodic(int axis) const { return periodic_[axis]; }

  // Cell that contains position r (clamped into the grid).
  CellCoord locate(const Vec3& r) const;
  CellCoord coord(std::int32_t ix, std::int32_t iy, std::int32_t iz) const {
    return {static_cast<std::int32_t>((iz * n_[1] + iy) * n_[0] + ix), static_cast<std::int16_t>(ix),
            static_cast<std::int16_t>(iy), static_cast<std::int16_t>(iz)};
  }
  // Lower and upper face of cell index k along an axis. The outer faces of a non-periodic axis
  // (walls, the open ends of z) are at -+infinity: grains never leave the grid.
  double lower(int axis, std::int32_t k) const {
    if (!periodic_[axis] && k == 0) return -std::numeric_limits<double>::infinity();
    return origin_[axis] + k * w_[axis];
  }
  double upper(int axis, std::int32_t k) const {
    if (!periodic_[axis] && k == n_[axis] - 1) return std::numeric_limits<double>::infinity();
    return origin_[axis] + (k + 1) * w_[axis];
  }

  void insert(std::int32_t i, const CellCoord& cc);
  void clear_members();
  void remove(std::int32_t i);
  const CellCoord& cell_of(std::int32_t i) const { return where_[i]; }
  std::int32_t head(std::int32_t c) const { return head_[c]; }
  std::int32_t next(std::int32_t i) const { return next_[i]; }

  std::size_t memory_bytes() const {
    return (head_.capacity() + next_.capacity() + prev_.capacity()) * sizeof(std::int32_t) +
           where_.capacity() * sizeof(CellCoord);
  }

  // Whether separations between a grain in cell cc and the grains of its 27 neighbour cells may
  // need the nearest periodic image along `axis`: only if a neighbour cell lies across the
  // periodic boundary, or the axis has so few cells (< 5) that two neighbour cells span half the
  // box. Otherwise every such separation is below 2 cell sides < L/2 and the image is a no-op.
  bool needs_image(const CellCoord& cc, int axis) const {
    const std::int32_t k = axis == 0 ? cc.ix : axis == 1 ? cc.iy : cc.iz;
    return periodic_[axis] && (n_[axis] < 5 || k == 0 || k == n_[axis] - 1);
  }

  // Calls f(j) for every grain in the 27 cells around cc (each cell once). The list heads are
  // read first, as independent loads, then the lists are walked.
  template <class F>
  void for_each_neighbour(const CellCoord& cc, F&& f) const {
    std::int32_t first[27];
    int cells = 0;
    if (cc.ix > 0 && cc.ix < n_[0] - 1 && cc.iy > 0 && cc.iy < n_[1] - 1 && cc.iz > 0 &&
        cc.iz < n_[2] - 1) {
      // Interior cell: nine rows of three cells contiguous in x, at fixed offsets.
      for (int r = 0; r < 9; ++r) {
        const std::int32_t* row = &head_[cc.c + rows_[r] - 1];
        first[3 * r] = row[0];
        first[3 * r + 1] = row[1];
        first[3 * r + 2] = row[2];
      }
      cells = 27;
    } else {
      // Boundary cell: the neighbour rows come from per-axis tables (wrapped or cut).
      const Neighbours& xs = near_[0][cc.ix];
      const Neighbours& ys = near_[1][cc.iy];
      const Neighbours& zs = near_[2][cc.iz];
      for (int a = 0; a < zs.n; ++a)
        for (int b = 0; b < ys.n; ++b) {
          const std::int32_t* row = &head_[(zs.k[a] * n_[1] + ys.k[b]) * n_[0]];
          for (int c = 0; c < xs.n; ++c) first[cells++] = row[xs.k[c]];
        }
    }
    for (int k = 0; k < cells; ++k)
      for (std::int32_t j = first[k]; j >= 0; j = next_[j]) f(j);
  }

 private:
  struct Neighbours {  // the cell indices k-1, k, k+1 along one axis, wrapped or cut
    std::int32_t k[3];
    int n;
  };
  std::array<std::vector<Neighbours>, 3> near_;

  std::array<std::int32_t, 3> n_{1, 1, 1};
  std::array<double, 3> w_{1, 1, 1};
  std::array<double, 3> origin_{0, 0, 0};
  std::array<bool, 3> periodic_{true, true, true};
  std::array<std::int32_t, 9> rows_{};  // linear offsets of the 9 neighbour rows (dx = 0)
  HugeVector<std::int32_t> head_, next_, prev_;
  HugeVector<CellCoord> where_;
};

}  // namespace osc::sim
