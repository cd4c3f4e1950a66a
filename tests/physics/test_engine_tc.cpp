// The TC model (Luding & McNamara 1998; config.hpp, Material::tc) in the engine: a collision of a
// grain that already collided (with a grain or a wall) less than tc ago is elastic and smooth.
//
// Reference (derived here; sigma = m = 1, g = 0, motion along x only, walls_x at x = 0 and 5,
// so grain centres live in [0.5, 4.5]; grains constant e = 0.5, mu = 0; walls elastic smooth):
//   A at x = 1 moving at +1 meets B at rest at x = 3 at t = 1 (gap 1). Equal masses, e = 0.5:
//     vA = (1 - e)/2 = 0.25, vB = (1 + e)/2 = 0.75; A at 2, B at 3.
//   B reaches the wall x = 4.5 at t = 1 + 1.5/0.75 = 3 and comes back at -0.75 (elastic).
//   At t = 3 A is at 2.5; the gap 4.5 - 2.5 - 1 = 1 closes at 1.0: second collision at t = 4.
//   Since their previous collisions, A waited 3 time units and B 1 (its wall collision).
//     tc = 2 (> 1, B collided recently): elastic, the velocities swap: vA = -0.75, vB = 0.25.
//     tc = 0.5 (< 1): e = 0.5: centre-of-mass velocity -0.25, relative velocity 1 -> -0.5:
//       vA = -0.5, vB = 0.
//     tc = 0: the paper's model, the same as tc = 0.5.
//   Between t = 4 and t = 4.5 neither grain reaches a wall or the other: at t = 4.5 these are
//   the velocities.
#include <gtest/gtest.h>

#include <cstdio>

#include "physics_helpers.hpp"

using namespace osc;
using namespace osc::phys_test;

namespace {

Vec3 velocities_after_second_collision(double tc) {
  sim::Geometry geo;
  geo.Lx = 5.0;
  geo.Ly = geo.Lz = 4.0;
  geo.gravity = 0.0;
  geo.walls_x = true;
  Material grains = constant_e(0.5);
  grains.tc = tc;
  const Material walls = smooth_elastic();
  Snapshot s;
  s.r = {{1.0, 2.0, 2.0}, {3.0, 2.0, 2.0}};
  s.v = {{1.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  s.w = {{}, {}};
  sim::Engine eng(geo, {grains, walls, walls}, physics::Drive(0.0, 0.0), s);
  std::vector<sim::Engine::Executed> log;
  eng.record_events(&log);
  eng.advance_to(4.5);
  const auto hits = collisions_only(log);
  EXPECT_EQ(hits.size(), 3u) << "tc = " << tc;  // pair, wall, pair
  if (hits.size() == 3) {
    EXPECT_NEAR(hits[0].time, 1.0, 1e-12);
    EXPECT_EQ(hits[1].kind, events::EventKind::Sidewall);
    EXPECT_NEAR(hits[1].time, 3.0, 1e-12);
    EXPECT_NEAR(hits[2].time, 4.0, 1e-12);
  }
  const Snapshot e = eng.snapshot();
  return {e.v[0].x, e.v[1].x, 0.0};
}

}  // namespace

TEST(EngineTC, ACollisionSoonAfterAnotherIsElastic) {
  const Vec3 elastic = velocities_after_second_collision(2.0);
  std::printf("[tc = 2] vA %.12f vB %.12f (expected -0.75, 0.25)\n", elastic.x, elastic.y);
  EXPECT_NEAR(elastic.x, -0.75, 1e-12);
  EXPECT_NEAR(elastic.y, 0.25, 1e-12);
}

TEST(EngineTC, ACollisionLaterThanTcFollowsTheRestitution) {
  for (const double tc : {0.5, 0.0}) {
    const Vec3 v = velocities_after_second_collision(tc);
    std::printf("[tc = %g] vA %.12f vB %.12f (expected -0.5, 0)\n", tc, v.x, v.y);
    EXPECT_NEAR(v.x, -0.5, 1e-12) << "tc = " << tc;
    EXPECT_NEAR(v.y, 0.0, 1e-12) << "tc = " << tc;
  }
}
