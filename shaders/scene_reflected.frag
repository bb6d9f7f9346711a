#version 460
// The raster pass of scene.frag that also writes D of Ls = Le + albedo D (ALGORITHM.md 10) to a
// second colour attachment: the demodulated hierarchy's light samples.
#extension GL_GOOGLE_include_directive : require
#define HAB_REFLECTED
#include "surface.glsl"
#include "scene_shading.glsl"
