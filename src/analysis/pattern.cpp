// Pattern classification from the power spectrum (Moon, Swift & Swinney 2004, Secs. IV B-C,
// Figs. 3-4). The decision rule and the order parameters are documented in pattern.hpp.
#include "analysis/pattern.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <vector>

namespace osc::analysis {
namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

const char* to_string(PatternType t) {
  switch (t) {
    case PatternType::Flat: return "flat";
    case PatternType::Stripes: return "stripes";
    case PatternType::Squares: return "squares";
    case PatternType::Hexagons: return "hexagons";
    case PatternType::Disordered: return "disordered";
  }
  return "disordered";
}

double dominant_wavenumber(const RadialSpectrum& s, int min_bin) {
  const int nb = static_cast<int>(s.S.size());
  min_bin = std::max(min_bin, 0);
  int best = -1;
  for (int b = min_bin; b < nb; ++b)
    if (s.count[b] > 0 && s.S[b] > 0 && (best < 0 || s.S[b] > s.S[best])) best = b;
  if (best < 0) return 0.0;
  double w = 0, wk = 0;
  for (int b = std::max(best - 1, min_bin); b <= std::min(best + 1, nb - 1); ++b) {
    w += s.S[b];
    wk += s.S[b] * s.k(b);
  }
  return wk / w;
}

RingOrder ring_order(const PowerSpectrum& p, double k_star, double halfwidth, double peak_fraction) {
  const Grid2D& g = p.grid;
  RingOrder o;
  double total = 0, ring = 0, pmax = 0;
  int n_nonzero = 0;
  std::complex<double> z2, z4, z6;
  struct RingMode {
    double theta, power;
  };
  std::vector<RingMode> modes;
  for (int my = 0; my < g.ny; ++my) {
    for (int mx = 0; mx < g.nx; ++mx) {
      if (mx == 0 && my == 0) continue;
      const double P = p.at(mx, my);
      total += P;
      ++n_nonzero;
      const double kx = p.kx(mx), ky = p.ky(my);
      if (std::abs(std::hypot(kx, ky) - k_star) > halfwidth) continue;
      const double theta = std::atan2(ky, kx);
      ring += P;
      z2 += std::polar(P, 2 * theta);
      z4 += std::polar(P, 4 * theta);
      z6 += std::polar(P, 6 * theta);
      pmax = std::max(pmax, P);
      modes.push_back({theta, P});
    }
  }
  o.n_modes = static_cast<int>(modes.size());
  if (ring > 0) {
    o.psi2 = std::abs(z2) / ring;
    o.psi4 = std::abs(z4) / ring;
    o.psi6 = std::abs(z6) / ring;
  }
  if (total > 0) {
    o.ring_fraction = ring / total;
    o.contrast = pmax / (total / n_nonzero);
  }
  // Distinct peaks: strong ring modes grouped by angle.
  std::vector<double> angles;
  for (const RingMode& m : modes)
    if (pmax > 0 && m.power >= peak_fraction * pmax) angles.push_back(m.theta);
  if (!angles.empty() && k_star > 0) {
    std::sort(angles.begin(), angles.end());
    const double merge = std::min(1.5 * radial_bin_width(g) / k_star, kPi / 6);
    int gaps = 0;
    for (std::size_t i = 0; i < angles.size(); ++i) {
      const double next = (i + 1 < angles.size()) ? angles[i + 1] : angles[0] + 2 * kPi;
      if (next - angles[i] > merge) ++gaps;
    }
    o.n_peaks = gaps;  // one peak ends at each large gap; a closed ring has none
  }
  return o;
}

PatternInfo classify_pattern(std::span<const double> field, const Grid2D& grid,
                             const PatternOptions& opt) {
  PatternInfo info;
  const PowerSpectrum p = power_spectrum(field, grid);  // validates field against grid
  double mean = 0;
  for (double v : field) mean += v;
  mean /= static_cast<double>(field.size());
  double var = 0;
  for (double v : field) var += (v - mean) * (v - mean);
  var /= static_cast<double>(field.size());
  info.mean = mean;
  info.rms = std::sqrt(var);
  const double inf = std::numeric_limits<double>::infinity();
  info.relative_rms = mean != 0 ? info.rms / std::abs(mean) : (info.rms > 0 ? inf : 0.0);

  const RadialSpectrum s = azimuthal_average(p);
  info.k_star = dominant_wavenumber(s, opt.min_bin);
  info.wavelength = info.k_star > 0 ? 2 * kPi / info.k_star : 0.0;
  const RingOrder o = ring_order(p, info.k_star, opt.ring_halfwidth * s.dk, opt.peak_fraction);
  info.psi2 = o.psi2;
  info.psi4 = o.psi4;
  info.psi6 = o.psi6;
  info.n_peaks = o.n_peaks;
  info.contrast = o.contrast;
  info.ring_fraction = o.ring_fraction;

  if (info.relative_rms < opt.flat_rms) info.type = PatternType::Flat;
  else if (info.k_star <= 0 || info.contrast < opt.contrast_min) info.type = PatternType::Disordered;
  else if (info.psi2 >= opt.psi_min) info.type = PatternType::Stripes;
  else if (info.psi4 >= opt.psi_min) info.type = PatternType::Squares;
  else if (info.psi6 >= opt.psi_min) info.type = PatternType::Hexagons;
  else info.type = PatternType::Disordered;
  info.label = to_string(info.type);
  return info;
}

}  // namespace osc::analysis
