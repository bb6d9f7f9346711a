#version 460
// Shadow pass: the occluders into one face of the shadow cube of one of this pass's light
// samples (push constant control.w = 6 j + face).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(location = 0) out vec3 out_offset;

void main() {
    int layer = pc.control.w;
    vec3 d = vertices[gl_VertexIndex].position.xyz - light_point_of(pc.light_sample.xy, layer / HAB_SHADOW_FACES);
    out_offset = d;
    gl_Position = shadow_face_clip(layer % HAB_SHADOW_FACES, d);
}
