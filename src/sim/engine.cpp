#include "sim/engine.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <unordered_map>

#include "core/permute.hpp"
#include "physics/contact.hpp"
#include "physics/pair_search.hpp"
#include "physics/walton.hpp"

namespace osc::sim {

using events::Event;
using events::EventKind;
using physics::kNever;

namespace {
constexpr double kOverlapTolerance = 1e-9;  // [sigma]
// Pile-up watchdog (watch_for_collapse): events per grain per time unit [sqrt(g/sigma)] above
// which the dynamics is declared stuck. A driven layer has tens, a dense impact a few hundred, a
// bed resting on the plate at Gamma = 0.5 (bounces at kRestSpeed) 2e3 (1.5 layers) to 2e4
// (7 layers) at the most pressed phase; 1e5 stays above all of them.
constexpr double kMaxEventRate = 1e5;
// Least separation speed of a grain from the plate and the lid [sqrt(g sigma)].
//
// Deviation from Eqs. (4) and (7) of Moon, Swift & Swinney (2004): a plate or lid collision
// whose outgoing normal speed e(vn) vn (in the wall's frame) would be below kRestSpeed leaves at
// kRestSpeed instead. Why: with e -> 1 as vn -> 0 (Eq. 7), 1 - e ~ vn^(3/4) still lets a grain
// that comes to rest on the plate (Gamma < 1, or while the accelerating plate presses the layer)
// make infinitely many ever smaller bounces in a finite time; the floor ends that sequence and
// turns the resting contact into bounces of height <= kRestSpeed^2 / (2 g) = 5e-7 sigma at a
// rate of about g_eff / (2 kRestSpeed) = 500 g_eff/g per time unit. Why this value: a bounce of
// 5e-7 sigma is below anything a hard-sphere model resolves (below even the elastic compression
// of the paper's 165 um lead grains under their own weight, ~1e-6 sigma), e(1e-3) = 0.995 makes
// such a collision nearly elastic anyway, and the energy it can add, <= kRestSpeed^2 / 2 =
// 5e-7 m g sigma per collision, is counted as injected. Collisions that matter (impacts of the
// layer at ~0.1-1 sqrt(g sigma)) are untouched: in the paper's quasi-2D layer (60 sigma box)
// the floor acts on 5e-5 of the plate collisions at Gamma = 3 and on 1e-2 at Gamma = 2.1 and
// adds less than 1e-8 of the injected energy; the bouncing-ball tests (impact speeds down to
// 1.2e-2) follow Eq. (7) exactly. 1e-2 would floor collisions up to 1.4e-2; 1e-6 made a resting
// grain cost 5e5 plate events per time unit, above kMaxEventRate.
constexpr double kRestSpeed = 1e-3;
// Rigid-ring diagnosis of a pile-up: grains closer than this count as touching [sigma].
constexpr double kRingContactGap = 1e-6;
// Grain arrays larger than this [bytes] are read from beyond the core's L2 cache: a prediction
// then prefetches its candidates' lines (Engine::predict). Measured on this machine (1 MiB L2,
// docs/performance.md): +20% collisions/s at 10^5 elastic grains, -3% at 10^4 (the lines are in
// L2 anyway and the prefetch loop costs ~6 instructions per candidate).
constexpr std::size_t kPrefetchAbove = std::size_t{1} << 20;
const char* kind_name(EventKind k) {
  switch (k) {
    case EventKind::None: return "none";
    case EventKind::Collision: return "grain-grain collision";
    case EventKind::Plate: return "grain-plate collision";
    case EventKind::Lid: return "grain-lid collision";
    case EventKind::Sidewall: return "grain-sidewall collision";
    case EventKind::CellCrossing: return "cell crossing";
  }
  return "?";
}

// Closed rows of touching grains that run once around a periodic side of the box ("rigid
// rings"). Hard spheres cannot hold a ring whose length is exactly its grains' diameters: the
// grains of a close-packed row in a box side of n sigma (the paper's Ly = 10 sigma) have no room
// along the row, so any relative motion along it, and any load the ring carries, needs infinitely
// many collisions; pressed by the layer above, a ring of speed v and transverse load F collides
// ~F^2 / (2 m^2 v^3) times per time unit, whatever the restitution (elastic, Eq. 7, a speed
// floor or the TC model). Only free length along the row removes it. Used only to explain a
// pile-up (O(N), with buckets in the two transverse coordinates).
struct RingReport {
  int axis = -1;      // 0 = x, 1 = y, 2 = z; -1: none found
  int rings = 0;      // rings along that axis
  int grains = 0;     // grains in them
  double length = 0;  // the box side along the axis
};

RingReport find_rigid_rings(const Snapshot& s, double sigma, const double length[3],
                            const bool periodic[3]) {
  RingReport best;
  const auto n = static_cast<std::int32_t>(s.r.size());
  auto coord = [&](std::int32_t i, int a) { return a == 0 ? s.r[i].x : a == 1 ? s.r[i].y : s.r[i].z; };
  for (int a = 0; a < 3; ++a) {
    if (!periodic[a] || length[a] < 2.0 * sigma) continue;
    const int p = (a + 1) % 3, q = (a + 2) % 3;  // transverse axes
    auto wrap = [&](double d, int b) {
      if (!periodic[b]) return d;
      return d - length[b] * std::round(d / length[b]);
    };
    // Buckets of side >= sigma in (p, q), wrapped on periodic transverse axes.
    auto count = [&](int b) {
      return periodic[b] ? std::max<std::int64_t>(1, static_cast<std::int64_t>(length[b] / sigma)) : 0;
    };
    const std::int64_t np = count(p), nq = count(q);
    auto key = [&](std::int64_t bp, std::int64_t bq) {
      if (np > 0) bp = ((bp % np) + np) % np;
      if (nq > 0) bq = ((bq % nq) + nq) % nq;
      return bp * 1000003 + bq;
    };
    std::unordered_map<std::int64_t, std::vector<std::int32_t>> buckets;
    auto bucket_of = [&](std::int32_t i, int b) {
      const double side = count(b) > 0 ? length[b] / static_cast<double>(count(b)) : sigma;
      return static_cast<std::int64_t>(std::floor(coord(i, b) / side));
    };
    for (std::int32_t i = 0; i < n; ++i) buckets[key(bucket_of(i, p), bucket_of(i, q))].push_back(i);
    // next[i]: the grain touching i ahead along +a, the contact normal within 25 degrees of a.
    std::vector<std::int32_t> next(n, -1);
    for (std::int32_t i = 0; i < n; ++i) {
      const std::int64_t bp = bucket_of(i, p), bq = bucket_of(i, q);
      double best_gap = kRingContactGap;
      for (std::int64_t dp = -1; dp <= 1; ++dp)
        for (std::int64_t dq = -1; dq <= 1; ++dq) {
          const auto it = buckets.find(key(bp + dp, bq + dq));
          if (it == buckets.end()) continue;
          for (const std::int32_t j : it->second) {
            if (j == i) continue;
            const double da = wrap(coord(j, a) - coord(i, a), a);
            const double dpp = wrap(coord(j, p) - coord(i, p), p), dqq = wrap(coord(j, q) - coord(i, q), q);
            const double dist = std::sqrt(da * da + dpp * dpp + dqq * dqq);
            if (da > 0.9 * dist && dist - sigma < best_gap) {
              best_gap = dist - sigma;
              next[i] = j;
            }
          }
        }
    }
    const auto max_len = static_cast<std::int32_t>(std::ceil(length[a] / (0.9 * sigma))) + 1;
    std::vector<char> done(n, 0);
    RingReport r{a, 0, 0, length[a]};
    for (std::int32_t i = 0; i < n; ++i) {
      if (done[i]) continue;
      std::int32_t k = i, steps = 0;
      double travelled = 0.0;
      while (next[k] >= 0 && steps < max_len) {
        travelled += wrap(coord(next[k], a) - coord(k, a), a);
        k = next[k];
        ++steps;
        if (k == i) break;
      }
      if (k != i || std::abs(travelled - length[a]) > 0.5 * sigma) continue;  // not once around
      for (std::int32_t m = i, c = 0; c < steps; ++c, m = next[m]) done[m] = 1;
      ++r.rings;
      r.grains += steps;
    }
    if (r.grains > best.grains) best = r;
  }
  return best;
}
}  // namespace

Engine::Engine(const Geometry& geometry, const Materials& materials, const physics::Drive& drive,
               const Snapshot& state)
    : geo_(geometry), materials_(materials), drive_(drive), now_(state.time) {
  start(state, nullptr);
}

Engine::Engine(const Geometry& geometry, const Materials& materials, const physics::Drive& drive,
               Snapshot&& state)
    : geo_(geometry), materials_(materials), drive_(drive), now_(state.time) {
  start(state, &state);
}

void Engine::start(const Snapshot& state, Snapshot* release) {
  if (geo_.sigma <= 0 || geo_.Lx <= 0 || geo_.Ly <= 0 || geo_.Lz < 0 || geo_.K <= 0)
    throw std::invalid_argument("Engine: box sides, diameter and K must be positive");
  v_scale_ = geo_.gravity > 0 ? std::sqrt(geo_.gravity * geo_.sigma) : 1.0;
  const auto n = static_cast<std::int32_t>(state.r.size());
  if (state.v.size() != state.r.size())
    throw std::invalid_argument("Engine: the state has velocities for a different number of grains");
  if (!state.w.empty() && static_cast<std::int32_t>(state.w.size()) != n)
    throw std::invalid_argument("Engine: the state has spins for a different number of grains");
  const double t = state.time;
  g_.resize(n);
  for (std::int32_t i = 0; i < n; ++i) g_[i] = {state.r[i], state.v[i], t};
  if (release) release->r = {}, release->v = {};  // each array is freed once it is copied
  w_.assign(n, Vec3{});
  if (!state.w.empty()) std::copy(state.w.begin(), state.w.end(), w_.begin());
  if (release) release->w = {};
  id_.resize(n);
  for (std::int32_t i = 0; i < n; ++i) id_[i] = i;
  count_.assign(n, 0);
  ev_.assign(n, Event{});
  prefetch_ = static_cast<std::size_t>(n) * sizeof(Grain) > kPrefetchAbove;
  if (tc_model()) last_collision_.assign(n, -std::numeric_limits<double>::infinity());
  synchronize();
}

// ---------------------------------------------------------------------------------------------
// The event loop: one closed set of event kinds, handled here and nowhere else.
void Engine::advance_to(double t_end) {
  while (calendar_.size() > 0 && calendar_.top_time() <= t_end) {
    const std::int32_t i = calendar_.top();
    if (prefetch_) prefetch_event(calendar_.runner_up());  // likely the next event
    const Event ev = ev_[i];
    now_ = ev.time;
    if (++window_events_ >= collapse_window()) [[unlikely]] watch_for_collapse(i, ev);
    switch (ev.kind) {
      case EventKind::Collision:
        if (count_[ev.partner] != ev.partner_count) {  // partner moved on since the prediction
          ++counters_.stale;
          advance(i);
          predict(i);
        } else {
          collide_pair(i, ev.partner);
        }
        break;
      case EventKind::Plate:
      case EventKind::Lid:
      case EventKind::Sidewall: collide_wall(i, ev); break;
      case EventKind::CellCrossing: cross_cell(i, ev); break;
      case EventKind::None: return;  // unreachable: its time is +infinity
    }
    if (record_) record_->push_back({ev.kind, id_[i], ev.partner >= 0 ? id_[ev.partner] : -1, ev.time});
  }
  now_ = std::max(now_, t_end);
}
// ---------------------------------------------------------------------------------------------

void Engine::synchronize() {
  for (std::int32_t i = 0; i < size(); ++i) advance(i);
  rebuild_cells();
  sort_by_cell();
  std::fill(count_.begin(), count_.end(), 0u);
  calendar_.reset(size());
  for (std::int32_t i = 0; i < size(); ++i) predict(i);
  window_events_ = 0;
  window_start_ = now_;
}

void Engine::set_drive(double A, double f) {
  const double s = std::sin(drive_.phase(now_));
  if (std::abs((A - drive_.amplitude()) * s) > 1e-9)
    throw std::invalid_argument(fmt::format(
        "changing the drive amplitude at phase {:.6f} rad would move the plate discontinuously; "
        "change it at a cycle boundary", drive_.reduced_phase(now_)));
  drive_.retune(now_, A, f);
  synchronize();  // plate and lid events were predicted for the old motion
}

void Engine::rebuild_cells() {
  CellGrid::Spec spec;
  const bool open_top = geo_.Lz <= 0;
  spec.periodic = {!geo_.walls_x, !geo_.walls_y, !open_top};
  spec.min_side = geo_.sigma;
  spec.max_cells = std::max<std::int64_t>(16 * static_cast<std::int64_t>(size()), 1 << 20);
  if (open_top) {
    // Layers from the plate's lowest reach up to well above the layer: above almost all grains
    // (99%) by as much as the plate can throw a grain ((A w)^2 / 2g), never above the highest
    // grain. The open top layer holds the few that fly higher (the grid's memory is not spent
    // on one grain far above the rest).
    const double A = std::abs(drive_.amplitude());
    spec.z_origin = -A;
    std::vector<double> z(g_.size());
    for (std::size_t k = 0; k < g_.size(); ++k) z[k] = g_[k].r.z;
    double z_max = spec.z_origin + geo_.sigma, z_99 = z_max;
    if (!z.empty()) {
      auto q = z.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(z.size() - 1));
      std::nth_element(z.begin(), q, z.end());
      z_99 = std::max(z_99, *q);
      z_max = std::max(z_max, *std::max_element(q, z.end()));
    }
    const double w = 2.0 * std::numbers::pi * drive_.frequency();
    const double reach = geo_.gravity > 0 ? (A * w) * (A * w) / (2.0 * geo_.gravity) : 0.0;
    const double top = std::min(z_max, z_99 + reach);
    spec.length = {geo_.Lx, geo_.Ly, 1.25 * (top - spec.z_origin) + 4.0 * geo_.sigma};
  } else {
    spec.length = {geo_.Lx, geo_.Ly, geo_.Lz};
  }
  cells_.build(spec, size());
  for (std::int32_t i = 0; i < size(); ++i) cells_.insert(i, cells_.locate(g_[i].r));
}

