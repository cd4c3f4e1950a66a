// Fourier analysis: dominant mode amplitude / wavelength / phase normalisation, the power
// spectrum (Parseval), band_pass (exact on periodic waves) and the PatternAmplitude accumulator
// (paper Sec. IV A, Fig. 1).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/fourier.hpp"

namespace {

using osc::analysis::Field2D;
using osc::analysis::Grid2D;
constexpr double kPi = std::numbers::pi;

// h(x, y) sampled at the cell centres of a grid.
template <class F>
Field2D sample(const Grid2D& g, F&& h) {
  Field2D f{g, std::vector<double>(g.size())};
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix) f.at(ix, iy) = h(g.x(ix), g.y(iy));
  return f;
}

// Known answer: h = 3 + 0.7 cos(2 pi x / 20) on a 200-wide 1D grid has its dominant mode at
// m = 10 with amplitude exactly 0.7, wavelength 20 and phase 0.
TEST(AnalysisFourier, SinusoidProfile1D) {
  const Grid2D g{200, 1, 1.0, 10.0};
  const Field2D f = sample(g, [](double x, double) { return 3.0 + 0.7 * std::cos(2 * kPi * x / 20); });
  const auto m = osc::analysis::dominant_mode(f);
  EXPECT_EQ(m.mx, 10);
  EXPECT_EQ(m.my, 0);
  EXPECT_NEAR(m.amplitude, 0.7, 1e-12);
  EXPECT_NEAR(m.wavelength, 20.0, 1e-12);
  EXPECT_NEAR(m.k, 2 * kPi / 20, 1e-12);
  EXPECT_NEAR(m.phase, 0.0, 1e-12);
}

// Known answer: the same cosine on a 200 x 10 and on a 200 x 200 2D grid (and rotated into y)
// gives amplitude 0.7 and wavelength 20; the mean 3 does not enter.
TEST(AnalysisFourier, SinusoidField2D) {
  for (const Grid2D g : {Grid2D{200, 10, 1.0, 1.0}, Grid2D{200, 200, 1.0, 1.0}}) {
    const Field2D f = sample(g, [](double x, double) { return 3.0 + 0.7 * std::cos(2 * kPi * x / 20); });
    const auto m = osc::analysis::dominant_mode(f);
    EXPECT_EQ(m.mx, 10);
    EXPECT_EQ(m.my, 0);
    EXPECT_NEAR(m.amplitude, 0.7, 1e-12);
    EXPECT_NEAR(m.wavelength, 20.0, 1e-12);
  }
  const Grid2D g{200, 200, 1.0, 1.0};
  const Field2D f = sample(g, [](double, double y) { return 3.0 + 0.7 * std::cos(2 * kPi * y / 20); });
  const auto m = osc::analysis::dominant_mode(f);
  EXPECT_EQ(m.mx, 0);
  EXPECT_EQ(m.my, 10);
  EXPECT_NEAR(m.amplitude, 0.7, 1e-12);
  EXPECT_NEAR(m.wavelength, 20.0, 1e-12);
}

// Known answer: an oblique mode a cos(k.x + phi), k = 2 pi (3, -4) / 64 on a 64 x 64 grid with
// dx = 0.5, gives amplitude a, phase phi and |k| = 2 pi 5 / 32 (mx >= 0 is reported).
TEST(AnalysisFourier, ObliqueModeAmplitudeAndPhase) {
  const Grid2D g{64, 64, 0.5, 0.5};
  const double kx = 2 * kPi * 3 / 32.0, ky = -2 * kPi * 4 / 32.0, a = 1.3, phi = 0.8;
  const Field2D f = sample(g, [&](double x, double y) { return 5.0 + a * std::cos(kx * x + ky * y + phi); });
  const auto m = osc::analysis::dominant_mode(f);
  EXPECT_EQ(m.mx, 3);
  EXPECT_EQ(m.my, -4);
  EXPECT_NEAR(m.amplitude, a, 1e-12);
  EXPECT_NEAR(m.phase, phi, 1e-12);
  EXPECT_NEAR(m.k, 2 * kPi * 5 / 32.0, 1e-12);
  EXPECT_NEAR(m.wavelength, 32.0 / 5.0, 1e-12);
}

// Known answers: a sine 0.7 sin(kx) is the cosine with phase -pi/2 (amplitude still 0.7); the
// Nyquist mode (-1)^i of amplitude 0.4 has amplitude 0.4 (self-conjugate normalisation); a
// constant field has amplitude 0.
TEST(AnalysisFourier, SinePhaseNyquistAndConstant) {
  const Grid2D g{200, 1, 1.0, 1.0};
  const Field2D s = sample(g, [](double x, double) { return 0.7 * std::sin(2 * kPi * x / 20); });
  const auto ms = osc::analysis::dominant_mode(s);
  EXPECT_NEAR(ms.amplitude, 0.7, 1e-12);
  EXPECT_NEAR(ms.phase, -kPi / 2, 1e-12);

  Field2D ny{g, std::vector<double>(200)};
  for (int i = 0; i < 200; ++i) ny.data[i] = 2.0 + 0.4 * ((i % 2) ? -1.0 : 1.0);
  const auto mn = osc::analysis::dominant_mode(ny);
  EXPECT_EQ(mn.mx, 100);
  EXPECT_NEAR(mn.amplitude, 0.4, 1e-12);

  const Field2D c{g, std::vector<double>(200, 4.0)};
  EXPECT_NEAR(osc::analysis::dominant_mode(c).amplitude, 0.0, 1e-12);
}

