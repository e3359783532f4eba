// The path tracer's random numbers, from one of two samplers chosen per dispatch
// (params.sampler): both are counter-based on (pixel, sample index, seed), so a range of sample
// indices renders the same alone as inside a longer render.
//
// - SAMPLER_INDEPENDENT: the PCG stream of rng.glsl, drawn in call order (the goldens' sampler).
// - SAMPLER_SOBOL: shuffled Owen-scrambled Sobol (sobol.glsl), padded in 4D sets per use:
//     set 0            camera: xy the pixel position; zw reserved for the lens
//     set 1            reserved (time)
//     per bounce d, from set 2 + 3d:
//       light A        xy the light point, z the light choice, w the alias coin
//       light B        xy the environment texel's point (x: a triangle's alpha coin),
//                      z the environment texel choice, w a dispersive path's channel
//       bsdf           xy the direction, z the lobe, w Russian roulette
//   Each set is stratified in itself and independent of the others (its own scramble).
#ifndef VKRT_SAMPLER_GLSL
#define VKRT_SAMPLER_GLSL

#include "rng.glsl"
#include "sobol.glsl"

const uint SAMPLER_INDEPENDENT = 0u;
const uint SAMPLER_SOBOL = 1u;

struct Sampler {
    Rng rng;
    uint kind;
    uint index;
    uint pixel_seed;
    uint bounce_set; // the first set of the current bounce
    uint cached_set; // the set last computed, kept for its next use (light A, bsdf: twice each)
    vec4 cached;
};

Sampler sampler_init(uint pixel_index, uint sample_index, uint seed, uint kind) {
    Sampler s;
    s.rng = rng_init(pixel_index, sample_index, seed);
    s.kind = kind;
    s.index = sample_index;
    s.pixel_seed = sobol_pixel_seed(pixel_index, seed);
    s.bounce_set = 2u;
    s.cached_set = 0xffffffffu;
    s.cached = vec4(0.0);
    return s;
}

vec4 sampler_set(inout Sampler s, uint set) {
    if (s.cached_set != set) {
        s.cached = sobol_4d(s.index, sobol_set_seed(s.pixel_seed, set));
        s.cached_set = set;
    }
    return s.cached;
}

// 32 uniform bits from a [0, 1) float of 23 bits (exact: a power-of-two scale).
uint sampler_bits(float u) {
    return uint(u * 4294967296.0);
}

void sampler_bounce(inout Sampler s, uint depth) {
    s.bounce_set = 2u + 3u * depth;
}

vec2 sampler_camera(inout Sampler s) {
    if (s.kind == SAMPLER_SOBOL) {
        return sampler_set(s, 0u).xy;
    }
    return rng_next2(s.rng);
}

// Light choice: 32 bits for the index and a coin for the alias table.
void sampler_light_choice(inout Sampler s, out uint bits, out float coin) {
    if (s.kind == SAMPLER_SOBOL) {
        vec4 a = sampler_set(s, s.bounce_set);
        bits = sampler_bits(a.z);
        coin = a.w;
        return;
    }
    bits = rng_next_uint(s.rng);
    coin = rng_next(s.rng);
}

// The light point: xy (triangle point or environment alias coin and -), zw (alpha coin or the
// environment texel's point). Independent: four numbers in call order.
vec4 sampler_light_point(inout Sampler s) {
    if (s.kind == SAMPLER_SOBOL) {
        vec4 a = sampler_set(s, s.bounce_set);
        vec4 b = sampler_set(s, s.bounce_set + 1u);
        // Triangle: u.xy the point, u.z the alpha coin. Environment: u.y the texel's alias
        // coin, u.zw the point in the texel: each 2D pair from one set's first two dimensions.
        return vec4(a.xy, b.x, b.y);
    }
    return vec4(rng_next2(s.rng), rng_next2(s.rng));
}

uint sampler_env_bits(inout Sampler s) {
    if (s.kind == SAMPLER_SOBOL) {
        return sampler_bits(sampler_set(s, s.bounce_set + 1u).z);
    }
    return rng_next_uint(s.rng);
}

// The colour channel a path keeps at its first dispersive interface (lib/dispersion.glsl).
// Independent: drawn only then, so other paths' streams are as they were.
float sampler_channel(inout Sampler s) {
    if (s.kind == SAMPLER_SOBOL) {
        return sampler_set(s, s.bounce_set + 1u).w;
    }
    return rng_next(s.rng);
}

// The BSDF's u: x the lobe, yz the direction.
vec3 sampler_bsdf(inout Sampler s) {
    if (s.kind == SAMPLER_SOBOL) {
        vec4 c = sampler_set(s, s.bounce_set + 2u);
        return vec3(c.z, c.x, c.y);
    }
    return vec3(rng_next2(s.rng), rng_next(s.rng));
}

float sampler_roulette(inout Sampler s) {
    if (s.kind == SAMPLER_SOBOL) {
        return sampler_set(s, s.bounce_set + 2u).w;
    }
    return rng_next(s.rng);
}

#endif
