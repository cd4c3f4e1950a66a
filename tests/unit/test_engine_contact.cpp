// Tests of the time-of-contact solvers in src/physics/contact.hpp: pair_contact_time,
// plane_contact_time, oscillating_plane_contact_time, linear_exit_time, vertical_exit_time.
//
// Reference: brute force. Every solver is compared with a fine scan of the gap function in time
// (step h), with a dip check inside each step (a golden-section search for the interval's minimum
// whenever the samples are within the curvature bound M h^2 / 8 of zero, so roots of grazing
// contacts between samples are not missed), followed by bisection to 1e-15 in time. The event
// definition is the one of contact.hpp (Bannerman et al. 2014): a contact is the first time the
// gap reaches zero while the bodies approach; overlapping and approaching -> 0, receding -> none.
// The plate gap is gap(t) = side (z + vz t - g t^2/2 - offset - A sin(phase0 + w t)) - radius.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "core/vec3.hpp"
#include "physics/contact.hpp"

using osc::Vec3;
using osc::physics::kNever;
using osc::physics::linear_exit_time;
using osc::physics::OscillatingPlane;
using osc::physics::oscillating_plane_contact_time;
using osc::physics::pair_contact_time;
using osc::physics::plane_contact_time;
using osc::physics::vertical_exit_time;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();

using Fn = std::function<double(double)>;

// Minimum of f on [a, b] by golden-section search (f smooth and, on a short interval, unimodal).
double golden_min_arg(const Fn& f, double a, double b) {
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - r * (b - a), d = a + r * (b - a);
  double fc = f(c), fd = f(d);
  for (int it = 0; it < 200 && b - a > 1e-16 * (1 + std::abs(a)); ++it) {
    if (fc < fd) {
      b = d; d = c; fd = fc; c = b - r * (b - a); fc = f(c);
    } else {
      a = c; c = d; fc = fd; d = a + r * (b - a); fd = f(d);
    }
  }
  const double m = 0.5 * (a + b);
  double best = m, fb = f(m);
  if (f(a) < fb) { best = a; fb = f(a); }
  if (f(b) < fb) best = b;
  return best;
}

// Bisection for the sign change of f on [a, b] with f(a) > 0 >= f(b).
double bisect(const Fn& f, double a, double b) {
  for (int it = 0; it < 400 && b - a > 1e-15 * (1 + std::abs(a)); ++it) {
    const double m = 0.5 * (a + b);
    if (m <= a || m >= b) break;
    (f(m) > 0 ? a : b) = m;
  }
  return b;
}

// First time in [t0, t1] at which gap (> 0 at t0) reaches 0, scanning with step h and checking
// for dips inside each step; curvature bounds |gap''| (for the dip test). kInf if none.
double first_root_scan(const Fn& gap, double t0, double t1, double h, double curvature) {
  double a = t0, fa = gap(a);
  if (!(fa > 0)) return t0;
  const double dip = 0.125 * curvature * h * h;
  while (a < t1) {
    const double b = std::min(a + h, t1);
    const double fb = gap(b);
    if (fb <= 0) return bisect(gap, a, b);
    if (std::min(fa, fb) <= dip * 1.01 + 1e-300) {
      const double m = golden_min_arg(gap, a, b);
      if (gap(m) <= 0) return bisect(gap, a, m);
    }
    a = b;
    fa = fb;
    if (b >= t1) break;
  }
  return kInf;
}

}  // namespace

// =============================================================================================
// pair_contact_time: |r + v t| = sigma with r . v < 0.
// =============================================================================================

// Hand values. Head-on, r = (3, 0, 0), v = (-1, 0, 0), sigma = 1: |3 - t| = 1 -> t = 2.
// Impact parameter b = 0.6 (r = (4, 0.6, 0), v = (-2, 0, 0)): contact when x = sqrt(1 - 0.36) = 0.8,
// (4 - 0.8) / 2 = 1.6. Overlapping and approaching -> 0; receding or tangential -> never;
// missing (b = 1.2) -> never; v = 0 -> never.
TEST(EngineContactPair, HandValues) {
  EXPECT_NEAR(pair_contact_time({3, 0, 0}, {-1, 0, 0}, 1.0), 2.0, 1e-15);
  EXPECT_NEAR(pair_contact_time({4, 0.6, 0}, {-2, 0, 0}, 1.0), 1.6, 1e-15);
  EXPECT_NEAR(pair_contact_time({0, 0, 5}, {0, 0, -2}, 2.0), 1.5, 1e-15);  // sigma = 2
  EXPECT_EQ(pair_contact_time({0.99, 0, 0}, {-1, 0, 0}, 1.0), 0.0);
  EXPECT_EQ(pair_contact_time({1.0, 0, 0}, {-1e-9, 0, 0}, 1.0), 0.0);  // touching, approaching
  EXPECT_EQ(pair_contact_time({0.99, 0, 0}, {1, 0, 0}, 1.0), kNever);   // overlapping, receding
  EXPECT_EQ(pair_contact_time({3, 0, 0}, {1, 0, 0}, 1.0), kNever);
  EXPECT_EQ(pair_contact_time({3, 0, 0}, {0, 1, 0}, 1.0), kNever);     // tangential
  EXPECT_EQ(pair_contact_time({4, 1.2, 0}, {-2, 0, 0}, 1.0), kNever);  // miss
  EXPECT_EQ(pair_contact_time({3, 0, 0}, {0, 0, 0}, 1.0), kNever);
}