std::vector<std::int32_t> Engine::morton_order() const {
  // Slots along a Z-order (Morton) curve through the grains' cells, ties by id: grains near in
  // space are near in memory in all three directions (the 27 cells a prediction reads are a few
  // runs of cache lines), and the order is unique whatever it was before, so that a state
  // restored from a snapshot continues exactly like the uninterrupted run.
  const std::int32_t n = size();
  auto spread = [](std::uint64_t k) {  // the low 21 bits of k, two zero bits between each
    k &= 0x1fffff;
    k = (k | k << 32) & 0x1f00000000ffffULL;
    k = (k | k << 16) & 0x1f0000ff0000ffULL;
    k = (k | k << 8) & 0x100f00f00f00f00fULL;
    k = (k | k << 4) & 0x10c30c30c30c30c3ULL;
    return (k | k << 2) & 0x1249249249249249ULL;
  };
  auto key = [&](std::int32_t k) {
    const CellCoord& cc = cells_.cell_of(k);
    return std::pair{spread(cc.ix) | spread(cc.iy) << 1 | spread(cc.iz) << 2, id_[k]};
  };
  std::vector<std::int32_t> order(n);
  for (std::int32_t k = 0; k < n; ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) { return key(a) < key(b); });
  return order;
}

void Engine::move_slots(const std::vector<std::int32_t>& order, bool with_events) {
  // Each grain keeps its cell; the cells take their members again in the new slot order, and
  // their records are handed out in that order too (the records of cells near in space are near
  // in memory).
  const std::int32_t n = size();
  if (with_events) {
    permute_in_place(order, g_, w_, id_, count_, ev_);
    std::vector<std::int32_t> slot_of(n);  // a grain's new slot, by its old one
    for (std::int32_t k = 0; k < n; ++k) slot_of[order[k]] = k;
    for (Event& e : ev_)
      if (e.partner >= 0) e.partner = slot_of[e.partner];
  } else {
    permute_in_place(order, g_, w_, id_);
  }
  if (!last_collision_.empty()) permute_in_place(order, last_collision_);
  cells_.move_members(order);
}

