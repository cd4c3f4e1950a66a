#pragma once
// Axis-aligned cell lists of side >= sigma over the box. x and y are periodic or walled; z is
// either periodic (bulk tests) or open: the lowest layer extends down to -infinity and the top
// layer up to +infinity, so a grain may fly arbitrarily high and is still found.
//
// Membership: an occupied cell owns a record of kSlots = 4 member slots (16 bytes) from a pool
// of one record per grain; the cell's 32-bit entry holds the record's byte offset in the pool
// and the number of members in it (all empty cells share record 0, which has no members, so a
// tall, mostly empty grid above a layer costs 4 bytes per cell). A cell that would
// hold more than four members spills the extra ones into one small overflow list (rare: a cell
// of side ~sigma holds five grains only in a near-crystal). A prediction gathers the 27 cells
// around a grain by copying each cell's four slots whole and advancing by its fill: no list to
// walk, no branch per member (Engine::predict).
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

#include "core/huge_pages.hpp"
#include "core/prefetch.hpp"
#include "core/vec3.hpp"

namespace osc::sim {

struct CellCoord {
  std::int32_t c = -1;          // linear index
  std::int16_t ix = 0, iy = 0, iz = 0;
};

class CellGrid {
 public:
  static constexpr int kSlots = 4;  // members held in place per cell
  // Room gather() needs in its output: every slot of 27 cells (it writes whole cells).
  static constexpr int kGatherSpace = 27 * kSlots;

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
  double lower(int axis, std::int32_t k) const { return faces_[axis][k]; }
  double upper(int axis, std::int32_t k) const { return faces_[axis][k + 1]; }

  // Members are appended to their cell (a cell's members stay in the order they came).
  void insert(std::int32_t i, const CellCoord& cc);
  void clear_members();
  // The grains move to new slots (slot k takes the grain of slot order[k]) and keep their cells;
  // every cell takes its members again in the new slot order, and the records are handed out in
  // that order too.
  void move_members(const std::vector<std::int32_t>& order);
  // Takes i out of its cell; the cell's last member moves into its slot, and a spilled member
  // of the cell, if any, into the slot freed.
  void remove(std::int32_t i);
  const CellCoord& cell_of(std::int32_t i) const { return where_[i]; }
  void prefetch_cell_of(std::int32_t i) const { prefetch(where_.data() + i); }
  // Starts fetching the entries of the 27 cells around cell c that gather() reads for an
  // interior cell (nine rows; for a cell on the grid's edge some of them are not its neighbours).
  void prefetch_entries_around(std::int32_t c) const {
    const std::uint32_t* const e = entry_.data();
    const auto n = static_cast<std::int64_t>(entry_.size());
    for (const std::int32_t row : rows_) {
      const std::int64_t k = static_cast<std::int64_t>(c) + row;
      if (k >= 0 && k < n) prefetch(e + k);
    }
  }
  // Members of cell c in slot order, then its spilled members (for tests and checks).
  std::vector<std::int32_t> members(std::int32_t c) const;
  std::size_t spilled() const { return spill_.size(); }

  std::size_t memory_bytes() const {
    return entry_.capacity() * sizeof(std::uint32_t) + pool_.capacity() * sizeof(Slots) +
           where_.capacity() * sizeof(CellCoord) + spill_.capacity() * sizeof(Spill);
  }

  // Whether separations between a grain in cell cc and the grains of its 27 neighbour cells may
  // need the nearest periodic image along `axis`: only if a neighbour cell lies across the
  // periodic boundary, or the axis has so few cells (< 5) that two neighbour cells span half the
  // box. Otherwise every such separation is below 2 cell sides < L/2 and the image is a no-op.
  bool needs_image(const CellCoord& cc, int axis) const {
    const std::int32_t k = axis == 0 ? cc.ix : axis == 1 ? cc.iy : cc.iz;
    return periodic_[axis] && (n_[axis] < 5 || k == 0 || k == n_[axis] - 1);
  }

