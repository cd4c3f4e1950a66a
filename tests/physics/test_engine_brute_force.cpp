// Cell lists against brute force: the neighbour search is an optimisation, never a change of
// the dynamics.
//
// Reference checked: with use_brute_force_neighbours(true) every grain's next pair collision is
// found by scanning all N - 1 other grains (O(N^2), nothing can be missed). The cell-list engine
// must execute the same sequence of collisions (grain-grain, plate, lid, sidewall): same kinds,
// same grain ids, same times to ~1e-12. Cell crossings are virtual events and are skipped (the
// brute-force engine still keeps its cells for crossings). Event logs also contain stale
// predictions executed as no-ops (Counters::stale); those may differ between the two engines
// (a brute-force prediction can pair two grains that are not yet neighbours), so the logs are
// aligned with a small look-ahead and we require that every real collision is matched:
// matched >= collisions() in both runs, and both runs count the same collisions of each kind.
// The dynamics is chaotic, so rounding-level differences (~1e-16, from times computed on
// different grains' local clocks) grow until the two runs part after ~10 collisions per grain;
// the comparison therefore runs in segments of 3 collisions per grain, both engines restarted
// from the same snapshot at every segment (see compare()).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "physics_helpers.hpp"

using namespace osc;
using namespace osc::phys_test;