void Engine::sort_by_cell() { move_slots(morton_order(), false); }

void Engine::sort_memory() {
  // Within a cycle: the same grains, states and pending events, in new slots. Only the calendar
  // is laid out afresh from the events' times.
  move_slots(morton_order(), true);
  calendar_.reset(size());
  for (std::int32_t k = 0; k < size(); ++k)
    calendar_.update(k, ev_[k].time, static_cast<std::uint32_t>(cells_.cell_of(k).c));
}

void Engine::set_materials(const Materials& m) {
  materials_ = m;
  if (tc_model() && last_collision_.empty())
    last_collision_.assign(g_.size(), -std::numeric_limits<double>::infinity());
}

std::vector<double> Engine::last_collision() const {
  if (last_collision_.empty()) return {};
  std::vector<double> out(g_.size());
  for (std::size_t k = 0; k < g_.size(); ++k) out[id_[k]] = last_collision_[k];
  return out;
}

void Engine::set_last_collision(const std::vector<double>& t) {
  if (last_collision_.empty() || t.empty()) return;  // the TC model is off, or no clocks kept
  for (std::size_t k = 0; k < g_.size(); ++k) last_collision_[k] = t.at(id_[k]);
}

void Engine::advance(std::int32_t i) {
  Grain& p = g_[i];
  const double dt = now_ - p.t;
  if (dt == 0.0) return;
  p.r.x += p.v.x * dt;
  p.r.y += p.v.y * dt;
  p.r.z += (p.v.z - 0.5 * geo_.gravity * dt) * dt;
  p.v.z -= geo_.gravity * dt;
  p.t = now_;
}

