#pragma once
// The event-driven engine: the running state of N frictional inelastic hard spheres above an
// oscillating plate (Moon, Swift & Swinney 2004, Secs. II-III), and the one event loop.
//
//  - Local clocks: a grain's stored state is valid at its own time t; it is advanced only when an
//    event involves it.
//  - One pending event per grain in a calendar queue; stale collisions are detected by the
//    partner's event counter (Smallenburg 2022).
//  - Cell lists: axis-aligned cells of side >= sigma; crossings are the only virtual events.
//  - Synchronisation points (synchronize()) bring every grain to the same time, rebuild the grid
//    and predict every event afresh. The state after synchronize() is a pure function of the
//    snapshot, which is what makes checkpoint/resume bit-exact.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "core/huge_pages.hpp"
#include "core/prefetch.hpp"
#include "core/snapshot.hpp"
#include "core/vec3.hpp"
#include "events/calendar.hpp"
#include "events/event.hpp"
#include "physics/drive.hpp"
#include "physics/pair_search.hpp"
#include "sim/cell_grid.hpp"

namespace osc::sim {

// The container (what does not change during a run).
struct Geometry {
  double Lx = 200.0, Ly = 10.0;
  double Lz = 0.0;          // 0: open top above a plate; > 0: periodic in z, no plate (tests, bench)
  bool walls_x = false, walls_y = false;
  double lid = 0.0;         // lid height above the plate's mid-position; 0 = none
  double sigma = 1.0;       // grain diameter
  double K = 0.4;           // I = K m sigma^2 / 4
  double gravity = 1.0;
};

struct Materials {
  Material grains, plate, sidewalls;
};

// Event and energy bookkeeping since the start of the run (saved in checkpoints).
struct Counters {
  std::uint64_t pair = 0, plate = 0, lid = 0, sidewall = 0;  // collisions, a pair counted once
  std::uint64_t crossings = 0, stale = 0;                    // virtual and discarded events
  double injected = 0.0;    // work done on the grains by plate, lid and sidewalls
  double dissipated = 0.0;  // kinetic energy lost in collisions
  double virial = 0.0;      // sum over grain-grain collisions of d . J (d = r_i - r_j at contact,
                            // J the impulse on i): the collisional part of the pressure
  std::uint64_t collisions() const { return pair + plate + lid + sidewall; }
  std::uint64_t events() const { return collisions() + crossings + stale; }
};

struct Energies {
  double translational = 0.0, rotational = 0.0, potential = 0.0;
  double total() const { return translational + rotational + potential; }
};

// Overlap found at a collision or in a full check: always reported, never assumed away.
struct OverlapReport {
  std::int32_t i = -1, j = -1;  // j = -1: with the plate
  double depth = 0.0;           // how far inside [sigma]
  double time = 0.0;
};

// Thrown when the dynamics cannot continue physically (inelastic collapse, a grain resting on
// the plate at Gamma < 1 with e -> 1, ...). The message says what happened and where.
struct SimulationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Engine {
 public:
  // Starts from `state` (positions, velocities, spins at state.time; drive phase state.phase).
  Engine(const Geometry& geometry, const Materials& materials, const physics::Drive& drive,
         const Snapshot& state);
  // The same, taking the state's memory: each of its arrays is freed as soon as it is copied
  // (restoring a large checkpoint does not hold the snapshot beside the engine's arrays).
  Engine(const Geometry& geometry, const Materials& materials, const physics::Drive& drive,
         Snapshot&& state);

  // Processes every event up to time t (inclusive) and sets the clock to t. Does not move grains
  // that have no event: their local clocks stay behind.
  void advance_to(double t);
  // Brings every grain to now, rebuilds cells and predicts every event afresh.
  void synchronize();
  // Re-sorts the grains in memory by cell (as synchronize() does) without touching any grain's
  // state or pending event: the same dynamics (up to the order of events at equal times), with
  // the locality of a fresh sort. Runs do not call it: within a cycle it did not pay
  // (docs/performance.md); bench-callgrind's `state FILE L M S` measures it.
  void sort_memory();

  // Material changes take effect at once (they do not move any pending event). The TC model's
  // clocks are kept only while some material has tc > 0: switched on, they start at -infinity
  // (no recent collision), as after a resume from a checkpoint written without them.
  void set_materials(const Materials& m);
  // New drive amplitude and frequency from now on, phase continuous; synchronizes. Throws if the
  // plate would jump (A changed while sin(phase) != 0): change it at a cycle boundary.
  void set_drive(double A, double f);
  // Rebase the drive's reference time (call at a cycle boundary; keeps long runs precise).
  void rebase_drive(double phase_at_now) { drive_.rebase(now_, phase_at_now); }

  double time() const { return now_; }
  const physics::Drive& drive() const { return drive_; }
  const Geometry& geometry() const { return geo_; }
  const Materials& materials() const { return materials_; }
  const Counters& counters() const { return counters_; }
  void set_counters(const Counters& c) { counters_ = c; }
  std::int32_t size() const { return static_cast<std::int32_t>(g_.size()); }

  // Bytes held by the engine's per-grain and per-cell arrays (the benchmark reports it).
  std::size_t memory_bytes() const;

