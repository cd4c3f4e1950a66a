// Contact sheet of strobed frames with a built-in bitmap font (contact_sheet.hpp).
#include "output/contact_sheet.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>

#include "io/png.hpp"

namespace osc::output {
namespace {

struct Glyph {
  char c;
  std::array<std::uint8_t, 7> rows;  // 5 bits per row, the leftmost pixel in bit 4
};
constexpr Glyph kFont[] = {
    {'a', {0x00, 0x00, 0x0e, 0x01, 0x0f, 0x11, 0x0f}},
    {'b', {0x10, 0x10, 0x1e, 0x11, 0x11, 0x11, 0x1e}},
    {'c', {0x00, 0x00, 0x0f, 0x10, 0x10, 0x10, 0x0f}},
    {'d', {0x01, 0x01, 0x0f, 0x11, 0x11, 0x11, 0x0f}},
    {'e', {0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e}},
    {'f', {0x06, 0x08, 0x1e, 0x08, 0x08, 0x08, 0x08}},
    {'g', {0x00, 0x0f, 0x11, 0x11, 0x0f, 0x01, 0x0e}},
    {'h', {0x10, 0x10, 0x1e, 0x11, 0x11, 0x11, 0x11}},
    {'i', {0x04, 0x00, 0x0c, 0x04, 0x04, 0x04, 0x0e}},
    {'j', {0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0c}},
    {'k', {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12}},
    {'l', {0x0c, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'m', {0x00, 0x00, 0x1a, 0x15, 0x15, 0x15, 0x15}},
    {'n', {0x00, 0x00, 0x1e, 0x11, 0x11, 0x11, 0x11}},
    {'o', {0x00, 0x00, 0x0e, 0x11, 0x11, 0x11, 0x0e}},
    {'p', {0x00, 0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10}},
    {'q', {0x00, 0x0f, 0x11, 0x11, 0x0f, 0x01, 0x01}},
    {'r', {0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10}},
    {'s', {0x00, 0x00, 0x0f, 0x10, 0x0e, 0x01, 0x1e}},
    {'t', {0x08, 0x08, 0x1e, 0x08, 0x08, 0x09, 0x06}},
    {'u', {0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0d}},
    {'v', {0x00, 0x00, 0x11, 0x11, 0x11, 0x0a, 0x04}},
    {'w', {0x00, 0x00, 0x11, 0x15, 0x15, 0x15, 0x0a}},
    {'x', {0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11}},
    {'y', {0x00, 0x11, 0x11, 0x11, 0x0f, 0x01, 0x0e}},
    {'z', {0x00, 0x00, 0x1f, 0x02, 0x04, 0x08, 0x1f}},
    {'0', {0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e}},
    {'1', {0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'2', {0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f}},
    {'3', {0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e}},
    {'4', {0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02}},
    {'5', {0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e}},
    {'6', {0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e}},
    {'7', {0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e}},
    {'9', {0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c}},
    {'/', {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00}},
    {':', {0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x00}},
    {'=', {0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00}},
    {'-', {0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00}},
    {'+', {0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00}},
    {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}},
    {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}},
    {',', {0x00, 0x00, 0x00, 0x00, 0x0c, 0x04, 0x08}},
    {'#', {0x0a, 0x0a, 0x1f, 0x0a, 0x1f, 0x0a, 0x0a}},
    {'%', {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03}},
};

constexpr int kCharW = 6, kCharH = 9;  // glyph 5 x 7 plus spacing

class Canvas {
 public:
  Canvas(int w, int h) : w_(w), h_(h), rgb_(static_cast<std::size_t>(w) * h * 3, 255) {}
  void set(int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
    const std::size_t i = 3 * (static_cast<std::size_t>(y) * w_ + x);
    rgb_[i] = r, rgb_[i + 1] = g, rgb_[i + 2] = b;
  }
  void gray(int x, int y, std::uint8_t v) { set(x, y, v, v, v); }
  // Text at (x, y) = its top-left corner, `scale` pixels per font pixel; unknown characters are
  // drawn as spaces (upper case as lower case).
  void text(int x, int y, const std::string& s, int scale = 1) {
    if (!s.empty()) texts_.push_back({s, x, y, scale});
    for (char ch : s) {
      const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      for (const Glyph& g : kFont) {
        if (g.c != c) continue;
        for (int r = 0; r < 7; ++r)
          for (int col = 0; col < 5; ++col)
            if (g.rows[r] & (1 << (4 - col)))
              for (int dy = 0; dy < scale; ++dy)
                for (int dx = 0; dx < scale; ++dx) set(x + col * scale + dx, y + r * scale + dy, 0, 0, 0);
      }
      x += kCharW * scale;
    }
  }
  void rect(int x0, int y0, int x1, int y1) {  // outline, inclusive
    for (int x = x0; x <= x1; ++x) set(x, y0, 0, 0, 0), set(x, y1, 0, 0, 0);
    for (int y = y0; y <= y1; ++y) set(x0, y, 0, 0, 0), set(x1, y, 0, 0, 0);
  }
  SheetLayout write(const std::string& path) const {
    io::write_png_rgb(path, w_, h_, rgb_);
    return {w_, h_, texts_};
  }

