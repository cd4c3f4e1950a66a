#pragma once
// The measurements of one strobed frame (/strobe of results.h5, docs/outputs.md), shared by the
// live StrobeRecorder and `oscillon analyze` (which recomputes them from trajectory.gsd), so
// that both use one copy of the rules: the grids from the run's [output] section, column
// density, its y average, envelope height, the envelope's dominant Fourier mode and the
// pattern label of the column density (analysis/pattern.hpp).
#include "analysis/fields.hpp"
#include "analysis/fourier.hpp"
#include "analysis/pattern.hpp"
#include "analysis/response.hpp"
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

// The classifier's evidence stored per strobed frame, after the /strobe columns up to `contrast`
// (names, units; the same in results.h5 /strobe and analysis.h5 /frames, docs/outputs.md).
struct FrameResponse;
struct ColumnSpec {
  const char* name;
  const char* unit;
};
inline constexpr ColumnSpec kPatternEvidence[] = {
    {"confidence", "1"},   {"snr", "1"},          {"coherence", "1"}, {"psi4_local", "1"},
    {"psi6_local", "1"},   {"cell_fraction", "1"}, {"response", "1"}, {"corr1", "1"},
    {"corr2", "1"},
};
// Their values, in that order: psi4_local / psi6_local = the larger of the peaks' and the
// holes' bond order; response = its code (0, 2, 4).
std::vector<double> pattern_evidence(const analysis::PatternInfo& p, const FrameResponse& r);

// The response of each strobed frame (analysis/response.hpp) from the frames 1 and 2 cycles
// before it, when they were strobed (output.strobe_every = 1: both; 2: the one 2 cycles before).
// Shared by the live recorder (which feeds it the last two stored frames again on resume) and
// `oscillon analyze`.
struct FrameResponse {
  double corr1 = 0, corr2 = 0;  // Pearson correlation with the frame 1 / 2 cycles before (NaN: none)
  analysis::Response response = analysis::Response::None;  // from corr2; None for a flat frame
};
class ResponseTracker {
 public:
  FrameResponse add(std::int64_t cycle, const std::vector<double>& column_density, bool flat);

 private:
  struct Frame {
    std::int64_t cycle;
    std::vector<double> data;
  };
  std::vector<Frame> last_;  // at most the two latest
};

}  // namespace osc::output
