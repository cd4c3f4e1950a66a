// The strobe's pattern label of a column density (output/strobe_measure: classify_pattern and
// the post-rule for flat layers).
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
