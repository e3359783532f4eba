// `vkrt bench --raw-rays`: trace each pixel's logged rays (lib/ray_log.glsl) again with nothing
// around them: no hit fetch, no shading, no sampling, every geometry opaque. What that rate is
// on a scene is the device's traversal ceiling for the path tracer's own rays. The including
// shader defines trace_raw (true on a hit) and calls replay_pixel from main.
#ifndef VKRT_RAW_RAYS_GLSL
#define VKRT_RAW_RAYS_GLSL

#define VKRT_REPLAY_RAYS
#include "camera.glsl"
#include "ray_log.glsl"

layout(set = SET_PASS, binding = 0, std430) buffer RawRayStats {
    uint rays_lo; // rays traced: low word
    uint rays_hi; // and high word
    uint hits;    // rays that hit something (keeps the traversal from being optimised away)
} raw_stats;

// Defined by the including shader, with its backend's ray calls.
bool trace_raw(vec3 origin, vec3 direction, float t_max, bool shadow);

void replay_pixel(uvec2 pixel) {
    if (pixel.x >= camera.width || pixel.y >= camera.height) {
        return;
    }
    uint p = pixel.y * camera.width + pixel.x;
    uint capacity = ray_log_capacity();
    uint n = min(ray_counts.counts[p], capacity);
    uint hits = 0u;
    for (uint k = 0u; k < n; ++k) {
        LoggedRay r = ray_log.rays[p * capacity + k];
        if (trace_raw(r.origin_tmax.xyz, r.direction_kind.xyz, r.origin_tmax.w, r.direction_kind.w != 0.0)) {
            hits += 1u;
        }
    }
    uint before = atomicAdd(raw_stats.rays_lo, n);
    if (before + n < before) {
        atomicAdd(raw_stats.rays_hi, 1u);
    }
    atomicAdd(raw_stats.hits, hits);
}

#endif