void Engine::predict(std::int32_t i) {
  // Grain i has been advanced to now by the caller (every caller has just done so).
  // The neighbours first: their lines are fetched while the wall and cell events are solved.
  Candidates near;
  if (!brute_force_) {
    near.got = cells_.gather(cells_.cell_of(i), near.slot);
    if (prefetch_) {
      const Grain* const lines = g_.data();
      for (int k = 0; k < near.got.n; ++k) __builtin_prefetch(lines + near.slot[k]);
    }
  }
  Event best = next_crossing_or_sidewall(i);
  earliest_collision(i, near, best);
  // The plate and the lid last: their solver steps towards the horizon, and the earliest pair
  // collision makes it short.
  if (geo_.Lz <= 0) next_plate_or_lid(i, best);
  ev_[i] = best;
  calendar_.update(i, best.time, static_cast<std::uint32_t>(cells_.cell_of(i).c));
}

Event Engine::next_crossing_or_sidewall(std::int32_t i) const {
  const Grain& p = g_[i];
  const CellCoord& cc = cells_.cell_of(i);
  const double radius = 0.5 * geo_.sigma;
  Event best;

  // Virtual events: leaving the cell (linear in x, y; free fall in z).
  const double pos[3] = {p.r.x, p.r.y, p.r.z};
  const double vel[3] = {p.v.x, p.v.y, p.v.z};
  const std::int32_t k[3] = {cc.ix, cc.iy, cc.iz};
  for (int a = 0; a < 3; ++a) {
    const double lo = cells_.lower(a, k[a]), hi = cells_.upper(a, k[a]);
    const double dt = a < 2 ? physics::linear_exit_time(pos[a], vel[a], lo, hi)
                            : physics::vertical_exit_time(pos[a], vel[a], geo_.gravity, lo, hi);
    if (now_ + dt < best.time) {
      const bool up = a < 2 ? vel[a] > 0 : vel[a] - geo_.gravity * dt >= 0;
      best = {now_ + dt, -1, 0, EventKind::CellCrossing, static_cast<std::uint8_t>(a), up};
    }
  }
  // Rigid sidewalls (fixed horizontally; they move with the container only vertically).
  const bool walls[2] = {geo_.walls_x, geo_.walls_y};
  const double len[2] = {geo_.Lx, geo_.Ly};
  for (int a = 0; a < 2; ++a) {
    if (!walls[a]) continue;
    const double t_lo = physics::plane_contact_time(pos[a] - radius, -vel[a]);
    const double t_hi = physics::plane_contact_time(len[a] - radius - pos[a], vel[a]);
    const bool upper = t_hi < t_lo;
    const double dt = std::min(t_lo, t_hi);
    if (now_ + dt < best.time)
      best = {now_ + dt, -1, 0, EventKind::Sidewall, static_cast<std::uint8_t>(a), upper};
  }
  return best;
}

