#version 460
// Shadow pass: the occluders into one face of the shadow cube of one light sample (push
// constants: target = light, light sample, face; sample.z = this pass's time tau).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) out vec3 out_offset;

void main() {
    Vertex v = vertices[gl_VertexIndex];
    vec3 p = v.position.xyz;
    if (v.info.y >= 0) {
        mat3 m, nm;
        vec3 t;
        object_pose(v.info.y, pc.pass_sample.z, m, nm, t);
        p = t + m * p;
    }
    vec3 d = p - light_point_of(pc.target.x, pc.pass_sample.xy, pc.target.y);
    out_offset = d;
    gl_Position = shadow_face_clip(pc.target.z, d);
}
