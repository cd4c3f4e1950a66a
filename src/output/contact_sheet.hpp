#pragma once
// A contact sheet of strobed column-density frames (`oscillon analyze DIR` writes
// DIR/images/contact_sheet.png): one panel per frame, drawn in grey (black 0 to white vmax
// grains per cell, y up), titled with its cycle, pattern label, confidence and response, with
// the box's extent on the axes (sigma), a colour bar, and the sheet's title. Text is drawn with a
// built-in 5 x 7 pixel font (lower-case letters, digits and . / : = - + ( ) , # %).
#include <string>
#include <vector>

#include "analysis/fields.hpp"

namespace osc::output {

struct SheetPanel {
  analysis::Field2D frame;    // grains per cell
  std::string caption;        // first line, e.g. "c 120 hexagons 0.87"
  std::string caption2;       // second line (may be empty), e.g. "f/2 snr 12.3"
};

// What a sheet shows, for a reader (and a test) to check that it is a figure: its size in
// pixels and every text drawn on it, where (top-left corner, px) and how large (pixels per font
// pixel): the title, the colour scale's description, the panels' captions, the axes' names and
// extents, and the colour bar's label and ends.
struct SheetText {
  std::string text;
  int x = 0, y = 0, scale = 1;
};
struct SheetLayout {
  int width = 0, height = 0;  // [px]
  std::vector<SheetText> texts;
};

// Writes the sheet atomically (io/png). vmax <= 0: the largest value of all frames. No panels:
// nothing written (an empty layout).
SheetLayout write_contact_sheet(const std::string& path, const std::string& title,
                                const std::vector<SheetPanel>& panels, double vmax = 0);

}  // namespace osc::output
