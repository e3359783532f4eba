#version 460
// Draws samples with the renderer's own GLSL sampling routines so tests can check their
// distributions (chi-square) on the device that runs them.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "rng.glsl"
#include "sampling.glsl"

const uint ROUTINE_COSINE_HEMISPHERE = 0u;
const uint ROUTINE_TRIANGLE = 1u;
const uint ROUTINE_UNIFORM = 2u;

layout(push_constant, std430) uniform SamplingParams {
    uint routine;
    uint count;
    uint seed;
} params;

layout(set = SET_PASS, binding = 0, std430) writeonly buffer Samples { vec4 samples[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.count) {
        return;
    }
    Rng rng = rng_init(i, 0u, params.seed);
    vec2 u = rng_next2(rng);
    vec4 r;
    if (params.routine == ROUTINE_COSINE_HEMISPHERE) {
        r = vec4(sample_cosine_hemisphere(u), 0.0);
    } else if (params.routine == ROUTINE_TRIANGLE) {
        r = vec4(sample_triangle(u), 0.0);
    } else {
        r = vec4(u, rng_next2(rng));
    }
    samples[i] = r;
}
