#version 460
// Filters off: the running mean of every traced sample of a still camera (r = g = b = mean,
// a = samples), unbiased, in float32. Untraced pixels keep what they had.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "ao_view.glsl"

layout(set = SET_PASS, binding = 0) uniform sampler2D raw;
layout(set = SET_PASS, binding = 1, rgba32f) uniform image2D accumulation;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (!ao_inside(pixel) || !ao_traced(pixel)) {
        return;
    }
    float ao = texelFetch(raw, pixel, 0).r;
    vec4 acc = imageLoad(accumulation, pixel);
    float count = acc.a + 1.0;
    float mean = acc.r + (ao - acc.r) / count;
    imageStore(accumulation, pixel, vec4(mean, mean, mean, count));
}
