#include "cli/overlay.hpp"

#include <algorithm>

#include "cli/overlay_font.hpp"

namespace hab {
namespace {

uint32_t palette_index(std::vector<Rgb>& palette, const Rgb& colour) {
    for (size_t i = 0; i < palette.size(); ++i) {
        if (palette[i] == colour) return static_cast<uint32_t>(i);
    }
    if (palette.size() == kMaxOverlayColours) return 0;  // more colours than a legend needs: the text colour
    palette.push_back(colour);
    return static_cast<uint32_t>(palette.size() - 1);
}

uint32_t glyph_of(char c) {
    const auto code = static_cast<unsigned char>(c);
    return code >= overlay_font::kFirstGlyph && code < overlay_font::kSwatchGlyph ? code : '?';
}

}  // namespace

OverlaySpan overlay_swatch(const Rgb& colour) { return {std::string(2, '\x7f'), colour}; }

std::string plain_text(const OverlayLine& line) {
    std::string out;
    for (const OverlaySpan& span : line) {
        for (char c : span.text) out += c == '\x7f' ? '#' : c;
    }
    return out;
}

OverlayGrid layout_overlay(const std::vector<OverlayLine>& lines, int max_columns, int max_rows) {
    OverlayGrid grid;
    if (max_columns < 1 || max_rows < 1 || lines.empty()) return grid;
    size_t widest = 0;
    for (const OverlayLine& line : lines) widest = std::max(widest, plain_text(line).size());
    grid.columns = static_cast<int>(std::min<size_t>(widest, static_cast<size_t>(max_columns)));
    grid.rows = std::min(static_cast<int>(lines.size()), max_rows);
    if (grid.columns == 0) return OverlayGrid{};
    grid.palette.push_back(OverlaySpan{}.colour);  // index 0: the text colour
    const uint32_t blank = ' ';
    grid.cells.assign(static_cast<size_t>(grid.columns) * static_cast<size_t>(grid.rows), blank);
    const bool cut_rows = static_cast<int>(lines.size()) > grid.rows;
    for (int row = 0; row < grid.rows; ++row) {
        OverlayLine line = lines[static_cast<size_t>(row)];
        if (cut_rows && row == grid.rows - 1) {
            line = {{"(" + std::to_string(lines.size() - static_cast<size_t>(row)) + " more lines: a larger window shows them)"}};
        }
        const bool cut = plain_text(line).size() > static_cast<size_t>(grid.columns);
        int column = 0;
        for (const OverlaySpan& span : line) {
            const uint32_t colour = palette_index(grid.palette, span.colour);
            for (char c : span.text) {
                if (column == grid.columns) break;
                const uint32_t glyph = c == '\x7f' ? overlay_font::kSwatchGlyph : glyph_of(c);
                grid.cells[static_cast<size_t>(row) * static_cast<size_t>(grid.columns) + static_cast<size_t>(column++)] =
                    glyph | colour << 8;
            }
        }
        if (cut) grid.cells[static_cast<size_t>(row + 1) * static_cast<size_t>(grid.columns) - 1] = '>';
    }
    return grid;
}

}  // namespace hab