  struct Gathered {
    int n;         // members written to out
    bool spilled;  // some cells have spilled members: for_each_spilled() has those nearby
  };
  // Writes the in-place members of the 27 cells around cc (each cell once) to out, which must
  // have room for kGatherSpace; cells in row order (x fastest), members in slot order.
  Gathered gather(const CellCoord& cc, std::int32_t* out) const {
    // Local copies of the arrays' addresses: the stores into `out` must not make the compiler
    // reload them.
    const std::uint32_t* const entry = entry_.data();
    const char* const pool = reinterpret_cast<const char*>(pool_.data());
    std::ptrdiff_t n = 0;
    auto take = [&](const std::uint32_t* e) {
      const std::uint32_t v = *e;
      Quad q;
      std::memcpy(&q, pool + (v & ~kFill), sizeof q);  // all four slots, used or not
      std::memcpy(out + n, &q, sizeof q);
      n += v & kFill;
    };
    if (cc.ix > 0 && cc.ix < n_[0] - 1 && cc.iy > 0 && cc.iy < n_[1] - 1 && cc.iz > 0 &&
        cc.iz < n_[2] - 1) {
      // Interior cell: nine rows of three cells contiguous in x, at fixed offsets.
      for (int r = 0; r < 9; ++r) {
        const std::uint32_t* e = entry + (cc.c + rows_[r] - 1);
        take(e);
        take(e + 1);
        take(e + 2);
      }
    } else {
      for_each_boundary_neighbour_cell(cc, [&](std::int32_t c) { take(entry + c); });
    }
    return {static_cast<int>(n), !spill_.empty()};
  }
  // Calls f(j) for every spilled member of the 27 cells around cc.
  template <class F>
  void for_each_spilled(const CellCoord& cc, F&& f) const {
    for (const Spill& e : spill_)
      if (adjacent(e.cell.ix, cc.ix, 0) && adjacent(e.cell.iy, cc.iy, 1) && adjacent(e.cell.iz, cc.iz, 2))
        f(e.grain);
  }
  // Calls f(j) for every grain in the 27 cells around cc (each cell once).
  template <class F>
  void for_each_neighbour(const CellCoord& cc, F&& f) const {
    std::int32_t buffer[kGatherSpace];
    const Gathered got = gather(cc, buffer);
    for (int k = 0; k < got.n; ++k) f(buffer[k]);
    if (got.spilled) for_each_spilled(cc, f);
  }

 private:
  struct Slots {
    std::int32_t member[kSlots];
  };
  using Quad = std::int32_t __attribute__((vector_size(16)));  // one cell's slots in a register
  static_assert(sizeof(Slots) == 16 && kSlots < 16);
  // A cell's entry: the byte offset of its record in pool_ (a multiple of 16) | its fill.
  static constexpr std::uint32_t kFill = 15;
  std::uint32_t fill(std::int32_t c) const { return entry_[c] & kFill; }
  const Slots& record(std::int32_t c) const { return pool_[entry_[c] >> 4]; }
  struct Spill {
    CellCoord cell;
    std::int32_t grain;
  };
  struct Neighbours {  // the cell indices k-1, k, k+1 along one axis, wrapped or cut
    std::int32_t k[3];
    int n;
  };

  // Whether cell indices a and b along an axis are the same or neighbours (across a periodic
  // boundary too).
  bool adjacent(std::int32_t a, std::int32_t b, int axis) const {
    const std::int32_t d = a > b ? a - b : b - a;
    return d <= 1 || (periodic_[axis] && d == n_[axis] - 1);
  }
  // The neighbour cells of a cell on the grid's edge, from per-axis tables (wrapped or cut).
  template <class F>
  void for_each_boundary_neighbour_cell(const CellCoord& cc, F&& f) const {
    const Neighbours& xs = near_[0][cc.ix];
    const Neighbours& ys = near_[1][cc.iy];
    const Neighbours& zs = near_[2][cc.iz];
    for (int a = 0; a < zs.n; ++a)
      for (int b = 0; b < ys.n; ++b) {
        const std::int32_t row = (zs.k[a] * n_[1] + ys.k[b]) * n_[0];
        for (int c = 0; c < xs.n; ++c) f(row + xs.k[c]);
      }
  }

  std::array<std::vector<Neighbours>, 3> near_;
  std::array<std::vector<double>, 3> faces_;  // per axis: the n + 1 faces of the n cells
  std::array<std::int32_t, 3> n_{1, 1, 1};
  std::array<double, 3> w_{1, 1, 1};
  std::array<double, 3> origin_{0, 0, 0};
  std::array<bool, 3> periodic_{true, true, true};
  std::array<std::int32_t, 9> rows_{};  // linear offsets of the 9 neighbour rows (dx = 0)
  HugeVector<std::uint32_t> entry_;  // per cell
  // Record 0 is the empty cells' (never written); free records are chained through member[0].
  HugeVector<Slots> pool_;
  std::int32_t free_ = -1;           // the first free record
  HugeVector<CellCoord> where_;
  std::vector<Spill> spill_;  // members beyond kSlots, in the order they spilled
};

}  // namespace osc::sim
