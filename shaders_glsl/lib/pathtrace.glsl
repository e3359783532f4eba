// The path-tracing integrator, independent of how rays are traced. The including shader defines
//   Hit  trace_closest(vec3 origin, vec3 direction, float t_max);
//   bool trace_visible(vec3 origin, vec3 direction, float t_max);
// before including this file (ray query in pathtrace/trace.comp, the pipeline in trace.rgen).
#ifndef VKRT_PATHTRACE_GLSL
#define VKRT_PATHTRACE_GLSL

#include "bsdf_lambert.glsl"
#include "camera.glsl"
#include "colour.glsl"
#include "pathtrace_params.glsl"
#include "ray_offset.glsl"
#include "rng.glsl"
#include "sampling.glsl"
#include "surface.glsl"

const float T_MAX = 1.0e30;
// Russian roulette starts after this many bounces.
const uint RR_START_DEPTH = 3u;

struct LightSample {
    vec3 radiance;  // emitted towards the shading point; zero if the sample is useless
    vec3 direction; // from the shading point
    float distance;
    float pdf;      // solid angle
};

uint pick_light(inout Rng rng) {
    uint n = frame.light_count;
    vec2 u = rng_next2(rng);
    uint i = min(uint(u.x * float(n)), n - 1u);
    return u.y < lights[i].p2_alias_prob.w ? i : floatBitsToUint(lights[i].emission_alias.w);
}

// Solid-angle pdf of reaching a point of light `index` from `distance` away at cosine `cos_light`.
float light_pdf(uint index, float distance, float cos_light) {
    LightTriangle l = lights[index];
    return l.p1_pmf.w * distance * distance / (cos_light * l.p0_area.w);
}

// Next-event estimation: a triangle proportional to its power, a uniform point on it, and the
// area pdf turned into solid angle (distance^2 / |cos at the light|). One-sided: the back emits nothing.
LightSample sample_light(vec3 x, inout Rng rng) {
    LightSample ls;
    ls.radiance = vec3(0.0);
    ls.pdf = 0.0;
    uint index = pick_light(rng);
    LightTriangle l = lights[index];
    vec3 b = sample_triangle(rng_next2(rng));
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
    ls.pdf = l.p1_pmf.w * dist2 / (cos_light * l.p0_area.w);
    ls.radiance = l.emission_alias.rgb;
    return ls;
}

struct PathResult {
    vec3 radiance;
    uint rays;
};

PathResult trace_path(vec3 origin, vec3 direction, inout Rng rng) {
    PathResult result;
    result.radiance = vec3(0.0);
    result.rays = 0u;
    vec3 throughput = vec3(1.0);
    float bsdf_pdf = 0.0; // solid-angle pdf of the direction that reached the current vertex

    for (uint depth = 0u;; ++depth) {
        Hit hit = trace_closest(origin, direction, T_MAX);
        result.rays += 1u;
        if (!hit.valid) {
            break;
        }
        Surface s = surface_from_hit(hit, direction);
        MaterialData m = materials[s.material];

        // Emission found by BSDF sampling, weighted against NEE's chance of finding the same point.
        if (s.front_face && s.light_index != NO_LIGHT) {
            float weight = 1.0;
            if (depth > 0u) {
                // geometric_normal faces the ray, and on a front face that is the emitting side.
                float cos_light = -dot(direction, s.geometric_normal);
                weight = power_heuristic(bsdf_pdf, light_pdf(s.light_index, hit.t, cos_light));
            }
            result.radiance += throughput * m.emission.rgb * weight;
        }
        if (depth >= params.max_depth) {
            break;
        }

        vec3 albedo = m.base_color.rgb;
        vec3 n = s.shading_normal;
        vec3 p = offset_ray(s.position, s.geometric_normal);

        if (frame.light_count > 0u) {
            LightSample ls = sample_light(s.position, rng);
            float cos_surface = dot(ls.direction, n);
            if (ls.pdf > 0.0 && cos_surface > 0.0 && dot(ls.direction, s.geometric_normal) > 0.0) {
                // Stop just short of the light so the light itself does not occlude.
                float t_max = ls.distance * (1.0 - 1.0e-4);
                result.rays += 1u;
                if (trace_visible(p, ls.direction, t_max)) {
                    float weight = power_heuristic(ls.pdf, lambert_pdf(cos_surface));
                    result.radiance += throughput * lambert_eval(albedo) * ls.radiance * (cos_surface * weight / ls.pdf);
                }
            }
        }

        // Cosine sampling: f * cos / pdf = albedo.
        vec3 local = sample_cosine_hemisphere(rng_next2(rng));
        direction = to_world(local, n);
        float cos_out = dot(direction, s.geometric_normal);
        if (local.z <= 0.0 || cos_out <= 0.0) {
            break; // below the geometric surface: a shading-normal artefact, not light transport
        }
        bsdf_pdf = lambert_pdf(local.z);
        throughput *= albedo;
        origin = p;

        if (depth + 1u >= RR_START_DEPTH) {
            float survive = min(max_component(throughput), 0.95);
            if (survive <= 0.0 || rng_next(rng) >= survive) {
                break;
            }
            throughput /= survive;
        }
    }
    return result;
}

#endif
