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

#include "pathtrace_pixel.glsl"

void main() {
    trace_pixel(gl_LaunchIDEXT.xy);
}

#endif