namespace {

bool same(const CollisionRecord& a, const CollisionRecord& b, double tol) {
  return a.kind == b.kind && a.a == b.a && a.b == b.b &&
         std::abs(a.time - b.time) <= tol * std::max(1.0, std::abs(a.time));
}

struct Alignment {
  std::size_t matched = 0, skipped_cells = 0, skipped_brute = 0;
  double max_dt = 0.0;
  std::size_t first_mismatch = static_cast<std::size_t>(-1);
};

Alignment align(const std::vector<CollisionRecord>& x, const std::vector<CollisionRecord>& y,
                double tol) {
  Alignment al;
  std::size_t i = 0, j = 0;
  const std::size_t window = 16;
  while (i < x.size() && j < y.size()) {
    if (same(x[i], y[j], tol)) {
      al.max_dt = std::max(al.max_dt, std::abs(x[i].time - y[j].time));
      ++al.matched, ++i, ++j;
      continue;
    }
    // Skip the fewest records on one side to re-synchronise.
    std::size_t best_dx = window + 1, best_dy = window + 1;
    for (std::size_t d = 1; d <= window && i + d < x.size(); ++d)
      if (same(x[i + d], y[j], tol)) { best_dx = d; break; }
    for (std::size_t d = 1; d <= window && j + d < y.size(); ++d)
      if (same(x[i], y[j + d], tol)) { best_dy = d; break; }
    if (al.first_mismatch == static_cast<std::size_t>(-1)) al.first_mismatch = al.matched;
    if (best_dx <= window && best_dx <= best_dy) {
      al.skipped_cells += best_dx;
      i += best_dx;
    } else if (best_dy <= window) {
      al.skipped_brute += best_dy;
      j += best_dy;
    } else {
      ++al.skipped_cells, ++al.skipped_brute, ++i, ++j;  // both unmatched
    }
  }
  al.skipped_cells += x.size() - i;
  al.skipped_brute += y.size() - j;
  return al;
}

struct Scenario {
  std::string name;
  sim::Geometry geo;
  sim::Materials mats;
  physics::Drive drive;
  Snapshot start;
  std::uint64_t collisions;  // run until the cell-list engine has executed this many
};

struct SegmentResult {
  std::uint64_t collisions = 0, stale_cells = 0, stale_brute = 0;
  std::size_t matched = 0, unmatched_cells = 0, unmatched_brute = 0;
  double max_dt = 0.0;
};

// One segment: both engines start from the same snapshot and run until the cell-list engine has
// executed `collisions` collisions; returns the cell-list engine's final state in `next`.
SegmentResult run_segment(const Scenario& sc, const Snapshot& start, std::uint64_t collisions,
                          Snapshot& next) {
  sim::Engine cells(sc.geo, sc.mats, sc.drive, start);
  sim::Engine brute(sc.geo, sc.mats, sc.drive, start);
  brute.use_brute_force_neighbours(true);
  std::vector<sim::Engine::Executed> log_c, log_b;
  cells.record_events(&log_c);
  brute.record_events(&log_b);
  const double step = sc.drive.frequency() > 0 ? 0.01 / sc.drive.frequency() : 0.1;
  double t = start.time;
  while (cells.counters().collisions() < collisions) {
    t += step;
    cells.advance_to(t);
    brute.advance_to(t);
    if (t > start.time + 1e4) {
      ADD_FAILURE() << sc.name << ": too few collisions";
      break;
    }
  }
  const auto xc = collisions_only(log_c), xb = collisions_only(log_b);
  const auto al = align(xc, xb, 1e-12);
  const auto &cc = cells.counters(), &cb = brute.counters();
  EXPECT_EQ(cc.pair, cb.pair) << sc.name << " segment from t = " << start.time;
  EXPECT_EQ(cc.plate, cb.plate) << sc.name;
  EXPECT_EQ(cc.lid, cb.lid) << sc.name;
  EXPECT_EQ(cc.sidewall, cb.sidewall) << sc.name;
  EXPECT_GE(al.matched, cc.collisions())
      << sc.name << " segment from t = " << start.time << ": first mismatch after "
      << al.first_mismatch << " matched records";
  EXPECT_GE(al.matched, cb.collisions()) << sc.name;
  EXPECT_LE(al.skipped_cells, cc.stale) << sc.name;
  EXPECT_LE(al.skipped_brute, cb.stale) << sc.name;
  // The final states agree too.
  const Snapshot a = cells.snapshot(), b = brute.snapshot();
  double dv = 0.0;
  for (std::size_t k = 0; k < a.r.size(); ++k) dv = std::max(dv, norm(a.v[k] - b.v[k]));
  EXPECT_LT(dv, 1e-9) << sc.name;
  EXPECT_TRUE(cells.find_overlaps(1e-9).empty()) << sc.name;
  EXPECT_LT(cells.worst_collision_overlap().depth, 1e-9) << sc.name;
  next = a;
  return {cc.collisions(), cc.stale, cb.stale, al.matched, al.skipped_cells, al.skipped_brute,
          al.max_dt};
}

// The hard-sphere dynamics is chaotic: the two engines compute some collision times from
// different grains' local clocks, so they differ by rounding (~1e-16), and that difference grows
// by roughly a factor 2 per collision per grain until the sequences part (after ~10 collisions
// per grain). So we compare in segments of a few collisions per grain, restarting both engines
// from the same snapshot each time; over the whole run that is tens of thousands of collisions.
void compare(const Scenario& sc) {
  const std::uint64_t per_segment = 3 * sc.start.r.size();
  SegmentResult total;
  Snapshot s = sc.start;
  int segments = 0;
  while (total.collisions < sc.collisions) {
    Snapshot next;
    const auto r = run_segment(sc, s, per_segment, next);
    total.collisions += r.collisions;
    total.stale_cells += r.stale_cells;
    total.stale_brute += r.stale_brute;
    total.matched += r.matched;
    total.unmatched_cells += r.unmatched_cells;
    total.unmatched_brute += r.unmatched_brute;
    total.max_dt = std::max(total.max_dt, r.max_dt);
    s = next;
    ++segments;
    if (::testing::Test::HasFailure()) break;
  }
  std::printf("[%s] t %.2f  %d segments  collisions %llu  stale cells/brute %llu/%llu  matched %zu"
              "  unmatched cells/brute %zu/%zu  max |dt| %.3e\n",
              sc.name.c_str(), s.time, segments, static_cast<unsigned long long>(total.collisions),
              static_cast<unsigned long long>(total.stale_cells),
              static_cast<unsigned long long>(total.stale_brute), total.matched,
              total.unmatched_cells, total.unmatched_brute, total.max_dt);
  EXPECT_GE(total.collisions, sc.collisions);
  EXPECT_LT(total.max_dt, 1e-12 * std::max(1.0, s.time)) << sc.name;
}

Scenario layer(const std::string& name, std::int64_t n, double L, bool walls, double lid) {
  Scenario sc;
  sc.name = name;
  sc.geo = layer_box(L, L);
  sc.geo.walls_x = sc.geo.walls_y = walls;
  sc.geo.lid = lid;
  sc.mats = all(paper_material());
  sc.drive = drive_from(3.0, 0.3, rest_depth(n, L, L));
  sc.start = sim::random_initial_state(sc.geo, n, 17, 1.0, sc.drive.amplitude());
  sc.collisions = 20'000;
  return sc;
}

}  // namespace

TEST(EngineBruteForce, FrictionalLayerOnTheDrivenPlate) {
  compare(layer("layer", 150, 8.0, false, 0.0));
}

TEST(EngineBruteForce, FrictionalLayerWithSidewalls) {
  compare(layer("walls", 150, 8.0, true, 0.0));
}

TEST(EngineBruteForce, FrictionalLayerUnderALid) {
  compare(layer("lid", 120, 8.0, false, 8.0));
}

TEST(EngineBruteForce, FrictionalLayerWithSidewallsAndLid) {
  compare(layer("walls+lid", 120, 8.0, true, 8.0));
}

TEST(EngineBruteForce, PeriodicBulkBox) {
  for (const Material& m : {smooth_elastic(), rough_elastic(), paper_material()}) {
    Scenario sc;
    sc.name = "bulk mu=" + std::to_string(m.mu);
    sc.geo = bulk_box(200, 0.3);
    sc.mats = all(m);
    sc.drive = physics::Drive(0.0, 0.0);
    sc.start = sim::random_initial_state(sc.geo, 200, 5, 1.0, 0.0);
    sc.collisions = 10'000;
    compare(sc);
  }
}
