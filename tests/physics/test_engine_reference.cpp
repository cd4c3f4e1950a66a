// The engine against an independent reference EDMD (tests/physics/reference_engine.hpp: O(N^2),
// global clock, contact times by scan and bisection, the collision rule solved from the
// constraints of the paper's Eqs. (1)-(8); no code shared with src/ but the Walton parameters).
//
// Reference checked: for a small frictional layer (24 grains) between a plate and a lid that
// oscillate (Gamma = 3), with rigid sidewalls in x, periodic in y, Eq. (7) restitution and
// Coulomb friction (Eq. 8) with different grain, plate and sidewall parameters, both engines
// must execute
//   * the same collisions: the same kind (pair, plate, lid, sidewall) of the same grains at the
//     same times (to 1e-9), no collision missing on either side (the engine's extra records are
//     its stale predictions, executed as no-ops: their number must equal Counters::stale), and
//     the engine's per-kind counters must equal the reference's counts;
//   * the same states: positions, velocities and spins of every grain at the end of each segment
//     (to 1e-8).
// The dynamics is chaotic: rounding differences (~1e-16) grow by a factor of order one per
// collision, so the comparison runs in short segments (~20 collisions), the reference restarted
// from the engine's snapshot at each; the engine itself runs without interruption. Physics, not
// bit patterns, is compared: the engine may order events differently at rounding level.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "physics_helpers.hpp"
#include "reference_engine.hpp"

using namespace osc;
using namespace osc::phys_test;
using events::EventKind;

namespace {

ref::V3 to_ref(const Vec3& a) { return {a.x, a.y, a.z}; }

struct Rec {
  ref::Kind kind;
  int a, b;
  double t;
  bool matched = false;
};

Rec from_engine(const sim::Engine::Executed& e) {
  ref::Kind k = ref::Kind::Pair;
  switch (e.kind) {
    case EventKind::Plate: k = ref::Kind::Plate; break;
    case EventKind::Lid: k = ref::Kind::Lid; break;
    case EventKind::Sidewall: k = ref::Kind::Wall; break;
    default: break;
  }
  return {k, std::min(e.i, k == ref::Kind::Pair ? e.j : e.i),
          k == ref::Kind::Pair ? std::max(e.i, e.j) : -1, e.time};
}

}  // namespace

