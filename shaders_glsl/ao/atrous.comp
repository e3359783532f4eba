#version 460
// One iteration of the edge-aware A-Trous wavelet filter (Dammertz et al. 2010), with the 3x3
// linear-spline kernel (1/4, 1/2, 1/4) instead of the paper's 5x5 B3 spline: iterations with
// taps 1, 2, 4, 8 pixels apart cover the same 31-pixel footprint as 5x5 at 1, 2, 4 with 36 taps
// a pixel instead of 75 (the filter is half of the real-time frame on lavapipe). Taps are `step`
// pixels apart, weighted by closeness to the centre's tangent plane and
// by normal agreement. The radius shrinks as the history grows (full below
// `atrous_full_count` samples, times full / count above; an iteration whose taps would be under
// a pixel apart is skipped), so a converged pixel keeps its own value and the blur adds no bias
// there; taps with no samples behind them (support 0) are skipped, which fills holes.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "ao_view.glsl"
#include "ao_surface.glsl"

layout(push_constant) uniform AtrousParams {
    int step;
} atrous;

layout(set = SET_PASS, binding = 0) uniform sampler2D source;
layout(set = SET_PASS, binding = 1) uniform sampler2D history;
layout(set = SET_PASS, binding = 2) uniform sampler2D ao_geometry;
layout(set = SET_PASS, binding = 3, rg16f) uniform writeonly image2D filtered;

const float KERNEL[2] = float[2](1.0 / 2.0, 1.0 / 4.0);
const float PLANE_SIGMA = 0.01;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (!ao_inside(pixel)) {
        return;
    }
    vec2 centre = texelFetch(source, pixel, 0).rg;
    vec4 geometry = texelFetch(ao_geometry, pixel, 0);
    float z = geometry.w;
    float count = texelFetch(history, pixel, 0).g * 255.0;
    float scale = min(1.0, ao_view.atrous_full_count / max(count, 1.0));
    float spacing = float(atrous.step) * scale;
    if (z <= 0.0 || spacing < 1.0) {
        imageStore(filtered, pixel, vec4(centre, 0.0, 0.0));
        return;
    }
    vec3 n = geometry.xyz;
    vec2 gradient = ao_depth_gradient(ao_geometry, pixel, z);
    float sum = 0.0;
    float weight = 0.0;
    for (int dy = -1; dy <= 1; dy++) {
        for (int dx = -1; dx <= 1; dx++) {
            vec2 offset = floor(vec2(dx, dy) * spacing + 0.5);
            ivec2 q = pixel + ivec2(offset);
            if (!ao_inside(q)) {
                continue;
            }
            vec2 s = texelFetch(source, q, 0).rg;
            vec4 gq = texelFetch(ao_geometry, q, 0);
            if (s.y <= 0.0 || gq.w <= 0.0) {
                continue;
            }
            float plane = ao_plane_error(z, gradient, offset, gq.w) / PLANE_SIGMA;
            float w_normal = ao_normal_weight(n, gq.xyz);
            float w = KERNEL[abs(dx)] * KERNEL[abs(dy)] * exp(-plane * plane) * w_normal;
            sum += s.x * w;
            weight += w;
        }
    }
    float ao = weight > 1e-6 ? sum / weight : centre.x;
    // Support: what the centre had, or (a hole filled here) that it is filled now.
    float support = max(centre.y, weight > 1e-6 ? 1.0 : 0.0);
    imageStore(filtered, pixel, vec4(ao, support, 0.0, 0.0));
}
