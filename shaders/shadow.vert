#version 460
// Shadow pass, depth only (no fragment shader): the occluders into one face of the shadow cube
// of one light sample (push constants: target = light, light sample, face; sample.z = this
// pass's time tau; control.w = the cube's layer of the atlas, a layered rendering). Geometry
// behind the light's plane is clipped away: it cannot lie between the light and a point the
// one-sided light illuminates.
#extension GL_GOOGLE_include_directive : require
#extension GL_ARB_shader_viewport_layer_array : require
#include "common.glsl"

out gl_PerVertex {
    vec4 gl_Position;
    float gl_ClipDistance[1];
};

void main() {
    Vertex v = vertices[gl_VertexIndex];
    vec3 p = v.position.xyz;
    if (v.info.y >= 0) {
        mat3 m, nm;
        vec3 t;
        object_pose(v.info.y, pass_time(), m, nm, t);
        p = t + m * p;
    }
    vec3 d = p - light_point_of(shadow_pass_light(), pass_light_sample(), shadow_pass_sample());
    gl_Position = shadow_face_clip(shadow_pass_face(), d);
    gl_ClipDistance[0] = dot(d, scene.lights[shadow_pass_light()].normal.xyz);
    gl_Layer = shadow_pass_layer();
}
