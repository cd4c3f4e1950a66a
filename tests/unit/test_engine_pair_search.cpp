// Tests of physics::earliest_pair_contact (src/physics/pair_search.hpp), the engine's vectorised
// search for the earliest grain-grain contact among a batch of candidates.
//
// Reference: the scalar solver pair_contact_time (itself tested against a brute-force time scan
// in test_engine_contact.cpp), applied to each candidate after bringing it to `now` by exact
// free flight and taking the nearest periodic image. The search must return the same delay bit
// for bit and the first candidate (in batch order) that reaches it, whatever the batch length
// (groups of four and a short last group), with or without gravity and periodic images, and
// with the grain itself among the candidates (never its own partner).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "physics/contact.hpp"
#include "physics/pair_search.hpp"

using osc::Vec3;
using osc::physics::EarliestPair;
using osc::physics::earliest_pair_contact;
using osc::physics::Flight;
using osc::physics::kNever;
using osc::physics::pair_contact_time;
using osc::physics::PairSearch;

namespace {

double image(double d, double period) {  // as Engine::minimum_image
  if (period <= 0) return d;
  if (d > 0.5 * period) d -= period;
  else if (d < -0.5 * period) d += period;
  return d;
}

EarliestPair scalar_reference(const PairSearch& a, const std::vector<Flight>& grains,
                              const std::vector<std::int32_t>& batch, double horizon) {
  EarliestPair best{horizon, -1};
  for (const std::int32_t j : batch) {
    const Flight& b = grains[j];
    const double dt = a.now - b.t;
    const Vec3 rj{b.r.x + b.v.x * dt, b.r.y + b.v.y * dt,
                  b.r.z + (b.v.z - 0.5 * a.gravity * dt) * dt};
    const Vec3 d{image(a.r.x - rj.x, a.period[0]), image(a.r.y - rj.y, a.period[1]),
                 image(a.r.z - rj.z, a.period[2])};
    const Vec3 dv{a.v.x - b.v.x, a.v.y - b.v.y, a.v.z - (b.v.z - a.gravity * dt)};
    const double t = pair_contact_time(d, dv, a.sigma);
    if (t < best.dt) best = {t, j};
  }
  return best;
}

}  // namespace

TEST(PairSearch, MatchesTheScalarSolverBitForBit) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int found = 0, overlapping = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const double L = 6.0;
    PairSearch a;
    a.now = 10.0;
    a.gravity = trial % 2 ? 1.0 : 0.0;
    a.sigma = 1.0;
    for (int k = 0; k < 3; ++k)  // every set of periodic axes (each has its own loop)
      a.period[k] = (trial / 3) >> k & 1 ? L : 0.0;
    a.r = {L / 2 + 3 * u(rng), L / 2 + 3 * u(rng), L / 2 + 3 * u(rng)};
    a.v = {u(rng), u(rng), u(rng)};
    const int n = 1 + trial % 23;  // every remainder modulo 4
    std::vector<Flight> grains(n);
    std::vector<std::int32_t> batch(n);
    for (int k = 0; k < n; ++k) {
      Flight& b = grains[k];
      b.t = a.now - 0.5 * (1 + u(rng));  // clocks behind now
      b.r = {a.r.x + 2.5 * u(rng), a.r.y + 2.5 * u(rng), a.r.z + 2.5 * u(rng)};
      if (k % 7 == 3) b.r = {a.r.x + 0.999, a.r.y, a.r.z};  // overlapping by rounding
      b.v = {u(rng), u(rng), u(rng)};
      batch[k] = n - 1 - k;
    }
    if (trial % 4 == 1) {  // the grain itself among the candidates: it never gives a root
      grains.push_back({a.r, a.v, a.now});
      batch.insert(batch.begin() + trial % n, n);
    }
    for (const double horizon : {kNever, 1.0, 0.05}) {
      const EarliestPair want = scalar_reference(a, grains, batch, horizon);
      const EarliestPair got = earliest_pair_contact(a, grains.data(), batch.data(),
                                                     static_cast<int>(batch.size()), horizon);
      ASSERT_EQ(got.slot, want.slot) << "trial " << trial << " horizon " << horizon;
      ASSERT_EQ(got.dt, want.dt) << "trial " << trial;  // the same double, not just close
      ASSERT_NE(got.slot, n) << "trial " << trial;      // never the grain itself
      found += got.slot >= 0;
      overlapping += got.slot >= 0 && got.dt == 0.0;
    }
  }
  EXPECT_GT(found, 2000);      // the cases exercise contacts ...
  EXPECT_GT(overlapping, 50);  // ... including "overlapping and approaching: now"
}

TEST(PairSearch, HandComputedHeadOnContact) {
  // Two grains 3 sigma apart closing at speed 2: contact after (3 - 1) / 2 = 1.
  PairSearch a;
  a.r = {0, 0, 0};
  a.v = {1, 0, 0};
  std::vector<Flight> grains(2);
  grains[0] = {{3, 0, 0}, {-1, 0, 0}, 0.0};
  grains[1] = {{-3, 0, 0}, {-1, 0, 0}, 0.0};  // receding: no contact
  const std::int32_t batch[2] = {1, 0};
  const EarliestPair e = earliest_pair_contact(a, grains.data(), batch, 2, kNever);
  EXPECT_EQ(e.slot, 0);
  EXPECT_DOUBLE_EQ(e.dt, 1.0);
  // Through a periodic boundary: the image of a grain at x = 9 in a box of 10 is at -1.
  a.period[0] = 10.0;
  grains[1] = {{7.5, 0, 0}, {1, 0, 0}, 0.0};  // image at -2.5, same velocity: no contact
  grains[0] = {{8.0, 0, 0}, {2, 0, 0}, 0.0};   // image at -2, closing at 1: contact at t = 1
  const EarliestPair w = earliest_pair_contact(a, grains.data(), batch, 2, kNever);
  EXPECT_EQ(w.slot, 0);
  EXPECT_DOUBLE_EQ(w.dt, 1.0);
  EXPECT_EQ(earliest_pair_contact(a, grains.data(), batch, 2, 0.5).slot, -1);  // beyond horizon
}
