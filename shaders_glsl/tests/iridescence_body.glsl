// The body of tests/iridescence*.comp (each defines its variant's switch first).
#extension GL_GOOGLE_include_directive : require
// Evaluates lib/iridescence.glsl's thin-film Fresnel on a grid of cases for
// tests/iridescence.rs, which builds the same grid (iridescence_case there): case i is one
// (cos_1, thickness, film IOR, base F0, outside IOR); each writes the film's reflectance.

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "iridescence.glsl"

layout(push_constant, std430) uniform IridescenceParams {
    uint count;
} params;

layout(set = SET_PASS, binding = 0, std430) writeonly buffer Records { vec4 records[]; };

const uint COSINES = 16u;
const uint THICKNESSES = 41u; // 0, 30, ..., 1170 nm, and 20000 nm (interference washed out)
const float FILM_IORS[4] = float[](1.0, 1.3, 1.8, 2.4);
const vec3 BASE_F0S[4] = vec3[](vec3(0.04), vec3(0.02, 0.05, 0.1), vec3(0.95, 0.64, 0.54), vec3(0.9));
const float OUTSIDE_IORS[2] = float[](1.0, 1.5);

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.count) {
        return;
    }
    uint a = i % COSINES;
    uint t = (i / COSINES) % THICKNESSES;
    uint f = (i / (COSINES * THICKNESSES)) % 4u;
    uint b = (i / (COSINES * THICKNESSES * 4u)) % 4u;
    uint o = i / (COSINES * THICKNESSES * 16u);
    float cos_1 = (float(a) + 0.5) / float(COSINES);
    float thickness = t + 1u < THICKNESSES ? 30.0 * float(t) : 20000.0;
    records[i] = vec4(iridescence_fresnel(OUTSIDE_IORS[o], FILM_IORS[f], cos_1, thickness, BASE_F0S[b]), 0.0);
}
