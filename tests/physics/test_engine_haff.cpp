// Homogeneous cooling of smooth inelastic hard spheres (constant e, mu = 0, g = 0): Haff's law.
//
// Reference (derived here; sigma = m = 1, 3D):
//   A pair collision with normal approach speed vn loses dE = (1 - e^2) m_eff vn^2 / 2 with
//   m_eff = m/2. Averaged over collisions of a Maxwellian gas, <vn^2>_coll = 4 T / m (the flux
//   weighted normal component of a relative velocity of variance 2T/m per axis), so each pair
//   collision removes (1 - e^2) T. There are N omega_E / 2 pair collisions per unit time, with
//   omega_E(T) = 4 sigma^2 n g(sigma) sqrt(pi T / m) the Enskog frequency per particle and
//   g(sigma) = (1 - phi/2)/(1 - phi)^3 (Carnahan-Starling). With E = 3 N T / 2:
//       dT/dt = -((1 - e^2) / 3) omega_E(T) T,   omega_E(T) = omega_E(T0) sqrt(T / T0),
//   whose solution is Haff's law
//       T(t) = T0 / (1 + t/t0)^2,   1/t0 = (1 - e^2) omega_E(T0) / 6,
//   and the collisions per particle up to t are  tau(t) = (6 / (1 - e^2)) ln(1 + t/t0).
//   Each collision's loss is audited from the states in the second test.
//   (The Sonine correction of the homogeneous cooling state, a2 ~ -0.015 at e = 0.9, changes
//   the cooling rate by 3 a2 / 16 ~ -0.3%: well within the tolerance.)
// Valid while the gas stays homogeneous: we stop at t = t0 (T = T0/4, ~22 collisions per
// particle), in a box of about 12 mean free paths, well before clustering sets in.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "collision_audit.hpp"
#include "physics_helpers.hpp"

using namespace osc;
using namespace osc::phys_test;

TEST(EngineHaff, HomogeneousCoolingFollowsHaffsLaw) {
  const double e = 0.9, phi = 0.05;
  const std::int64_t n = 3000;
  const auto geo = bulk_box(n, phi);
  const double density = n / volume(geo);
  const auto s0 = sim::random_initial_state(geo, n, 99, std::sqrt(3.0), 0.0);
  sim::Engine eng(geo, all(smooth_elastic()), physics::Drive(0.0, 0.0), s0);
  // Elastic equilibration first (the lattice start has no pairs at contact): 30 collisions
  // per grain.
  const double omega_start = enskog_collision_frequency(density, temperature(s0), phi);
  eng.advance_to(30.0 / omega_start);
  eng.synchronize();

  eng.set_materials(all(constant_e(e)));
  const double t_start = eng.time();
  const double T0 = temperature(eng.snapshot());
  const auto c0 = eng.counters();
  const double omega0 = enskog_collision_frequency(density, T0, phi);
  const double t0 = 6.0 / ((1.0 - e * e) * omega0);
  const double mfp = 1.0 / (std::sqrt(2.0) * kPi * density * g_contact_cs(phi));
  std::printf("[haff] N %lld  L %.2f (%.1f mean free paths)  T0 %.5f  omega_E(T0) %.4f  t0 %.4f\n",
              static_cast<long long>(n), geo.Lx, geo.Lx / mfp, T0, omega0, t0);

  double worst_T = 0.0, worst_tau = 0.0;
  const int samples = 20;
  for (int k = 1; k <= samples; ++k) {
    const double s = static_cast<double>(k) / samples;  // t / t0 in (0, 1]
    eng.advance_to(t_start + s * t0);
    const Snapshot snap = eng.snapshot();
    const double T = temperature(snap);
    const double haff = T0 / ((1.0 + s) * (1.0 + s));
    const double tau = 2.0 * static_cast<double>(eng.counters().pair - c0.pair) / n;
    const double tau_haff = 6.0 / (1.0 - e * e) * std::log(1.0 + s);
    worst_T = std::max(worst_T, std::abs(T / haff - 1.0));
    worst_tau = std::max(worst_tau, std::abs(tau / tau_haff - 1.0));
    if (k % 5 == 0)
      std::printf("[haff] t/t0 %.2f  T/T0 %.5f  Haff %.5f  ratio %.4f  coll/particle %.3f (Haff "
                  "%.3f)\n",
                  s, T / T0, haff / T0, T / haff, tau, tau_haff);
    // Momentum stays zero (homogeneous cooling has no mean flow).
    EXPECT_LT(norm(total_momentum(snap)), 1e-9);
  }
  std::printf("[haff] max |T/T_Haff - 1| = %.4f   max |tau/tau_Haff - 1| = %.4f\n", worst_T,
              worst_tau);
  EXPECT_LT(worst_T, 0.03);
  EXPECT_LT(worst_tau, 0.03);
  EXPECT_TRUE(eng.find_overlaps(1e-9).empty());
  EXPECT_LT(eng.worst_collision_overlap().depth, 1e-9);
}

// The cooling's mechanism, collision by collision (collision_audit.hpp): over the first 5% of t0
// every pair collision of the same gas reverses the normal relative velocity with e = 0.9 and
// loses (1/2) m_r (1 - e^2) vn^2 (m_r = m/2) and nothing else, and the kinetic energy of the
// states falls by exactly the sum of these losses.
TEST(EngineHaff, EveryCollisionLosesTheNormalEnergyOfConstantRestitution) {
  const double e = 0.9, phi = 0.05;
  const std::int64_t n = 3000;
  const auto geo = bulk_box(n, phi);
  const auto s0 = sim::random_initial_state(geo, n, 99, std::sqrt(3.0), 0.0);
  const double omega = enskog_collision_frequency(n / volume(geo), temperature(s0), phi);
  auto make = [&] {
    sim::Engine eng(geo, all(smooth_elastic()), physics::Drive(0.0, 0.0), s0);
    eng.advance_to(30.0 / omega);
    eng.synchronize();
    eng.set_materials(all(constant_e(e)));
    return eng;
  };
  const double t0 = 6.0 / ((1.0 - e * e) * omega);
  const auto a = audit_collisions(make, 30.0 / omega + 0.05 * t0, 0.0, 0.0);
  std::printf("[haff audit] pairs %zu  normal loss %.6e  tangential %.1e  dE %.6e  worst %.2e\n",
              a.pairs, a.loss_normal, a.loss_tangential, a.E_end - a.E_start, a.worst);
  EXPECT_GE(a.pairs, 1000u);
  EXPECT_EQ(a.loss_tangential, 0.0);
  EXPECT_NEAR(a.E_end - a.E_start, -a.loss_normal, 1e-9 * a.E_start);
}