// Thousands of random cases against the brute-force scan of |r + v t|^2 - sigma^2, including
// grazing contacts whose impact parameter is within 1e-6 of sigma on either side.
TEST(EngineContactPair, RandomAgainstBruteForce) {
  std::mt19937_64 rng(1234);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto uni = [&](double a, double b) { return a + (b - a) * u(rng); };
  int n_hit = 0, n_miss = 0, n_graze_hit = 0;
  for (int k = 0; k < 4000; ++k) {
    const double sigma = uni(0.5, 2.0);
    Vec3 v{uni(-1, 1), uni(-1, 1), uni(-1, 1)};
    const double speed = std::pow(10.0, uni(-2, 1));
    v = (speed / norm(v)) * v;
    const Vec3 vhat = (1.0 / speed) * v;
    // Impact parameter: uniform, or grazing within 1e-6 sigma (either side).
    double bimp;
    const bool grazing = k % 3 == 0;
    if (grazing) bimp = sigma * (1 + uni(-1e-6, 1e-6));
    else bimp = uni(0, 1.5 * sigma);
    Vec3 perp = cross(vhat, Vec3{uni(-1, 1), uni(-1, 1), uni(-1, 1)});
    perp = (1.0 / norm(perp)) * perp;
    const double along = uni(1.05, 20.0) * sigma;  // distance before the closest approach
    const Vec3 r = bimp * perp - along * vhat;
    const double t_closest = along / speed;
    const double t = pair_contact_time(r, v, sigma);
    // The gap in long double (the reference must be more precise than the solver).
    const Fn gap = [&](double s) {
      const long double x = (long double)r.x + (long double)v.x * s,
                        y = (long double)r.y + (long double)v.y * s,
                        z = (long double)r.z + (long double)v.z * s;
      return static_cast<double>(x * x + y * y + z * z - (long double)sigma * sigma);
    };
    // Scan to a bit beyond the closest approach, step 1e-4 of the time scale sigma / speed
    // (the dip check covers the short chord of grazing cases).
    const double ref = first_root_scan(gap, 0.0, t_closest * 1.01 + sigma / speed,
                                       1e-4 * sigma / speed, 2 * speed * speed);
    if (ref == kInf) {
      // The brute force finds no root; the solver may only report one for a contact so grazing
      // that the chord is below the scan's resolution (min gap within rounding of zero).
      if (t != kNever) {
        EXPECT_LE(std::abs(bimp - sigma), 1e-12 * sigma) << "case " << k;
      }
      ++n_miss;
    } else {
      ASSERT_NE(t, kNever) << "missed contact, case " << k << " b/sigma - 1 = " << bimp / sigma - 1;
      // Root precision: the root is ill-conditioned for grazing contacts (slope |dgap/dt| small).
      // The solver's inputs r, v are exact but its arithmetic rounds |r|^2, r.v, |v|^2 at
      // relative eps: a gap error of order eps |r|^2, i.e. a time error eps |r|^2 / slope.
      const double slope = std::abs(2 * dot(r + ref * v, v));
      const double tol = 1e-13 * (1 + ref) + 16 * 2.2e-16 * (norm2(r) + sigma * sigma) / std::max(slope, 1e-300);
      EXPECT_NEAR(t, ref, tol) << "case " << k;
      ++n_hit;
      if (grazing) ++n_graze_hit;
    }
  }
  EXPECT_GT(n_hit, 1000);
  EXPECT_GT(n_miss, 500);
  EXPECT_GT(n_graze_hit, 300);
}

// Overlapping (by up to 1e-3 sigma) and approaching -> 0; overlapping and receding -> never;
// any receding pair -> never.
TEST(EngineContactPair, OverlapAndReceding) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    Vec3 r{u(rng), u(rng), u(rng)};
    Vec3 v{u(rng), u(rng), u(rng)};
    const double d = 1.0 - 1e-3 * (0.5 + 0.5 * u(rng));
    r = (d / norm(r)) * r;
    if (dot(r, v) == 0) continue;
    const double t = pair_contact_time(r, v, 1.0);
    if (dot(r, v) < 0) {
      EXPECT_EQ(t, 0.0);
    } else {
      EXPECT_EQ(t, kNever);
    }
    // Far apart and receding.
    const Vec3 far = 5.0 * r;
    if (dot(far, v) > 0) {
      EXPECT_EQ(pair_contact_time(far, v, 1.0), kNever);
    }
  }
}

