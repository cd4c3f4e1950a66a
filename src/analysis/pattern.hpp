#pragma once
// Pattern type and wavelength from the 2D power spectrum of a strobed height or column-density
// field (Moon, Swift & Swinney 2004, Secs. IV B-C, Figs. 3-4: flat, stripes, squares, hexagons,
// disordered "randomly moving peaks"). The usual analysis of this field's papers: the
// azimuthally averaged spectrum S(k) gives the wavelength lambda = 2 pi / k*, and the angular
// distribution of power on the k* ring gives the symmetry (for a real field P(k) = P(-k), so
// stripes put 2 peaks on the ring, squares 4 and hexagons 6).
//
// Angular order parameters on the ring R = { k : |(|k| - k*)| <= ring_halfwidth dk }:
//   psi_m = | sum_{k in R} P(k) e^{i m theta_k} | / sum_{k in R} P(k),   m = 2, 4, 6,
// with theta_k the angle of k. Ideal values: stripes psi2 = psi4 = psi6 = 1; squares psi2 = 0,
// psi4 = 1, psi6 = 0; hexagons psi2 = psi4 = 0, psi6 = 1; an isotropic ring gives all ~ 0.
//
// Decision rule of classify_pattern (first match wins; thresholds in PatternOptions):
//   1. flat        if rms / |mean| < flat_rms (rms = standard deviation of the field over the
//                  cells; a field with mean 0 is flat only if rms = 0). Meant for non-negative
//                  fields such as heights and column densities.
//   2. disordered  if contrast < contrast_min: no mode stands out of the noise. contrast is the
//                  largest mode power on the ring over the mean power of all k != 0 modes; for
//                  white noise on N cells it is about ln(N/2) (~10 for 128 x 128), for a
//                  pattern it is of order N times the fraction of the variance in the peak mode.
//   3. stripes     if psi2 >= psi_min,
//   4. squares     if psi4 >= psi_min,
//   5. hexagons    if psi6 >= psi_min,
//   6. disordered  otherwise (a ring without 2-, 4- or 6-fold order).
// n_peaks (reported, not used by the rule) counts distinct peaks on the ring: the ring modes
// with P >= peak_fraction * (largest ring power), grouped by angle (a gap larger than
// min(1.5 dk / k*, pi/6) between angle-sorted neighbours separates two peaks; a closed
// ring with no such gap counts 0).
// A 1D profile (ny = 1) has only the modes +-k on the ring, so a periodic profile is "stripes".
#include <span>
#include <string>

#include "analysis/fields.hpp"
#include "analysis/fourier.hpp"

namespace osc::analysis {

enum class PatternType { Flat, Stripes, Squares, Hexagons, Disordered };
// "flat", "stripes", "squares", "hexagons", "disordered".
const char* to_string(PatternType t);

struct PatternOptions {
  double flat_rms = 0.05;       // flat below this rms / |mean|
  double contrast_min = 20.0;   // disordered below this peak-over-mean power ratio
  double psi_min = 0.6;         // angular order needed for stripes / squares / hexagons
  double ring_halfwidth = 1.5;  // half-width of the k* ring, in units of the radial bin dk
  double peak_fraction = 0.25;  // ring modes above this fraction of the ring maximum are peaks
  int min_bin = 1;              // lowest radial bin (in dk) where k* may lie
};

// Dominant wavenumber k* of an azimuthally averaged spectrum [1/sigma]: the bin b >= min_bin
// with the largest S, refined by the S-weighted mean of k over bins b-1, b, b+1 (bins below
// min_bin excluded). 0 if S vanishes for all bins >= min_bin.
double dominant_wavenumber(const RadialSpectrum& s, int min_bin = 1);

// Angular structure of the power on the ring |(|k| - k_star)| <= halfwidth (see above).
struct RingOrder {
  double psi2 = 0, psi4 = 0, psi6 = 0;
  int n_peaks = 0;
  int n_modes = 0;           // modes on the ring
  double ring_fraction = 0;  // ring power / total power of k != 0 modes
  double contrast = 0;       // largest ring mode power / mean power of k != 0 modes
};
RingOrder ring_order(const PowerSpectrum& p, double k_star, double halfwidth,
                     double peak_fraction = 0.25);

struct PatternInfo {
  PatternType type = PatternType::Flat;
  std::string label = "flat";  // to_string(type)
  double k_star = 0;           // dominant wavenumber [1/sigma]
  double wavelength = 0;       // 2 pi / k* [sigma]; 0 if k* = 0
  double psi2 = 0, psi4 = 0, psi6 = 0;
  int n_peaks = 0;
  double contrast = 0;       // see RingOrder
  double ring_fraction = 0;  // see RingOrder
  double mean = 0;           // mean of the field
  double rms = 0;            // rms amplitude: standard deviation of the field over the cells
  double relative_rms = 0;   // rms / |mean|
};

PatternInfo classify_pattern(std::span<const double> field, const Grid2D& grid,
                             const PatternOptions& options = {});
inline PatternInfo classify_pattern(const Field2D& f, const PatternOptions& options = {}) {
  return classify_pattern(f.data, f.grid, options);
}

}  // namespace osc::analysis
