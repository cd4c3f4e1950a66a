// Fixed trajectories for instruction counts (docs/performance.md). Unlike wall-clock rates,
// instruction counts do not drift on a shared machine: compare versions on these.
//
//   valgrind --tool=callgrind --instr-atstart=no build/bench-callgrind [elastic [N M]]
//   valgrind --tool=callgrind --instr-atstart=no build/bench-callgrind layer [M]
//
// elastic (the default): N elastic smooth spheres (default 10,000) at phi = 0.45 in a periodic
// cube, melted for 20 collisions per grain, then M (default 2e5) collisions are measured.
// layer: the paper's quasi-2D layer as in `oscillon bench layer-quasi2d` (8,900 grains,
// 200 x 10 sigma, Gamma = 3, f* = 0.3, e0 = 0.7, beta0 = 0.35, mu = 0.5), 4 cycles to fluidise
// it, then M (default 2e5) collisions. With valgrind's header at build time only the measured
// part is counted (--instr-atstart=no also runs the preparation uninstrumented, much faster).
//
// Large layers, whose preparation takes minutes, start from a state prepared once (natively):
//   build/bench-callgrind prepare N L FILE    N grains in L x L sigma (periodic), Gamma = 3,
//                                             f* = 0.27, the paper's materials, 2 cycles from a
//                                             random state (as `oscillon bench layer-3d`)
//   valgrind --tool=callgrind --instr-atstart=no build/bench-callgrind state FILE L [M [S]]
// (S > 0: Engine::sort_memory() every S collisions per grain; the wall time is printed too)
// FILE is a checkpoint of a layer in L x L sigma: `oscillon bench layer-paper`'s cached
// build/bench-cache/layer-paper.state (181,390 grains, L = 200) is one.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>

#include "io/checkpoint.hpp"
#include "sim/engine.hpp"
#include "sim/initial.hpp"

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#else
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_ZERO_STATS
#endif

namespace {
using namespace osc;

void report(const sim::Counters& c0, const sim::Counters& c) {
  std::printf("%lu collisions, %lu events\n", static_cast<unsigned long>(c.collisions() - c0.collisions()),
              static_cast<unsigned long>(c.events() - c0.events()));
}

void elastic(int n, long m) {
  sim::Geometry g;
  g.Lx = g.Ly = g.Lz = std::cbrt(n * std::numbers::pi / 6 / 0.45);
  g.gravity = 0;
  sim::Materials mat;
  mat.grains = {1.0, -1, 0, RestitutionLaw::Constant, 0};
  sim::Engine e(g, mat, physics::Drive(), sim::random_initial_state(g, n, 1, std::sqrt(3.0), 0));
  double t = 0;
  while (e.counters().pair < static_cast<std::uint64_t>(20 * n)) e.advance_to(t += 0.05);
  e.synchronize();
  const auto c0 = e.counters();
  CALLGRIND_START_INSTRUMENTATION;
  CALLGRIND_ZERO_STATS;
  while (e.counters().pair < c0.pair + m) e.advance_to(t += 0.01);
  report(c0, e.counters());
}

void layer(long m) {
  const int n = 8900;
  sim::Geometry g;
  g.Lx = 200;
  g.Ly = 10;
  const double H = n * std::numbers::pi / 6.0 / (0.58 * g.Lx * g.Ly);
  const double f = 0.3 / std::sqrt(H), w = 2 * std::numbers::pi * f, A = 3.0 / (w * w);
  const Material paper{0.7, 0.35, 0.5, RestitutionLaw::VelocityDependent, 0.0};
  const sim::Materials mat{paper, paper, paper};
  sim::Engine e(g, mat, physics::Drive(A, f), sim::random_initial_state(g, n, 1, 5.0, A));
  for (int k = 0; k < 4; ++k) {  // fluidise, as the benchmark does: cycle by cycle
    e.advance_to(e.time() + 1.0 / f);
    e.rebase_drive(0.0);
    e.synchronize();
  }
  const auto c0 = e.counters();
  CALLGRIND_START_INSTRUMENTATION;
  CALLGRIND_ZERO_STATS;
  const double step = 0.02 / f;
  while (e.counters().collisions() < c0.collisions() + m) e.advance_to(e.time() + step);
  report(c0, e.counters());
}
const Material kPaper{0.7, 0.35, 0.5, RestitutionLaw::VelocityDependent, 0.0};

void prepare(int n, double L, const char* file) {
  sim::Geometry g;
  g.Lx = g.Ly = L;
  const double H = n * std::numbers::pi / 6.0 / (0.58 * L * L);
  const double f = 0.27 / std::sqrt(H), w = 2 * std::numbers::pi * f, A = 3.0 / (w * w);
  sim::Engine e(g, {kPaper, kPaper, kPaper}, physics::Drive(A, f), sim::random_initial_state(g, n, 1, 5.0, A));
  for (int k = 0; k < 2; ++k) {
    e.advance_to(e.time() + 1.0 / f);
    e.rebase_drive(0.0);
    e.synchronize();
  }
  io::write_checkpoint(file, io::capture(e, sim::RunPosition{}, "bench-callgrind prepare"));
}

// sort: re-sort memory (Engine::sort_memory) every `sort` collisions per grain; 0: never.
void from_state(const char* file, double L, long m, double sort) {
  const io::Checkpoint ck = io::read_checkpoint(file);
  sim::Geometry g;
  g.Lx = g.Ly = L;
  sim::Engine e = io::restore_engine(ck, g, {kPaper, kPaper, kPaper});
  const auto c0 = e.counters();
  CALLGRIND_START_INSTRUMENTATION;
  CALLGRIND_ZERO_STATS;
  const double step = 0.02 / ck.f;
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t sorted_at = c0.collisions();
  while (e.counters().collisions() < c0.collisions() + m) {
    e.advance_to(e.time() + step);
    if (sort > 0 && static_cast<double>(e.counters().collisions() - sorted_at) >= sort * e.size()) {
      e.sort_memory();
      sorted_at = e.counters().collisions();
    }
  }
  report(c0, e.counters());
  std::printf("%.3f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}
}  // namespace

int main(int argc, char** argv) {
  if (argc > 4 && std::strcmp(argv[1], "prepare") == 0) {
    prepare(std::atoi(argv[2]), std::atof(argv[3]), argv[4]);
  } else if (argc > 3 && std::strcmp(argv[1], "state") == 0) {
    from_state(argv[2], std::atof(argv[3]), argc > 4 ? std::atol(argv[4]) : 200000, argc > 5 ? std::atof(argv[5]) : 0.0);
  } else if (argc > 1 && std::strcmp(argv[1], "layer") == 0) {
    layer(argc > 2 ? std::atol(argv[2]) : 200000);
  } else {
    const int first = argc > 1 && std::strcmp(argv[1], "elastic") == 0 ? 2 : 1;
    elastic(argc > first ? std::atoi(argv[first]) : 10000, argc > first + 1 ? std::atol(argv[first + 1]) : 200000);
  }
}
