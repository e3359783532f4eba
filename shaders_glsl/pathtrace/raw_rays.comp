#version 460
// The traversal ceiling with ray queries: the path tracer's logged rays traced again, bare
// (lib/raw_rays.glsl).
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in; // lib/launch.glsl assumes 8x8

#include "launch.glsl"
#include "raw_rays.glsl"
#include "scene.glsl"

bool trace_raw(vec3 origin, vec3 direction, float t_max, bool shadow) {
    uint flags = gl_RayFlagsOpaqueEXT | (shadow ? gl_RayFlagsTerminateOnFirstHitEXT : 0u);
    rayQueryEXT rq;
    rayQueryInitializeEXT(rq, tlas, flags, 0xFF, origin, 0.0, direction, t_max);
    while (rayQueryProceedEXT(rq)) {
    }
    return rayQueryGetIntersectionTypeEXT(rq, true) != gl_RayQueryCommittedIntersectionNoneEXT;
}

void main() {
    replay_pixel(launch_pixel());
}
