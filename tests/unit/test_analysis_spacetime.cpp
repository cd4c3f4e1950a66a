// Space-time diagram and peak wandering (paper Sec. IV B, Fig. 2).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/spacetime.hpp"

namespace {

using osc::analysis::SpaceTime;
constexpr double kPi = std::numbers::pi;

// Row i of a 200-wide profile 2 + 0.5 cos(2 pi (x - x_i) / 20): a crest at x_i.
std::vector<double> crest_row(double xi, int n = 200, double dx = 1.0) {
  std::vector<double> row(n);
  for (int j = 0; j < n; ++j) row[j] = 2.0 + 0.5 * std::cos(2 * kPi * ((j + 0.5) * dx - xi) / 20);
  return row;
}

// Known answer: the image is the rows stacked row-major, time down.
TEST(AnalysisSpaceTime, ImageLayout) {
  SpaceTime st(0.5);
  st.add_row(std::vector<double>{1, 2, 3}, 0.0);
  st.add_row(std::vector<double>{4, 5, 6}, 2.0);
  EXPECT_EQ(st.rows(), 2);
  EXPECT_EQ(st.cols(), 3);
  EXPECT_EQ(st.data(), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(st.row(1)[0], 4.0);
  EXPECT_EQ(st.times()[1], 2.0);
  EXPECT_THROW(st.add_row(std::vector<double>{1, 2}), std::invalid_argument);
  // A 1D profile sets dx on the first row.
  SpaceTime p;
  p.add_row(osc::analysis::Field2D{{4, 1, 2.5, 10.0}, {1, 2, 3, 4}});
  EXPECT_EQ(p.dx(), 2.5);
}

// Known answer: a sinusoid whose crest drifts by c = 0.37 sigma per row over 60 rows (22 sigma
// in all, more than one wavelength, so the unwrapping is exercised) gives mean step 0.37,
// rms step 0.37 and rms displacement c sqrt((n^2 - 1) / 12); the positions follow x_0 + c i.
// The same with a drift to the left, and with the mode found automatically (wavelength 0).
TEST(AnalysisSpaceTime, DriftingSinusoid) {
  for (double c : {0.37, -1.9}) {
    SpaceTime st;
    const int n = 60;
    for (int i = 0; i < n; ++i) st.add_row(crest_row(3.0 + c * i), 2.0 * i);
    for (double wavelength : {20.0, 0.0}) {
      const auto w = osc::analysis::peak_wander(st, wavelength);
      EXPECT_EQ(w.mode, 10);
      EXPECT_NEAR(w.wavelength, 20.0, 1e-12);
      EXPECT_NEAR(w.mean_step, c, 1e-9);
      EXPECT_NEAR(w.rms_step, std::abs(c), 1e-9);
      EXPECT_NEAR(w.rms_displacement, std::abs(c) * std::sqrt((n * n - 1) / 12.0), 1e-8);
      ASSERT_EQ(w.positions.size(), static_cast<std::size_t>(n));
      EXPECT_NEAR(w.positions[0], 3.0, 1e-9);
      for (int i = 0; i < n; ++i) EXPECT_NEAR(w.positions[i], 3.0 + c * i, 1e-8);
    }
  }
}

// Known answer: a crest oscillating as x_i = 10 + 2 sin(2 pi i / 40) over 400 rows (whole
// periods) has rms displacement 2 / sqrt 2 and mean step (x_399 - x_0) / 399; a stationary
// noisy pattern (noise 0.05 on amplitude 0.5) wanders by much less than a grid cell.
TEST(AnalysisSpaceTime, OscillatingAndStationaryPeaks) {
  SpaceTime osc_st;
  for (int i = 0; i < 400; ++i) osc_st.add_row(crest_row(10 + 2 * std::sin(2 * kPi * i / 40)));
  const auto w = osc::analysis::peak_wander(osc_st, 20.0);
  EXPECT_NEAR(w.rms_displacement, std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(w.mean_step, 2 * std::sin(2 * kPi * 399 / 40) / 399, 1e-9);

  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  SpaceTime still;
  for (int i = 0; i < 100; ++i) {
    auto row = crest_row(7.0);
    for (double& v : row) v += noise(rng);
    still.add_row(row);
  }
  const auto s = osc::analysis::peak_wander(still, 20.0);
  EXPECT_LT(s.rms_displacement, 0.1);
  EXPECT_NEAR(s.positions[0], 7.0, 0.3);
}

}  // namespace
