// Rigid sidewalls (walls_x / walls_y): containment, specular reflection, and Walton's rule
// against a wall that moves vertically with the container.
//
// References checked:
//  * Containment: with walls a grain centre stays in [sigma/2, L - sigma/2] on that axis.
//  * Elastic smooth wall (e = 1, mu = 0): specular reflection, v_n -> -v_n, tangential velocity
//    and spin unchanged. For one ball in a walled box over a static elastic plate the horizontal
//    motion is the unfolded straight line x0 + vx t folded into [1/2, L - 1/2] (a triangle wave
//    of period 2 (L - 1) / |vx|), and so is y.
//  * Frictional wall moving with the plate at V = (0, 0, A w cos(w t)): in the wall's frame the
//    collision obeys Walton's rule (paper Eqs. 1-8 with the wall as an infinite-mass body 2):
//      vn* = -e vn with e from Eq. (7),
//      vs* = -beta vs with vs = v_t - V_t + (sigma/2) n x w (Eq. 3) and beta from Eq. (8),
//      angular momentum about the contact point is conserved: (sigma/2) n x dv + I dw = 0
//        (the impulse acts at the contact point; I = K sigma^2 / 4),
//      in a sliding collision (beta < beta0) the impulse satisfies Coulomb: |J_t| = mu |J_n|.
//    For a non-spinning grain hitting the x = 0 wall while the wall moves up, friction pushes the
//    grain up and spins it about +y: dw_y = (2 / (K sigma)) J_z > 0.
//  * Energy balance with moving walls, from the states (collision_audit.hpp): every plate, lid,
//    sidewall and pair collision follows Eqs. (4)-(8) with its own material, and E(t) - E(0) is
//    the walls' work sum J . u (u = A w cos(w t), computed in the test) less Walton's losses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "collision_audit.hpp"
#include "physics_helpers.hpp"

using namespace osc;
using namespace osc::phys_test;
using events::EventKind;

namespace {

Snapshot one_grain(Vec3 r, Vec3 v, Vec3 w) {
  Snapshot s;
  s.r = {r};
  s.v = {v};
  s.w = {w};
  return s;
}

// Fold the unfolded coordinate u into [lo, hi] by specular reflections; returns (x, sign of v).
std::pair<double, double> fold(double u, double lo, double hi) {
  const double W = hi - lo;
  double s = std::fmod(u - lo, 2.0 * W);
  if (s < 0) s += 2.0 * W;
  return s <= W ? std::pair{lo + s, 1.0} : std::pair{lo + 2.0 * W - s, -1.0};
}

}  // namespace

TEST(EngineSidewalls, GrainsNeverLeaveAWalledDrivenBox) {
  for (const double lid : {0.0, 10.0}) {
    const std::int64_t n = 300;
    const double Lx = 10.0, Ly = 10.0;
    sim::Geometry geo = layer_box(Lx, Ly);
    geo.walls_x = geo.walls_y = true;
    geo.lid = lid;
    const auto drive = drive_from(3.0, 0.3, rest_depth(n, Lx, Ly));
    sim::Materials mats = all(paper_material());
    const auto s0 = sim::random_initial_state(geo, n, 31, 1.0, drive.amplitude());
    sim::Engine eng(geo, mats, drive, s0);
    const double period = 1.0 / drive.frequency();
    double worst_out = -1.0;
    for (int k = 1; k <= 30 * 8; ++k) {
      eng.advance_to(k * period / 8);
      if (k % 4 == 0) eng.synchronize();
      const Snapshot s = eng.snapshot();
      for (const auto& r : s.r) {
        worst_out = std::max({worst_out, 0.5 - r.x, r.x - (Lx - 0.5), 0.5 - r.y, r.y - (Ly - 0.5)});
        if (lid > 0) worst_out = std::max(worst_out, r.z + 0.5 - (lid + s.plate_z));
        worst_out = std::max(worst_out, s.plate_z + 0.5 - r.z);
      }
      ASSERT_LE(worst_out, 1e-9) << "a grain left the box at t = " << eng.time();
      ASSERT_TRUE(eng.find_overlaps(1e-9).empty()) << "t = " << eng.time();
    }
    const auto& c = eng.counters();
    std::printf("[contained lid=%g] sidewall hits %llu  plate %llu  lid %llu  deepest excursion "
                "%.3e\n",
                lid, static_cast<unsigned long long>(c.sidewall),
                static_cast<unsigned long long>(c.plate), static_cast<unsigned long long>(c.lid),
                worst_out);
    EXPECT_GT(c.sidewall, 1000u);
    if (lid > 0) {
      EXPECT_GT(c.lid, 10u);
    }
    EXPECT_LT(eng.worst_collision_overlap().depth, 1e-9);
  }
}

