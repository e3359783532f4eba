#ifndef VKRT_SAMPLING_GLSL
#define VKRT_SAMPLING_GLSL

const float PI = 3.14159265358979323846;
const float INV_PI = 0.31830988618379067154;

// Orthonormal basis around n (Duff et al., "Building an Orthonormal Basis, Revisited", 2017).
void onb(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

// Cosine-weighted direction on the hemisphere around +Z; pdf = cos(theta) / pi.
vec3 sample_cosine_hemisphere(vec2 u) {
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    return vec3(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u.x)));
}

vec3 to_world(vec3 local, vec3 n) {
    vec3 t, b;
    onb(n, t, b);
    return local.x * t + local.y * b + local.z * n;
}

// Uniform point on a triangle as barycentrics (b0, b1, b2); pdf = 1 / area.
vec3 sample_triangle(vec2 u) {
    float su = sqrt(u.x);
    return vec3(1.0 - su, su * (1.0 - u.y), su * u.y);
}

// Veach's power heuristic with beta = 2, for one sample of each strategy.
float power_heuristic(float pdf_a, float pdf_b) {
#ifdef VKRT_PLANTED_NO_MIS
    return 1.0; // the planted bug of shaders_glsl/tests/trace_no_mis.rgen
#endif
    float a = pdf_a * pdf_a;
    float b = pdf_b * pdf_b;
    return a + b > 0.0 ? a / (a + b) : 0.0;
}

#endif
