// The strobe's pattern label of a column density (analysis::classify_column_density: flat
// against shot noise) and the per-frame response (output/strobe_measure: ResponseTracker).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "output/strobe_measure.hpp"

namespace {

using osc::analysis::Field2D;
using osc::analysis::Grid2D;
constexpr double kPi = std::numbers::pi;

// Counts per cell of an n x n grid of spacing 1: Poisson with mean m (1 + c sum_k cos(k.x + phi_k))
// for integer wave vectors k (the strobe's column density of a layer, grains per cell).
Field2D counts(int n, double m, const std::vector<std::pair<int, int>>& modes, double c, unsigned seed) {
  const Grid2D g{n, n, 1.0, 1.0};
  Field2D f{g, std::vector<double>(g.size())};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 2 * kPi);
  std::vector<double> phase;
  for (std::size_t k = 0; k < modes.size(); ++k) phase.push_back(uni(rng));
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      double rate = 1.0;
      for (std::size_t k = 0; k < modes.size(); ++k)
        rate += c * std::cos(2 * kPi * (modes[k].first * g.x(ix) + modes[k].second * g.y(iy)) / n + phase[k]);
      f.at(ix, iy) = static_cast<double>(std::poisson_distribution<int>(m * rate)(rng));
    }
  return f;
}

// Known answer: counting noise alone (variance = mean) has no mode standing out: flat.
TEST(StrobePatternLabel, CountingNoiseIsFlat) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const auto p = osc::analysis::classify_column_density(counts(128, 4.5, {}, 0.0, seed));
    EXPECT_EQ(p.label, "flat") << "seed " << seed;
  }
}

// Known answer: six strong modes on one ring at 0, 30, ..., 150 degrees (square domains of two
// orientations, wave number 8): psi2, psi4 and psi6 all below 0.6, so disordered, although
// the modulation (c = 0.25, variance 4.5 + 6 x (4.5 x 0.25)^2 / 2 = 8.3 < 2 x 4.5) is weak per
// cell. The flat rule of Poisson counts must not call it flat: its ring stands out of the noise.
TEST(StrobePatternLabel, WeakPatternOfSeveralOrientationsIsNotFlat) {
  const std::vector<std::pair<int, int>> ring{{8, 0}, {7, 4}, {4, 7}, {0, 8}, {-4, 7}, {-7, 4}};
  const auto p = osc::analysis::classify_column_density(counts(128, 4.5, ring, 0.25, 7));
  double sum = 0, sum2 = 0;
  for (double v : counts(128, 4.5, ring, 0.25, 7).data) { sum += v; sum2 += v * v; }
  const double n = 128.0 * 128.0, mean = sum / n;
  ASSERT_LE(sum2 / n - mean * mean, 2.0 * mean);  // the case the rule is about
  EXPECT_GT(p.contrast, 20.0);
  EXPECT_NE(p.label, "flat");
}

}  // namespace

namespace {

// The per-frame response (analysis/response.hpp via output::ResponseTracker): an f/2 pattern
// strobed every cycle alternates between a pattern and its complement (frames 1 cycle apart
// anti-correlated, 2 apart alike: f/2); an f/4 one is inverted after 2 cycles (f/4); frames
// strobed every 2 cycles see only corr2; the first frames and a flat layer have none.
TEST(StrobeResponse, HalfAndQuarterFromFramesTwoCyclesApart) {
  const int n = 64;
  auto field = [&](double sign, double shift) {
    std::vector<double> f(n * n);
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix)
        f[iy * n + ix] = 5 + sign * std::cos(2 * kPi * (ix + shift) / 16) * std::cos(2 * kPi * iy / 16);
    return f;
  };
  using osc::analysis::Response;
  osc::output::ResponseTracker half, quarter, every2;
  for (int c = 0; c < 6; ++c) {
    const auto h = half.add(c, field(c % 2 ? -1 : 1, 0), false);
    // f/4: period 4 cycles; frames 2 apart inverted, 1 apart shifted by a quarter wavelength
    const auto q = quarter.add(c, field((c / 2) % 2 ? -1 : 1, (c % 2) * 4.0), false);
    if (c < 2) {
      EXPECT_EQ(h.response, Response::None);
      EXPECT_TRUE(std::isnan(h.corr2));
      continue;
    }
    EXPECT_EQ(h.response, Response::Half) << c;
    EXPECT_NEAR(h.corr1, -1.0, 1e-9);
    EXPECT_NEAR(h.corr2, 1.0, 1e-9);
    EXPECT_EQ(q.response, Response::Quarter) << c;
    EXPECT_NEAR(q.corr2, -1.0, 1e-9);
    EXPECT_STREQ(osc::analysis::to_string(q.response), "f/4");
  }
  for (int c = 0; c < 8; c += 2) {
    const auto r = every2.add(c, field(1, 0), c > 4);  // the last frame flat
    EXPECT_TRUE(std::isnan(r.corr1));
    EXPECT_EQ(r.response, c == 0 || c > 4 ? Response::None : Response::Half) << c;
  }
}

}  // namespace
