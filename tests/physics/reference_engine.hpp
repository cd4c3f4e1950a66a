#pragma once
// A deliberately simple, slow reference EDMD of the paper's system, written for the tests and
// sharing no code with src/ but the Walton parameters (osc::Material). It exists to check the
// engine (tests/physics/test_engine_reference.cpp): if both agree on the event sequence, the
// event times and the states, the engine's cell lists, local clocks, calendar, contact solvers
// and collision rule are all right, because nothing here uses them.
//
// What it does, and how differently from src/sim/engine.cpp:
//  * Every grain is kept at the common time t (no local clocks); free flight under gravity
//    z(t) = z + vz t - g t^2 / 2 is applied to all grains at every event.
//  * Contact times (pairs, plate, lid, sidewalls) come from one generic root finder on the gap
//    function: a fixed-step forward scan (step kScan) for the first sign change, and inside each
//    step a check of the gap's derivative for a minimum that dips below zero between two scan
//    points; then bisection to machine precision. No quadratic formula, no certified steps.
//    Every periodic image of a partner within reach is scanned (no minimum image, no cells).
//  * The collision rule is written from the paper's Eqs. (1)-(8) through the two constraints it
//    imposes at the contact point (Moon, Swift & Swinney 2004, Sec. III): the normal relative
//    velocity is reversed with factor e, Eq. (4) with e from Eq. (7); the relative surface
//    velocity is reversed with factor beta, Eqs. (5)-(6) with beta from Eq. (8); the impulse acts
//    at the contact point (linear and angular momentum about it are conserved). The impulse that
//    meets them is solved from the bodies' mobilities 1/m and R^2/I, for a grain and a wall
//    (infinite mass, no spin) alike.
//  * The plate and lid move as z = A sin(2 pi f t + phi0) (lid at offset h), the sidewalls with
//    them, vertically only. A plate or lid contact ends at a separation speed of at least
//    kRestSpeed (README, Robustness: the documented deviation from Eq. 7 for resting grains).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "core/config.hpp"  // osc::Material: the Walton parameters (the one shared definition)

namespace ref {

struct V3 {
  double x = 0, y = 0, z = 0;
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double len(V3 a) { return std::sqrt(dot(a, a)); }

struct Box {
  double Lx = 4, Ly = 4;
  bool walls_x = false, walls_y = false;  // rigid sidewalls instead of periodic
  double lid = 0;                         // lid height above the plate's mid-position; 0 = none
  double sigma = 1, K = 0.4, g = 1;       // diameter, I = K m sigma^2 / 4 (m = 1), gravity
  double A = 0, f = 0, phi0 = 0;          // plate z_p(t) = A sin(2 pi f t + phi0)
};

enum class Kind { Pair, Plate, Lid, Wall };
struct Event {
  Kind kind;
  int i, j;  // j: the partner grain of a pair, else -1
  double t;
};

// What the collisions exercised: Coulomb sliding (beta < beta0) or sticking (beta = beta0) in
// Eq. (8) (frictional materials only), and Eq. (7)'s velocity dependence (e > e0).
struct Stats {
  int sliding = 0, sticking = 0, eq7 = 0;
  Stats& operator+=(const Stats& o) {
    sliding += o.sliding, sticking += o.sticking, eq7 += o.eq7;
    return *this;
  }
};

struct State {
  double t = 0;
  std::vector<V3> r, v, w;
};

inline constexpr double kRestSpeed = 1e-3;
inline constexpr double kScan = 2e-4;  // scan step of the root finder [sqrt(sigma/g)]

// The first tau in (0, horizon] at which gap(tau) reaches 0 from above while closing
// (dgap < 0), or +inf. At tau = 0 a gap <= 0 that is closing counts as a contact now.
inline double first_contact(const std::function<double(double)>& gap,
                            const std::function<double(double)>& dgap, double horizon) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  double a = 0, ga = gap(0), da = dgap(0);
  if (ga <= 0 && da < 0) return 0;
  auto bisect_root = [&](double lo, double hi) {  // gap(lo) > 0 >= gap(hi)
    for (int k = 0; k < 200; ++k) {
      const double mid = 0.5 * (lo + hi);
      if (mid <= lo || mid >= hi) break;
      (gap(mid) > 0 ? lo : hi) = mid;
    }
    return hi;
  };
  while (a < horizon) {
    const double b = std::min(horizon, a + kScan);
    const double gb = gap(b), db = dgap(b);
    if (ga > 0 && gb <= 0) return bisect_root(a, b);
    if (ga > 0 && gb > 0 && da < 0 && db > 0) {  // a minimum inside: does it dip below 0?
      double lo = a, hi = b;
      for (int k = 0; k < 200; ++k) {
        const double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) break;
        (dgap(mid) < 0 ? lo : hi) = mid;
      }
      if (gap(lo) <= 0) return bisect_root(a, lo);
    }
    a = b, ga = gb, da = db;
  }
  return inf;
}

