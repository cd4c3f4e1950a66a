// Engine::sort_memory moves grains to new memory slots without changing the dynamics.
//
// Reference checked: the same engine run without the re-sort. A re-sort keeps every grain's
// state and pending event (partners renamed to their new slots) and lays the calendar out afresh
// from the same times, so the run continues with the same events: with no two events at the
// same instant (generic for random states) the snapshots agree bit for bit, and the counters too.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/engine.hpp"
#include "sim/initial.hpp"

using namespace osc;

TEST(EngineSortMemory, SameDynamicsAsWithoutTheResort) {
  // A driven frictional layer (crossings, plate and pair events) and a periodic elastic gas.
  for (const bool layer : {true, false}) {
    sim::Geometry g;
    g.Lx = 20;
    g.Ly = 20;
    Material m{0.7, 0.35, 0.5, RestitutionLaw::VelocityDependent, 0.0};
    physics::Drive drive(0.1, 0.8);
    if (!layer) {
      g.Lz = 14;
      g.gravity = 0;
      m = {1.0, -1.0, 0.0, RestitutionLaw::Constant, 0.0};
      drive = physics::Drive();
    }
    const sim::Materials mat{m, m, m};
    const auto s0 = sim::random_initial_state(g, 1200, 7, 2.0, layer ? 0.1 : 0.0);
    sim::Engine plain(g, mat, drive, s0), sorted(g, mat, drive, s0);
    for (int k = 1; k <= 20; ++k) {
      plain.advance_to(0.25 * k);
      sorted.advance_to(0.25 * k);
      sorted.sort_memory();
    }
    const Snapshot a = plain.snapshot(), b = sorted.snapshot();
    ASSERT_EQ(a.r.size(), b.r.size());
    for (std::size_t i = 0; i < a.r.size(); ++i) {
      ASSERT_EQ(a.r[i].x, b.r[i].x) << "grain " << i << (layer ? " (layer)" : " (gas)");
      ASSERT_EQ(a.r[i].z, b.r[i].z) << "grain " << i;
      ASSERT_EQ(a.v[i].y, b.v[i].y) << "grain " << i;
      ASSERT_EQ(a.w[i].x, b.w[i].x) << "grain " << i;
    }
    EXPECT_EQ(plain.counters().pair, sorted.counters().pair);
    EXPECT_EQ(plain.counters().plate, sorted.counters().plate);
    EXPECT_EQ(plain.counters().crossings, sorted.counters().crossings);
    EXPECT_GT(plain.counters().pair, 1000u);
    EXPECT_TRUE(sorted.find_overlaps(1e-9).empty());
  }
}
