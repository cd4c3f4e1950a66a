// A fixed trajectory for instruction counts: `valgrind --tool=callgrind bench-callgrind [N M]`
// (bench/README.md). N elastic smooth spheres (default 10,000) at phi = 0.45 in a periodic cube,
// melted for 20 collisions per grain, then M (default 2e5) collisions are measured; with
// valgrind's header at build time the counts cover the measured part only. Unlike wall-clock
// rates, instruction counts do not drift on a shared machine: compare versions on this.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "sim/engine.hpp"
#include "sim/initial.hpp"

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#else
#define CALLGRIND_ZERO_STATS
#endif

int main(int argc, char** argv) {
  using namespace osc;
  const int n = argc > 1 ? std::atoi(argv[1]) : 10000;
  const long m = argc > 2 ? std::atol(argv[2]) : 200000;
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
  CALLGRIND_ZERO_STATS;
  while (e.counters().pair < c0.pair + m) e.advance_to(t += 0.01);
  const auto& c = e.counters();
  std::printf("%lu collisions, %lu events\n", static_cast<unsigned long>(c.pair - c0.pair),
              static_cast<unsigned long>(c.events() - c0.events()));
}
