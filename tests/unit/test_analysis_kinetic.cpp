// Kinetic statistics (paper Secs. IV C and V: rotational / translational energy ratio).
#include <gtest/gtest.h>

#include "analysis/kinetic.hpp"

namespace {

using osc::Snapshot;

// Known answer: two grains (m = 1, d = 1, K = 0.4, so I = 0.1) with v = (1, 2, 2), (0, 0, 3),
// w = (10, 0, 0), (0, 0, 0) and heights 2, 5: E_trans = (9 + 9) / 2 = 9, E_rot = 0.1 * 100 / 2
// = 5, E_pot = 7, ratio 5 / 9. With d = 2, I = K d^2 / 4 = 0.4 and E_rot = 20.
TEST(AnalysisKinetic, KnownEnergies) {
  Snapshot s;
  s.r = {{0, 0, 2}, {1, 1, 5}};
  s.v = {{1, 2, 2}, {0, 0, 3}};
  s.w = {{10, 0, 0}, {0, 0, 0}};
  const auto e = osc::analysis::kinetic_energies(s);
  EXPECT_EQ(e.n, 2u);
  EXPECT_DOUBLE_EQ(e.translational, 9.0);
  EXPECT_DOUBLE_EQ(e.rotational, 5.0);
  EXPECT_DOUBLE_EQ(e.potential, 7.0);
  EXPECT_DOUBLE_EQ(e.ratio, 5.0 / 9.0);
  s.diameter = 2.0;
  EXPECT_DOUBLE_EQ(osc::analysis::kinetic_energies(s).rotational, 20.0);
}

// Known answer: the cycle ratio is <E_rot> / <E_trans>: snapshots with (E_trans, E_rot) =
// (9, 5) and (1, 0.05) give (5 + 0.05) / (9 + 1) = 0.505, not the mean of 5/9 and 0.05.
TEST(AnalysisKinetic, RatioOfAverages) {
  osc::analysis::EnergyRatio acc;
  EXPECT_EQ(acc.ratio(), 0.0);
  acc.add(osc::analysis::KineticEnergies{2, 9.0, 5.0, 0.0, 5.0 / 9.0});
  acc.add(osc::analysis::KineticEnergies{2, 1.0, 0.05, 0.0, 0.05});
  EXPECT_EQ(acc.count(), 2u);
  EXPECT_DOUBLE_EQ(acc.ratio(), 5.05 / 10.0);
  EXPECT_DOUBLE_EQ(acc.mean_translational(), 5.0);
  EXPECT_DOUBLE_EQ(acc.mean_rotational(), 2.525);
}

}  // namespace
