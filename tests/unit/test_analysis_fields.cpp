// Column density, coarse-grained volume fraction and envelope height (paper Sec. IV A,
// Figs. 1-4).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "analysis/fields.hpp"
#include "analysis/fourier.hpp"

namespace {

using osc::Snapshot;
using osc::Vec3;
using osc::analysis::Grid2D;
constexpr double kPi = std::numbers::pi;

// A simple-cubic lattice of spacing a filling Lx x Ly with `layers` layers, the centres of the
// lowest layer a/2 above the plate (so every cell [i a, (i+1) a) holds exactly one centre).
Snapshot lattice(double a, int nx, int ny, int layers, double phase = 0.0, double A = 0.3) {
  Snapshot s;
  s.amplitude = A;
  s.phase = phase;
  s.plate_z = A * std::sin(phase);
  s.Lx = nx * a;
  s.Ly = ny * a;
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) s.r.push_back({(i + 0.5) * a, (j + 0.5) * a, s.plate_z + (k + 0.5) * a});
  s.v.assign(s.r.size(), Vec3{});
  s.w.assign(s.r.size(), Vec3{});
  return s;
}

TEST(AnalysisFields, MakeGridTilesTheBox) {
  const Grid2D g = osc::analysis::make_grid(200.0, 10.0, 1.0, 10.0);
  EXPECT_EQ(g.nx, 200);
  EXPECT_EQ(g.ny, 1);
  EXPECT_DOUBLE_EQ(g.dy, 10.0);
  const Grid2D h = osc::analysis::make_grid(10.0, 10.0, 3.0);
  EXPECT_EQ(h.nx, 3);
  EXPECT_DOUBLE_EQ(h.dx, 10.0 / 3.0);
  EXPECT_EQ(h.cell_x(10.0), 0);   // periodic wrap
  EXPECT_EQ(h.cell_x(-0.1), 2);
}

// Known answer: a 20 x 10 x 4 simple-cubic lattice of spacing 1 gives 4 grains in every
// 1 x 1 column, 16 in every 2 x 2 column; its y average is 4 (16) everywhere with ny = 1.
TEST(AnalysisFields, ColumnDensityOfLattice) {
  const Snapshot s = lattice(1.0, 20, 10, 4);
  const auto f = osc::analysis::column_density(s, 1.0);
  ASSERT_EQ(f.grid.nx, 20);
  ASSERT_EQ(f.grid.ny, 10);
  for (double v : f.data) EXPECT_EQ(v, 4.0);
  const auto f2 = osc::analysis::column_density(s, 2.0);
  for (double v : f2.data) EXPECT_EQ(v, 16.0);
  const auto p = osc::analysis::y_average(f2);
  EXPECT_EQ(p.grid.nx, 10);
  EXPECT_EQ(p.grid.ny, 1);
  EXPECT_DOUBLE_EQ(p.grid.dy, 10.0);
  for (double v : p.data) EXPECT_DOUBLE_EQ(v, 16.0);
  double total = 0;
  for (double v : f.data) total += v;
  EXPECT_EQ(total, 800.0);
}

// Known answer: a lattice with a 1-grain-high ridge every 5th column gives a column density
// 3 + [ix % 5 == 0] in 1 x 1 columns and the same y average.
TEST(AnalysisFields, ColumnDensityRidges) {
  Snapshot s = lattice(1.0, 20, 4, 3);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 20; i += 5) s.r.push_back({i + 0.5, j + 0.5, 3.5});
  const auto p = osc::analysis::y_average(osc::analysis::column_density(s, 1.0));
  for (int i = 0; i < 20; ++i) EXPECT_DOUBLE_EQ(p.data[i], i % 5 == 0 ? 4.0 : 3.0) << i;
}

// Known answer: a simple-cubic lattice of spacing a has volume fraction (pi/6)/a^3 in every
// coarse-graining box aligned with its cells (a x a x a, or 2a x 2a x 2a), in its interior.
TEST(AnalysisFields, LatticeVolumeFraction) {
  const double a = 1.2;
  const int layers = 6;
  const Snapshot s = lattice(a, 20, 10, layers, 0.7);
  const double expected = (kPi / 6) / (a * a * a);
  {
    const auto c = osc::analysis::column_volume_fraction(s, osc::analysis::make_grid(s.Lx, s.Ly, a), a);
    ASSERT_GE(c.nz, layers + 1);
    for (int iy = 0; iy < c.grid.ny; ++iy)
      for (int ix = 0; ix < c.grid.nx; ++ix) {
        for (int k = 0; k < layers; ++k) EXPECT_NEAR(c.at(ix, iy, k), expected, 1e-12);
        EXPECT_EQ(c.at(ix, iy, c.nz - 1), 0.0);  // empty bin on top
      }
  }
  {
    const auto c = osc::analysis::column_volume_fraction(s, osc::analysis::make_grid(s.Lx, s.Ly, 2 * a), 2 * a);
    for (double v : {c.at(0, 0, 0), c.at(3, 2, 1), c.at(9, 4, 2)}) EXPECT_NEAR(v, expected, 1e-12);
  }
}

