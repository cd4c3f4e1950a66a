// Tests of osc::physics::Drive (the sinusoidal plate motion) and osc::events::Calendar (the
// calendar queue of pending event times: time buckets, a heap for the current one, an overflow).
//
// References:
//  * Drive: the convention written in src/physics/drive.hpp, z_plate(t) = A sin(phase(t)),
//    phase(t) = phase_ref + 2 pi f (t - t_ref), hence v = A w cos(phase), a = -A w^2 sin(phase),
//    and Gamma = A (2 pi f)^2 / g (paper Sec. II) is the peak acceleration over g.
//  * Calendar: a brute-force minimum over all keys (std::min_element, or an ordered std::set of
//    (time, grain) for the large cases) after every operation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "events/calendar.hpp"
#include "physics/drive.hpp"

using osc::events::Calendar;
using osc::physics::Drive;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

// Known phases. A = 0.25, f = 0.5 -> w = pi, A w^2 = 0.25 pi^2 = 2.4674 (Gamma = 2.4674 at g = 1).
//   t = 0   : phase 0      -> z = 0,    v = +A w = 0.25 pi = 0.785398, a = 0 (mid-point moving up)
//   t = 0.5 : phase pi/2   -> z = +A,   v = 0,                         a = -A w^2 (top)
//   t = 1   : phase pi     -> z = 0,    v = -A w,                      a = 0
//   t = 1.5 : phase 3 pi/2 -> z = -A,   v = 0,                         a = +A w^2 (bottom)
//   t = 1/6 : phase pi/6   -> z = A/2,  v = A w sqrt(3)/2,             a = -A w^2 / 2
TEST(EngineDrive, KnownPhases) {
  const Drive d(0.25, 0.5);
  const double w = kPi, Aw = 0.25 * kPi, Aw2 = 0.25 * kPi * kPi;
  EXPECT_DOUBLE_EQ(d.omega(), w);
  EXPECT_DOUBLE_EQ(d.amplitude(), 0.25);
  EXPECT_DOUBLE_EQ(d.frequency(), 0.5);
  struct Row { double t, z, v, a; };
  const Row rows[] = {{0.0, 0.0, Aw, 0.0},
                      {0.5, 0.25, 0.0, -Aw2},
                      {1.0, 0.0, -Aw, 0.0},
                      {1.5, -0.25, 0.0, Aw2},
                      {2.0, 0.0, Aw, 0.0},
                      {1.0 / 6.0, 0.125, Aw * std::sqrt(3.0) / 2, -Aw2 / 2}};
  for (const Row& r : rows) {
    EXPECT_NEAR(d.z(r.t), r.z, 1e-15) << "t = " << r.t;
    EXPECT_NEAR(d.v(r.t), r.v, 1e-15) << "t = " << r.t;
    EXPECT_NEAR(d.a(r.t), r.a, 1e-14) << "t = " << r.t;
  }
  // v and a are the derivatives of z (central differences, h = 1e-5: error ~ h^2 A w^3 / 6).
  for (double t = -3.0; t < 3.0; t += 0.137) {
    const double h = 1e-5;
    EXPECT_NEAR((d.z(t + h) - d.z(t - h)) / (2 * h), d.v(t), 1e-9);
    EXPECT_NEAR((d.v(t + h) - d.v(t - h)) / (2 * h), d.a(t), 1e-9);
  }
  // Peak acceleration is A w^2 = Gamma g.
  const double Gamma = 3.0, f = 0.3, A = Gamma / std::pow(2 * kPi * f, 2);
  const Drive g3(A, f);
  EXPECT_NEAR(g3.a(0.75 / f), Gamma, 1e-12);  // phase 3 pi / 2: the plate's lowest point
  // A reference point other than the origin: phase(t) = phase_ref + w (t - t_ref).
  const Drive shifted(0.25, 0.5, 10.0, kPi / 2);
  EXPECT_NEAR(shifted.z(10.0), 0.25, 1e-15);
  EXPECT_NEAR(shifted.phase(11.0), 1.5 * kPi, 1e-14);
  EXPECT_NEAR(shifted.z(11.0), -0.25, 1e-15);
}

