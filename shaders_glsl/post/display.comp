#version 460
// The display pass every chain ends with: linear RGB to display-ready 8-bit sRGB, through the
// Khronos PBR Neutral tone mapper (radiance: the path tracer, SVGF) or with none (values that
// already lie in [0, 1]: AO and the G-buffer views), then the exact sRGB transfer function, as
// src/output does on the CPU (tests compare the two within 1/255). A pixel with a NaN or
// infinite channel is written black. Alpha is opaque.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "bindings.glsl"
#include "srgb.glsl"

#define CURVE_TONEMAP 0u
#define CURVE_NONE 1u

layout(push_constant) uniform DisplayParams {
    uint curve;
    float exposure;
} display_params;

layout(set = SET_PASS, binding = 0, rgba32f) uniform readonly image2D linear_image;
layout(set = SET_PASS, binding = 1, rgba8) uniform writeonly image2D display;

// KhronosGroup/ToneMapping PBR_Neutral; negative input (outside its domain) clamped to 0.
vec3 pbr_neutral(vec3 c) {
    const float START_COMPRESSION = 0.8 - 0.04;
    const float DESATURATION = 0.15;
    c = max(c, vec3(0.0));
    float x = min(c.r, min(c.g, c.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    c -= offset;
    float peak = max(c.r, max(c.g, c.b));
    if (peak < START_COMPRESSION) {
        return c;
    }
    float d = 1.0 - START_COMPRESSION;
    float new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    c *= new_peak / peak;
    float g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    return c + (vec3(new_peak) - c) * g;
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, imageSize(display)))) {
        return;
    }
    vec3 c = imageLoad(linear_image, pixel).rgb;
    vec4 outc = vec4(0.0, 0.0, 0.0, 1.0);
    if (display_params.curve == CURVE_TONEMAP) {
        c *= display_params.exposure;
        if (any(isnan(c)) || any(isinf(c))) {
            imageStore(display, pixel, outc);
            return;
        }
        c = pbr_neutral(c);
    }
    outc.rgb = vec3(linear_to_srgb(c.r), linear_to_srgb(c.g), linear_to_srgb(c.b));
    imageStore(display, pixel, outc);
}
