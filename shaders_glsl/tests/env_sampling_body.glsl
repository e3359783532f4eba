// The body of tests/env_sampling*.comp (each defines its variant's switch first): draws
// environment directions with the renderer's own env_sample (lib/environment.glsl), called as
// lib/lights.glsl's sample_light calls it, and evaluates env_pdf at each direction separately.
// Two vec4 records per invocation: (direction, pdf env_sample returned), (env_pdf(direction), 0).
// Only set 0's frame constants and alias table matter; scene_bindings.glsl keeps the rest.
#extension GL_EXT_ray_query : require
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "environment.glsl"
#include "rng.glsl"
#include "scene_bindings.glsl"

layout(push_constant, std430) uniform EnvSamplingParams {
    uint count; // invocations
    uint seed;
    uint keep_scene_bindings; // never set by the test: scene_bindings.glsl says why
} params;

layout(set = SET_PASS, binding = 0, std430) writeonly buffer Records { vec4 records[]; };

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
