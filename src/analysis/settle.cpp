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

std::ptrdiff_t settled_at(std::span<const SettleFrame> frames, const SettleSpec& rule) {
  if (rule.frames <= 0) return -1;
  const auto n = static_cast<std::size_t>(rule.frames);
  for (std::size_t i = n; i <= frames.size(); ++i)
    if (window_settled(frames.subspan(i - n, n), rule.wavelength_tol)) return static_cast<std::ptrdiff_t>(i - 1);
  return -1;
}

void SettleTracker::add(const SettleFrame& f) {
  if (rule_.frames <= 0) return;
  window_.push_back(f);
  while (window_.size() > static_cast<std::size_t>(rule_.frames)) window_.pop_front();
}

bool SettleTracker::settled() const {
  if (rule_.frames <= 0 || window_.size() < static_cast<std::size_t>(rule_.frames)) return false;
  const std::vector<SettleFrame> w(window_.begin(), window_.end());
  return window_settled(w, rule_.wavelength_tol);
}

}  // namespace osc::analysis
