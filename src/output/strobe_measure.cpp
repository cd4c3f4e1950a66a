#include "output/strobe_measure.hpp"

namespace osc::output {

StrobeGrids strobe_grids(const OutputSpec& out, double Lx, double Ly, const analysis::Walls& walls) {
  StrobeGrids g;
  g.grid = out.grid;
  g.column = analysis::make_grid(Lx, Ly, out.grid);
  if (out.envelope_grid > 0) g.envelope = analysis::make_grid(Lx, Ly, out.envelope_grid);
  else g.envelope = Ly <= 20.0 ? analysis::make_grid(Lx, Ly, 1.0, Ly) : analysis::make_grid(Lx, Ly, 2.0);
  g.envelope_dz = out.envelope_dz;
  g.walls = walls;
  return g;
}

StrobeMeasures measure_strobe(const Snapshot& s, const StrobeGrids& grids) {
  StrobeMeasures m;
  m.column_density = analysis::column_density(s, analysis::make_grid(s.Lx, s.Ly, grids.grid));
  m.profile = analysis::y_average(m.column_density);
  m.envelope = analysis::envelope_height(s, grids.envelope, grids.envelope_dz);
  m.mode = analysis::dominant_mode(m.envelope);
  m.pattern = analysis::classify_column_density(m.column_density, grids.walls);
  return m;
}

}  // namespace osc::output
