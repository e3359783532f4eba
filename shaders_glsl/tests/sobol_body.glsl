#include "sobol.glsl"

layout(push_constant, std430) uniform SobolParams {
    uint mode;
    uint first;
    uint count;
    uint seed;
    uint set;
} params;

layout(set = SET_PASS, binding = 0, std430) writeonly buffer Points { vec4 points[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.count) {
        return;
    }
    vec4 r;
    if (params.mode == 0u) {
        r = sobol_4d(params.first + i, params.seed);
    } else if (params.mode == 1u) {
        r = sobol_4d(params.first, sobol_set_seed(sobol_pixel_seed(i, params.seed), params.set));
    } else {
        // Mode 2: sample `first` of pixel i; mode 3: sample first + i of pixel 0.
        uint pixel = sobol_pixel_seed(params.mode == 2u ? i : 0u, params.seed);
        uint index = params.mode == 2u ? params.first : params.first + i;
        vec4 a = sobol_4d(index, sobol_set_seed(pixel, params.set));
        vec4 b = sobol_4d(index, sobol_set_seed(pixel, params.set + 1u));
        r = vec4(a.xy, b.xy);
    }
    points[i] = r;
}
