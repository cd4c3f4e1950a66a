#include "output/images.hpp"

#include <algorithm>
#include <filesystem>

#include "io/h5.hpp"
#include "io/png.hpp"

namespace osc::output {

std::vector<std::string> write_images(const std::string& results_h5, const std::string& image_dir) {
  std::vector<std::string> written;
  std::filesystem::create_directories(image_dir);
  auto f = io::H5File::open_read(results_h5);
  if (!f.exists("strobe/profile")) return written;
  std::vector<hsize_t> shape;
  const auto profile = f.read_double("strobe/profile", &shape);
  if (shape.size() == 2 && shape[0] > 0) {
    const int rows = static_cast<int>(shape[0]), cols = static_cast<int>(shape[1]);
    // Scale each picture to its own range; enlarge small diagrams so they are easy to see.
    const int sx = std::max(1, 800 / std::max(cols, 1)), sy = std::max(1, std::min(4, 600 / std::max(rows, 1)));
    std::vector<double> big(static_cast<std::size_t>(rows) * sy * cols * sx);
    for (int r = 0; r < rows * sy; ++r)
      for (int c = 0; c < cols * sx; ++c)
        big[static_cast<std::size_t>(r) * cols * sx + c] = profile[static_cast<std::size_t>(r / sy) * cols + c / sx];
    const std::string p = image_dir + "/spacetime_raw.png";
    io::write_png_gray(p, cols * sx, rows * sy, big, 0, 0);
    written.push_back(p);
  }
  if (f.exists("strobe/column_density")) {
    const auto cd = f.read_double("strobe/column_density", &shape);
    if (shape.size() == 3 && shape[0] > 0) {
      const int ny = static_cast<int>(shape[1]), nx = static_cast<int>(shape[2]);
      const std::size_t frame = static_cast<std::size_t>(ny) * nx;
      std::vector<double> last(cd.end() - static_cast<std::ptrdiff_t>(frame), cd.end());
      const int s = std::max(1, std::min(8, 800 / std::max(nx, 1)));
      std::vector<double> big(frame * s * s);
      for (int y = 0; y < ny * s; ++y)
        for (int x = 0; x < nx * s; ++x)
          big[static_cast<std::size_t>(ny * s - 1 - y) * nx * s + x] =  // y up, as in a plot
              last[static_cast<std::size_t>(y / s) * nx + x / s];
      const std::string p = image_dir + "/column_density_raw.png";
      io::write_png_gray(p, nx * s, ny * s, big, 0, 0);
      written.push_back(p);
    }
  }
  return written;
}

}  // namespace osc::output
