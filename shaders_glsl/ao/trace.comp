#version 460
// AO rays by ray query: the surface point of each traced AO pixel is rebuilt from its view depth
// along the same jittered camera ray the rasterizer sampled, pushed off the surface, and
// `ao_rays` cosine-weighted rays about the normal test visibility within `ao_radius` (unlimited
// when <= 0). The fraction unoccluded, an unbiased estimate of AO, goes to `raw`. With
// interleaving the dispatch covers one pixel of each 2x2 block, the one `ao_traced` names; the
// other pixels of `raw` are left as they were and no pass reads them this frame.
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "scene.glsl"
#include "ao_view.glsl"
#include "ao_noise.glsl"
#include "material.glsl"
#include "sampling.glsl"
#include "ray_offset.glsl"

layout(set = SET_PASS, binding = 0) uniform sampler2D ao_geometry;
layout(set = SET_PASS, binding = 1) uniform sampler2D blue_noise;
layout(set = SET_PASS, binding = 2, r16f) uniform writeonly image2D raw;

// Transmissive surfaces (KHR_materials_transmission) let ambient light through: an AO ray passes
// one with probability its transmission factor (built non-opaque, they yield candidates). Every
// other surface occludes, alpha cutouts included, as before.
bool ao_occludes(uint row, uint primitive, vec3 origin, vec3 direction) {
    float transmission = materials[geometries[row].material].transmission_sigma_a.x;
    return transmission <= 0.0 || coverage_hash(origin, direction, row, primitive) >= transmission;
}

bool visible(vec3 origin, vec3 direction, float t_max) {
    rayQueryEXT rq;
    rayQueryInitializeEXT(rq, tlas, gl_RayFlagsTerminateOnFirstHitEXT, 0xFF, origin, 0.0, direction, t_max);
    while (rayQueryProceedEXT(rq)) {
        if (rayQueryGetIntersectionTypeEXT(rq, false) == gl_RayQueryCandidateIntersectionTriangleEXT) {
            uint row = uint(rayQueryGetIntersectionInstanceCustomIndexEXT(rq, false)) +
                       uint(rayQueryGetIntersectionGeometryIndexEXT(rq, false));
            uint primitive = uint(rayQueryGetIntersectionPrimitiveIndexEXT(rq, false));
            if (ao_occludes(row, primitive, origin, direction)) {
                rayQueryConfirmIntersectionEXT(rq);
            }
        }
    }
    return rayQueryGetIntersectionTypeEXT(rq, true) == gl_RayQueryCommittedIntersectionNoneEXT;
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (ao_view.interleave != 0u) {
        pixel = pixel * 2 + ao_interleave_offset(ao_view.frame_index);
    }
    if (!ao_inside(pixel)) {
        return;
    }
    vec4 geometry = texelFetch(ao_geometry, pixel, 0);
    float z = geometry.w;
    float ao = 1.0;
    // Depth 0 is the far plane at infinity: nothing there occludes anything.
    if (z > 0.0 && frame.geometry_count > 0u) {
        vec3 p = ao_world_position(vec2(ao_source_pixel(pixel)), ao_view.jitter, z,
                                   camera.world_from_camera);
        vec3 n = normalize(geometry.xyz);
        float t = length(p - camera.world_from_camera[3].xyz);
        // The rebuilt point is off the true surface by the depth's rounding: a few ulps of the
        // view distance. Push it off by a margin proportional to the distance, then by ulps.
        p = offset_ray(p + n * (4e-6 * t), n);
        float t_max = ao_view.ao_radius > 0.0 ? ao_view.ao_radius : 1e30;
        uint index = uint(pixel.y) * uint(ao_size().x) + uint(pixel.x);
        Rng rng = rng_init(index, ao_view.frame_index, ao_view.ao_seed);
        uint open = 0u;
        for (uint i = 0u; i < ao_view.ao_rays; i++) {
            vec3 w = to_world(sample_cosine_hemisphere(ao_random(blue_noise, pixel, i, rng)), n);
            if (visible(p, w, t_max)) {
                open++;
            }
        }
        ao = float(open) / float(max(ao_view.ao_rays, 1u));
    }
    imageStore(raw, pixel, vec4(ao));
}
