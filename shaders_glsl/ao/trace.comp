#version 460
// AO rays by ray query: the surface point of each pixel is rebuilt from the G-buffer's depth
// along the same jittered camera ray the rasterizer sampled, pushed off the surface, and
// `ao_rays` cosine-weighted rays about the normal test visibility within `ao_radius` (unlimited
// when <= 0). The fraction unoccluded is an unbiased estimate of AO; it is folded into the
// running mean (r = mean, a = frames so far).
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "scene.glsl"
#include "ao_view.glsl"
#include "rng.glsl"
#include "sampling.glsl"
#include "ray_offset.glsl"

layout(set = SET_PASS, binding = 0) uniform sampler2D depth;
layout(set = SET_PASS, binding = 1) uniform sampler2D normals;
layout(set = SET_PASS, binding = 2, rgba32f) uniform image2D accumulation;

bool visible(vec3 origin, vec3 direction, float t_max) {
    rayQueryEXT rq;
    rayQueryInitializeEXT(rq, tlas, gl_RayFlagsTerminateOnFirstHitEXT | gl_RayFlagsOpaqueEXT,
                          0xFF, origin, 0.0, direction, t_max);
    while (rayQueryProceedEXT(rq)) {
    }
    return rayQueryGetIntersectionTypeEXT(rq, true) == gl_RayQueryCommittedIntersectionNoneEXT;
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(camera.width) || pixel.y >= int(camera.height)) {
        return;
    }
    float d = texelFetch(depth, pixel, 0).r;
    float ao = 1.0;
    // Depth 0 is the far plane at infinity: nothing there occludes anything.
    if (d > 0.0 && frame.geometry_count > 0u) {
        vec3 origin, direction;
        camera_ray(vec2(pixel), ao_view.jitter, origin, direction);
        vec3 forward = -normalize(camera.world_from_camera[2].xyz);
        float distance_z = ao_view.near_plane / d;
        float t = distance_z / dot(direction, forward);
        vec3 p = origin + direction * t;
        vec3 n = normalize(texelFetch(normals, pixel, 0).xyz);
        // The rebuilt point is off the true surface by the depth's rounding: a few ulps of the
        // view distance. Push it off by a margin proportional to the distance, then by ulps.
        p = offset_ray(p + n * (4e-6 * t), n);
        float t_max = ao_view.ao_radius > 0.0 ? ao_view.ao_radius : 1e30;
        uint index = uint(pixel.y) * camera.width + uint(pixel.x);
        Rng rng = rng_init(index, ao_view.frame_index, ao_view.ao_seed);
        uint open = 0u;
        for (uint i = 0u; i < ao_view.ao_rays; i++) {
            vec3 w = to_world(sample_cosine_hemisphere(rng_next2(rng)), n);
            if (visible(p, w, t_max)) {
                open++;
            }
        }
        ao = float(open) / float(max(ao_view.ao_rays, 1u));
    }
    vec4 acc = imageLoad(accumulation, pixel);
    float count = acc.a + 1.0;
    float mean = acc.r + (ao - acc.r) / count;
    imageStore(accumulation, pixel, vec4(mean, mean, mean, count));
}