class Reference {
 public:
  Reference(const Box& box, const osc::Material& grains, const osc::Material& plate,
            const osc::Material& walls, State s)
      : box_(box), grains_(grains), plate_(plate), walls_(walls), s_(std::move(s)) {
    if (grains.tc > 0 || plate.tc > 0 || walls.tc > 0)
      throw std::invalid_argument("the reference engine has no TC model");
  }

  const State& state() const { return s_; }
  const std::vector<Event>& events() const { return events_; }
  const Stats& stats() const { return stats_; }

  // Runs every event up to t_end, then flies everyone to t_end.
  void run_to(double t_end) {
    while (true) {
      Event best{Kind::Pair, -1, -1, t_end};
      const int n = static_cast<int>(s_.r.size());
      for (int i = 0; i < n; ++i) {
        consider(best, Kind::Plate, i, -1, plate_gap(i, +1), t_end);
        if (box_.lid > 0) consider(best, Kind::Lid, i, -1, plate_gap(i, -1), t_end);
        if (box_.walls_x) {
          consider(best, Kind::Wall, i, 0, wall_gap(i, 0, false), t_end);
          consider(best, Kind::Wall, i, 1, wall_gap(i, 0, true), t_end);
        }
        if (box_.walls_y) {
          consider(best, Kind::Wall, i, 2, wall_gap(i, 1, false), t_end);
          consider(best, Kind::Wall, i, 3, wall_gap(i, 1, true), t_end);
        }
        for (int j = i + 1; j < n; ++j) pair_contacts(best, i, j);
      }
      if (best.i < 0) break;
      fly(best.t - s_.t);
      collide(best);
    }
    fly(t_end - s_.t);
  }

 private:
  struct Gap {
    std::function<double(double)> gap, dgap;
  };
  double omega() const { return 2 * std::numbers::pi * box_.f; }
  double plate_z(double t) const { return box_.A * std::sin(omega() * t + box_.phi0); }
  double plate_v(double t) const { return box_.A * omega() * std::cos(omega() * t + box_.phi0); }

  // The candidate kept in `best` is the earliest; `which` tells the wall (plate/lid: -1).
  void consider(Event& best, Kind kind, int i, int which, const Gap& g, double t_end) {
    const double dt = first_contact(g.gap, g.dgap, best.t - s_.t);
    if (s_.t + dt < best.t || (best.i < 0 && s_.t + dt <= t_end)) {
      best = {kind, i, -1, s_.t + dt};
      wall_which_ = which;
    }
  }

  Gap plate_gap(int i, int side) const {  // side +1: the plate below, -1: the lid above
    const V3 r = s_.r[i], v = s_.v[i];
    const double t0 = s_.t, R = 0.5 * box_.sigma, g = box_.g, off = side > 0 ? 0.0 : box_.lid;
    return {[=, this](double tau) {
              const double z = r.z + v.z * tau - 0.5 * g * tau * tau;
              return side * (z - off - plate_z(t0 + tau)) - R;
            },
            [=, this](double tau) { return side * (v.z - g * tau - plate_v(t0 + tau)); }};
  }
  Gap wall_gap(int i, int axis, bool upper) const {
    const double x = axis == 0 ? s_.r[i].x : s_.r[i].y, vx = axis == 0 ? s_.v[i].x : s_.v[i].y;
    const double L = axis == 0 ? box_.Lx : box_.Ly, R = 0.5 * box_.sigma;
    if (upper) return {[=](double tau) { return L - R - (x + vx * tau); }, [=](double) { return -vx; }};
    return {[=](double tau) { return x + vx * tau - R; }, [=](double) { return vx; }};
  }
  void pair_contacts(Event& best, int i, int j) {
    const V3 d0 = s_.r[i] - s_.r[j], dv = s_.v[i] - s_.v[j];  // gravity cancels
    const double horizon = best.t - s_.t, reach = len(dv) * horizon + box_.sigma;
    for (int ix = -1; ix <= 1; ++ix)
      for (int iy = -1; iy <= 1; ++iy) {
        if ((box_.walls_x && ix != 0) || (box_.walls_y && iy != 0)) continue;
        const V3 d = d0 + V3{ix * box_.Lx, iy * box_.Ly, 0};
        if (len(d) > reach) continue;  // cannot close the distance before `best`
        const double sigma = box_.sigma;
        const double dt = first_contact([=](double tau) { return len(d + tau * dv) - sigma; },
                                        [=](double tau) {
                                          const V3 x = d + tau * dv;
                                          return dot(x, dv) / len(x);
                                        },
                                        best.t - s_.t);
        if (s_.t + dt < best.t) {
          best = {Kind::Pair, i, j, s_.t + dt};
          image_ = {ix * box_.Lx, iy * box_.Ly, 0};
        }
      }
  }

