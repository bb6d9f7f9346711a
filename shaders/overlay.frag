#version 460
// The display window's overlay (cli/overlay.hpp): a panel of text cells over the image. Drawn
// with shaders/fullscreen.vert over a viewport that is the panel. One buffer of words holds
// the font (cli/overlay_font.hpp: 8x16 one-bit cells, four rows to a word), the palette (RGB
// floats as bits) and the cells (glyph | palette index << 8). Blended over the image: glyph
// pixels opaque in their colour, the rest a translucent dark background.
layout(std430, set = 0, binding = 0) readonly buffer Overlay { uint words[]; } overlay;

layout(push_constant) uniform Panel {
    ivec2 origin;        // the panel's top-left pixel in the window
    ivec2 grid;          // columns, rows
    int palette_offset;  // first word of the palette
    int cells_offset;    // first word of the cells
    int padding;         // pixels between the panel's edge and the first cell
    int first_glyph;     // the font's first glyph code
} panel;

layout(location = 0) out vec4 colour;

const ivec2 kCell = ivec2(8, 16);
const vec4 kBackground = vec4(0.08, 0.08, 0.08, 0.8);

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy) - panel.origin - ivec2(panel.padding);
    colour = kBackground;
    if (any(lessThan(p, ivec2(0)))) return;
    ivec2 cell = p / kCell;
    if (any(greaterThanEqual(cell, panel.grid))) return;
    uint value = overlay.words[panel.cells_offset + cell.y * panel.grid.x + cell.x];
    int glyph = int(value & 0xffu) - panel.first_glyph;
    ivec2 at = p - cell * kCell;
    uint row = (overlay.words[glyph * 4 + at.y / 4] >> (8 * (at.y % 4))) & 0xffu;
    if (((row >> at.x) & 1u) == 0u) return;
    int c = panel.palette_offset + 3 * int(value >> 8);
    colour = vec4(uintBitsToFloat(overlay.words[c]), uintBitsToFloat(overlay.words[c + 1]),
                  uintBitsToFloat(overlay.words[c + 2]), 1.0);
}