void Engine::next_plate_or_lid(std::int32_t i, Event& best) const {
  // Transcendental contacts, searched only up to the best event so far.
  const Grain& p = g_[i];
  const double radius = 0.5 * geo_.sigma;
  const double dt = physics::oscillating_plane_contact_time(
      p.r.z, p.v.z, geo_.gravity, radius, drive_.plane(now_, 0.0, +1), best.time - now_, &plane_trig_);
  if (dt < kNever && now_ + dt < best.time) best = {now_ + dt, -1, 0, EventKind::Plate, 2, false};
  if (geo_.lid > 0) {
    const double dl = physics::oscillating_plane_contact_time(
        p.r.z, p.v.z, geo_.gravity, radius, drive_.plane(now_, geo_.lid, -1), best.time - now_,
        &plane_trig_);
    if (dl < kNever && now_ + dl < best.time) best = {now_ + dl, -1, 0, EventKind::Lid, 2, true};
  }
}

void Engine::earliest_collision(std::int32_t i, Candidates& near, Event& best) const {
  // The earliest collision of grain i before best.time, if any, among the candidates gathered
  // (or all grains, brute force). Grain i's state is at now. The candidates are searched four
  // at a time; grain i itself is among them (it never approaches itself), and periodic images
  // are applied only along axes where the neighbour cells reach across the boundary.
  const CellCoord& cc = cells_.cell_of(i);
  auto period = [&](int axis, bool periodic, double L) {
    return periodic && (brute_force_ || cells_.needs_image(cc, axis)) ? L : 0.0;
  };
  physics::PairSearch search{g_[i].r, g_[i].v, now_, geo_.gravity, geo_.sigma,
                             {period(0, !geo_.walls_x, geo_.Lx), period(1, !geo_.walls_y, geo_.Ly),
                              period(2, geo_.Lz > 0, geo_.Lz)}};
  physics::EarliestPair nearest{best.time - now_, -1};
  int n = near.got.n;
  auto flush = [&] {
    const auto found = physics::earliest_pair_contact(search, g_.data(), near.slot, n, nearest.dt);
    if (found.slot >= 0) nearest = found;
    n = 0;
  };
  auto add = [&](std::int32_t j) {
    if (n == Candidates::kCapacity) [[unlikely]] flush();
    near.slot[n++] = j;
  };
  if (brute_force_) {
    for (std::int32_t j = 0; j < size(); ++j) add(j);
  } else if (near.got.spilled) [[unlikely]] {
    cells_.for_each_spilled(cc, add);
  }
  flush();
  if (nearest.slot >= 0)
    best = {now_ + nearest.dt, nearest.slot, count_[nearest.slot], EventKind::Collision, 0, false};
}

