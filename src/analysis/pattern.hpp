#pragma once
// The pattern label of a strobed column density or height field: flat, stripes, squares,
// hexagons, cellular (a disordered network of cells) or disordered (Moon, Swift & Swinney 2004,
// Secs. IV B-C, Figs. 3-4; background in /work/shared/notes/patterns.md). One classifier, used
// by the live /strobe recorder, `oscillon analyze`, `oscillon classify`, the sweep summary and
// the paper report.
//
// Evidence (every number is reported in PatternInfo):
//  1. The spectrum. With sidewalls the field's deviation from its mean is multiplied by a Tukey
//     window along each walled axis (cosine tapers over 10% of the side at each end) before the
//     FFT, and the power is divided by the window's mean square so that white noise keeps its
//     level. k* is the peak of the azimuthally averaged spectrum between the longest wavelength
//     (the box side; half of it along a walled axis) and 4 cells; lambda = 2 pi / k*. psi2, psi4,
//     psi6 = the angular order of the power on the ring |k - k*| <= 1.5 dk (pattern.hpp of old:
//     global, so a pattern of several domains has them low; kept as evidence).
//  2. Flat or patterned, against the layer's own fluctuations. noise_variance v_n is the
//     variance per cell of an unpatterned layer: for a column density the Poisson (shot-noise)
//     value, the mean count per cell = N dx dy / (Lx Ly) (classify_column_density); for another
//     field, given in the options or else estimated from the frame (median mode power away from
//     the pattern's band, / ln 2: the median of an exponential variable). The pattern's variance
//     var_p is the band power (|k - k*| <= 0.3 k*) above the noise's share of it (n_band v_n / N).
//     A pattern cell (a peak or a hole, area A_c = (lambda / 2)^2) holds v_n A_c / (dx dy) of
//     noise variance in its sum, so averaged over it the noise has rms sqrt(v_n dx dy / A_c):
//     relative fluctuations 1 / sqrt(grains per pattern cell) for Poisson counts. The signal-to-
//     noise ratio snr = sqrt(var_p) / sqrt(v_n dx dy / A_c); flat when snr < snr_min = 3 (three
//     standard deviations of the cell-averaged noise).
//  3. Local order, on the field smoothed with a Gaussian of width lambda / 8 (local_order.hpp):
//     the peaks and the holes (extrema over a disc of radius lambda / 3 beyond 0.5 std; none
//     within lambda / 4 of a wall), their nearest-neighbour bond order psi4 (4 neighbours) and
//     psi6 (6 neighbours; shells cut by a wall: its first shell only), and their mean
//     nearest-neighbour distance a; the coherence of the orientation field (window lambda / 2);
//     the cells (local_order.hpp: the components of the side opposite the distribution's tail,
//     at the levels leaving it 25% ... 45% of the area, that neither span the layer nor are cut by
//     a wall, of area lambda^2 / 16 ... 4 lambda^2: cells and cell_fraction) and the skewness of
//     the smoothed field.
//  4. Triads: the skewness of the windowed field band-passed to |k - k*| <= 0.3 k* (hexagons,
//     below), and the elongation of the spots on its tail side (local_order.hpp: spots of area
//     >= lambda^2 / 32 at the levels leaving that side 10%, 15%, 20% of the area).
//
// Decision (first match wins). The squares threshold is halfway between the psi4 of points
// without order (Poisson points: psi4 0.44, psi6 0.38, local_order.hpp) and a perfect lattice
// (1). The hexagons threshold allows the same lattice distortion: bonds whose angles scatter by
// sigma give psi_m ~ exp(-m^2 sigma^2 / 2), so psi4 = 0.72 is sigma = 0.20 rad, which makes
// psi6 = 0.72^(36/16) = 0.48 (halfway in psi6 itself, 0.69, would ask a hexagonal lattice to be
// half as distorted as a square one; the distorted hexagons of a 100-sigma box with sidewalls,
// tests/data/hex100-walls.toml, have psi6 0.5-0.6). The coherence threshold is halfway between
// an isotropic field's (~0.2) and stripes' (1).
//   flat       snr < 3
//   stripes    coherence >= 0.6
//   hexagons   significant triads, |triad_skewness| >= triad_skewness_min, and the psi6 of the
//              extrema on the tail side (peaks for triad_skewness > 0, holes for < 0) >= 0.48,
//              with a / lambda in [0.8, 1.6] (triangular lattice: a = 2 lambda / sqrt 3).
//              Hexagons are resonant triads: three waves at 120 degrees whose quadratic coupling
//              locks their phases, which skews the field band-passed to the pattern's band
//              (|k - k*| <= 0.3 k*; squares and stripes have no triads on the ring, a Gaussian
//              field such as random waves on the ring, whose extrema are nearly as ordered, psi6
//              ~0.5, none on average). triad_skewness_min = 2 standard errors of a Gaussian
//              field's with the frame's radial spectrum in the band: 2 sqrt(6 I / A), I = int
//              rho^3 d^2r (rho(r) = sum_b S_b n_b J0(k_b r) / sum_b S_b n_b; 0.061 lambda^2 for a
//              flat band), A the area the window leaves whole. The isolated extrema (spots, or
//              holes inside a honeycomb of ridges) are the tail and the lattice; the other side
//              is the honeycomb's vertices. The spots of that side are round (6-fold
//              symmetry makes a spot's second moments isotropic): spot_elongation <= 0.33, a
//              Gaussian ring field's mean (0.39) less two standard deviations (0.03 over a
//              160 x 160 box of lambda 16, test_analysis_pattern.cpp; clean hexagons 0.09, with
//              shot noise ~0.2, the 100-sigma run's <= 0.16); ridge pieces and irregular
//              elongated spots are not hexagons. A hexagonal lattice wins over a square one (a
//              triad-skewed field is no square pattern).
//   squares    the larger psi4 of peaks or holes >= 0.72, with a / lambda in [0.7, 1.4] (a = lambda)
//              (a lattice of peaks or holes needs at least 7 of them: a point and its neighbours)
//   cellular   low regions each enclosed by ridges: at least 4 cells (median over the
//              levels) and cell_fraction >= 0.5 (most of the cells' side enclosed, on average
//              over the levels: below half the area the low side of any field is in pieces
//              unless a pattern holds it together; the lanes of stripes and the sea around
//              isolated spots span or join up), and |skewness| >= 2 sqrt(6 / n_patches) (twice
//              the standard error of the skewness of a Gaussian field sampled at n_patches =
//              area / (lambda / 2)^2 independent patches: a thin network, not the symmetric
//              blobs of a random field, whose low side is in pieces too). Lattices and stripes
//              come first: cells with hexagonal order are hexagons, with square order squares.
//              On the real set (tests/data/pattern_frames.h5) the judged cells have
//              cell_fraction 0.56-1 (most >= 0.75); of the frames judged otherwise that reach
//              this rule, one has a symmetric field (056: 1.00, |skewness| 0.31 < 1.21), one
//              more than half its low side in cells (057, wavy stripes with bridges: 0.69), the
//              rest <= 0.42.
//   disordered otherwise
// confidence in [0.5, 1]: 0.5 at the threshold that decided, 1 far from it. For a lattice or
// stripes: 0.5 + 0.5 (x - x_min) / (1 - x_min), times the patterned-ness min(1, snr / 6)
// mapped the same way (0.5 + 0.5 clamp((snr - 3) / 3)); flat: 0.5 + 0.5 (1 - snr / 3);
// cellular: 0.5 + 0.5 (cell_fraction - 0.5) / 0.5; disordered: 0.5 + 0.5 (1 - the largest of
// x / x_min over the other labels' measures), clamped.
// A 1D profile (ny = 1) is flat or stripes (a periodic profile has no other pattern).
#include <span>
#include <string>