// Known answer (Parseval): the power spectrum summed over k != 0 equals the variance of the
// field, and a cosine of amplitude a puts a^2/4 at each of +k and -k.
TEST(AnalysisFourier, PowerSpectrumParseval) {
  const Grid2D g{48, 32, 1.0, 1.5};
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss(2.0, 0.5);
  Field2D f{g, std::vector<double>(g.size())};
  for (double& v : f.data) v = gauss(rng);
  double mean = 0, var = 0;
  for (double v : f.data) mean += v;
  mean /= f.data.size();
  for (double v : f.data) var += (v - mean) * (v - mean);
  var /= f.data.size();
  const auto p = osc::analysis::power_spectrum(f);
  double sum = 0;
  for (std::size_t i = 1; i < p.power.size(); ++i) sum += p.power[i];
  EXPECT_NEAR(sum, var, 1e-12 * var);
  EXPECT_NEAR(p.power[0], mean * mean, 1e-12);

  const Field2D c = sample(g, [](double x, double) { return 0.6 * std::cos(2 * kPi * 4 * x / 48); });
  const auto pc = osc::analysis::power_spectrum(c);
  EXPECT_NEAR(pc.at(4, 0), 0.09, 1e-14);
  EXPECT_NEAR(pc.at(44, 0), 0.09, 1e-14);  // -k
  EXPECT_NEAR(pc.kx(44), -2 * kPi * 4 / 48, 1e-14);

  // S(k): the cosine's power 2 * 0.09 sits in radial bin 4 (dk = 2 pi / 48).
  const auto s = osc::analysis::azimuthal_average(pc);
  EXPECT_NEAR(s.dk, 2 * kPi / 48, 1e-14);
  EXPECT_NEAR(s.S[4] * s.count[4], 0.18, 1e-12);
}

// Known answer: amplitudes 1, 2, 3 have mean 2 and sample standard deviation 1; ten frames of
// a cosine whose amplitude alternates 0.6 / 0.8 give mean 0.7, wavelength 20.
TEST(AnalysisFourier, PatternAmplitudeAccumulator) {
  osc::analysis::PatternAmplitude acc;
  acc.add(1.0, 20.0);
  acc.add(2.0, 20.0);
  acc.add(3.0, 20.0);
  EXPECT_EQ(acc.count(), 3u);
  EXPECT_NEAR(acc.mean(), 2.0, 1e-14);
  EXPECT_NEAR(acc.stddev(), 1.0, 1e-14);
  EXPECT_NEAR(acc.mean_wavelength(), 20.0, 1e-14);
  EXPECT_NEAR(acc.stddev_wavelength(), 0.0, 1e-14);

  osc::analysis::PatternAmplitude frames;
  const Grid2D g{200, 1, 1.0, 10.0};
  for (int i = 0; i < 10; ++i) {
    const double a = (i % 2) ? 0.8 : 0.6;
    frames.add(sample(g, [a](double x, double) { return 3.0 + a * std::cos(2 * kPi * x / 20); }));
  }
  EXPECT_NEAR(frames.mean(), 0.7, 1e-12);
  EXPECT_NEAR(frames.stddev(), 0.1 * std::sqrt(10.0 / 9.0), 1e-12);
  EXPECT_NEAR(frames.mean_wavelength(), 20.0, 1e-12);
}

TEST(AnalysisFourier, RejectsMismatchedField) {
  const std::vector<double> v(10, 1.0);
  EXPECT_THROW(osc::analysis::dominant_mode(v, Grid2D{4, 3, 1.0, 1.0}), std::invalid_argument);
}

// band_pass keeps exactly the modes in the band: a mean, a wave of wavelength 25 along x, one of
// wavelength 10 at 45 degrees (both periodic in the 100 x 50 box), band-passed to 2 pi / 25 +- 10%,
// leave the first wave alone (to rounding); the band [0, big) without k = 0 is the field less its mean.
TEST(AnalysisFourier, BandPassKeepsTheBand) {
  const Grid2D g{100, 50, 1.0, 1.0};
  const double k1 = 2 * kPi / 25, k2 = 2 * kPi * std::sqrt(2.0) / 10;  // |k| of the two waves
  auto wave1 = [&](double x, double) { return 0.8 * std::cos(k1 * x + 0.3); };
  auto wave2 = [&](double x, double y) { return 0.5 * std::cos(2 * kPi * (x / 10 + y / 10)); };
  const Field2D f = sample(g, [&](double x, double y) { return 4 + wave1(x, y) + wave2(x, y); });
  const std::vector<double> b = osc::analysis::band_pass(f.data, g, 0.9 * k1, 1.1 * k1);
  ASSERT_EQ(b.size(), g.size());
  double err = 0;
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix) err = std::max(err, std::abs(b[g.index(ix, iy)] - wave1(g.x(ix), g.y(iy))));
  EXPECT_LT(err, 1e-12);
  EXPECT_GT(k2, 1.1 * k1);
  const std::vector<double> all = osc::analysis::band_pass(f.data, g, 1e-9, 1e9);
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix)
      EXPECT_NEAR(all[g.index(ix, iy)], f.at(ix, iy) - 4, 1e-12);
}

}  // namespace
