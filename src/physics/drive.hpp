#pragma once
// The container's sinusoidal drive. Convention (write it down, once):
//   z_plate(t) = A sin(phase(t)),   phase(t) = phase_ref + 2 pi f (t - t_ref),
// so phase = 0 is the plate at its mid-point moving up. The paper's Fig. 5 measures time from
// the plate's lowest point: ft_paper = (phase / 2 pi + 1/4) mod 1.
// Retuning A or f keeps the phase continuous; changing A is only continuous in position where
// sin(phase) = 0, which is why runs change parameters at cycle boundaries (phase = 0).
#include <cmath>
#include <numbers>

#include "physics/contact.hpp"

namespace osc::physics {

class Drive {
 public:
  Drive() = default;
  Drive(double A, double f, double t_ref = 0.0, double phase_ref = 0.0)
      : A_(A), f_(f), omega_(2.0 * std::numbers::pi * f), t_ref_(t_ref), phase_ref_(phase_ref) {}

  double amplitude() const { return A_; }
  double frequency() const { return f_; }
  double omega() const { return omega_; }
  double t_ref() const { return t_ref_; }
  double phase_ref() const { return phase_ref_; }

  double phase(double t) const { return phase_ref_ + omega_ * (t - t_ref_); }
  double z(double t) const { return A_ * std::sin(phase(t)); }
  double v(double t) const { return A_ * omega_ * std::cos(phase(t)); }
  double a(double t) const { return -A_ * omega_ * omega_ * std::sin(phase(t)); }
  // The same at time t from the memo of sin and cos of phase(t) (the same values bit for bit).
  double z(double t, PhaseTrig& memo) const { return A_ * memo.at(phase(t), omega_).sin; }
  double v(double t, PhaseTrig& memo) const { return A_ * omega_ * memo.at(phase(t), omega_).cos; }

  // Phase in [0, 2 pi). A phase a rounding error below a multiple of 2 pi (fmod < 0 but
  // fmod + 2 pi rounding to 2 pi) maps to 0, so the range is really half-open.
  double reduced_phase(double t) const {
    constexpr double two_pi = 2.0 * std::numbers::pi;
    double p = std::fmod(phase(t), two_pi);
    if (p < 0) p += two_pi;
    return p < two_pi ? p : 0.0;
  }

  // New amplitude and frequency from time t on, with the phase continuous at t.
  void retune(double t, double A, double f) {
    phase_ref_ = phase(t);
    t_ref_ = t;
    A_ = A;
    f_ = f;
    omega_ = 2.0 * std::numbers::pi * f;
  }

  // Same motion, new reference point (keeps long runs precise: phase_ref stays small).
  void rebase(double t, double phase_at_t) {
    t_ref_ = t;
    phase_ref_ = phase_at_t;
  }

  // The plate (offset 0, side +1) or the lid (offset h, side -1) seen from time `now`.
  OscillatingPlane plane(double now, double offset, int side) const {
    return {offset, A_, omega_, phase(now), side};
  }

 private:
  double A_ = 0.0, f_ = 0.0, omega_ = 0.0;
  double t_ref_ = 0.0, phase_ref_ = 0.0;
};

}  // namespace osc::physics
