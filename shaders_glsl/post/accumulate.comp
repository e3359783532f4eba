#version 460
// Folds one dispatch's samples (rgb = sum, a = count, from pathtrace/trace.comp) into the
// running mean (rgb = mean, a = samples so far). The arithmetic is exactly the one trace.comp
// did in place before the render graph, in the same order, so images stay bit-identical.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "accumulate.glsl"
#include "post_params.glsl"

layout(set = SET_PASS, binding = 0, rgba32f) uniform readonly image2D samples;
layout(set = SET_PASS, binding = 1, rgba32f) uniform image2D accumulation;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(post.width) || pixel.y >= int(post.height)) {
        return;
    }
    vec4 s = imageLoad(samples, pixel);
    if (s.w > 0.0) {
        vec3 sum = s.rgb;
        float accepted = s.w;
        vec4 acc = imageLoad(accumulation, pixel);
        float n = acc.w + accepted;
        vec3 mean = fold_mean(acc.rgb, sum, accepted, n);
        imageStore(accumulation, pixel, vec4(mean, n));
    }
}
