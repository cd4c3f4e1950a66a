#pragma once
// The settle rule of the phase-diagram maps (docs/phase-diagrams.md): a run's last stage may end
// once its pattern has settled, its `cycles` being the cap (core/config.hpp, SettleSpec; the run
// file's [settle] section).
//
// Rule. The strobed frames of the last stage, each with its pattern label and wavelength
// (classify_column_density, pattern.hpp: /strobe/pattern and /strobe/pattern_wavelength), are
// taken in order. The pattern has settled at frame i when the n = settle.frames frames
// i - n + 1 ... i
//   * all carry the same label, and
//   * unless that label is "flat" (a flat layer has no wavelength), have finite, positive
//     wavelengths that all lie within wavelength_tol of their median:
//     max_j |lambda_j - median| <= wavelength_tol * median.
// The run stops at the cycle boundary after frame i (the first frame at which the rule holds).
// Nothing else is asked: not the f/2-f/4 response, not the amplitude.
//
// Parity (settle.parity = "best", frames strobed every cycle). A period-doubled (f/4) pattern
// repeats every 4 cycles and, at a fixed drive phase, is at full contrast on the cycles of one
// parity and near its node, where it reads flat, on the others (measured: the (6, 0.8) map
// point, snr 6 and 1.8 on alternate cycles); which parity is the layer's choice (the phase of its
// period-doubled flight). So the window is the last 2n frames, and the rule is applied to those
// of the parity (even or odd cycle) whose frames have the larger median snr (PatternInfo::snr;
// a tie: the parity of the last frame). An f/2 pattern shows at both parities (complementary
// frames), so it is seen either way. A run that reaches the cap
// without meeting the rule is "unsettled". With sidewalls or periodic sides the wavelength moves
// in steps (whole numbers of wavelengths fit the box: a 100 sigma side holds 8 or 9 of 12 sigma,
// 12.5 against 11.1, 11% apart), so a tolerance below the step size asks that the mode stay put.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <span>
#include <vector>

#include "analysis/pattern.hpp"
#include "core/config.hpp"

namespace osc::analysis {

struct SettleFrame {
  PatternType label = PatternType::Flat;
  double wavelength = 0;  // [sigma]
  std::int64_t cycle = 0;  // the run cycle it was strobed at (parity)
  double snr = 0;          // PatternInfo::snr (parity)
};

// Whether the frames of `window` (all of them) meet the rule with tolerance `wavelength_tol`.
// An empty window has not settled.
bool window_settled(std::span<const SettleFrame> window, double wavelength_tol);

// The positions in `window` of the frames of the parity (cycle % 2) whose frames have the larger
// median snr; a tie (or NaN): the parity of the last frame. Empty for an empty window.
std::vector<std::size_t> best_parity(std::span<const SettleFrame> window);

// The frames the rule looks at in `window` (rule.parity: all, or those of best_parity).
std::vector<SettleFrame> rule_frames(std::span<const SettleFrame> window, const SettleSpec& rule);

// The frames of the last stage that the rule's window holds: the last rule.frames (2 x
// rule.frames with parity "best") of `frames`.
std::size_t window_length(const SettleSpec& rule);

// The first index i at which the window ending at frame i (window_length frames) meets the rule
// on its rule_frames, or -1 when none does (or rule.frames = 0: the rule is off).
std::ptrdiff_t settled_at(std::span<const SettleFrame> frames, const SettleSpec& rule);

// The rule applied frame by frame (the live run): the last window_length frames.
class SettleTracker {
 public:
  explicit SettleTracker(const SettleSpec& rule = {}) : rule_(rule) {}
  void add(const SettleFrame& f);
  void reset() { window_.clear(); }
  bool settled() const;            // the last rule.frames frames meet the rule
  std::size_t frames() const { return window_.size(); }
  const SettleSpec& rule() const { return rule_; }

 private:
  SettleSpec rule_;
  std::deque<SettleFrame> window_;  // at most rule.frames
};

}  // namespace osc::analysis
