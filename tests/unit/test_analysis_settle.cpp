// Tests of the settle rule (analysis/settle.hpp) on synthetic sequences of pattern labels and
// wavelengths: the rule as documented there (n frames of one label; wavelengths within a
// relative tolerance of their median, not asked of a flat layer), the first frame at which it
// holds, and the frame-by-frame tracker that the live run uses, which must agree with it.
#include "analysis/settle.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace {

using osc::SettleSpec;
using osc::analysis::PatternType;
using osc::analysis::SettleFrame;
using osc::analysis::SettleTracker;
using osc::analysis::settled_at;
using osc::analysis::window_settled;

constexpr PatternType F = PatternType::Flat, St = PatternType::Stripes, Sq = PatternType::Squares,
                      D = PatternType::Disordered;

SettleSpec rule(int frames, double tol = 0.1) {
  SettleSpec s;
  s.frames = frames;
  s.wavelength_tol = tol;
  return s;
}

// The tracker fed frame by frame settles first at the same frame as settled_at.
std::ptrdiff_t tracker_settles_at(const std::vector<SettleFrame>& frames, const SettleSpec& r) {
  SettleTracker t(r);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    t.add(frames[i]);
    if (t.settled()) return static_cast<std::ptrdiff_t>(i);
  }
  return -1;
}

TEST(Settle, OffNeverSettles) {
  const std::vector<SettleFrame> f(20, {Sq, 12.5});
  EXPECT_EQ(settled_at(f, rule(0)), -1);
  EXPECT_EQ(tracker_settles_at(f, rule(0)), -1);
}

TEST(Settle, SameLabelAndWavelengthSettlesAtTheNthFrame) {
  const std::vector<SettleFrame> f(20, {Sq, 12.5});
  EXPECT_EQ(settled_at(f, rule(5)), 4);  // frames 0..4: the first window of 5
  EXPECT_EQ(tracker_settles_at(f, rule(5)), 4);
  EXPECT_EQ(settled_at(std::vector<SettleFrame>(4, {Sq, 12.5}), rule(5)), -1);  // fewer frames than the window
}

TEST(Settle, ALabelChangeRestartsTheCount) {
  // disordered while the pattern forms, one stripes frame, then squares from frame 6 on
  std::vector<SettleFrame> f = {{D, 9}, {D, 14}, {D, 11}, {Sq, 12.5}, {St, 12.5}, {Sq, 12.5}};
  for (int k = 0; k < 10; ++k) f.push_back({Sq, 12.5});
  // frames 5..9 are the first 5 squares in a row (frame 4 is stripes)
  EXPECT_EQ(settled_at(f, rule(5)), 9);
  EXPECT_EQ(tracker_settles_at(f, rule(5)), 9);
}

TEST(Settle, WavelengthSpreadIsRelativeToTheMedian) {
  // 12.5 and 11.1 (8 and 9 wavelengths in 100 sigma) are 11% apart: beyond 10%, within 15%
  const std::vector<SettleFrame> hop = {{St, 12.5}, {St, 11.1}, {St, 12.5}, {St, 11.1}, {St, 12.5}};
  EXPECT_FALSE(window_settled(hop, 0.10));
  EXPECT_TRUE(window_settled(hop, 0.15));
  // median 12.5; 13.7 is 9.6% above it (within 10%), 13.8 10.4% (beyond)
  EXPECT_TRUE(window_settled(std::vector<SettleFrame>{{St, 12.5}, {St, 12.5}, {St, 13.7}}, 0.10));
  EXPECT_FALSE(window_settled(std::vector<SettleFrame>{{St, 12.5}, {St, 12.5}, {St, 13.8}}, 0.10));
}

TEST(Settle, AWavelengthThatKeepsDriftingNeverSettles) {
  std::vector<SettleFrame> f;
  for (int k = 0; k < 30; ++k) f.push_back({St, 10.0 * std::pow(1.06, k)});  // coarsening: +6% a frame
  // any 5 consecutive frames span 1.06^4 = 1.26: the ends are ~12% from the median
  EXPECT_EQ(settled_at(f, rule(5, 0.1)), -1);
  EXPECT_EQ(tracker_settles_at(f, rule(5, 0.1)), -1);
  EXPECT_EQ(settled_at(f, rule(5, 0.2)), 4);  // a looser tolerance accepts it
}

TEST(Settle, FlatNeedsNoWavelength) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<SettleFrame> f = {{F, 3.0}, {F, 40.0}, {F, nan}, {F, 0.0}};
  EXPECT_EQ(settled_at(f, rule(4)), 3);  // the noise's "wavelength" of a flat layer is not looked at
}

TEST(Settle, APatternWithoutAValidWavelengthHasNotSettled) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(window_settled(std::vector<SettleFrame>{{Sq, 12.5}, {Sq, nan}, {Sq, 12.5}}, 0.1));
  EXPECT_FALSE(window_settled(std::vector<SettleFrame>{{Sq, 12.5}, {Sq, 0.0}, {Sq, 12.5}}, 0.1));
  EXPECT_FALSE(window_settled(std::vector<SettleFrame>{}, 0.1));
}