bool Engine::tc_elastic(std::int32_t i, std::int32_t j, double tc) const {
  auto recent = [&](std::int32_t k) { return k >= 0 && now_ - last_collision_[k] < tc; };
  return tc > 0 && (recent(i) || recent(j));
}

void Engine::note_overlap(std::int32_t i, std::int32_t j, double depth) {
  if (depth > worst_overlap_.depth) worst_overlap_ = {id_[i], j >= 0 ? id_[j] : -1, depth, now_};
}

void Engine::collide_pair(std::int32_t i, std::int32_t j) {
  advance(i);
  advance(j);
  Grain& a = g_[i];
  Grain& b = g_[j];
  const Vec3 d = minimum_image(a.r - b.r);
  const double dist = norm(d);
  if (dist < geo_.sigma - kOverlapTolerance) note_overlap(i, j, geo_.sigma - dist);
  const physics::Contact contact{d * (1.0 / dist), a.v, w_[i], b.v, w_[j], geo_.sigma, geo_.K, false};
  const auto out = physics::walton_collision(materials_.grains, contact, v_scale_,
                                              tc_elastic(i, j, materials_.grains.tc));
  if (out.vn > 0.0) {
    const double I = 0.25 * geo_.K * geo_.sigma * geo_.sigma;
    const double before = 0.5 * (norm2(a.v) + norm2(b.v) + I * (norm2(w_[i]) + norm2(w_[j])));
    a.v += out.dv1;
    b.v += out.dv2;
    w_[i] += out.dw1;
    w_[j] += out.dw2;
    const double after = 0.5 * (norm2(a.v) + norm2(b.v) + I * (norm2(w_[i]) + norm2(w_[j])));
    counters_.dissipated += before - after;
    counters_.virial += dot(d, out.impulse);
    ++counters_.pair;
    ++count_[i];
    ++count_[j];
    if (!last_collision_.empty()) last_collision_[i] = last_collision_[j] = now_;
  } else {
    ++counters_.stale;  // rounding left them not approaching: nothing to do
  }
  predict(i);
  predict(j);
}

void Engine::collide_wall(std::int32_t i, const Event& ev) {
  advance(i);
  Grain& p = g_[i];
  const double radius = 0.5 * geo_.sigma;
  const Vec3 v_wall{0.0, 0.0, drive_.v(now_, plane_trig_)};  // sidewalls and lid move with the plate
  Vec3 n;
  double gap = 0.0;
  const Material* m = &materials_.plate;
  switch (ev.kind) {
    case EventKind::Plate: n = {0, 0, 1}; gap = p.r.z - radius - drive_.z(now_, plane_trig_); break;
    case EventKind::Lid: n = {0, 0, -1}; gap = drive_.z(now_, plane_trig_) + geo_.lid - radius - p.r.z; break;
    default: {
      m = &materials_.sidewalls;
      const double x = ev.axis == 0 ? p.r.x : p.r.y;
      const double L = ev.axis == 0 ? geo_.Lx : geo_.Ly;
      const double s = ev.upper ? -1.0 : 1.0;
      n = ev.axis == 0 ? Vec3{s, 0, 0} : Vec3{0, s, 0};
      gap = ev.upper ? L - radius - x : x - radius;
    }
  }
  if (gap < -kOverlapTolerance) note_overlap(i, -1, -gap);
  const physics::Contact contact{n, p.v, w_[i], v_wall, {}, geo_.sigma, geo_.K, true};
  auto out = physics::walton_collision(*m, contact, v_scale_, tc_elastic(i, -1, m->tc));
  // Kinetic energy the speed floor adds, in the wall's frame: work of the wall, not a negative
  // loss, so that `dissipated` stays the losses of Eqs. (1)-(8) alone.
  double floor_work = 0.0;
  if (ev.kind != EventKind::Sidewall) {
    // A grain pressed by the accelerating plate (or lid) at (almost) zero relative speed would
    // collide again after an ever shorter time: leave the wall at least at kRestSpeed (see there),
    // also when rounding left it not approaching (otherwise the plate would catch it at once).
    const double separation = dot(p.v + out.dv1 - v_wall, n);
    if (separation < kRestSpeed) {
      const Vec3 extra = (kRestSpeed - separation) * n;
      out.dv1 += extra;
      out.impulse += extra;
      out.vn = std::max(out.vn, kRestSpeed);
      // The normal part of the relative velocity goes from `separation` to kRestSpeed.
      floor_work = 0.5 * (kRestSpeed * kRestSpeed - separation * separation);
    }
  }
  if (out.vn > 0.0) {
    const double I = 0.25 * geo_.K * geo_.sigma * geo_.sigma;
    const double before = 0.5 * (norm2(p.v - v_wall) + I * norm2(w_[i]));  // in the wall's frame
    p.v += out.dv1;
    w_[i] += out.dw1;
    const double after = 0.5 * (norm2(p.v - v_wall) + I * norm2(w_[i]));
    counters_.dissipated += before - after + floor_work;
    counters_.injected += dot(out.impulse, v_wall) + floor_work;  // work of the moving wall
    switch (ev.kind) {
      case EventKind::Plate: ++counters_.plate; break;
      case EventKind::Lid: ++counters_.lid; break;
      default: ++counters_.sidewall;
    }
    ++count_[i];
    if (!last_collision_.empty()) last_collision_[i] = now_;
  } else {
    ++counters_.stale;
  }
  predict(i);
}

