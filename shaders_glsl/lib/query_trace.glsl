// The ray-query backend's trace_closest / trace_visible (the integrator's two ray functions),
// for compute shaders: pathtrace/trace.comp and its ray-logging twin pathtrace/record.comp.
#ifndef VKRT_QUERY_TRACE_GLSL
#define VKRT_QUERY_TRACE_GLSL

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

#endif
