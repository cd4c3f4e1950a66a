#pragma once
// Every collision of an engine run checked from the grains' states alone, against Walton's rule
// as the paper states it (Moon, Swift & Swinney 2004, Eqs. 1-8), written here without the
// engine's code or its energy books (Counters::injected / dissipated are compared with these
// values, never used).
//
// How: the run is made once with the event log on (Engine::record_events) to learn when each
// collision happens, then replayed by a second, identical engine (the dynamics is deterministic:
// the replay's log must equal the first) that stops just before and just after every
// collision, while no other event touches the grains involved. Both states are carried in
// free flight to the collision time t. From them:
//   * contact: |r_i - r_j| = sigma (nearest periodic image), or the gap to the plate
//     z_p = A sin(2 pi f t), the lid z_p + h, a sidewall x = sigma/2 or L - sigma/2, is zero;
//     positions do not jump;
//   * momentum (pairs): dv_i + dv_j = 0; angular momentum about the contact point:
//     I dw_1 + (sigma/2) n x dv_1 = 0 (and the same for body 2 with -n);
//   * normal part, Eq. (4) with e from Eq. (7): the relative normal velocity at the contact goes
//     from -vn to +e vn, and the energy of the relative normal motion changes by
//         dE_n = -(1/2) m_r (1 - e^2) vn^2,      m_r = m/2 for a pair, m against a wall;
//     (against the plate and the lid a separation below kRestSpeed is raised to kRestSpeed, the
//     documented deviation of README, Robustness: dE_n = (1/2) m_r (kRestSpeed^2 - vn^2));
//   * tangential part, Eqs. (5)-(6) with beta from Eq. (8): the contact point's slip goes from
//     vs to -beta vs, and the rest of the kinetic energy changes by
//         dE_t = -(1/2) m_r K/(1+K) (1 - beta^2) |vs|^2;
//     the measured dE_t is the total change of sum (m v^2/2 + I w^2/2) in the wall's frame less
//     the measured normal part;
//   * work of a wall moving at u = (0, 0, A w cos(w t)) (plate, lid and sidewalls move with the
//     container): W = J . u with J = m dv, so dE_lab = W + dE_n + dE_t.
// A log record at which the states do not change is a stale prediction (the engine executes
// those as no-ops): their number must be Counters::stale (a collision the engine counted but
// did not apply would break that count); every other record must be a contact, checked above.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "physics_helpers.hpp"