// plane_contact_time: gap / closing speed for a fixed plane; touching-or-overlapping and closing
// -> 0; opening or parallel -> never.
TEST(EngineContactPlane, HandValues) {
  EXPECT_DOUBLE_EQ(plane_contact_time(3.0, 1.5), 2.0);
  EXPECT_EQ(plane_contact_time(0.0, 1.0), 0.0);
  EXPECT_EQ(plane_contact_time(-1e-12, 1.0), 0.0);
  EXPECT_EQ(plane_contact_time(3.0, 0.0), kNever);
  EXPECT_EQ(plane_contact_time(3.0, -1.0), kNever);
  EXPECT_EQ(plane_contact_time(-1e-12, -1.0), kNever);
}

// =============================================================================================
// oscillating_plane_contact_time
// =============================================================================================
namespace {

struct PlateCase {
  double z, vz, g, radius;
  OscillatingPlane p;
  double horizon;
};

// The exact gap of a case (its double inputs taken as exact), evaluated in long double and
// written without cancellation near t = 0: sin(phase0 + w t) - sin(phase0) =
// 2 cos(phase0 + w t / 2) sin(w t / 2). The solver itself works in double, so its gap carries
// rounding noise of order eps (|z| + |A| + ...); the reference must not.
using LD = long double;
LD exact_gap(const PlateCase& c, double t) {
  const LD s = c.p.side, A = c.p.A, w = c.p.omega, ph = c.p.phase0, T = t;
  const LD d0 = LD(c.z) - LD(c.p.offset) - A * std::sin(ph);
  const LD d = d0 + LD(c.vz) * T - 0.5L * LD(c.g) * T * T -
               2.0L * A * std::cos(ph + 0.5L * w * T) * std::sin(0.5L * w * T);
  return s * d - LD(c.radius);
}
LD exact_rate(const PlateCase& c, double t) {
  const LD s = c.p.side, A = c.p.A, w = c.p.omega, T = t;
  return s * (LD(c.vz) - LD(c.g) * T - A * w * std::cos(LD(c.p.phase0) + w * T));
}
LD exact_accel(const PlateCase& c, double t) {
  const LD s = c.p.side, A = c.p.A, w = c.p.omega, T = t;
  return s * (-LD(c.g) + A * w * w * std::sin(LD(c.p.phase0) + w * T));
}
double plate_gap(const PlateCase& c, double t) { return static_cast<double>(exact_gap(c, t)); }
double plate_gap_rate(const PlateCase& c, double t) { return static_cast<double>(exact_rate(c, t)); }
double plate_gap_accel(const PlateCase& c, double t) { return static_cast<double>(exact_accel(c, t)); }

// Size of the rounding noise in the solver's (double) gap at time t, plus its contact tolerance
// 1e-13: the resolution below which no solver in double can tell contact from no contact.
double gap_noise(const PlateCase& c, double t) {
  const double scale = std::abs(c.z) + std::abs(c.vz * t) + 0.5 * c.g * t * t + std::abs(c.p.A) +
                       std::abs(c.p.offset) + c.radius;
  return 1e-13 + 64 * std::numeric_limits<double>::epsilon() * scale;
}

// Brute-force reference: the first time t >= 0 with gap(t) <= 0 while approaching (gap' < 0),
// for the exact gap. kInf if none before the scan ends. If skip_initial_overlap, a rounding-level
// overlap at t = 0 is ignored and the scan starts where the gap has opened.
// A root can only occur while the grain's centre is within the slab the plane can reach; once the
// grain has passed the far side of that slab (fallen below the plate's lowest position + radius:
// the gap has changed sign by then; or, for the lid, fallen back below the lid's lowest
// position - radius: it can never close again) the scan ends.
double plate_reference(const PlateCase& c, bool skip_initial_overlap = false) {
  const double s = c.p.side;
  const double w = c.p.omega, A = std::abs(c.p.A);
  const double T = w > 0 ? 2 * kPi / w : 10.0;
  const double M = std::abs(c.g) + A * w * w;
  double t_start = 0.0;
  if (exact_gap(c, 0.0) <= 0) {
    if (!skip_initial_overlap) {
      if (exact_rate(c, 0.0) < 0) return 0.0;
      if (exact_rate(c, 0.0) == 0 && exact_accel(c, 0.0) < 0) return 0.0;
    }
    // Overlapping (by rounding) and receding: follow it geometrically until either the gap opens
    // or (still overlapping) the bodies turn to approach: that turning point is the contact.
    double prev = 0.0;
    for (t_start = 1e-16; t_start < 1.0; prev = t_start, t_start *= 1.5) {
      if (exact_gap(c, t_start) > 0) break;
      if (!skip_initial_overlap && exact_rate(c, t_start) < 0)
        return bisect([&](double t) { return plate_gap_rate(c, t); }, prev, t_start);
    }
    if (exact_gap(c, t_start) <= 0) {
      ADD_FAILURE() << "reference: the gap does not open";
      return kInf;
    }
  }
  // End of the scan: the grain centre passes the far side of the slab, level L.
  const double L = s > 0 ? c.p.offset - A + c.radius : c.p.offset - A - c.radius;
  double t_end;
  if (c.g > 0) {
    const double disc = c.vz * c.vz + 2 * c.g * (c.z - L);
    if (disc < 0) return kInf;  // (lid) the grain never rises to the lid's lowest position
    t_end = (c.vz + std::sqrt(disc)) / c.g;
  } else {
    t_end = 200.0;
  }
  t_end = std::min(t_end * (1 + 1e-12) + 1e-12, c.horizon == kInf ? kInf : c.horizon * 1.001 + 1e-6);
  return first_root_scan([&](double t) { return plate_gap(c, t); }, t_start, t_end, 1e-4 * T, M);
}

int g_near_contacts = 0;  // early answers accepted as contacts within the resolution

// Compares the solver with the reference; returns the solver's answer.
//  * never a miss: a reference root within the horizon must be found;
//  * never late: the answer is at most the reference root plus the time the gap takes to change
//    by the resolution gap_noise (noise / approach speed, or sqrt(noise / curvature) if grazing);
//  * early only as a contact within the resolution: |gap| <= 10 noise and not receding.
double check_plate(const PlateCase& c, const char* what, int k, bool skip_initial_overlap = false) {
  double t;
  try {
    t = oscillating_plane_contact_time(c.z, c.vz, c.g, c.radius, c.p, c.horizon);
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << " case " << k << ": solver threw: " << e.what() << "\n  z=" << c.z
                  << " vz=" << c.vz << " A=" << c.p.A << " w=" << c.p.omega
                  << " phase0=" << c.p.phase0 << " side=" << c.p.side
                  << " gap0=" << plate_gap(c, 0) << " rate0=" << plate_gap_rate(c, 0);
    return kNever;
  }
  const double ref = plate_reference(c, skip_initial_overlap);
  std::ostringstream info;
  info.precision(17);
  info << what << " case " << k << ": z=" << c.z << " vz=" << c.vz << " g=" << c.g
       << " A=" << c.p.A << " w=" << c.p.omega << " phase0=" << c.p.phase0
       << " offset=" << c.p.offset << " side=" << c.p.side << " horizon=" << c.horizon
       << " solver=" << t << " reference=" << ref << " gap0=" << plate_gap(c, 0)
       << " rate0=" << plate_gap_rate(c, 0) << " accel0=" << plate_gap_accel(c, 0);
  double tol = 0.0;
  if (ref < kInf) {
    const double noise = gap_noise(c, ref);
    const double slope = std::abs(plate_gap_rate(c, ref)) + 1e-300;
    const double curv = std::abs(plate_gap_accel(c, ref)) + 1e-300;
    tol = 1e-12 * (1 + ref) + 4 * std::min(noise / slope, std::sqrt(2 * noise / curv));
  }
  if (t == kNever) {
    EXPECT_TRUE(ref == kInf || ref > c.horizon - tol) << "missed contact: " << info.str();
    return t;
  }
  EXPECT_LE(t, c.horizon) << info.str();
  EXPECT_LE(t, ref + tol) << "late contact: " << info.str();
  const double noise = gap_noise(c, t);
  if (!(t >= ref - tol)) {
    ++g_near_contacts;
    EXPECT_LE(std::abs(plate_gap(c, t)), 10 * noise) << "early contact: " << info.str();
  }
  EXPECT_GE(plate_gap(c, t), -10 * noise) << "contact reported inside the plane: " << info.str();
  EXPECT_LE(plate_gap_rate(c, t), 1e3 * noise) << "reported contact is receding: " << info.str();
  return t;
}

struct Rng {
  std::mt19937_64 gen;
  std::uniform_real_distribution<double> u{0.0, 1.0};
  explicit Rng(std::uint64_t seed) : gen(seed) {}
  double uni(double a, double b) { return a + (b - a) * u(gen); }
  double logu(double a, double b) { return std::exp(uni(std::log(a), std::log(b))); }
};

// A random plate: w in [0.3, 4], Gamma = A w^2 / g in [0.5, 8], random phase.
OscillatingPlane random_plate(Rng& r, double g, int side, double offset) {
  OscillatingPlane p;
  p.omega = r.logu(0.3, 4.0);
  const double Gamma = r.uni(0.5, 8.0);
  p.A = Gamma * g / (p.omega * p.omega);
  p.phase0 = r.uni(0, 2 * kPi);
  p.offset = offset;
  p.side = side;
  return p;
}

double random_horizon(Rng& r, int k) {
  return k % 2 == 0 ? kInf : r.logu(1e-3, 30.0);
}

}  // namespace

