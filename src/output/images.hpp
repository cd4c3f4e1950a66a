#pragma once
// Raw data images of a run, made from results.h5 without Python: spacetime_raw.png, the
// y-averaged column density over strobed frames (paper Fig. 2: x across, time down, white = more
// grains), and column_density_raw.png, the last strobed frame (Figs. 3-4). They have no axes:
// the figures with axes, units and colour bars are python/plot_run.py's (fig2_spacetime.png, ...).
#include <string>
#include <vector>

namespace osc::output {

// Returns the paths written.
std::vector<std::string> write_images(const std::string& results_h5, const std::string& image_dir);

}  // namespace osc::output
