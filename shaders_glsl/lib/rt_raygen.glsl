// The raygen side of the ray-tracing-pipeline backend: trace_closest / trace_visible through
// traceRayEXT, then the shared integrator and the per-pixel loop. Included by
// pathtrace/trace.rgen (and by test variants that define VKRT_PLANTED_* first).
#ifndef VKRT_RT_RAYGEN_GLSL
#define VKRT_RT_RAYGEN_GLSL

#include "rt_payload.glsl"
#include "surface.glsl"

layout(location = PAYLOAD_HIT) rayPayloadEXT HitPayload hit_payload;
layout(location = PAYLOAD_SHADOW) rayPayloadEXT uint shadow_payload;

// One hit group serves every geometry of every instance, so the SBT record stride is 0: with 1,
// geometry k of a multi-primitive mesh would select hit record k, past the end of the table
// (lavapipe then found no hit shader: the second primitive of a mesh went missing).
const uint SBT_OFFSET = 0u;
const uint SBT_STRIDE = 0u;

Hit trace_closest(vec3 origin, vec3 direction, float t_max) {
    traceRayEXT(tlas, gl_RayFlagsNoneEXT, 0xFF, SBT_OFFSET, SBT_STRIDE, MISS_PRIMARY, origin, 0.0, direction, t_max, PAYLOAD_HIT);
    Hit hit;
    hit.valid = hit_payload.valid != 0u;
    hit.t = hit_payload.t;
    hit.instance = hit_payload.instance;
    hit.geometry = hit_payload.geometry;
    hit.primitive = hit_payload.primitive;
    hit.bary = hit_payload.bary;
    hit.object_to_world = hit_payload.object_to_world;
    hit.world_to_object = hit_payload.world_to_object;
    return hit;
}

bool trace_visible(vec3 origin, vec3 direction, float t_max) {
    shadow_payload = 0u;
    traceRayEXT(tlas, gl_RayFlagsTerminateOnFirstHitEXT | gl_RayFlagsSkipClosestHitShaderEXT, 0xFF, SBT_OFFSET, SBT_STRIDE,
                MISS_SHADOW, origin, 0.0, direction, t_max, PAYLOAD_SHADOW);
    return shadow_payload != 0u;
}

#include "pathtrace.glsl"

void main() {
    uvec2 pixel = gl_LaunchIDEXT.xy;
    if (pixel.x >= camera.width || pixel.y >= camera.height) {
        return;
    }
    uint pixel_index = pixel.y * camera.width + pixel.x;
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
    uint before = atomicAdd(stats.rays_lo, rays);
    if (before + rays < before) {
        atomicAdd(stats.rays_hi, 1u);
    }
    if (invalid > 0u) {
        atomicAdd(stats.invalid_samples, invalid);
    }
    // The render graph's accumulate pass folds this dispatch into the running mean.
    imageStore(samples, ivec2(pixel), vec4(sum, float(accepted)));
}

#endif
