#include "physics/contact.hpp"

#include <cmath>
#include <stdexcept>

namespace osc::physics {

double plane_contact_time(double gap, double closing_speed) {
  if (closing_speed <= 0.0) return kNever;
  return gap <= 0.0 ? 0.0 : gap / closing_speed;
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
                                      const OscillatingPlane& p, double horizon, PhaseTrig* at_start) {
  const double s = p.side;
  const double w = p.omega;
  const double M = std::abs(g) + std::abs(p.A) * w * w;  // bound on |gap''|
  const double J = std::abs(p.A) * std::abs(w) * w * w;  // bound on |gap'''|
  // The slab the plane can reach, expressed as a level for the grain's centre.
  const double reach = s > 0 ? p.offset + std::abs(p.A) + radius : p.offset - std::abs(p.A) - radius;
  auto sine = [&](double t) { return t == 0.0 && at_start ? at_start->at(p.phase0, w).sin : std::sin(p.phase0 + w * t); };
  auto cosine = [&](double t) { return t == 0.0 && at_start ? at_start->at(p.phase0, w).cos : std::cos(p.phase0 + w * t); };
  auto gap = [&](double t) {
    const double zt = z + vz * t - 0.5 * g * t * t;
    return s * (zt - (p.offset + p.A * sine(t))) - radius;
  };
  auto gap_rate = [&](double t) { return s * (vz - g * t - p.A * w * cosine(t)); };
  auto gap_accel = [&](double t) { return s * (-g + p.A * w * w * sine(t)); };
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

  if (M == 0.0) {  // no gravity and a still plane: the gap is linear in time
    const double f = gap(0.0), fp = gap_rate(0.0);
    if (!(fp < 0.0)) return kNever;
    const double t = f <= 0.0 ? 0.0 : f / -fp;
    return t <= horizon ? t : kNever;
  }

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
    double dt;
    if (f <= kTolerance) {
      if (fp < 0.0) {
        // Approaching and in contact. From the safe side (f > 0), step to the root of the lower
        // bound f + fp dt - M dt^2/2 (at most the true root, never past it), but no further than
        // -fp / M, over which gap' <= fp + M dt stays negative: the contact reported is always
        // one of approaching bodies (for a grazing touch within the tolerance, the one found).
        if (f > 0.0) t += std::min(2.0 * f / (std::sqrt(fp * fp + 2.0 * M * f) - fp), -fp / M);
        return t <= horizon ? t : kNever;
      }
      // At contact (or inside the plane by rounding, as just after a collision) and not
      // approaching. The gap bound below cannot certify a step when f <= 0; certify instead that
      // the gap keeps opening (gap' >= 0), which rules out any approaching contact.
      const double c2 = gap_accel(t);
      if (fp == 0.0 && c2 < 0.0) return t <= horizon ? t : kNever;  // pressed: approaching now
      // |gap''| <= M gives gap' >= fp - M dt >= 0 up to dt = fp / M; gap'' >= c2 - J dt gives
      // gap' >= fp + c2 dt - J dt^2 / 2 >= 0 up to its positive root.
      dt = fp / M;
      if (J > 0.0) {
        const double r = std::sqrt(c2 * c2 + 2.0 * J * fp);
        if (c2 > 0.0) {
          dt = std::max(dt, (c2 + r) / J);
        } else if (r - c2 > 0.0) {
          dt = std::max(dt, 2.0 * fp / (r - c2));
        }
      } else {
        // gap'' = c2 is constant: the gap opens for good if c2 >= 0.
        if (c2 >= 0.0) return kNever;
        dt = std::max(dt, fp / -c2);
      }
      if (f > 0.0) dt = std::max(dt, (fp + std::sqrt(fp * fp + 2.0 * M * f)) / M);
    } else {
      // Largest delay over which gap(t) + gap'(t) dt - M dt^2/2 stays positive (f > 0).
      const double root = std::sqrt(fp * fp + 2.0 * M * f);
      dt = fp < 0.0 ? 2.0 * f / (root - fp) : (fp + root) / M;
    }
    if (!(dt > 0.0)) dt = 0.0;
    const double next = t + dt;
    t = next > t ? next : std::nextafter(t, kNever);
  }
  throw std::runtime_error("plate contact solver did not converge (grazing contact)");
}

}  // namespace osc::physics
