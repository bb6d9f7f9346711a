// The window overlay's layout (cli/overlay.hpp): what the shader is given to draw.
#include <catch2/catch.hpp>

#include "cli/overlay.hpp"
#include "cli/overlay_font.hpp"

using namespace hab;

namespace {

char glyph_at(const OverlayGrid& g, int column, int row) {
    return static_cast<char>(g.cells[static_cast<size_t>(row * g.columns + column)] & 0xffu);
}
uint32_t colour_at(const OverlayGrid& g, int column, int row) { return g.cells[static_cast<size_t>(row * g.columns + column)] >> 8; }

}  // namespace

TEST_CASE("an overlay is laid out in cells: text, swatches and colours", "[overlay]") {
    const Rgb red{{1, 0, 0}};
    const std::vector<OverlayLine> lines{{{"ab"}}, {overlay_swatch(red), {" c", red}}};
    const OverlayGrid g = layout_overlay(lines, 80, 10);
    REQUIRE(g.columns == 4);
    REQUIRE(g.rows == 2);
    CHECK(glyph_at(g, 0, 0) == 'a');
    CHECK(glyph_at(g, 1, 0) == 'b');
    CHECK(glyph_at(g, 2, 0) == ' ');  // a short line is padded with blanks
    CHECK(static_cast<int>(static_cast<unsigned char>(glyph_at(g, 0, 1))) == overlay_font::kSwatchGlyph);
    CHECK(glyph_at(g, 3, 1) == 'c');
    REQUIRE(g.palette.size() == 2);  // the text colour and red, once
    CHECK(colour_at(g, 0, 0) == 0);
    CHECK(g.palette[colour_at(g, 0, 1)] == red);
    CHECK(colour_at(g, 3, 1) == colour_at(g, 0, 1));
    CHECK(plain_text(lines[1]) == "## c");
}

TEST_CASE("an overlay larger than its window is cut where a user can see it was", "[overlay]") {
    std::vector<OverlayLine> lines;
    for (int i = 0; i < 6; ++i) lines.push_back({{"line " + std::to_string(i) + " is long"}});
    const OverlayGrid g = layout_overlay(lines, 6, 3);
    REQUIRE(g.columns == 6);
    REQUIRE(g.rows == 3);
    CHECK(glyph_at(g, 0, 0) == 'l');
    CHECK(glyph_at(g, 5, 0) == '>');  // the line goes on
    CHECK(glyph_at(g, 0, 2) == '(');  // the last row says how many lines are left out
    CHECK(layout_overlay(lines, 0, 3).empty());
    CHECK(layout_overlay(lines, 6, 0).empty());
    CHECK(layout_overlay({}, 6, 3).empty());
    // Not ASCII: drawn as '?'.
    CHECK(glyph_at(layout_overlay({{{"\xc3\xa9"}}}, 6, 3), 0, 0) == '?');
}

TEST_CASE("the overlay font has a glyph for every printable character and a full block", "[overlay]") {
    REQUIRE(overlay_font::kWords.size() ==
            static_cast<size_t>(overlay_font::kLastGlyph - overlay_font::kFirstGlyph + 1) * overlay_font::kCellHeight / 4);
    auto ink = [](int code) {
        int bits = 0;
        for (int w = 0; w < overlay_font::kCellHeight / 4; ++w) {
            bits += std::popcount(overlay_font::kWords[static_cast<size_t>((code - overlay_font::kFirstGlyph) * 4 + w)]);
        }
        return bits;
    };
    CHECK(ink(' ') == 0);
    for (int code = '!'; code <= '~'; ++code) CHECK(ink(code) > 0);
    CHECK(ink(overlay_font::kSwatchGlyph) == overlay_font::kCellWidth * overlay_font::kCellHeight);
    CHECK(ink('M') > ink('.'));
}
