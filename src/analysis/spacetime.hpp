#pragma once
// Space-time diagram of a quasi-2D pattern and how much its peaks wander (Moon, Swift &
// Swinney 2004, Sec. IV B and Fig. 2: the f/2-strobed, y-averaged column density over 300
// periods; "peaks of the pattern fluctuate around the average locations more in the
// frictionless model").
//
// Units: x in sigma (row samples at the cell centres (i + 1/2) dx); rows are frames, in the
// order added (time runs down the image).
#include <span>
#include <vector>

#include "analysis/fields.hpp"

namespace osc::analysis {

// Rows of 1D profiles (e.g. y_average(column_density(...)) of f/2-strobed frames) stacked into
// a row-major image: data()[row * cols() + ix]. The first row fixes the width; later rows of a
// different width throw std::invalid_argument.
class SpaceTime {
 public:
  explicit SpaceTime(double dx = 1.0);

  void add_row(std::span<const double> row, double time = 0.0);
  // A 1D profile (grid.ny must be 1); its dx must match (or sets it on the first row).
  void add_row(const Field2D& profile, double time = 0.0);

  int rows() const { return rows_; }
  int cols() const { return cols_; }
  double dx() const { return dx_; }
  std::span<const double> row(int i) const;
  const std::vector<double>& data() const { return data_; }
  const std::vector<double>& times() const { return times_; }

 private:
  double dx_;
  int rows_ = 0, cols_ = 0;
  std::vector<double> data_, times_;
};

// Wandering of the pattern's peaks across the rows of a space-time diagram.
// Rule: the Fourier mode m = round(L / wavelength) (L = cols dx; if wavelength <= 0, the mode
// with the largest power summed over all rows) is taken in every row; its phase phi_i gives a
// crest position x_i = -phi_i / k (k = 2 pi m / L), which is unwrapped across rows (each
// frame-to-frame step is taken in [-lambda/2, lambda/2), lambda = L / m), starting in
// [0, lambda). Returned: the rms deviation of x_i from its mean, the rms frame-to-frame step,
// and the mean (signed) step = (x_last - x_first) / (rows - 1), i.e. the drift per row.
// Frames must be strobed at f/2 (every second cycle) for an f/2 pattern: strobing every cycle
// moves the crests by lambda/2 per frame, which the unwrapping cannot tell from a drift.
struct PeakWander {
  int mode = 0;                // m
  double wavelength = 0;       // L / m [sigma]
  double rms_displacement = 0; // [sigma]
  double rms_step = 0;         // [sigma per row]
  double mean_step = 0;        // [sigma per row]
  std::vector<double> positions;  // unwrapped crest position per row [sigma]
};
PeakWander peak_wander(const SpaceTime& rows, double wavelength);

}  // namespace osc::analysis
