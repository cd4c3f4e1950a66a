#include "physics/walton.hpp"

#include <algorithm>
#include <cmath>

namespace osc::physics {

double normal_restitution(const Material& m, double vn, double v_scale) {
  if (m.law == RestitutionLaw::Constant) return m.e0;
  const double x = std::abs(vn) / v_scale;
  const double x34 = std::sqrt(x * std::sqrt(x));  // x^(3/4)
  return std::max(m.e0, 1.0 - (1.0 - m.e0) * x34);
}

double tangential_restitution(const Material& m, double e, double vn, double vs, double K) {
  if (vs <= 0.0 || m.mu <= 0.0) return -1.0;
  return std::min(m.beta0, -1.0 + m.mu * (1.0 + e) * (1.0 + 1.0 / K) * std::abs(vn) / vs);
}

CollisionOutcome walton_collision(const Material& m, const Contact& c, double v_scale,
                                  bool elastic) {
  CollisionOutcome out;
  // Eq. (1)-(2): normal and tangential parts of the relative velocity v12 = v1 - v2.
  const Vec3 v12 = c.v1 - c.v2;
  const double vn_signed = dot(v12, c.n);  // < 0 when approaching
  const Vec3 vt = v12 - vn_signed * c.n;
  // Eq. (3): relative surface velocity at the contact point.
  const Vec3 vs = vt + (0.5 * c.sigma) * cross(c.n, c.w1 + c.w2);
  const double vs_mag = norm(vs);
  out.vn = -vn_signed;
  out.vs = vs_mag;

  out.e = elastic ? 1.0 : normal_restitution(m, vn_signed, v_scale);
  out.beta = elastic ? -1.0 : tangential_restitution(m, out.e, vn_signed, vs_mag, c.K);
  out.sliding = !elastic && out.beta < m.beta0 && vs_mag > 0.0 && m.mu > 0.0;

  // Effective mass: 1/2 for two unit-mass grains, 1 against an infinite-mass wall.
  const double m_eff = c.wall ? 1.0 : 0.5;
  // Normal impulse reverses the normal relative velocity with factor e (Eq. 4); the tangential
  // impulse reverses the surface velocity with factor beta (Eqs. 5-6):
  //   J = -m_eff [(1 + e) vn n + K/(1+K) (1 + beta) vs].
  const Vec3 J = -m_eff * ((1.0 + out.e) * vn_signed * c.n +
                           (c.K / (1.0 + c.K)) * (1.0 + out.beta) * vs);
  out.impulse = J;
  // Body 1: dv = J / m; dw = (arm x J) / I with arm = -(sigma/2) n and I = K sigma^2 / 4.
  const Vec3 dw = (-2.0 / (c.K * c.sigma)) * cross(c.n, J);
  out.dv1 = J;
  out.dw1 = dw;
  if (!c.wall) {
    // Body 2 gets -J at arm +(sigma/2) n: the same spin change as body 1 (Eq. 6).
    out.dv2 = -J;
    out.dw2 = dw;
  }
  return out;
}

}  // namespace osc::physics
