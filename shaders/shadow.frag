#version 460
// Shadow pass: the distance from the light sample to the nearest occluder.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) in vec3 in_offset;
layout(location = 0) out float out_distance;

void main() { out_distance = length(in_offset); }