// Hand value: a static plate (A = 0) at offset 0, grain of radius 0.5 at z = 2.5 at rest, g = 1:
// 2.5 - t^2/2 = 0.5 -> t = 2. Thrown up at vz = 1 from z = 0.5 + 1.5: 1.5 + t - t^2/2 = 0 ->
// t = 1 + sqrt(4) = 3. A horizon of 1.9 excludes the first; the lid above (offset 5, side -1)
// at z = 2, vz = 3: 2 + 3t - t^2/2 = 4.5 -> t = 3 - sqrt(4) = 1.
TEST(EngineContactOscillatingPlane, HandValues) {
  const OscillatingPlane still{0.0, 0.0, 1.0, 0.0, +1};
  EXPECT_NEAR(oscillating_plane_contact_time(2.5, 0.0, 1.0, 0.5, still, kInf), 2.0, 1e-12);
  EXPECT_NEAR(oscillating_plane_contact_time(2.0, 1.0, 1.0, 0.5, still, kInf), 3.0, 1e-12);
  EXPECT_EQ(oscillating_plane_contact_time(2.5, 0.0, 1.0, 0.5, still, 1.9), kNever);
  const OscillatingPlane lid{5.0, 0.0, 1.0, 0.0, -1};
  EXPECT_NEAR(oscillating_plane_contact_time(2.0, 3.0, 1.0, 0.5, lid, kInf), 1.0, 1e-12);
  EXPECT_EQ(oscillating_plane_contact_time(2.0, 2.0, 1.0, 0.5, lid, kInf), kNever);  // apex 4 < 4.5
  // Oscillating plate, grain falling onto it from rest at z = 0.5 + A + H with the plate frozen
  // at its top (phase0 = pi/2, small w): w -> 0 limit is the static result sqrt(2 H).
  const OscillatingPlane slow{0.0, 0.1, 1e-6, kPi / 2, +1};
  EXPECT_NEAR(oscillating_plane_contact_time(0.5 + 0.1 + 2.0, 0.0, 1.0, 0.5, slow, kInf), 2.0, 1e-9);
  // Overlapping and approaching -> 0.
  const OscillatingPlane plate{0.0, 0.2, 3.0, 0.3, +1};
  const double zp = 0.2 * std::sin(0.3);
  EXPECT_EQ(oscillating_plane_contact_time(zp + 0.5 - 1e-6, -1.0, 1.0, 0.5, plate, kInf), 0.0);
}

