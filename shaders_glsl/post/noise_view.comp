#version 460
// The viewer's false-colour view of the path tracer's noise: per pixel, the relative standard
// error of the running mean, from the AOVs' Welford sum of squared deviations
// (post/accumulate_aov.comp), on a log scale from 0.1% (dark blue) to 100% (red); magenta where
// fewer than two samples leave it unknown. src/render/techniques/noise_view.rs is its CPU twin
// (tests compare the two within 1/255).
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "bindings.glsl"

layout(set = SET_PASS, binding = 0, rgba32f) uniform readonly image2D accumulation; // mean, n
layout(set = SET_PASS, binding = 1, rgba32f) uniform readonly image2D moments;      // M2 per channel
layout(set = SET_PASS, binding = 2, rgba8) uniform writeonly image2D display;

// Display-referred colours (stored as they are, no sRGB curve) at t = 0, 1/4, 1/2, 3/4, 1.
const vec3 RAMP[5] = vec3[5](
    vec3(0.05, 0.05, 0.35),
    vec3(0.10, 0.45, 0.85),
    vec3(0.20, 0.80, 0.30),
    vec3(0.95, 0.85, 0.10),
    vec3(0.90, 0.10, 0.05));

vec3 ramp(float t) {
    float x = clamp(t, 0.0, 1.0) * 4.0;
    int i = min(int(floor(x)), 3);
    return mix(RAMP[i], RAMP[i + 1], x - float(i));
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, imageSize(display)))) {
        return;
    }
    vec4 acc = imageLoad(accumulation, pixel);
    vec3 m2 = imageLoad(moments, pixel).rgb;
    float n = acc.a;
    vec3 c = vec3(1.0, 0.0, 1.0);
    if (n >= 2.0) {
        // The variance of the mean, M2 / (n - 1) / n, averaged over the channels.
        float variance = (m2.r + m2.g + m2.b) / (3.0 * (n - 1.0) * n);
        float mean = max((acc.r + acc.g + acc.b) / 3.0, 1e-6);
        float relative = sqrt(max(variance, 0.0)) / mean;
        // log10 over [-3, 0]: 0.1% .. 100%.
        c = ramp((log2(max(relative, 1e-6)) * 0.30103 + 3.0) / 3.0);
    }
    imageStore(display, pixel, vec4(c, 1.0));
}
