// The body of tests/env_sampling*.comp (each defines its variant's switch first): draws
// environment directions with the renderer's own env_sample (lib/environment.glsl), called as
// lib/lights.glsl's sample_light calls it, and evaluates env_pdf at each direction separately.
// Two vec4 records per invocation: (direction, pdf env_sample returned), (env_pdf(direction), 0).
// Only set 0's frame constants and alias table matter; see keep_scene_bindings for the rest.
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "environment.glsl"
#include "rng.glsl"

layout(push_constant, std430) uniform EnvSamplingParams {
    uint count; // invocations
    uint seed;
    uint keep_scene_bindings; // never set by the test: see below
} params;

layout(set = SET_PASS, binding = 0, std430) writeonly buffer Records { vec4 records[]; };

// The binding convention numbers set 0 without gaps, and the optimizer drops what is unused: touch
// the scene bindings this test does not need behind a flag it never sets, so that the shader
// keeps the whole scene layout up to the alias table (binding 8) and binds the scene's own set.
vec4 touch_scene_bindings() {
    rayQueryEXT rq;
    rayQueryInitializeEXT(rq, tlas, gl_RayFlagsNoneEXT, 0xFF, vec3(0.0), 0.0, vec3(0.0, 1.0, 0.0), 1.0);
    rayQueryProceedEXT(rq);
    return vertices[0].position_u + vec4(float(indices[0]), float(geometries[0].material),
                                         rayQueryGetIntersectionTEXT(rq, false), 0.0) +
           materials[0].base_color + lights[0].p0_area + texelFetch(environment_map, ivec2(0), 0);
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.count) {
        return;
    }
    Rng rng = rng_init(i, 0u, params.seed);
    // The order sample_light draws its numbers in.
    vec4 u = vec4(rng_next2(rng), rng_next2(rng));
    float pdf;
    vec3 d = env_sample(rng_next_uint(rng), u, pdf);
    records[2u * i + 0u] = vec4(d, pdf);
    records[2u * i + 1u] = vec4(env_pdf(d), 0.0, 0.0, 0.0);
    if (params.keep_scene_bindings != 0u) {
        records[2u * i + 1u] = touch_scene_bindings();
    }
}
