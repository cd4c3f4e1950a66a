// A single ball on the oscillating plate: the engine against an independent implementation of
// the exact (not high-bounce) bouncing-ball map, written here.
//
// Reference (sigma = m = g = 1, ball radius 1/2, plate z_p(t) = A sin(w t), lid at h + z_p(t)):
//   Between impacts the ball flies freely: z(t0 + tau) = z0 + v tau - tau^2/2.
//   The next plate impact is the first root tau > 0 of
//       z0 + v tau - tau^2/2 - 1/2 = A sin(w (t0 + tau))
//   (and, with a lid, of h + A sin(w (t0 + tau)) - z0 - v tau + tau^2/2 - 1/2 = 0), found here by
//   a fine forward scan for the first sign change followed by bisection to machine precision.
//   At impact, with u = v - g tau the ball's and V = A w cos(w (t0 + tau)) the wall's velocity,
//   the post-impact velocity is  v' = V - e (u - V)  (normal restitution in the wall's frame,
//   e from the constant law or Eq. (7) of the paper with vn = |u - V|). The wall does work
//   J V (J = v' - u) and the wall's frame loses (1 - e^2) (u - V)^2 / 2: the engine's
//   injected / dissipated books and the energy of its states must follow these sums.
//   Period-1 orbit (one impact per drive period T = 1/f, flight time T): v' = g T / 2 and the
//   impact phase phi* solves  Gamma cos(phi*) = pi (1 - e) / (1 + e).
//   Static plate (A = 0), velocity-dependent e: impact speeds follow v_{n+1} = e(v_n) v_n and
//   impact times t_{n+1} = t_n + 2 v_{n+1} / g.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <vector>

#include "physics_helpers.hpp"

using namespace osc;
using namespace osc::phys_test;
using events::EventKind;

namespace {

struct Impact {
  EventKind kind;  // Plate or Lid
  double t;        // impact time
  double v;        // ball velocity just after the impact
  double work;     // the wall's work J V, J = v - u the impulse (m = 1), V the wall's velocity
  double loss;     // (1 - e^2) (u - V)^2 / 2: the kinetic energy lost in the wall's frame
};

// Eq. (7), written independently of physics/walton.cpp.
double restitution(const Material& m, double vn) {
  if (m.law == RestitutionLaw::Constant) return m.e0;
  return std::max(m.e0, 1.0 - (1.0 - m.e0) * std::pow(std::abs(vn), 0.75));
}

// The exact bouncing-ball map: `count` impacts starting from (t0, z0, v0).
std::vector<Impact> reference_map(double A, double f, std::optional<double> lid, const Material& m,
                                  double t0, double z0, double v0, int count) {
  const double w = 2.0 * kPi * f;
  std::vector<Impact> out;
  double t = t0, z = z0, v = v0;
  for (int k = 0; k < count; ++k) {
    auto gap_plate = [&](double tau) {
      return z + v * tau - 0.5 * tau * tau - 0.5 - A * std::sin(w * (t + tau));
    };
    auto gap_lid = [&](double tau) {
      return *lid + A * std::sin(w * (t + tau)) - (z + v * tau - 0.5 * tau * tau) - 0.5;
    };
    auto closed = [&](double tau) {
      return gap_plate(tau) <= 0.0 || (lid && gap_lid(tau) <= 0.0);
    };
    const double h = 1e-4;
    double tau = h;
    int steps = 0;
    while (!closed(tau)) {
      tau += h;
      if (++steps > 100'000'000) throw std::runtime_error("reference map: no impact found");
    }
    const bool plate = gap_plate(tau) <= 0.0 && (!lid || gap_lid(tau) > 0.0 ||
                                                 gap_plate(tau) < gap_lid(tau));
    const std::function<double(double)> gap =
        plate ? std::function<double(double)>(gap_plate) : std::function<double(double)>(gap_lid);
    double a = tau - h, b = tau;  // gap(a) > 0 >= gap(b)
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (a + b);
      if (mid <= a || mid >= b) break;
      (gap(mid) > 0.0 ? a : b) = mid;
    }
    tau = b;
    const double u = v - tau, V = A * w * std::cos(w * (t + tau));
    const double e = restitution(m, u - V);
    z += v * tau - 0.5 * tau * tau;
    t += tau;
    v = V - e * (u - V);
    out.push_back({plate ? EventKind::Plate : EventKind::Lid, t, v, (v - u) * V,
                   0.5 * (1.0 - e * e) * (u - V) * (u - V)});
  }
  return out;
}

