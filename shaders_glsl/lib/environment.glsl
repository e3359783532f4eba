// The environment: uniform radiance or an equirectangular map, filtered bilinearly (repeating in
// u, clamped in v) and importance-sampled in proportion to the filtered map: an alias table picks
// a texel by luminance x sin(theta) and a tent offset around its centre spreads the choice as the
// filter spreads the texel, so the density in (u, v) is the table's pmf interpolated bilinearly
// (EnvironmentMap::weights). The mapping matches src/scene/environment.rs: u = 0.5 +
// atan2(x, -z) / 2pi (plus the rotation), v = acos(y) / pi.
#ifndef VKRT_ENVIRONMENT_GLSL
#define VKRT_ENVIRONMENT_GLSL

#include "features.glsl"
#include "rng.glsl"
#include "sampling.glsl"
#include "scene.glsl"

vec2 env_direction_to_uv(vec3 d) {
    float phi = atan(d.x, -d.z) + frame.env_radiance_rotation.w;
    float u = fract(0.5 + phi / (2.0 * PI));
    float v = acos(clamp(d.y, -1.0, 1.0)) / PI;
    return vec2(u, v);
}

vec3 env_uv_to_direction(vec2 uv) {
#ifdef VKRT_PLANTED_ENV_ROTATION_SIGN
    // Planted (tests/environment_sampling.rs): the sampler turns the map the wrong way.
    float phi = (uv.x - 0.5) * 2.0 * PI + frame.env_radiance_rotation.w;
#else
    float phi = (uv.x - 0.5) * 2.0 * PI - frame.env_radiance_rotation.w;
#endif
    float theta = uv.y * PI;
    float st = sin(theta);
    return vec3(st * sin(phi), cos(theta), -st * cos(phi));
}

uvec2 env_texel(vec2 uv) {
    return min(uvec2(uv * vec2(frame.env_width, frame.env_height)), uvec2(frame.env_width - 1u, frame.env_height - 1u));
}

// The four texel centres around uv (x0, x1, y0, y1: repeating in u, clamped in v) and the blend
// weights towards x1 and y1, as EnvironmentMap::bilinear.
struct EnvFootprint {
    ivec4 xy;
    vec2 a;
};

EnvFootprint env_footprint(vec2 uv) {
    int w = int(frame.env_width);
    int h = int(frame.env_height);
    vec2 p = uv * vec2(w, h) - 0.5;
    vec2 f = floor(p);
    int x0 = int(f.x);
    x0 = x0 < 0 ? x0 + w : min(x0, w - 1);
    int x1 = x0 + 1 == w ? 0 : x0 + 1;
    return EnvFootprint(ivec4(x0, x1, clamp(int(f.y), 0, h - 1), clamp(int(f.y) + 1, 0, h - 1)), p - f);
}

// The filtered map at uv. Four fetches rather than a LINEAR sampler: linear filtering of 32-bit
// float images is an optional format feature, and its fixed-point weights differ between devices.
vec3 env_bilinear(vec2 uv) {
#ifdef VKRT_PLANTED_ENV_NEAREST
    // Planted (tests/environment_sampling.rs): the nearest texel, as before the map was filtered.
    return texelFetch(environment_map, ivec2(env_texel(uv)), 0).rgb;
#endif
    EnvFootprint f = env_footprint(uv);
    vec3 top = mix(texelFetch(environment_map, f.xy.xz, 0).rgb, texelFetch(environment_map, f.xy.yz, 0).rgb, f.a.x);
    vec3 bottom = mix(texelFetch(environment_map, f.xy.xw, 0).rgb, texelFetch(environment_map, f.xy.yw, 0).rgb, f.a.x);
    return mix(top, bottom, f.a.y);
}

// The table's pmf interpolated as env_bilinear interpolates radiance: env_sample's density in
// (u, v) over W x H. Fields read one by one (lavapipe would gather whole EnvTexels).
float env_pmf_bilinear(vec2 uv) {
    EnvFootprint f = env_footprint(uv);
    uint w = frame.env_width;
    float top = mix(env_texels[uint(f.xy.z) * w + uint(f.xy.x)].pmf, env_texels[uint(f.xy.z) * w + uint(f.xy.y)].pmf, f.a.x);
    float bottom = mix(env_texels[uint(f.xy.w) * w + uint(f.xy.x)].pmf, env_texels[uint(f.xy.w) * w + uint(f.xy.y)].pmf, f.a.x);
    return mix(top, bottom, f.a.y);
}

