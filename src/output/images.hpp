#pragma once
// Pictures of a run, made from results.h5: the space-time diagram of the y-averaged column
// density over strobed frames (paper Fig. 2: x across, time down, white = more grains) and the
// column density of the last strobed frame (Figs. 3-4).
#include <string>
#include <vector>

namespace osc::output {

// Returns the paths written.
std::vector<std::string> write_images(const std::string& results_h5, const std::string& image_dir);

}  // namespace osc::output
