#version 460
// The running mean to display-ready 8-bit sRGB: the Khronos PBR Neutral tone mapper and the
// exact sRGB transfer function, as src/output.rs does on the CPU (tests compare the two within
// 1/255). A pixel with a NaN or infinite channel is written black, as there.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "post_params.glsl"
#include "srgb.glsl"

layout(set = SET_PASS, binding = 0, rgba32f) uniform readonly image2D accumulation;
layout(set = SET_PASS, binding = 1, rgba8) uniform writeonly image2D tonemapped;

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
    if (pixel.x >= int(post.width) || pixel.y >= int(post.height)) {
        return;
    }
    vec3 c = imageLoad(accumulation, pixel).rgb * post.exposure;
    vec4 outc = vec4(0.0, 0.0, 0.0, 1.0);
    if (!any(isnan(c)) && !any(isinf(c))) {
        vec3 t = pbr_neutral(c);
        outc.rgb = vec3(linear_to_srgb(t.r), linear_to_srgb(t.g), linear_to_srgb(t.b));
    }
    imageStore(tonemapped, pixel, outc);
}
