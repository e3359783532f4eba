// Next-event estimation over every light. One of three light samplers picks the light (the
// command line's --light-sampler, PathTraceParams.light_sampler):
//   bvh      the light BVH (lib/light_bvh.glsl) over the local lights, by their importance at
//            the shading point; the infinite lights beside it by power;
//   power    one alias table over every light by power (src/scene/lights/ builds it);
//   uniform  every light alike.
// light_select_pmf gives, for any light, the pmf that select_light picks it with, for MIS.
#ifndef VKRT_LIGHTS_GLSL
#define VKRT_LIGHTS_GLSL

#include "environment.glsl"
#include "features.glsl"
#include "light_bvh.glsl"
#include "material.glsl"
#include "sampler.glsl"
#include "sampling.glsl"

// src/render/techniques/pathtrace/options.rs's LightSampler::shader_value.
const uint LIGHT_SAMPLER_BVH = 0u;
const uint LIGHT_SAMPLER_POWER = 1u;
const uint LIGHT_SAMPLER_UNIFORM = 2u;

struct LightSample {
    vec3 radiance;  // arriving at the shading point, before visibility; zero if useless
    vec3 direction; // from the shading point
    float distance; // to the light point; T_MAX-like for distant lights
    float pdf;      // solid angle, selection included; for delta lights the selection pmf alone
    bool delta;     // a punctual or directional light: BSDF sampling can never hit it (no MIS)
};

const float DISTANT = 1.0e30;

// Picks a light for point x with normal n from the light choice's random numbers: its index
// and the probability of the pick, or NO_LIGHT (pmf 0) where the BVH finds none that matters.
uint select_light(uint light_sampler, vec3 x, vec3 n, uint bits, float coin, out float pmf) {
    if (light_sampler == LIGHT_SAMPLER_UNIFORM) {
        pmf = 1.0 / float(frame.light_count);
        return rng_index(bits, frame.light_count);
    }
    if (light_sampler == LIGHT_SAMPLER_POWER) {
        uint i = rng_index(bits, frame.light_count);
        i = coin < lights[i].p2_alias_prob.w ? i : floatBitsToUint(lights[i].emission_alias.w);
        pmf = lights[i].p1_pmf.w;
        return i;
    }
    // An infinite light with its power pmf (they are few: a scan), else the tree with the rest.
    float u = coin;
    for (uint i = frame.light_infinite_first; i < frame.light_count; ++i) {
        float p = lights[i].p1_pmf.w;
        if (u < p) {
            pmf = p;
            return i;
        }
        u -= p;
    }
    uint light;
    float tree_pmf;
    if (!light_bvh_sample(x, n, float(bits >> 8u) * (1.0 / 16777216.0), light, tree_pmf)) {
        pmf = 0.0;
        return NO_LIGHT;
    }
    pmf = frame.light_tree_share * tree_pmf;
    return light;
}

// The probability that select_light picks light `index` at x (normal n).
float light_select_pmf(uint light_sampler, uint index, vec3 x, vec3 n) {
    if (light_sampler == LIGHT_SAMPLER_UNIFORM) {
        return 1.0 / float(frame.light_count);
    }
    if (light_sampler == LIGHT_SAMPLER_POWER || index >= frame.light_infinite_first) {
        return lights[index].p1_pmf.w;
    }
    return frame.light_tree_share * light_bvh_pmf(x, n, index);
}

// Solid-angle pdf of next-event estimation from x (normal n) reaching a point of triangle light
// `index` from `distance` away at cosine `cos_light`.
float triangle_light_pdf(uint light_sampler, uint index, vec3 x, vec3 n, float distance, float cos_light) {
    float pmf = light_select_pmf(light_sampler, index, x, n);
    return pmf * distance * distance / (cos_light * lights[index].p0_area.w);
}

// Solid-angle pdf of next-event estimation choosing the environment in direction d (its pmf
// depends on no shading point).
float env_light_pdf(uint light_sampler, vec3 d) {
    if (frame.env_light == NO_LIGHT) {
        return 0.0;
    }
    return light_select_pmf(light_sampler, frame.env_light, vec3(0.0), vec3(0.0)) * env_pdf(d);
}