  // State at now (pure: does not touch the running state).
  Snapshot snapshot() const;
  Energies energies() const;
  // Every overlap deeper than tol among grains and with plate/lid/walls, at now (O(N) with cells).
  std::vector<OverlapReport> find_overlaps(double tol = 1e-9) const;
  // The deepest overlap seen at any collision so far.
  const OverlapReport& worst_collision_overlap() const { return worst_overlap_; }
  // Last-collision times of the TC model (part of the state when tc > 0), indexed by grain id;
  // empty while no material has tc > 0 (then they are not kept: nothing reads them).
  std::vector<double> last_collision() const;
  void set_last_collision(const std::vector<double>& t);

  // Testing aid: predict with an O(N^2) scan over all grains instead of the cell grid.
  void use_brute_force_neighbours(bool on) { brute_force_ = on; synchronize(); }
  // Testing aid: every executed event, in order (kind, i, partner, time).
  struct Executed { events::EventKind kind; std::int32_t i, j; double time; };
  void record_events(std::vector<Executed>* sink) { record_ = sink; }

 private:
  using Grain = physics::Flight;  // hot state, valid at its own time t; one cache line

  void start(const Snapshot& state, Snapshot* release);  // the constructors' work

  void advance(std::int32_t i);
  // Starts fetching the lines an event of grain `next.grain` (in cell next.hint) reads first: its
  // flight, event and cell, and the entries of the cells around it.
  void prefetch_event(const events::Calendar::Next& next) const {
    if (next.grain < 0) return;
    prefetch(g_.data() + next.grain);
    prefetch(ev_.data() + next.grain);
    cells_.prefetch_cell_of(next.grain);
    cells_.prefetch_entries_around(static_cast<std::int32_t>(next.hint));
  }
  // A prediction's candidate partners: the grains of the 27 cells around it (Engine::predict).
  struct Candidates {
    static constexpr int kCapacity = CellGrid::kGatherSpace + 20;
    std::int32_t slot[kCapacity];
    CellGrid::Gathered got{0, false};
  };
  void predict(std::int32_t i);
  events::Event next_crossing_or_sidewall(std::int32_t i) const;
  void next_plate_or_lid(std::int32_t i, events::Event& best) const;
  void earliest_collision(std::int32_t i, Candidates& near, events::Event& best) const;
  void collide_pair(std::int32_t i, std::int32_t j);
  void collide_wall(std::int32_t i, const events::Event& ev);
  void cross_cell(std::int32_t i, const events::Event& ev);
  void rebuild_cells();
  // Slots in Morton order of the grains' cells (ties by id), and moving the grains into them.
  std::vector<std::int32_t> morton_order() const;
  void move_slots(const std::vector<std::int32_t>& order, bool with_events);
  void sort_by_cell();
  Vec3 minimum_image(Vec3 d) const {  // nearest periodic image of a separation
    if (!geo_.walls_x) {
      if (d.x > 0.5 * geo_.Lx) d.x -= geo_.Lx;
      else if (d.x < -0.5 * geo_.Lx) d.x += geo_.Lx;
    }
    if (!geo_.walls_y) {
      if (d.y > 0.5 * geo_.Ly) d.y -= geo_.Ly;
      else if (d.y < -0.5 * geo_.Ly) d.y += geo_.Ly;
    }
    if (geo_.Lz > 0) {
      if (d.z > 0.5 * geo_.Lz) d.z -= geo_.Lz;
      else if (d.z < -0.5 * geo_.Lz) d.z += geo_.Lz;
    }
    return d;
  }
  bool tc_elastic(std::int32_t i, std::int32_t j, double tc) const;
  bool tc_model() const {
    return materials_.grains.tc > 0 || materials_.plate.tc > 0 || materials_.sidewalls.tc > 0;
  }
  void note_overlap(std::int32_t i, std::int32_t j, double depth);
  void watch_for_collapse(std::int32_t i, const events::Event& ev);
  std::uint64_t collapse_window() const { return 64ull * static_cast<std::uint64_t>(size()) + 4096; }

  Geometry geo_;
  Materials materials_;
  physics::Drive drive_;
  double now_ = 0.0;
  double v_scale_ = 1.0;  // sqrt(g sigma), the velocity scale of Eq. (7)
  bool brute_force_ = false;
  bool prefetch_ = false;  // the grains' lines are prefetched before a pair search
  // sin and cos of the drive's phase at the last instant a plate or lid contact was searched
  // from (a memo: predictions from the same instant share them).
  mutable physics::PhaseTrig plane_trig_;

  // Grains live in slots sorted by cell at every synchronisation (memory locality); id_ maps a
  // slot to the grain's id, the index users see.
  // The hot arrays are in huge pages (core/huge_pages.hpp).
  HugeVector<Grain> g_;
  std::vector<std::int32_t> id_;
  HugeVector<Vec3> w_;                  // spins
  HugeVector<std::uint32_t> count_;     // event counters (stale detection)
  HugeVector<events::Event> ev_;        // the pending event of each grain
  std::vector<double> last_collision_;  // TC model (empty while no material has tc > 0)
  events::Calendar calendar_;
  CellGrid cells_;

  Counters counters_;
  OverlapReport worst_overlap_;
  std::vector<Executed>* record_ = nullptr;

  // Collapse watchdog: events since the window opened and when it opened.
  std::uint64_t window_events_ = 0;
  double window_start_ = 0.0;
};

}  // namespace osc::sim
