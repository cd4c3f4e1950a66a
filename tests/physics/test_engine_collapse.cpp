// States that pile events up at one instant must not hang the engine.
//
// Reference (what the physics says and what the engine promises):
//  * Inelastic collapse: with a velocity-independent e < 1, a group of grains can undergo
//    infinitely many collisions in a finite time (McNamara & Young). Three grains in a row with
//    e = 0.1 collapse after a handful of collisions; a layer resting on a plate does the same.
//  * A ball on a plate with Gamma = A w^2 / g < 1 ends up resting on it: with Eq. (7) the impact
//    speeds obey v_{n+1} ~ v_n - (1 - e0) v_n^{7/4}, so v_n ~ n^{-4/3}; the flight times 2 v_n / g
//    are summable, i.e. infinitely many bounces before a finite time (the plate never
//    accelerates downwards faster than g, so the ball can never lift off again).
//  * The engine (engine.hpp) keeps going where grains come to rest on the plate (every plate
//    contact ends at >= kRestSpeed = 1e-3 sqrt(g sigma), README, Robustness), and stops with
//    osc::sim::SimulationError naming an inelastic collapse where grains collide with each
//    other infinitely often at a constant restitution. Each scenario states which of the two
//    must happen and checks it; anything else (the other outcome, another exception, a grain
//    sinking into the plate, or no progress within a generous wall-time limit) fails.
// Each scenario runs in a forked child bounded in simulated time and in wall time (45 s; the
// passing scenarios need well under 10 s), so a hang -- or a crawl of millions of events per
// time unit that would take many minutes to reach the end -- fails the test instead of
// blocking the suite.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <typeinfo>

#include "physics_helpers.hpp"

using namespace osc;
using namespace osc::phys_test;

namespace {

enum Verdict : int {
  kReachedEnd = 0,       // time advanced to the end, no overlaps
  kPileUp = 1,           // SimulationError: "pile up", cause inelastic collapse
  kOtherSimError = 2,    // SimulationError without "pile up"
  kOtherException = 3,   // any other exception
  kOverlap = 4,          // continued, but grains overlap (sank into the plate or each other)
  kWrongPhysics = 5,     // stopped or continued, but not where the analytic reference says
};

const char* verdict_name(int v) {
  switch (v) {
    case kReachedEnd: return "reached the end time";
    case kPileUp: return "SimulationError (pile up, inelastic collapse)";
    case kOtherSimError: return "another SimulationError";
    case kOtherException: return "another exception";
    case kOverlap: return "overlaps";
    case kWrongPhysics: return "wrong physics (see the reference in the test)";
    case -1: return "HANG (killed after the wall-time limit)";
    case -2: return "crashed (signal)";
    default: return "?";
  }
}

// Advances to t_end in steps, synchronising and checking overlaps at each step.
int drive_to_end(sim::Engine& eng, double t_end, int steps, const char* name) {
  const auto start = std::chrono::steady_clock::now();
  double last_report = 0.0;
  try {
    for (int k = 1; k <= steps; ++k) {
      eng.advance_to(t_end * k / steps);
      eng.synchronize();
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (wall > last_report + 5.0) {  // slow progress: say how slow, in case we get killed
        last_report = wall;
        std::fprintf(stderr, "[%s] progress: t = %.6g of %.6g after %llu events (%.3g events per "
                     "time unit), %.0f s wall\n", name, eng.time(), t_end,
                     static_cast<unsigned long long>(eng.counters().events()),
                     static_cast<double>(eng.counters().events()) / eng.time(), wall);
        std::fflush(stderr);
      }
      const auto ov = eng.find_overlaps(1e-9);
      if (!ov.empty()) {
        std::fprintf(stderr, "[%s] overlap %.3e (grains %d, %d) at t = %.9g\n", name, ov[0].depth,
                     ov[0].i, ov[0].j, eng.time());
        return kOverlap;
      }
    }
    std::fprintf(stderr, "[%s] reached t = %.6g after %llu events (%llu collisions)\n", name,
                 eng.time(), static_cast<unsigned long long>(eng.counters().events()),
                 static_cast<unsigned long long>(eng.counters().collisions()));
    return kReachedEnd;
  } catch (const sim::SimulationError& e) {
    std::fprintf(stderr, "[%s] SimulationError at t = %.9g after %llu events: %s\n", name,
                 eng.time(), static_cast<unsigned long long>(eng.counters().events()), e.what());
    return std::strstr(e.what(), "pile up") && std::strstr(e.what(), "Inelastic collapse")
               ? kPileUp
               : kOtherSimError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[%s] %s at t = %.9g after %llu events: %s\n", name,
                 typeid(e).name(), eng.time(),
                 static_cast<unsigned long long>(eng.counters().events()), e.what());
    return kOtherException;
  }
}

