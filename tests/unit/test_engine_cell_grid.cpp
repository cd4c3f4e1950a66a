// Tests of osc::sim::CellGrid (src/sim/cell_grid.hpp): cells of side >= sigma holding up to four
// members in place, the rest spilled into an overflow list, and the gather of the 27 cells
// around a cell that every prediction of the engine starts from.
//
// Reference: a brute-force assignment of grains to cells kept beside the grid. Two cells are
// neighbours when their indices differ by at most one along every axis, counting the wrap
// across a periodic side; gather() + for_each_spilled() must return exactly the grains of the
// neighbour cells, each once, whatever the history of inserts and removals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "sim/cell_grid.hpp"

using osc::sim::CellCoord;
using osc::sim::CellGrid;

namespace {

// 6 x 5 x 4 cells of side 1: periodic in x and y, open in z (as a layer above a plate).
CellGrid small_grid(std::int32_t grains) {
  CellGrid::Spec spec;
  spec.length = {6.0, 5.0, 4.0};
  spec.periodic = {true, true, false};
  CellGrid grid;
  grid.build(spec, grains);
  return grid;
}

bool neighbour(const CellGrid& g, std::int32_t a, std::int32_t b, int axis) {
  const std::int32_t d = std::abs(a - b);
  return d <= 1 || (g.periodic(axis) && d == g.count(axis) - 1);
}

// What gather() and for_each_spilled() give for the cell cc, sorted.
std::vector<std::int32_t> gathered(const CellGrid& g, const CellCoord& cc) {
  std::vector<std::int32_t> out(CellGrid::kGatherSpace + 8, -7);
  const CellGrid::Gathered got = g.gather(cc, out.data());
  for (std::size_t k = CellGrid::kGatherSpace; k < out.size(); ++k)
    EXPECT_EQ(out[k], -7) << "gather wrote past kGatherSpace";
  out.resize(got.n);
  if (got.spilled) g.for_each_spilled(cc, [&](std::int32_t j) { out.push_back(j); });
  std::sort(out.begin(), out.end());
  return out;
}

// The grains in the neighbour cells of cc by the reference assignment, sorted.
std::vector<std::int32_t> expected(const CellGrid& g, const std::vector<CellCoord>& at,
                                   const CellCoord& cc) {
  std::vector<std::int32_t> out;
  for (std::int32_t i = 0; i < static_cast<std::int32_t>(at.size()); ++i)
    if (at[i].c >= 0 && neighbour(g, at[i].ix, cc.ix, 0) && neighbour(g, at[i].iy, cc.iy, 1) &&
        neighbour(g, at[i].iz, cc.iz, 2))
      out.push_back(i);
  return out;
}

}  // namespace

// Six grains in one cell: four in the slots in the order they came, two spilled. Removing a
// slotted member moves the last slotted one into its place and the first spilled one into the
// slot freed; removing a spilled member leaves the slots alone.
TEST(CellGrid, SlotsThenSpillInOrder) {
  CellGrid g = small_grid(10);
  const CellCoord cc = g.coord(2, 3, 1);
  for (std::int32_t i = 0; i < 6; ++i) g.insert(i, cc);
  EXPECT_EQ(g.members(cc.c), (std::vector<std::int32_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(g.spilled(), 2u);
  g.remove(1);  // 3 takes slot 1, spilled 4 takes slot 3
  EXPECT_EQ(g.members(cc.c), (std::vector<std::int32_t>{0, 3, 2, 4, 5}));
  EXPECT_EQ(g.spilled(), 1u);
  g.remove(5);  // a spilled member
  EXPECT_EQ(g.members(cc.c), (std::vector<std::int32_t>{0, 3, 2, 4}));
  EXPECT_EQ(g.spilled(), 0u);
  g.remove(0);
  EXPECT_EQ(g.members(cc.c), (std::vector<std::int32_t>{4, 3, 2}));
  EXPECT_EQ(g.cell_of(0).c, -1);
}

// Every cell's gather against the reference, after random inserts and many random moves, with
// cells crowded enough (2.5 grains per cell on average) that many spill.
TEST(CellGrid, GatherMatchesBruteForceThroughRandomMoves) {
  constexpr std::int32_t kGrains = 300;
  CellGrid g = small_grid(kGrains);
  std::mt19937_64 rng(12345);
  auto random_cell = [&] {
    return g.coord(static_cast<std::int32_t>(rng() % 6), static_cast<std::int32_t>(rng() % 5),
                   static_cast<std::int32_t>(rng() % 4));
  };
  std::vector<CellCoord> at(kGrains);
  for (std::int32_t i = 0; i < kGrains; ++i) {
    at[i] = random_cell();
    g.insert(i, at[i]);
  }
  std::size_t most_spilled = g.spilled();
  auto check_all = [&](int step) {
    for (std::int32_t z = 0; z < 4; ++z)
      for (std::int32_t y = 0; y < 5; ++y)
        for (std::int32_t x = 0; x < 6; ++x) {
          const CellCoord cc = g.coord(x, y, z);
          ASSERT_EQ(gathered(g, cc), expected(g, at, cc)) << "step " << step << " cell " << cc.c;
          std::vector<std::int32_t> in = g.members(cc.c), want;
          for (std::int32_t i = 0; i < kGrains; ++i)
            if (at[i].c == cc.c) want.push_back(i);
          std::sort(in.begin(), in.end());
          ASSERT_EQ(in, want) << "step " << step << " cell " << cc.c;
        }
  };
  check_all(0);
  for (int step = 1; step <= 3000; ++step) {
    const auto i = static_cast<std::int32_t>(rng() % kGrains);
    ASSERT_EQ(g.cell_of(i).c, at[i].c);
    g.remove(i);
    at[i] = random_cell();
    g.insert(i, at[i]);
    most_spilled = std::max(most_spilled, g.spilled());
    if (step % 250 == 0) check_all(step);
  }
  EXPECT_GT(most_spilled, 20u);  // the spill path was exercised
}

// A full periodic grid with no spill: the interior fast path and the wrapped boundary cells give
// the same neighbour sets as the reference, and the gather reports no spill.
TEST(CellGrid, PeriodicCubeWithoutSpill) {
  CellGrid::Spec spec;
  spec.length = {7.5, 7.5, 7.5};  // 7 cells of 1.07 per side
  spec.periodic = {true, true, true};
  CellGrid g;
  constexpr std::int32_t kGrains = 600;
  g.build(spec, kGrains);
  std::mt19937_64 rng(7);
  std::vector<CellCoord> at(kGrains);
  std::vector<int> fill(7 * 7 * 7, 0);
  for (std::int32_t i = 0; i < kGrains; ++i) {
    CellCoord cc;
    do {
      cc = g.coord(static_cast<std::int32_t>(rng() % 7), static_cast<std::int32_t>(rng() % 7),
                   static_cast<std::int32_t>(rng() % 7));
    } while (fill[cc.c] == CellGrid::kSlots);
    ++fill[cc.c];
    at[i] = cc;
    g.insert(i, cc);
  }
  EXPECT_EQ(g.spilled(), 0u);
  for (std::int32_t c = 0; c < 7 * 7 * 7; ++c) {
    const CellCoord cc = g.coord(c % 7, c / 7 % 7, c / 49);
    std::vector<std::int32_t> out(CellGrid::kGatherSpace);
    EXPECT_FALSE(g.gather(cc, out.data()).spilled);
    ASSERT_EQ(gathered(g, cc), expected(g, at, cc)) << "cell " << c;
  }
}
