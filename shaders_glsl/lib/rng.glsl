// Counter-based random numbers: the stream of a path depends only on (pixel, sample index, seed),
// so images are deterministic and independent of how samples are split into dispatches.
#ifndef VKRT_RNG_GLSL
#define VKRT_RNG_GLSL

// PCG-RXS-M-XS 32-bit hash (Jarzynski and Olano, "Hash Functions for GPU Rendering", 2020).
uint pcg_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

struct Rng {
    uint state;
};

Rng rng_init(uint pixel_index, uint sample_index, uint seed) {
    Rng rng;
    rng.state = pcg_hash(pixel_index + pcg_hash(sample_index + pcg_hash(seed)));
    return rng;
}

uint rng_next_uint(inout Rng rng) {
    rng.state = rng.state * 747796405u + 2891336453u;
    uint word = ((rng.state >> ((rng.state >> 28u) + 4u)) ^ rng.state) * 277803737u;
    return (word >> 22u) ^ word;
}

// Uniform in [0, 1): 24 random bits, so 1.0 is never returned.
float rng_next(inout Rng rng) {
    return float(rng_next_uint(rng) >> 8u) * (1.0 / 16777216.0);
}

// A uniform index in [0, n) from all 32 random bits (floor(bits x n / 2^32)): a 24-bit float
// times n would reach only 2^24 of n > 2^24 entries.
uint rng_index(uint bits, uint n) {
    uint hi, lo;
    umulExtended(bits, n, hi, lo);
    return hi;
}

vec2 rng_next2(inout Rng rng) {
    float a = rng_next(rng);
    float b = rng_next(rng);
    return vec2(a, b);
}

#endif
