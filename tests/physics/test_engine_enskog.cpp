// Equilibrium elastic smooth hard-sphere fluid against Enskog theory with the Carnahan-Starling
// contact value.
//
// References checked (sigma = m = 1, n = N / V, phi = n pi sigma^3 / 6):
//   g(sigma) = (1 - phi/2) / (1 - phi)^3                                  (Carnahan-Starling)
//   collision frequency per particle  omega_E = 4 sigma^2 n g(sigma) sqrt(pi T / m)
//       measured as 2 N_pair / (N dt)  (each pair collision involves two particles);
//   compressibility factor  Z = P / (n T) = 1 + 4 phi g(sigma)
//       with P from the virial theorem for impulsive forces:
//       P V = N T + (1 / (3 dt)) sum_collisions r_ij . J_i,
//       r_ij = r_i - r_j at contact and J_i the impulse on i. For repulsive hard-sphere collisions
//       J_i is along +r_ij, so every term is positive (= sigma |J|) and
//       Z = 1 + sum (r_ij . J_i) / (3 N T dt)   (Counters::virial is that sum).
//   T is measured from the kinetic energy, T = sum m |v - v_cm|^2 / (3 (N - 1)) (constant here).
// Both relations are exact in equilibrium given the true g(sigma); Carnahan-Starling's g(sigma)
// is within ~0.2% of the true value at phi <= 0.4, so a 1% tolerance tests the engine.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "physics_helpers.hpp"

using namespace osc;
using namespace osc::phys_test;

namespace {

struct Measured {
  double rate_ratio, z_ratio;          // measured / Enskog-CS
  double g_rate, g_virial;             // g(sigma) inferred from the rate and from Z
  double rate_sem, z_sem;              // relative standard errors of the means (block averages)
};

Measured measure(double phi, std::int64_t n, std::uint64_t seed) {
  const auto geo = bulk_box(n, phi);
  const double V = volume(geo), density = n / V;
  const auto s0 = sim::random_initial_state(geo, n, seed, std::sqrt(3.0), 0.0);  // T ~ 1
  sim::Engine eng(geo, all(smooth_elastic()), physics::Drive(0.0, 0.0), s0);
  const double T = temperature(eng.snapshot());
  const double omega = enskog_collision_frequency(density, T, phi);
  // Equilibrate: 100 collisions per grain melt the lattice and relax the structure.
  const double t_equil = 100.0 / omega;
  eng.advance_to(t_equil);
  eng.synchronize();
  // Measure in blocks; each block ~ 40 collisions per grain.
  const int blocks = 30;
  const double block_time = 40.0 / omega;
  std::vector<double> rates, zs;
  double t = t_equil;
  for (int b = 0; b < blocks; ++b) {
    const auto c0 = eng.counters();
    eng.advance_to(t + block_time);
    t += block_time;
    const auto c1 = eng.counters();
    const double T_now = temperature(eng.snapshot());
    EXPECT_NEAR(T_now, T, 1e-9 * T);  // elastic: T is constant
    rates.push_back(2.0 * static_cast<double>(c1.pair - c0.pair) / (n * block_time));
    zs.push_back(1.0 + (c1.virial - c0.virial) / (3.0 * n * T * block_time));
  }
  auto mean_sem = [](const std::vector<double>& x) {
    double m = 0.0;
    for (double v : x) m += v;
    m /= x.size();
    double var = 0.0;
    for (double v : x) var += (v - m) * (v - m);
    var /= (x.size() - 1);
    return std::pair{m, std::sqrt(var / x.size())};
  };
  const auto [rate, rate_err] = mean_sem(rates);
  const auto [z, z_err] = mean_sem(zs);
  EXPECT_TRUE(eng.find_overlaps(1e-9).empty());
  EXPECT_LT(eng.worst_collision_overlap().depth, 1e-9);
  std::printf("[enskog phi=%.2f N=%lld] T %.6f  pairs %llu  rate %.5f (Enskog-CS %.5f, ratio %.5f "
              "+- %.5f)  Z %.5f (CS %.5f, ratio %.5f +- %.5f)\n",
              phi, static_cast<long long>(n), T,
              static_cast<unsigned long long>(eng.counters().pair), rate, omega, rate / omega,
              rate_err / omega, z, z_cs(phi), z / z_cs(phi), z_err / z_cs(phi));
  // The same contact value from both routes: g = rate / (4 n sqrt(pi T)) = (Z - 1) / (4 phi).
  const double g_rate = rate / (4.0 * density * std::sqrt(kPi * T));
  const double g_virial = (z - 1.0) / (4.0 * phi);
  std::printf("[enskog phi=%.2f] g(sigma): CS %.5f  from rate %.5f  from virial %.5f\n", phi,
              g_contact_cs(phi), g_rate, g_virial);
  return {rate / omega, z / z_cs(phi), g_rate, g_virial, rate_err / rate, z_err / z};
}

}  // namespace

TEST(EngineEnskog, CollisionRateAndPressureAtPhi02) {
  const auto m = measure(0.2, 2000, 21);
  EXPECT_LT(m.rate_sem, 0.002);  // the statistics resolve well below the 1% tolerance
  EXPECT_LT(m.z_sem, 0.002);
  EXPECT_NEAR(m.rate_ratio, 1.0, 0.01);
  EXPECT_NEAR(m.z_ratio, 1.0, 0.01);
  EXPECT_NEAR(m.g_rate / m.g_virial, 1.0, 0.005);  // exact in equilibrium, whatever g is
}

TEST(EngineEnskog, CollisionRateAndPressureAtPhi04) {
  const auto m = measure(0.4, 2000, 22);
  EXPECT_LT(m.rate_sem, 0.002);
  EXPECT_LT(m.z_sem, 0.002);
  EXPECT_NEAR(m.rate_ratio, 1.0, 0.01);
  EXPECT_NEAR(m.z_ratio, 1.0, 0.01);
  EXPECT_NEAR(m.g_rate / m.g_virial, 1.0, 0.005);  // exact in equilibrium, whatever g is
}