// glTF's recommended range window: smooth to zero at `range`, none when range is 0.
float range_window(float distance, float range) {
    if (range <= 0.0) {
        return 1.0;
    }
    float r = distance / range;
    float r4 = r * r * r * r;
    return clamp(1.0 - r4, 0.0, 1.0);
}

// A light sample for point x with normal n (the normal only weighs the BVH's choice).
LightSample sample_light(uint light_sampler, vec3 x, vec3 n, inout Sampler smp) {
    LightSample ls;
    ls.radiance = vec3(0.0);
    ls.pdf = 0.0;
    ls.delta = false;
    ls.distance = DISTANT;
    ls.direction = vec3(0.0, 0.0, 1.0);
    uint bits;
    float coin;
    sampler_light_choice(smp, bits, coin);
    float pmf;
    uint index = select_light(light_sampler, x, n, bits, coin, pmf);
    // Drawn whatever was picked, so that the random numbers after it do not depend on the pick.
    vec4 u = sampler_light_point(smp);
    if (index == NO_LIGHT) {
        return ls;
    }
    LightData l = lights[index];
    uint kind = l.info.x;

    if (kind == LIGHT_TRIANGLE) {
        // A uniform point on the triangle; the area pdf becomes solid angle by distance^2 / |cos|.
        // One-sided: the back emits nothing.
        vec3 b = sample_triangle(u.xy);
        vec3 y = b.x * l.p0_area.xyz + b.y * l.p1_pmf.xyz + b.z * l.p2_alias_prob.xyz;
        vec3 n_light = normalize(cross(l.p1_pmf.xyz - l.p0_area.xyz, l.p2_alias_prob.xyz - l.p0_area.xyz));
        vec3 d = y - x;
        float dist2 = dot(d, d);
        if (dist2 <= 0.0 || l.p0_area.w <= 0.0) {
            return ls;
        }
        ls.distance = sqrt(dist2);
        ls.direction = d / ls.distance;
        float cos_light = -dot(ls.direction, n_light);
        if (cos_light <= 0.0) {
            return ls;
        }
        // A cut-out emitter emits only where it is covered, as BSDF rays (which pass its holes)
        // see it; the stochastic test has the right expectation for BLEND.
        vec3 bo = l.info.w != 0u ? b.xzy : b;
        if (!alpha_covers(l.info.y, l.info.z, bo.yz, u.z)) {
            return ls;
        }
        ls.pdf = pmf * dist2 / (cos_light * l.p0_area.w);
        ls.radiance = light_emission(l, b);
    } else if (FEATURE_PUNCTUAL_LIGHTS && (kind == LIGHT_POINT || kind == LIGHT_SPOT)) {
        vec3 d = l.p0_area.xyz - x;
        float dist2 = dot(d, d);
        if (dist2 <= 0.0) {
            return ls;
        }
        ls.distance = sqrt(dist2);
        ls.direction = d / ls.distance;
        float falloff = range_window(ls.distance, uintBitsToFloat(l.info.w));
        if (kind == LIGHT_SPOT) {
            // glTF's smooth cone: saturate(cos * scale + offset)^2 about the spot's axis.
            float cd = dot(l.p1_pmf.xyz, -ls.direction);
            float a = clamp(cd * l.p2_alias_prob.y + l.p2_alias_prob.z, 0.0, 1.0);
            falloff *= a * a;
        }
        ls.radiance = l.emission_alias.rgb * falloff / dist2;
        ls.pdf = pmf;
        ls.delta = true;
    } else if (FEATURE_PUNCTUAL_LIGHTS && kind == LIGHT_DIRECTIONAL) {
        ls.direction = -l.p1_pmf.xyz;
        ls.radiance = l.emission_alias.rgb;
        ls.pdf = pmf;
        ls.delta = true;
    } else if (kind == LIGHT_ENVIRONMENT) {
        float pdf;
        ls.direction = env_sample(sampler_env_bits(smp), u, pdf);
        if (pdf <= 0.0) {
            return ls;
        }
        ls.radiance = env_radiance(ls.direction);
        ls.pdf = pmf * pdf;
    }
    return ls;
}

#endif
