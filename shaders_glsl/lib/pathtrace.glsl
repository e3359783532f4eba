// The path-tracing integrator, independent of how rays are traced. The including shader defines
//   Hit  trace_closest(vec3 origin, vec3 direction, float t_max);
//   bool trace_visible(vec3 origin, vec3 direction, float t_max);
// before including this file (ray query in pathtrace/trace.comp, the pipeline in trace.rgen).
// Both honour alpha coverage (material.glsl's alpha_covers) for every kind of ray.
#ifndef VKRT_PATHTRACE_GLSL
#define VKRT_PATHTRACE_GLSL

#include "bsdf.glsl"
#include "camera.glsl"
#include "colour.glsl"
#include "environment.glsl"
#include "lights.glsl"
#include "material.glsl"
#include "media.glsl"
#include "path_aov.glsl"
#include "pathtrace_params.glsl"
#include "ray_log.glsl"
#include "ray_offset.glsl"
#include "sampler.glsl"
#include "sampling.glsl"
#include "surface.glsl"

const float T_MAX = 1.0e30;
// Russian roulette starts after this many bounces: Mitsuba 3's default (rr_depth 5). At 3 the
// Cornell box's per-pixel relMSE per sample was 1.27x Mitsuba's with independent samples; at 5 it
// is Mitsuba's, and efficiency 1 / (time x relMSE) is 6% (independent) to 12% (Sobol) higher
// despite the longer paths (scripts/mitsuba/compare.py, one run, both binaries alternating).
const uint RR_START_DEPTH = 5u;

// The shading frame at a vertex, built once and used for every direction there.
struct ShadingFrame {
    vec3 t;
    vec3 b;
    vec3 n;
};

ShadingFrame frame_around(vec3 n) {
    ShadingFrame f;
    onb(n, f.t, f.b);
    f.n = n;
    return f;
}

// The frame whose x axis is `direction` projected into the plane of n (the anisotropy
// direction); false where that projection vanishes.
bool frame_along(vec3 n, vec3 direction, out ShadingFrame f) {
    vec3 t = direction - n * dot(n, direction);
    float len2 = dot(t, t);
    if (!(len2 > 1.0e-12)) {
        return false;
    }
    f.t = t * inversesqrt(len2);
    f.b = cross(n, f.t);
    f.n = n;
    return true;
}

vec3 to_local(ShadingFrame f, vec3 v) {
    return vec3(dot(v, f.t), dot(v, f.b), dot(v, f.n));
}

vec3 from_local(ShadingFrame f, vec3 v) {
    return v.x * f.t + v.y * f.b + v.z * f.n;
}

// The MIS weight of a direction BSDF sampling found against light sampling's pdf for it; a
// sampled delta (an index-matched pass) is the only way to find what lies beyond it.
float mis_bsdf_weight(float pdf_bsdf, float pdf_light) {
    return pdf_bsdf >= BSDF_DELTA_PDF ? 1.0 : power_heuristic(pdf_bsdf, pdf_light);
}

// A path between vertices: what it carries and where it goes next.
struct PathState {
    vec3 origin;
    vec3 direction;
    vec3 throughput;
    vec3 radiance;       // what the path has gathered so far
    float bsdf_pdf_prev; // solid-angle pdf of the direction that reached the current vertex
    // The previous vertex's point and normal, which chose its light sample: MIS at an emitter
    // the bounce from there hit needs the pmf the light sampler gave it there.
    vec3 select_point;
    vec3 select_normal;
    // Ray cone (texture level of detail): width at the origin and spread angle.
    float cone_width;
    float cone_spread;
    Media media;
    uint channel; // the colour channel kept since a dispersive interface, or NO_CHANNEL
    uint depth;
    uint rays;
};

PathState path_start(vec3 origin, vec3 direction) {
    PathState st;
    st.origin = origin;
    st.direction = direction;
    st.throughput = vec3(1.0);
    st.radiance = vec3(0.0);
    st.bsdf_pdf_prev = 0.0;
    st.select_point = origin;
    st.select_normal = vec3(0.0);
    st.cone_width = camera.pixel_width;
    st.cone_spread = camera.pixel_spread;
    st.media = media_air();
    st.channel = NO_CHANNEL;
    st.depth = 0u;
    st.rays = 0u;
    return st;
}

