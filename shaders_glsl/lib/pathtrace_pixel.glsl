// The per-pixel loop both backends run: `samples_per_dispatch` paths through one pixel, their sum
// and count written to the dispatch's sample image (the render graph's accumulate pass folds it
// into the running mean). The including shader defines trace_closest / trace_visible and calls
// trace_pixel from main with its own launch index.
#ifndef VKRT_PATHTRACE_PIXEL_GLSL
#define VKRT_PATHTRACE_PIXEL_GLSL

#include "pathtrace.glsl"

void trace_pixel(uvec2 pixel) {
    if (pixel.x >= camera.width || pixel.y >= camera.height) {
        return;
    }
    uint pixel_index = pixel.y * camera.width + pixel.x;
    ray_log_begin(pixel_index);
    vec3 sum = vec3(0.0);
    uint accepted = 0u;
    uint invalid = 0u;
    uint rays = 0u;
    for (uint i = 0u; i < params.samples_per_dispatch; ++i) {
        Sampler smp = sampler_init(pixel_index, params.sample_index + i, params.seed, params.sampler_kind);
        vec3 origin, direction;
        camera_ray(vec2(pixel), sampler_camera(smp), origin, direction);
        PathResult path = trace_path(origin, direction, smp);
        rays += path.rays;
        vec3 c = path.radiance;
        if (any(isnan(c)) || any(isinf(c))) {
            invalid += 1u;
            continue;
        }
        if (params.clamp_radiance > 0.0) {
            float m = max_component(c);
            if (m > params.clamp_radiance) {
                c *= params.clamp_radiance / m;
            }
        }
        sum += c;
        accepted += 1u;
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
}

#endif
