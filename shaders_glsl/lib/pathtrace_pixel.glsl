// The per-pixel loop both backends run: `samples_per_dispatch` paths through one pixel, their sum
// and count written to the dispatch's sample image (the render graph's accumulate pass folds it
// into the running mean). The including shader defines trace_closest / trace_visible and calls
// trace_pixel from main with its own launch index.
#ifndef VKRT_PATHTRACE_PIXEL_GLSL
#define VKRT_PATHTRACE_PIXEL_GLSL

#include "pathtrace.glsl"

#ifdef VKRT_AOV
// This dispatch's AOV sums over its accepted samples (lib/path_aov.glsl says what each holds);
// post/accumulate_aov.comp folds them into the running means beside the beauty's.
layout(set = SET_VIEW, binding = 2, rgba32f) uniform writeonly image2D aov_albedo_depth; // albedo sum, depth sum over hits
layout(set = SET_VIEW, binding = 3, rgba32f) uniform writeonly image2D aov_normal_hits;  // normal sum, camera-ray hits
layout(set = SET_VIEW, binding = 4, rgba32f) uniform writeonly image2D aov_position;     // position sum, hits that are mostly emission
layout(set = SET_VIEW, binding = 5, rgba32f) uniform writeonly image2D aov_moments;      // sum of squared deviations (Welford)
#endif

#ifdef VKRT_ADAPTIVE
// Adaptive sampling (lib/adaptive_fold.glsl says the rule): the sample indices in aligned blocks of
// 2^ADAPTIVE_BLOCK_LOG2 alternate between half A and half B (an aligned power-of-two block of
// Owen-scrambled Sobol points is itself stratified, even and odd indices are not), and a pixel
// whose halves have both converged takes no more.
// This dispatch's half-B sums beside the total, and both halves' sums of squared luminance. The flags are only read, but
// declared read-write: the render graph gives a pure reader the frame's last value, and this
// dispatch must see the state before its own fold (a modifier is ordered among the folds).
layout(set = SET_PASS, binding = 1, rgba32f) uniform image2D adaptive_moments; // z, w: A, B converged
layout(set = SET_PASS, binding = 2, rgba32f) uniform writeonly image2D samples_b;       // half B: rgb sum, accepted
layout(set = SET_PASS, binding = 3, rgba32f) uniform writeonly image2D samples_sq;      // x, y: sum of luminance^2 of A, B
const uint ADAPTIVE_BLOCK_LOG2 = 2u;
#endif