  void fly(double dt) {
    for (std::size_t k = 0; k < s_.r.size(); ++k) {
      s_.r[k] = s_.r[k] + dt * s_.v[k] - V3{0, 0, 0.5 * box_.g * dt * dt};
      s_.v[k] = s_.v[k] - V3{0, 0, box_.g * dt};
    }
    s_.t += dt;
  }

  // Eq. (7) and Eq. (8) of the paper, the velocity scale sqrt(g sigma) (1 without gravity).
  static double restitution(const osc::Material& m, double vn, double vscale) {
    if (m.law == osc::RestitutionLaw::Constant) return m.e0;
    return std::max(m.e0, 1 - (1 - m.e0) * std::pow(vn / vscale, 0.75));
  }
  static double tangential(const osc::Material& m, double e, double vn, double vs, double K) {
    if (m.mu == 0 || vs == 0) return -1;  // smooth, or no slip to reverse
    return std::min(m.beta0, -1 + m.mu * (1 + e) * (1 + 1 / K) * vn / vs);
  }

  // Body 1 is grain i; body 2 is grain j or the wall. n points from body 2 to body 1.
  void collide(const Event& ev) {
    const double R = 0.5 * box_.sigma, I = box_.K * R * R;  // m = 1
    const int i = ev.i;
    V3 n, v2{0, 0, 0}, w2{0, 0, 0};
    const osc::Material* m = &grains_;
    const bool wall = ev.kind != Kind::Pair;
    if (ev.kind == Kind::Pair) {
      const V3 d = s_.r[i] - (s_.r[ev.j] - image_);
      n = (1 / len(d)) * d;
      v2 = s_.v[ev.j];
      w2 = s_.w[ev.j];
    } else {
      v2 = {0, 0, plate_v(s_.t)};  // every wall moves with the container, vertically
      m = ev.kind == Kind::Wall ? &walls_ : &plate_;
      if (ev.kind == Kind::Plate) n = {0, 0, 1};
      if (ev.kind == Kind::Lid) n = {0, 0, -1};
      if (ev.kind == Kind::Wall) {
        const double s = wall_which_ % 2 == 0 ? 1.0 : -1.0;
        n = wall_which_ < 2 ? V3{s, 0, 0} : V3{0, s, 0};
      }
    }
    // Velocities of the two material points at the contact (body 1 at -R n, body 2 at +R n).
    const V3 c1 = s_.v[i] + cross(s_.w[i], -R * n);
    const V3 c2 = v2 + cross(w2, R * n);
    const V3 g = c1 - c2;
    const double vn = -dot(g, n);  // > 0: approaching
    if (vn <= 0) throw std::runtime_error("reference: contact without approach");
    const V3 vs = g + vn * n;      // surface slip (Eq. 3), perpendicular to n
    const double vscale = box_.g > 0 ? std::sqrt(box_.g * box_.sigma) : 1.0;
    const double e = restitution(*m, vn, vscale);
    const double beta = tangential(*m, e, vn, len(vs), box_.K);
    if (m->mu > 0) ++(beta < m->beta0 ? stats_.sliding : stats_.sticking);
    if (e > m->e0) ++stats_.eq7;
    // Mobilities: a normal impulse Jn n changes g.n by Jn (1/m1 + 1/m2); a tangential impulse Jt
    // (perpendicular to n) changes the slip by Jt (1/m1 + 1/m2 + R^2/I1 + R^2/I2).
    const double inv_m = 1.0 + (wall ? 0.0 : 1.0);
    const double inv_t = inv_m + R * R / I + (wall ? 0.0 : R * R / I);
    double sep = e * vn;  // Eq. (4): g'.n = e vn
    if (wall && ev.kind != Kind::Wall) sep = std::max(sep, kRestSpeed);
    const V3 J = ((vn + sep) / inv_m) * n + (-(1 + beta) / inv_t) * vs;  // Eqs. (5)-(6): slip' = -beta slip
    s_.v[i] = s_.v[i] + J;
    s_.w[i] = s_.w[i] + (1 / I) * cross(-R * n, J);
    if (!wall) {
      s_.v[ev.j] = s_.v[ev.j] - J;
      s_.w[ev.j] = s_.w[ev.j] + (1 / I) * cross(R * n, -1.0 * J);
    }
    events_.push_back({ev.kind, ev.i, ev.kind == Kind::Pair ? ev.j : -1, ev.t});
  }

  Box box_;
  osc::Material grains_, plate_, walls_;
  State s_;
  std::vector<Event> events_;
  Stats stats_;
  int wall_which_ = -1;
  V3 image_{};
};

}  // namespace ref
