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

// Writes the sheet atomically (io/png). vmax <= 0: the largest value of all frames.
void write_contact_sheet(const std::string& path, const std::string& title, const std::vector<SheetPanel>& panels,
                         double vmax = 0);

}  // namespace osc::output