void trace_pixel(uvec2 pixel) {
    if (pixel.x >= camera.width || pixel.y >= camera.height) {
        return;
    }
#ifdef VKRT_ADAPTIVE
    vec4 converged = imageLoad(adaptive_moments, ivec2(pixel));
    if (converged.z > 0.5 && converged.w > 0.5) {
        // Nothing traced: the fold passes skip a pixel whose count is 0.
        imageStore(samples, ivec2(pixel), vec4(0.0));
        imageStore(samples_b, ivec2(pixel), vec4(0.0));
        imageStore(samples_sq, ivec2(pixel), vec4(0.0));
#ifdef VKRT_AOV
        imageStore(aov_albedo_depth, ivec2(pixel), vec4(0.0));
        imageStore(aov_normal_hits, ivec2(pixel), vec4(0.0));
        imageStore(aov_position, ivec2(pixel), vec4(0.0));
        imageStore(aov_moments, ivec2(pixel), vec4(0.0));
#endif
        return;
    }
    atomicAdd(stats.active_pixels, 1u);
    vec3 sum_b = vec3(0.0);
    float accepted_b = 0.0;
    vec2 sum_sq = vec2(0.0);
#endif
    uint pixel_index = pixel.y * camera.width + pixel.x;
    ray_log_begin(pixel_index);
    vec3 sum = vec3(0.0);
    uint accepted = 0u;
    uint invalid = 0u;
    uint rays = 0u;
#ifdef VKRT_AOV
    vec3 albedo = vec3(0.0), normal = vec3(0.0), position = vec3(0.0);
    float depth = 0.0, hits = 0.0, emitters = 0.0;
    vec3 welford_mean = vec3(0.0), welford_m2 = vec3(0.0);
#endif
    // Path regeneration (Novak, Havran and Dachsbacher 2010, "Path Regeneration for Interactive
    // Path Tracing"): the loop's unit is one vertex, and an invocation whose path ends starts its
    // next sample at once. The device runs invocations in lock-step groups (SIMD lanes on
    // lavapipe, warps on a GPU), and a loop of whole paths would keep every lane waiting for the
    // group's longest path each sample; this one waits once, for the longest sum. Each sample's
    // arithmetic is the same either way. (On lavapipe it gains nothing at one sample per
    // dispatch, the default, and keeps more samples per dispatch from losing: README.)
    uint i = 0u;
    Sampler smp;
    PathState path;
#ifdef VKRT_ADAPTIVE
    uint half_id;
#endif
    bool start = true;
    while (i < params.samples_per_dispatch) {
        if (start) {
#ifdef VKRT_ADAPTIVE
            // Each half is a sequence of its own, indices 0, 1, 2, ... within it under a scramble of
            // its own: the cross-fitting needs the halves independent, and one Owen scramble shared
            // by both would make B's points fill the strata A's left empty (B's stopping would then
            // depend on A's samples).
            uint global = params.sample_index + i;
            half_id = (global >> ADAPTIVE_BLOCK_LOG2) & 1u;
            uint block_mask = (1u << ADAPTIVE_BLOCK_LOG2) - 1u;
            uint half_index = ((global >> (ADAPTIVE_BLOCK_LOG2 + 1u)) << ADAPTIVE_BLOCK_LOG2) | (global & block_mask);
            smp = sampler_init(pixel_index, half_index, params.seed ^ (half_id * 0x9e3779b9u), params.sampler_kind);
#else
            smp = sampler_init(pixel_index, params.sample_index + i, params.seed, params.sampler_kind);
#endif
            vec3 origin, direction;
            camera_ray(vec2(pixel), sampler_camera(smp), origin, direction);
            AOV_BEGIN();
            path = path_start(origin, direction);
            start = false;
        }
        if (path_step(path, smp)) {
            continue;
        }
        rays += path.rays;
        vec3 c = path.radiance;
        if (any(isnan(c)) || any(isinf(c))) {
            invalid += 1u;
        } else {
            if (params.clamp_radiance > 0.0) {
                float m = max_component(c);
                if (m > params.clamp_radiance) {
                    c *= params.clamp_radiance / m;
                }
            }
            sum += c;
            accepted += 1u;
#ifdef VKRT_ADAPTIVE
            float l = luminance(c);
            if (half_id != 0u) {
                sum_b += c;
                accepted_b += 1.0;
                sum_sq.y += l * l;
            } else {
                sum_sq.x += l * l;
            }
#endif
#ifdef VKRT_AOV
            albedo += path_aov.albedo;
            normal += path_aov.normal;
            if (path_aov.hit) {
                depth += path_aov.depth;
                position += path_aov.position;
                hits += 1.0;
                // A sample whose radiance is mostly the hit's own emission (a light, not an
                // emissive texture's black texels) counts as seeing an emitter.
                emitters += path_aov.emitted > 0.0 && path_aov.emitted >= 0.5 * luminance(c) ? 1.0 : 0.0;
            }
            vec3 delta = c - welford_mean;
            welford_mean += delta / float(accepted);
            welford_m2 += delta * (c - welford_mean);
#endif
        }
        i += 1u;
        start = true;
    }
    ray_log_end();
    uint before = atomicAdd(stats.rays_lo, rays);
    if (before + rays < before) {
        atomicAdd(stats.rays_hi, 1u);
    }
    if (invalid > 0u) {
        atomicAdd(stats.invalid_samples, invalid);
    }
    imageStore(samples, ivec2(pixel), vec4(sum, float(accepted)));
#ifdef VKRT_ADAPTIVE
    imageStore(samples_b, ivec2(pixel), vec4(sum_b, accepted_b));
    imageStore(samples_sq, ivec2(pixel), vec4(sum_sq, 0.0, 0.0));
#endif
#ifdef VKRT_AOV
    imageStore(aov_albedo_depth, ivec2(pixel), vec4(albedo, depth));
    imageStore(aov_normal_hits, ivec2(pixel), vec4(normal, hits));
    imageStore(aov_position, ivec2(pixel), vec4(position, emitters));
    imageStore(aov_moments, ivec2(pixel), vec4(welford_m2, 0.0));
#endif
}

#endif
