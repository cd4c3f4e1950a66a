// Conservation laws of the event-driven engine.
//
// References checked:
//  * Elastic collisions (e = 1) with beta = -1 (smooth) or beta = +1 (perfectly rough) conserve
//    the total kinetic energy E = sum_i (m v_i^2 / 2 + I w_i^2 / 2), I = K m sigma^2 / 4, and the
//    total linear momentum P = sum_i m v_i (g = 0, periodic box): E(t) = E(0), P(t) = P(0).
//  * Walton's collision rule (Eqs. 1-6) applies equal and opposite impulses at the contact point,
//    so the total angular momentum L = sum_i [(r_i - c) x m v_i + I w_i] about any point c is
//    conserved by every collision, elastic or not, and by free flight (g = 0).
//  * Perfectly rough elastic spheres (Pidduck's model) equipartition energy between the 3
//    translational and 3 rotational degrees of freedom: <E_rot> / <E_trans> -> 1.
//  * Every collision of a frictional, an inelastic smooth and a driven run, audited from the
//    states (collision_audit.hpp): Eqs. (4)-(8), momentum, angular momentum about the contact,
//    and Walton's energy change, normal part -(1/2) m_r (1 - e^2) vn^2 and tangential part
//    -(1/2) m_r K/(1+K) (1 - beta^2) |vs|^2, written in the test. Driven layer with gravity:
//    E_trans + E_rot + E_pot changes by the plate's work sum J . u (u the plate velocity,
//    computed in the test) less those losses; the engine's books must agree.
//  * Hard spheres never overlap: find_overlaps(1e-9) is empty at every synchronisation and the
//    deepest overlap seen at any collision is below 1e-9 sigma.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "collision_audit.hpp"
#include "physics_helpers.hpp"

using namespace osc;
using namespace osc::phys_test;

namespace {

struct BulkResult {
  double max_rel_energy_error = 0.0;
  double max_momentum_error = 0.0;
  double rot_over_trans_late = 0.0;  // time average over the second half
  std::uint64_t pairs = 0;
};

// N grains at volume fraction phi in a periodic box, run until `collisions` pair collisions.
BulkResult run_bulk_conservation(const Material& m, std::int64_t n, double phi,
                                 std::uint64_t collisions) {
  const auto geo = bulk_box(n, phi);
  const auto s0 = sim::random_initial_state(geo, n, 7, 1.0, 0.0);
  sim::Engine eng(geo, all(m), physics::Drive(0.0, 0.0), s0);
  const auto e0 = eng.energies();
  const double E0 = e0.translational + e0.rotational;
  const Vec3 P0 = total_momentum(eng.snapshot());
  EXPECT_EQ(e0.rotational, 0.0);

  BulkResult res;
  double t = 0.0, ratio_sum = 0.0;
  int ratio_count = 0, chunk = 0;
  // Mean free time ~ 1 / omega_E; step a couple of collisions per grain per chunk.
  const double dt = 2.0 / enskog_collision_frequency(n / volume(geo), 1.0 / 3.0, phi);
  while (eng.counters().pair < collisions) {
    t += dt;
    eng.advance_to(t);
    if (++chunk % 10 == 0) eng.synchronize();  // exercise the resynchronisation too
    const auto e = eng.energies();
    const double E = e.translational + e.rotational;
    res.max_rel_energy_error = std::max(res.max_rel_energy_error, std::abs(E - E0) / E0);
    const Vec3 dP = total_momentum(eng.snapshot()) - P0;
    res.max_momentum_error = std::max(res.max_momentum_error, norm(dP));
    if (eng.counters().pair > collisions / 2) {
      ratio_sum += e.rotational / e.translational;
      ++ratio_count;
    }
    EXPECT_TRUE(eng.find_overlaps(1e-9).empty()) << "overlap at t = " << t;
  }
  EXPECT_LT(eng.worst_collision_overlap().depth, 1e-9);
  res.pairs = eng.counters().pair;
  res.rot_over_trans_late = ratio_count > 0 ? ratio_sum / ratio_count : 0.0;
  // Elastic: the books show (rounding-level) zero loss too.
  EXPECT_LE(std::abs(eng.counters().dissipated), 1e-9 * E0);
  return res;
}

}  // namespace

