#version 460
// Raster pass: direct illumination of the visible surface from this pass's light samples (k
// per light with splitting, summed over the lights), each with visibility from the shadow cube
// rendered from it. The rasterizer only says which triangle the pixel sees: the surface point
// (and its texture coordinates) is where the pixel's own view ray meets that triangle's plane,
// computed from the film point (padded pixel + t_i[0..1]) and the pass's eye, never from
// interpolated attributes. So a pixel's value is the same bits in a whole-level pass and in any
// pixel-list pass (the same rasterization, scissored), and in a pass of another level too
// unless the rasterizations of the two targets give it another triangle (at an edge).
#extension GL_GOOGLE_include_directive : require
#include "surface.glsl"
#include "scene_shading.glsl"

