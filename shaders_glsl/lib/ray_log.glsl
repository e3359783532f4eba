// The ray log: with VKRT_RECORD_RAYS defined, the integrator writes every ray it traces (origin,
// direction, extent, and whether it is a shadow ray) into a per-pixel list, in the order traced;
// pathtrace/raw_rays.* traces the same list again with nothing around it: the traversal ceiling
// of `vkrt bench --raw-rays`. Without the define every hook is empty and costs nothing.
#ifndef VKRT_RAY_LOG_GLSL
#define VKRT_RAY_LOG_GLSL

#include "bindings.glsl"
#include "camera.glsl"

const uint RAY_CLOSEST = 0u;
const uint RAY_SHADOW = 1u;

struct LoggedRay {
    vec4 origin_tmax;    // xyz origin, w t_max
    vec4 direction_kind; // xyz direction, w RAY_CLOSEST or RAY_SHADOW as a float
};

#if defined(VKRT_RECORD_RAYS) || defined(VKRT_REPLAY_RAYS)
#ifdef VKRT_RECORD_RAYS
#define RAY_LOG_ACCESS writeonly
#else
#define RAY_LOG_ACCESS readonly
#endif

// Pixel p's rays are rays[p * capacity ..][.. counts[p]], where the host sizes the log for
// `capacity` rays per pixel; a pixel's rays past that are counted but not kept (the bench
// reports the share replayed).
layout(set = SET_PASS, binding = 1, std430) RAY_LOG_ACCESS buffer RayLog {
    LoggedRay rays[];
} ray_log;
layout(set = SET_PASS, binding = 2, std430) RAY_LOG_ACCESS buffer RayCounts {
    uint counts[];
} ray_counts;

uint ray_log_capacity() {
    return uint(ray_log.rays.length()) / (camera.width * camera.height);
}
#endif

#ifdef VKRT_RECORD_RAYS
uint ray_log_pixel;
uint ray_log_count;

void ray_log_begin(uint pixel) {
    ray_log_pixel = pixel;
    ray_log_count = 0u;
}

void log_ray(vec3 origin, vec3 direction, float t_max, uint kind) {
    uint capacity = ray_log_capacity();
    if (ray_log_count < capacity) {
        ray_log.rays[ray_log_pixel * capacity + ray_log_count] =
            LoggedRay(vec4(origin, t_max), vec4(direction, float(kind)));
    }
    ray_log_count += 1u;
}

void ray_log_end() {
    ray_counts.counts[ray_log_pixel] = ray_log_count;
}
#else
void ray_log_begin(uint pixel) {}
void log_ray(vec3 origin, vec3 direction, float t_max, uint kind) {}
void ray_log_end() {}
#endif

#endif
