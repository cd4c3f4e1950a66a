// Grains at rest on the plate keep running physically; rigid rings and inelastic collapse are
// still reported.
//
// Reference (sigma = m = g = 1; the engine's least separation speed from the plate, kRestSpeed
// in src/sim/engine.cpp, is v_r = 1e-3):
//  * A ball on a plate oscillating with Gamma = A w^2 / g < 1 never leaves it once its bounces
//    have died (the plate never accelerates downwards faster than g). With Eq. (7) alone it
//    would make infinitely many ever smaller bounces in a finite time; with the floor every
//    contact ends at relative speed v_r, the ball then flies in the plate's frame under
//    g_eff(t) = g (1 - Gamma sin(phase)) >= g (1 - Gamma), so
//      - its gap to the plate stays below v_r^2 / (2 g (1 - Gamma)) (1e-6 at Gamma = 1/2),
//      - it bounces at the rate g_eff / (2 v_r), i.e. g / (2 v_r) = 500 per time unit averaged
//        over whole cycles (g_eff averages to g),
//      - every collision follows Eqs. (4)-(8), or leaves at exactly v_r when e vn < v_r, and the
//        energy of the states changes by the plate's work less those losses (collision_audit.hpp,
//        from the states alone); `dissipated` never decreases (the floor's work is injected).
//  * A bed of the paper's frictional grains (Eqs. 1-8, e0 = 0.7, beta0 = 0.35, mu = 0.5) at
//    Gamma = 1/2 settles and rests the same way: no pile-up, no overlap, every collision audited
//    as above, no grain leaves the bed, at a bounded collision rate.
//  * Rigid ring: in a periodic side of exactly n diameters (the paper's Ly = 10 sigma) a
//    close-packed row of n grains closes on itself with no free length. Hard spheres cannot
//    hold it: relative motion along the row, or a load on it, needs infinitely many collisions
//    whatever the restitution. The engine must stop with "pile up" and name the rings; the same
//    crystal in Ly = 10.05 (free length 0.05 per row) runs on.
//  * Inelastic collapse (constant e = 0.1, McNamara & Young) is still stopped with "pile up".
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "collision_audit.hpp"
#include "physics_helpers.hpp"

using namespace osc;
using namespace osc::phys_test;

namespace {

constexpr double kRestSpeed = 1e-3;  // src/sim/engine.cpp

double height_above_plate(const Snapshot& s, std::size_t i) { return s.r[i].z - 0.5 - s.plate_z; }

// Every collision from `make()`'s state to t_end audited from the states (collision_audit.hpp):
// the energy change of the states is the plate's work less Walton's losses (the floor's gains
// among them); returns how many plate collisions left at the floor speed.
std::size_t audit_resting(const std::function<sim::Engine()>& make, double t_end, double A, double f,
                          const char* name) {
  const auto a = audit_collisions(make, t_end, A, f);
  const double dE = a.E_end - a.E_start, predicted = a.work - a.loss_normal - a.loss_tangential;
  std::printf("[%s audit] pairs %zu  walls %zu (%zu at the floor speed)  dE %.6e  predicted %.6e  "
              "worst %.2e\n", name, a.pairs, a.walls, a.floored, dE, predicted, a.worst);
  EXPECT_NEAR(dE, predicted, 1e-9 * std::max(1.0, std::abs(a.work)));
  return a.floored;
}

// Three close-packed (hcp) layers of `rows` rows along y of 10 grains each, the rows spaced
// Ly / 10 along y, on the plate at its lowest point (drive phase -pi/2), with transverse jitter
// 1e-4 and random velocities 1e-3.
Snapshot hcp_bed(double Ly, int rows, const physics::Drive& drive) {
  Snapshot s;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> speed(0.0, 1e-3);
  std::uniform_real_distribution<double> jitter(-1e-4, 1e-4);
  const double dx = std::sqrt(3.0) / 2.0 + 1e-3, dz = std::sqrt(2.0 / 3.0) + 1e-3, sy = Ly / 10.0;
  for (int layer = 0; layer < 3; ++layer)
    for (int r = 0; r < rows; ++r)
      for (int k = 0; k < 10; ++k) {
        const double x = 1.0 + r * dx + (layer % 2) * dx / 3.0;
        const double y = std::fmod((0.5 * (r % 2) + k + 0.5 * (layer % 2) + 0.25) * sy, Ly);
        s.r.push_back({x + jitter(rng), y, drive.z(0.0) + 0.5 + layer * dz + 1e-4 + jitter(rng)});
        s.v.push_back({speed(rng), speed(rng), speed(rng)});
        s.w.push_back({0.0, 0.0, 0.0});
      }
  return s;
}

}  // namespace