// Grains falling onto the plate from heights 1e-6 .. 20 above the slab the plate reaches, with
// downward or small upward speed; finite and infinite horizons.
TEST(EngineContactOscillatingPlane, FallingRandom) {
  Rng r(1);
  for (int k = 0; k < 800; ++k) {
    PlateCase c;
    c.g = 1.0;
    c.radius = 0.5;
    c.p = random_plate(r, c.g, +1, k % 5 == 0 ? r.uni(-2, 2) : 0.0);
    const double top = c.p.offset + std::abs(c.p.A) + c.radius;
    c.z = top + r.logu(1e-6, 20.0);
    c.vz = r.uni(-3.0, 0.5);
    c.horizon = random_horizon(r, k);
    check_plate(c, "falling", k);
    if (HasFatalFailure()) return;
  }
}

// Grains inside the slab the plate reaches (the plate's top may be above or below them), thrown up
// or moving down at random speeds.
TEST(EngineContactOscillatingPlane, ThrownUpAndInsideSlab) {
  Rng r(2);
  for (int k = 0; k < 800; ++k) {
    PlateCase c;
    c.g = 1.0;
    c.radius = 0.5;
    c.p = random_plate(r, c.g, +1, 0.0);
    const double zp0 = c.p.offset + c.p.A * std::sin(c.p.phase0);
    c.z = zp0 + c.radius + r.logu(1e-9, 2 * std::abs(c.p.A) + 1.0);
    c.vz = k % 2 == 0 ? r.uni(0.0, 6.0) : r.uni(-2.0, 2.0);
    c.horizon = random_horizon(r, k);
    check_plate(c, "thrown/inside", k);
    if (HasFatalFailure()) return;
  }
}

// Just after a collision with the plate: gap = 0 up to rounding (the grain's centre at
// z = plate + radius, computed exactly as the engine does), receding at speeds from 1e-10 to 5
// relative to the plate. The next contact is a later root (never t = 0).
TEST(EngineContactOscillatingPlane, JustAfterCollision) {
  Rng r(3);
  for (int k = 0; k < 1500; ++k) {
    PlateCase c;
    c.g = 1.0;
    c.radius = 0.5;
    c.p = random_plate(r, c.g, +1, 0.0);
    const double zp0 = c.p.offset + c.p.A * std::sin(c.p.phase0);
    const double vp0 = c.p.A * c.p.omega * std::cos(c.p.phase0);
    c.z = zp0 + c.radius;
    c.vz = vp0 + r.logu(1e-10, 5.0);
    c.horizon = random_horizon(r, k);
    const double t = check_plate(c, "after collision", k);
    if (HasFatalFailure()) return;
    if (t != kNever) {
      EXPECT_GT(t, 0.0) << "after collision case " << k;
    }
  }
}