void expect_outcome(const char* name, Verdict expected, const std::function<int()>& scenario,
                    double wall_limit) {
  const auto t0 = std::chrono::steady_clock::now();
  const int v = run_with_timeout(
      [&] {
        const int r = scenario();
        std::fflush(stderr);
        return r;
      },
      wall_limit);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[%s] verdict: %s (%.1f s wall)\n", name, verdict_name(v), wall);
  EXPECT_EQ(v, expected) << name << ": " << verdict_name(v) << ", expected "
                         << verdict_name(expected);
}

}  // namespace

// A ball dropped on a plate oscillating at Gamma = 0.5 (< 1), velocity-dependent e (Eq. 7,
// e0 = 0.7, mu = 0): it chatters down onto the plate and rests on it (the plate's acceleration
// never exceeds g): at the end (phase 0, plate acceleration 0) its bottom is at most
// kRestSpeed^2 / (2 g) = 5e-7 above the plate (checked: below 1e-6).
TEST(EngineCollapse, BallComingToRestOnAPlateBelowGammaOne) {
  expect_outcome("ball Gamma=0.5", kReachedEnd, [] {
    sim::Geometry geo = layer_box(4.0, 4.0);
    Material m = paper_material();
    m.mu = 0.0;
    const double f = 0.5, w = 2.0 * kPi * f;
    const physics::Drive drive(0.5 / (w * w), f);
    Snapshot s;
    s.r = {{2.0, 2.0, 1.5}};
    s.v = {{0.0, 0.0, 0.0}};
    s.w = {{0.0, 0.0, 0.0}};
    sim::Engine eng(geo, all(m), drive, s);
    const int r = drive_to_end(eng, 20.0 / f, 20, "ball Gamma=0.5");
    const Snapshot end = eng.snapshot();
    const double height = end.r[0].z - 0.5 - end.plate_z;
    std::fprintf(stderr, "[ball Gamma=0.5] height above the plate at the end %.3e\n", height);
    if (r == kReachedEnd && height > 1e-6) return int(kWrongPhysics);
    return r;
  }, 45.0);
}