TEST(EngineConservation, ElasticSmoothSpheresConserveEnergyAndMomentum) {
  const auto r = run_bulk_conservation(smooth_elastic(), 1500, 0.3, 1'000'000);
  std::printf("[smooth] pairs %llu  max |dE|/E %.3e  max |dP| %.3e\n",
              static_cast<unsigned long long>(r.pairs), r.max_rel_energy_error,
              r.max_momentum_error);
  EXPECT_GE(r.pairs, 1'000'000u);
  EXPECT_LE(r.max_rel_energy_error, 1e-9);
  EXPECT_LE(r.max_momentum_error, 1e-9);  // |P| scale: sqrt(N) * v_rms ~ 40
  // Smooth (beta = -1): the tangential impulse vanishes, J is parallel to n and n x J = 0, so
  // spins stay zero up to the rounding of n x (c n) (~1e-16 per collision).
  EXPECT_LT(r.rot_over_trans_late, 1e-20);
}

TEST(EngineConservation, ElasticRoughSpheresConserveEnergyMomentumAndEquipartition) {
  const auto r = run_bulk_conservation(rough_elastic(), 1500, 0.3, 1'000'000);
  std::printf("[rough] pairs %llu  max |dE|/E %.3e  max |dP| %.3e  <E_rot>/<E_trans> %.4f\n",
              static_cast<unsigned long long>(r.pairs), r.max_rel_energy_error,
              r.max_momentum_error, r.rot_over_trans_late);
  EXPECT_GE(r.pairs, 1'000'000u);
  EXPECT_LE(r.max_rel_energy_error, 1e-9);
  EXPECT_LE(r.max_momentum_error, 1e-9);
  // Equipartition of rough spheres: E_rot / E_trans -> 1 (3 + 3 quadratic degrees of freedom).
  // Fluctuations of the ratio for N = 1500 are ~3% per sample; averaged over the second half.
  EXPECT_NEAR(r.rot_over_trans_late, 1.0, 0.05);
}

// Every collision audited from the states (collision_audit.hpp: Walton's rule, Eqs. 4-8, and
// its energy change written in the test). Elastic rough grains with finite friction (e = 1,
// beta0 = 0.6, mu = 0.5, g = 0): the normal part loses nothing, the tangential part loses
// (1/2) m_r K/(1+K) (1 - beta^2) |vs|^2 in each collision, sticking (beta = beta0) and sliding
// (beta < beta0) alike; the total kinetic energy of the states falls by exactly the sum, and the
// engine's books agree.
TEST(EngineConservation, FrictionalElasticCollisionsLoseWaltonsTangentialEnergy) {
  const std::int64_t n = 300;
  const auto geo = bulk_box(n, 0.3);
  const auto s0 = sim::random_initial_state(geo, n, 11, 1.0, 0.0);
  const auto m = constant_e(1.0, 0.5, 0.6);
  const auto a = audit_collisions(
      [&] { return sim::Engine(geo, all(m), physics::Drive(0.0, 0.0), s0); }, 30.0, 0.0, 0.0);
  const double dE = a.E_end - a.E_start;
  std::printf("[audit mu=0.5 e=1] pairs %zu (%zu sliding, %zu sticking)  E0 %.4f  dE %.6e  "
              "tangential loss %.6e  normal loss %.1e  books %.6e  worst %.2e\n",
              a.pairs, a.sliding, a.sticking, a.E_start, dE, a.loss_tangential, a.loss_normal,
              a.counters.dissipated, a.worst);
  EXPECT_GE(a.pairs, 5000u);
  EXPECT_GE(a.sliding, 500u);
  EXPECT_GE(a.sticking, 500u);
  EXPECT_EQ(a.loss_normal, 0.0);
  EXPECT_GT(a.loss_tangential, 0.05 * a.E_start);  // the rough gas cools measurably
  EXPECT_NEAR(dE, -a.loss_tangential, 1e-9 * a.E_start);
  EXPECT_NEAR(a.counters.dissipated, a.loss_tangential, 1e-9 * a.E_start);
}

