#version 460
// Raster pass: the scene through the jittered projection of this target (vertex pulling);
// animated objects at this pass's time tau.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) out vec3 out_position;
layout(location = 1) flat out vec3 out_normal;
layout(location = 2) flat out vec4 out_albedo;
layout(location = 3) out vec2 out_uv;
layout(location = 4) flat out ivec2 out_info;  // texture, light of an emitter

void main() {
    Vertex v = vertices[gl_VertexIndex];
    vec3 p = v.position.xyz;
    vec3 n = v.normal.xyz;
    if (v.info.y >= 0) {
        mat3 m, nm;
        vec3 t;
        object_pose(v.info.y, pc.pass_sample.z, m, nm, t);
        p = t + m * p;
        n = normalize(nm * n);
    }
    out_position = p;
    out_normal = n;
    out_albedo = v.albedo;
    out_uv = v.uv.xy;
    out_info = ivec2(v.info.x, v.info.z);
    gl_Position = pc.clip_from_world * vec4(p, 1.0);
}
