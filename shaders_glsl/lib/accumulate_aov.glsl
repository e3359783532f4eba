// The body of post/accumulate_aov.comp and post/accumulate_aov_adaptive.comp (VKRT_ADAPTIVE).
#ifndef VKRT_ACCUMULATE_AOV_GLSL
#define VKRT_ACCUMULATE_AOV_GLSL

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "accumulate.glsl"
#include "post_params.glsl"

layout(set = SET_PASS, binding = 0, rgba32f) uniform readonly image2D samples;
layout(set = SET_PASS, binding = 1, rgba32f) uniform image2D accumulation;
layout(set = SET_PASS, binding = 2, rgba32f) uniform readonly image2D aov_albedo_depth;
layout(set = SET_PASS, binding = 3, rgba32f) uniform readonly image2D aov_normal_hits;
layout(set = SET_PASS, binding = 4, rgba32f) uniform readonly image2D aov_position;
layout(set = SET_PASS, binding = 5, rgba32f) uniform readonly image2D aov_moments;
layout(set = SET_PASS, binding = 6, rgba32f) uniform image2D albedo_depth_mean; // albedo mean, depth mean
layout(set = SET_PASS, binding = 7, rgba32f) uniform image2D normal_mean_hits;  // normal mean, hits so far
layout(set = SET_PASS, binding = 8, rgba32f) uniform image2D position_mean;
layout(set = SET_PASS, binding = 9, rgba32f) uniform image2D moments;           // sum of squared deviations
#ifdef VKRT_ADAPTIVE
// Adaptive sampling's halves before this dispatch's fold (post/adaptive.comp runs after this
// pass, and writes the picture into `accumulation`, which is then not the mean of its samples).
// Only read, but declared read-write: the graph gives a pure reader the frame's last value.
layout(set = SET_PASS, binding = 10, rgba32f) uniform image2D half_a;
layout(set = SET_PASS, binding = 11, rgba32f) uniform image2D half_b;
#endif

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(post.width) || pixel.y >= int(post.height)) {
        return;
    }
    vec4 s = imageLoad(samples, pixel);
    if (s.w <= 0.0) {
        return;
    }
    vec3 sum = s.rgb;
    float accepted = s.w;
    vec4 acc = imageLoad(accumulation, pixel);
#ifdef VKRT_ADAPTIVE
    // The mean of every sample so far, which Chan's update below needs; the adaptive fold
    // writes the beauty.
    vec4 ha = imageLoad(half_a, pixel);
    vec4 hb = imageLoad(half_b, pixel);
    acc.rgb = acc.w > 0.0 ? (ha.rgb * ha.w + hb.rgb * hb.w) / acc.w : vec3(0.0);
    float n = acc.w + accepted;
#else
    float n = acc.w + accepted;
    vec3 mean = fold_mean(acc.rgb, sum, accepted, n);
    imageStore(accumulation, pixel, vec4(mean, n));
#endif

    vec4 ad = imageLoad(albedo_depth_mean, pixel);
    vec4 nh = imageLoad(normal_mean_hits, pixel);
    vec4 pm = imageLoad(position_mean, pixel);
    vec4 new_ad = imageLoad(aov_albedo_depth, pixel);
    vec4 new_nh = imageLoad(aov_normal_hits, pixel);
    ad.rgb = fold_mean(ad.rgb, new_ad.rgb, accepted, n);
    nh.rgb = fold_mean(nh.rgb, new_nh.rgb, accepted, n);
    if (new_nh.w > 0.0) {
        float hits = nh.w + new_nh.w;
        ad.w = fold_mean(ad.w, new_ad.w, new_nh.w, hits);
        pm.rgb = fold_mean(pm.rgb, imageLoad(aov_position, pixel).rgb, new_nh.w, hits);
        nh.w = hits;
    }
    imageStore(albedo_depth_mean, pixel, ad);
    imageStore(normal_mean_hits, pixel, nh);
    imageStore(position_mean, pixel, pm);

    vec3 delta = sum / accepted - acc.rgb;
    vec3 m2 = imageLoad(moments, pixel).rgb + imageLoad(aov_moments, pixel).rgb + delta * delta * (acc.w * accepted / n);
    imageStore(moments, pixel, vec4(m2, 0.0));
}

#endif