// A walled box with a lid, every collision audited from the states: sidewalls with their own
// material (constant e = 0.6, beta0 = 0, mu = 0.4) move with the plate and do work through
// friction; plate and lid (e0 = 0.8, beta0 = 0.2, mu = 0.3, Eq. 7); grains the paper's.
TEST(EngineSidewalls, WalledBoxWithLidEnergyBalanceFromStates) {
  const std::int64_t n = 60;
  sim::Geometry geo = layer_box(6.0, 6.0);
  geo.walls_x = geo.walls_y = true;
  geo.lid = 4.0;
  const physics::Drive drive(3.0 / (kPi * kPi), 0.5);  // Gamma = 3
  Material plate = paper_material(), walls = constant_e(0.6, 0.4, 0.0);
  plate.e0 = 0.8, plate.beta0 = 0.2, plate.mu = 0.3;
  const sim::Materials mats{paper_material(), plate, walls};
  const auto s0 = sim::random_initial_state(geo, n, 31, 1.0, drive.amplitude());
  const double A = drive.amplitude(), f = drive.frequency();
  // The lattice start puts grains at the walls, colliding at t = 0 all at once: audit from t = 1.
  auto make = [&] {
    sim::Engine eng(geo, mats, drive, s0);
    eng.advance_to(1.0);
    return eng;
  };
  const auto a = audit_collisions(make, 1.0 + 20.0 / f, A, f);
  const auto& c = a.counters;
  const double dE = a.E_end - a.E_start, predicted = a.work - a.loss_normal - a.loss_tangential;
  std::printf("[audit walls+lid] pairs %zu  plate %llu  lid %llu  sidewall %llu  work %.5e "
              "(books %.5e)  losses %.5e (books %.5e)  dE %.6e  predicted %.6e  worst %.2e\n",
              a.pairs, static_cast<unsigned long long>(c.plate), static_cast<unsigned long long>(c.lid),
              static_cast<unsigned long long>(c.sidewall), a.work, c.injected,
              a.loss_normal + a.loss_tangential, c.dissipated, dE, predicted, a.worst);
  EXPECT_GE(c.sidewall, 200u);
  EXPECT_GE(c.lid, 10u);
  EXPECT_GE(c.plate, 200u);
  EXPECT_NEAR(dE, predicted, 1e-9 * a.work);
  EXPECT_NEAR(c.injected, a.work, 1e-9 * a.work);
  EXPECT_NEAR(c.dissipated, a.loss_normal + a.loss_tangential, 1e-9 * a.work);
}

TEST(EngineSidewalls, ElasticSmoothWallsReflectSpecularly) {
  const double Lx = 5.0, Ly = 4.0;
  sim::Geometry geo = layer_box(Lx, Ly);
  geo.walls_x = geo.walls_y = true;
  sim::Materials mats = all(smooth_elastic());  // grains, plate and sidewalls
  const Vec3 r0{2.1, 1.3, 2.0}, v0{0.9, -0.7, 0.5}, w0{0.3, 0.2, -0.1};
  sim::Engine eng(geo, mats, physics::Drive(0.0, 0.0), one_grain(r0, v0, w0));
  double worst_x = 0.0, worst_v = 0.0;
  for (int k = 1; k <= 2000; ++k) {
    const double t = 0.05 * k + 0.0123;  // off the (rational) reflection instants
    eng.advance_to(t);
    const Snapshot s = eng.snapshot();
    const auto [x, sx] = fold(r0.x + v0.x * t, 0.5, Lx - 0.5);
    const auto [y, sy] = fold(r0.y + v0.y * t, 0.5, Ly - 0.5);
    worst_x = std::max({worst_x, std::abs(s.r[0].x - x), std::abs(s.r[0].y - y)});
    worst_v = std::max({worst_v, std::abs(s.v[0].x - sx * v0.x), std::abs(s.v[0].y - sy * v0.y)});
    ASSERT_EQ(s.w[0].x, w0.x);  // smooth wall: spin untouched
    ASSERT_EQ(s.w[0].y, w0.y);
    ASSERT_EQ(s.w[0].z, w0.z);
  }
  // Reflections expected: floor((unfolded distance from the first contact) / W) + 1 per axis.
  auto reflections = [](double x0, double v, double T, double lo, double hi) {
    const double to_first = v > 0 ? (hi - x0) / v : (x0 - lo) / -v;
    return T < to_first ? 0 : 1 + static_cast<int>(std::floor((T - to_first) * std::abs(v) / (hi - lo)));
  };
  const int expected = reflections(r0.x, v0.x, 100.0, 0.5, Lx - 0.5) +
                       reflections(r0.y, v0.y, 100.0, 0.5, Ly - 0.5);
  const auto e = eng.energies();
  std::printf("[specular] sidewall hits %llu (expected %d)  plate hits %llu  max |dx| %.3e  max "
              "|dv| %.3e\n",
              static_cast<unsigned long long>(eng.counters().sidewall), expected,
              static_cast<unsigned long long>(eng.counters().plate), worst_x, worst_v);
  EXPECT_EQ(eng.counters().sidewall, static_cast<std::uint64_t>(expected));
  EXPECT_LT(worst_x, 1e-9);
  EXPECT_LT(worst_v, 1e-12);
  EXPECT_NEAR(e.total(), 0.5 * norm2(v0) + 0.5 * 0.25 * geo.K * norm2(w0) + r0.z, 1e-9);
}