// Known answer: for that lattice slab (top layer centre at z_top = (n - 1/2) a above the plate,
// volume fraction nu = (pi/6)/a^3 in bins of dz = a), the envelope at threshold 0.2 is
// z_top + a (1 - 0.2 / nu), within dz of the slab's top face n a, in every column; it does not
// depend on the plate's position.
TEST(AnalysisFields, EnvelopeOfLatticeSlab) {
  const double a = 1.2;
  const int layers = 6;
  const double nu = (kPi / 6) / (a * a * a);
  for (double phase : {0.0, 2.0, 4.5}) {
    const Snapshot s = lattice(a, 20, 10, layers, phase);
    const auto h = osc::analysis::envelope_height(s, a, a);
    const double expect = (layers - 0.5) * a + a * (1 - 0.2 / nu);
    for (double v : h.data) {
      EXPECT_NEAR(v, expect, 1e-12);
      EXPECT_NEAR(v, layers * a, a);
    }
  }
}

// Known answer: grain centres placed uniformly at random with volume fraction 0.5 for heights
// 0 < z < 5 above the plate and 0.1 for 5 < z < 8 give an envelope (threshold 0.2) within dz of
// z = 5 in every 20 x 10 column (boxes of >= 100 sigma^3, so that the
// 0.1 region never reaches 0.2 by Poisson noise), for dz = 1 and 0.5 (bins then straddle 5 exactly, and the
// interpolation gives 5 + dz/4 on average).
TEST(AnalysisFields, EnvelopeOfTwoDensitySlab) {
  Snapshot s;
  s.Lx = 200;
  s.Ly = 10;
  s.amplitude = 0.5;
  s.phase = 0.0;  // plate at its mid-position moving up, as in the paper
  s.plate_z = 0.0;
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> ux(0, s.Lx), uy(0, s.Ly), u01(0, 1);
  const auto fill = [&](double nu, double z0, double z1) {
    const auto n = static_cast<int>(std::lround(nu * s.Lx * s.Ly * (z1 - z0) / (kPi / 6)));
    for (int i = 0; i < n; ++i) s.r.push_back({ux(rng), uy(rng), z0 + (z1 - z0) * u01(rng)});
  };
  fill(0.5, 0.0, 5.0);
  fill(0.1, 5.0, 8.0);
  for (double dz : {1.0, 0.5}) {
    const auto h = osc::analysis::envelope_height(s, 20.0, dz);
    ASSERT_EQ(h.grid.nx, 10);
    ASSERT_EQ(h.grid.ny, 1);
    double mean = 0;
    for (double v : h.data) {
      EXPECT_NEAR(v, 5.0, dz);
      mean += v / h.data.size();
    }
    EXPECT_NEAR(mean, 5.0 + dz / 4, 0.1 * dz);
  }
}

// Known answer: a column with no grains, and one whose density never reaches the threshold,
// has envelope height 0.
TEST(AnalysisFields, EnvelopeOfEmptyColumnIsZero) {
  Snapshot s = lattice(1.0, 10, 10, 5);
  s.Lx = 20;  // the lattice fills only x < 10
  s.r.push_back({15.5, 5.5, 1.0});  // one stray grain: nu = 0.52 / 10 in a 1 x 10 x 1 box
  const auto h = osc::analysis::envelope_height(s, osc::analysis::make_grid(s.Lx, s.Ly, 1.0, s.Ly), 1.0);
  ASSERT_EQ(h.grid.nx, 20);
  for (int i = 0; i < 10; ++i) EXPECT_GT(h.data[i], 4.0);
  for (int i = 10; i < 20; ++i) EXPECT_EQ(h.data[i], 0.0);
}

// Known answer (envelope -> Fig. 1 amplitude pipeline): a quasi-2D 200 x 10 lattice slab
// (a = 1) whose column ix holds 5 + round(2 cos(2 pi x / 20)) layers has, in 1 x Ly columns
// with dz = 1, an envelope h = (layers - 1/2) + (1 - 0.2 / nu) (top-layer centre plus the
// interpolation, nu = pi / 6); so its dominant Fourier
// mode has wavelength 20 and exactly the amplitude of the layer-count profile (= its y-averaged
// column density).
TEST(AnalysisFields, EnvelopeAmplitudeOfCorrugatedSlab) {
  Snapshot s;
  s.Lx = 200;
  s.Ly = 10;
  for (int i = 0; i < 200; ++i) {
    const int layers = 5 + static_cast<int>(std::lround(2 * std::cos(2 * kPi * (i + 0.5) / 20)));
    for (int k = 0; k < layers; ++k)
      for (int j = 0; j < 10; ++j) s.r.push_back({i + 0.5, j + 0.5, k + 0.5});
  }
  const auto grid = osc::analysis::make_grid(s.Lx, s.Ly, 1.0, s.Ly);
  const auto h = osc::analysis::envelope_height(s, grid, 1.0);
  const auto counts = osc::analysis::y_average(osc::analysis::column_density(s, 1.0));
  const auto mh = osc::analysis::dominant_mode(h);
  const auto mc = osc::analysis::dominant_mode(counts);
  EXPECT_NEAR(mh.wavelength, 20.0, 1e-12);
  EXPECT_NEAR(mh.amplitude, mc.amplitude, 1e-9);
  EXPECT_GT(mh.amplitude, 1.5);
  for (int i = 0; i < 200; ++i) EXPECT_NEAR(h.data[i], counts.data[i] + 0.5 - 0.2 / (kPi / 6), 1e-12);
}

}  // namespace
