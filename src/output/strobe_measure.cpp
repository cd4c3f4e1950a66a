#include "output/strobe_measure.hpp"

namespace osc::output {

StrobeGrids strobe_grids(const OutputSpec& out, double Lx, double Ly) {
  StrobeGrids g;
  g.grid = out.grid;
  g.column = analysis::make_grid(Lx, Ly, out.grid);
  if (out.envelope_grid > 0) g.envelope = analysis::make_grid(Lx, Ly, out.envelope_grid);
  else g.envelope = Ly <= 20.0 ? analysis::make_grid(Lx, Ly, 1.0, Ly) : analysis::make_grid(Lx, Ly, 2.0);
  g.envelope_dz = out.envelope_dz;
  return g;
}

analysis::PatternInfo classify_column_density(const analysis::Field2D& cd) {
  auto pat = analysis::classify_pattern(cd);
  // Only a field in which no mode stands out of the noise: a pattern of several orientations
  // (a ring of strong modes, e.g. square domains) is disordered however weak it is per cell.
  if (pat.type == analysis::PatternType::Disordered && pat.contrast < analysis::PatternOptions{}.contrast_min) {
    double sum = 0, sum2 = 0;
    for (double c : cd.data) { sum += c; sum2 += c * c; }
    const double n = static_cast<double>(cd.data.size()), mean = sum / n;
    if (sum2 / n - mean * mean <= 2.0 * mean) {
      pat.type = analysis::PatternType::Flat;
      pat.label = analysis::to_string(pat.type);
    }
  }
  return pat;
}

StrobeMeasures measure_strobe(const Snapshot& s, const StrobeGrids& grids) {
  StrobeMeasures m;
  m.column_density = analysis::column_density(s, analysis::make_grid(s.Lx, s.Ly, grids.grid));
  m.profile = analysis::y_average(m.column_density);
  m.envelope = analysis::envelope_height(s, grids.envelope, grids.envelope_dz);
  m.mode = analysis::dominant_mode(m.envelope);
  m.pattern = classify_column_density(m.column_density);
  return m;
}

}  // namespace osc::output