// The same with a constant e = 0.7 on a static plate: collapse onto the plate in finite time.
// Dropped from a height h = 1 (centre at 1.5), the first impact is at t1 = sqrt(2h/g) with speed
// v1 = sqrt(2gh); the n-th flight lasts 2 e^n v1 / g, so the bounces accumulate at
//   t* = t1 + (2 v1 / g) e / (1 - e) = sqrt(2h/g) (1 + 2e/(1 - e)) = 8.01388 for e = 0.7.
// The engine must continue with the ball resting. It rests: every
// plate contact ends at the least separation speed v_r = 1e-3 (kRestSpeed, engine.cpp) or
// faster, which cuts the series once e v_n < v_r; the flights left out sum to less than
// 2 v_r / (e g (1 - e)) ~ 0.01. So the ball still bounces higher than the floor's bounces at
// t* - 0.1 (the remaining flights sum to 0.1: v ~ 0.1 g (1 - e) / 2 = 0.015, energy above rest
// v^2 / 2 ~ 1e-4), and from t* + 0.1 on it rests: energy above rest v_r^2 / 2 = 5e-7, height
// above the plate at most v_r^2 / (2 g) = 5e-7.
TEST(EngineCollapse, BallOnAStaticPlateWithConstantRestitution) {
  expect_outcome("ball static e=0.7", kReachedEnd, [] {
    sim::Geometry geo = layer_box(4.0, 4.0);
    Snapshot s;
    s.r = {{2.0, 2.0, 1.5}};
    s.v = {{0.0, 0.0, 0.0}};
    s.w = {{0.0, 0.0, 0.0}};
    const double e = 0.7, t_star = std::sqrt(2.0) * (1.0 + 2.0 * e / (1.0 - e));
    const double v_r = 1e-3, rest = 0.5 * geo.sigma * geo.gravity;
    sim::Engine eng(geo, all(constant_e(e)), physics::Drive(0.0, 0.0), s);
    int r = drive_to_end(eng, t_star - 0.1, 1, "ball static e=0.7");
    const double above_before = eng.energies().total() - rest;
    if (r == kReachedEnd) r = drive_to_end(eng, t_star + 0.1, 1, "ball static e=0.7");
    const double above_after = eng.energies().total() - rest;
    if (r == kReachedEnd) r = drive_to_end(eng, 20.0, 20, "ball static e=0.7");
    std::fprintf(stderr, "[ball static e=0.7] reached t = %.9f (analytic collapse at t* = %.9f); "
                 "energy above rest %.3e at t* - 0.1, %.3e at t* + 0.1, %.3e at the end\n",
                 eng.time(), t_star, above_before, above_after, eng.energies().total() - rest);
    if (r == kReachedEnd) {
      if (!(above_before > 1e-5)) return int(kWrongPhysics);  // came to rest too early
      if (std::abs(above_after - 0.5 * v_r * v_r) > 1e-9) return int(kWrongPhysics);
      if (std::abs(eng.energies().total() - rest - 0.5 * v_r * v_r) > 1e-9) return int(kWrongPhysics);
      const double z = eng.snapshot().r[0].z;
      if (z < 0.5 - 1e-12 || z > 0.5 + 0.5 * v_r * v_r + 1e-12) return int(kWrongPhysics);
    }
    return r;
  }, 45.0);
}

// A layer of 200 grains with constant e = 0.1 (grains and plate), no TC, settling on a plate
// oscillating at Gamma = 0.5: the grains collapse onto each other (McNamara & Young), the engine
// stops with an inelastic-collapse pile-up within the first cycle.
TEST(EngineCollapse, InelasticLayerSettlingOnThePlate) {
  expect_outcome("layer e=0.1", kPileUp, [] {
    const std::int64_t n = 200;
    sim::Geometry geo = layer_box(6.0, 6.0);
    const auto drive = drive_from(0.5, 0.3, rest_depth(n, 6.0, 6.0));
    const auto s0 = sim::random_initial_state(geo, n, 3, 0.5, drive.amplitude());
    sim::Engine eng(geo, all(constant_e(0.1)), drive, s0);
    return drive_to_end(eng, 20.0 / drive.frequency(), 40, "layer e=0.1");
  }, 45.0);
}

// A frictional layer (beta0 = 0.35, mu = 0.5) with constant e = 0.1 on a static plate:
// friction does not prevent the collapse; the engine stops with an inelastic-collapse pile-up.
TEST(EngineCollapse, FrictionalInelasticLayerOnAStaticPlate) {
  expect_outcome("rough layer e=0.1", kPileUp, [] {
    const std::int64_t n = 200;
    sim::Geometry geo = layer_box(6.0, 6.0);
    const auto s0 = sim::random_initial_state(geo, n, 4, 0.5, 0.0);
    sim::Engine eng(geo, all(constant_e(0.1, 0.5, 0.35)), physics::Drive(0.0, 0.0), s0);
    return drive_to_end(eng, 40.0, 40, "rough layer e=0.1");
  }, 45.0);
}

// A free cooling gas with constant e = 0.1 (g = 0, periodic box): inelastic collapse in the bulk
// (no plate to rest on): the engine stops with an inelastic-collapse pile-up.
TEST(EngineCollapse, InelasticCollapseInAFreeCoolingGas) {
  expect_outcome("bulk e=0.1", kPileUp, [] {
    const std::int64_t n = 500;
    const auto geo = bulk_box(n, 0.3);
    const auto s0 = sim::random_initial_state(geo, n, 8, 1.0, 0.0);
    sim::Engine eng(geo, all(constant_e(0.1)), physics::Drive(0.0, 0.0), s0);
    return drive_to_end(eng, 200.0, 40, "bulk e=0.1");
  }, 45.0);
}