namespace {

struct WallCase {
  const char* name;
  int axis;    // 0: x wall, 1: y wall
  bool upper;  // the wall at L (normal -e_axis) or at 0 (normal +e_axis)
  Vec3 v_rel;  // grain velocity at contact minus the wall's (its normal part is replaced by -vn)
  double vn;   // approach speed
  Vec3 w;      // spin
  bool expect_sliding;
};

void check_moving_wall(const WallCase& wc) {
  // Plate (and with it the sidewalls) oscillating vertically; the grain meets the wall at
  // t_c = 0.25, when the wall moves at A w cos(w t_c) != 0, high above the plate.
  const double A = 0.2, f = 0.5, tc = 0.25;
  const physics::Drive drive(A, f);
  const double Vw = drive.v(tc);
  const double L = 6.0;
  sim::Geometry geo = layer_box(L, L);
  (wc.axis == 0 ? geo.walls_x : geo.walls_y) = true;
  Material wall = paper_material();  // e0 = 0.7 (Eq. 7), beta0 = 0.35, mu = 0.5
  sim::Materials mats{paper_material(), paper_material(), wall};
  // Normal from the wall into the grain.
  Vec3 n;
  (wc.axis == 0 ? n.x : n.y) = wc.upper ? -1.0 : 1.0;
  // Velocity at contact: approach along -n at speed vn, tangential = v_rel + wall velocity.
  const Vec3 v_t = wc.v_rel - dot(wc.v_rel, n) * n;
  const Vec3 v_c = v_t + Vec3{0, 0, Vw} - wc.vn * n;
  const Vec3 v_start = v_c + Vec3{0, 0, tc};  // free fall back to t = 0 (g = 1)
  Vec3 r_c{3.0, 3.0, 6.0};
  (wc.axis == 0 ? r_c.x : r_c.y) = wc.upper ? L - 0.5 : 0.5;
  const Vec3 r_start = r_c - v_c * tc - Vec3{0, 0, 0.5 * tc * tc};  // exact free-fall inverse
  sim::Engine eng(geo, mats, drive, one_grain(r_start, v_start, wc.w));
  std::vector<sim::Engine::Executed> log;
  eng.record_events(&log);
  eng.advance_to(0.5);
  const auto hits = collisions_only(log);
  ASSERT_EQ(hits.size(), 1u) << wc.name;
  ASSERT_EQ(hits[0].kind, EventKind::Sidewall) << wc.name;
  const double t_hit = hits[0].time;
  EXPECT_NEAR(t_hit, tc, 1e-12) << wc.name;
  const Snapshot s = eng.snapshot();
  const Vec3 v_before = v_start - Vec3{0, 0, t_hit};
  const Vec3 v_after = s.v[0] + Vec3{0, 0, eng.time() - t_hit};
  const Vec3 w_before = wc.w, w_after = s.w[0];
  const Vec3 V{0, 0, drive.v(t_hit)};
  const double K = geo.K, sigma = geo.sigma, I = 0.25 * K * sigma * sigma;

  // Independent Walton bookkeeping in the wall's frame.
  auto normal = [&](const Vec3& v) { return dot(v - V, n); };
  auto surface = [&](const Vec3& v, const Vec3& w) {
    const Vec3 rel = v - V;
    return rel - dot(rel, n) * n + (0.5 * sigma) * cross(n, w);
  };
  const double vn = -normal(v_before);  // > 0 approaching
  const Vec3 vs = surface(v_before, w_before);
  const double e = std::max(wall.e0, 1.0 - (1.0 - wall.e0) * std::pow(vn, 0.75));
  const double beta = std::min(wall.beta0,
                               -1.0 + wall.mu * (1.0 + e) * (1.0 + 1.0 / K) * vn / norm(vs));
  const Vec3 J = v_after - v_before;  // unit mass
  const double Jn = dot(J, n);
  const Vec3 Jt = J - Jn * n;
  const Vec3 vs_after = surface(v_after, w_after);
  const Vec3 dL = (0.5 * sigma) * cross(n, J) + I * (w_after - w_before);
  std::printf("[moving wall %s] V_wall %.4f  vn %.4f  |vs| %.4f  e %.5f  beta %.5f  |Jt|/|Jn| %.5f"
              "  dw %.4f %.4f %.4f\n",
              wc.name, V.z, vn, norm(vs), e, beta, norm(Jt) / std::abs(Jn),
              (w_after - w_before).x, (w_after - w_before).y, (w_after - w_before).z);
  EXPECT_NEAR(normal(v_after), e * vn, 1e-12) << wc.name;  // vn* = -e vn (sign: now receding)
  EXPECT_LT(norm(vs_after + beta * vs), 1e-12) << wc.name;  // vs* = -beta vs
  EXPECT_LT(norm(dL), 1e-12) << wc.name;                    // about the contact point
  if (wc.expect_sliding) {
    EXPECT_LT(beta, wall.beta0) << wc.name;
    EXPECT_NEAR(norm(Jt), wall.mu * std::abs(Jn), 1e-12) << wc.name;  // Coulomb
  } else {
    EXPECT_EQ(beta, wall.beta0) << wc.name;
    EXPECT_LT(norm(Jt), wall.mu * std::abs(Jn)) << wc.name;
  }
  // Energy books in the lab frame: the moving wall did work J . V, V = A w cos(w t) computed
  // here (not by the engine's Drive).
  const double w = 2.0 * kPi * drive.frequency();
  const Vec3 V_test{0, 0, drive.amplitude() * w * std::cos(w * t_hit)};
  EXPECT_NEAR(V.z, V_test.z, 1e-12) << wc.name;
  const auto& c = eng.counters();
  EXPECT_NEAR(c.injected, dot(J, V_test), 1e-12) << wc.name;
  // ... and lost Walton's energy in the wall's frame (m_r = m): normal and tangential parts.
  const double loss = 0.5 * (1.0 - e * e) * vn * vn +
                      0.5 * K / (1.0 + K) * (1.0 - beta * beta) * norm2(vs);
  EXPECT_NEAR(c.dissipated, loss, 1e-12) << wc.name;
  const double dE = 0.5 * (norm2(v_after) - norm2(v_before)) +
                    0.5 * I * (norm2(w_after) - norm2(w_before));
  EXPECT_NEAR(dE, dot(J, V_test) - loss, 1e-12) << wc.name;
}

}  // namespace

