// Reference values of the statistical regression test (tests/physics/test_engine_layer_statistics.cpp):
// the quasi-2D layer's collisions and plate hits per grain per cycle and E_rot/E_trans over
// settled cycles, for seeds 1..S, with their mean and seed-to-seed standard deviation.
//
//   build/bench-layer-statistics [S]      (default 8 seeds; ~10 s per seed on a free core)
//
// Built against an older engine's sources, it measures that version's values (how the test's
// reference values were obtained: docs/performance.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "layer_statistics.hpp"  // tests/physics/

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 8;
  std::vector<osc::phys_test::LayerStatistics> all;
  std::printf("seed  collisions/grain/cycle  plate/grain/cycle  E_rot/E_trans\n");
  for (int s = 1; s <= seeds; ++s) {
    all.push_back(osc::phys_test::quasi2d_layer_statistics(static_cast<std::uint64_t>(s)));
    const auto& x = all.back();
    std::printf("%4d  %22.6f  %17.6f  %13.6f\n", s, x.collisions_per_grain, x.plate_per_grain, x.rot_trans);
    std::fflush(stdout);
  }
  auto stats = [&](double osc::phys_test::LayerStatistics::*field) {
    double m = 0, v = 0;
    for (const auto& x : all) m += x.*field;
    m /= static_cast<double>(all.size());
    for (const auto& x : all) v += (x.*field - m) * (x.*field - m);
    return std::pair{m, all.size() > 1 ? std::sqrt(v / static_cast<double>(all.size() - 1)) : 0.0};
  };
  const auto [cm, cs] = stats(&osc::phys_test::LayerStatistics::collisions_per_grain);
  const auto [pm, ps] = stats(&osc::phys_test::LayerStatistics::plate_per_grain);
  const auto [rm, rs] = stats(&osc::phys_test::LayerStatistics::rot_trans);
  std::printf("mean  %22.6f  %17.6f  %13.6f\nstd   %22.6f  %17.6f  %13.6f\n", cm, pm, rm, cs, ps, rs);
}
