#pragma once
// The measurements of one strobed frame (/strobe of results.h5, docs/outputs.md), shared by the
// live StrobeRecorder and `oscillon analyze` (which recomputes them from trajectory.gsd), so
// that both use one copy of the rules: the grids from the run's [output] section, column
// density, its y average, envelope height, the envelope's dominant Fourier mode and the
// pattern label of the column density (analysis/pattern.hpp).
#include "analysis/fields.hpp"
#include "analysis/fourier.hpp"
#include "analysis/pattern.hpp"
#include "core/config.hpp"
#include "core/snapshot.hpp"

namespace osc::output {

// The grids of a run's strobed fields.
struct StrobeGrids {
  double grid = 1.0;             // requested column-density cell size (output.grid) [sigma]
  analysis::Grid2D column;       // make_grid(Lx, Ly, grid)
  analysis::Grid2D envelope;     // output.envelope_grid if > 0, else 1 x Ly when Ly <= 20
                                 // (quasi-2D), else 2 sigma
  double envelope_dz = 1.0;      // output.envelope_dz [sigma]
  analysis::Walls walls;         // system.walls: windowed and edge extrema left out by the classifier
};
StrobeGrids strobe_grids(const OutputSpec& out, double Lx, double Ly, const analysis::Walls& walls = {});


struct StrobeMeasures {
  analysis::Field2D column_density;  // grains per cell, grids.column
  analysis::Field2D profile;         // y average of column_density
  analysis::Field2D envelope;        // envelope height above the plate, grids.envelope
  analysis::FourierMode mode;        // dominant mode of the envelope
  analysis::PatternInfo pattern;     // analysis::classify_column_density(column_density, grids.walls)
};
// Everything /strobe stores for the snapshot s (the column-density grid is made from s.Lx,
// s.Ly and grids.grid, as the recorder always did).
StrobeMeasures measure_strobe(const Snapshot& s, const StrobeGrids& grids);

}  // namespace osc::output
