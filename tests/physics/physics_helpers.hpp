#pragma once
// Shared helpers of the physics tests (tests/physics/test_engine_*.cpp): materials, boxes,
// thermometers and the Enskog / Carnahan-Starling reference formulas. Units sigma = m = g = 1.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "core/config.hpp"
#include "core/snapshot.hpp"
#include "core/vec3.hpp"
#include "physics/drive.hpp"
#include "sim/engine.hpp"
#include "sim/initial.hpp"

namespace osc::phys_test {

inline constexpr double kPi = std::numbers::pi;

// ---- materials -----------------------------------------------------------------------------
inline Material constant_e(double e, double mu = 0.0, double beta0 = -1.0) {
  Material m;
  m.e0 = e;
  m.beta0 = beta0;
  m.mu = mu;
  m.law = RestitutionLaw::Constant;
  m.tc = 0.0;
  return m;
}
inline Material smooth_elastic() { return constant_e(1.0, 0.0, -1.0); }
// Perfectly rough and elastic: beta = beta0 = +1 in every collision. Eq. (8) gives
// beta = min[1, -1 + mu (1+e)(1+1/K) vn/vs], which is below 1 (energy is then lost to sliding
// friction) whenever vn/vs < 2 / (mu (1+e)(1+1/K)); a huge mu makes that set of grazing
// collisions empty in practice (probability ~ (vn/vs)^2 ~ 1e-25 for mu = 1e12).
inline Material rough_elastic(double mu = 1e12) { return constant_e(1.0, mu, 1.0); }
// The paper's grains and plate: e0 = 0.7 (Eq. 7), beta0 = 0.35, mu = 0.5.
inline Material paper_material() {
  Material m;
  m.e0 = 0.7;
  m.beta0 = 0.35;
  m.mu = 0.5;
  m.law = RestitutionLaw::VelocityDependent;
  return m;
}
inline sim::Materials all(const Material& m) { return {m, m, m}; }

// ---- containers ----------------------------------------------------------------------------
// Periodic cube without gravity or plate, side chosen for N grains at volume fraction phi.
inline sim::Geometry bulk_box(std::int64_t n, double phi) {
  sim::Geometry g;
  const double L = std::cbrt(static_cast<double>(n) * kPi / 6.0 / phi);
  g.Lx = g.Ly = g.Lz = L;
  g.gravity = 0.0;
  return g;
}
inline double volume(const sim::Geometry& g) { return g.Lx * g.Ly * g.Lz; }

// A layer above the plate: open top, periodic sides unless walls are asked for.
inline sim::Geometry layer_box(double Lx, double Ly) {
  sim::Geometry g;
  g.Lx = Lx;
  g.Ly = Ly;
  g.Lz = 0.0;
  g.gravity = 1.0;
  return g;
}

// Drive from the paper's control parameters: Gamma = A (2 pi f)^2 / g, f* = f sqrt(H/g).
inline physics::Drive drive_from(double Gamma, double fstar, double H, double g = 1.0) {
  const double f = fstar / std::sqrt(H / g);
  const double w = 2.0 * kPi * f;
  return physics::Drive(Gamma * g / (w * w), f);
}
// Depth at rest as the run file defines it: N (pi/6) / (0.58 Lx Ly).
inline double rest_depth(std::int64_t n, double Lx, double Ly) {
  return static_cast<double>(n) * (kPi / 6.0) / (0.58 * Lx * Ly);
}

// ---- thermometers --------------------------------------------------------------------------
inline Vec3 total_momentum(const Snapshot& s) {
  Vec3 p;
  for (const auto& v : s.v) p += v;
  return p;
}
// Granular temperature (m = 1) from the peculiar velocities, 3(N-1) degrees of freedom.
inline double temperature(const Snapshot& s) {
  const double n = static_cast<double>(s.v.size());
  const Vec3 vcm = total_momentum(s) * (1.0 / n);
  double sum = 0.0;
  for (const auto& v : s.v) sum += norm2(v - vcm);
  return sum / (3.0 * (n - 1.0));
}

// ---- Enskog / Carnahan-Starling ------------------------------------------------------------
// Contact value of the pair correlation, Carnahan-Starling: g(sigma) = (1 - phi/2) / (1 - phi)^3.
inline double g_contact_cs(double phi) {
  return (1.0 - 0.5 * phi) / ((1.0 - phi) * (1.0 - phi) * (1.0 - phi));
}
// Enskog collision frequency per particle: omega_E = 4 sigma^2 n g(sigma) sqrt(pi T / m).
inline double enskog_collision_frequency(double n, double T, double phi, double sigma = 1.0) {
  return 4.0 * sigma * sigma * n * g_contact_cs(phi) * std::sqrt(kPi * T);
}
// Compressibility factor Z = P / (n T) = 1 + 4 phi g(sigma) (= Carnahan-Starling's
// (1 + phi + phi^2 - phi^3) / (1 - phi)^3).
inline double z_cs(double phi) { return 1.0 + 4.0 * phi * g_contact_cs(phi); }

// ---- hang guard ----------------------------------------------------------------------------
// Runs `body` in a forked child and waits at most `seconds` of wall time. Returns the child's
// exit status (body's return value, 0..255), or -1 if it had to be killed (a hang), or -2 if it
// died of a signal. The child writes nothing back but its exit code, so the body must do its
// own checks and encode the verdict in the code.
inline int run_with_timeout(const std::function<int()>& body, double seconds) {
  const pid_t pid = fork();
  if (pid < 0) return -3;
  if (pid == 0) {
    int code = 255;
    try {
      code = body();
    } catch (...) {
      code = 254;
    }
    _exit(code);
  }
  const auto start = std::chrono::steady_clock::now();
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      return -2;
    }
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > seconds) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// Collisions (not virtual events) of an event log; pair ids ordered (lo, hi).
struct CollisionRecord {
  events::EventKind kind;
  std::int32_t a, b;
  double time;
};
inline std::vector<CollisionRecord> collisions_only(const std::vector<sim::Engine::Executed>& log) {
  std::vector<CollisionRecord> out;
  for (const auto& e : log) {
    if (e.kind == events::EventKind::CellCrossing || e.kind == events::EventKind::None) continue;
    std::int32_t a = e.i, b = e.j;
    if (e.kind == events::EventKind::Collision && b < a) std::swap(a, b);
    out.push_back({e.kind, a, b, e.time});
  }
  return out;
}

}  // namespace osc::phys_test
