// The pattern classifier (Moon, Swift & Swinney 2004, Secs. IV B-C, Figs. 3-4). The evidence
// and the decision rule are documented in pattern.hpp.
#include "analysis/pattern.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace osc::analysis {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double clamp01(double x) { return std::isnan(x) ? 0.0 : std::clamp(x, 0.0, 1.0); }

// Tukey window along one axis: cosine tapers over `taper` (fraction of the side) at each end.
double tukey(double u, double taper) {  // u in (0, 1): position / side
  if (u < taper) return 0.5 * (1 - std::cos(kPi * u / taper));
  if (u > 1 - taper) return 0.5 * (1 - std::cos(kPi * (1 - u) / taper));
  return 1.0;
}
constexpr double kTaper = 0.1;
constexpr int kLatticePoints = 7;  // a lattice label needs a point and its 6 neighbours

// int_0^R rho(r)^3 2 pi r dr for the isotropic Gaussian field of the radial spectrum s restricted
// to |k - k*| <= h k*: rho(r) = sum_b S_b n_b J0(k_b r) / sum_b S_b n_b (pattern.cpp, triads).
// 0.0608 lambda^2 for a flat band [0.7, 1.3] k*.
double rho_cubed_integral(const RadialSpectrum& s, double k_star, double h, double R) {
  std::vector<std::pair<double, double>> bins;  // (k_b, weight)
  double wsum = 0;
  for (std::size_t b = 1; b < s.S.size(); ++b) {
    const double k = s.k(static_cast<int>(b));
    if (std::abs(k - k_star) > h * k_star || s.count[b] == 0) continue;
    bins.push_back({k, s.S[b] * s.count[b]});
    wsum += s.S[b] * s.count[b];
  }
  if (!(wsum > 0) || !(k_star > 0)) return kNaN;
  const double dr = 2 * kPi / k_star / 40;
  double I = 0;
  for (double r = 0.5 * dr; r < R; r += dr) {
    double rho = 0;
    for (const auto& [k, wb] : bins) rho += wb * std::cyl_bessel_j(0.0, k * r);
    rho /= wsum;
    I += rho * rho * rho * 2 * kPi * r * dr;
  }
  return I;
}

// Excess over a threshold, relative to the distance from the threshold to 1 (NaN -> -inf).
double excess(double x, double xmin) {
  return std::isnan(x) ? -std::numeric_limits<double>::infinity() : (x - xmin) / (1 - xmin);
}

}  // namespace

const char* to_string(PatternType t) {
  switch (t) {
    case PatternType::Flat: return "flat";
    case PatternType::Stripes: return "stripes";
    case PatternType::Squares: return "squares";
    case PatternType::Hexagons: return "hexagons";
    case PatternType::Disordered: return "disordered";
    case PatternType::Cellular: return "cellular";
  }
  return "disordered";
}

PatternType pattern_type(const std::string& label) {
  for (int c = 0; c < kPatternTypes; ++c)
    if (label == to_string(static_cast<PatternType>(c))) return static_cast<PatternType>(c);
  throw std::invalid_argument("pattern label \"" + label +
                              "\": not one of flat, stripes, squares, hexagons, disordered, cellular");
}

double dominant_wavenumber(const RadialSpectrum& s, int min_bin, int max_bin) {
  const int nb = static_cast<int>(s.S.size());
  min_bin = std::max(min_bin, 0);
  const int top = max_bin < 0 ? nb - 1 : std::min(max_bin, nb - 1);
  int best = -1;
  for (int b = min_bin; b <= top; ++b)
    if (s.count[b] > 0 && s.S[b] > 0 && (best < 0 || s.S[b] > s.S[best])) best = b;
  if (best < 0) return 0.0;
  double w = 0, wk = 0;
  for (int b = std::max(best - 1, min_bin); b <= std::min(best + 1, top); ++b) {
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
  // Distinct peaks: strong ring modes grouped by angle (a gap larger than min(1.5 dk / k*, pi/6)
  // between angle-sorted neighbours separates two; a closed ring has none).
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
    o.n_peaks = gaps;
  }
  return o;
}