Snapshot one_ball(double t, double z, double v) {
  Snapshot s;
  s.time = t;
  s.r = {{2.0, 2.0, z}};
  s.v = {{0.0, 0.0, v}};
  s.w = {{0.0, 0.0, 0.0}};
  return s;
}

struct Comparison {
  double max_dt = 0.0, max_dv = 0.0;
  int compared = 0;
};

// Runs the engine impact by impact (stopping halfway between reference impacts) and compares.
Comparison compare_with_engine(double A, double f, std::optional<double> lid, const Material& m,
                               double t0, double z0, double v0, const std::vector<Impact>& ref) {
  sim::Geometry geo = layer_box(4.0, 4.0);
  if (lid) geo.lid = *lid;
  sim::Materials mats = all(m);
  sim::Engine eng(geo, mats, physics::Drive(A, f), one_ball(t0, z0, v0));
  std::vector<sim::Engine::Executed> log;
  eng.record_events(&log);
  const double E0 = eng.energies().total();
  double work = 0.0, loss = 0.0;
  Comparison c;
  for (std::size_t k = 0; k + 1 < ref.size(); ++k) {
    eng.advance_to(0.5 * (ref[k].t + ref[k + 1].t));
    const auto hits = collisions_only(log);
    EXPECT_EQ(hits.size(), k + 1) << "impact " << k << " at t = " << ref[k].t;
    if (hits.size() != k + 1) break;
    const auto& h = hits.back();
    EXPECT_EQ(h.kind, ref[k].kind) << "impact " << k;
    const Snapshot s = eng.snapshot();
    const double v_after = s.v[0].z + geo.gravity * (eng.time() - h.time);
    c.max_dt = std::max(c.max_dt, std::abs(h.time - ref[k].t));
    c.max_dv = std::max(c.max_dv, std::abs(v_after - ref[k].v));
    ++c.compared;
    // Smooth plate: no horizontal motion, no spin.
    EXPECT_EQ(s.v[0].x, 0.0);
    EXPECT_EQ(s.v[0].y, 0.0);
    EXPECT_EQ(norm(s.w[0]), 0.0);
    // The engine's books against the map's work and losses, and the energy of its states.
    work += ref[k].work;
    loss += ref[k].loss;
    const auto& cnt = eng.counters();
    EXPECT_NEAR(cnt.injected, work, 1e-9 * std::max(1.0, work)) << "impact " << k;
    EXPECT_NEAR(cnt.dissipated, loss, 1e-9 * std::max(1.0, loss)) << "impact " << k;
    EXPECT_NEAR(eng.energies().total() - E0, work - loss, 1e-9 * std::max(1.0, work)) << "impact " << k;
  }
  EXPECT_TRUE(eng.find_overlaps(1e-9).empty());
  EXPECT_LT(eng.worst_collision_overlap().depth, 1e-9);
  return c;
}

}  // namespace

// Gamma = 1.05, f = 0.5 (T = 2), e = 0.8: the period-1 orbit is stable. Start 5% off it in
// velocity; the engine follows the exact map impact by impact and settles on the orbit.
TEST(EngineBouncingBall, PeriodOneOrbitOnTheOscillatingPlate) {
  const double Gamma = 1.05, f = 0.5, e = 0.8, w = 2.0 * kPi * f, A = Gamma / (w * w), T = 1.0 / f;
  const Material m = constant_e(e);
  const double phi = std::acos(kPi * (1.0 - e) / (1.0 + e) / Gamma);  // the fixed point
  const double t0 = phi / w, z0 = 0.5 + A * std::sin(phi), v0 = 1.05 * (0.5 * T);
  const auto ref = reference_map(A, f, std::nullopt, m, t0, z0, v0, 151);
  const auto c = compare_with_engine(A, f, std::nullopt, m, t0, z0, v0, ref);
  // The reference itself converged to the analytic period-1 orbit.
  const double last_flight = ref.back().t - ref[ref.size() - 2].t;
  const double last_phase = std::remainder(w * ref.back().t, 2.0 * kPi);
  std::printf("[period-1] %d impacts  max |dt| %.3e  max |dv| %.3e  last flight %.9f (T = %g)  "
              "impact phase %.9f (phi* = %.9f)  v' %.9f (gT/2 = %g)\n",
              c.compared, c.max_dt, c.max_dv, last_flight, T, last_phase, phi, ref.back().v,
              0.5 * T);
  EXPECT_EQ(c.compared, 150);
  EXPECT_LT(c.max_dt, 1e-9);
  EXPECT_LT(c.max_dv, 1e-9);
  EXPECT_NEAR(last_flight, T, 1e-6);
  EXPECT_NEAR(last_phase, phi, 1e-6);
  EXPECT_NEAR(ref.back().v, 0.5 * T, 1e-6);
}

