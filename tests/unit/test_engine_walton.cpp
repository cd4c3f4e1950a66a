// Tests of osc::physics::normal_restitution, tangential_restitution and walton_collision.
//
// Reference: Moon, Swift & Swinney, Phys. Rev. E 69, 031301 (2004), Sec. III, Eqs. (1)-(8)
// (Walton's model), in the conventions of src/physics/walton.hpp: n points from body 2 to body 1,
// v12 = v1 - v2, vn_signed = v12 . n (< 0 approaching), vn = -vn_signed, unit masses,
// I = K sigma^2 / 4, and a wall is body 2 with infinite mass, velocity v2 and no spin.
//
// The paper fixes the collision by its definitions, e = -vn*/vn and beta = -vs*/vs, and by
// momentum conservation; in that form (Eqs. 4-6, signs written for vn_signed):
//   dv1 = -dv2 = -(1/2)(1 + e) vn_signed n - (1/2) K (1 + beta) / (1 + K) vs        (grain-grain)
//   dw1 = dw2  = (1 + beta) / (sigma (1 + K)) n x vs
// (both bodies get the same spin change: equal and opposite impulses at opposite lever arms), and
// against a wall (effective mass 1 instead of 1/2) every impulse doubles:
//   dv1 = -(1 + e) vn_signed n - K (1 + beta) / (1 + K) vs,  dw1 = 2 (1 + beta)/(sigma (1 + K)) n x vs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/config.hpp"
#include "core/vec3.hpp"
#include "physics/walton.hpp"

using osc::Material;
using osc::RestitutionLaw;
using osc::Vec3;
using osc::physics::Contact;
using osc::physics::normal_restitution;
using osc::physics::tangential_restitution;
using osc::physics::walton_collision;

