#pragma once
// 8-bit PNG output for quick-look images (column-density maps, space-time plots).
//
// Layout: row-major, row 0 is the TOP row of the image, pixel (col, row) = values[row*width+col].
// (A field stored with y increasing with the row index therefore appears with y pointing down;
// flip rows before calling if you want y up.)
//
// Files are written atomically (path + ".tmp", fsync, rename; see io/atomic_file.hpp), so a run
// killed mid-write never leaves a truncated PNG behind. Errors throw std::runtime_error with
// the path; bad arguments (sizes) throw std::invalid_argument.
#include <cstdint>
#include <string>
#include <vector>

namespace osc::io {

// Grey-scale image from doubles with a linear map: vmin -> 0 (black), vmax -> 255 (white),
// gray = round(255 (v - vmin) / (vmax - vmin)) clamped to [0, 255]. vmin > vmax inverts the
// scale. vmin == vmax selects the range automatically from the finite values in the data
// (min -> 0, max -> 255; constant data -> all 0). Non-finite values (NaN) map to 0.
// values.size() must be width * height, width, height >= 1.
void write_png_gray(const std::string& path, int width, int height,
                    const std::vector<double>& values, double vmin, double vmax);

// 8-bit RGB image: rgb holds width*height triplets (r, g, b), row-major, row 0 at the top.
void write_png_rgb(const std::string& path, int width, int height,
                   const std::vector<std::uint8_t>& rgb);

// The 8-bit grey level write_png_gray uses for value v with the (already resolved) range
// [vmin, vmax], vmin != vmax. Exposed for tests and for colour-bar drawing.
std::uint8_t gray_level(double v, double vmin, double vmax);

}  // namespace osc::io