// Smooth grains (mu = 0) with Eq. (7), e0 = 0.7: only the normal part loses energy,
// (1/2) m_r (1 - e^2) vn^2 per collision, e depending on vn; the tangential part nothing.
TEST(EngineConservation, SmoothInelasticCollisionsLoseWaltonsNormalEnergy) {
  const std::int64_t n = 300;
  const auto geo = bulk_box(n, 0.2);
  const auto s0 = sim::random_initial_state(geo, n, 13, 1.0, 0.0);
  Material m = paper_material();
  m.mu = 0.0;
  const auto a = audit_collisions(
      [&] { return sim::Engine(geo, all(m), physics::Drive(0.0, 0.0), s0); }, 30.0, 0.0, 0.0);
  const double dE = a.E_end - a.E_start;
  std::printf("[audit smooth Eq. 7] pairs %zu  E0 %.4f  dE %.6e  normal loss %.6e  tangential "
              "loss %.1e  books %.6e  worst %.2e\n",
              a.pairs, a.E_start, dE, a.loss_normal, a.loss_tangential, a.counters.dissipated,
              a.worst);
  EXPECT_GE(a.pairs, 2000u);
  EXPECT_EQ(a.loss_tangential, 0.0);
  EXPECT_GT(a.loss_normal, 0.2 * a.E_start);
  EXPECT_NEAR(dE, -a.loss_normal, 1e-9 * a.E_start);
  EXPECT_NEAR(a.counters.dissipated, a.loss_normal, 1e-9 * a.E_start);
}

// A cluster of grains expanding into a large periodic box, stopped before any grain reaches the
// box edge: orbital + spin angular momentum about the box centre is conserved by frictional
// inelastic collisions (paper materials) and by perfectly rough elastic ones.
TEST(EngineConservation, AngularMomentumOfAnIsolatedClusterIsConserved) {
  for (const Material& m : {paper_material(), rough_elastic(), constant_e(0.8, 0.3, 0.2)}) {
    sim::Geometry small;
    small.Lx = small.Ly = small.Lz = 4.6;
    small.gravity = 0.0;
    auto s0 = sim::random_initial_state(small, 64, 3, 2.0, 0.0);
    sim::Geometry geo = small;
    geo.Lx = geo.Ly = geo.Lz = 80.0;
    const Vec3 c{40.0, 40.0, 40.0};
    for (auto& r : s0.r) r += c - Vec3{2.3, 2.3, 2.3};
    // The initial random velocities: converge the cluster a little so that grains collide.
    for (std::size_t k = 0; k < s0.r.size(); ++k) s0.v[k] += (c - s0.r[k]) * 0.5;
    sim::Engine eng(geo, all(m), physics::Drive(0.0, 0.0), s0);
    const double I = 0.25 * geo.K;
    auto angular = [&](const Snapshot& s) {
      Vec3 L;
      for (std::size_t k = 0; k < s.r.size(); ++k) L += cross(s.r[k] - c, s.v[k]) + I * s.w[k];
      return L;
    };
    auto max_extent = [&](const Snapshot& s) {
      double d = 0.0;
      for (const auto& r : s.r)
        d = std::max({d, std::abs(r.x - c.x), std::abs(r.y - c.y), std::abs(r.z - c.z)});
      return d;
    };
    const Vec3 L0 = angular(eng.snapshot());
    double worst = 0.0, t = 0.0;
    while (true) {
      t += 0.05;
      eng.advance_to(t);
      const Snapshot s = eng.snapshot();
      if (max_extent(s) > 30.0) break;  // before any periodic image can matter
      worst = std::max(worst, norm(angular(s) - L0));
      ASSERT_LT(t, 1000.0);
    }
    const double rot = eng.energies().rotational;
    std::printf("[cluster e0=%.2f mu=%g] pairs %llu  |L0| %.3f  max |L - L0| %.3e  E_rot %.3e\n",
                m.e0, m.mu, static_cast<unsigned long long>(eng.counters().pair), norm(L0), worst,
                rot);
    EXPECT_GE(eng.counters().pair, 60u);
    EXPECT_GT(rot, 0.0);  // friction exchanged translational and rotational momentum
    EXPECT_LT(worst, 1e-11);
  }
}