// One vertex of the path: trace its ray, gather what it finds, and choose the next direction.
// False when the path has ended. A step is the unit of work, not a path, so that an invocation
// can start its next sample as soon as one ends (lib/pathtrace_pixel.glsl).
bool path_step(inout PathState st, inout Sampler smp) {
    log_ray(st.origin, st.direction, T_MAX, RAY_CLOSEST);
    Hit hit = trace_closest(st.origin, st.direction, T_MAX);
    st.rays += 1u;
    if (st.media.count > 0u) {
        // Beer-Lambert along the segment (an absorbing medium that never ends absorbs all).
        // (VKRT_PLANTED_NO_ABSORPTION: tests/glass_mitsuba.rs shows that forgetting it is seen.)
#ifndef VKRT_PLANTED_NO_ABSORPTION
        st.throughput *= medium_transmittance(media_top(st.media), hit.valid ? hit.t : T_MAX);
#endif
    }
    if (!hit.valid) {
        // Escaped: the environment, weighted against next-event estimation finding it.
        vec3 le = env_radiance(st.direction);
        AOV_MISS(le);
        if (any(greaterThan(le, vec3(0.0)))) {
#ifdef VKRT_TEST_NO_LIGHT_SAMPLING
            float weight = 1.0; // BSDF sampling alone (tests/environment_sampling.rs)
#else
            float weight = st.depth == 0u ? 1.0 : mis_bsdf_weight(st.bsdf_pdf_prev, env_light_pdf(params.light_sampler, st.direction));
#endif
            st.radiance += st.throughput * le * weight;
        }
        return false;
    }
    Surface s = surface_from_hit(hit, st.direction);
    st.cone_width += st.cone_spread * hit.t;
    ShadingPoint sp = shade(s, st.direction, st.cone_width);

    // Emission found by BSDF sampling, weighted against NEE's chance of finding the same point.
    if (s.front_face && s.light_index != NO_LIGHT) {
        float weight = 1.0;
#ifndef VKRT_TEST_NO_LIGHT_SAMPLING
        if (st.depth > 0u) {
            // geometric_normal faces the ray, and on a front face that is the emitting side.
            float cos_light = -dot(st.direction, s.geometric_normal);
            // With no light table (every emitter weighs 0) NEE never samples it: weight 1.
            float pdf_light = frame.light_count > 0u
                ? triangle_light_pdf(params.light_sampler, s.light_index, st.select_point, st.select_normal, hit.t, cos_light)
                : 0.0;
            weight = mis_bsdf_weight(st.bsdf_pdf_prev, pdf_light);
        }
#endif
        st.radiance += st.throughput * sp.emission * weight;
        AOV_EMISSION(st.depth, sp.emission);
    }
    // The last vertex is not shaded, unless the AOVs still want it (AOV_WANTS_VERTEX is false
    // without them, so the renderer's loop ends here as it always did).
    bool last = st.depth >= params.max_depth;
    if (last && !AOV_WANTS_VERTEX(st.depth)) {
        return false;
    }
    sampler_bounce(smp, st.depth);
    if (sp.bsdf.transmission > 0.0) {
        if (FEATURE_DISPERSION && st.channel == NO_CHANNEL && material_dispersion(s.material) > 0.0) {
            // The first dispersive interface: keep one channel from here on (lib/dispersion.glsl).
            st.channel = min(uint(sampler_channel(smp) * 3.0), 2u);
#ifdef VKRT_PLANTED_DISPERSION_NO_PDF
            st.throughput *= channel_weight(st.channel) / 3.0; // tests/dispersion.rs: pdf forgotten
#else
            st.throughput *= channel_weight(st.channel);
#endif
        }
        sp.bsdf.eta = media_eta(st.media, s.material, s.front_face, st.channel);
    }

    vec3 ng = s.geometric_normal;
    vec3 n = sp.normal;
    // A shading normal that hides the viewer (normal maps, interpolation) cannot be shaded
    // consistently: fall back to the geometric normal there.
    if (dot(-st.direction, n) <= 1e-6) {
        n = ng;
    }
    ShadingFrame shading;
    if (sp.bsdf.anisotropy <= 0.0 || !frame_along(n, sp.anisotropy_direction, shading)) {
        shading = frame_around(n);
        sp.bsdf.anisotropy = 0.0;
    }
    vec3 wo = to_local(shading, -st.direction);
    sp.bsdf.coat_normal = to_local(shading, sp.coat_normal);
    // What the lobes look like from wo: shared by next-event estimation and the bounce.
    BsdfLobes lobes = bsdf_lobes(sp.bsdf, wo);
    AOV_VERTEX(st.depth, hit.t, s.position, st.direction, n, sp.bsdf, lobes, wo);
    if (last) {
        return false;
    }
    vec3 p = offset_ray(s.position, ng);

#ifdef VKRT_TEST_NO_LIGHT_SAMPLING
    // BSDF sampling alone: the light sample is drawn (the same random numbers and bindings as
    // the renderer) and dropped.
    if (frame.light_count > 0u) {
        sample_light(params.light_sampler, s.position, n, smp);
    }
#else
    // A transmissive surface sees lights on both sides; a shadow ray to the far side starts
    // there and crosses the medium beyond (shadow rays stop at every surface, glass too, so
    // what glass focuses, caustics, comes from BSDF sampling alone).
#ifdef VKRT_PLANTED_DT_NO_FAR_NEE
    bool transmissive = lobes.glass_weight > 0.0; // tests/diffuse_transmission.rs
#else
    bool transmissive = lobes.glass_weight > 0.0 || lobes.p_dt > 0.0;
#endif
    if (frame.light_count > 0u) {
        LightSample ls = sample_light(params.light_sampler, s.position, n, smp);
        float side = dot(ls.direction, ng);
        vec3 wi = to_local(shading, ls.direction);
        bool far = side < 0.0;
        if (ls.pdf > 0.0 && (side > 0.0 || transmissive) && (wi.z < 0.0) == far &&
            any(greaterThan(ls.radiance, vec3(0.0)))) {
            float pdf_bsdf;
            vec3 f = bsdf_eval_pdf_lobes(lobes, wo, wi, pdf_bsdf);
            if (any(greaterThan(f, vec3(0.0)))) {
                // Stop just short of an area light so the light itself does not occlude.
                float t_max = ls.distance >= DISTANT ? T_MAX : ls.distance * (1.0 - 1.0e-4);
                vec3 origin_light = far ? offset_ray(s.position, -ng) : p;
                st.rays += 1u;
                log_ray(origin_light, ls.direction, t_max, RAY_SHADOW);
                if (trace_visible(origin_light, ls.direction, t_max)) {
                    float weight = ls.delta ? 1.0 : power_heuristic(ls.pdf, pdf_bsdf);
                    vec3 contribution = st.throughput * f * ls.radiance * (weight / ls.pdf);
                    uint medium = far ? media_beyond(st.media, s.material, s.front_face) : media_top(st.media);
                    if (medium != NO_MEDIUM) {
                        contribution *= medium_transmittance(medium, ls.distance);
                    }
                    st.radiance += contribution;
                }
            }
        }
    }
#endif

    BsdfSample bs;
    vec3 u = sampler_bsdf(smp);
    if (!bsdf_sample_lobes(lobes, wo, u, params.vndf_variant, bs)) {
        return false;
    }
    st.direction = from_local(shading, bs.wi);
    // On the other side of the geometric surface than the lobe meant: a shading-normal
    // artefact, not light transport.
    if (bs.transmitted ? dot(st.direction, ng) >= 0.0 : dot(st.direction, ng) <= 0.0) {
        return false;
    }
    st.bsdf_pdf_prev = bs.pdf;
    st.select_point = s.position;
    st.select_normal = n;
    st.throughput *= bs.weight;
    st.origin = p;
    if (bs.transmitted) {
        st.origin = offset_ray(s.position, -ng);
        media_cross(st.media, s.material, s.front_face);
    }
    // Past a bounce the cone spreads like the lobe (about 1 / sqrt(pdf) radians): a rough
    // bounce sees textures blurred, a mirror keeps the camera's footprint.
    st.cone_spread = max(st.cone_spread, min(inversesqrt(max(bs.pdf, 1e-8)), 1.0));

    if (st.depth + 1u >= RR_START_DEPTH) {
        float survive = min(max_component(st.throughput), 0.95);
        if (survive <= 0.0 || sampler_roulette(smp) >= survive) {
            return false;
        }
        st.throughput /= survive;
    }

    st.depth += 1u;
    return true;
}

#endif
