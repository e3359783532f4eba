#version 460
// One iteration of SVGF's variance-guided A-Trous filter on the demodulated illumination: the AO
// filter's 3x3 kernel and geometric weights (ao/atrous.comp: taps `step` pixels apart, weighted
// by closeness to the centre's tangent plane and by normal agreement, the radius shrinking once
// the history is longer than `atrous_full_count`), times the paper's luminance weight
// exp(-|l_p - l_q| / (phi_luminance * sigma_p)), sigma_p the standard deviation of the centre's
// luminance after a 3x3 Gaussian blur of the variance. The variance is filtered with the squared
// weights, so each iteration's edge-stopping follows the noise that is left.
// Input and output: illumination (rgb) and variance (a).
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "svgf_view.glsl"
#include "ao_surface.glsl"
#include "colour.glsl"

layout(push_constant) uniform SvgfAtrousParams {
    int step;
} atrous;

layout(set = SET_PASS, binding = 0) uniform sampler2D source;
layout(set = SET_PASS, binding = 1) uniform sampler2D illumination; // the history length in a
layout(set = SET_PASS, binding = 2) uniform sampler2D geometry;
layout(set = SET_PASS, binding = 3, rgba32f) uniform writeonly image2D filtered;

const float KERNEL[2] = float[2](1.0 / 2.0, 1.0 / 4.0);
const float GAUSSIAN[2] = float[2](1.0 / 2.0, 1.0 / 4.0);
const float PLANE_SIGMA = 0.01;

float blurred_variance(ivec2 pixel) {
    float sum = 0.0;
    float weight = 0.0;
    for (int dy = -1; dy <= 1; dy++) {
        for (int dx = -1; dx <= 1; dx++) {
            ivec2 q = pixel + ivec2(dx, dy);
            if (svgf_inside(q)) {
                float w = GAUSSIAN[abs(dx)] * GAUSSIAN[abs(dy)];
                sum += texelFetch(source, q, 0).a * w;
                weight += w;
            }
        }
    }
    return sum / weight;
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (!svgf_inside(pixel)) {
        return;
    }
    vec4 centre = texelFetch(source, pixel, 0);
    vec4 g = texelFetch(geometry, pixel, 0);
    float z = g.w;
    float count = texelFetch(illumination, pixel, 0).a;
    float spacing = float(atrous.step) * min(1.0, svgf.atrous_full_count / max(count, 1.0));
    if (z <= 0.0 || spacing < 1.0) {
        imageStore(filtered, pixel, centre);
        return;
    }
    vec2 gradient = ao_depth_gradient(geometry, pixel, z);
    float sigma = svgf.phi_luminance * sqrt(blurred_variance(pixel)) + 1e-6;
    float y = luminance(centre.rgb);
    vec3 sum = vec3(0.0);
    float variance = 0.0;
    float weight = 0.0;
    for (int dy = -1; dy <= 1; dy++) {
        for (int dx = -1; dx <= 1; dx++) {
            vec2 offset = floor(vec2(dx, dy) * spacing + 0.5);
            ivec2 q = pixel + ivec2(offset);
            if (!svgf_inside(q)) {
                continue;
            }
            vec4 s = texelFetch(source, q, 0);
            vec4 gq = texelFetch(geometry, q, 0);
            if (gq.w <= 0.0 || texelFetch(illumination, q, 0).a <= 0.0) {
                continue;
            }
            float plane = ao_plane_error(z, gradient, offset, gq.w) / PLANE_SIGMA;
            float w = KERNEL[abs(dx)] * KERNEL[abs(dy)] * exp(-plane * plane) *
                      ao_normal_weight(g.xyz, gq.xyz) * exp(-abs(y - luminance(s.rgb)) / sigma);
            sum += s.rgb * w;
            variance += s.a * w * w;
            weight += w;
        }
    }
    // The centre tap always counts (weight 1/4 and no edge), unless the centre has no history.
    if (weight <= 0.0) {
        imageStore(filtered, pixel, centre);
        return;
    }
    imageStore(filtered, pixel, vec4(sum / weight, variance / (weight * weight)));
}
