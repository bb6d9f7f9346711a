#pragma once
// The display window's overlay: a few lines of text and colour swatches saying what the window
// shows (the view, level and pass, the meaning of the colours, the keys). The text is laid
// out here as a grid of cells; the window draws the grid with its own Vulkan pipeline
// (shaders/overlay.frag, cli/overlay_font.hpp).
#include <cstdint>
#include <string>
#include <vector>

#include "hw_model/color.hpp"

namespace hab {

// A run of text in one colour; overlay_swatch() is a block of colour (a legend's key).
struct OverlaySpan {
    std::string text;  // printable ASCII; anything else is drawn as '?'
    Rgb colour{{0.9f, 0.9f, 0.9f}};
};
using OverlayLine = std::vector<OverlaySpan>;

OverlaySpan overlay_swatch(const Rgb& colour);
// The line as plain text (a swatch reads "#"): what `hab view` prints for scripts.
std::string plain_text(const OverlayLine& line);

// The cells the shader reads: cell (column, row) is glyph | palette index << 8.
struct OverlayGrid {
    int columns = 0;
    int rows = 0;
    std::vector<uint32_t> cells;  // row-major, columns x rows
    std::vector<Rgb> palette;     // at most kMaxOverlayColours
    bool empty() const { return columns == 0 || rows == 0; }
};
inline constexpr int kMaxOverlayColours = 32;

// Lays the lines out in at most max_columns x max_rows cells: a line too long ends in '>', lines
// beyond the last row are left out (the last row shown then says so). Nothing fits: empty.
OverlayGrid layout_overlay(const std::vector<OverlayLine>& lines, int max_columns, int max_rows);

}  // namespace hab
