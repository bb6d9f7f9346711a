// The one shading loop of the raster pass (scene_shading.glsl) and the ray-cast pass
// (raycast.frag): the direct light at the visible surface point p (normal n, albedo) from every
// selected light's k stratified light samples at offset light_t, each light's samples averaged
// and the lights summed. The including shader defines, before including this file, the
// visibility of light point y of light l's sample j from p (its shadow cube's test, or a shadow
// ray):
//     float light_point_visibility(int l, int j, vec3 p, vec3 n, vec3 y);
// With HAB_REFLECTED, `reflected` gets the same sum without the albedo (D of Ls = Le + albedo D,
// ALGORITHM.md 10); otherwise it is 0.
vec3 direct_lighting(vec3 p, vec3 n, vec3 albedo, vec2 light_t, out vec3 reflected) {
    vec3 radiance = vec3(0.0);
    reflected = vec3(0.0);
    for (int l = 0; l < light_count(); ++l) {
        if (!light_selected(l)) continue;
        int k = light_splitting(l);
        vec3 sum = vec3(0.0);
        vec3 reflected_sum = vec3(0.0);
        for (int j = 0; j < k; ++j) {
            vec3 y = light_point_of(l, light_t, j);
            if (dot(n, y - p) > 0.0) {
                float visibility = light_point_visibility(l, j, p, n, y);
                sum += visibility * direct_light(l, p, n, albedo, y);
#ifdef HAB_REFLECTED
                reflected_sum += visibility * direct_light(l, p, n, vec3(1.0), y);
#endif
            }
        }
        radiance += sum / float(k);
        reflected += reflected_sum / float(k);
    }
    return radiance;
}