// The lid (side = -1): a plane at height offset + A sin(...), grains below it thrown up towards
// it, or just after a collision with it (receding downwards).
TEST(EngineContactOscillatingPlane, Lid) {
  Rng r(4);
  for (int k = 0; k < 1000; ++k) {
    PlateCase c;
    c.g = 1.0;
    c.radius = 0.5;
    c.p = random_plate(r, c.g, -1, r.uni(3.0, 15.0));
    const double zl0 = c.p.offset + c.p.A * std::sin(c.p.phase0);
    const double vl0 = c.p.A * c.p.omega * std::cos(c.p.phase0);
    if (k % 3 == 0) {
      c.z = zl0 - c.radius;
      c.vz = vl0 - r.logu(1e-10, 5.0);
    } else {
      c.z = zl0 - c.radius - r.logu(1e-9, 10.0);
      c.vz = r.uni(0.0, 8.0);
    }
    c.horizon = random_horizon(r, k);
    check_plate(c, "lid", k);
    if (HasFatalFailure()) return;
  }
}

// A grain resting on the plate: gap 0, relative velocity 0, at random phases and Gamma < 1 or > 1.
// gap'' = -g - a_plate. Where a_plate > -g (the plate accelerating upwards, or downwards at less
// than g) gap'' < 0: the plate presses into the grain at once, so the contact is at ~0 (the gap is
// negative and closing for every t > 0). Where a_plate < -g (only possible for Gamma > 1, in the
// phases where sin(phase) > 1/Gamma) the plate falls away faster than the grain: they separate
// and the next contact is a later root, when the grain lands again.
TEST(EngineContactOscillatingPlane, RestingOnAcceleratingPlate) {
  Rng r(5);
  int n_now = 0, n_later = 0;
  for (int k = 0; k < 1000; ++k) {
    PlateCase c;
    c.g = 1.0;
    c.radius = 0.5;
    c.p = random_plate(r, c.g, +1, 0.0);
    if (k % 2 == 0) {  // Gamma < 1
      const double Gamma = r.uni(0.2, 0.99);
      c.p.A = Gamma * c.g / (c.p.omega * c.p.omega);
    }
    const double zp0 = c.p.offset + c.p.A * std::sin(c.p.phase0);
    const double vp0 = c.p.A * c.p.omega * std::cos(c.p.phase0);
    c.z = zp0 + c.radius;
    c.vz = vp0;
    c.horizon = random_horizon(r, k);
    const double a_plate = -c.p.A * c.p.omega * c.p.omega * std::sin(c.p.phase0);
    if (std::abs(a_plate + c.g) < 1e-3) continue;  // at the lift-off threshold: either is right
    double t;
    try {
      t = oscillating_plane_contact_time(c.z, c.vz, c.g, c.radius, c.p, c.horizon);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "resting case " << k << " threw: " << e.what() << " a_plate=" << a_plate;
      continue;
    }
    // The relative velocity as the solver (and the engine) computes it, in double.
    const double rate0 = c.vz - c.p.A * c.p.omega * std::cos(c.p.phase0);
    if (a_plate > -c.g) {
      // Pressed: contact now (t = 0, or within the time the gap takes to close by rounding-level
      // amounts), and the contact is not receding.
      EXPECT_LE(t, 1e-6) << "resting case " << k << " a_plate=" << a_plate;
      if (t <= c.horizon) {
        EXPECT_LE(plate_gap_rate(c, t), 1e-12) << "resting case " << k;
        EXPECT_LE(std::abs(plate_gap(c, t)), 1e-12) << "resting case " << k;
      }
      ++n_now;
    } else {
      // Separating: the next root is the grain's landing, found by the scan from where the gap
      // has opened. A contact at t = 0 is only acceptable if rounding made the grain approach
      // (rate0 < 0 in double): the engine then applies a rounding-sized impulse and moves on.
      if (rate0 < 0 && t == 0.0) continue;
      const double tt = check_plate(c, "resting, separating", k, /*skip_initial_overlap=*/true);
      if (tt != kNever) {
        EXPECT_GT(tt, 1e-6) << "resting case " << k;
      }
      ++n_later;
    }
  }
  EXPECT_GT(n_now, 300);
  EXPECT_GT(n_later, 100);
}