TEST(EngineSidewalls, MovingFrictionalWallSpinsTheGrainAsWaltonsRuleSays) {
  // A non-spinning grain hits the x = 0 wall while the wall moves up relative to it: sticking
  // (beta = beta0) because vs is small next to vn.
  check_moving_wall({"x0 stick", 0, false, {0.0, 0.0, -0.1}, 1.0, {0, 0, 0}, false});
  {
    // Sign check of the imparted spin for that case: wall moving up past the grain's -x side.
    const double A = 0.2, f = 0.5, tc = 0.25;
    const physics::Drive drive(A, f);
    sim::Geometry geo = layer_box(6.0, 6.0);
    geo.walls_x = true;
    const Vec3 v_c{-1.0, 0.0, drive.v(tc) - 0.3};  // grain slower than the wall going up
    const Vec3 r_c{0.5, 3.0, 6.0};
    sim::Engine eng(geo, all(paper_material()), drive,
                    one_grain(r_c - v_c * tc - Vec3{0, 0, 0.5 * tc * tc}, v_c + Vec3{0, 0, tc}, {}));
    eng.advance_to(0.5);
    const Snapshot s = eng.snapshot();
    EXPECT_EQ(eng.counters().sidewall, 1u);
    EXPECT_GT(s.w[0].y, 0.0);  // torque (-sigma/2 e_x) x (F e_z) = +(sigma/2) F e_y
    EXPECT_NEAR(s.w[0].x, 0.0, 1e-15);
    EXPECT_NEAR(s.w[0].z, 0.0, 1e-15);
    EXPECT_GT(s.v[0].z + (eng.time() - tc), v_c.z);  // pushed up by the wall
  }
  // Fast tangential slip: sliding, |J_t| = mu |J_n|.
  check_moving_wall({"x0 slide", 0, false, {0.4, 0.0, 2.5}, 0.3, {0, 0, 0}, true});
  // Spinning grains, other walls, slip in both tangential directions.
  check_moving_wall({"xL stick spin", 0, true, {0.1, 0.05, 0.1}, 1.5, {0.3, -0.4, 0.8}, false});
  check_moving_wall({"y0 slide spin", 1, false, {-1.0, 0.0, -1.5}, 0.4, {1.0, 0.5, -2.0}, true});
  check_moving_wall({"yL slide", 1, true, {0.0, 0.0, 1.2}, 0.2, {0, 0, 0}, true});
}

