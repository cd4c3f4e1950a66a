#include "output/strobe_measure.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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

std::vector<double> pattern_evidence(const analysis::PatternInfo& p, const FrameResponse& r) {
  auto larger = [](double a, double b) { return std::isnan(a) ? b : (std::isnan(b) ? a : std::max(a, b)); };
  return {p.confidence, p.snr, p.coherence, larger(p.peaks.psi4, p.holes.psi4), larger(p.peaks.psi6, p.holes.psi6),
          p.cell_fraction, static_cast<double>(static_cast<int>(r.response)), r.corr1, r.corr2};
}

FrameResponse ResponseTracker::add(std::int64_t cycle, const std::vector<double>& cd, bool flat) {
  FrameResponse r;
  r.corr1 = r.corr2 = std::numeric_limits<double>::quiet_NaN();
  for (const Frame& f : last_) {
    if (f.cycle == cycle - 1) r.corr1 = analysis::pearson_correlation(cd, f.data);
    if (f.cycle == cycle - 2) r.corr2 = analysis::pearson_correlation(cd, f.data);
  }
  if (!flat) r.response = analysis::response_from_correlation(r.corr2);
  last_.push_back({cycle, cd});
  if (last_.size() > 2) last_.erase(last_.begin());
  return r;
}

}  // namespace osc::output
