#ifndef VKRT_PATHTRACE_PARAMS_GLSL
#define VKRT_PATHTRACE_PARAMS_GLSL

#include "bindings.glsl"

layout(push_constant, std430) uniform PathTraceParams {
    uint sample_index;       // index of this dispatch's first sample per pixel
    uint samples_per_dispatch;
    uint seed;
    uint max_depth;          // bounces: 0 = emission only, 1 = direct light, ...
    float clamp_radiance;    // firefly clamp on a sample's max component; 0 = off
    uint vndf_variant;       // VNDF_HEITZ or VNDF_CAPS (bsdf.glsl)
    uint sampler_kind;       // SAMPLER_INDEPENDENT or SAMPLER_SOBOL (sampler.glsl)
    uint light_sampler;      // LIGHT_SAMPLER_BVH, _POWER or _UNIFORM (lights.glsl)
} params;

// Per-pass counters, reset before each submission and read back after it.
layout(set = SET_PASS, binding = 0, std430) buffer PathTraceStats {
    uint rays_lo;         // every ray traced (camera, bounce, shadow): low word
    uint rays_hi;         // and high word, carried when rays_lo wraps
    uint invalid_samples; // NaN or Inf samples, never accumulated
    uint active_pixels;   // pixels that traced (adaptive sampling's not yet converged; else 0)
} stats;

// This dispatch's samples: rgb = sum of accepted radiance, a = number accepted. The render
// graph's accumulate pass (post/accumulate.comp) folds them into the running mean.
layout(set = SET_VIEW, binding = 1, rgba32f) uniform writeonly image2D samples;

#endif
