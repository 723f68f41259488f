// A 5x7 bitmap font for labels on charts: digits, lower-case letters (upper case is drawn as
// lower case) and a few signs. Drawn by us; no font library needed.
#pragma once
#include <string>

#include "image.h"

namespace octrace {

/// Draws `text` with its top-left corner at (x, y), each font pixel `scale` image pixels.
void draw_text(io::Image& img, int x, int y, const std::string& text, int scale, float r, float g, float b);
/// Width in image pixels of `text` drawn at `scale`.
int text_width(const std::string& text, int scale);
/// A filled rectangle, clipped to the image.
void fill_rect(io::Image& img, int x0, int y0, int x1, int y1, float r, float g, float b);

}  // namespace octrace