// Grazing: the grain's free-fall parabola just touches the plate's path at t* (gap(t*) = delta,
// gap'(t*) = 0, gap''(t*) = -g - a_plate(t*) > 0, i.e. the plate there accelerates downwards
// faster than g), with |delta| from 1e-14 (below the solver's 1e-13 contact tolerance and the
// rounding of the gap) to 1e-6. delta < 0: the grain dips into the plate's path: the first root
// is t* - sqrt(2 |delta| / gap'') (or an earlier root, if the trajectory crosses the plate
// before). delta > 0: no contact near t*; the first root (if any) is earlier or later. The
// reference scan (with its dip check) decides; the solver must agree, to within the resolution
// of a gap computed in double (check_plate), and never be late.
TEST(EngineContactOscillatingPlane, Grazing) {
  Rng r(6);
  int n_done = 0, n_dip_found = 0;
  for (int k = 0; k < 4000 && n_done < 1000; ++k) {
    PlateCase c;
    c.g = 1.0;
    c.radius = 0.5;
    c.p = random_plate(r, c.g, +1, 0.0);
    const double Gamma = r.uni(1.2, 8.0);
    c.p.A = Gamma * c.g / (c.p.omega * c.p.omega);
    const double ts = r.uni(0.05, 5.0);
    // Pick the phase at t* with sin(phase*) > 1/Gamma (plate accelerating down faster than g).
    const double s_lo = std::asin(1.0 / Gamma);
    const double ph = r.uni(s_lo, kPi - s_lo);
    c.p.phase0 = ph - c.p.omega * ts;
    const double zps = c.p.A * std::sin(ph), vps = c.p.A * c.p.omega * std::cos(ph);
    const double aps = -c.p.A * c.p.omega * c.p.omega * std::sin(ph);
    if (-c.g - aps < 1e-3) continue;
    const double delta = (k % 2 ? 1 : -1) * r.logu(1e-14, 1e-6);
    // Grain at t*: z = zps + radius + delta, vz = vps. Back to t = 0.
    const double vz0 = vps + c.g * ts;
    const double z0 = zps + c.radius + delta - vz0 * ts + 0.5 * c.g * ts * ts;
    c.z = z0;
    c.vz = vz0;
    if (plate_gap(c, 0.0) <= 1e-9) continue;  // started inside the plate's path: not a grazing case
    c.horizon = random_horizon(r, k);
    const double t = check_plate(c, "grazing", k);
    if (HasFatalFailure()) return;
    ++n_done;
    if (delta < 0 && t != kNever && std::abs(t - ts) < 1e-2) ++n_dip_found;
  }
  EXPECT_GE(n_done, 500);
  EXPECT_GT(n_dip_found, 50);
}

// Static plate (A = 0), g = 0 (no gravity: a grain moving up never returns), and a grain far
// above the slab with a large upward speed and a finite horizon.
TEST(EngineContactOscillatingPlane, Degenerate) {
  const OscillatingPlane still{0.0, 0.0, 2.0, 0.0, +1};
  EXPECT_EQ(oscillating_plane_contact_time(2.0, 1.0, 0.0, 0.5, still, kInf), kNever);
  EXPECT_NEAR(oscillating_plane_contact_time(2.0, -3.0, 0.0, 0.5, still, kInf), 0.5, 1e-12);
  const OscillatingPlane moving{0.0, 0.3, 2.0, 0.0, +1};
  EXPECT_EQ(oscillating_plane_contact_time(5.0, 1.0, 0.0, 0.5, moving, kInf), kNever);
  PlateCase c{5.0, -1.0, 0.0, 0.5, moving, kInf};
  check_plate(c, "g = 0", 0);
  EXPECT_EQ(oscillating_plane_contact_time(1e3, 40.0, 1.0, 0.5, moving, 10.0), kNever);
  PlateCase high{1e3, 40.0, 1.0, 0.5, moving, kInf};
  check_plate(high, "high throw", 0);
}

// =============================================================================================
// linear_exit_time and vertical_exit_time (cell crossings)
// =============================================================================================

// Hand values. Linear: x = 0.3 in [0, 1]: v = 0.7 -> (1 - 0.3)/0.7 = 1; v = -0.6 -> 0.3/0.6 = 0.5;
// v = 0 -> never; infinite bounds -> never; already past the bound moving out -> 0.
// Vertical (g = 1): z = 0.5 in [0, 1]
//   rise through hi: vz = 2: 0.5 + 2t - t^2/2 = 1 -> t = 2 - sqrt(3) = 0.2679491924
//   apex below hi:   vz = 0.9 (apex 0.5 + 0.405 = 0.905): falls to 0: 0.5 + 0.9 t - t^2/2 = 0
//                    -> t = 0.9 + sqrt(0.81 + 1) = 2.245362405
//   apex just below hi: vz = sqrt(1 - 1e-9) (apex 1 - 5e-10): falls to 0 -> t = vz + sqrt(vz^2 + 1)
//   fall through lo: vz = -1: 0.5 - t - t^2/2 = 0 -> t = -1 + sqrt(2) = 0.4142135624
//   hi = +inf: vz = 2 -> falls to 0: t = 2 + sqrt(5) = 4.236067977
//   lo = -inf, apex below hi -> never; both infinite -> never
//   g = 0: vz = 0.25 -> (1 - 0.5)/0.25 = 2; vz = -0.25 -> 2; vz = 0 -> never.
TEST(EngineContactExitTimes, HandValues) {
  EXPECT_NEAR(linear_exit_time(0.3, 0.7, 0.0, 1.0), 1.0, 1e-15);
  EXPECT_NEAR(linear_exit_time(0.3, -0.6, 0.0, 1.0), 0.5, 1e-15);
  EXPECT_EQ(linear_exit_time(0.3, 0.0, 0.0, 1.0), kNever);
  EXPECT_EQ(linear_exit_time(0.3, 1.0, 0.0, kInf), kNever);
  EXPECT_EQ(linear_exit_time(0.3, -1.0, -kInf, 1.0), kNever);
  EXPECT_EQ(linear_exit_time(1.0 + 1e-15, 1.0, 0.0, 1.0), 0.0);
  EXPECT_EQ(linear_exit_time(-1e-15, -1.0, 0.0, 1.0), 0.0);

  EXPECT_NEAR(vertical_exit_time(0.5, 2.0, 1.0, 0.0, 1.0), 2.0 - std::sqrt(3.0), 1e-15);
  EXPECT_NEAR(vertical_exit_time(0.5, 0.9, 1.0, 0.0, 1.0), 0.9 + std::sqrt(1.81), 1e-14);
  const double vj = std::sqrt(1 - 1e-9);
  EXPECT_NEAR(vertical_exit_time(0.5, vj, 1.0, 0.0, 1.0), vj + std::sqrt(vj * vj + 1.0), 1e-14);
  EXPECT_NEAR(vertical_exit_time(0.5, -1.0, 1.0, 0.0, 1.0), std::sqrt(2.0) - 1.0, 1e-15);
  EXPECT_NEAR(vertical_exit_time(0.5, 2.0, 1.0, 0.0, kInf), 2.0 + std::sqrt(5.0), 1e-14);
  EXPECT_EQ(vertical_exit_time(0.5, 0.9, 1.0, -kInf, 1.0), kNever);
  EXPECT_EQ(vertical_exit_time(0.5, 0.9, 1.0, -kInf, kInf), kNever);
  EXPECT_NEAR(vertical_exit_time(0.5, 2.0, 1.0, -kInf, 1.0), 2.0 - std::sqrt(3.0), 1e-15);
  EXPECT_NEAR(vertical_exit_time(0.5, 0.25, 0.0, 0.0, 1.0), 2.0, 1e-15);
  EXPECT_NEAR(vertical_exit_time(0.5, -0.25, 0.0, 0.0, 1.0), 2.0, 1e-15);
  EXPECT_EQ(vertical_exit_time(0.5, 0.0, 0.0, 0.0, 1.0), kNever);
  EXPECT_EQ(vertical_exit_time(0.5, 1.0, 0.0, -kInf, kInf), kNever);
  // At rest at the bottom of the interval with gravity: leaves through lo at once.
  EXPECT_EQ(vertical_exit_time(0.0, 0.0, 1.0, 0.0, 1.0), 0.0);
  // At the top moving up: leaves through hi at once.
  EXPECT_EQ(vertical_exit_time(1.0, 0.5, 1.0, 0.0, 1.0), 0.0);
}

