#pragma once
// Time-of-contact solvers: pure functions of the current state, unit-tested on their own.
// All return a delay dt >= 0 from "now", or kNever. A contact is only ever reported for bodies
// that approach each other (Bannerman et al. 2014): overlapping and approaching -> 0,
// overlapping and receding -> no event.
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/vec3.hpp"

namespace osc::physics {

inline constexpr double kNever = std::numeric_limits<double>::infinity();

// Two free grains (gravity cancels in the relative motion, so |r + v t| = sigma is a quadratic).
// r = r1 - r2, v = v1 - v2. Cancellation-free root. The hot path of the engine, hence inline:
// the _within form answers kNever as soon as the root is provably later than `horizon`
// (the root is at least c / (2 |r.v|), c = |r|^2 - sigma^2), before any square root.
inline double pair_contact_time_within(const Vec3& r, const Vec3& v, double sigma, double horizon) {
  const double b = dot(r, v);
  if (b >= 0.0) return kNever;  // receding or moving tangentially
  const double c = norm2(r) - sigma * sigma;
  if (c <= 0.0) return 0.0;  // overlapping (by rounding) and approaching: collide now
  if (c >= -2.0 * b * horizon) return kNever;
  const double disc = b * b - norm2(v) * c;
  if (disc <= 0.0) return kNever;  // miss
  return c / (-b + std::sqrt(disc));
}
inline double pair_contact_time(const Vec3& r, const Vec3& v, double sigma) {
  return pair_contact_time_within(r, v, sigma, kNever);
}

// A grain closing on a fixed plane: gap >= 0 is the distance still to go, closing_speed > 0 when
// approaching. Used for rigid sidewalls (they move only vertically with the container).
double plane_contact_time(double gap, double closing_speed);

// A horizontal plane oscillating as z_w(t) = offset + A sin(phase0 + omega t), for a grain in
// free fall z(t) = z + vz t - g t^2 / 2. side = +1: grain above the plane (the plate), -1: grain
// below it (the lid). Contact when side (z(t) - z_w(t)) - radius = 0 while approaching.
struct OscillatingPlane {
  double offset = 0.0;
  double A = 0.0;
  double omega = 0.0;
  double phase0 = 0.0;
  int side = +1;
};

// The earliest contact in [0, horizon]; kNever if none. Guaranteed first root: steps forward by
// the largest delay for which the gap provably stays positive, using |gap''| <= g + A omega^2,
// after skipping analytically to the time the grain enters the slab the plane can reach.
// Throws std::runtime_error if it cannot conclude (never silently misses a contact).
//
// at_start (optional): sin and cos of the plane's phase at t = 0, kept between calls. The
// engine predicts both grains of a collision (and every grain at a synchronisation) from the
// same instant: each such call after the first takes them from here instead of evaluating
// them again. The results are the same bit for bit with or without it.
struct PhaseTrig {
  double phase = std::numeric_limits<double>::quiet_NaN();  // the phase they belong to
  double sin = 0.0, cos = 0.0;
  // sin and cos of phase0 + omega * 0, exactly as the solver evaluates them at t = 0.
  const PhaseTrig& at(double phase0, double omega) {
    if (!(phase == phase0)) {
      const double x = phase0 + omega * 0.0;
      *this = {phase0, std::sin(x), std::cos(x)};
    }
    return *this;
  }
};
double oscillating_plane_contact_time(double z, double vz, double g, double radius,
                                      const OscillatingPlane& plane, double horizon,
                                      PhaseTrig* at_start = nullptr);

// Leaving the interval [lo, hi] moving linearly at speed v (cell crossings in x and y).
inline double linear_exit_time(double x, double v, double lo, double hi) {
  // The face ahead, without a branch on the direction (it is random): an infinite face gives
  // (+-inf - x) / v = +inf = kNever, and v = 0 never leaves.
  const double face = v > 0.0 ? hi : lo;
  const double t = std::max(0.0, (face - x) / v);
  return v != 0.0 ? t : kNever;
}

// Leaving [lo, hi] in free fall z(t) = z + vz t - g t^2/2 (cell crossings in z). lo may be
// -infinity and hi +infinity.
double vertical_exit_time(double z, double vz, double g, double lo, double hi);

}  // namespace osc::physics