// Energy balance of a driven frictional layer (paper materials, Gamma = 3, f* = 0.3), from the
// states: E_trans + E_rot + E_pot changes by the plate's work sum J . u (J = m dv measured at each
// plate collision, u = A w cos(w t) computed here) less Walton's losses of every collision
// (normal and tangential parts, collision_audit.hpp), each collision audited on its own; the
// engine's injected/dissipated books must agree with these independent sums.
TEST(EngineConservation, DrivenLayerEnergyBalanceFromStates) {
  const std::int64_t n = 150;
  const double Lx = 10.0, Ly = 10.0;
  const auto geo = layer_box(Lx, Ly);
  const auto drive = drive_from(3.0, 0.3, rest_depth(n, Lx, Ly));
  const auto s0 = sim::random_initial_state(geo, n, 5, 0.5, drive.amplitude());
  const double A = drive.amplitude(), f = drive.frequency();
  const auto a = audit_collisions(
      [&] { return sim::Engine(geo, all(paper_material()), drive, s0); }, 15.0 / f, A, f);
  const double dE = a.E_end - a.E_start, predicted = a.work - a.loss_normal - a.loss_tangential;
  std::printf("[audit driven] pairs %zu  walls %zu (%zu floored)  %zu sliding %zu sticking  "
              "work %.5e (books %.5e)  losses %.5e + %.5e (books %.5e)  dE %.6e  predicted %.6e  "
              "worst %.2e\n",
              a.pairs, a.walls, a.floored, a.sliding, a.sticking, a.work, a.counters.injected,
              a.loss_normal, a.loss_tangential, a.counters.dissipated, dE, predicted, a.worst);
  EXPECT_GT(a.work, 1.0 * n);  // the plate did real work
  EXPECT_GE(a.walls, 1000u);
  EXPECT_GE(a.pairs, 5000u);
  EXPECT_GT(a.loss_tangential, 0.0);
  EXPECT_NEAR(dE, predicted, 1e-9 * a.work);
  EXPECT_NEAR(a.counters.injected, a.work, 1e-9 * a.work);
  EXPECT_NEAR(a.counters.dissipated, a.loss_normal + a.loss_tangential, 1e-9 * a.work);
}

// A driven frictional layer stays free of overlaps (Gamma = 3, f* = 0.3, 40 cycles).
TEST(EngineConservation, DrivenLayerHasNoOverlaps) {
  const std::int64_t n = 500;
  const double Lx = 20.0, Ly = 20.0;
  const auto geo = layer_box(Lx, Ly);
  const auto drive = drive_from(3.0, 0.3, rest_depth(n, Lx, Ly));
  const auto s0 = sim::random_initial_state(geo, n, 5, 0.5, drive.amplitude());
  sim::Engine eng(geo, all(paper_material()), drive, s0);
  const double period = 1.0 / drive.frequency();
  const int cycles = 40, checks_per_cycle = 8;
  for (int k = 1; k <= cycles * checks_per_cycle; ++k) {
    eng.advance_to(k * period / checks_per_cycle);
    eng.synchronize();
    const auto ov = eng.find_overlaps(1e-9);
    ASSERT_TRUE(ov.empty()) << "overlap " << ov[0].depth << " between " << ov[0].i << " and "
                            << ov[0].j << " at t = " << ov[0].time;
  }
  const auto& c = eng.counters();
  std::printf("[driven] A %.4f f %.4f  collisions/grain/cycle %.1f  worst overlap %.3e\n",
              drive.amplitude(), drive.frequency(),
              static_cast<double>(c.collisions()) / n / cycles, eng.worst_collision_overlap().depth);
  EXPECT_GT(c.plate, 1000u);
  EXPECT_LT(eng.worst_collision_overlap().depth, 1e-9);
  // Grains stay above the plate (find_overlaps checked the plate gap) and keep spinning.
  EXPECT_GT(eng.energies().rotational, 0.0);
}
