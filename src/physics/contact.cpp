#include "physics/contact.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace osc::physics {

double pair_contact_time(const Vec3& r, const Vec3& v, double sigma) {
  const double b = dot(r, v);
  if (b >= 0.0) return kNever;  // receding or moving tangentially
  const double c = norm2(r) - sigma * sigma;
  if (c <= 0.0) return 0.0;  // overlapping (by rounding) and approaching: collide now
  const double v2 = norm2(v);
  const double disc = b * b - v2 * c;
  if (disc <= 0.0) return kNever;  // miss
  return c / (-b + std::sqrt(disc));
}

double plane_contact_time(double gap, double closing_speed) {
  if (closing_speed <= 0.0) return kNever;
  return gap <= 0.0 ? 0.0 : gap / closing_speed;
}

double linear_exit_time(double x, double v, double lo, double hi) {
  if (v > 0.0) return std::isinf(hi) ? kNever : std::max(0.0, (hi - x) / v);
  if (v < 0.0) return std::isinf(lo) ? kNever : std::max(0.0, (lo - x) / v);
  return kNever;
}

namespace {

// Earliest t >= 0 at which z + vz t - g t^2/2 rises to `level` (from below), or kNever.
double rise_time(double z, double vz, double g, double level) {
  const double d = level - z;
  if (d <= 0.0) return vz > 0.0 ? 0.0 : kNever;
  if (vz <= 0.0) return kNever;
  const double disc = vz * vz - 2.0 * g * d;
  if (disc < 0.0) return kNever;
  return 2.0 * d / (vz + std::sqrt(disc));
}

// Earliest t >= 0 at which z + vz t - g t^2/2 falls to `level` (from above), or kNever.
double fall_time(double z, double vz, double g, double level) {
  const double d = z - level;  // >= 0 when above
  if (g <= 0.0) {
    if (vz >= 0.0) return kNever;
    return std::max(0.0, d / -vz);
  }
  const double disc = vz * vz + 2.0 * g * d;
  if (disc <= 0.0) return std::max(0.0, vz / g);  // rounding: grazing at the apex
  const double s = std::sqrt(disc);
  // larger root of g/2 t^2 - vz t - d = 0, written without cancellation
  return vz > 0.0 ? (vz + s) / g : std::max(0.0, 2.0 * d / (s - vz));
}

}  // namespace

double vertical_exit_time(double z, double vz, double g, double lo, double hi) {
  if (!std::isinf(hi)) {
    const double t_up = rise_time(z, vz, g, hi);
    if (t_up < kNever) return t_up;
  }
  if (std::isinf(lo)) return kNever;
  return fall_time(z, vz, g, lo);
}

double oscillating_plane_contact_time(double z, double vz, double g, double radius,
                                      const OscillatingPlane& p, double horizon) {
  const double s = p.side;
  const double M = std::abs(g) + std::abs(p.A) * p.omega * p.omega;  // bound on |gap''|
  // The slab the plane can reach, expressed as a level for the grain's centre.
  const double reach = s > 0 ? p.offset + std::abs(p.A) + radius : p.offset - std::abs(p.A) - radius;
  auto gap = [&](double t) {
    const double zt = z + vz * t - 0.5 * g * t * t;
    return s * (zt - (p.offset + p.A * std::sin(p.phase0 + p.omega * t))) - radius;
  };
  auto gap_rate = [&](double t) {
    return s * (vz - g * t - p.A * p.omega * std::cos(p.phase0 + p.omega * t));
  };
  auto outside_slab = [&](double t) {
    const double zt = z + vz * t - 0.5 * g * t * t;
    return s > 0 ? zt > reach : zt < reach;
  };
  // Time from t at which the grain enters the reachable slab again (kNever if it never does).
  auto entry_time = [&](double t) {
    const double zt = z + vz * t - 0.5 * g * t * t;
    const double vt = vz - g * t;
    // For the lid (side -1) the grain rises to the slab; mirror the motion to reuse fall_time.
    return t + (s > 0 ? fall_time(zt, vt, g, reach) : rise_time(zt, vt, g, reach));
  };

  double t = 0.0;
  constexpr int kMaxIterations = 1'000'000;
  constexpr double kTolerance = 1e-13;  // gap accepted as contact [sigma]
  for (int it = 0; it < kMaxIterations; ++it) {
    if (t > horizon) return kNever;
    if (outside_slab(t)) {
      const double te = entry_time(t);
      if (te >= kNever || te > horizon) return kNever;
      t = std::max(te, t);
      if (outside_slab(t)) {
        t = std::nextafter(t, kNever);
        continue;
      }
    }
    const double f = gap(t);
    const double fp = gap_rate(t);
    if (f <= kTolerance && fp < 0.0) {
      // Approaching and in contact: one Newton step from the safe side lands on the root.
      if (f > 0.0) t += f / -fp;
      return t <= horizon ? t : kNever;
    }
    // Largest delay over which gap(t) + gap'(t) dt - M dt^2/2 stays positive.
    const double disc = fp * fp + 2.0 * M * f;
    double dt;
    if (disc < 0.0) {
      // Deeply inside the plane and receding: can only come from an earlier, reported overlap.
      throw std::runtime_error("plate contact solver: grain is " + std::to_string(-f) +
                               " sigma inside the plate");
    }
    const double root = std::sqrt(disc);
    dt = fp < 0.0 ? 2.0 * f / (root - fp) : (fp + root) / M;
    if (!(dt > 0.0)) dt = 0.0;
    const double next = t + dt;
    t = next > t ? next : std::nextafter(t, kNever);
  }
  throw std::runtime_error("plate contact solver did not converge (grazing contact)");
}

}  // namespace osc::physics
