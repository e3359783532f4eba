#version 460
// SVGF variance estimate: the luminance variance of the illumination each pixel's history holds,
// for the A-Trous edge-stopping. From the temporal moments (E[l^2] - E[l]^2) once the history has
// 4 samples; before that, from the moments of the 7x7 neighbourhood on the same surface (depth
// plane and normal, as the A-Trous weighs them), as the paper does. Divided by the history length:
// what the filter compares is the noise of the history's mean, so a long still history stops
// the luminance edges more tightly and the filter fades out as the mean converges. (With the
// capped exponential average in motion the mean's variance is var / (2 cap - 1); dividing by the
// cap overestimates it, which errs towards filtering.)
// Output: the illumination (rgb) and its variance (a); background passes through with 0.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "svgf_view.glsl"
#include "ao_surface.glsl"

layout(set = SET_PASS, binding = 0) uniform sampler2D illumination;
layout(set = SET_PASS, binding = 1) uniform sampler2D moments;
layout(set = SET_PASS, binding = 2) uniform sampler2D geometry;
layout(set = SET_PASS, binding = 3, rgba32f) uniform writeonly image2D filtered;

const float PLANE_SIGMA = 0.01;
const int RADIUS = 3;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (!svgf_inside(pixel)) {
        return;
    }
    vec4 h = texelFetch(illumination, pixel, 0);
    vec4 g = texelFetch(geometry, pixel, 0);
    float count = h.a;
    if (g.w <= 0.0 || count <= 0.0) {
        imageStore(filtered, pixel, vec4(h.rgb, 0.0));
        return;
    }
    vec2 m = texelFetch(moments, pixel, 0).xy;
    if (count < 4.0) {
        vec2 gradient = ao_depth_gradient(geometry, pixel, g.w);
        vec2 sum = vec2(0.0);
        float weight = 0.0;
        for (int dy = -RADIUS; dy <= RADIUS; dy++) {
            for (int dx = -RADIUS; dx <= RADIUS; dx++) {
                ivec2 q = pixel + ivec2(dx, dy);
                if (!svgf_inside(q)) {
                    continue;
                }
                vec4 gq = texelFetch(geometry, q, 0);
                if (gq.w <= 0.0 || texelFetch(illumination, q, 0).a <= 0.0) {
                    continue;
                }
                float plane = ao_plane_error(g.w, gradient, vec2(dx, dy), gq.w) / PLANE_SIGMA;
                float w = exp(-plane * plane) * ao_normal_weight(g.xyz, gq.xyz);
                sum += texelFetch(moments, q, 0).xy * w;
                weight += w;
            }
        }
        m = sum / weight;
    }
    float variance = max(m.y - m.x * m.x, 0.0) / count;
    imageStore(filtered, pixel, vec4(h.rgb, variance));
}
