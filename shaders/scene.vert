#version 460
// Raster pass: the scene through the jittered projection of this target (vertex pulling).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) out vec3 out_position;
layout(location = 1) flat out vec3 out_normal;
layout(location = 2) flat out vec4 out_albedo;

void main() {
    Vertex v = vertices[gl_VertexIndex];
    out_position = v.position.xyz;
    out_normal = v.normal.xyz;
    out_albedo = v.albedo;
    gl_Position = pc.clip_from_world * vec4(v.position.xyz, 1.0);
}