// Walls in x and y around a bulk box periodic in z (g = 0), elastic smooth grains and walls:
// containment, and the kinetic energy is conserved (fixed walls do no work).
TEST(EngineSidewalls, WalledBulkBoxConservesEnergy) {
  const std::int64_t n = 500;
  sim::Geometry geo = bulk_box(n, 0.2);
  geo.walls_x = geo.walls_y = true;
  const auto s0 = sim::random_initial_state(geo, n, 12, 1.0, 0.0);
  sim::Engine eng(geo, all(smooth_elastic()), physics::Drive(0.0, 0.0), s0);
  const double E0 = eng.energies().total();
  double worst_out = -1.0, worst_dE = 0.0;
  double t = 0.0;
  while (eng.counters().collisions() < 200'000) {
    t += 1.0;
    eng.advance_to(t);
    const Snapshot s = eng.snapshot();
    for (const auto& r : s.r)
      worst_out = std::max({worst_out, 0.5 - r.x, r.x - (geo.Lx - 0.5), 0.5 - r.y,
                            r.y - (geo.Ly - 0.5)});
    worst_dE = std::max(worst_dE, std::abs(eng.energies().total() - E0) / E0);
    ASSERT_TRUE(eng.find_overlaps(1e-9).empty()) << "t = " << t;
  }
  std::printf("[walled bulk] collisions %llu (sidewall %llu)  max |dE|/E %.3e  deepest excursion "
              "%.3e\n",
              static_cast<unsigned long long>(eng.counters().collisions()),
              static_cast<unsigned long long>(eng.counters().sidewall), worst_dE, worst_out);
  EXPECT_LE(worst_out, 1e-9);
  EXPECT_LT(worst_dE, 1e-9);
  EXPECT_GT(eng.counters().sidewall, 5000u);
  EXPECT_EQ(eng.counters().injected, 0.0);
}

// The TC model of a sidewall collision reads the sidewalls' own tc, not the plate's.
// Reference (config.hpp, Material::tc): "a collision of a grain that already collided less than
// tc ago is elastic and smooth", per contact material. A grain shuttling between the walls of a
// 4-sigma channel (g = 0) at vx = 1 with sidewall e = 0.5 hits x = 3.5 at t = 1.5 (first
// collision: inelastic, vx -> -0.5) and x = 0.5 at t = 7.5, 6 < tc = 10 after its previous
// collision: with sidewalls.tc = 10 that second collision is elastic (|vx| stays 0.5); with
// sidewalls.tc = 0 it is inelastic (|vx| -> 0.25), whatever plate.tc is.
TEST(EngineSidewalls, SidewallCollisionsUseTheSidewallTC) {
  auto speed_after_two_hits = [](double plate_tc, double wall_tc) {
    sim::Geometry geo;
    geo.Lx = geo.Ly = geo.Lz = 4.0;
    geo.gravity = 0.0;
    geo.walls_x = true;
    Material grains = smooth_elastic(), plate = smooth_elastic(), walls = constant_e(0.5);
    plate.tc = plate_tc;
    walls.tc = wall_tc;
    sim::Engine eng(geo, {grains, plate, walls}, physics::Drive(0.0, 0.0),
                    one_grain({2.0, 2.0, 2.0}, {1.0, 0.0, 0.0}, {}));
    eng.advance_to(8.0);
    EXPECT_EQ(eng.counters().sidewall, 2u);
    return std::abs(eng.snapshot().v[0].x);
  };
  EXPECT_DOUBLE_EQ(speed_after_two_hits(0.0, 10.0), 0.5) << "sidewalls.tc = 10 was ignored";
  EXPECT_DOUBLE_EQ(speed_after_two_hits(10.0, 0.0), 0.25) << "plate.tc = 10 applied to a sidewall";
  EXPECT_DOUBLE_EQ(speed_after_two_hits(0.0, 0.0), 0.25);   // control: no TC anywhere
  EXPECT_DOUBLE_EQ(speed_after_two_hits(10.0, 10.0), 0.5);  // control: TC everywhere
}