 private:
  int w_, h_;
  std::vector<std::uint8_t> rgb_;
  std::vector<SheetText> texts_;
};

std::string fmt_len(double v) { return fmt::format("{:g}", std::round(v * 10) / 10); }

}  // namespace

SheetLayout write_contact_sheet(const std::string& path, const std::string& title,
                                const std::vector<SheetPanel>& panels, double vmax) {
  if (panels.empty()) return {};
  if (!(vmax > 0))
    for (const auto& p : panels)
      for (double v : p.frame.data) vmax = std::max(vmax, v);
  if (!(vmax > 0)) vmax = 1;
  constexpr int kSide = 150;  // longer side of a panel's image [px]
  const auto& g0 = panels.front().frame.grid;
  const double aspect = g0.Ly() / g0.Lx();
  const int iw = aspect <= 1 ? kSide : std::max(8, static_cast<int>(kSide / aspect));
  const int ih = aspect <= 1 ? std::max(8, static_cast<int>(kSide * aspect)) : kSide;
  const int margin_left = 5 * kCharW, cap_h = 2 * kCharH + 2, tick_h = kCharH + 2;
  const int pw = margin_left + iw + 12, ph = cap_h + ih + tick_h + 6;
  const int cols = std::min<int>(6, static_cast<int>(panels.size()));
  const int rows = (static_cast<int>(panels.size()) + cols - 1) / cols;
  const int top = 3 * kCharH + 8, bar_w = 16, right = bar_w + 10 * kCharW;
  Canvas c(cols * pw + right + 10, top + rows * ph + 4);
  c.text(6, 4, title, 2);
  c.text(6, 4 + 2 * kCharH + 2,
         fmt::format("column density, grey 0 (black) to {} (white) grains per cell; x, y in sigma", fmt_len(vmax)));
  for (std::size_t k = 0; k < panels.size(); ++k) {
    const auto& p = panels[k];
    const auto& g = p.frame.grid;
    const int x0 = static_cast<int>(k % cols) * pw + margin_left, y0 = top + static_cast<int>(k / cols) * ph;
    c.text(x0, y0, p.caption);
    c.text(x0, y0 + kCharH, p.caption2);
    const int iy0 = y0 + cap_h;
    for (int py = 0; py < ih; ++py) {
      const int iy = std::min(g.ny - 1, static_cast<int>((ih - 1 - py + 0.5) * g.ny / ih));  // y up
      for (int px = 0; px < iw; ++px) {
        const int ix = std::min(g.nx - 1, static_cast<int>((px + 0.5) * g.nx / iw));
        c.gray(x0 + px, iy0 + py, io::gray_level(p.frame.at(ix, iy), 0, vmax));
      }
    }
    c.rect(x0 - 1, iy0 - 1, x0 + iw, iy0 + ih);
    const std::string ly = fmt_len(g.Ly()), lx = fmt_len(g.Lx());
    c.text(x0 - 2 * kCharW, iy0 + ih - 7, "0");
    c.text(x0 - static_cast<int>(ly.size() + 1) * kCharW, iy0, ly);
    c.text(x0 - 2 * kCharW, iy0 + ih / 2, "y");
    c.text(x0, iy0 + ih + 3, "0");
    c.text(x0 + iw / 2 - kCharW, iy0 + ih + 3, "x");
    c.text(x0 + iw - static_cast<int>(lx.size()) * kCharW, iy0 + ih + 3, lx);
  }
  // Colour bar.
  const int bx = cols * pw + 6, by0 = top + cap_h, bh = std::max(ih, 60);
  for (int py = 0; py < bh; ++py)
    for (int px = 0; px < bar_w; ++px)
      c.gray(bx + px, by0 + py, io::gray_level(vmax * (bh - 1 - py) / (bh - 1), 0, vmax));
  c.rect(bx - 1, by0 - 1, bx + bar_w, by0 + bh);
  c.text(bx + bar_w + 4, by0, fmt_len(vmax));
  c.text(bx + bar_w + 4, by0 + bh - 7, "0");
  c.text(bx, by0 - kCharH - 2, "grains");
  c.text(bx, by0 + bh + 4, "per cell");
  return c.write(path);
}

}  // namespace osc::output