namespace osc::phys_test {

struct AuditResult {
  std::size_t pairs = 0, walls = 0, stale = 0, sliding = 0, sticking = 0, floored = 0;
  double work = 0.0;        // sum of J . u over the wall collisions
  double loss_normal = 0.0;  // -sum dE_n (expected values)
  double loss_tangential = 0.0;
  double E_start = 0.0, E_end = 0.0;  // sum m v^2/2 + I w^2/2 + m g z from the states
  double worst = 0.0;                 // largest violation of any per-collision check
  sim::Counters counters;  // the engine's books at the end, injected/dissipated since the start
};

namespace audit_detail {
inline constexpr double kRestSpeed = 1e-3;
// Eq. (7), velocity scale sqrt(g sigma) (1 without gravity), and Eq. (8).
inline double eq7(const Material& m, double vn, double vscale) {
  if (m.law == RestitutionLaw::Constant) return m.e0;
  return std::max(m.e0, 1.0 - (1.0 - m.e0) * std::pow(vn / vscale, 0.75));
}
inline double eq8(const Material& m, double e, double vn, double vs, double K) {
  if (m.mu == 0.0 || vs == 0.0) return -1.0;
  return std::min(m.beta0, -1.0 + m.mu * (1.0 + e) * (1.0 + 1.0 / K) * vn / vs);
}
struct Body {
  Vec3 r, v, w;
};
// Free flight by dt under gravity g.
inline Body fly(Body b, double dt, double g) {
  b.r = b.r + dt * b.v - Vec3{0, 0, 0.5 * g * dt * dt};
  b.v = b.v - Vec3{0, 0, g * dt};
  return b;
}
}  // namespace audit_detail

// Runs `make()` (a fresh engine from the same initial state, materials and drive A sin(2 pi f t))
// to t_end and audits every collision. `tol` bounds every per-collision violation (velocities
// in sqrt(g sigma), energies in m g sigma).
inline AuditResult audit_collisions(const std::function<sim::Engine()>& make, double t_end,
                                    double A, double f, double tol = 1e-9) {
  using namespace audit_detail;
  using events::EventKind;
  std::vector<sim::Engine::Executed> log;
  {
    sim::Engine first = make();
    first.record_events(&log);
    first.advance_to(t_end);
  }
  std::vector<std::size_t> hits;  // the collision records (not cell crossings)
  for (std::size_t k = 0; k < log.size(); ++k)
    if (log[k].kind != EventKind::CellCrossing) hits.push_back(k);

  sim::Engine eng = make();
  std::vector<sim::Engine::Executed> replay;
  eng.record_events(&replay);
  const auto& geo = eng.geometry();
  const auto& mats = eng.materials();
  EXPECT_EQ(eng.drive().t_ref(), 0.0);
  EXPECT_EQ(eng.drive().phase_ref(), 0.0);
  EXPECT_EQ(mats.grains.tc + mats.plate.tc + mats.sidewalls.tc, 0.0) << "no TC model here";
  const double g = geo.gravity, R = 0.5 * geo.sigma, K = geo.K, I = K * R * R;
  const double w = 2.0 * std::numbers::pi * f;
  const double vscale = g > 0 ? std::sqrt(g * geo.sigma) : 1.0;
  auto energy = [&](const Snapshot& s) {
    double E = 0.0;
    for (std::size_t k = 0; k < s.r.size(); ++k)
      E += 0.5 * norm2(s.v[k]) + 0.5 * I * norm2(s.w[k]) + g * s.r[k].z;
    return E;
  };
  auto image = [&](Vec3 d) {
    if (!geo.walls_x) d.x -= geo.Lx * std::round(d.x / geo.Lx);
    if (!geo.walls_y) d.y -= geo.Ly * std::round(d.y / geo.Ly);
    if (geo.Lz > 0) d.z -= geo.Lz * std::round(d.z / geo.Lz);
    return d;
  };
  AuditResult res;
  res.E_start = energy(eng.snapshot());
  const sim::Counters c0 = eng.counters();  // make() may have run the engine already
  auto check = [&](double violation, const char* what, double t) {
    res.worst = std::max(res.worst, violation);
    EXPECT_LE(violation, tol) << what << " at t = " << t;
  };
  auto involves = [&](std::size_t a, std::size_t b) {
    const auto &x = log[a], &y = log[b];
    return x.i == y.i || x.i == y.j || (x.j >= 0 && (x.j == y.i || x.j == y.j));
  };
  for (std::size_t h = 0; h < hits.size(); ++h) {
    const auto& ev = log[hits[h]];
    const double t = ev.time;
    // Half the time to the nearest other collision record of the same grains.
    double gap = 1.0;
    if (h > 0)
      for (std::size_t q = h; q-- > 0 && t - log[hits[q]].time < 2.0 * gap;)
        if (involves(hits[q], hits[h])) gap = std::min(gap, 0.5 * (t - log[hits[q]].time));
    for (std::size_t q = h + 1; q < hits.size() && log[hits[q]].time - t < 2.0 * gap; ++q)
      if (involves(hits[q], hits[h])) gap = std::min(gap, 0.5 * (log[hits[q]].time - t));
    // Stop before it (after the previous stop) and after it (before any next collision record).
    double after = std::min(t + gap, t_end);
    if (h + 1 < hits.size()) after = std::min(after, t + 0.5 * (log[hits[h + 1]].time - t));
    const double before = std::max(eng.time(), t - gap);
    EXPECT_GT(t - before, 0.0) << "collision at t = " << t << " not isolated from the previous";
    EXPECT_GT(after - t, 0.0) << "collision at t = " << t << " not isolated from the next";
    eng.advance_to(before);
    const Snapshot s0 = eng.snapshot();
    eng.advance_to(after);
    const Snapshot s1 = eng.snapshot();
    const bool pair = ev.kind == EventKind::Collision;
    const int i = ev.i, j = ev.j;
    const Body a0 = fly({s0.r[i], s0.v[i], s0.w[i]}, t - before, g);
    const Body a1 = fly({s1.r[i], s1.v[i], s1.w[i]}, t - after, g);
    Body b0, b1;  // body 2: grain j, or the wall (its velocity u, no spin)
    const double U = A * w * std::cos(w * t), Zp = A * std::sin(w * t);
    Vec3 n;
    double contact_gap = 0.0;
    const Material* m = &mats.grains;
    if (pair) {
      b0 = fly({s0.r[j], s0.v[j], s0.w[j]}, t - before, g);
      b1 = fly({s1.r[j], s1.v[j], s1.w[j]}, t - after, g);
      const Vec3 d = image(a0.r - b0.r);
      n = d * (1.0 / norm(d));
      contact_gap = norm(d) - geo.sigma;
      check(norm(image(b1.r - b0.r)), "grain j jumped", t);
    } else {
      b0.v = b1.v = {0, 0, U};
      m = ev.kind == EventKind::Sidewall ? &mats.sidewalls : &mats.plate;
      if (ev.kind == EventKind::Plate) n = {0, 0, 1}, contact_gap = a0.r.z - R - Zp;
      if (ev.kind == EventKind::Lid) n = {0, 0, -1}, contact_gap = Zp + geo.lid - R - a0.r.z;
      if (ev.kind == EventKind::Sidewall) {
        const bool along_x = geo.walls_x && (!geo.walls_y || std::min(a0.r.x, geo.Lx - a0.r.x) <
                                                                  std::min(a0.r.y, geo.Ly - a0.r.y));
        const double x = along_x ? a0.r.x : a0.r.y, L = along_x ? geo.Lx : geo.Ly;
        const double s = x < 0.5 * L ? 1.0 : -1.0;
        n = along_x ? Vec3{s, 0, 0} : Vec3{0, s, 0};
        contact_gap = s > 0 ? x - R : L - R - x;
      }
    }
    check(norm(image(a1.r - a0.r)), "grain i jumped", t);
    // Contact-point velocities of the two material points (body 1 at -R n, body 2 at +R n).
    auto slip = [&](const Body& x, const Body& y) {
      return (x.v + cross(x.w, -R * n)) - (y.v + cross(y.w, R * n));
    };
    const Vec3 g0 = slip(a0, b0), g1 = slip(a1, b1);
    const double vn = -dot(g0, n);
    const Vec3 dv1 = a1.v - a0.v, dw1 = a1.w - a0.w;
    const double change =
        norm(dv1) + norm(dw1) + (pair ? norm(b1.v - b0.v) + norm(b1.w - b0.w) : 0.0);
    if (change < 1e-12 * (1.0 + norm(a0.v))) {  // a stale prediction, executed as a no-op
      ++res.stale;
      continue;
    }
    check(std::abs(contact_gap), "contact (distance sigma, or the wall's gap 0)", t);
    check(vn > 0.0 ? 0.0 : 1.0, "approaching at contact", t);
    const double m_r = pair ? 0.5 : 1.0;
    const double e = eq7(*m, vn, vscale);
    const Vec3 vs = g0 + vn * n;
    const double beta = eq8(*m, e, vn, norm(vs), K);
    if (m->mu > 0) ++(beta < m->beta0 ? res.sliding : res.sticking);
    double sep = e * vn;
    if (ev.kind == EventKind::Plate || ev.kind == EventKind::Lid) {
      if (sep < kRestSpeed) ++res.floored;
      sep = std::max(sep, kRestSpeed);
    }
    // Kinematics of Eqs. (4)-(6).
    check(std::abs(dot(g1, n) - sep), "normal velocity after (Eq. 4, e of Eq. 7)", t);
    const Vec3 vs1 = g1 - dot(g1, n) * n;
    check(norm(vs1 + beta * vs), "slip after (Eqs. 5-6, beta of Eq. 8)", t);
    check(norm(I * dw1 + R * cross(n, dv1)), "angular momentum of body 1 about the contact", t);
    if (pair) {
      check(norm(dv1 + (b1.v - b0.v)), "momentum", t);
      check(norm(I * (b1.w - b0.w) - R * cross(n, b1.v - b0.v)),
            "angular momentum of body 2 about the contact", t);
    }
    // Energies, in the frame of body 2's velocity u (for a pair the total; for a wall its frame).
    auto kinetic = [&](const Body& x, const Vec3& u) { return 0.5 * norm2(x.v - u) + 0.5 * I * norm2(x.w); };
    const Vec3 u = pair ? Vec3{} : Vec3{0, 0, U};
    const double dE = kinetic(a1, u) - kinetic(a0, u) + (pair ? kinetic(b1, u) - kinetic(b0, u) : 0.0);
    const double dEn_measured = 0.5 * m_r * (dot(g1, n) * dot(g1, n) - vn * vn);
    const double dEn = 0.5 * m_r * (sep * sep - vn * vn);
    const double dEt = -0.5 * m_r * K / (1.0 + K) * (1.0 - beta * beta) * norm2(vs);
    check(std::abs(dEn_measured - dEn), "normal energy change", t);
    check(std::abs((dE - dEn_measured) - dEt), "tangential energy change", t);
    res.loss_normal -= dEn;
    res.loss_tangential -= dEt;
    if (pair) {
      ++res.pairs;
    } else {
      ++res.walls;
      const double W = dot(dv1, u);  // J = m dv
      res.work += W;
      const double dE_lab = kinetic(a1, {}) - kinetic(a0, {});
      check(std::abs(dE_lab - (W + dEn + dEt)), "lab-frame energy change = wall work + losses", t);
    }
  }
  eng.advance_to(t_end);
  res.E_end = energy(eng.snapshot());
  const sim::Counters& c = eng.counters();
  res.counters = c;
  res.counters.injected -= c0.injected;
  res.counters.dissipated -= c0.dissipated;
  EXPECT_EQ(replay.size(), log.size()) << "the replay did not follow the same trajectory";
  EXPECT_EQ(res.stale, c.stale - c0.stale);
  EXPECT_EQ(res.pairs, c.pair - c0.pair);
  EXPECT_EQ(res.walls, c.plate + c.lid + c.sidewall - (c0.plate + c0.lid + c0.sidewall));
  return res;
}

}  // namespace osc::phys_test
