// Statistical regression test of the driven layer: the engine's speed work must not change the
// physics it produces.
//
// Reference checked: the quasi-2D layer of layer_statistics.hpp (the paper's frictional layer,
// Moon, Swift & Swinney 2004 Sec. IV C, in a box of 100 x 10 sigma with 4,450 grains, Gamma = 3,
// f* = 0.3), 10 cycles to settle, then 20 measured cycles:
//   * collisions per grain per cycle, (2 grain-grain + grain-plate) / N,
//   * grain-plate collisions per grain per cycle,
//   * E_rot / E_trans, the ratio of sums over 20 phases of every measured cycle (Sec. IV C:
//     E_rot is a few per cent of E_trans in the frictional layer).
// The reference values are those of the engine of 597ee17 (before the speed work of issue 17),
// measured with bench/layer_statistics.cpp built against that version's sources over seeds
// 1-8: their mean and seed-to-seed standard deviation below (docs/performance.md). One seed of
// the engine under test must fall within 4 standard deviations of that mean for each quantity:
// a change that shifts any of them by more than the layer's own scatter between seeds fails.
// (The scatter is large for the collision rates, ~4.5%, because 20 cycles of a 100 sigma layer
// still carry its slow waves; E_rot/E_trans scatters by ~1%.)
#include <gtest/gtest.h>

#include <cmath>

#include "layer_statistics.hpp"

using namespace osc::phys_test;

namespace {
struct Reference {
  double mean, std;
};
// bench-layer-statistics 8, built against 597ee17's engine (seeds 1-8: collisions per grain per
// cycle 116.8-130.2, plate collisions 6.09-6.62, E_rot/E_trans 0.0497-0.0513).
constexpr Reference kCollisions{124.514440, 4.970179};
constexpr Reference kPlate{6.412119, 0.194483};
constexpr Reference kRotTrans{0.050337, 0.000470};
constexpr double kSigmas = 4.0;

void expect_within(const char* what, double x, const Reference& r) {
  EXPECT_LE(std::abs(x - r.mean), kSigmas * r.std)
      << what << " = " << x << ", reference " << r.mean << " +- " << r.std << " (seed-to-seed std)";
}
}  // namespace

TEST(EngineLayerStatistics, QuasiTwoDimensionalLayerWithinSeedScatterOfReference) {
  const LayerStatistics s = quasi2d_layer_statistics(1);
  expect_within("collisions per grain per cycle", s.collisions_per_grain, kCollisions);
  expect_within("plate collisions per grain per cycle", s.plate_per_grain, kPlate);
  expect_within("E_rot / E_trans", s.rot_trans, kRotTrans);
}