// A ball dropped onto a plate at Gamma = 0.5 (Eq. 7, frictionless): its bounces die within 12
// cycles; then it rests on the plate for 10 cycles, within the floor's bounce height, at the
// rate g / (2 v_r).
TEST(EngineResting, BallRestsOnAPlateBelowGammaOne) {
  sim::Geometry geo = layer_box(4.0, 4.0);
  Material m = paper_material();
  m.mu = 0.0;
  m.beta0 = -1.0;
  const double Gamma = 0.5, f = 0.5, w = 2.0 * kPi * f, T = 1.0 / f;
  Snapshot s;
  s.r = {{2.0, 2.0, 1.5}};
  s.v = {{0.0, 0.0, 0.0}};
  s.w = {{0.0, 0.0, 0.0}};
  sim::Engine eng(geo, all(m), physics::Drive(Gamma / (w * w), f), s);
  const double t0 = 15.0 * T;
  ASSERT_NO_THROW(eng.advance_to(t0));  // the bounces die
  eng.synchronize();
  const auto plate_before = eng.counters().plate;
  double max_gap = 0.0, min_dissipated_step = 0.0, last_dissipated = eng.counters().dissipated;
  const int samples = 2000;
  for (int k = 1; k <= samples; ++k) {
    ASSERT_NO_THROW(eng.advance_to(t0 + 10.0 * T * k / samples)) << "sample " << k;
    const Snapshot now = eng.snapshot();
    max_gap = std::max(max_gap, height_above_plate(now, 0));
    ASSERT_GE(height_above_plate(now, 0), -1e-9) << "the ball sank into the plate at t = " << eng.time();
    min_dissipated_step = std::min(min_dissipated_step, eng.counters().dissipated - last_dissipated);
    last_dissipated = eng.counters().dissipated;
  }
  const double rate = static_cast<double>(eng.counters().plate - plate_before) / (10.0 * T);
  std::printf("[ball at rest] max gap %.3e (bound %.3e), %.1f plate collisions per time unit "
              "(g / 2 v_r = %.1f), injected %.3e\n",
              max_gap, kRestSpeed * kRestSpeed / (2.0 * (1.0 - Gamma)), rate, 0.5 / kRestSpeed,
              eng.counters().injected);
  EXPECT_LE(max_gap, kRestSpeed * kRestSpeed / (2.0 * (1.0 - Gamma)) * (1.0 + 1e-6) + 1e-12);
  EXPECT_NEAR(rate, 0.5 / kRestSpeed, 0.01 * 0.5 / kRestSpeed);
  // The whole trajectory up to 2 cycles of rest, collision by collision.
  const std::size_t floored = audit_resting(
      [&] { return sim::Engine(geo, all(m), physics::Drive(Gamma / (w * w), f), s); }, t0 + 2.0 * T,
      Gamma / (w * w), f, "ball at rest");
  EXPECT_GE(floored, 1000u);  // resting: the floor speed ends most contacts
  EXPECT_GE(min_dissipated_step, -1e-15);  // the floor's work is injected, not a negative loss
  EXPECT_TRUE(eng.find_overlaps(1e-9).empty());
  EXPECT_LT(eng.worst_collision_overlap().depth, 1e-9);
}