TEST(EngineReference, SmallDrivenLayerWithWallsAndLidMatchesTheReferenceEngine) {
  const std::int64_t n = 24;
  sim::Geometry geo = layer_box(4.5, 4.5);
  geo.walls_x = true;
  geo.lid = 3.2;
  const double f = 0.5, w = 2.0 * kPi * f, A = 3.0 / (w * w);  // Gamma = 3
  Material grains = paper_material();                          // e0 0.7, beta0 0.35, mu 0.5
  Material plate = paper_material();
  plate.e0 = 0.8, plate.beta0 = 0.2, plate.mu = 0.3;
  Material walls = paper_material();
  walls.e0 = 0.6, walls.beta0 = 0.0, walls.mu = 0.4, walls.law = RestitutionLaw::Constant;
  const physics::Drive drive(A, f);
  const auto s0 = sim::random_initial_state(geo, n, 17, 1.0, A);
  sim::Engine eng(geo, {grains, plate, walls}, drive, s0);
  std::vector<sim::Engine::Executed> log;
  eng.record_events(&log);

  ref::Box box;
  box.Lx = geo.Lx, box.Ly = geo.Ly, box.walls_x = true, box.walls_y = false, box.lid = geo.lid;
  box.sigma = geo.sigma, box.K = geo.K, box.g = geo.gravity, box.A = A, box.f = f, box.phi0 = 0;

  const double segment = 0.04;
  int counts[4] = {0, 0, 0, 0};
  std::size_t compared = 0, extra = 0;
  double max_dt = 0.0, max_dr = 0.0, max_dv = 0.0, max_dw = 0.0;
  ref::Stats stats;
  double t = 0.0;
  while (compared < 600) {
    ASSERT_LT(t, 200.0) << "too few collisions";
    const Snapshot s = eng.snapshot();
    ref::State st;
    st.t = s.time;
    for (std::int64_t k = 0; k < n; ++k) {
      st.r.push_back(to_ref(s.r[k]));
      st.v.push_back(to_ref(s.v[k]));
      st.w.push_back(to_ref(s.w[k]));
    }
    const auto c0 = eng.counters();
    const std::size_t first = log.size();
    t += segment;
    eng.advance_to(t);
    ref::Reference reference(box, grains, plate, walls, st);
    reference.run_to(t);

    // The events: every reference collision must be one of the engine's.
    std::vector<Rec> mine;
    for (std::size_t k = first; k < log.size(); ++k)
      if (log[k].kind != EventKind::CellCrossing) mine.push_back(from_engine(log[k]));
    for (const auto& e : reference.events()) {
      const int a = e.kind == ref::Kind::Pair ? std::min(e.i, e.j) : e.i;
      const int b = e.kind == ref::Kind::Pair ? std::max(e.i, e.j) : -1;
      auto it = std::find_if(mine.begin(), mine.end(), [&](const Rec& r) {
        return !r.matched && r.kind == e.kind && r.a == a && r.b == b && std::abs(r.t - e.t) <= 1e-9;
      });
      ASSERT_NE(it, mine.end()) << "the engine has no collision of kind " << static_cast<int>(e.kind)
                                << " of grains " << a << ", " << b << " at t = " << e.t;
      it->matched = true;
      max_dt = std::max(max_dt, std::abs(it->t - e.t));
      ++counts[static_cast<int>(e.kind)];
      ++compared;
    }
    const auto unmatched = static_cast<std::uint64_t>(
        std::count_if(mine.begin(), mine.end(), [](const Rec& r) { return !r.matched; }));
    const auto& c = eng.counters();
    ASSERT_EQ(unmatched, c.stale - c0.stale) << "engine collisions the reference does not have, "
                                                "segment ending at t = " << t;
    extra += unmatched;
    int here[4] = {0, 0, 0, 0};
    for (const auto& e : reference.events()) ++here[static_cast<int>(e.kind)];
    EXPECT_EQ(c.pair - c0.pair, static_cast<std::uint64_t>(here[0]));
    EXPECT_EQ(c.plate - c0.plate, static_cast<std::uint64_t>(here[1]));
    EXPECT_EQ(c.lid - c0.lid, static_cast<std::uint64_t>(here[2]));
    EXPECT_EQ(c.sidewall - c0.sidewall, static_cast<std::uint64_t>(here[3]));

    // The states at the segment's end.
    const Snapshot e = eng.snapshot();
    const ref::State& rs = reference.state();
    for (std::int64_t k = 0; k < n; ++k) {
      double dy = e.r[k].y - rs.r[k].y;
      dy -= geo.Ly * std::round(dy / geo.Ly);  // the engine wraps the periodic y
      max_dr = std::max({max_dr, std::abs(e.r[k].x - rs.r[k].x), std::abs(dy),
                         std::abs(e.r[k].z - rs.r[k].z)});
      max_dv = std::max({max_dv, std::abs(e.v[k].x - rs.v[k].x), std::abs(e.v[k].y - rs.v[k].y),
                         std::abs(e.v[k].z - rs.v[k].z)});
      max_dw = std::max({max_dw, std::abs(e.w[k].x - rs.w[k].x), std::abs(e.w[k].y - rs.w[k].y),
                         std::abs(e.w[k].z - rs.w[k].z)});
    }
    ASSERT_LT(max_dr, 1e-8) << "positions part at t = " << t;
    ASSERT_LT(max_dv, 1e-8) << "velocities part at t = " << t;
    ASSERT_LT(max_dw, 1e-8) << "spins part at t = " << t;
    stats += reference.stats();
  }
  std::printf("[reference] t = %.2f (%.1f cycles): %zu collisions compared (pair %d, plate %d, "
              "lid %d, sidewall %d; %d sliding, %d sticking, %d with e > e0 by Eq. 7), %zu stale "
              "engine records; max |dt| %.2e, max |dr| %.2e, |dv| %.2e, |dw| %.2e\n",
              t, t * f, compared, counts[0], counts[1], counts[2], counts[3], stats.sliding,
              stats.sticking, stats.eq7, extra, max_dt, max_dr, max_dv, max_dw);
  // The comparison covered every kind of contact and both branches of Eq. (8) and Eq. (7).
  EXPECT_GE(counts[0], 100);
  EXPECT_GE(counts[1], 20);
  EXPECT_GE(counts[2], 1);
  EXPECT_GE(counts[3], 10);
  EXPECT_GE(stats.sliding, 20);
  EXPECT_GE(stats.sticking, 20);
  EXPECT_GE(stats.eq7, 20);
}
