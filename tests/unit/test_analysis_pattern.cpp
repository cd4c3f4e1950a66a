// Pattern classification from the power spectrum (paper Secs. IV B-C, Figs. 3-4).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/pattern.hpp"

namespace {

using osc::analysis::Field2D;
using osc::analysis::Grid2D;
using osc::analysis::PatternType;
constexpr double kPi = std::numbers::pi;

// Sum of cosines with integer wave numbers (mx, my) on an n x n grid of spacing 1, mean h0.
Field2D cosines(int n, double h0, const std::vector<std::pair<int, int>>& modes, double a = 1.0,
                double noise = 0.0, unsigned seed = 1) {
  const Grid2D g{n, n, 1.0, 1.0};
  Field2D f{g, std::vector<double>(g.size(), h0)};
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 2 * kPi);
  for (auto [mx, my] : modes) {
    const double phi = uni(rng);
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix)
        f.at(ix, iy) += a * std::cos(2 * kPi * (mx * g.x(ix) + my * g.y(iy)) / n + phi);
  }
  if (noise > 0)
    for (double& v : f.data) v += noise * gauss(rng);
  return f;
}

// Known answer: one cosine of wave number 8 on a 128 x 128 grid is "stripes" with wavelength
// 128 / 8 = 16, psi2 = 1 and 2 peaks (+-k), whatever its orientation; with 20% noise too.
TEST(AnalysisPattern, Stripes) {
  for (const auto& k : std::vector<std::pair<int, int>>{{8, 0}, {0, 8}}) {
    const auto info = osc::analysis::classify_pattern(cosines(128, 3.0, {k}));
    EXPECT_EQ(info.label, "stripes");
    EXPECT_EQ(info.type, PatternType::Stripes);
    EXPECT_NEAR(info.wavelength, 16.0, 1e-9);
    EXPECT_NEAR(info.psi2, 1.0, 1e-9);
    EXPECT_EQ(info.n_peaks, 2);
  }
  // Oblique stripes, k = (6, 8): |k| = 10 in units of 2 pi / 128.
  const auto oblique = osc::analysis::classify_pattern(cosines(128, 3.0, {{6, 8}}));
  EXPECT_EQ(oblique.label, "stripes");
  EXPECT_NEAR(oblique.wavelength, 12.8, 1e-9);
  EXPECT_EQ(oblique.n_peaks, 2);

  const auto noisy = osc::analysis::classify_pattern(cosines(128, 3.0, {{8, 0}}, 1.0, 0.2));
  EXPECT_EQ(noisy.label, "stripes");
  EXPECT_NEAR(noisy.wavelength, 16.0, 0.5);
}

// Known answer: two perpendicular cosines are "squares": psi4 = 1, psi2 = psi6 = 0, 4 peaks.
TEST(AnalysisPattern, Squares) {
  const auto info = osc::analysis::classify_pattern(cosines(128, 3.0, {{8, 0}, {0, 8}}));
  EXPECT_EQ(info.label, "squares");
  EXPECT_NEAR(info.wavelength, 16.0, 1e-9);
  EXPECT_NEAR(info.psi4, 1.0, 1e-9);
  EXPECT_NEAR(info.psi2, 0.0, 1e-9);
  EXPECT_NEAR(info.psi6, 0.0, 1e-9);
  EXPECT_EQ(info.n_peaks, 4);
  // Rotated squares, k = (6, 8) and (-8, 6), with noise.
  const auto rot = osc::analysis::classify_pattern(cosines(128, 3.0, {{6, 8}, {-8, 6}}, 1.0, 0.2));
  EXPECT_EQ(rot.label, "squares");
  EXPECT_NEAR(rot.wavelength, 12.8, 0.3);
  EXPECT_EQ(rot.n_peaks, 4);
}

