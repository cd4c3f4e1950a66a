#pragma once
// The summary of a sweep: one row per point, computed from the point's results.h5 (or
// results.h5.ckpt while its run holds results.h5 open), written as summary.csv and summary.h5
// (docs/outputs.md, "Sweep directories").
//
// Measured on the strobed frames of the point's last stage (the measurement stage; of a run
// that has not reached it, the latest stage with frames): the last min(10, n) frames, the
// paper's Fig. 1 rule; with the settle rule on ([settle], analysis/settle.hpp) the last
// min(settle.frames, n): the window over which the pattern settled (settle.parity "best": the
// frames of its parity among the last 2 x settle.frames; last_frame_cycle says which, as the
// cycle of the last frame measured).
//   settle               "" (rule off), "settled" (the rule holds at some frame of the last
//                        stage: analysis::settled_at on its frames), "unsettled" (the run
//                        finished, i.e. reached the cap, without it), "not yet" (still running)
//   settled_cycle        the run cycle of the frame at which the rule was first met (-1: none)
//   settle_frames, settle_wavelength_tol   the rule (0 and NaN when off)
//   pattern              the majority /strobe/pattern label of those frames (more than half of
//                        them), else "mixed"; pattern_fraction = the share of the most frequent
//                        label (a tie goes to the label seen last)
//   response             "f/2" or "f/4": analysis::response_from_correlation (the rule of the
//                        per-frame /strobe/response, analysis/response.hpp) of frame_correlation,
//                        the mean Pearson correlation of /strobe/column_density between frames 2
//                        cycles apart (+1: the pattern repeats every 2 cycles, f/2; -1: it is
//                        inverted after 2 cycles and repeats after 4, f/4); "" when |correlation|
//                        < 0.2, for a flat layer, or when the strobe interval is not 1 or 2 cycles
//   pattern_wavelength, wavelength, amplitude (+ amplitude_std, sample std), psi2, psi4, psi6,
//   contrast             means of the /strobe datasets of the same names over those frames
//   collisions_per_grain, rot_trans_ratio   means of /timeseries over the same stage's cycles
// plus the point's drive (Gamma, fstar, A, f of that stage; Gamma = A (2 pi f)^2 / g and
// f* = f sqrt(H / g) whatever form the run file used), H, the grain and plate friction, cycles
// done and wall_s (status.json: seconds computed over all sessions).
#include <cstdint>
#include <string>
#include <vector>

#include "sweep/sweep_dir.hpp"
#include "sweep/sweep_file.hpp"

namespace osc::sweep {

inline constexpr std::size_t kSummaryFrames = 10;

struct PointSummary {
  std::size_t index = 0;
  std::string name;
  std::string state;  // to_string(PointState)
  double Gamma = 0, fstar = 0, A = 0, f = 0, H = 0;
  double grains_e0 = 0, grains_beta0 = 0, grains_mu = 0, plate_mu = 0;
  std::int64_t stage = -1;     // the stage measured; -1 without frames
  std::int64_t frames = 0;     // strobed frames measured
  std::int64_t last_frame_cycle = -1;  // the run cycle of the last of them (-1: none)
  std::string pattern;         // "" without frames
  double pattern_fraction = 0;
  std::string response;
  double frame_correlation = 0;
  double pattern_wavelength = 0, wavelength = 0, amplitude = 0, amplitude_std = 0;
  double psi2 = 0, psi4 = 0, psi6 = 0, contrast = 0;
  double collisions_per_grain = 0, rot_trans_ratio = 0;
  std::int64_t cycles_done = 0, cycles = 0;
  double wall_s = 0;
  std::string settle;                // "", "settled", "unsettled", "not yet"
  std::int64_t settle_frames = 0;
  double settle_wavelength_tol = 0;
  std::int64_t settled_cycle = -1;
  std::string note;  // why measurements are missing ("" when none are)
};

// The measurements of one run from its results file (the rules above); `config` is the run's
// configuration. Values that cannot be measured are NaN. Throws std::runtime_error when the
// file cannot be read.
void measure_results(const std::string& results_path, const RunConfig& config, PointSummary& s);

// The row of point `index`, from its run directory in `dir`.
PointSummary summarize_point(const Sweep& sweep, const SweepDirectory& dir, std::size_t index);
std::vector<PointSummary> summarize(const Sweep& sweep, const SweepDirectory& dir);

// summary.csv: index, point, one column per axis (its key), then the columns of PointSummary
// (docs/outputs.md). Numbers with 10 significant digits, "nan" when missing.
std::string summary_csv(const Sweep& sweep, const std::vector<PointSummary>& rows);
// summary.h5: one dataset per column (axis values under /axes/<key>), see docs/outputs.md.
void write_summary_h5(const std::string& path, const Sweep& sweep, const std::vector<PointSummary>& rows);

}  // namespace osc::sweep
