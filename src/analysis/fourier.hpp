#pragma once
// Fourier analysis of height / column-density fields with FFTW (real-to-complex), for the
// pattern amplitude of Moon, Swift & Swinney 2004, Sec. IV A and Fig. 1 ("the amplitude of the
// most intense Fourier mode of the envelope of the layer, ... averaged over the next ten
// f/2-strobed frames", error bars = standard deviation), and the power spectrum used by the
// pattern classification (pattern.hpp) and the space-time analysis (spacetime.hpp, Fig. 2).
//
// Conventions. A field on a Grid2D is sampled at the cell centres x = (ix + 1/2) dx,
// y = (iy + 1/2) dy. Mode (mx, my) has wave vector k = (2 pi mx / Lx, 2 pi my / Ly) [1/sigma],
// with mx, my taken in the symmetric ranges (-n/2, n/2]. Its complex coefficient is
//   F(k) = sum_cells h(x, y) exp(-i k.(x, y))          (the FFTW forward sign)
// so that a field h = h0 + a cos(k.x + phi) with k on the grid gives F(k) = (a N / 2) e^{i phi},
// N = nx ny. We report
//   amplitude = 2 |F(k)| / N   (|F(k)| / N for the self-conjugate modes, i.e. mx in {0, nx/2}
//                               and my in {0, ny/2} with the halves only for even n)
//   phase     = arg F(k)       (phi above; a crest of the mode lies at k.x = -phi)
// so the cosine above gives exactly amplitude a and phase phi, whatever h0.
// The power spectrum is P(k) = |F(k)|^2 / N^2 over the full k-plane, so that the sum of P over
// all k != 0 is the variance of the field (Parseval); the cosine above gives P = a^2 / 4 at
// each of +k and -k.
#include <cstddef>
#include <span>
#include <vector>

#include "analysis/fields.hpp"

namespace osc::analysis {

// One Fourier mode of a field (see the conventions above).
struct FourierMode {
  int mx = 0, my = 0;        // integer wave numbers in (-nx/2, nx/2] x (-ny/2, ny/2]
  double kx = 0, ky = 0;     // wave vector [1/sigma]
  double k = 0;              // |k| [1/sigma]
  double wavelength = 0;     // 2 pi / |k| [sigma]; 0 for the k = 0 mode
  double amplitude = 0;      // a of h = h0 + a cos(k.x + phi) [field units]
  double phase = 0;          // phi [rad]
};

// The most intense Fourier mode with k != 0 (largest amplitude; ties go to the smaller |k|,
// then to the first in FFTW's order). Only one of each pair +k, -k is considered; the one
// returned has mx >= 0 (and my >= 0 when mx = 0). Works for 1D profiles (ny = 1): then
// my = ky = 0. A constant field returns amplitude 0 (and the first non-zero mode).
// Throws std::invalid_argument if field.size() != grid.size() or the grid has a single cell.
FourierMode dominant_mode(std::span<const double> field, const Grid2D& grid);
inline FourierMode dominant_mode(const Field2D& f) { return dominant_mode(f.data, f.grid); }

// The mode (mx, my) of a field (mx, my taken modulo nx, ny).
FourierMode fourier_mode(std::span<const double> field, const Grid2D& grid, int mx, int my);

// Full-plane power spectrum, P(k) = |F(k)|^2 / N^2, stored in FFT order:
// power[my * nx + mx] for mx in [0, nx), my in [0, ny); signed_mx / signed_my map an index
// to (-n/2, n/2]. P(k) = P(-k) for a real field.
struct PowerSpectrum {
  Grid2D grid;                 // the grid of the field it came from
  std::vector<double> power;   // [field units^2]

  int signed_mx(int mx) const { return mx > grid.nx / 2 ? mx - grid.nx : mx; }
  int signed_my(int my) const { return my > grid.ny / 2 ? my - grid.ny : my; }
  double kx(int mx) const;     // [1/sigma]
  double ky(int my) const;
  double at(int mx, int my) const { return power[grid.index(mx, my)]; }
};
PowerSpectrum power_spectrum(std::span<const double> field, const Grid2D& grid);
inline PowerSpectrum power_spectrum(const Field2D& f) { return power_spectrum(f.data, f.grid); }

// The field band-passed to the modes with k_lo <= |k| <= k_hi [1/sigma] (periodic; the others,
// the mean included, set to zero): the inverse FFT of the kept modes, on the same grid.
std::vector<double> band_pass(std::span<const double> field, const Grid2D& grid, double k_lo, double k_hi);

// Azimuthal average S(k) of a power spectrum: bin b holds the modes with round(|k| / dk) = b,
// i.e. |k| in [(b - 1/2) dk, (b + 1/2) dk), and S[b] is the mean P over them (count[b] modes).
// dk = 2 pi / L for the longest box side L among the directions with more than one cell
// (so a 1D profile gets dk = 2 pi / Lx and each bin b >= 1 holds the pair +-k).
// radial_bin_width(grid) returns that dk.
double radial_bin_width(const Grid2D& grid);
struct RadialSpectrum {
  double dk = 0;               // bin width [1/sigma]
  std::vector<double> S;       // mean power per bin [field units^2]
  std::vector<int> count;      // number of modes per bin
  double k(int b) const { return b * dk; }
};
RadialSpectrum azimuthal_average(const PowerSpectrum& p);

// Fig. 1: the pattern amplitude (amplitude of the dominant mode) averaged over strobed frames,
// with the sample standard deviation (n - 1 in the denominator; 0 for fewer than two frames)
// as the error bar. The wavelength of the dominant mode is tracked alongside.
class PatternAmplitude {
 public:
  // Record a frame's dominant mode (returned for convenience).
  FourierMode add(std::span<const double> field, const Grid2D& grid);
  FourierMode add(const Field2D& f) { return add(f.data, f.grid); }
  // Record an amplitude (and wavelength) computed elsewhere.
  void add(double amplitude, double wavelength);

  std::size_t count() const { return amplitudes_.size(); }
  double mean() const;
  double stddev() const;
  double mean_wavelength() const;
  double stddev_wavelength() const;
  const std::vector<double>& amplitudes() const { return amplitudes_; }
  const std::vector<double>& wavelengths() const { return wavelengths_; }

 private:
  std::vector<double> amplitudes_, wavelengths_;
};

}  // namespace osc::analysis