// Known answer: three cosines at 120 degrees (grid-commensurate k = (8, 0), (-4, 7), (-4, -7),
// angles 0 and +-119.7 degrees, k1 + k2 + k3 = 0) are "hexagons": psi6 ~ 1, psi2 ~ psi4 ~ 0,
// 6 peaks, wavelength ~ 128 / 8.
TEST(AnalysisPattern, Hexagons) {
  const auto info = osc::analysis::classify_pattern(cosines(128, 3.0, {{8, 0}, {-4, 7}, {-4, -7}}));
  EXPECT_EQ(info.label, "hexagons");
  EXPECT_GT(info.psi6, 0.99);
  EXPECT_LT(info.psi2, 0.05);
  EXPECT_LT(info.psi4, 0.05);
  EXPECT_EQ(info.n_peaks, 6);
  EXPECT_NEAR(info.wavelength, 16.0, 0.3);
  const auto noisy = osc::analysis::classify_pattern(cosines(128, 3.0, {{8, 0}, {-4, 7}, {-4, -7}}, 1.0, 0.3));
  EXPECT_EQ(noisy.label, "hexagons");
}

// Known answer: white noise (no dominant mode: contrast ~ ln N << 20) is "disordered", for
// several seeds and grid sizes; so is an isotropic ring of 24 randomly oriented cosines of the
// same |k| (a wavelength, but no 2-, 4- or 6-fold order).
TEST(AnalysisPattern, WhiteNoiseAndRingAreDisordered) {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    for (int n : {32, 128}) {
      const auto info = osc::analysis::classify_pattern(cosines(n, 3.0, {}, 0.0, 1.0, seed));
      EXPECT_EQ(info.label, "disordered") << "seed " << seed << " n " << n;
      EXPECT_LT(info.contrast, 20.0);
    }
  }
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(0.0, kPi);
  std::vector<std::pair<int, int>> ring;
  for (int i = 0; i < 24; ++i) {
    const double t = angle(rng);
    ring.emplace_back(static_cast<int>(std::lround(12 * std::cos(t))),
                      static_cast<int>(std::lround(12 * std::sin(t))));
  }
  const auto info = osc::analysis::classify_pattern(cosines(128, 3.0, ring, 0.3));
  EXPECT_EQ(info.label, "disordered");
  EXPECT_NEAR(info.wavelength, 128.0 / 12.0, 1.0);
}

// Known answer: a constant field, and one with 1% noise (rms / mean = 0.003 < 0.05), is flat.
TEST(AnalysisPattern, Flat) {
  const auto c = osc::analysis::classify_pattern(cosines(64, 3.0, {}));
  EXPECT_EQ(c.label, "flat");
  EXPECT_EQ(c.rms, 0.0);
  const auto n = osc::analysis::classify_pattern(cosines(64, 3.0, {}, 0.0, 0.01));
  EXPECT_EQ(n.label, "flat");
  EXPECT_NEAR(n.relative_rms, 0.01 / 3.0, 0.001);
}

// Known answer: a quasi-2D profile h = 3 + 0.7 cos(2 pi x / 20), 200 wide (ny = 1), is
// "stripes" with wavelength 20 and rms 0.7 / sqrt 2.
TEST(AnalysisPattern, Profile1DIsStripes) {
  const Grid2D g{200, 1, 1.0, 10.0};
  Field2D f{g, std::vector<double>(200)};
  for (int i = 0; i < 200; ++i) f.data[i] = 3.0 + 0.7 * std::cos(2 * kPi * g.x(i) / 20);
  const auto info = osc::analysis::classify_pattern(f);
  EXPECT_EQ(info.label, "stripes");
  EXPECT_NEAR(info.wavelength, 20.0, 1e-9);
  EXPECT_NEAR(info.k_star, 2 * kPi / 20, 1e-12);
  EXPECT_NEAR(info.rms, 0.7 / std::sqrt(2.0), 1e-12);
  EXPECT_EQ(info.n_peaks, 2);
}

}  // namespace
