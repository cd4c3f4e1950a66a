// The contact sheet of `oscillon analyze DIR` (output/contact_sheet.hpp) is a figure (README,
// "Pictures": a title, labelled axes with units, a labelled colour bar): every text it draws is
// listed in its layout, and the PNG it writes (decoded with libpng's reader, which the writer does
// not use) has that size and shows them: dark glyph pixels where the title is, a grey ramp from
// white (vmax) at the top to black (0) at the bottom in the colour bar, and each panel's frame.
#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "output/contact_sheet.hpp"

#include "unit/test_support.hpp"

namespace {

using osc::output::SheetLayout;
using osc::output::SheetPanel;
using osc::output::write_contact_sheet;

class ContactSheetTest : public osc::test::ScratchDirTest {};

struct Gray {
  unsigned width = 0, height = 0;
  std::vector<std::uint8_t> px;
  int at(int x, int y) const { return px[static_cast<std::size_t>(y) * width + static_cast<std::size_t>(x)]; }
};

Gray read_gray(const std::string& path) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  Gray g;
  if (!png_image_begin_read_from_file(&image, path.c_str())) {
    ADD_FAILURE() << "libpng cannot read " << path << ": " << image.message;
    return g;
  }
  image.format = PNG_FORMAT_GRAY;
  g.width = image.width;
  g.height = image.height;
  g.px.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, g.px.data(), 0, nullptr)) ADD_FAILURE() << image.message;
  return g;
}

const osc::output::SheetText* find(const SheetLayout& l, const std::string& text) {
  for (const auto& t : l.texts)
    if (t.text == text) return &t;
  return nullptr;
}

// Two 40 x 20 sigma frames (a ramp along x, its mirror image), 1 sigma cells.
std::vector<SheetPanel> two_frames() {
  std::vector<SheetPanel> panels;
  for (int k = 0; k < 2; ++k) {
    osc::analysis::Field2D f{{40, 20, 1.0, 1.0}, std::vector<double>(800)};
    for (int iy = 0; iy < 20; ++iy)
      for (int ix = 0; ix < 40; ++ix) f.data[f.grid.index(ix, iy)] = k == 0 ? ix * 0.25 : (39 - ix) * 0.25;
    panels.push_back({f, "c " + std::to_string(10 + k) + " stripes 0.9" + std::to_string(k), "f/2 snr 12.3"});
  }
  return panels;
}

TEST_F(ContactSheetTest, IsAFigureTitleAxesColourBar) {
  const std::string path = file("sheet.png");
  const std::string title = "strobed frames: cycle, pattern label, confidence";
  const SheetLayout l = write_contact_sheet(path, title, two_frames(), 10.0);
  ASSERT_TRUE(std::filesystem::exists(path));
  const Gray g = read_gray(path);
  ASSERT_EQ(static_cast<int>(g.width), l.width);
  ASSERT_EQ(static_cast<int>(g.height), l.height);

  // The title (twice the font size) and the colour scale with its unit.
  const auto* t = find(l, title);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->scale, 2);
  EXPECT_NE(find(l, "column density, grey 0 (black) to 10 (white) grains per cell; x, y in sigma"), nullptr);
  // Each panel: its two caption lines, the axes' names and their extents in sigma.
  for (const char* s : {"c 10 stripes 0.90", "c 11 stripes 0.91", "f/2 snr 12.3", "x", "y", "0", "40", "20"})
    EXPECT_NE(find(l, s), nullptr) << s;
  EXPECT_EQ(std::count_if(l.texts.begin(), l.texts.end(), [](const auto& s) { return s.text == "x"; }), 2);
  // The colour bar's label and its ends.
  EXPECT_NE(find(l, "grains"), nullptr);
  EXPECT_NE(find(l, "per cell"), nullptr);
  EXPECT_NE(find(l, "10"), nullptr);

  // The title is drawn: black glyph pixels inside its box (5 x 7 font at scale 2, 12 px a character).
  int dark = 0;
  for (int y = t->y; y < t->y + 14; ++y)
    for (int x = t->x; x < std::min<int>(t->x + 12 * static_cast<int>(title.size()), l.width); ++x) dark += g.at(x, y) < 64;
  EXPECT_GT(dark, 100) << "title pixels";
  // The colour bar: right of the panels, below its "grains" label, white at the top, black at the
  // bottom, monotonic in between.
  const auto* bar = find(l, "grains");
  const auto* low = find(l, "per cell");
  const int bx = bar->x + 8, top = bar->y + 9 + 3, bottom = low->y - 6;
  ASSERT_GT(bottom - top, 30);
  EXPECT_GE(g.at(bx, top), 245);
  EXPECT_LE(g.at(bx, bottom), 10);
  for (int y = top; y < bottom; ++y) EXPECT_GE(g.at(bx, y), g.at(bx, y + 1)) << "colour bar row " << y;
}

TEST_F(ContactSheetTest, NoFramesWritesNothing) {
  const std::string path = file("empty.png");
  const SheetLayout l = write_contact_sheet(path, "none", {});
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_EQ(l.width, 0);
  EXPECT_TRUE(l.texts.empty());
}

}  // namespace