void Engine::cross_cell(std::int32_t i, const Event& ev) {
  advance(i);
  CellCoord cc = cells_.cell_of(i);
  std::int32_t k[3] = {cc.ix, cc.iy, cc.iz};
  const int a = ev.axis;
  k[a] += ev.upper ? 1 : -1;
  const double len[3] = {geo_.Lx, geo_.Ly, geo_.Lz};
  double* coord = a == 0 ? &g_[i].r.x : a == 1 ? &g_[i].r.y : &g_[i].r.z;
  if (k[a] >= cells_.count(a)) {  // only periodic axes have finite outer faces
    k[a] = 0;
    *coord -= len[a];
  } else if (k[a] < 0) {
    k[a] = cells_.count(a) - 1;
    *coord += len[a];
  }
  cells_.remove(i);
  cells_.insert(i, cells_.coord(k[0], k[1], k[2]));
  ++counters_.crossings;
  predict(i);
}

void Engine::watch_for_collapse(std::int32_t i, const Event& ev) {
  // Inelastic collapse, or a rigid ring of grains (see find_rigid_rings), shows as events piling
  // up at one instant: many events per grain while the clock hardly moves. Stop with a clear
  // message that names the cause instead of spinning forever. (Grains resting on the plate do
  // not pile up: plate contacts end at kRestSpeed or faster.)
  // Called when the window (collapse_window(): 64 events per grain) is full. It spans ~6e-4 time
  // units at kMaxEventRate: a genuine pile-up is stopped within a fraction of a cycle, while a
  // resting bed (a few thousand events per grain per time unit since kRestSpeed) never comes
  // near the threshold.
  const double span = now_ - window_start_;
  const double time_unit = geo_.sigma / v_scale_;
  if (span * kMaxEventRate < static_cast<double>(window_events_) / size() * time_unit) {
    const Grain& p = g_[i];
    const std::string what = fmt::format(
        "events pile up at one instant: {} events within {:.3g} time units at t = {:.9g} (drive "
        "phase {:.4f} rad); last event: {} of grain {} at ({:.4f}, {:.4f}, {:.4f}).",
        window_events_, span, now_, drive_.reduced_phase(now_), kind_name(ev.kind), id_[i], p.r.x,
        p.r.y, p.r.z);
    const double length[3] = {geo_.Lx, geo_.Ly, geo_.Lz};
    const bool periodic[3] = {!geo_.walls_x, !geo_.walls_y, geo_.Lz > 0};
    const RingReport rings = find_rigid_rings(snapshot(), geo_.sigma, length, periodic);
    if (rings.rings > 0) {
      const char* axis = rings.axis == 0 ? "x" : rings.axis == 1 ? "y" : "z";
      const double whole = std::max(1.0, std::round(rings.length / geo_.sigma));
      const double off = std::abs(rings.length - whole * geo_.sigma);
      const std::string fit = off <= 1e-9 * geo_.sigma
                                  ? fmt::format("exactly {:.0f} diameters", whole)
                                  : fmt::format("within {:.2g} sigma of {:.0f} diameters", off, whole);
      throw SimulationError(fmt::format(
          "{} Cause: {} rigid ring{} ({} grains): close-packed rows of touching grains that run once "
          "around the periodic box along {}, whose side L{} = {:.6g} ({}) leaves them no free "
          "length. Hard spheres can hold such a ring only with ever faster collisions, whatever the "
          "restitution (the TC model does not help either). Make the side a little longer than a "
          "whole number of diameters, e.g. system.L{} = {:.6g}.",
          what, rings.rings, rings.rings > 1 ? "s" : "", rings.grains, axis, axis, rings.length, fit,
          axis, (whole + 0.05) * geo_.sigma));
    }
    throw SimulationError(fmt::format(
        "{} Inelastic collapse (many collisions in a finite time, e.g. with a constant restitution): "
        "use the velocity-dependent law (law = \"velocity\", Eq. 7) or enable the TC model "
        "(grains.tc / plate.tc > 0).",
        what));
  }
  window_events_ = 0;
  window_start_ = now_;
}

