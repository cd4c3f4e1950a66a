#include "analysis/settle.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace osc::analysis {

bool window_settled(std::span<const SettleFrame> window, double wavelength_tol) {
  if (window.empty()) return false;
  const PatternType label = window.front().label;
  for (const SettleFrame& f : window)
    if (f.label != label) return false;
  if (label == PatternType::Flat) return true;
  std::vector<double> w;
  w.reserve(window.size());
  for (const SettleFrame& f : window) {
    if (!(std::isfinite(f.wavelength) && f.wavelength > 0)) return false;
    w.push_back(f.wavelength);
  }
  std::sort(w.begin(), w.end());
  const std::size_t n = w.size();
  const double median = n % 2 == 1 ? w[n / 2] : 0.5 * (w[n / 2 - 1] + w[n / 2]);
  const double spread = std::max(median - w.front(), w.back() - median);
  return spread <= wavelength_tol * median;
}

std::vector<std::size_t> best_parity(std::span<const SettleFrame> window) {
  if (window.empty()) return {};
  const auto parity_of = [](const SettleFrame& f) -> std::int64_t { return ((f.cycle % 2) + 2) % 2; };
  const auto median_snr = [&](std::int64_t parity) {
    std::vector<double> v;
    for (const SettleFrame& f : window)
      if (parity_of(f) == parity && !std::isnan(f.snr)) v.push_back(f.snr);
    if (v.empty()) return -1.0;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  };
  const std::int64_t last = parity_of(window.back()), other = 1 - last;
  const std::int64_t parity = median_snr(other) > median_snr(last) ? other : last;
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < window.size(); ++i)
    if (parity_of(window[i]) == parity) out.push_back(i);
  return out;
}

std::vector<SettleFrame> rule_frames(std::span<const SettleFrame> window, const SettleSpec& rule) {
  if (rule.parity == SettleParity::Strobed) return {window.begin(), window.end()};
  std::vector<SettleFrame> out;
  for (const std::size_t i : best_parity(window)) out.push_back(window[i]);
  return out;
}

std::size_t window_length(const SettleSpec& rule) {
  const auto n = static_cast<std::size_t>(std::max<std::int64_t>(rule.frames, 0));
  return rule.parity == SettleParity::Best ? 2 * n : n;
}

namespace {
// The rule on one full window (window_length frames).
bool meets_rule(std::span<const SettleFrame> window, const SettleSpec& rule) {
  const std::vector<SettleFrame> f = rule_frames(window, rule);
  return f.size() >= static_cast<std::size_t>(rule.frames) && window_settled(f, rule.wavelength_tol);
}
}  // namespace

std::ptrdiff_t settled_at(std::span<const SettleFrame> frames, const SettleSpec& rule) {
  if (rule.frames <= 0) return -1;
  const std::size_t n = window_length(rule);
  for (std::size_t i = n; i <= frames.size(); ++i)
    if (meets_rule(frames.subspan(i - n, n), rule)) return static_cast<std::ptrdiff_t>(i - 1);
  return -1;
}

void SettleTracker::add(const SettleFrame& f) {
  if (rule_.frames <= 0) return;
  window_.push_back(f);
  while (window_.size() > window_length(rule_)) window_.pop_front();
}

bool SettleTracker::settled() const {
  if (rule_.frames <= 0 || window_.size() < window_length(rule_)) return false;
  const std::vector<SettleFrame> w(window_.begin(), window_.end());
  return meets_rule(w, rule_);
}

}  // namespace osc::analysis