PatternInfo classify_pattern(std::span<const double> field, const Grid2D& grid, const PatternOptions& opt) {
  if (field.size() != grid.size()) throw std::invalid_argument("analysis: field size does not match its grid");
  if (grid.size() < 2) throw std::invalid_argument("analysis: classify_pattern needs >= 2 cells");
  const Walls walls{opt.walls.x && grid.nx > 1, opt.walls.y && grid.ny > 1};
  PatternInfo info;

  // Window (1 along periodic axes), the interior-weighted mean, the windowed deviation.
  std::vector<double> w(field.size(), 1.0);
  for (int iy = 0; iy < grid.ny; ++iy)
    for (int ix = 0; ix < grid.nx; ++ix) {
      double v = 1.0;
      if (walls.x) v *= tukey((ix + 0.5) / grid.nx, kTaper);
      if (walls.y) v *= tukey((iy + 0.5) / grid.ny, kTaper);
      w[grid.index(ix, iy)] = v;
    }
  double sw = 0, swf = 0, sw2 = 0;
  for (std::size_t i = 0; i < field.size(); ++i) sw += w[i], swf += w[i] * field[i], sw2 += w[i] * w[i];
  const double mean = swf / sw;
  double var = 0;
  for (std::size_t i = 0; i < field.size(); ++i) var += w[i] * (field[i] - mean) * (field[i] - mean);
  var /= sw;
  info.mean = mean;
  info.rms = std::sqrt(var);
  info.relative_rms = mean != 0 ? info.rms / std::abs(mean) : (info.rms > 0 ? std::numeric_limits<double>::infinity() : 0.0);
  std::vector<double> dev(field.size());
  for (std::size_t i = 0; i < field.size(); ++i) dev[i] = w[i] * (field[i] - mean);
  PowerSpectrum p = power_spectrum(dev, grid);
  const double norm = sw2 / static_cast<double>(field.size());  // mean square of the window
  for (double& v : p.power) v /= norm;

  // Wavelength: the peak of S(k) between the longest allowed wavelength and 4 cells.
  const RadialSpectrum s = azimuthal_average(p);
  const int min_bin = walls.any() ? 2 : 1;
  const double k_max = 2 * kPi / (4 * std::max(grid.dx, grid.ny > 1 ? grid.dy : grid.dx));
  info.k_star = dominant_wavenumber(s, min_bin, static_cast<int>(std::floor(k_max / s.dk)));
  info.wavelength = info.k_star > 0 ? 2 * kPi / info.k_star : 0.0;
  const RingOrder o = ring_order(p, info.k_star, opt.ring_halfwidth * s.dk, opt.peak_fraction);
  info.psi2 = o.psi2;
  info.psi4 = o.psi4;
  info.psi6 = o.psi6;
  info.n_peaks = o.n_peaks;
  info.contrast = o.contrast;
  info.ring_fraction = o.ring_fraction;

  // Pattern variance in the band around k* against the noise.
  const double Ncells = static_cast<double>(grid.size());
  double band = 0;
  int n_band = 0;
  std::vector<double> outside;
  for (int my = 0; my < grid.ny; ++my)
    for (int mx = 0; mx < grid.nx; ++mx) {
      if (mx == 0 && my == 0) continue;
      const double k = std::hypot(p.kx(mx), p.ky(my));
      if (info.k_star > 0 && std::abs(k - info.k_star) <= opt.band_halfwidth * info.k_star) {
        band += p.at(mx, my);
        ++n_band;
      } else if (k > 2 * info.k_star) {
        outside.push_back(p.at(mx, my));
      }
    }
  double vn = opt.noise_variance;
  if (!(vn > 0) && !outside.empty()) {
    auto mid = outside.begin() + static_cast<std::ptrdiff_t>(outside.size() / 2);
    std::nth_element(outside.begin(), mid, outside.end());
    vn = *mid / std::log(2.0) * Ncells;
  }
  info.noise_variance = vn;
  const double var_p = std::max(band - n_band * vn / Ncells, 0.0);
  info.pattern_rms = std::sqrt(var_p);
  const double cell_area = 0.25 * info.wavelength * info.wavelength;  // (lambda / 2)^2
  const double cell_dy = grid.ny > 1 ? grid.dy : grid.Ly();
  const double noise_cell = std::sqrt(vn * grid.dx * cell_dy / std::max(cell_area, grid.dx * cell_dy));
  info.snr = info.k_star <= 0 ? 0.0
             : noise_cell > 0 ? info.pattern_rms / noise_cell
             : (info.pattern_rms > 0 ? std::numeric_limits<double>::infinity() : 0.0);
  const double patterned = 0.5 + 0.5 * clamp01((info.snr - opt.snr_min) / opt.snr_min);

  auto decide = [&](PatternType t, double confidence, std::string reason) {
    info.type = t;
    info.label = to_string(t);
    info.confidence = std::clamp(confidence, 0.5, 1.0);
    info.reason = std::move(reason);
    return info;
  };
  if (info.snr < opt.snr_min)
    return decide(PatternType::Flat, 0.5 + 0.5 * (1 - info.snr / opt.snr_min),
                  fmt::format("snr {:.2f} < {:.1f}", info.snr, opt.snr_min));
  if (grid.ny == 1)
    return decide(PatternType::Stripes, patterned, fmt::format("1D profile, snr {:.2f}", info.snr));

  // Local order on the smoothed field.
  const double lam = info.wavelength;
  const std::vector<double> f(field.begin(), field.end());
  const std::vector<double> g = gaussian_smooth(f, grid, lam / 8, walls);
  const double edge = lam / 4, margin = lam / 2;
  auto order_of = [&](int sign) {
    ExtremaOrder e;
    const auto pts = find_extrema(g, grid, sign, lam / 3, 0.5, edge, walls);
    e.count = static_cast<int>(pts.size());
    const BondOrder b4 = bond_order(pts, grid, 4, walls, edge);
    const BondOrder b6 = bond_order(pts, grid, 6, walls, edge);
    e.psi4 = b4.psi;
    e.psi6 = b6.psi;
    e.spacing = b4.nn_distance;
    return e;
  };
  info.peaks = order_of(+1);
  info.holes = order_of(-1);
  info.coherence = orientation_coherence(g, grid, lam / 4, lam / 2, walls);
  const CellNetwork net = cell_network(g, grid, lam * lam / 16, 4 * lam * lam, walls);
  info.cells = net.cells;
  info.cell_fraction = net.cell_fraction;
  info.skewness = net.skewness;
  double interior = grid.Lx() * grid.Ly();
  if (walls.x) interior *= std::max(0.0, 1 - 2 * margin / grid.Lx());
  if (walls.y) interior *= std::max(0.0, 1 - 2 * margin / grid.Ly());
  info.skewness_min = 2 * std::sqrt(6 / std::max(interior / (0.25 * lam * lam), 1.0));

  // Triads: the skewness of the windowed field band-passed to the pattern's band (|k - k*| <=
  // 0.3 k*), over the cells the window leaves whole, against a Gaussian field's with the same
  // radial spectrum (the disordered pattern of that spectrum: random waves on the ring, random
  // orientations and phases): over an area A, var(skewness) = (6 / A) int rho^3 d^2r with
  // rho(r) = sum_b S_b n_b J0(k_b r) / sum_b S_b n_b over the band's radial bins (the band's
  // int rho d^2r = 0), integrated out to half the shorter side.
  {
    const std::vector<double> b = band_pass(dev, grid, (1 - opt.band_halfwidth) * info.k_star,
                                            (1 + opt.band_halfwidth) * info.k_star);
    double n = 0, s1 = 0, s2 = 0, s3 = 0;
    for (std::size_t i = 0; i < b.size(); ++i)
      if (w[i] == 1.0) n += 1, s1 += b[i];
    const double m = n > 0 ? s1 / n : 0.0;
    for (std::size_t i = 0; i < b.size(); ++i)
      if (w[i] == 1.0) s2 += (b[i] - m) * (b[i] - m), s3 += (b[i] - m) * (b[i] - m) * (b[i] - m);
    info.triad_skewness = s2 > 0 ? (s3 / n) / std::pow(s2 / n, 1.5) : 0.0;
    const double area = n * grid.dx * grid.dy;
    info.triad_skewness_min = area > 0 ? 2 * std::sqrt(6 * rho_cubed_integral(s, info.k_star, opt.band_halfwidth,
                                                                               0.5 * std::min(grid.Lx(), grid.Ly())) /
                                                        area)
                                       : kNaN;
  }

  // The spots of the triads' tail side (the lattice of hexagons): their elongation.
  info.spot_elongation = spot_elongation(g, grid, info.triad_skewness >= 0 ? +1 : -1, lam * lam / 32, walls);

  if (info.coherence >= opt.coherence_min)
    return decide(PatternType::Stripes, std::min(0.5 + 0.5 * excess(info.coherence, opt.coherence_min), patterned),
                  fmt::format("coherence {:.2f} >= {:.2f}", info.coherence, opt.coherence_min));

  // The better lattice of peaks or holes, with a spacing that fits the wavelength.
  struct Lattice {
    double e = -std::numeric_limits<double>::infinity();
    double psi = kNaN;
    const char* of = "";
  };
  // Hexagons are the pattern of resonant triads (three waves at 120 degrees whose quadratic
  // coupling locks their phases): the band-passed field is skewed beyond a Gaussian field's (a
  // random superposition of waves on the ring, whose extrema are nearly as ordered; squares and
  // stripes have no triads on the ring), and the lattice is the isolated extrema on the tail
  // side (bright spots: triad skewness > 0; holes inside a honeycomb of ridges: < 0); the other
  // side is the honeycomb's vertices. Squares are symmetric: either side.
  const bool tail_peaks = info.triad_skewness >= 0;
  const bool round = !(info.spot_elongation > opt.spot_elongation_max);
  const bool triads = std::abs(info.triad_skewness) >= info.triad_skewness_min && round;
  auto best = [&](int m, double psi_min, double lo, double hi) {
    Lattice L;
    for (const auto& [ex, of] : {std::pair{&info.peaks, "peaks"}, std::pair{&info.holes, "holes"}}) {
      if (ex->count < kLatticePoints) continue;
      if (m == 6 && (!triads || (ex == &info.peaks) != tail_peaks)) continue;
      const double psi = m == 4 ? ex->psi4 : ex->psi6;
      const double a = ex->spacing / lam;
      if (!(a >= lo && a <= hi)) continue;
      const double e = excess(psi, psi_min);
      if (e > L.e) L = {e, psi, of};
    }
    return L;
  };
  const Lattice hex = best(6, opt.psi6_min, 0.8, 1.6), sq = best(4, opt.psi4_min, 0.7, 1.4);
  if (hex.e >= 0)  // a triad-skewed field is no square pattern, whatever lattice its other side fits
    return decide(PatternType::Hexagons, std::min(0.5 + 0.5 * hex.e, patterned),
                  fmt::format("psi6 of {} {:.2f} >= {:.2f}, triad skewness {:.2f} beyond {:.2f}, spot elongation "
                              "{:.2f} <= {:.2f}",
                              hex.of, hex.psi, opt.psi6_min, info.triad_skewness, info.triad_skewness_min,
                              info.spot_elongation, opt.spot_elongation_max));
  if (sq.e >= 0)
    return decide(PatternType::Squares, std::min(0.5 + 0.5 * sq.e, patterned),
                  fmt::format("psi4 of {} {:.2f} >= {:.2f}", sq.of, sq.psi, opt.psi4_min));
  if (info.cells >= 4 && info.cell_fraction >= opt.cell_fraction_min &&
      std::abs(info.skewness) >= info.skewness_min)
    return decide(PatternType::Cellular,
                  std::min(0.5 + 0.5 * excess(info.cell_fraction, opt.cell_fraction_min), patterned),
                  fmt::format("{} cells, cell fraction {:.2f}, skewness {:.2f} >= {:.2f}", info.cells,
                              info.cell_fraction, info.skewness, info.skewness_min));
  // Disordered: how far from every other label's threshold.
  double nearest = 0;
  nearest = std::max(nearest, info.coherence / opt.coherence_min);
  nearest = std::max(nearest, (std::isnan(hex.psi) ? 0.0 : hex.psi) / opt.psi6_min);
  nearest = std::max(nearest, (std::isnan(sq.psi) ? 0.0 : sq.psi) / opt.psi4_min);
  nearest = std::max(nearest, std::min(info.cell_fraction / opt.cell_fraction_min,
                                       std::abs(info.skewness) / info.skewness_min));
  return decide(PatternType::Disordered, std::min(0.5 + 0.5 * clamp01(1 - nearest), patterned),
                fmt::format("no order: coherence {:.2f}, psi4 {:.2f}, psi6 {:.2f}, cell fraction {:.2f}, "
                            "skewness {:.2f}",
                            info.coherence, std::max(info.peaks.psi4, info.holes.psi4),
                            std::max(info.peaks.psi6, info.holes.psi6), info.cell_fraction, info.skewness));
}

PatternInfo classify_column_density(const Field2D& cd, const Walls& walls) {
  PatternOptions opt;
  opt.walls = walls;
  double sum = 0;
  for (double c : cd.data) sum += c;
  opt.noise_variance = sum / static_cast<double>(std::max<std::size_t>(cd.data.size(), 1));  // Poisson
  if (!(opt.noise_variance > 0)) opt.noise_variance = 1e-300;  // an empty box: flat
  return classify_pattern(cd, opt);
}

}  // namespace osc::analysis