TEST(Settle, AlternatingLabelsNeverSettle) {
  std::vector<SettleFrame> f;
  for (int k = 0; k < 40; ++k) f.push_back({k % 2 == 0 ? Sq : St, 12.5});  // squares <-> stripes
  EXPECT_EQ(settled_at(f, rule(3)), -1);
  EXPECT_EQ(tracker_settles_at(f, rule(3)), -1);
}

TEST(Settle, TheTrackerForgetsWhatLiesBeforeItsWindow) {
  SettleTracker t(rule(3));
  for (const SettleFrame& f : std::vector<SettleFrame>{{St, 9}, {Sq, 12}, {Sq, 12}, {Sq, 12}}) t.add(f);
  EXPECT_TRUE(t.settled());
  EXPECT_EQ(t.frames(), 3u);
  t.reset();  // a new stage
  EXPECT_FALSE(t.settled());
  EXPECT_EQ(t.frames(), 0u);
}

}  // namespace

// --- settle.parity = "best" (settle.hpp, Parity) ---------------------------------------------------
// Frames strobed every cycle, as an f/4 pattern gives them (the (6, 0.8) map point, measured):
// stripes of lambda 21 at snr 6 on one parity, "flat" at snr 1.8 on the other.
std::vector<SettleFrame> period_doubled(int cycles, int first_cycle, int contrast_parity) {
  std::vector<SettleFrame> f;
  for (int c = first_cycle; c < first_cycle + cycles; ++c)
    f.push_back(c % 2 == contrast_parity ? SettleFrame{St, 21.0, c, 6.0} : SettleFrame{F, 20.5, c, 1.8});
  return f;
}

SettleSpec best_parity_rule(int frames) {
  SettleSpec s = rule(frames);
  s.parity = osc::SettleParity::Best;
  return s;
}

TEST(SettleParity, AnF4PatternIsSeenAtItsContrastParityWhicheverThatIs) {
  // Reference: n frames of the parity of larger median snr, out of the last 2n: with n = 3 the
  // first full window is frames 0..5, and its odd (or even) frames are stripes of one wavelength.
  for (int parity : {0, 1}) {
    const auto frames = period_doubled(12, 20, parity);
    EXPECT_EQ(settled_at(frames, best_parity_rule(3)), 5) << "contrast on parity " << parity;
    EXPECT_EQ(tracker_settles_at(frames, best_parity_rule(3)), 5);
    const auto pick = osc::analysis::best_parity(std::span(frames).subspan(0, 6));
    ASSERT_EQ(pick.size(), 3u);
    for (std::size_t q : pick) EXPECT_EQ(frames[q].label, St);
  }
  // The same frames under the strobed rule never settle (labels alternate), and one parity alone
  // (a strobe every 2 cycles) settles as what it happens to see: flat on the node parity.
  EXPECT_EQ(settled_at(period_doubled(12, 20, 1), rule(3)), -1);
  std::vector<SettleFrame> even;
  for (const auto& f : period_doubled(12, 20, 1))
    if (f.cycle % 2 == 0) even.push_back(f);
  ASSERT_EQ(settled_at(even, rule(3)), 2);
  EXPECT_EQ(even[2].label, F);
}

TEST(SettleParity, AnF2PatternSettlesAtEitherParityAndATieTakesTheLastFramesParity) {
  // f/2: the pattern at every cycle (complementary frames, the same label and wavelength).
  std::vector<SettleFrame> frames;
  for (int c = 0; c < 8; ++c) frames.push_back({Sq, 33.0, c, 5.0});
  EXPECT_EQ(settled_at(frames, best_parity_rule(3)), 5);
  const auto pick = osc::analysis::best_parity(std::span(frames).subspan(0, 6));  // tie: cycle 5's parity
  ASSERT_EQ(pick.size(), 3u);
  EXPECT_EQ(frames[pick[0]].cycle % 2, 1);
}

TEST(SettleParity, TheParityIsChosenPerWindowSoAPhaseSlipIsFollowed) {
  // The layer's flight changes parity at cycle 24 (a phase kink passing): before it the pattern
  // shows on even cycles (20, 22), from it on odd ones. Every window holding the slip has at most
  // two stripes frames of one parity (e.g. cycles 22..27: even St F F, odd F St St), so none
  // settles until the window (cycles 24..29, frames 4..9) lies after the slip.
  auto frames = period_doubled(4, 20, 0);
  const auto after = period_doubled(10, 24, 1);
  frames.insert(frames.end(), after.begin(), after.end());
  EXPECT_EQ(settled_at(frames, best_parity_rule(3)), 9);
  EXPECT_EQ(tracker_settles_at(frames, best_parity_rule(3)), 9);
}
