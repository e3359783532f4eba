// The body of tests/light_bvh*.comp (each defines its variant's switch first): light selection
// as next-event estimation does it (lib/lights.glsl's select_light, with the scene's own set 0),
// for tests/light_bvh.rs. Shading points come in set 2, binding 1: (position, 0), (normal, 0).
//   task 0: invocation i draws at point i / per_point: (light as float bits, pmf select_light
//           returned, light_select_pmf of that light, 0);
//   task 1: invocation i evaluates light_select_pmf of light i % light_count at point
//           i / light_count: (pmf, 0, 0, 0).
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "lights.glsl"
#include "rng.glsl"
#include "scene_bindings.glsl"

layout(push_constant, std430) uniform LightBvhParams {
    uint count; // invocations
    uint seed;
    uint task;
    uint per_point;
    uint light_sampler;
    uint keep_scene_bindings; // never set by the test: scene_bindings.glsl says why
} params;

layout(set = SET_PASS, binding = 0, std430) writeonly buffer Records { vec4 records[]; };
layout(set = SET_PASS, binding = 1, std430) readonly buffer Points { vec4 points[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.count) {
        return;
    }
    if (params.task == 0u) {
        uint k = i / params.per_point;
        vec3 p = points[2u * k].xyz;
        vec3 n = points[2u * k + 1u].xyz;
        Rng rng = rng_init(i, 0u, params.seed);
        uint bits = rng_next_uint(rng);
        float coin = rng_next(rng);
        float pmf;
        uint light = select_light(params.light_sampler, p, n, bits, coin, pmf);
        float again = light == NO_LIGHT ? 0.0 : light_select_pmf(params.light_sampler, light, p, n);
        records[i] = vec4(uintBitsToFloat(light), pmf, again, 0.0);
    } else {
        uint k = i / frame.light_count;
        uint light = i % frame.light_count;
        records[i] = vec4(light_select_pmf(params.light_sampler, light, points[2u * k].xyz, points[2u * k + 1u].xyz), 0.0, 0.0, 0.0);
    }
    if (params.keep_scene_bindings != 0u) {
        records[i] = touch_scene_bindings();
    }
}
