#pragma once
// Local, domain-aware order of a strobed pattern (the measures of this field's papers for
// patterns broken into domains of several orientations, with defects and sidewalls; background:
// /work/shared/notes/patterns.md and e.g. Bizon et al., PRL 80, 57 (1998); de Bruyn et al.,
// PRL 81, 1421 (1998) for stripes' orientation fields):
//   * the extrema of the field smoothed at the pattern scale: its maxima (peaks) and its minima
//     (holes, the cells of a cellular or hexagonal-hole pattern: an f/2 pattern shows peaks in
//     one cycle and holes at the same places in the next, so both are looked at);
//   * their nearest-neighbour bond order psi_m (m = 4 squares, m = 6 hexagons), which a lattice
//     keeps whatever the orientation of its domains;
//   * the orientation field's coherence (the structure tensor of the gradient averaged over one
//     wavelength): 1 where the pattern is locally one-dimensional (stripes, of any orientation),
//     0 where it is isotropic (squares, hexagons, cells);
//   * the connected components of the low and high regions over a range of levels: low regions
//     enclosed by ridges (cellular), and the shape of spots.
// All functions are pure. Walled axes: the field is not periodic there; smoothing renormalises
// the Gaussian kernel at the walls, bonds do not cross them and points near them are left out.
#include <cstddef>
#include <string>
#include <vector>

#include "analysis/fields.hpp"

namespace osc::analysis {

// Which axes end at rigid sidewalls (system.walls "x", "y", "xy"); the others are periodic.
struct Walls {
  bool x = false, y = false;
  bool any() const { return x || y; }
};
// Walls from system.walls ("none", "x", "y", "xy"); throws std::invalid_argument otherwise.
Walls walls_from_string(const std::string& walls);

// Gaussian smoothing exp(-r^2 / (2 width^2)) (width in sigma; kernel cut at 3 width), periodic
// along the periodic axes; along a walled axis the kernel is cut at the walls and renormalised.
std::vector<double> gaussian_smooth(const std::vector<double>& field, const Grid2D& grid, double width,
                                    const Walls& walls);

struct Point2 {
  double x = 0, y = 0;  // [sigma]
};

// Local maxima (sign = +1) or minima (sign = -1) of a smoothed field g: cells whose value is the
// extreme one over the disc of radius `radius` around them (ties to one cell), and beyond
// mean(g) +- threshold_std x std(g) on their side. Cells within `edge` of a wall are not
// candidates (the wall's own density layers make spurious extrema there). Cell centres.
std::vector<Point2> find_extrema(const std::vector<double>& g, const Grid2D& grid, int sign, double radius,
                                 double threshold_std, double edge, const Walls& walls);

// The local bond order of a set of points: for each point |(1/m) sum_j exp(i m theta_j)| over
// its m nearest neighbours (bonds to the nearest periodic image along periodic axes, none across
// walls), averaged over the points at least `margin` from every wall. A point closer to a wall
// than 1.3 x its nearest-neighbour distance has its neighbour shell cut by the wall: only the
// neighbours within 1.3 x that distance count (at least 3, else the point is left out), so that
// a lattice against a wall keeps its order; likewise every point of a set of fewer than m + 1. 1 for a perfect square
// (m = 4) or triangular (m = 6) lattice of any orientation; Poisson points give about 0.44 (m = 4)
// and 0.38 (m = 6). Also the mean nearest-neighbour distance over the same points. NaN (and
// count 0) for fewer than 4 points or none averaged.
struct BondOrder {
  double psi = 0;
  double nn_distance = 0;  // [sigma]
  int count = 0;           // points averaged
};
BondOrder bond_order(const std::vector<Point2>& points, const Grid2D& grid, int m, const Walls& walls,
                     double margin);

// Mean coherence of the orientation field of g: the structure tensor J = <grad g grad g^T>
// smoothed with a Gaussian of width `window`, per cell c = sqrt((Jxx - Jyy)^2 + 4 Jxy^2) /
// (Jxx + Jyy), averaged with weight Jxx + Jyy over the cells at least `margin` from every wall.
// 1 for stripes (whatever their orientation, and however it varies across domains larger than
// the window), ~0 for squares, hexagons and isotropic cells.
double orientation_coherence(const std::vector<double>& g, const Grid2D& grid, double window, double margin,
                             const Walls& walls);

// The 4-connected components of a mask (periodic along periodic axes). A component spans the
// layer when it wraps around a periodic axis (it reaches a cell again with another unwrapped
// position) or touches both walls of a walled axis; at_wall: it touches a wall. Its elongation
// is 1 - sqrt(l_min / l_max) of the eigenvalues of its second-moment tensor (0 for a disc or any
// shape of 3-fold or higher symmetry, -> 1 for a line).
struct Component {
  std::size_t cells = 0;
  double area = 0;  // [sigma^2]
  bool spans = false, at_wall = false;
  double elongation = 0;
};
std::vector<Component> components(const std::vector<char>& mask, const Grid2D& grid, const Walls& walls);

// Cells: low-density regions each enclosed by ridges (or, half a period later, its inverse: high
// regions each enclosed by thin troughs). The ridges are the tail of the distribution of g (thin:
// skewness > 0 means bright ridges, the cells are dark). Measured topologically over a range of
// levels, not at one: the cells' side beyond the level that leaves it the fraction phi = 0.25,
// 0.30, ..., 0.45 of the area, each set cut into its 4-connected components (components()). Below
// phi = 1/2 (where the lower half of a symmetric random field percolates) the set of any field
// falls apart into pieces unless a pattern holds it together: the lanes between stripes and the sea
// around isolated spots span the layer; cells stay enclosed. At each level the cells are the
// components that do not span, of area in [min_cell_area, max_cell_area]; the share of the
// decidable area (components cut by a single wall left out: whether they close is unknown) they
// cover is averaged over the levels (cell_fraction); cells = the median count over the levels.
// A random field's pieces are cells too: what tells a network from it is the skewness (the
// classifier asks for both, pattern.hpp).
struct CellNetwork {
  double skewness = 0;       // of g
  int cells = 0;             // median over the levels
  double cell_fraction = 0;  // mean over the levels of the cells' share of the set
};
CellNetwork cell_network(const std::vector<double>& g, const Grid2D& grid, double min_cell_area,
                         double max_cell_area, const Walls& walls);

// The mean elongation (components()) of the spots of g's side `sign` (+1 maxima, -1 minima): the
// components of that side beyond the levels leaving it 10%, 15% and 20% of the area, of area >=
// min_area, neither spanning nor at a wall; averaged over the spots of each level, then over the
// levels that have spots. NaN if none has. Hexagons' spots are round (6-fold symmetry: an
// isotropic second moment); a Gaussian random field's are elongated (0.39 on average for a ring
// spectrum, pattern.hpp), ridge pieces more so.
double spot_elongation(const std::vector<double>& g, const Grid2D& grid, int sign, double min_area,
                       const Walls& walls);

}  // namespace osc::analysis