Snapshot Engine::snapshot() const {
  Snapshot s;
  s.time = now_;
  s.phase = drive_.reduced_phase(now_);
  s.plate_z = geo_.Lz > 0 ? 0.0 : drive_.z(now_);
  s.plate_v = geo_.Lz > 0 ? 0.0 : drive_.v(now_);
  s.amplitude = drive_.amplitude();
  s.frequency = drive_.frequency();
  s.Lx = geo_.Lx;
  s.Ly = geo_.Ly;
  s.diameter = geo_.sigma;
  s.K = geo_.K;
  s.r.resize(g_.size());
  s.v.resize(g_.size());
  s.w.resize(g_.size());
  auto wrap = [](double x, double L, bool periodic) {
    if (!periodic) return x;
    if (x < 0) x += L;
    if (x >= L) x -= L;
    return x;
  };
  for (std::size_t i = 0; i < g_.size(); ++i) {
    const Grain& p = g_[i];
    const double dt = now_ - p.t;
    const std::int32_t id = id_[i];
    s.r[id] = {wrap(p.r.x + p.v.x * dt, geo_.Lx, !geo_.walls_x),
               wrap(p.r.y + p.v.y * dt, geo_.Ly, !geo_.walls_y),
               p.r.z + (p.v.z - 0.5 * geo_.gravity * dt) * dt};
    if (geo_.Lz > 0) s.r[id].z = wrap(s.r[id].z, geo_.Lz, true);
    s.v[id] = {p.v.x, p.v.y, p.v.z - geo_.gravity * dt};
    s.w[id] = w_[i];
  }
  return s;
}

std::size_t Engine::memory_bytes() const {
  return g_.capacity() * sizeof(Grain) + id_.capacity() * sizeof(std::int32_t) +
         w_.capacity() * sizeof(Vec3) + count_.capacity() * sizeof(std::uint32_t) +
         ev_.capacity() * sizeof(events::Event) + last_collision_.capacity() * sizeof(double) +
         calendar_.memory_bytes() + cells_.memory_bytes();
}

Energies Engine::energies() const {
  const Snapshot s = snapshot();
  const double I = 0.25 * geo_.K * geo_.sigma * geo_.sigma;
  Energies e;
  for (std::size_t i = 0; i < s.r.size(); ++i) {
    e.translational += 0.5 * norm2(s.v[i]);
    e.rotational += 0.5 * I * norm2(s.w[i]);
    e.potential += geo_.gravity * s.r[i].z;
  }
  return e;
}

std::vector<OverlapReport> Engine::find_overlaps(double tol) const {
  std::vector<OverlapReport> found;
  const Snapshot s = snapshot();
  const double radius = 0.5 * geo_.sigma;
  for (std::int32_t k = 0; k < size(); ++k) {
    const std::int32_t i = id_[k];
    cells_.for_each_neighbour(cells_.cell_of(k), [&](std::int32_t q) {
      const std::int32_t j = id_[q];
      if (j <= i) return;
      const double dist = norm(minimum_image(s.r[i] - s.r[j]));
      if (dist < geo_.sigma - tol) found.push_back({i, j, geo_.sigma - dist, now_});
    });
    double gap = kNever;
    if (geo_.Lz <= 0) gap = s.r[i].z - radius - s.plate_z;
    if (geo_.lid > 0) gap = std::min(gap, s.plate_z + geo_.lid - radius - s.r[i].z);
    if (geo_.walls_x) gap = std::min({gap, s.r[i].x - radius, geo_.Lx - radius - s.r[i].x});
    if (geo_.walls_y) gap = std::min({gap, s.r[i].y - radius, geo_.Ly - radius - s.r[i].y});
    if (gap < -tol) found.push_back({i, -1, -gap, now_});
  }
  return found;
}

}  // namespace osc::sim