// Same plate, ball dropped from rest at z = 2: a long transient onto a period-3 attractor.
TEST(EngineBouncingBall, DroppedBallTransientMatchesTheExactMap) {
  const double Gamma = 1.05, f = 0.5, w = 2.0 * kPi * f, A = Gamma / (w * w);
  const Material m = constant_e(0.8);
  const auto ref = reference_map(A, f, std::nullopt, m, 0.0, 2.0, 0.0, 151);
  const auto c = compare_with_engine(A, f, std::nullopt, m, 0.0, 2.0, 0.0, ref);
  std::printf("[dropped] %d impacts  max |dt| %.3e  max |dv| %.3e\n", c.compared, c.max_dt,
              c.max_dv);
  EXPECT_EQ(c.compared, 150);
  EXPECT_LT(c.max_dt, 1e-9);
  EXPECT_LT(c.max_dv, 1e-9);
}

// Static plate (A = 0), velocity-dependent e (Eq. 7, e0 = 0.7): v_{n+1} = e(v_n) v_n exactly,
// t_{n+1} = t_n + 2 v_{n+1}. Dropped from z = 2.5 (first impact speed 2).
TEST(EngineBouncingBall, StaticPlateVelocityDependentRestitution) {
  Material m = paper_material();
  m.mu = 0.0;
  const double z0 = 2.5, g = 1.0;
  sim::Geometry geo = layer_box(4.0, 4.0);
  sim::Engine eng(geo, all(m), physics::Drive(0.0, 0.0), one_ball(0.0, z0, 0.0));
  std::vector<sim::Engine::Executed> log;
  eng.record_events(&log);
  // Analytic sequence.
  std::vector<double> t_ref, v_ref;  // impact times, post-impact speeds
  double t = std::sqrt(2.0 * (z0 - 0.5) / g), v = std::sqrt(2.0 * g * (z0 - 0.5));
  for (int n = 0; n < 120; ++n) {
    const double e = restitution(m, v);
    v *= e;
    t_ref.push_back(t);
    v_ref.push_back(v);
    t += 2.0 * v / g;
  }
  double max_dt = 0.0, max_dv_rel = 0.0;
  for (std::size_t k = 0; k + 1 < t_ref.size(); ++k) {
    eng.advance_to(0.5 * (t_ref[k] + t_ref[k + 1]));
    const auto hits = collisions_only(log);
    ASSERT_EQ(hits.size(), k + 1) << "impact " << k;
    ASSERT_EQ(hits.back().kind, EventKind::Plate);
    const double v_after = eng.snapshot().v[0].z + g * (eng.time() - hits.back().time);
    max_dt = std::max(max_dt, std::abs(hits.back().time - t_ref[k]));
    max_dv_rel = std::max(max_dv_rel, std::abs(v_after / v_ref[k] - 1.0));
  }
  std::printf("[static plate] %zu impacts  v from %.4f to %.4g  e from %.4f to %.6f  max |dt| "
              "%.3e  max |dv|/v %.3e\n",
              t_ref.size() - 1, v_ref.front(), v_ref[t_ref.size() - 2], restitution(m, 2.0),
              restitution(m, v_ref[t_ref.size() - 3]), max_dt, max_dv_rel);
  EXPECT_LT(max_dt, 1e-10);
  EXPECT_LT(max_dv_rel, 1e-10);
  EXPECT_EQ(eng.counters().injected, 0.0);  // a static plate does no work
}

// Plate and lid both oscillating (Gamma = 2, f = 0.5, lid 3 sigma above the plate's mid
// position, e = 0.8): the ball alternates lid and plate impacts on a regular orbit.
TEST(EngineBouncingBall, BallBetweenOscillatingPlateAndLid) {
  const double Gamma = 2.0, f = 0.5, w = 2.0 * kPi * f, A = Gamma / (w * w);
  const Material m = constant_e(0.8);
  const double lid = 3.0;
  const auto ref = reference_map(A, f, lid, m, 0.0, 1.5, 2.0, 121);
  int lids = 0;
  for (const auto& r : ref) lids += r.kind == EventKind::Lid;
  const auto c = compare_with_engine(A, f, lid, m, 0.0, 1.5, 2.0, ref);
  std::printf("[lid] %d impacts (%d on the lid)  max |dt| %.3e  max |dv| %.3e\n", c.compared,
              lids, c.max_dt, c.max_dv);
  EXPECT_GE(lids, 40);
  EXPECT_EQ(c.compared, 120);
  EXPECT_LT(c.max_dt, 1e-9);
  EXPECT_LT(c.max_dv, 1e-9);
}

