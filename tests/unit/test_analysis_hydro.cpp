// Phase- and height-binned hydrodynamic fields and the impact phase (paper Sec. IV D, Fig. 5).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/hydro.hpp"

namespace {

using osc::Snapshot;
using osc::Vec3;
constexpr double kPi = std::numbers::pi;

// Known answers: plate_z = A sin(phase), so the plate is lowest at phase 3 pi / 2 (ft = 0),
// at mid-height moving up at phase 0 (ft = 1/4), highest at pi / 2 (ft = 1/2).
TEST(AnalysisHydro, DriveFt) {
  EXPECT_NEAR(osc::analysis::drive_ft(1.5 * kPi), 0.0, 1e-12);
  EXPECT_NEAR(osc::analysis::drive_ft(0.0), 0.25, 1e-12);
  EXPECT_NEAR(osc::analysis::drive_ft(0.5 * kPi), 0.5, 1e-12);
  EXPECT_NEAR(osc::analysis::drive_ft(kPi), 0.75, 1e-12);
  EXPECT_NEAR(osc::analysis::drive_ft(1.75 * kPi), 0.125, 1e-12);
}

// A simple-cubic lattice of spacing a, the lowest layer a/2 above the plate's LOWEST point.
Snapshot lattice(double a, int n, int layers, double phase, double A) {
  Snapshot s;
  s.amplitude = A;
  s.phase = phase;
  s.plate_z = A * std::sin(phase);
  s.Lx = s.Ly = n * a;
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) s.r.push_back({(i + 0.5) * a, (j + 0.5) * a, -A + (k + 0.5) * a});
  s.v.assign(s.r.size(), Vec3{});
  s.w.assign(s.r.size(), Vec3{});
  return s;
}

// Known answer: a simple-cubic lattice of spacing a has nu = (pi/6)/a^3 in every slab of
// thickness a aligned with its layers, and (averaged over 4 slabs) with dz = a/4; only the
// phase bins that received snapshots are filled, and T = 0 for grains at rest.
TEST(AnalysisHydro, LatticeVolumeFraction) {
  const double a = 1.1, A = 0.4;
  const int layers = 8;
  const double expected = (kPi / 6) / (a * a * a);
  osc::analysis::HydroProfiles hp(a, 4);
  osc::analysis::HydroProfiles fine(a / 4, 4);
  for (double phase : {1.5 * kPi + 0.1, 1.5 * kPi + 0.2, 0.1}) {  // ft bins 0, 0, 1
    const Snapshot s = lattice(a, 10, layers, phase, A);
    hp.add(s);
    fine.add(s);
  }
  EXPECT_EQ(hp.snapshots()[0], 2);
  EXPECT_EQ(hp.snapshots()[1], 1);
  EXPECT_EQ(hp.snapshots()[2], 0);
  const auto nu = hp.nu();
  ASSERT_EQ(hp.n_z(), layers);
  for (int p : {0, 1})
    for (int k = 0; k < layers; ++k) EXPECT_NEAR(nu[p][k], expected, 1e-12) << p << " " << k;
  for (int k = 0; k < layers; ++k) EXPECT_EQ(nu[2][k], 0.0);
  const auto nuf = fine.nu();
  for (int p : {0, 1})
    for (int period = 1; period < layers - 1; ++period) {  // interior
      double avg = 0;
      for (int q = 0; q < 4; ++q) avg += nuf[p][4 * period + q] / 4;
      EXPECT_NEAR(avg, expected, 1e-12);
    }
  const auto T = hp.T();
  for (int k = 0; k < layers; ++k) EXPECT_EQ(T[0][k], 0.0);
  EXPECT_EQ(hp.counts()[0][3], 200);  // 100 grains per layer, two snapshots
  EXPECT_EQ(hp.dropped(), 0);
}

