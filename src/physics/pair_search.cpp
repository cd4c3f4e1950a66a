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
using M = long long __attribute__((vector_size(32)));  // lane masks (0 or -1) and lane indices
using Line = V __attribute__((may_alias));  // a Flight's half line, read in place of its doubles

inline V splat(double x) { return V{x, x, x, x}; }

// The search state of one call: the grain's constants in vector form, and per lane the
// earliest root so far and the batch position that gave it (-1: none before the horizon).
struct Lanes {
  V now, g, half_g, sigma2, zero, never;
  V rx, ry, rz, vx, vy, vz;
  V half[3], period[3];
  V best;
  M at;
};

// The nearest periodic image of a separation, as Engine::minimum_image (subtract or add the
// period once): exact, and a no-op for an axis with half = +inf.
inline V nearest_image(V d, V half, V period, V zero) {
  d = d - (d > half ? period : zero);
  return d + (d < -half ? period : zero);
}

// Four candidates b[0..3] at batch positions `at`: each Flight is one aligned cache line, read
// as two vectors (r.x r.y r.z v.x | v.y v.z t -) and transposed into one vector per field; the
// lanes whose root beats their best so far take it. Images only along the axes whose bit is set
// in `Wrap` (1 = x, 2 = y, 4 = z).
template <int Wrap>
[[gnu::always_inline]] inline void group(Lanes& s, const Line* b0, const Line* b1, const Line* b2,
                                         const Line* b3, M at) {
  const M even = {0, 4, 2, 6}, odd = {1, 5, 3, 7}, low = {0, 1, 4, 5}, high = {2, 3, 6, 7};
  const V a0 = __builtin_shuffle(b0[0], b1[0], even), a1 = __builtin_shuffle(b0[0], b1[0], odd);
  const V a2 = __builtin_shuffle(b2[0], b3[0], even), a3 = __builtin_shuffle(b2[0], b3[0], odd);
  const V brx = __builtin_shuffle(a0, a2, low), brz = __builtin_shuffle(a0, a2, high);
  const V bry = __builtin_shuffle(a1, a3, low), bvx = __builtin_shuffle(a1, a3, high);
  const V c0 = __builtin_shuffle(b0[1], b1[1], even), c1 = __builtin_shuffle(b0[1], b1[1], odd);
  const V c2 = __builtin_shuffle(b2[1], b3[1], even), c3 = __builtin_shuffle(b2[1], b3[1], odd);
  const V bvy = __builtin_shuffle(c0, c2, low), t = __builtin_shuffle(c0, c2, high);
  const V bvz = __builtin_shuffle(c1, c3, low);
  const V dt = s.now - t;  // bring the candidates to now (exact free flight)
  V dx = s.rx - (brx + bvx * dt);
  V dy = s.ry - (bry + bvy * dt);
  V dz = s.rz - (brz + (bvz - s.half_g * dt) * dt);
  if constexpr (Wrap & 1) dx = nearest_image(dx, s.half[0], s.period[0], s.zero);
  if constexpr (Wrap & 2) dy = nearest_image(dy, s.half[1], s.period[1], s.zero);
  if constexpr (Wrap & 4) dz = nearest_image(dz, s.half[2], s.period[2], s.zero);
  const V ux = s.vx - bvx, uy = s.vy - bvy, uz = s.vz - (bvz - s.g * dt);
  // pair_contact_time: rv = r.v, c = |r|^2 - sigma^2, root c / (-rv + sqrt(rv^2 - |v|^2 c)).
  const V rv = (dx * ux + dy * uy) + dz * uz;
  const V c = ((dx * dx + dy * dy) + dz * dz) - s.sigma2;
  const V disc = rv * rv - ((ux * ux + uy * uy) + uz * uz) * c;
  const M real = disc > s.zero;
  const V clamped = real ? disc : s.zero;
  V sqrt_disc;
  for (int l = 0; l < 4; ++l) sqrt_disc[l] = __builtin_sqrt(clamped[l]);  // one vsqrtpd
  V root = c / (sqrt_disc - rv);
  root = root > s.zero ? root : s.zero;  // overlapping by rounding and approaching: now
  root = (rv < s.zero) & real ? root : s.never;
  const M earlier = root < s.best;
  s.best = earlier ? root : s.best;
  s.at = earlier ? at : s.at;
}

template <int Wrap>
[[gnu::always_inline]] inline void search(Lanes& s, const Flight* grains, const std::int32_t* batch,
                                          int n) {
  auto line = [&](int k) { return reinterpret_cast<const Line*>(grains + batch[k]); };
  int k = 0;
  M at = {0, 1, 2, 3};  // the group's batch positions
  for (; k + 4 <= n; k += 4, at += 4) group<Wrap>(s, line(k), line(k + 1), line(k + 2), line(k + 3), at);
  if (k < n) {  // a short last group repeats its first candidate (same root, same position)
    const int k1 = k + 1 < n ? k + 1 : k, k2 = k + 2 < n ? k + 2 : k;
    group<Wrap>(s, line(k), line(k1), line(k2), line(k), M{k, k1, k2, k});
  }
}

}  // namespace

// Clones: keep in step with pair_search_instruction_set() below.
__attribute__((target_clones("avx2", "default")))
EarliestPair earliest_pair_contact(const PairSearch& a, const Flight* grains,
                                   const std::int32_t* batch, int n, double horizon) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  Lanes s;
  s.now = splat(a.now);
  s.g = splat(a.gravity);
  s.half_g = splat(0.5 * a.gravity);
  s.sigma2 = splat(a.sigma * a.sigma);
  s.zero = splat(0.0);
  s.never = splat(inf);
  s.rx = splat(a.r.x), s.ry = splat(a.r.y), s.rz = splat(a.r.z);
  s.vx = splat(a.v.x), s.vy = splat(a.v.y), s.vz = splat(a.v.z);
  int wrap = 0;  // the axes that need images, one bit each
  for (int k = 0; k < 3; ++k) {
    s.period[k] = splat(a.period[k]);
    s.half[k] = splat(a.period[k] > 0 ? 0.5 * a.period[k] : inf);
    if (a.period[k] > 0) wrap |= 1 << k;
  }
  s.best = splat(horizon);
  s.at = M{-1, -1, -1, -1};
  switch (wrap) {
    case 0: search<0>(s, grains, batch, n); break;
    case 1: search<1>(s, grains, batch, n); break;
    case 2: search<2>(s, grains, batch, n); break;
    case 3: search<3>(s, grains, batch, n); break;
    case 4: search<4>(s, grains, batch, n); break;
    case 5: search<5>(s, grains, batch, n); break;
    case 6: search<6>(s, grains, batch, n); break;
    default: search<7>(s, grains, batch, n);
  }
  // The earliest over the lanes; equal roots go to the earlier batch position, as in a scan of
  // the batch in order that keeps the first strictly earlier root.
  EarliestPair best{horizon, -1};
  long long at = -1;
  for (int l = 0; l < 4; ++l)
    if (s.at[l] >= 0 && (s.best[l] < best.dt || (s.best[l] == best.dt && s.at[l] < at))) {
      best.dt = s.best[l];
      at = s.at[l];
    }
  if (at >= 0) best.slot = batch[at];
  return best;
}

const char* pair_search_instruction_set() {
  // GCC's resolver for target_clones("avx2", "default") takes the avx2 clone exactly when
  // __builtin_cpu_supports("avx2"); the default clone is x86-64's baseline, SSE2.
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") ? "avx2" : "sse2";
}

}  // namespace osc::physics
