#version 460
// Progressive path tracing with ray queries: each invocation traces `samples_per_dispatch` paths
// through its pixel and writes their sum and count; post/accumulate.comp folds them into the
// running mean (a separate render-graph pass, so the sample image is a transient).
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "material.glsl"
#include "surface.glsl"

// Alpha-masked geometry is built non-opaque: every candidate it yields is tested here, with the
// same coverage function as the pipeline backend's any-hit shader.
void resolve_candidates(rayQueryEXT rq, vec3 origin, vec3 direction) {
    while (rayQueryProceedEXT(rq)) {
        if (rayQueryGetIntersectionTypeEXT(rq, false) == gl_RayQueryCandidateIntersectionTriangleEXT) {
            uint row = uint(rayQueryGetIntersectionInstanceCustomIndexEXT(rq, false)) +
                       uint(rayQueryGetIntersectionGeometryIndexEXT(rq, false));
            uint primitive = uint(rayQueryGetIntersectionPrimitiveIndexEXT(rq, false));
            vec2 bary = rayQueryGetIntersectionBarycentricsEXT(rq, false);
            if (alpha_covers(row, primitive, bary, coverage_hash(origin, direction, row, primitive))) {
                rayQueryConfirmIntersectionEXT(rq);
            }
        }
    }
}

Hit trace_closest(vec3 origin, vec3 direction, float t_max) {
    rayQueryEXT rq;
    rayQueryInitializeEXT(rq, tlas, gl_RayFlagsNoneEXT, 0xFF, origin, 0.0, direction, t_max);
    resolve_candidates(rq, origin, direction);
    Hit hit;
    hit.valid = rayQueryGetIntersectionTypeEXT(rq, true) == gl_RayQueryCommittedIntersectionTriangleEXT;
    if (hit.valid) {
        hit.t = rayQueryGetIntersectionTEXT(rq, true);
        hit.instance = uint(rayQueryGetIntersectionInstanceCustomIndexEXT(rq, true));
        hit.geometry = uint(rayQueryGetIntersectionGeometryIndexEXT(rq, true));
        hit.primitive = uint(rayQueryGetIntersectionPrimitiveIndexEXT(rq, true));
        hit.bary = rayQueryGetIntersectionBarycentricsEXT(rq, true);
        hit.object_to_world = rayQueryGetIntersectionObjectToWorldEXT(rq, true);
        hit.world_to_object = rayQueryGetIntersectionWorldToObjectEXT(rq, true);
    }
    return hit;
}

bool trace_visible(vec3 origin, vec3 direction, float t_max) {
    rayQueryEXT rq;
    rayQueryInitializeEXT(rq, tlas, gl_RayFlagsTerminateOnFirstHitEXT, 0xFF, origin, 0.0, direction, t_max);
    resolve_candidates(rq, origin, direction);
    return rayQueryGetIntersectionTypeEXT(rq, true) == gl_RayQueryCommittedIntersectionNoneEXT;
}

#include "pathtrace.glsl"

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy;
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
    imageStore(samples, ivec2(pixel), vec4(sum, float(accepted)));
}