namespace {

constexpr double kTight = 1e-13;

void expect_vec_near(const Vec3& a, const Vec3& b, double tol, const char* what) {
  EXPECT_NEAR(a.x, b.x, tol) << what << " (x)";
  EXPECT_NEAR(a.y, b.y, tol) << what << " (y)";
  EXPECT_NEAR(a.z, b.z, tol) << what << " (z)";
}

Material paper_material(RestitutionLaw law = RestitutionLaw::VelocityDependent) {
  Material m;  // the paper's values: e0 = 0.7, beta0 = 0.35, mu = 0.5
  m.e0 = 0.7;
  m.beta0 = 0.35;
  m.mu = 0.5;
  m.law = law;
  return m;
}

// Eq. (3) evaluated for a state: vs = vt + (sigma/2) n x (w1 + w2).
Vec3 surface_velocity(const Vec3& n, const Vec3& v1, const Vec3& w1, const Vec3& v2,
                      const Vec3& w2, double sigma) {
  const Vec3 v12 = v1 - v2;
  const Vec3 vt = v12 - dot(v12, n) * n;
  return vt + (0.5 * sigma) * cross(n, w1 + w2);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Eq. (7): e = max[e0, 1 - (1 - e0)(vn / sqrt(g sigma))^(3/4)].
// Hand values for e0 = 0.7: vn = 0 -> 1; vn = 1 -> 1 - 0.3 = 0.7 = e0;
// vn = 0.5 -> 1 - 0.3 * 0.5^0.75 = 1 - 0.3 * 0.5946035575 = 0.82161893275;
// vn = 0.1 -> 1 - 0.3 * 0.1^0.75 = 1 - 0.3 * 0.1778279410 = 0.9466516177;
// vn = 2 -> 1 - 0.3 * 1.68179 = 0.4955 < e0, clamped to 0.7.
// ---------------------------------------------------------------------------------------------
TEST(EngineWaltonRestitution, VelocityDependentLawEq7) {
  const Material m = paper_material();
  EXPECT_DOUBLE_EQ(normal_restitution(m, 0.0, 1.0), 1.0);
  EXPECT_NEAR(normal_restitution(m, 1.0, 1.0), 0.7, kTight);
  EXPECT_NEAR(normal_restitution(m, 0.5, 1.0), 0.82161893275, 1e-10);
  EXPECT_NEAR(normal_restitution(m, 0.1, 1.0), 0.9466516177, 1e-9);
  EXPECT_DOUBLE_EQ(normal_restitution(m, 2.0, 1.0), 0.7);
  EXPECT_DOUBLE_EQ(normal_restitution(m, 50.0, 1.0), 0.7);
  // Only |vn| / sqrt(g sigma) matters: vn = 1 at v_scale = 2 is x = 0.5; the sign of vn is ignored.
  EXPECT_NEAR(normal_restitution(m, 1.0, 2.0), 0.82161893275, 1e-10);
  EXPECT_NEAR(normal_restitution(m, -0.5, 1.0), 0.82161893275, 1e-10);
  // In between the formula itself, e decreasing monotonically from 1 to e0 on [0, 1].
  double prev = 1.0;
  for (int k = 1; k <= 100; ++k) {
    const double x = k / 100.0;
    const double e = normal_restitution(m, x, 1.0);
    EXPECT_NEAR(e, 1.0 - 0.3 * std::pow(x, 0.75), 1e-14) << "x = " << x;
    EXPECT_LE(e, prev);
    EXPECT_GE(e, 0.7 - 1e-15);
    prev = e;
  }
  // Another e0: e0 = 0.9, vn = 0.5 -> 1 - 0.1 * 0.5946035575 = 0.94053964425.
  Material m9 = m;
  m9.e0 = 0.9;
  EXPECT_NEAR(normal_restitution(m9, 0.5, 1.0), 0.94053964425, 1e-10);
}

// The constant law (RestitutionLaw::Constant): e = e0 for every approach speed, also vn = 0.
TEST(EngineWaltonRestitution, ConstantLaw) {
  const Material m = paper_material(RestitutionLaw::Constant);
  for (double vn : {0.0, 1e-12, 0.1, 1.0, 3.0, 100.0}) EXPECT_DOUBLE_EQ(normal_restitution(m, vn, 1.0), 0.7);
}

// ---------------------------------------------------------------------------------------------
// Eq. (8): beta = min[beta0, -1 + mu (1 + e)(1 + 1/K) vn / vs].
// With e = 0.7, mu = 0.5, K = 0.4: mu (1 + e)(1 + 1/K) = 0.5 * 1.7 * 3.5 = 2.975, so
//   vn = 1, vs = 0.2 : -1 + 14.875 = 13.875 -> beta0 = 0.35 (sticking / rolling)
//   vn = 1, vs = 5   : -1 + 0.595 = -0.405 (sliding)
//   vn = 1, vs = 3.5 : -1 + 0.85 = -0.15 (sliding)
//   vn = 0.2, vs = 1 : -1 + 0.595 = -0.405 (sliding)
// The crossover is at vs / vn = 2.975 / 1.35 = 2.2037...
// mu = 0 -> -1 (frictionless); vs = 0 -> -1 (the paper's special case, "treated as frictionless").
// ---------------------------------------------------------------------------------------------
TEST(EngineWaltonRestitution, TangentialEq8) {
  const Material m = paper_material();
  EXPECT_DOUBLE_EQ(tangential_restitution(m, 0.7, 1.0, 0.2, 0.4), 0.35);
  EXPECT_NEAR(tangential_restitution(m, 0.7, 1.0, 5.0, 0.4), -0.405, kTight);
  EXPECT_NEAR(tangential_restitution(m, 0.7, 1.0, 3.5, 0.4), -0.15, kTight);
  EXPECT_NEAR(tangential_restitution(m, 0.7, 0.2, 1.0, 0.4), -0.405, kTight);
  // Just either side of the crossover vs = 2.975 / 1.35 vn.
  const double vs_c = 2.975 / 1.35;
  EXPECT_DOUBLE_EQ(tangential_restitution(m, 0.7, 1.0, vs_c * (1 - 1e-9), 0.4), 0.35);
  EXPECT_LT(tangential_restitution(m, 0.7, 1.0, vs_c * (1 + 1e-6), 0.4), 0.35);
  EXPECT_NEAR(tangential_restitution(m, 0.7, 1.0, vs_c * (1 + 1e-6), 0.4), 0.35, 1e-5);
  // Frictionless limits.
  Material m0 = m;
  m0.mu = 0.0;
  EXPECT_DOUBLE_EQ(tangential_restitution(m0, 0.7, 1.0, 0.2, 0.4), -1.0);
  EXPECT_DOUBLE_EQ(tangential_restitution(m0, 0.7, 1.0, 5.0, 0.4), -1.0);
  EXPECT_DOUBLE_EQ(tangential_restitution(m, 0.7, 1.0, 0.0, 0.4), -1.0);
  // Another K: K = 1 -> mu (1 + e) (1 + 1) = 1.7; vn = 1, vs = 4 -> -1 + 0.425 = -0.575.
  EXPECT_NEAR(tangential_restitution(m, 0.7, 1.0, 4.0, 1.0), -0.575, kTight);
  // beta never leaves [-1, beta0] for any positive vn, vs.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const double vn = std::pow(10.0, -6 + 7 * u(rng)), vs = std::pow(10.0, -6 + 7 * u(rng));
    const double b = tangential_restitution(m, 0.7, vn, vs, 0.4);
    EXPECT_GE(b, -1.0);
    EXPECT_LE(b, 0.35);
  }
}

// ---------------------------------------------------------------------------------------------
// Hand-derived grain-grain collision, sticking regime. Constant law, e = 0.7, beta0 = 0.35,
// mu = 0.5, K = 0.4, sigma = 1; n = x, v1 = (-1, 0.2, 0), v2 = 0, w1 = w2 = 0.
//   vn_signed = -1, vt = vs = (0, 0.2, 0); Eq. (8): 2.975 * 1 / 0.2 - 1 = 13.875 > beta0 -> 0.35.
//   Eq. (4): dv1_n = -(1/2)(1.7)(-1) x = (0.85, 0, 0)
//   Eq. (5): dv1_t = -(1/2)(0.4 * 1.35 / 1.4)(0, 0.2, 0) = -(0.27/7) y = (0, -0.0385714285714, 0)
//   v1* = (-0.15, 0.2 - 0.27/7, 0) = (-0.15, 1.13/7, 0),  v2* = (-0.85, 0.27/7, 0)
//   Eq. (6): dw1 = dw2 = (1.35 / 1.4) x x (0, 0.2, 0) = (0, 0, 0.27/1.4) = (0, 0, 0.192857142857)
//   Check: v12t* = 0.2 - 0.54/7 = 0.86/7 = 0.122857; (1/2) x x (w1* + w2*) = -0.192857 y
//          vs* = -0.07 y = -0.35 * 0.2 y. Impulse J = dv1 = (0.85, -0.27/7, 0).
// ---------------------------------------------------------------------------------------------
TEST(EngineWaltonCollision, HandGrainGrainSticking) {
  const Material m = paper_material(RestitutionLaw::Constant);
  const Contact c{{1, 0, 0}, {-1, 0.2, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 1.0, 0.4, false};
  const auto out = walton_collision(m, c, 1.0);
  EXPECT_DOUBLE_EQ(out.e, 0.7);
  EXPECT_DOUBLE_EQ(out.beta, 0.35);
  EXPECT_FALSE(out.sliding);
  EXPECT_NEAR(out.vn, 1.0, kTight);
  EXPECT_NEAR(out.vs, 0.2, kTight);
  expect_vec_near(out.impulse, {0.85, -0.27 / 7, 0}, kTight, "J");
  expect_vec_near(c.v1 + out.dv1, {-0.15, 1.13 / 7, 0}, kTight, "v1*");
  expect_vec_near(c.v2 + out.dv2, {-0.85, 0.27 / 7, 0}, kTight, "v2*");
  expect_vec_near(out.dw1, {0, 0, 0.27 / 1.4}, kTight, "dw1");
  expect_vec_near(out.dw2, {0, 0, 0.27 / 1.4}, kTight, "dw2");
  const Vec3 vs_after = surface_velocity(c.n, c.v1 + out.dv1, c.w1 + out.dw1, c.v2 + out.dv2,
                                         c.w2 + out.dw2, c.sigma);
  expect_vec_near(vs_after, {0, -0.07, 0}, kTight, "vs*");
}

// ---------------------------------------------------------------------------------------------
// Hand-derived grain-grain collision, sliding regime, spinning grains. Same material, n = x,
// v1 = (-1, 0.2, 0), v2 = 0, w1 = (1, 0, -4), w2 = (0, 0, -2.6), sigma = 1, K = 0.4.
//   (1/2) x x (w1 + w2) = (1/2) x x (1, 0, -6.6) = (0, 3.3, 0) -> vs = (0, 3.5, 0).
//   Eq. (8): -1 + 2.975 / 3.5 = -1 + 0.85 = -0.15 < beta0: sliding, 1 + beta = 0.85.
//   Eq. (4): dv1_n = (0.85, 0, 0);  Eq. (5): dv1_t = -(1/2)(0.4 * 0.85 / 1.4)(0, 3.5, 0) = (0, -0.425, 0)
//   v1* = (-0.15, -0.225, 0), v2* = (-0.85, 0.425, 0); |J_t| = 0.425 = mu |J_n| = 0.5 * 0.85.
//   Eq. (6): dw1 = dw2 = (0.85 / 1.4) x x (0, 3.5, 0) = (0, 0, 2.125)
//   w1* = (1, 0, -1.875) (the spin along n is untouched), w2* = (0, 0, -0.475)
//   Check: v12t* = (0, -0.65, 0); (1/2) x x (1, 0, -2.35) = (0, 1.175, 0); vs* = 0.525 y = 0.15 * 3.5 y.
// ---------------------------------------------------------------------------------------------
TEST(EngineWaltonCollision, HandGrainGrainSliding) {
  const Material m = paper_material(RestitutionLaw::Constant);
  const Contact c{{1, 0, 0}, {-1, 0.2, 0}, {1, 0, -4}, {0, 0, 0}, {0, 0, -2.6}, 1.0, 0.4, false};
  const auto out = walton_collision(m, c, 1.0);
  EXPECT_DOUBLE_EQ(out.e, 0.7);
  EXPECT_NEAR(out.beta, -0.15, kTight);
  EXPECT_TRUE(out.sliding);
  EXPECT_NEAR(out.vs, 3.5, kTight);
  expect_vec_near(out.impulse, {0.85, -0.425, 0}, kTight, "J");
  expect_vec_near(c.v1 + out.dv1, {-0.15, -0.225, 0}, kTight, "v1*");
  expect_vec_near(c.v2 + out.dv2, {-0.85, 0.425, 0}, kTight, "v2*");
  expect_vec_near(c.w1 + out.dw1, {1, 0, -1.875}, kTight, "w1*");
  expect_vec_near(c.w2 + out.dw2, {0, 0, -0.475}, kTight, "w2*");
  const Vec3 vs_after = surface_velocity(c.n, c.v1 + out.dv1, c.w1 + out.dw1, c.v2 + out.dv2,
                                         c.w2 + out.dw2, c.sigma);
  expect_vec_near(vs_after, {0, 0.525, 0}, kTight, "vs*");
}

// ---------------------------------------------------------------------------------------------
// Hand-derived grain on a MOVING plate, sticking. Wall velocity (0, 0, 0.8), n = z (from the plate
// into the grain), grain v1 = (0.2, 0, -1), w1 = 0; constant law e = 0.7; sigma = 1, K = 0.4.
//   v12 = (0.2, 0, -1.8): vn = 1.8, vs = (0.2, 0, 0); Eq. (8): -1 + 2.975 * 9 = huge -> beta0 = 0.35.
//   Effective mass 1: dv1_n = -(1.7)(-1.8) z = (0, 0, 3.06);
//   dv1_t = -(0.4 * 1.35 / 1.4)(0.2, 0, 0) = (-0.54/7, 0, 0) = (-0.0771428571, 0, 0)
//   v1* = (0.2 - 0.54/7, 0, 2.06) = (0.86/7, 0, 2.06): relative normal 2.06 - 0.8 = 1.26 = 0.7 * 1.8.
//   dw1 = 2 (1.35/1.4) z x (0.2, 0, 0) = (0, 0.27 / 0.7, 0) = (0, 0.385714285714, 0)
//   Check: vs* = 0.86/7 x + (1/2) z x (0, 0.2700/0.7, 0) = (0.122857 - 0.192857) x = -0.07 x.
// The plate (body 2) is not changed.
// ---------------------------------------------------------------------------------------------
TEST(EngineWaltonCollision, HandMovingPlateSticking) {
  const Material m = paper_material(RestitutionLaw::Constant);
  const Contact c{{0, 0, 1}, {0.2, 0, -1}, {0, 0, 0}, {0, 0, 0.8}, {0, 0, 0}, 1.0, 0.4, true};
  const auto out = walton_collision(m, c, 1.0);
  EXPECT_NEAR(out.vn, 1.8, kTight);
  EXPECT_DOUBLE_EQ(out.beta, 0.35);
  EXPECT_FALSE(out.sliding);
  expect_vec_near(out.impulse, {-0.54 / 7, 0, 3.06}, kTight, "J");
  expect_vec_near(c.v1 + out.dv1, {0.86 / 7, 0, 2.06}, kTight, "v1*");
  expect_vec_near(out.dw1, {0, 0.27 / 0.7, 0}, kTight, "dw1");
  expect_vec_near(out.dv2, {0, 0, 0}, 0.0, "dv2 (wall)");
  expect_vec_near(out.dw2, {0, 0, 0}, 0.0, "dw2 (wall)");
  const Vec3 vs_after = surface_velocity(c.n, c.v1 + out.dv1, c.w1 + out.dw1, c.v2, {}, c.sigma);
  expect_vec_near(vs_after, {-0.07, 0, 0}, kTight, "vs*");
}

// ---------------------------------------------------------------------------------------------
// Hand-derived grain on a moving plate, sliding (backspin). Wall velocity (0, 0, 0.8), n = z,
// v1 = (0.2, 0, -1), w1 = (0, -12.2, 0.5); constant law e = 0.7; sigma = 1, K = 0.4.
//   (1/2) z x (0, -12.2, 0.5) = (6.1, 0, 0) -> vs = (6.3, 0, 0); vn = 1.8.
//   Eq. (8): -1 + 2.975 * 1.8 / 6.3 = -1 + 0.85 = -0.15: sliding, 1 + beta = 0.85.
//   dv1_n = (0, 0, 3.06);  dv1_t = -(0.4 * 0.85 / 1.4)(6.3, 0, 0) = (-1.53, 0, 0);
//   |J_t| = 1.53 = mu |J_n| = 0.5 * 3.06.  v1* = (-1.33, 0, 2.06).
//   dw1 = 2 (0.85 / 1.4) z x (6.3, 0, 0) = (0, 7.65, 0) -> w1* = (0, -4.55, 0.5).
//   Check: vs* = -1.33 x + (1/2) z x (0, -4.55, 0.5) = (-1.33 + 2.275) x = 0.945 x = 0.15 * 6.3 x.
// ---------------------------------------------------------------------------------------------
TEST(EngineWaltonCollision, HandMovingPlateSliding) {
  const Material m = paper_material(RestitutionLaw::Constant);
  const Contact c{{0, 0, 1}, {0.2, 0, -1}, {0, -12.2, 0.5}, {0, 0, 0.8}, {0, 0, 0}, 1.0, 0.4, true};
  const auto out = walton_collision(m, c, 1.0);
  EXPECT_NEAR(out.vs, 6.3, kTight);
  EXPECT_NEAR(out.beta, -0.15, kTight);
  EXPECT_TRUE(out.sliding);
  expect_vec_near(out.impulse, {-1.53, 0, 3.06}, 1e-12, "J");
  expect_vec_near(c.v1 + out.dv1, {-1.33, 0, 2.06}, 1e-12, "v1*");
  expect_vec_near(c.w1 + out.dw1, {0, -4.55, 0.5}, 1e-12, "w1*");
  const Vec3 vs_after = surface_velocity(c.n, c.v1 + out.dv1, c.w1 + out.dw1, c.v2, {}, c.sigma);
  expect_vec_near(vs_after, {0.945, 0, 0}, 1e-12, "vs*");
}

// Velocity-dependent law on the plate: vn = 1.8 > sqrt(g sigma) gives e = e0 (Eq. 7 clamps);
// vn = 0.25 gives e = 1 - 0.3 * 0.25^0.75 = 1 - 0.3 * 0.353553 = 0.8939340, and the post-collision
// normal relative velocity is 0.25 e.  The elastic (TC) flag gives e = 1, beta = -1.
TEST(EngineWaltonCollision, VelocityDependentAndElastic) {
  const Material m = paper_material();
  const Contact c{{0, 0, 1}, {0.2, 0, 0.55}, {0, 0, 0}, {0, 0, 0.8}, {0, 0, 0}, 1.0, 0.4, true};
  const auto out = walton_collision(m, c, 1.0);
  EXPECT_NEAR(out.vn, 0.25, kTight);
  EXPECT_NEAR(out.e, 1 - 0.3 * std::pow(0.25, 0.75), 1e-14);
  EXPECT_NEAR(dot(c.v1 + out.dv1 - c.v2, c.n), 0.25 * out.e, 1e-14);
  const Contact fast{{0, 0, 1}, {0.2, 0, -1}, {0, 0, 0}, {0, 0, 0.8}, {0, 0, 0}, 1.0, 0.4, true};
  EXPECT_DOUBLE_EQ(walton_collision(m, fast, 1.0).e, 0.7);
  // TC model: elastic and smooth; the tangential velocity and the spin are untouched.
  const Contact spin{{1, 0, 0}, {-1, 0.2, 0}, {1, 0, -4}, {0, 0, 0}, {0, 0, -2.6}, 1.0, 0.4, false};
  const auto el = walton_collision(m, spin, 1.0, true);
  EXPECT_DOUBLE_EQ(el.e, 1.0);
  EXPECT_DOUBLE_EQ(el.beta, -1.0);
  EXPECT_FALSE(el.sliding);
  expect_vec_near(spin.v1 + el.dv1, {0, 0.2, 0}, kTight, "v1* elastic");
  expect_vec_near(spin.v2 + el.dv2, {-1, 0, 0}, kTight, "v2* elastic");
  expect_vec_near(el.dw1, {0, 0, 0}, kTight, "dw1 elastic");
  // Frictionless material (mu = 0): beta = -1, no tangential impulse, no spin change.
  Material smooth = m;
  smooth.mu = 0.0;
  smooth.beta0 = -1.0;
  const auto sm = walton_collision(smooth, spin, 1.0);
  EXPECT_DOUBLE_EQ(sm.beta, -1.0);
  EXPECT_NEAR(sm.impulse.y, 0.0, 0.0);
  expect_vec_near(sm.dw1, {0, 0, 0}, 0.0, "dw1 smooth");
  // vs = 0 (pure head-on, no spin): treated as frictionless, beta = -1.
  const Contact head{{1, 0, 0}, {-1, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 1.0, 0.4, false};
  const auto hd = walton_collision(m, head, 1.0);
  EXPECT_DOUBLE_EQ(hd.beta, -1.0);
  EXPECT_FALSE(hd.sliding);
}

// ---------------------------------------------------------------------------------------------
// Random collisions, both regimes, grain-grain and grain-wall, random sigma and K.
// Checked per case:
//  * definitions: (v1* - v2*) . n = -e (v1 - v2) . n, and vs* (Eq. 3 after) = -beta vs (Eq. 3 before);
//    e and beta are those of Eqs. (7) and (8) recomputed from the inputs;
//  * momentum: m v1 + m v2 conserved (grain-grain);
//  * angular momentum about the contact point P = r1 - (sigma/2) n, per body:
//    L_k = (r_k - P) x v_k + I w_k is unchanged because each body's impulse acts at P
//    (r1 - P = (sigma/2) n, r2 - P = -(sigma/2) n); for the wall, the grain's L_1 is conserved;
//  * energy (derivation: dE_trans = J . v12 + |J|^2 / (2 m_eff) ... written out for the pair,
//    dE = J_n vn_s + J_n^2 + J_t . vs + (1 + 1/K) |J_t|^2 with J_n = -(1/2)(1+e) vn_s,
//    J_t = -(1/2) K (1+beta)/(1+K) vs, so dE = -(1/4)[(1 - e^2) vn^2 + K/(1+K) (1 - beta^2) vs^2];
//    for the wall the same with every impulse doubled and the energy in the wall's frame):
//      dE = -(m_eff / 2) [(1 - e^2) vn^2 + K/(1+K) (1 - beta^2) vs^2], m_eff = 1/2 pair, 1 wall;
//  * Coulomb: |J_t| <= mu |J_n|, with equality when sliding.
// ---------------------------------------------------------------------------------------------
TEST(EngineWaltonCollision, RandomDefinitionsAndConservation) {
  std::mt19937_64 rng(20040301);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto uni = [&](double a, double b) { return a + (b - a) * u(rng); };
  auto rvec = [&](double s) { return Vec3{uni(-s, s), uni(-s, s), uni(-s, s)}; };
  int n_sliding = 0, n_sticking = 0, n_wall = 0;
  constexpr int kCases = 20000;
  for (int k = 0; k < kCases; ++k) {
    Material m;
    m.e0 = uni(0.05, 1.0);
    m.beta0 = uni(-1.0, 1.0);
    m.mu = k % 10 == 0 ? 0.0 : uni(0.0, 1.5);
    m.law = k % 3 == 0 ? RestitutionLaw::Constant : RestitutionLaw::VelocityDependent;
    const bool wall = k % 2 == 1;
    const double sigma = uni(0.5, 2.0);
    const double K = k % 4 == 0 ? 0.4 : uni(0.1, 1.0);
    const double v_scale = uni(0.5, 2.0);
    Vec3 n = rvec(1.0);
    n = (1.0 / norm(n)) * n;
    // Relative velocity: approaching normal part, tangential part and spins on scales that put
    // cases on both sides of the sticking/sliding boundary.
    const double vt_scale = std::pow(10.0, uni(-2, 1)), w_scale = std::pow(10.0, uni(-2, 1));
    Vec3 v1 = rvec(vt_scale), v2 = wall ? Vec3{0, 0, uni(-2, 2)} : rvec(vt_scale);
    const double vn_want = std::pow(10.0, uni(-3, 0.7));
    v1 += (-vn_want - dot(v1 - v2, n)) * n;  // set (v1 - v2) . n = -vn_want
    const Vec3 w1 = rvec(w_scale) * (1.0 / sigma);
    const Vec3 w2 = wall ? Vec3{} : rvec(w_scale) * (1.0 / sigma);
    const Contact c{n, v1, w1, v2, w2, sigma, K, wall};
    const auto out = walton_collision(m, c, v_scale);

    // Reference coefficients from Eqs. (3), (7), (8).
    const double vn = -dot(v1 - v2, n);
    const Vec3 vs = surface_velocity(n, v1, w1, v2, w2, sigma);
    const double vs_mag = norm(vs);
    const double e_ref = m.law == RestitutionLaw::Constant
                             ? m.e0
                             : std::max(m.e0, 1 - (1 - m.e0) * std::pow(vn / v_scale, 0.75));
    double beta_ref = -1.0;
    if (m.mu > 0 && vs_mag > 0)
      beta_ref = std::min(m.beta0, -1 + m.mu * (1 + e_ref) * (1 + 1 / K) * vn / vs_mag);
    ASSERT_NEAR(out.e, e_ref, 1e-13);
    ASSERT_NEAR(out.beta, beta_ref, 1e-12 * (1 + std::abs(beta_ref)));
    ASSERT_NEAR(out.vn, vn, 1e-13 * (1 + vn));
    ASSERT_NEAR(out.vs, vs_mag, 1e-13 * (1 + vs_mag));
    const bool sliding_ref = m.mu > 0 && vs_mag > 0 && beta_ref < m.beta0;
    if (std::abs(beta_ref - m.beta0) > 1e-9) {
      EXPECT_EQ(out.sliding, sliding_ref) << "case " << k;
    }
    (out.sliding ? n_sliding : n_sticking)++;
    if (wall) ++n_wall;

    const Vec3 v1a = v1 + out.dv1, w1a = w1 + out.dw1;
    const Vec3 v2a = wall ? v2 : v2 + out.dv2, w2a = wall ? w2 : w2 + out.dw2;
    if (wall) {
      EXPECT_EQ(norm2(out.dv2), 0.0);
      EXPECT_EQ(norm2(out.dw2), 0.0);
    }
    const double scale = 1 + vn + vs_mag + norm(v1) + norm(v2);
    const double tol = 1e-12 * scale;
    // Definitions of e and beta.
    EXPECT_NEAR(dot(v1a - v2a, n), out.e * vn, tol) << "normal restitution, case " << k;
    const Vec3 vs_after = surface_velocity(n, v1a, w1a, v2a, w2a, sigma);
    expect_vec_near(vs_after, -out.beta * vs, tol, "tangential restitution");
    // Impulse bookkeeping: dv1 = J (unit mass), dv2 = -J.
    expect_vec_near(out.dv1, out.impulse, 0.0, "dv1 = J");
    if (!wall) {
      expect_vec_near(v1a + v2a, v1 + v2, tol, "linear momentum");
    }
    // Angular momentum about the contact point, per body.
    const double I = 0.25 * K * sigma * sigma;
    const Vec3 arm1 = (0.5 * sigma) * n, arm2 = (-0.5 * sigma) * n;
    expect_vec_near(cross(arm1, v1a) + I * w1a, cross(arm1, v1) + I * w1, tol * sigma,
                    "angular momentum of body 1 about the contact point");
    if (!wall) {
      expect_vec_near(cross(arm2, v2a) + I * w2a, cross(arm2, v2) + I * w2, tol * sigma,
                      "angular momentum of body 2 about the contact point");
    }
    // Energy (the wall's frame for the wall: its velocity is unchanged).
    auto energy = [&](const Vec3& a1, const Vec3& s1, const Vec3& a2, const Vec3& s2) {
      if (wall) return 0.5 * norm2(a1 - v2) + 0.5 * I * norm2(s1);
      return 0.5 * (norm2(a1) + norm2(a2)) + 0.5 * I * (norm2(s1) + norm2(s2));
    };
    const double m_eff = wall ? 1.0 : 0.5;
    const double dE_ref = -0.5 * m_eff *
                          ((1 - out.e * out.e) * vn * vn +
                           K / (1 + K) * (1 - out.beta * out.beta) * vs_mag * vs_mag);
    const double E0 = energy(v1, w1, v2, w2);
    EXPECT_NEAR(energy(v1a, w1a, v2a, w2a) - E0, dE_ref, 1e-12 * (1 + E0)) << "energy, case " << k;
    EXPECT_LE(dE_ref, 1e-15 * (1 + E0));
    // Coulomb's law.
    const double Jn = dot(out.impulse, n);
    const Vec3 Jt = out.impulse - Jn * n;
    EXPECT_GT(Jn, 0.0);
    // Rounding: the tangential part is extracted as J - (J.n) n (error ~ 1e-15 |J|), and J_t is
    // proportional to 1 + beta, which carries an absolute rounding error ~ eps when
    // beta = -1 + mu (1 + e)(1 + 1/K) vn / vs is close to -1 (relative error eps / (1 + beta)).
    const double rel = 1e-12 + 4e-16 / std::max(1 + out.beta, 1e-300);
    EXPECT_LE(norm(Jt), m.mu * std::abs(Jn) * (1 + rel) + 1e-14 * norm(out.impulse));
    if (out.sliding) {
      EXPECT_NEAR(norm(Jt), m.mu * std::abs(Jn), rel * m.mu * std::abs(Jn) + 1e-14 * norm(out.impulse));
    }
    // Spin changes are perpendicular to n (no torque about the normal).
    EXPECT_NEAR(dot(out.dw1, n), 0.0, tol / sigma);
  }
  // Both regimes and both kinds of contact were exercised.
  EXPECT_GT(n_sliding, kCases / 10);
  EXPECT_GT(n_sticking, kCases / 10);
  EXPECT_GT(n_wall, kCases / 3);
}
