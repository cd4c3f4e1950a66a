#include "physics/pair_search.hpp"

#include <cmath>
#include <limits>

// The vector helpers below are inlined into each clone; their by-value vector ABI never shows.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace osc::physics {

namespace {

using V = double __attribute__((vector_size(32)));
using M = long long __attribute__((vector_size(32)));  // lane masks: 0 or -1

inline V splat(double x) { return V{x, x, x, x}; }
inline V select(M mask, V a, V b) {  // mask ? a : b, lane by lane
  return reinterpret_cast<V>((reinterpret_cast<M>(a) & mask) | (reinterpret_cast<M>(b) & ~mask));
}
// The nearest periodic image of a separation, as Engine::minimum_image (subtract or add the
// period once): exact, and a no-op for an axis with half = +inf.
inline V nearest_image(V d, V half, V period) {
  const V zero = splat(0.0);
  d = d - select(d > half, period, zero);
  return d + select(d < -half, period, zero);
}

}  // namespace

__attribute__((target_clones("avx2", "default")))
EarliestPair earliest_pair_contact(const PairSearch& a, const Flight* grains,
                                   const std::int32_t* batch, int n, double horizon) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const V now = splat(a.now), g = splat(a.gravity), half_g = splat(0.5 * a.gravity);
  const V sigma2 = splat(a.sigma * a.sigma), zero = splat(0.0), never = splat(inf);
  V half[3], period[3];
  for (int k = 0; k < 3; ++k) {
    period[k] = splat(a.period[k]);
    half[k] = splat(a.period[k] > 0 ? 0.5 * a.period[k] : inf);
  }
  EarliestPair best{horizon, -1};
  for (int k = 0; k < n; k += 4) {
    // Four candidates; a short last group repeats its first one (harmless: same root).
    const Flight* b[4];
    for (int l = 0; l < 4; ++l) b[l] = &grains[batch[k + l < n ? k + l : k]];
    const V t = {b[0]->t, b[1]->t, b[2]->t, b[3]->t};
    const V bvx = {b[0]->v.x, b[1]->v.x, b[2]->v.x, b[3]->v.x};
    const V bvy = {b[0]->v.y, b[1]->v.y, b[2]->v.y, b[3]->v.y};
    const V bvz = {b[0]->v.z, b[1]->v.z, b[2]->v.z, b[3]->v.z};
    const V brx = {b[0]->r.x, b[1]->r.x, b[2]->r.x, b[3]->r.x};
    const V bry = {b[0]->r.y, b[1]->r.y, b[2]->r.y, b[3]->r.y};
    const V brz = {b[0]->r.z, b[1]->r.z, b[2]->r.z, b[3]->r.z};
    const V dt = now - t;  // bring the candidates to now (exact free flight)
    const V dx = nearest_image(a.r.x - (brx + bvx * dt), half[0], period[0]);
    const V dy = nearest_image(a.r.y - (bry + bvy * dt), half[1], period[1]);
    const V dz = nearest_image(a.r.z - (brz + (bvz - half_g * dt) * dt), half[2], period[2]);
    const V ux = a.v.x - bvx, uy = a.v.y - bvy, uz = a.v.z - (bvz - g * dt);
    // pair_contact_time: rv = r.v, c = |r|^2 - sigma^2, root c / (-rv + sqrt(rv^2 - |v|^2 c)).
    const V rv = (dx * ux + dy * uy) + dz * uz;
    const V c = ((dx * dx + dy * dy) + dz * dz) - sigma2;
    const V disc = rv * rv - ((ux * ux + uy * uy) + uz * uz) * c;
    const V clamped = select(disc > zero, disc, zero);
    V s;
    for (int l = 0; l < 4; ++l) s[l] = __builtin_sqrt(clamped[l]);
    V root = c / (s - rv);
    root = select(root > zero, root, zero);  // overlapping by rounding and approaching: now
    root = select((rv < zero) & (disc > zero), root, never);
    const M earlier = root < splat(best.dt);
    if (earlier[0] | earlier[1] | earlier[2] | earlier[3]) [[unlikely]] {
      for (int l = 0; l < 4 && k + l < n; ++l)
        if (root[l] < best.dt) best = {root[l], batch[k + l]};
    }
  }
  return best;
}

}  // namespace osc::physics