// Retuning keeps the phase (and the reduced phase) continuous at the retune time, and from then on
// the phase advances at the new 2 pi f. Changing A only at sin(phase) = 0 keeps z continuous.
TEST(EngineDrive, RetuneKeepsPhaseContinuous) {
  Drive d(0.25, 0.5);
  const double t1 = 3.3;
  const double p_before = d.phase(t1), rp_before = d.reduced_phase(t1);
  d.retune(t1, 0.4, 0.8);
  EXPECT_DOUBLE_EQ(d.phase(t1), p_before);
  EXPECT_NEAR(d.reduced_phase(t1), rp_before, 1e-15);
  EXPECT_DOUBLE_EQ(d.amplitude(), 0.4);
  EXPECT_DOUBLE_EQ(d.frequency(), 0.8);
  EXPECT_DOUBLE_EQ(d.omega(), 2 * kPi * 0.8);
  EXPECT_NEAR(d.phase(t1 + 0.7) - p_before, 2 * kPi * 0.8 * 0.7, 1e-13);
  EXPECT_NEAR(d.z(t1 + 0.7), 0.4 * std::sin(p_before + 2 * kPi * 0.8 * 0.7), 1e-14);
  // Retune at a cycle boundary (phase = 0 mod 2 pi): z continuous (both 0), v jumps to the new A w.
  Drive e(0.25, 0.5);
  const double tb = 4.0;  // 2 cycles: phase 4 pi
  EXPECT_NEAR(e.z(tb), 0.0, 1e-15);
  e.retune(tb, 0.1, 1.0);
  EXPECT_NEAR(e.z(tb), 0.0, 1e-15);
  EXPECT_NEAR(e.v(tb), 0.1 * 2 * kPi, 1e-14);
  // Many retunes in a row: the phase accumulated equals the sum of 2 pi f_k dt_k.
  Drive r(0.2, 0.3);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double t = 0.0, phase = 0.0, f = 0.3;
  for (int k = 0; k < 200; ++k) {
    const double dt = 5 * u(rng);
    phase += 2 * kPi * f * dt;
    t += dt;
    EXPECT_NEAR(r.phase(t), phase, 1e-12 * (1 + phase));
    f = 0.1 + u(rng);
    r.retune(t, 0.1 + u(rng), f);
    EXPECT_NEAR(r.phase(t), phase, 1e-12 * (1 + phase));
  }
  // rebase: the same motion from a new reference point.
  Drive b(0.25, 0.5);
  const double zb = b.z(7.25);
  b.rebase(7.0, b.phase(7.0) - 2 * kPi * 3);  // drop three whole cycles
  EXPECT_NEAR(b.z(7.25), zb, 1e-14);
  EXPECT_DOUBLE_EQ(b.t_ref(), 7.0);
}

// reduced_phase lies in [0, 2 pi) for every time, positive or negative phases, large phases,
// and phases a rounding error below a multiple of 2 pi (where p + 2 pi rounds to 2 pi).
TEST(EngineDrive, ReducedPhaseRange) {
  const Drive d(0.25, 0.5);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1e4, 1e4);
  for (int k = 0; k < 100000; ++k) {
    const double t = u(rng);
    const double rp = d.reduced_phase(t);
    ASSERT_GE(rp, 0.0) << "t = " << t;
    ASSERT_LT(rp, 2 * kPi) << "t = " << t;
    // Same position: sin(reduced) = sin(phase).
    ASSERT_NEAR(std::sin(rp), std::sin(d.phase(t)), 1e-10);
  }
  EXPECT_DOUBLE_EQ(d.reduced_phase(0.0), 0.0);
  EXPECT_NEAR(d.reduced_phase(0.5), kPi / 2, 1e-15);
  EXPECT_NEAR(d.reduced_phase(-0.5), 1.5 * kPi, 1e-15);
  // Phase just below 0 and just below 2 pi k.
  for (double p : {-1e-17, -1e-300, -std::numeric_limits<double>::denorm_min(), 2 * kPi - 1e-17,
                   std::nextafter(2 * kPi, 0.0), -2 * kPi, 4 * kPi}) {
    const Drive z(0.25, 0.5, 0.0, p);
    const double rp = z.reduced_phase(0.0);
    EXPECT_GE(rp, 0.0) << "phase " << p;
    EXPECT_LT(rp, 2 * kPi) << "phase " << p;
  }
}

// plane(now, offset, side) describes the plate as seen from `now`:
// offset + A sin(phase0 + w tau) = offset + z(now + tau).
TEST(EngineDrive, PlaneMatchesZ) {
  Drive d(0.3, 0.7, 2.0, 1.1);
  for (double now : {0.0, 1.234, 17.5, -3.0}) {
    for (int side : {+1, -1}) {
      const double offset = side > 0 ? 0.0 : 12.5;
      const auto p = d.plane(now, offset, side);
      EXPECT_EQ(p.side, side);
      EXPECT_DOUBLE_EQ(p.offset, offset);
      EXPECT_DOUBLE_EQ(p.A, d.amplitude());
      EXPECT_DOUBLE_EQ(p.omega, d.omega());
      for (double tau = 0.0; tau < 5.0; tau += 0.31)
        EXPECT_NEAR(p.offset + p.A * std::sin(p.phase0 + p.omega * tau), offset + d.z(now + tau),
                    1e-13);
    }
  }
  // After a retune the plane uses the new motion.
  d.retune(5.0, 0.1, 0.2);
  const auto p = d.plane(6.0, 0.0, +1);
  EXPECT_NEAR(p.A * std::sin(p.phase0 + p.omega * 0.5), d.z(6.5), 1e-14);
}