// A tent on [-1, 1] by its inverse CDF.
float env_tent(float u) {
    return u < 0.5 ? sqrt(2.0 * u) - 1.0 : 1.0 - sqrt(2.0 - 2.0 * u);
}

// Radiance arriving from direction d.
vec3 env_radiance(vec3 d) {
    if (frame.env_kind == ENV_UNIFORM) {
        return frame.env_radiance_rotation.rgb;
    }
    if (FEATURE_ENVIRONMENT_MAP && frame.env_kind == ENV_MAP) {
        return env_bilinear(env_direction_to_uv(d));
    }
    return vec3(0.0);
}

// Solid-angle pdf of env_sample choosing d (not counting the light-selection probability).
float env_pdf(vec3 d) {
#ifdef VKRT_PLANTED_UNIFORM_ENV
    // Planted (tests/environment_sampling.rs): a map sampled as if it were uniform, with a
    // consistent pdf: unbiased, but blind to where the light is.
    if (FEATURE_ENVIRONMENT_MAP && frame.env_kind == ENV_MAP) {
        return 1.0 / (4.0 * PI);
    }
#endif
    if (frame.env_kind == ENV_UNIFORM) {
        return 1.0 / (4.0 * PI);
    }
    if (FEATURE_ENVIRONMENT_MAP && frame.env_kind == ENV_MAP) {
        vec2 uv = env_direction_to_uv(d);
        float sin_theta = sqrt(max(0.0, 1.0 - d.y * d.y));
        if (sin_theta <= 0.0) {
            return 0.0;
        }
#ifdef VKRT_PLANTED_ENV_BOX
        // Planted (tests/environment_sampling.rs): uniform within the chosen texel, the sampler
        // of an unfiltered map.
        uvec2 t = env_texel(uv);
        float pmf = env_texels[t.y * frame.env_width + t.x].pmf;
#else
        float pmf = env_pmf_bilinear(uv);
#endif
        float texels = float(frame.env_width) * float(frame.env_height);
        return pmf * texels / (2.0 * PI * PI * sin_theta);
    }
    return 0.0;
}

// A direction towards the environment and its solid-angle pdf; `bits`: 32 random bits for the
// texel column, u: three uniforms.
vec3 env_sample(uint bits, vec4 u, out float pdf) {
#ifndef VKRT_PLANTED_UNIFORM_ENV
    if (FEATURE_ENVIRONMENT_MAP && frame.env_kind == ENV_MAP) {
        uint n = frame.env_width * frame.env_height;
        uint i = rng_index(bits, n);
        EnvTexel e = env_texels[i];
        if (u.y >= e.prob) {
            i = e.alias;
        }
        vec2 size = vec2(frame.env_width, frame.env_height);
#ifdef VKRT_PLANTED_ENV_BOX
        vec2 uv = (vec2(i % frame.env_width, i / frame.env_width) + u.zw) / size;
#else
        // The texel's tent: a tent past the top or bottom edge folds back (the clamp in v: the
        // filtered map there is the edge row's), and one across the seam wraps.
        vec2 p = vec2(i % frame.env_width, i / frame.env_width) + 0.5 + vec2(env_tent(u.z), env_tent(u.w));
        p.y = p.y < 0.0 ? -p.y : (p.y > size.y ? 2.0 * size.y - p.y : p.y);
        vec2 uv = vec2(fract(p.x / size.x), p.y / size.y);
#endif
        vec3 d = env_uv_to_direction(uv);
        pdf = env_pdf(d);
        return d;
    }
#endif
    // Uniform sphere.
    float z = 1.0 - 2.0 * u.z;
    float r = sqrt(max(0.0, 1.0 - z * z));
    float phi = 2.0 * PI * u.w;
    pdf = 1.0 / (4.0 * PI);
    return vec3(r * cos(phi), r * sin(phi), z);
}

#endif
