#pragma once
// Horizontal grids and coarse-grained fields of a snapshot: column density (the grey scale of
// Moon, Swift & Swinney 2004, Figs. 2-4), its y average (quasi-2D layers, Fig. 2), the
// coarse-grained volume fraction per column and the layer's envelope height (Sec. IV A, Fig. 1).
//
// Units: lengths in grain diameters sigma, heights z in the lab frame (the plate's mid-position
// is z = 0). All functions are pure: no I/O, no global state.
#include <cstddef>
#include <vector>

#include "core/snapshot.hpp"

namespace osc::analysis {

// A regular horizontal grid tiling the periodic box [0, nx dx) x [0, ny dy).
// Cell (ix, iy) covers [ix dx, (ix+1) dx) x [iy dy, (iy+1) dy); its sample point (used by the
// Fourier analysis for phases and positions) is the cell centre (x(ix), y(iy)).
// Fields on a grid are row-major with y-major rows: value(ix, iy) = data[iy * nx + ix].
// A 1D profile along x is a grid with ny = 1 (dy is then the whole width it averages over).
struct Grid2D {
  int nx = 0, ny = 0;
  double dx = 1.0, dy = 1.0;  // [sigma]

  std::size_t size() const { return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny); }
  std::size_t index(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(ix);
  }
  double Lx() const { return nx * dx; }
  double Ly() const { return ny * dy; }
  double x(int ix) const { return (ix + 0.5) * dx; }
  double y(int iy) const { return (iy + 0.5) * dy; }
  // Cell holding the point (x, y); coordinates are wrapped periodically into the box.
  int cell_x(double x) const;
  int cell_y(double y) const;
};

// The grid of cells of about spacing_x x spacing_y covering a box Lx x Ly exactly:
// nx = max(1, round(Lx / spacing_x)), dx = Lx / nx (likewise in y). A spacing >= the box length
// gives a single cell in that direction (e.g. spacing_y = Ly for a quasi-2D 200 x 10 layer).
Grid2D make_grid(double Lx, double Ly, double spacing_x, double spacing_y);
inline Grid2D make_grid(double Lx, double Ly, double spacing) {
  return make_grid(Lx, Ly, spacing, spacing);
}

// A scalar field on a Grid2D (row-major, y-major rows, see Grid2D).
struct Field2D {
  Grid2D grid;
  std::vector<double> data;

  double& at(int ix, int iy) { return data[grid.index(ix, iy)]; }
  double at(int ix, int iy) const { return data[grid.index(ix, iy)]; }
};

// Vertically integrated number of grains per column (Figs. 2-4 grey scale): the number of
// grain centres whose (x, y) falls in each cell of make_grid(Lx, Ly, spacing), all heights
// counted. Divide by dx dy for the areal number density [1/sigma^2].
Field2D column_density(const Snapshot& s, double spacing);
Field2D column_density(const Snapshot& s, const Grid2D& grid);

// The y average of a field: a 1D profile over x, returned as a grid with ny = 1 and
// dy = ny_in * dy_in (the width averaged over), so it can be fed to the Fourier analysis
// directly (quasi-2D layers, Fig. 2).
Field2D y_average(const Field2D& field);

// Coarse-grained volume fraction per column, in height bins above the plate (Sec. IV A):
// grain centres are counted in boxes dx x dy x dz, bin k holding heights above the plate
// zeta = z - plate_z in [k dz, (k+1) dz) (centres slightly below the plate from round-off go to
// bin 0), and nu = count * (pi d^3 / 6) / (dx dy dz). The grid always ends with at least one
// empty bin above the highest grain. For an interior box of a simple-cubic lattice of spacing a
// whose faces align with the lattice cells, nu = (pi/6) / a^3 exactly; in general the
// estimate is a box average with Poisson noise of relative size 1/sqrt(count).
struct ColumnVolumeFraction {
  Grid2D grid;
  double dz = 1.0;  // [sigma]
  int nz = 0;
  std::vector<double> nu;  // nu[grid.index(ix, iy) * nz + k]

  double at(int ix, int iy, int k) const {
    return nu[grid.index(ix, iy) * static_cast<std::size_t>(nz) + static_cast<std::size_t>(k)];
  }
  double z_centre(int k) const { return (k + 0.5) * dz; }  // height above the plate [sigma]
};
ColumnVolumeFraction column_volume_fraction(const Snapshot& s, const Grid2D& grid, double dz);

// Envelope height h(x, y) above the plate (Sec. IV A: "the height where the volume fraction
// drops down to 0.2"; the paper takes it with the plate at its mid-position moving up, i.e.
// phase = 0 frames, which the caller selects). Rule: in each column, scan the bins of
// column_volume_fraction from the top down; the first bin k with nu_k >= threshold and the bin
// above it (nu_{k+1} < threshold) bracket the crossing, interpolated linearly between bin
// centres: h = z_k + dz (nu_k - threshold) / (nu_k - nu_{k+1}). A column with no bin reaching
// the threshold (in particular an empty column) gives h = 0.
//
// Choosing the coarse-graining: a box must hold several centres at the threshold, N = threshold
// V / (pi/6) = 0.38 V for threshold 0.2, while the cells must resolve the pattern wavelength
// (about 20 sigma at f* = 0.3). Recommended: quasi-2D 200 x 10 layers: columns 1 sigma in x and
// the whole Ly in y (make_grid(Lx, Ly, 1.0, Ly)), dz = 1 sigma, so V = 10 sigma^3 and N = 3.8;
// fully 3D boxes: spacing = 2 sigma, dz = 1 sigma (N = 1.5 per box; noisier columns, but the
// Fourier amplitude averages over (L/2)^2 columns). The linear interpolation makes h resolve
// much less than dz; the result is accurate to within dz.
inline constexpr double kEnvelopeThreshold = 0.2;
inline constexpr double kEnvelopeDz = 1.0;
Field2D envelope_height(const ColumnVolumeFraction& nu, double threshold = kEnvelopeThreshold);
Field2D envelope_height(const Snapshot& s, const Grid2D& grid, double dz,
                        double threshold = kEnvelopeThreshold);
Field2D envelope_height(const Snapshot& s, double spacing, double dz,
                        double threshold = kEnvelopeThreshold);

}  // namespace osc::analysis