// Random brute-force checks: the exit time is the first time the trajectory leaves [lo, hi].
TEST(EngineContactExitTimes, RandomAgainstBruteForce) {
  Rng r(7);
  for (int k = 0; k < 3000; ++k) {
    const double lo = r.uni(-5, 5), hi = lo + r.logu(0.01, 5);
    const double x = r.uni(lo, hi);
    const double v = k % 10 == 0 ? 0.0 : r.uni(-3, 3);
    // Linear: exact solution by hand is trivial, so scan the distance to the nearer exit.
    const double tl = linear_exit_time(x, v, lo, hi);
    if (v == 0) {
      EXPECT_EQ(tl, kNever);
    } else {
      const Fn inside = [&](double t) { return std::min(x + v * t - lo, hi - (x + v * t)); };
      const double T = (hi - lo) / std::abs(v) * 1.01;
      const double ref = first_root_scan(inside, 0.0, T, 1e-3 * T, 0.0);
      EXPECT_NEAR(tl, ref, 1e-12 * (1 + ref)) << "linear case " << k;
    }
    // Vertical, g = 1 or 0 (k % 7 == 0), bounds sometimes infinite.
    const double g = k % 7 == 0 ? 0.0 : 1.0;
    const double vlo = k % 11 == 0 ? -kInf : lo, vhi = k % 13 == 0 ? kInf : hi;
    const double vz = k % 17 == 0 ? std::sqrt(2 * g * (hi - x)) * (1 - 1e-7) : v;  // apex just below hi
    const double tv = vertical_exit_time(x, vz, g, vlo, vhi);
    const Fn in_z = [&](double t) {
      const double zt = x + vz * t - 0.5 * g * t * t;
      return std::min(zt - vlo, vhi - zt);
    };
    // Scan length: past the fall through lo (g > 0) or the linear exit (g = 0), else 50.
    double Tz = 50.0;
    if (g > 0 && !std::isinf(vlo)) Tz = (std::abs(vz) + std::sqrt(vz * vz + 2 * g * (x - vlo))) / g * 1.01 + 1e-3;
    if (g == 0 && vz != 0) Tz = (hi - lo) / std::abs(vz) * 1.01 + 1e-3;
    const double ref = first_root_scan(in_z, 0.0, Tz, 1e-4 * Tz, g);
    if (ref == kInf) {
      EXPECT_EQ(tv, kNever) << "vertical case " << k << " x=" << x << " vz=" << vz << " g=" << g
                            << " lo=" << vlo << " hi=" << vhi;
    } else {
      const double slope = std::abs(vz - g * ref) + 1e-300;
      EXPECT_NEAR(tv, ref, 1e-12 * (1 + ref) + 1e-14 / slope)
          << "vertical case " << k << " x=" << x << " vz=" << vz << " g=" << g << " lo=" << vlo
          << " hi=" << vhi;
    }
  }
}
