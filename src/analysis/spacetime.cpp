// Space-time diagram and peak wandering (Moon, Swift & Swinney 2004, Sec. IV B, Fig. 2).
// See spacetime.hpp.
#include "analysis/spacetime.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "analysis/fourier.hpp"

namespace osc::analysis {

SpaceTime::SpaceTime(double dx) : dx_(dx) {
  if (!(dx > 0)) throw std::invalid_argument("SpaceTime: dx must be positive");
}

void SpaceTime::add_row(std::span<const double> row, double time) {
  if (row.empty()) throw std::invalid_argument("SpaceTime: empty row");
  if (rows_ == 0) cols_ = static_cast<int>(row.size());
  if (static_cast<int>(row.size()) != cols_)
    throw std::invalid_argument("SpaceTime: row width differs from the first row's");
  data_.insert(data_.end(), row.begin(), row.end());
  times_.push_back(time);
  ++rows_;
}

void SpaceTime::add_row(const Field2D& profile, double time) {
  if (profile.grid.ny != 1) throw std::invalid_argument("SpaceTime: profile must have ny = 1");
  if (rows_ == 0) {
    if (!(profile.grid.dx > 0)) throw std::invalid_argument("SpaceTime: dx must be positive");
    dx_ = profile.grid.dx;
  } else if (std::abs(profile.grid.dx - dx_) > 1e-12 * dx_) {
    throw std::invalid_argument("SpaceTime: profile dx differs from the diagram's");
  }
  add_row(profile.data, time);
}

std::span<const double> SpaceTime::row(int i) const {
  return std::span<const double>(data_).subspan(static_cast<std::size_t>(i) * cols_, cols_);
}

PeakWander peak_wander(const SpaceTime& st, double wavelength) {
  PeakWander out;
  if (st.rows() == 0) return out;
  const int n = st.cols();
  if (n < 2) throw std::invalid_argument("peak_wander: rows need at least 2 samples");
  const Grid2D grid{n, 1, st.dx(), 1.0};
  const double L = grid.Lx();
  int m = 0;
  if (wavelength > 0) {
    m = static_cast<int>(std::lround(L / wavelength));
    if (m < 1 || m > n / 2)
      throw std::invalid_argument("peak_wander: wavelength not resolved by the rows");
  } else {
    // The mode with the largest power summed over all rows.
    std::vector<double> total(n / 2 + 1, 0.0);
    for (int i = 0; i < st.rows(); ++i) {
      const PowerSpectrum p = power_spectrum(st.row(i), grid);
      for (int mx = 1; mx <= n / 2; ++mx) total[mx] += p.at(mx, 0);
    }
    m = 1;
    for (int mx = 2; mx <= n / 2; ++mx)
      if (total[mx] > total[m]) m = mx;
  }
  out.mode = m;
  out.wavelength = L / m;
  const double lambda = out.wavelength;
  const double k = 2.0 * std::numbers::pi / lambda;

  out.positions.reserve(st.rows());
  double prev_raw = 0;
  for (int i = 0; i < st.rows(); ++i) {
    const FourierMode fm = fourier_mode(st.row(i), grid, m, 0);
    double raw = -fm.phase / k;  // a crest of a cos(k x + phi)
    raw -= lambda * std::floor(raw / lambda);  // into [0, lambda)
    if (i == 0) {
      out.positions.push_back(raw);
    } else {
      double step = raw - prev_raw;
      step -= lambda * std::floor(step / lambda + 0.5);  // into [-lambda/2, lambda/2)
      out.positions.push_back(out.positions.back() + step);
    }
    prev_raw = raw;
  }

  const std::size_t rows = out.positions.size();
  double mean = 0;
  for (double x : out.positions) mean += x;
  mean /= static_cast<double>(rows);
  double var = 0;
  for (double x : out.positions) var += (x - mean) * (x - mean);
  out.rms_displacement = std::sqrt(var / static_cast<double>(rows));
  if (rows > 1) {
    double s2 = 0;
    for (std::size_t i = 1; i < rows; ++i) {
      const double d = out.positions[i] - out.positions[i - 1];
      s2 += d * d;
    }
    out.rms_step = std::sqrt(s2 / static_cast<double>(rows - 1));
    out.mean_step = (out.positions.back() - out.positions.front()) / static_cast<double>(rows - 1);
  }
  return out;
}

}  // namespace osc::analysis
