#include "io/png.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace osc::io {

namespace {

void check_size(const std::string& path, int width, int height, std::size_t have,
                std::size_t channels) {
  if (width < 1 || height < 1) {
    throw std::invalid_argument("png '" + path + "': width and height must be >= 1");
  }
  const std::size_t need =
      static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * channels;
  if (have != need) {
    throw std::invalid_argument("png '" + path + "': buffer has " + std::to_string(have) +
                                " values, expected " + std::to_string(need));
  }
}

// Encodes an 8-bit image (format PNG_FORMAT_GRAY or PNG_FORMAT_RGB) to PNG bytes in memory
// with libpng's simplified API (no setjmp/longjmp needed), then writes the file atomically.
void encode_and_write(const std::string& path, int width, int height, const std::uint8_t* pixels,
                      png_uint_32 format, std::size_t channels) {
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(width);
  image.height = static_cast<png_uint_32>(height);
  image.format = format;
  const png_int_32 row_stride = static_cast<png_int_32>(static_cast<std::size_t>(width) * channels);

  // First pass: ask for the encoded size; second pass: encode into a buffer of that size.
  png_alloc_size_t bytes = 0;
  if (!png_image_write_to_memory(&image, nullptr, &bytes, 0, pixels, row_stride, nullptr)) {
    const std::string msg = image.message;
    png_image_free(&image);
    throw std::runtime_error("png '" + path + "': " + msg);
  }
  std::string out(bytes, '\0');
  if (!png_image_write_to_memory(&image, out.data(), &bytes, 0, pixels, row_stride, nullptr)) {
    const std::string msg = image.message;
    png_image_free(&image);
    throw std::runtime_error("png '" + path + "': " + msg);
  }
  png_image_free(&image);
  out.resize(bytes);
  atomic_write_file(path, out);
}

}  // namespace

std::uint8_t gray_level(double v, double vmin, double vmax) {
  if (!std::isfinite(v) || vmin == vmax) return 0;
  const double t = (v - vmin) / (vmax - vmin);  // 0 at vmin, 1 at vmax (either order)
  const double level = std::round(255.0 * std::clamp(t, 0.0, 1.0));
  return static_cast<std::uint8_t>(level);
}

void write_png_gray(const std::string& path, int width, int height,
                    const std::vector<double>& values, double vmin, double vmax) {
  check_size(path, width, height, values.size(), 1);

  if (vmin == vmax) {  // automatic range over the finite values
    double lo = std::numeric_limits<double>::infinity();
    double hi = -std::numeric_limits<double>::infinity();
    for (double v : values) {
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    if (lo <= hi) {
      vmin = lo;
      vmax = hi;
    }  // no finite value at all: keep vmin == vmax, everything maps to 0
  }

  std::vector<std::uint8_t> gray(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) gray[i] = gray_level(values[i], vmin, vmax);
  encode_and_write(path, width, height, gray.data(), PNG_FORMAT_GRAY, 1);
}

void write_png_rgb(const std::string& path, int width, int height,
                   const std::vector<std::uint8_t>& rgb) {
  check_size(path, width, height, rgb.size(), 3);
  encode_and_write(path, width, height, rgb.data(), PNG_FORMAT_RGB, 3);
}

}  // namespace osc::io
