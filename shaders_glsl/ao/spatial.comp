#version 460
// Spatial reuse: the history of a 5x5 neighbourhood on the same surface (depth on the centre's
// tangent plane, normals close), weighted by sample count. Neighbours count fully while the
// centre's history is short and fade out as it reaches `spatial_full_count`, so converged pixels
// keep their own detail. A centre with fewer than 4 samples (a disocclusion, or an untraced pixel
// early on) relaxes the test so it is not left a hole. Output: (AO, samples behind it).
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "ao_view.glsl"
#include "ao_surface.glsl"

layout(set = SET_PASS, binding = 0) uniform sampler2D history;
layout(set = SET_PASS, binding = 1) uniform sampler2D ao_geometry;
layout(set = SET_PASS, binding = 2, rg16f) uniform writeonly image2D spatial;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (!ao_inside(pixel)) {
        return;
    }
    vec4 geometry = texelFetch(ao_geometry, pixel, 0);
    float z = geometry.w;
    vec2 centre = texelFetch(history, pixel, 0).rg * vec2(1.0, 255.0);
    if (z <= 0.0) {
        imageStore(spatial, pixel, vec4(1.0, 0.0, 0.0, 0.0));
        return;
    }
    vec3 n = geometry.xyz;
    vec2 gradient = ao_depth_gradient(ao_geometry, pixel, z);
    bool relaxed = centre.y < 4.0;
    float plane_tolerance = relaxed ? 0.05 : 0.01;
    float normal_tolerance = relaxed ? 0.5 : 0.9;
    float reuse = clamp(1.0 - centre.y / ao_view.spatial_full_count, 0.0, 1.0);

    float sum = centre.x * centre.y;
    float weight = centre.y;
    for (int dy = -2; dy <= 2; dy++) {
        for (int dx = -2; dx <= 2; dx++) {
            ivec2 q = pixel + ivec2(dx, dy);
            if ((dx == 0 && dy == 0) || !ao_inside(q)) {
                continue;
            }
            vec4 gq = texelFetch(ao_geometry, q, 0);
            if (gq.w <= 0.0 || ao_plane_error(z, gradient, vec2(dx, dy), gq.w) > plane_tolerance ||
                dot(n, gq.xyz) < normal_tolerance) {
                continue;
            }
            vec2 h = texelFetch(history, q, 0).rg * vec2(1.0, 255.0);
            float w = h.y * (relaxed ? 1.0 : reuse);
            sum += h.x * w;
            weight += w;
        }
    }
    float ao = weight > 0.0 ? sum / weight : centre.x;
    imageStore(spatial, pixel, vec4(ao, weight, 0.0, 0.0));
}