// ---------------------------------------------------------------------------------------------
// Calendar.
// ---------------------------------------------------------------------------------------------
namespace {
// Brute-force check: top() holds a minimal key, top_time() is that key, time_of() echoes keys.
void check(const Calendar& c, const std::vector<double>& key) {
  ASSERT_EQ(c.size(), static_cast<std::int32_t>(key.size()));
  const double mn = *std::min_element(key.begin(), key.end());
  ASSERT_EQ(c.top_time(), mn);
  ASSERT_EQ(key[c.top()], mn);
  ASSERT_EQ(c.time_of(c.top()), mn);
}
}  // namespace

TEST(EngineCalendar, ResetIsAllInfinite) {
  Calendar c;
  c.reset(5);
  EXPECT_EQ(c.size(), 5);
  EXPECT_EQ(c.top_time(), kInf);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(c.time_of(i), kInf);
  c.update(3, 2.0);
  EXPECT_EQ(c.top(), 3);
  EXPECT_EQ(c.top_time(), 2.0);
  c.update(3, kInf);  // back to infinity: every key is infinite again
  EXPECT_EQ(c.top_time(), kInf);
  // A second reset forgets everything (and may change the size).
  c.update(1, 0.5);
  c.reset(3);
  EXPECT_EQ(c.size(), 3);
  EXPECT_EQ(c.top_time(), kInf);
  c.update(2, 1.0);
  EXPECT_EQ(c.top(), 2);
  // One grain.
  Calendar one;
  one.reset(1);
  one.update(0, 4.0);
  EXPECT_EQ(one.top(), 0);
  EXPECT_EQ(one.top_time(), 4.0);
}

// Thousands of random updates (decrease, increase, unchanged, infinity, ties) against a
// brute-force minimum, for several heap sizes.
TEST(EngineCalendar, RandomUpdatesMatchBruteForce) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n : {1, 2, 3, 7, 64, 1000}) {
    Calendar c;
    c.reset(n);
    std::vector<double> key(n, kInf);
    check(c, key);
    for (int op = 0; op < 20000; ++op) {
      const int i = static_cast<int>(u(rng) * n) % n;
      const double r = u(rng);
      double t;
      if (r < 0.1) t = kInf;                          // no event
      else if (r < 0.3) t = std::floor(10 * u(rng));  // many ties on a few integer times
      else if (r < 0.4) t = key[i];                   // unchanged
      else if (r < 0.5) t = key[c.top()];             // tie with the current minimum
      else t = 100 * u(rng);
      c.update(i, t);
      key[i] = t;
      check(c, key);
      if (HasFatalFailure()) return;
      if (op % 997 == 0) {
        for (int j = 0; j < n; ++j) ASSERT_EQ(c.time_of(j), key[j]);
      }
    }
  }
}

// Event-loop pattern: repeatedly take the top, move it later (or to infinity); the times taken
// are nondecreasing and each is the brute-force minimum; draining to infinity empties it.
TEST(EngineCalendar, DrainInOrderWithTies) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = 500;
  Calendar c;
  c.reset(n);
  std::vector<double> key(n);
  for (int i = 0; i < n; ++i) {
    key[i] = std::floor(50 * u(rng));  // ties
    c.update(i, key[i]);
  }
  double last = -kInf;
  for (int step = 0; step < 5000; ++step) {
    const int i = c.top();
    const double t = c.top_time();
    ASSERT_GE(t, last);
    ASSERT_EQ(t, *std::min_element(key.begin(), key.end()));
    last = t;
    key[i] = step < 4000 ? t + std::floor(20 * u(rng)) : kInf;  // sometimes the same time again
    c.update(i, key[i]);
  }
  for (int i = 0; i < n; ++i) {
    c.update(c.top(), kInf);
  }
  EXPECT_EQ(c.top_time(), kInf);
  for (int i = 0; i < n; ++i) EXPECT_EQ(c.time_of(i), kInf);
}

