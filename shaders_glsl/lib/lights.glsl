// Next-event estimation over every light: one alias table picks an emissive triangle, a punctual
// light or the environment in proportion to its power (src/scene/lights.rs builds it).
#ifndef VKRT_LIGHTS_GLSL
#define VKRT_LIGHTS_GLSL

#include "environment.glsl"
#include "features.glsl"
#include "material.glsl"
#include "sampler.glsl"
#include "sampling.glsl"

struct LightSample {
    vec3 radiance;  // arriving at the shading point, before visibility; zero if useless
    vec3 direction; // from the shading point
    float distance; // to the light point; T_MAX-like for distant lights
    float pdf;      // solid angle, selection included; for delta lights the selection pmf alone
    bool delta;     // a punctual or directional light: BSDF sampling can never hit it (no MIS)
};

const float DISTANT = 1.0e30;

uint pick_light(inout Sampler smp) {
    uint bits;
    float coin;
    sampler_light_choice(smp, bits, coin);
    uint i = rng_index(bits, frame.light_count);
    return coin < lights[i].p2_alias_prob.w ? i : floatBitsToUint(lights[i].emission_alias.w);
}

// Solid-angle pdf of next-event estimation reaching a point of triangle light `index` from
// `distance` away at cosine `cos_light`.
float triangle_light_pdf(uint index, float distance, float cos_light) {
    LightData l = lights[index];
    return l.p1_pmf.w * distance * distance / (cos_light * l.p0_area.w);
}

// Solid-angle pdf of next-event estimation choosing the environment in direction d.
float env_light_pdf(vec3 d) {
    if (frame.env_light == NO_LIGHT) {
        return 0.0;
    }
    return lights[frame.env_light].p1_pmf.w * env_pdf(d);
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

LightSample sample_light(vec3 x, inout Sampler smp) {
    LightSample ls;
    ls.radiance = vec3(0.0);
    ls.pdf = 0.0;
    ls.delta = false;
    ls.distance = DISTANT;
    ls.direction = vec3(0.0, 0.0, 1.0);
    uint index = pick_light(smp);
    LightData l = lights[index];
    float pmf = l.p1_pmf.w;
    uint kind = l.info.x;
    vec4 u = sampler_light_point(smp);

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