#include "analysis/fields.hpp"
#include "analysis/fourier.hpp"
#include "analysis/local_order.hpp"

namespace osc::analysis {

// Codes as stored in /strobe/pattern (0 ... 5).
enum class PatternType { Flat = 0, Stripes = 1, Squares = 2, Hexagons = 3, Disordered = 4, Cellular = 5 };
inline constexpr int kPatternTypes = 6;
// "flat", "stripes", "squares", "hexagons", "disordered", "cellular".
const char* to_string(PatternType t);
// The type of a label (as to_string); throws std::invalid_argument for another string.
PatternType pattern_type(const std::string& label);

struct PatternOptions {
  Walls walls;                     // sidewalls (windowed, edge extrema excluded)
  double noise_variance = 0;       // v_n per cell; 0: estimated from the frame (see above)
  double snr_min = 3.0;            // flat below
  double coherence_min = 0.6;      // stripes above
  double psi4_min = 0.72;          // (0.44 + 1) / 2
  double psi6_min = 0.48;          // the bond-angle disorder of psi4_min: 0.72^(36/16)
  double cell_fraction_min = 0.5;  // cellular above
  double spot_elongation_max = 0.33;  // hexagons: spots rounder than a Gaussian field's by 2 sd (pattern.hpp)
  double ring_halfwidth = 1.5;     // half-width of the k* ring for psi2/4/6, in radial bins dk
  double band_halfwidth = 0.3;     // half-width of the band for the pattern variance, in k*
  double peak_fraction = 0.25;     // ring modes above this fraction of the ring maximum are peaks
};

// Dominant wavenumber k* of an azimuthally averaged spectrum [1/sigma]: the bin b in
// [min_bin, max_bin] (max_bin < 0: all) with the largest S, refined by the S-weighted mean of k
// over bins b-1, b, b+1 within the range. 0 if S vanishes over the range.
double dominant_wavenumber(const RadialSpectrum& s, int min_bin = 1, int max_bin = -1);

// Angular structure of the power on the ring |(|k| - k_star)| <= halfwidth (global psi_m).
struct RingOrder {
  double psi2 = 0, psi4 = 0, psi6 = 0;
  int n_peaks = 0;           // distinct peaks on the ring
  int n_modes = 0;           // modes on the ring
  double ring_fraction = 0;  // ring power / total power of k != 0 modes
  double contrast = 0;       // largest ring mode power / mean power of k != 0 modes
};
RingOrder ring_order(const PowerSpectrum& p, double k_star, double halfwidth, double peak_fraction = 0.25);

// The local order of one set of extrema (peaks or holes).
struct ExtremaOrder {
  int count = 0;               // extrema found
  double psi4 = 0, psi6 = 0;   // bond order (NaN: too few)
  double spacing = 0;          // mean nearest-neighbour distance a [sigma] (NaN: too few)
};

struct PatternInfo {
  PatternType type = PatternType::Flat;
  std::string label = "flat";  // to_string(type)
  double confidence = 1;       // [0.5, 1], see above
  std::string reason;          // the rule that decided, with its numbers
  double k_star = 0;           // dominant wavenumber [1/sigma]
  double wavelength = 0;       // 2 pi / k* [sigma]; 0 if k* = 0
  // spectrum
  double psi2 = 0, psi4 = 0, psi6 = 0;  // global, on the ring
  int n_peaks = 0;
  double contrast = 0, ring_fraction = 0;
  // amplitude against the noise
  double mean = 0, rms = 0, relative_rms = 0;  // of the field (interior with walls)
  double noise_variance = 0;   // v_n per cell used
  double pattern_rms = 0;      // sqrt(var_p)
  double snr = 0;
  // local order
  ExtremaOrder peaks, holes;
  double coherence = 0;        // orientation field
  int cells = 0;
  double cell_fraction = 0;
  double skewness = 0, skewness_min = 0;  // of the smoothed field; 2 sqrt(6 / n_patches)
  double triad_skewness = 0;      // of the field band-passed to |k - k*| <= 0.3 k* (resonant triads)
  double triad_skewness_min = 0;  // 2 standard errors of a Gaussian field's: 2 sqrt(6 x 0.0608 lambda^2 / A)
  double spot_elongation = 0;     // of the triads' tail side's spots (local_order.hpp; NaN: none)
};

PatternInfo classify_pattern(std::span<const double> field, const Grid2D& grid, const PatternOptions& options = {});
inline PatternInfo classify_pattern(const Field2D& f, const PatternOptions& options = {}) {
  return classify_pattern(f.data, f.grid, options);
}

// A column density (grains per cell): noise_variance = its mean count per cell (shot noise of
// N grains in the box: N dx dy / (Lx Ly)).
PatternInfo classify_column_density(const Field2D& column_density, const Walls& walls = {});

}  // namespace osc::analysis
