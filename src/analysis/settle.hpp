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
// Nothing else is asked: not the f/2-f/4 response, not the amplitude. A run that reaches the cap
// without meeting the rule is "unsettled". With sidewalls or periodic sides the wavelength moves
// in steps (whole numbers of wavelengths fit the box: a 100 sigma side holds 8 or 9 of 12 sigma,
// 12.5 against 11.1, 11% apart), so a tolerance below the step size asks that the mode stay put.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <span>

#include "analysis/pattern.hpp"
#include "core/config.hpp"

namespace osc::analysis {

struct SettleFrame {
  PatternType label = PatternType::Flat;
  double wavelength = 0;  // [sigma]
};

// Whether the frames of `window` (all of them) meet the rule with tolerance `wavelength_tol`.
// An empty window has not settled.
bool window_settled(std::span<const SettleFrame> window, double wavelength_tol);

// The first index i at which frames[i - n + 1 .. i] meet the rule (n = rule.frames), or -1 when
// none does (or rule.frames = 0: the rule is off).
std::ptrdiff_t settled_at(std::span<const SettleFrame> frames, const SettleSpec& rule);

// The rule applied frame by frame (the live run): the last rule.frames frames.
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
