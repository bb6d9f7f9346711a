#version 460
// Raster pass: the scene through the jittered projection of this target (vertex pulling);
// animated objects at this pass's time tau. The rasterization only decides which triangle a
// pixel sees; scene.frag computes the point from the pixel's view ray.
#extension GL_GOOGLE_include_directive : require
#extension GL_ARB_shader_viewport_layer_array : require
#include "common.glsl"

layout(location = 0) out vec3 out_position;
layout(location = 1) flat out vec3 out_normal;
layout(location = 2) flat out vec4 out_albedo;
layout(location = 3) out vec2 out_uv;
layout(location = 4) flat out ivec4 out_info;  // texture, light of an emitter, object id, 0
// The whole triangle, posed (flat: the provoking vertex's), for the fragment shader's ray test.
layout(location = 5) flat out vec3 out_corner0;
layout(location = 6) flat out vec3 out_corner1;
layout(location = 7) flat out vec3 out_corner2;
layout(location = 8) flat out vec4 out_uv01;
layout(location = 9) flat out vec2 out_uv2;

void main() {
    Vertex v = vertices[gl_VertexIndex];
    vec3 p = v.position.xyz;
    vec3 n = v.normal.xyz;
    if (v.info.y >= 0) {
        mat3 m, nm;
        vec3 t;
        object_pose(v.info.y, pass_time(), m, nm, t);
        p = t + m * p;
        n = normalize(nm * n);
    }
    out_position = p;
    out_normal = n;
    out_albedo = v.albedo;
    out_uv = v.uv.xy;
    out_info = ivec4(v.info.x, v.info.z, v.info.w, 0);
    // The triangle's corners under the same pose (they do not depend on the projection).
    int first = 3 * (gl_VertexIndex / 3);
    vec3 c[3];
    for (int k = 0; k < 3; ++k) c[k] = vertices[first + k].position.xyz;
    if (v.info.y >= 0) {
        mat3 m, nm;
        vec3 t;
        object_pose(v.info.y, pass_time(), m, nm, t);
        for (int k = 0; k < 3; ++k) c[k] = t + m * c[k];
    }
    out_corner0 = c[0];
    out_corner1 = c[1];
    out_corner2 = c[2];
    out_uv01 = vec4(vertices[first].uv.xy, vertices[first + 1].uv.xy);
    out_uv2 = vertices[first + 2].uv.xy;
    gl_Position = pc.clip_from_world * vec4(p, 1.0);
    gl_Layer = target_layer();  // a submission's passes are layers of one rendering
}
