#pragma once
// Walton's collision model for frictional inelastic spheres, exactly as in
// Moon, Swift & Swinney, Phys. Rev. E 69, 031301 (2004), Sec. III, Eqs. (1)-(8).
//
// Pure functions: given the pre-collisional state they return the impulse; nothing is stored.
// Conventions: n is the unit vector from body 2 to body 1 (the paper's r12-hat); for a wall,
// body 2 is the wall (infinite mass, no spin) and n points from the wall into the grain.
// Grains have unit mass and diameter sigma; I = K sigma^2 / 4 (K = 2/5 for a uniform sphere).
#include "core/config.hpp"
#include "core/vec3.hpp"

namespace osc::physics {

// Eq. (7): e = max[e0, 1 - (1 - e0) (vn / sqrt(g sigma))^(3/4)], or e0 for the constant law.
// vn is the magnitude of the normal relative velocity; v_scale = sqrt(g sigma).
double normal_restitution(const Material& m, double vn, double v_scale);

// Eq. (8): beta = min[beta0, -1 + mu (1 + e) (1 + 1/K) vn / vs]; the frictionless value -1 when
// vs = 0 (the paper's special case) or mu = 0.
double tangential_restitution(const Material& m, double e, double vn, double vs, double K);

// Result of one collision: the impulse J on body 1 (body 2 receives -J), the coefficients used,
// and the changes of translational and angular velocity of both bodies.
struct CollisionOutcome {
  Vec3 impulse;        // J on body 1 [m sqrt(g sigma)]
  Vec3 dv1, dw1;       // velocity and spin change of body 1
  Vec3 dv2, dw2;       // of body 2 (zero for a wall)
  double e = 1.0;      // normal restitution used
  double beta = -1.0;  // tangential restitution used
  double vn = 0.0;     // approach speed along n (> 0 for approaching bodies)
  double vs = 0.0;     // magnitude of the relative surface velocity at contact (Eq. 3)
  bool sliding = false;  // true when Coulomb's law (not beta0) set beta
};

// What the collision rule needs to know about the contact.
struct Contact {
  Vec3 n;             // unit normal from body 2 to body 1
  Vec3 v1, w1;        // body 1 velocity and spin
  Vec3 v2, w2;        // body 2 velocity and spin (the wall's velocity and zero spin)
  double sigma = 1;   // grain diameter
  double K = 0.4;     // 4 I / (m sigma^2)
  bool wall = false;  // body 2 is an infinite-mass wall
};

// Eqs. (1)-(6) with e from Eq. (7) and beta from Eq. (8). If `elastic` is set (TC model), the
// collision is elastic and smooth (e = 1, beta = -1).
CollisionOutcome walton_collision(const Material& m, const Contact& c, double v_scale,
                                  bool elastic = false);

}  // namespace osc::physics
