// Shuffled, Owen-scrambled Sobol points (Burley 2020, "Practical Hash-based Owen Scrambling"),
// as the sobol_burley crate 0.5 computes them, bit for bit (tests/sobol.rs checks): the index is
// shuffled by a nested uniform scramble seeded by `seed`, the first four Sobol dimensions
// (Joe and Kuo's new-joe-kuo-6 direction numbers, bit-reversed, 16 bits) are taken, and each is
// Owen-scrambled with a hash of the seed and its dimension. Everything works on bit-reversed
// integers, so a nested uniform scramble is a few multiplies (the crate's improved LK hash).
//
// Higher dimensions are padded, as Burley recommends: every 4D set reuses these four dimensions
// with a seed of its own, so each set is stratified within itself and independent of the others.
// The crate's sequence is 2^16 long; from index 2^16 on, each further block of 2^16 samples is a
// new shuffle (the block number goes into the seed), so any sample count works and stays
// counter-based on (index, seed).
#ifndef VKRT_SOBOL_GLSL
#define VKRT_SOBOL_GLSL

// The crate's REV_VECTORS[0]: bit-reversed direction numbers of dimensions 0-3.
const uvec4 SOBOL_REV_VECTORS[16] = uvec4[16](
    uvec4(0x00000001u, 0x00000001u, 0x00000001u, 0x00000001u),
    uvec4(0x00000002u, 0x00000003u, 0x00000003u, 0x00000003u),
    uvec4(0x00000004u, 0x00000005u, 0x00000006u, 0x00000004u),
    uvec4(0x00000008u, 0x0000000fu, 0x00000009u, 0x0000000au),
    uvec4(0x00000010u, 0x00000011u, 0x00000017u, 0x0000001fu),
    uvec4(0x00000020u, 0x00000033u, 0x0000003au, 0x0000002eu),
    uvec4(0x00000040u, 0x00000055u, 0x00000071u, 0x00000045u),
    uvec4(0x00000080u, 0x000000ffu, 0x000000a3u, 0x000000c9u),
    uvec4(0x00000100u, 0x00000101u, 0x00000116u, 0x0000011bu),
    uvec4(0x00000200u, 0x00000303u, 0x00000339u, 0x000002a4u),
    uvec4(0x00000400u, 0x00000505u, 0x00000677u, 0x0000079au),
    uvec4(0x00000800u, 0x00000f0fu, 0x000009aau, 0x00000b67u),
    uvec4(0x00001000u, 0x00001111u, 0x00001601u, 0x0000101eu),
    uvec4(0x00002000u, 0x00003333u, 0x00003903u, 0x0000302du),
    uvec4(0x00004000u, 0x00005555u, 0x00007706u, 0x00004041u),
    uvec4(0x00008000u, 0x0000ffffu, 0x0000aa09u, 0x0000a0c3u)
);

uint sobol_hash(uint n) {
    n ^= 0xe6fe3bebu; // so that 0 does not map to 0
    n ^= n >> 16u;
    n *= 0x7feb352du;
    n ^= n >> 15u;
    n *= 0x846ca68bu;
    n ^= n >> 16u;
    return n;
}

uvec4 sobol_hash4(uvec4 n) {
    n ^= uvec4(0xe6fe3bebu);
    n ^= n >> 16u;
    n *= 0x7feb352du;
    n ^= n >> 15u;
    n *= 0x846ca68bu;
    n ^= n >> 16u;
    return n;
}

// Nested uniform (Owen) scramble of a bit-reversed integer.
uint sobol_owen_rev(uint n, uint scramble) {
    n ^= n * 0x3d20adeau;
    n += scramble;
    n *= (scramble >> 16u) | 1u;
    n ^= n * 0x05526c56u;
    n ^= n * 0x53a22864u;
    return n;
}

uvec4 sobol_owen_rev4(uvec4 n, uvec4 scramble) {
    n ^= n * 0x3d20adeau;
    n += scramble;
    n *= (scramble >> 16u) | uvec4(1u);
    n ^= n * 0x05526c56u;
    n ^= n * 0x53a22864u;
    return n;
}

// Dimensions 0-3 of the Sobol point with bit-reversed index `index_rev` (its top 16 bits).
uvec4 sobol_rev4(uint index_rev) {
    uvec4 s = uvec4(0u);
    for (uint b = 0u; b < 16u; ++b) {
        if ((index_rev & (0x80000000u >> b)) != 0u) {
            s ^= SOBOL_REV_VECTORS[b];
        }
    }
    return s;
}

// sobol_burley::sample_4d(index, 0, seed) for index < 2^16; later blocks of 2^16 are reseeded.
vec4 sobol_4d(uint index, uint seed) {
    uint block = index >> 16u;
    if (block != 0u) {
        seed = sobol_hash(seed ^ (block * 0x9e3779b9u));
    }
    uint shuffled = sobol_owen_rev(bitfieldReverse(index & 0xffffu), sobol_hash(seed ^ 0x79c68e4au));
    uvec4 s = sobol_rev4(shuffled);
    uvec4 scramble = uvec4(seed * 0x9c8f2d3bu) ^ uvec4(0x912f69bau, 0x174f18abu, 0x691e72cau, 0xb40cc1b8u);
    uvec4 r = bitfieldReverse(sobol_owen_rev4(s, sobol_hash4(scramble)));
    // [0, 1): 23 bits as a float in [1, 2), minus 1 (exact).
    return uintBitsToFloat((r >> 9u) | uvec4(0x3f800000u)) - 1.0;
}

// The seed of 4D set `set` of a pixel's sequence whose seed is `pixel_seed`: a hash of both, so
// that sets are decorrelated from each other and pixels from pixels.
uint sobol_set_seed(uint pixel_seed, uint set) {
#ifdef VKRT_PLANTED_SHARED_SET_SEED
    return pixel_seed; // a planted bug for tests/sobol.rs: every set shares one scramble
#else
    return sobol_hash(pixel_seed ^ sobol_hash(set * 0x68bc21ebu + 0x02e5be93u));
#endif
}

// The seed of a pixel's sequence from the render's seed.
uint sobol_pixel_seed(uint pixel_index, uint seed) {
    return sobol_hash(pixel_index ^ sobol_hash(seed + 0x3c6ef372u));
}

#endif
