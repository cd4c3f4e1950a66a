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
//  * The engine (engine.hpp) must then either keep going (simulated time advances to the
//    requested end) or stop with osc::sim::SimulationError whose message contains "pile up".
//    Anything else (another exception, a grain sinking into the plate, or no progress within
//    a generous wall-time limit) fails.
// Each scenario runs in a forked child bounded in simulated time and in wall time, so a hang
// fails the test instead of blocking the suite.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "physics_helpers.hpp"

using namespace osc;
using namespace osc::phys_test;

namespace {

enum Verdict : int {
  kReachedEnd = 0,       // time advanced to the end, no overlaps
  kPileUp = 1,           // SimulationError mentioning "pile up"
  kOtherSimError = 2,    // SimulationError without "pile up"
  kOtherException = 3,   // any other exception
  kOverlap = 4,          // continued, but grains overlap (sank into the plate or each other)
};

const char* verdict_name(int v) {
  switch (v) {
    case kReachedEnd: return "reached the end time";
    case kPileUp: return "SimulationError (pile up)";
    case kOtherSimError: return "SimulationError without 'pile up'";
    case kOtherException: return "another exception";
    case kOverlap: return "overlaps";
    case -1: return "HANG (killed after the wall-time limit)";
    case -2: return "crashed (signal)";
    default: return "?";
  }
}

// Advances to t_end in steps, synchronising and checking overlaps at each step.
int drive_to_end(sim::Engine& eng, double t_end, int steps, const char* name) {
  try {
    for (int k = 1; k <= steps; ++k) {
      eng.advance_to(t_end * k / steps);
      eng.synchronize();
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
    return std::strstr(e.what(), "pile up") ? kPileUp : kOtherSimError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "[%s] %s at t = %.9g after %llu events: %s\n", name,
                 typeid(e).name(), eng.time(),
                 static_cast<unsigned long long>(eng.counters().events()), e.what());
    return kOtherException;
  }
}

void expect_no_hang(const char* name, const std::function<int()>& scenario, double wall_limit) {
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
  EXPECT_TRUE(v == kReachedEnd || v == kPileUp) << name << ": " << verdict_name(v);
}

}  // namespace

// A ball dropped on a plate oscillating at Gamma = 0.5 (< 1), velocity-dependent e (Eq. 7,
// e0 = 0.7, mu = 0): it chatters down onto the plate.
TEST(EngineCollapse, BallComingToRestOnAPlateBelowGammaOne) {
  expect_no_hang("ball Gamma=0.5", [] {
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
    return drive_to_end(eng, 40.0 / f, 40, "ball Gamma=0.5");
  }, 90.0);
}

// The same with a constant e = 0.7: collapse onto the plate in finite time, geometrically fast.
TEST(EngineCollapse, BallOnAStaticPlateWithConstantRestitution) {
  expect_no_hang("ball static e=0.7", [] {
    sim::Geometry geo = layer_box(4.0, 4.0);
    Snapshot s;
    s.r = {{2.0, 2.0, 1.5}};
    s.v = {{0.0, 0.0, 0.0}};
    s.w = {{0.0, 0.0, 0.0}};
    sim::Engine eng(geo, all(constant_e(0.7)), physics::Drive(0.0, 0.0), s);
    return drive_to_end(eng, 20.0, 20, "ball static e=0.7");
  }, 90.0);
}

// A layer of 200 grains with constant e = 0.1 (grains and plate), no TC, settling on a plate
// oscillating at Gamma = 0.5.
TEST(EngineCollapse, InelasticLayerSettlingOnThePlate) {
  expect_no_hang("layer e=0.1", [] {
    const std::int64_t n = 200;
    sim::Geometry geo = layer_box(6.0, 6.0);
    const auto drive = drive_from(0.5, 0.3, rest_depth(n, 6.0, 6.0));
    const auto s0 = sim::random_initial_state(geo, n, 3, 0.5, drive.amplitude());
    sim::Engine eng(geo, all(constant_e(0.1)), drive, s0);
    return drive_to_end(eng, 20.0 / drive.frequency(), 40, "layer e=0.1");
  }, 90.0);
}

// A frictional layer (beta0 = 0.35, mu = 0.5) with constant e = 0.1 on a static plate.
TEST(EngineCollapse, FrictionalInelasticLayerOnAStaticPlate) {
  expect_no_hang("rough layer e=0.1", [] {
    const std::int64_t n = 200;
    sim::Geometry geo = layer_box(6.0, 6.0);
    const auto s0 = sim::random_initial_state(geo, n, 4, 0.5, 0.0);
    sim::Engine eng(geo, all(constant_e(0.1, 0.5, 0.35)), physics::Drive(0.0, 0.0), s0);
    return drive_to_end(eng, 40.0, 40, "rough layer e=0.1");
  }, 90.0);
}

// A free cooling gas with constant e = 0.1 (g = 0, periodic box): inelastic collapse in the bulk.
TEST(EngineCollapse, InelasticCollapseInAFreeCoolingGas) {
  expect_no_hang("bulk e=0.1", [] {
    const std::int64_t n = 500;
    const auto geo = bulk_box(n, 0.3);
    const auto s0 = sim::random_initial_state(geo, n, 8, 1.0, 0.0);
    sim::Engine eng(geo, all(constant_e(0.1)), physics::Drive(0.0, 0.0), s0);
    return drive_to_end(eng, 200.0, 40, "bulk e=0.1");
  }, 90.0);
}