// Static plate and lid with velocity-dependent e: ball thrown up hits the lid first.
TEST(EngineBouncingBall, StaticLidAndPlateVelocityDependent) {
  Material m = paper_material();
  m.mu = 0.0;
  const double lid = 2.5;
  const auto ref = reference_map(0.0, 0.0, lid, m, 0.0, 1.0, 3.0, 41);
  ASSERT_EQ(ref.front().kind, EventKind::Lid);
  const auto c = compare_with_engine(0.0, 0.0, lid, m, 0.0, 1.0, 3.0, ref);
  int lids = 0;
  for (const auto& r : ref) lids += r.kind == EventKind::Lid;
  std::printf("[static lid] %d impacts (%d on the lid)  max |dt| %.3e  max |dv| %.3e\n",
              c.compared, lids, c.max_dt, c.max_dv);
  EXPECT_GE(lids, 2);
  EXPECT_EQ(c.compared, 40);
  EXPECT_LT(c.max_dt, 1e-10);
  EXPECT_LT(c.max_dv, 1e-10);
}

// Drive changes. A ball released at rest at t = 0 with its centre at z0 = 0.78 (in the lowest
// cell layer, so its pending event is the plate contact) above a plate oscillating with A = 0.2,
// f = 0.5; at once (t = 0, phase 0, so the plate does not jump) the drive is changed to a still
// plate, A = 0. From then on the plate is at z = 0: the ball must land at
// t = sqrt(2 (z0 - 1/2)) = sqrt(0.56) with speed sqrt(0.56), and bounce with e sqrt(0.56).
//
// set_drive synchronizes (engine.hpp): every pending plate/lid event is predicted again for the
// new motion, so the ball meets the still plate at t = sqrt(0.56), not a phantom plate at the
// old plate's position (z_p = 0.2 sin(pi t) > 0 at t < 1), which it would hit too early.
TEST(EngineBouncingBall, SetDriveTakesEffectForPendingPlateEvents) {
  sim::Geometry geo = layer_box(4.0, 4.0);
  const Material m = constant_e(0.8);
  const double z0 = 0.78, t_land = std::sqrt(2.0 * (z0 - 0.5));
  sim::Engine eng(geo, all(m), physics::Drive(0.2, 0.5), one_ball(0.0, z0, 0.0));
  std::vector<sim::Engine::Executed> log;
  eng.record_events(&log);
  eng.set_drive(0.0, 0.5);
  eng.advance_to(t_land + 0.5);
  const auto hits = collisions_only(log);
  ASSERT_GE(hits.size(), 1u);
  const double t_hit = hits[0].time;
  std::printf("[set_drive] first impact at t = %.9f (expected %.9f); %zu impacts by t = %.3f\n",
              t_hit, t_land, hits.size(), eng.time());
  EXPECT_NEAR(t_hit, t_land, 1e-9);
  ASSERT_EQ(hits.size(), 1u);
  const double v_after = eng.snapshot().v[0].z + (eng.time() - t_hit);
  EXPECT_NEAR(v_after, 0.8 * t_land, 1e-9);  // impact speed g t_land = t_land
}

// Rebasing the drive's reference time at every cycle boundary (what long runs do) leaves the
// motion unchanged: same impacts as the exact map, as in the period-1 test.
TEST(EngineBouncingBall, RebasingTheDriveAtCycleBoundariesKeepsTheMotion) {
  const double Gamma = 1.05, f = 0.5, w = 2.0 * kPi * f, A = Gamma / (w * w);
  const Material m = constant_e(0.8);
  const auto ref = reference_map(A, f, std::nullopt, m, 0.0, 2.0, 0.0, 61);
  sim::Geometry geo = layer_box(4.0, 4.0);
  sim::Engine eng(geo, all(m), physics::Drive(A, f), one_ball(0.0, 2.0, 0.0));
  std::vector<sim::Engine::Executed> log;
  eng.record_events(&log);
  const double T = 1.0 / f;
  for (int c = 1; c * T < ref.back().t - 0.5 * T; ++c) {
    eng.advance_to(c * T);
    eng.rebase_drive(0.0);
    if (c % 3 == 0) eng.synchronize();
  }
  const auto hits = collisions_only(log);
  ASSERT_GE(hits.size(), 50u);
  double max_dt = 0.0;
  for (std::size_t k = 0; k < hits.size(); ++k) max_dt = std::max(max_dt, std::abs(hits[k].time - ref[k].t));
  std::printf("[rebase] %zu impacts  max |dt| %.3e\n", hits.size(), max_dt);
  EXPECT_LT(max_dt, 1e-9);
}
