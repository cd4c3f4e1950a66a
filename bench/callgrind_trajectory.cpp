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
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>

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
}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::strcmp(argv[1], "layer") == 0) {
    layer(argc > 2 ? std::atol(argv[2]) : 200000);
  } else {
    const int first = argc > 1 && std::strcmp(argv[1], "elastic") == 0 ? 2 : 1;
    elastic(argc > first ? std::atoi(argv[first]) : 10000, argc > first + 1 ? std::atol(argv[first + 1]) : 200000);
  }
}
