// Tests of osc::io::write_png_gray / write_png_rgb and atomic_write_file.
//
// Reference: images are decoded with libpng's reader (simplified read API, the library the
// writer does not use for reading) and the IHDR chunk is checked against the PNG specification
// byte layout (width, height, bit depth 8, colour type 0 = grey / 2 = RGB).
#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "io/atomic_file.hpp"
#include "io/png.hpp"

#include "unit/test_support.hpp"

namespace fs = std::filesystem;
using osc::io::write_png_gray;
using osc::io::write_png_rgb;

namespace {

class PngTest : public osc::test::ScratchDirTest {};

struct Decoded {
  unsigned width = 0, height = 0;
  std::vector<std::uint8_t> pixels;
};

// Decodes with libpng into `format` (PNG_FORMAT_GRAY or PNG_FORMAT_RGB).
Decoded read_png(const std::string& path, png_uint_32 format) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  Decoded d;
  if (!png_image_begin_read_from_file(&image, path.c_str())) {
    ADD_FAILURE() << "libpng cannot read " << path << ": " << image.message;
    return d;
  }
  image.format = format;
  d.width = image.width;
  d.height = image.height;
  d.pixels.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, d.pixels.data(), 0, nullptr)) {
    ADD_FAILURE() << "libpng decode failed: " << image.message;
  }
  return d;
}

struct Ihdr {
  std::uint32_t width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
};

// PNG spec: 8-byte signature, then the IHDR chunk (length, "IHDR", width, height (big endian),
// bit depth, colour type, ...).
Ihdr read_ihdr(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<unsigned char> b(33);
  in.read(reinterpret_cast<char*>(b.data()), 33);
  const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  EXPECT_EQ(std::memcmp(b.data(), sig, 8), 0);
  EXPECT_EQ(std::memcmp(b.data() + 12, "IHDR", 4), 0);
  auto be32 = [&](int o) {
    return (std::uint32_t(b[o]) << 24) | (std::uint32_t(b[o + 1]) << 16) |
           (std::uint32_t(b[o + 2]) << 8) | std::uint32_t(b[o + 3]);
  };
  return {be32(16), be32(20), b[24], b[25]};
}

}  // namespace

// Gradient along x and y: value = 10 col + 50 row with range [0, 255] maps to exactly that
// grey level; row 0 is the top row of the file.
TEST_F(PngTest, GrayGradientRoundTrip) {
  const std::string path = file("gradient.png");
  const int w = 8, h = 4;
  std::vector<double> v(w * h);
  for (int row = 0; row < h; ++row)
    for (int col = 0; col < w; ++col) v[row * w + col] = 10.0 * col + 50.0 * row;
  write_png_gray(path, w, h, v, 0.0, 255.0);

  const Ihdr ih = read_ihdr(path);
  EXPECT_EQ(ih.width, 8u);
  EXPECT_EQ(ih.height, 4u);
  EXPECT_EQ(ih.bit_depth, 8);
  EXPECT_EQ(ih.color_type, 0);  // greyscale

  const Decoded d = read_png(path, PNG_FORMAT_GRAY);
  ASSERT_EQ(d.width, 8u);
  ASSERT_EQ(d.height, 4u);
  ASSERT_EQ(d.pixels.size(), 32u);
  for (int row = 0; row < h; ++row)
    for (int col = 0; col < w; ++col)
      EXPECT_EQ(d.pixels[row * w + col], 10 * col + 50 * row) << col << "," << row;
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

// Linear map with clamping outside [vmin, vmax], NaN -> 0, and an inverted range.
TEST_F(PngTest, GrayClampsAndInverts) {
  const std::string path = file("clamp.png");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> v = {-5.0, 0.0, 0.5, 1.0, 7.0, nan};
  write_png_gray(path, 6, 1, v, 0.0, 1.0);
  EXPECT_EQ(read_png(path, PNG_FORMAT_GRAY).pixels,
            (std::vector<std::uint8_t>{0, 0, 128, 255, 255, 0}));  // round(127.5) = 128

  write_png_gray(path, 6, 1, v, 1.0, 0.0);  // inverted: 1 -> black, 0 -> white
  EXPECT_EQ(read_png(path, PNG_FORMAT_GRAY).pixels,
            (std::vector<std::uint8_t>{255, 255, 128, 0, 0, 0}));
}

// vmin == vmax: range from the data (min -> 0, max -> 255); constant data -> all 0.
TEST_F(PngTest, GrayAutoRange) {
  const std::string path = file("auto.png");
  write_png_gray(path, 3, 2, {2.0, 3.0, 4.0, 5.0, 6.0, 12.0}, 0.0, 0.0);
  EXPECT_EQ(read_png(path, PNG_FORMAT_GRAY).pixels,
            (std::vector<std::uint8_t>{0, 26, 51, 77, 102, 255}));
  write_png_gray(path, 2, 1, {3.0, 3.0}, 1.0, 1.0);
  EXPECT_EQ(read_png(path, PNG_FORMAT_GRAY).pixels, (std::vector<std::uint8_t>{0, 0}));
}

// RGB buffer round trip (colour type 2 in IHDR).
TEST_F(PngTest, RgbRoundTrip) {
  const std::string path = file("rgb.png");
  const std::vector<std::uint8_t> rgb = {255, 0,  0,  0,   255, 0,  0,  0, 255,  // top row
                                         10,  20, 30, 200, 100, 50, 0,  0, 0};
  write_png_rgb(path, 3, 2, rgb);
  const Ihdr ih = read_ihdr(path);
  EXPECT_EQ(ih.width, 3u);
  EXPECT_EQ(ih.height, 2u);
  EXPECT_EQ(ih.bit_depth, 8);
  EXPECT_EQ(ih.color_type, 2);
  const Decoded d = read_png(path, PNG_FORMAT_RGB);
  EXPECT_EQ(d.width, 3u);
  EXPECT_EQ(d.height, 2u);
  EXPECT_EQ(d.pixels, rgb);
}

TEST_F(PngTest, BadArgumentsAndUnwritablePath) {
  EXPECT_THROW(write_png_gray(file("a.png"), 2, 2, {1.0, 2.0, 3.0}, 0, 1), std::invalid_argument);
  EXPECT_THROW(write_png_gray(file("a.png"), 0, 1, {}, 0, 1), std::invalid_argument);
  EXPECT_THROW(write_png_rgb(file("a.png"), 1, 1, {1, 2}), std::invalid_argument);
  EXPECT_THROW(write_png_gray(file("no/such/dir/a.png"), 1, 1, {1.0}, 0, 1), std::runtime_error);
}

// atomic_write_file: replaces the whole content, leaves no temporary behind.
TEST_F(PngTest, AtomicWriteReplacesFile) {
  const std::string path = file("state.txt");
  osc::io::atomic_write_file(path, "first version, rather long\n");
  osc::io::atomic_write_file(path, "second\n");
  std::ifstream in(path);
  const std::string content((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(content, "second\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_THROW(osc::io::atomic_write_file(file("missing/dir/x"), "x"), std::runtime_error);
}
