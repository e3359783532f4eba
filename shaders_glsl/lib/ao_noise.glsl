#ifndef VKRT_AO_NOISE_GLSL
#define VKRT_AO_NOISE_GLSL

// Random numbers for AO ray directions. Blue noise: a tileable void-and-cluster texture (two
// channels) gives each pixel an offset, shifted toroidally and rotated (Cranley-Patterson) by a
// per-frame random amount shared by all pixels, so every pixel's sample is exactly uniform in
// each frame (the estimator stays unbiased) while neighbouring pixels' samples are spread
// apart, which the spatial filters turn into less noise. Rays after the first in a frame step by
// the R2 lattice (Roberts 2018) from there. White: independent PCG streams per pixel.

#include "rng.glsl"

const uint BLUE_NOISE_SIZE = 64u;

vec2 ao_random(sampler2D blue_noise, ivec2 pixel, uint ray, inout Rng rng) {
    if (ao_view.blue_noise == 0u) {
        return rng_next2(rng);
    }
    ivec2 t = ivec2((uvec2(pixel) + ao_view.noise_offset) % BLUE_NOISE_SIZE);
    vec2 b = texelFetch(blue_noise, t, 0).rg;
    const vec2 r2 = vec2(0.7548776662466927, 0.5698402909980532);
    vec2 u = fract(b + ao_view.noise_shift + float(ray) * r2);
    // fract can round up to 1.0 for values just below it.
    return min(u, vec2(0.99999994));
}

#endif
