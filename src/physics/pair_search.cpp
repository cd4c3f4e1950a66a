#include "physics/pair_search.hpp"

#include <cmath>
#include <cstddef>
#include <limits>

// The vector helpers below are inlined into each clone; their by-value vector ABI never shows.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace osc::physics {

static_assert(sizeof(Flight) == 64 && offsetof(Flight, r) == 0 && offsetof(Flight, v) == 24 &&
                  offsetof(Flight, t) == 48,
              "earliest_pair_contact reads a Flight as (r.x r.y r.z v.x | v.y v.z t -)");

namespace {

using V = double __attribute__((vector_size(32)));
using M = long long __attribute__((vector_size(32)));  // lane masks: 0 or -1
using Line = V __attribute__((may_alias));  // a Flight's half line, read in place of its doubles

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
    // Four candidates; a short last group repeats its first one (harmless: same root). Each
    // Flight is one aligned cache line, read as two vectors (r.x r.y r.z v.x | v.y v.z t -) and
    // transposed into one vector per field.
    const Line* b[4];
    for (int l = 0; l < 4; ++l) b[l] = reinterpret_cast<const Line*>(&grains[batch[k + l < n ? k + l : k]]);
    const M even = {0, 4, 2, 6}, odd = {1, 5, 3, 7}, low = {0, 1, 4, 5}, high = {2, 3, 6, 7};
    const V a0 = __builtin_shuffle(b[0][0], b[1][0], even), a1 = __builtin_shuffle(b[0][0], b[1][0], odd);
    const V a2 = __builtin_shuffle(b[2][0], b[3][0], even), a3 = __builtin_shuffle(b[2][0], b[3][0], odd);
    const V brx = __builtin_shuffle(a0, a2, low), brz = __builtin_shuffle(a0, a2, high);
    const V bry = __builtin_shuffle(a1, a3, low), bvx = __builtin_shuffle(a1, a3, high);
    const V c0 = __builtin_shuffle(b[0][1], b[1][1], even), c1 = __builtin_shuffle(b[0][1], b[1][1], odd);
    const V c2 = __builtin_shuffle(b[2][1], b[3][1], even), c3 = __builtin_shuffle(b[2][1], b[3][1], odd);
    const V bvy = __builtin_shuffle(c0, c2, low), t = __builtin_shuffle(c0, c2, high);
    const V bvz = __builtin_shuffle(c1, c3, low);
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
