// The environment: uniform radiance or an equirectangular map importance-sampled through an
// alias table over its texels. The mapping matches src/scene/environment.rs: u = 0.5 +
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

// Radiance arriving from direction d (nearest texel: the pdf is piecewise constant per texel too).
vec3 env_radiance(vec3 d) {
    if (frame.env_kind == ENV_UNIFORM) {
        return frame.env_radiance_rotation.rgb;
    }
    if (FEATURE_ENVIRONMENT_MAP && frame.env_kind == ENV_MAP) {
        return texelFetch(environment_map, ivec2(env_texel(env_direction_to_uv(d))), 0).rgb;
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
        uvec2 t = env_texel(uv);
        float sin_theta = sqrt(max(0.0, 1.0 - d.y * d.y));
        if (sin_theta <= 0.0) {
            return 0.0;
        }
        float texels = float(frame.env_width) * float(frame.env_height);
        return env_texels[t.y * frame.env_width + t.x].pmf * texels / (2.0 * PI * PI * sin_theta);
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
        vec2 uv = (vec2(i % frame.env_width, i / frame.env_width) + u.zw) / vec2(frame.env_width, frame.env_height);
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
