// lib/dispersion.glsl's IOR for tests/dispersion.rs over a grid: invocation i takes wavelength
// 380 + 4 (i % 101) nm, IOR iors[(i / 101) % 4] and dispersion dispersions[i / 404], and writes
// (ior, dispersion, wavelength, n(wavelength)).
layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "dispersion.glsl"

layout(push_constant, std430) uniform DispersionParams {
    vec4 iors;
    vec4 dispersions;
} params;

layout(set = SET_PASS, binding = 0, std430) writeonly buffer Records { vec4 records[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= 1616u) {
        return;
    }
    float lambda = 380.0 + 4.0 * float(i % 101u);
    float ior = params.iors[(i / 101u) % 4u];
    float dispersion = params.dispersions[i / 404u];
    records[i] = vec4(ior, dispersion, lambda, dispersed_ior(ior, dispersion, lambda));
}