// The engine's pattern at its size: take the earliest grain, give it a later key (delays spread
// exponentially, as pending events are), now and then also move a second grain (a partner) and
// drop one to infinity. The event rate changes by 10^3 twice (an impact and a flight phase of
// a driven layer), so the buckets are laid out afresh for each, and one key sits far ahead.
// Reference: an ordered set of (time, grain), checked after every operation.
TEST(EngineCalendar, EventLoopWithChangingRatesMatchesAnOrderedSet) {
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> delay(1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = 20000;
  Calendar c;
  c.reset(n);
  std::vector<double> key(n, kInf);
  std::set<std::pair<double, int>> ref;
  auto set_key = [&](int i, double t) {
    if (key[i] < kInf) ref.erase({key[i], i});
    key[i] = t;
    if (t < kInf) ref.insert({t, i});
    c.update(i, t);
  };
  auto check_top = [&] {
    const double want = ref.empty() ? kInf : ref.begin()->first;
    ASSERT_EQ(c.top_time(), want);
    ASSERT_EQ(key[c.top()], want);
  };
  for (int i = 0; i < n; ++i) set_key(i, 0.01 * delay(rng));
  set_key(n - 1, 1e6);  // far ahead of everything else
  double now = 0.0, scale = 0.01;
  for (int step = 0; step < 300000; ++step) {
    if (step == 100000) scale = 10.0;   // flight: events 10^3 times rarer
    if (step == 200000) scale = 0.01;   // impact: 10^3 times more frequent again
    const int i = c.top();
    const double t = c.top_time();
    ASSERT_GE(t, now);
    now = t;
    set_key(i, now + scale * delay(rng));
    const double r = u(rng);
    if (r < 0.5) {  // a partner, anywhere in the calendar, gets a new key (earlier or later)
      const int j = static_cast<int>(u(rng) * (n - 1)) % (n - 1);
      set_key(j, now + scale * delay(rng));
    } else if (r < 0.51) {
      set_key(static_cast<int>(u(rng) * (n - 1)) % (n - 1), kInf);  // no event ahead
    }
    check_top();
    if (HasFatalFailure()) return;
  }
  for (int i = 0; i < n; ++i) ASSERT_EQ(c.time_of(i), key[i]);
}

// Keys that no bucket can split (all equal, then a block of equal keys among others) stay
// correct; the calendar lays out anew only when its heap has doubled, so this stays fast.
TEST(EngineCalendar, EqualKeysAndKeysBeforeTheYear) {
  const int n = 5000;
  Calendar c;
  c.reset(n);
  std::vector<double> key(n);
  for (int i = 0; i < n; ++i) {
    key[i] = 3.0;
    c.update(i, 3.0);
  }
  check(c, key);
  for (int i = 0; i < n; i += 2) {  // half of them later, spread out
    key[i] = 3.0 + i;
    c.update(i, key[i]);
    check(c, key);
  }
  // A key earlier than every bucket of the year (the engine never does this; the calendar
  // still orders it first).
  key[7] = -5.0;
  c.update(7, -5.0);
  check(c, key);
  EXPECT_EQ(c.top(), 7);
  // Drain: nondecreasing, every key once.
  double last = -kInf;
  for (int k = 0; k < n; ++k) {
    const int i = c.top();
    ASSERT_GE(c.top_time(), last);
    ASSERT_EQ(c.top_time(), key[i]);
    last = c.top_time();
    key[i] = kInf;
    c.update(i, kInf);
  }
  EXPECT_EQ(c.top_time(), kInf);
}

// runner_up(): with three keys in one bucket, the grain of the second smallest and the hint
// given with its key (hand-made: keys 1e-9 apart); then, through 20,000 random updates (heap
// moves, list moves, buckets poured, lay-outs), always a grain other than top() whose key is no
// earlier than top()'s, carrying the hint last given with that key (reference: the keys and
// hints as given, kept beside the calendar).
TEST(EngineCalendar, RunnerUpCarriesItsHint) {
  Calendar c;
  c.reset(4);
  EXPECT_EQ(c.runner_up().grain, -1);  // an empty heap
  c.update(2, 1.0, 20);
  EXPECT_EQ(c.runner_up().grain, -1);  // one key
  c.update(0, 1.0 + 1e-9, 7);
  c.update(3, 1.0 + 2e-9, 9);
  ASSERT_EQ(c.top(), 2);
  const auto next = c.runner_up();
  EXPECT_EQ(next.grain, 0);
  EXPECT_EQ(next.hint, 7u);
  c.update(0, 5.0, 70);  // moves on: grain 3 is next now
  EXPECT_EQ(c.runner_up().grain, 3);
  EXPECT_EQ(c.runner_up().hint, 9u);

  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = 500;
  Calendar big;
  big.reset(n);
  std::vector<double> key(n, kInf);
  std::vector<std::uint32_t> hint(n, 0);
  double now = 0.0;
  for (int step = 0; step < 20000; ++step) {
    const std::int32_t i = step < n ? step : big.top();
    if (step >= n) now = key[i];
    key[i] = now + u(rng);
    hint[i] = static_cast<std::uint32_t>(rng());
    big.update(i, key[i], hint[i]);
    const auto r = big.runner_up();
    if (r.grain >= 0) {
      ASSERT_NE(r.grain, big.top());
      EXPECT_EQ(r.hint, hint[r.grain]);
      EXPECT_GE(key[r.grain], key[big.top()]);
    }
  }
}