// A bed of 36 of the paper's frictional grains (about 1.5 layers) in a 4.3 x 4.3 periodic box,
// dropped as a gas, settles on a plate at Gamma = 0.5 within 3 cycles and rests there for 4.
TEST(EngineResting, FrictionalBedRestsOnAPlateBelowGammaOne) {
  const std::int64_t n = 36;
  const double L = 4.3;  // not a whole number of diameters: no rigid rings
  sim::Geometry geo = layer_box(L, L);
  const auto drive = drive_from(0.5, 0.3, rest_depth(n, L, L));
  const double T = 1.0 / drive.frequency();
  const auto s0 = sim::random_initial_state(geo, n, 3, 0.5, drive.amplitude());
  sim::Engine eng(geo, all(paper_material()), drive, s0);
  const auto wall0 = std::chrono::steady_clock::now();
  const double t0 = 4.0 * T;
  ASSERT_NO_THROW(eng.advance_to(t0));  // settling
  eng.synchronize();
  double top0 = 0.0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i)
    top0 = std::max(top0, height_above_plate(eng.snapshot(), i));
  const auto c0 = eng.counters();
  double top = 0.0, max_speed = 0.0, last_dissipated = c0.dissipated, min_dissipated_step = 0.0;
  for (int k = 1; k <= 80; ++k) {
    ASSERT_NO_THROW(eng.advance_to(t0 + 4.0 * T * k / 80)) << "step " << k;
    eng.synchronize();
    const Snapshot s = eng.snapshot();
    for (std::size_t i = 0; i < s.r.size(); ++i) {
      top = std::max(top, height_above_plate(s, i));
      max_speed = std::max(max_speed, norm(s.v[i] - Vec3{0.0, 0.0, s.plate_v}));
    }
    ASSERT_TRUE(eng.find_overlaps(1e-9).empty()) << "overlap at t = " << eng.time();
    min_dissipated_step = std::min(min_dissipated_step, eng.counters().dissipated - last_dissipated);
    last_dissipated = eng.counters().dissipated;
  }
  const double per_grain_time = static_cast<double>(eng.counters().collisions() - c0.collisions()) / n / (4.0 * T);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  std::printf("[bed at rest] top grain %.4f -> %.4f above the plate, max speed in the plate's frame "
              "%.2e, %.0f collisions per grain per time unit (injected %.3e), %.1f s\n",
              top0, top, max_speed, per_grain_time, eng.counters().injected, wall);
  EXPECT_LT(top, top0 + 0.05);     // nothing flies off the bed ...
  EXPECT_LT(max_speed, 1e-2);      // ... which rattles at a few times the floor speed
  EXPECT_LT(per_grain_time, 1e4);  // well below the pile-up threshold (1e5)
  // The first two cycles (the gas lands and comes to rest), collision by collision.
  const std::size_t floored = audit_resting(
      [&] { return sim::Engine(geo, all(paper_material()), drive, s0); }, 2.0 * T, drive.amplitude(),
      drive.frequency(), "bed landing");
  EXPECT_GE(floored, 5000u);  // at rest, most plate contacts end at the floor speed
  EXPECT_GE(min_dissipated_step, -1e-12);
  EXPECT_LT(eng.worst_collision_overlap().depth, 1e-9);
}

// A close-packed crystal (3 hcp layers of 8 rows along y) resting on a plate at Gamma = 1.5,
// frictionless grains. In Ly = 10 its rows are rigid rings: the engine stops at once with a
// pile-up that names them. In Ly = 10.05 the same crystal runs for 3 cycles.
TEST(EngineResting, RigidRingsInACommensurateBoxAreReported) {
  Material m = paper_material();
  m.mu = 0.0;
  m.beta0 = -1.0;
  const double f = 0.15, w = 2.0 * kPi * f;
  const physics::Drive drive(1.5 / (w * w), f, 0.0, -0.5 * kPi);  // starts at the lowest point
  {
    sim::Geometry geo = layer_box(12.0, 10.0);
    sim::Engine eng(geo, all(m), drive, hcp_bed(10.0, 8, drive));
    std::string what;
    try {
      eng.advance_to(1.0 / f);
    } catch (const sim::SimulationError& e) {
      what = e.what();
    }
    std::printf("[Ly = 10] t = %.4f: %s\n", eng.time(), what.c_str());
    EXPECT_NE(what.find("pile up"), std::string::npos) << what;
    EXPECT_NE(what.find("rigid ring"), std::string::npos) << what;
    EXPECT_NE(what.find("along y"), std::string::npos) << what;
    EXPECT_NE(what.find("system.Ly = 10.05"), std::string::npos) << what;
  }
  {
    sim::Geometry geo = layer_box(12.0, 10.05);
    sim::Engine eng(geo, all(m), drive, hcp_bed(10.05, 8, drive));
    EXPECT_NO_THROW(eng.advance_to(3.0 / f));
    eng.synchronize();
    std::printf("[Ly = 10.05] %.0f collisions per grain per cycle\n",
                static_cast<double>(eng.counters().collisions()) / eng.size() / 3.0);
    EXPECT_TRUE(eng.find_overlaps(1e-9).empty());
  }
}

// Inelastic collapse is still caught: a free cooling gas with constant e = 0.1 (no gravity, no
// plate) piles up its collisions at one instant.
TEST(EngineResting, InelasticCollapseIsStillReported) {
  const std::int64_t n = 500;
  const auto geo = bulk_box(n, 0.3);
  sim::Engine eng(geo, all(constant_e(0.1)), physics::Drive(0.0, 0.0),
                  sim::random_initial_state(geo, n, 8, 1.0, 0.0));
  std::string what;
  try {
    eng.advance_to(200.0);
  } catch (const sim::SimulationError& e) {
    what = e.what();
  }
  std::printf("[collapse] t = %.4f: %.200s\n", eng.time(), what.c_str());
  EXPECT_LT(eng.time(), 200.0);
  EXPECT_NE(what.find("pile up"), std::string::npos) << what;
  EXPECT_NE(what.find("Inelastic collapse"), std::string::npos) << what;
}