// Known answer: Maxwellian velocities v = u + sqrt(T) N(0, 1) per component, with temperature
// T = 0.7 and a drift u that differs per height bin (and a large one), give T_g within 5
// standard errors, sd(T_g) = T sqrt(2 / (3 n)), and exactly the same T_g (to round-off) as the
// same thermal velocities without drift; the mean velocity u is recovered.
TEST(AnalysisHydro, MaxwellianTemperatureIgnoresDrift) {
  const double T = 0.7, A = 0.3, dz = 1.0;
  const int nbins = 3, per_bin = 20000, frames = 2;
  const Vec3 drift[nbins] = {{3.0, -2.0, 5.0}, {0.0, 0.0, -40.0}, {-1.0, 0.5, 0.0}};
  osc::analysis::HydroProfiles with(dz, 1), without(dz, 1);
  std::mt19937 rng(12345);
  std::normal_distribution<double> gauss(0.0, std::sqrt(T));
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int f = 0; f < frames; ++f) {
    Snapshot s;
    s.amplitude = A;
    s.phase = 2.0 * f;
    s.plate_z = A * std::sin(s.phase);
    s.Lx = s.Ly = 20.0;
    for (int b = 0; b < nbins; ++b)
      for (int i = 0; i < per_bin; ++i) {
        s.r.push_back({20 * u01(rng), 20 * u01(rng), -A + (b + u01(rng)) * dz});
        s.v.push_back({gauss(rng), gauss(rng), gauss(rng)});
      }
    s.w.assign(s.r.size(), Vec3{});
    without.add(s);
    for (std::size_t i = 0; i < s.v.size(); ++i) s.v[i] += drift[i / per_bin];
    with.add(s);
  }
  const auto Tw = with.T(), To = without.T();
  const auto u = with.u();
  const double n = static_cast<double>(per_bin) * frames;
  const double se = T * std::sqrt(2.0 / (3.0 * n));
  for (int b = 0; b < nbins; ++b) {
    EXPECT_EQ(with.counts()[0][b], per_bin * frames);
    EXPECT_NEAR(Tw[0][b], T, 5 * se) << "bin " << b;
    EXPECT_NEAR(Tw[0][b], To[0][b], 1e-10) << "bin " << b;
    EXPECT_NEAR(u[0][b].x, drift[b].x, 5 * std::sqrt(T / n));
    EXPECT_NEAR(u[0][b].z, drift[b].z, 5 * std::sqrt(T / n));
  }
}

// Known answer: grains above z_max are dropped and counted, never binned.
TEST(AnalysisHydro, DropsRunawayGrains) {
  Snapshot s;
  s.Lx = s.Ly = 10.0;
  s.r = {{1, 1, 2.0}, {2, 2, 1e9}};
  s.v = {{}, {}};
  osc::analysis::HydroProfiles hp(0.5, 10, 50.0);
  hp.add(s);
  EXPECT_EQ(hp.dropped(), 1);
  EXPECT_EQ(hp.n_z(), 5);
}

// Collisions per sample: `level` inside the contact interval [on, off) of ft (cyclic), 0
// outside, sampled 1000 times per cycle over 3 cycles.
void contact_series(double on, double off, double level, std::vector<double>& ft,
                    std::vector<double>& c) {
  ft.clear();
  c.clear();
  for (int i = 0; i < 3000; ++i) {
    const double f = std::fmod((i + 0.5) / 1000.0, 1.0);
    const bool contact = on < off ? (f >= on && f < off) : (f >= on || f < off);
    ft.push_back(f);
    c.push_back(contact ? level : 0.0);
  }
}

// Known answers: a layer in flight for ft in [0.55, 1) and [0, 0.23), striking at ft = 0.23
// (the frictional case of Fig. 5), gives impact ft = 0.23 (the step is exactly resolved by the
// interpolation of the half-filled bin); one striking at 0.95 (wrapping past ft = 0) gives
// 0.95 within one bin; a layer that never leaves the plate, or no collisions, gives none.
TEST(AnalysisHydro, ImpactPhase) {
  std::vector<double> ft, c;
  contact_series(0.23, 0.55, 10.0, ft, c);
  auto r = osc::analysis::impact_phase(ft, c, 50, 0.5);
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.ft, 0.23, 1e-9);
  EXPECT_EQ(r.bin, 11);
  EXPECT_EQ(r.rate.size(), 50u);

  contact_series(0.95, 0.30, 4.0, ft, c);
  r = osc::analysis::impact_phase(ft, c, 50, 0.5);
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.ft, 0.95, 0.02);

  std::vector<double> always(ft.size(), 3.0), never(ft.size(), 0.0);
  EXPECT_FALSE(osc::analysis::impact_phase(ft, always).found);
  EXPECT_FALSE(osc::analysis::impact_phase(ft, never).found);
  EXPECT_TRUE(std::isnan(osc::analysis::impact_phase(ft, never).ft));
}

// Known answer: a binned rate with a short dip (bin 7, noise) and the real flight (bins 12-19
// plus 0-2) gives the impact at the end of the longest flight: bin 3, crossing of 0.5 between
// the centres of bins 2 (rate 0) and 3 (rate 1) at ft = 3 / 20.
TEST(AnalysisHydro, ImpactPhaseTakesLongestFlight) {
  std::vector<double> rate(20, 0.0);
  for (int p = 3; p < 12; ++p) rate[p] = 1.0;
  rate[7] = 0.1;
  const auto r = osc::analysis::impact_phase_from_rate(rate, 0.5);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.bin, 3);
  EXPECT_NEAR(r.ft, 3.0 / 20, 1e-12);
}

}  // namespace