// A ball dropped on a static plate (Gamma = 0) with velocity-dependent e (Eq. 7): the bounce
// speeds decay only algebraically (v_n ~ n^{-4/3}) but the bounce times still accumulate; the
// ball comes to rest and keeps bouncing at kRestSpeed (it must not stop with a pile-up).
TEST(EngineCollapse, BallComingToRestOnAStaticPlateVelocityDependent) {
  expect_outcome("ball static Eq.7", kReachedEnd, [] {
    sim::Geometry geo = layer_box(4.0, 4.0);
    Material m = paper_material();
    m.mu = 0.0;
    Snapshot s;
    s.r = {{2.0, 2.0, 1.5}};
    s.v = {{0.0, 0.0, 0.0}};
    s.w = {{0.0, 0.0, 0.0}};
    sim::Engine eng(geo, all(m), physics::Drive(0.0, 0.0), s);
    int r = drive_to_end(eng, 40.0, 40, "ball static Eq.7");
    if (r != kReachedEnd) return r;
    // It came to rest: the engine keeps it bouncing at its least separation speed from the
    // plate, v_r = 1e-3 (kRestSpeed, engine.cpp), g / (2 v_r) = 500 plate events per time unit;
    // its energy above rest (from its state) is v_r^2 / 2 = 5e-7.
    const double v_r = 1e-3, rest = 0.5 * geo.sigma * geo.gravity;
    const double above = eng.energies().total() - rest;
    const double t_before = eng.time();
    const auto ev_before = eng.counters().events();
    eng.advance_to(t_before + 1.0);
    const auto& c = eng.counters();
    const double rate = static_cast<double>(c.events() - ev_before);
    const double above_end = eng.energies().total() - rest;
    std::fprintf(stderr, "[ball static Eq.7] energy above rest %.3e, %.3e a time unit later "
                 "(v_r^2/2 = %.3e), %.3g plate events per time unit at rest\n",
                 above, above_end, 0.5 * v_r * v_r, rate);
    if (std::abs(above - 0.5 * v_r * v_r) > 1e-9) r = kWrongPhysics;  // gained energy / sank
    if (std::abs(above_end - 0.5 * v_r * v_r) > 1e-9) r = kWrongPhysics;
    if (std::abs(rate - 0.5 / v_r) > 2.0) r = kWrongPhysics;
    return r;
  }, 45.0);
}

// The paper's frictional grains (Eq. 7, beta0 = 0.35, mu = 0.5) settling on a plate at
// Gamma = 0.5: a layer coming to rest (about 3.6 layers; it has settled after ~1 cycle).
// With every plate contact ending at >= 1e-3 sqrt(g sigma) (kRestSpeed, engine.cpp) the resting
// stack keeps running at ~1e4 collisions per grain per time unit (with 1e-6 the plate's bounces
// and then the stack's contacts piled up): 2 cycles take a few seconds, and must be reached.
// (A box side of a whole number of diameters, 5 sigma here, can let rigid rings form in a
// crystallised bed, test_engine_resting.cpp; these 2 cycles are too short for that.)
TEST(EngineCollapse, PaperLayerSettlingBelowGammaOne) {
  expect_outcome("paper layer Gamma=0.5", kReachedEnd, [] {
    const std::int64_t n = 100;
    sim::Geometry geo = layer_box(5.0, 5.0);
    const auto drive = drive_from(0.5, 0.3, rest_depth(n, 5.0, 5.0));
    const auto s0 = sim::random_initial_state(geo, n, 3, 0.5, drive.amplitude());
    sim::Engine eng(geo, all(paper_material()), drive, s0);
    return drive_to_end(eng, 2.0 / drive.frequency(), 200, "paper layer Gamma=0.5");
  }, 45.0);
}
