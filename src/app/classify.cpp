// oscillon classify FILE.h5: the pattern label (analysis/pattern.hpp) of every frame of a
// dataset of column densities, one CSV row per frame: the one classifier, for readers that hold
// frames outside a run directory (the paper report's digests, the labelled test set).
#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "analysis/pattern.hpp"
#include "app/commands.hpp"
#include "io/atomic_file.hpp"
#include "io/h5.hpp"

namespace osc::app {

std::string pattern_csv_header() {
  return "frame,label,confidence,wavelength,snr,pattern_rms,noise_variance,coherence,peaks,psi4_peaks,"
         "psi6_peaks,spacing_peaks,holes,psi4_holes,psi6_holes,spacing_holes,cells,cell_fraction,"
         "skewness,triad_skewness,triad_skewness_min,spot_elongation,psi2,psi4,psi6,reason\n";
}

std::string pattern_csv_row(std::size_t frame, const analysis::PatternInfo& p) {
  auto n = [](double v) { return std::isnan(v) ? std::string("nan") : fmt::format("{:.6g}", v); };
  return fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"\n", frame, p.label,
                     n(p.confidence), n(p.wavelength), n(p.snr), n(p.pattern_rms), n(p.noise_variance),
                     n(p.coherence), p.peaks.count, n(p.peaks.psi4), n(p.peaks.psi6), n(p.peaks.spacing),
                     p.holes.count, n(p.holes.psi4), n(p.holes.psi6), n(p.holes.spacing), p.cells,
                     n(p.cell_fraction), n(p.skewness), n(p.triad_skewness),
                     n(p.triad_skewness_min), n(p.spot_elongation), n(p.psi2), n(p.psi4), n(p.psi6), p.reason);
}

int classify_command(const ClassifyOptions& o) {
  if (!(o.Lx > 0) || !(o.Ly > 0)) {
    fmt::print(stderr, "oscillon classify: error: --Lx and --Ly must be > 0\n");
    return kExitBadInput;
  }
  const analysis::Walls walls = analysis::walls_from_string(o.walls);  // invalid_argument: exit 2
  const io::H5File f = io::H5File::open_read(o.file);
  if (!f.exists(o.dataset)) {
    fmt::print(stderr, "oscillon classify: error: {} has no dataset {}\n", o.file, o.dataset);
    return kExitBadInput;
  }
  std::vector<hsize_t> shape;
  const std::vector<double> data = f.read_double(o.dataset, &shape);
  if (shape.size() == 2) shape.insert(shape.begin(), 1);
  if (shape.size() != 3) {
    fmt::print(stderr, "oscillon classify: error: {} must be (frames, ny, nx) or (ny, nx)\n", o.dataset);
    return kExitBadInput;
  }
  const int ny = static_cast<int>(shape[1]), nx = static_cast<int>(shape[2]);
  const analysis::Grid2D grid{nx, ny, o.Lx / nx, o.Ly / ny};
  std::string out = pattern_csv_header();
  for (hsize_t k = 0; k < shape[0]; ++k) {
    analysis::Field2D frame{grid, std::vector<double>(data.begin() + static_cast<std::ptrdiff_t>(k * grid.size()),
                                                      data.begin() + static_cast<std::ptrdiff_t>((k + 1) * grid.size()))};
    out += pattern_csv_row(k, analysis::classify_column_density(frame, walls));
  }
  if (o.csv.empty()) fmt::print("{}", out);
  else io::atomic_write_file(o.csv, out);
  return kExitOk;
}

}  // namespace osc::app
