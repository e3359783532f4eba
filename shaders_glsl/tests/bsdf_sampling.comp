#version 460
// Runs the renderer's own BSDF code (lib/bsdf.glsl, lib/ggx.glsl) for tests/bsdf_sampling.rs:
// visible-normal samples, full BSDF samples with the pdf and value evaluated separately, and
// white-furnace albedo estimates, and bsdf_eval / bsdf_pdf at points given in an input buffer.
// Four vec4 records per invocation.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "bsdf.glsl"
#include "rng.glsl"

const uint MODE_VNDF = 0u;    // r0 = (m, 1), r1.x = vndf_pdf(wo, m)
const uint MODE_BSDF = 1u;    // r0 = (wi, ok), r1 = (weight, pdf), r2 = (eval, pdf evaluated),
                              // r3 = (Lambert eval, p_spec)
const uint MODE_FURNACE = 2u; // r0 = (mean weight over FURNACE_SAMPLES, fraction rejected)
const uint MODE_EVAL = 3u;    // point i = points[4i .. 4i+3] (see Points): r0 = (bsdf_eval, bsdf_pdf),
                              // r1.x = bsdf_specular_probability, r2 = both from
                              // bsdf_eval_pdf_lobes (what the integrator calls)

// The planted bug for the VNDF mode: samples D(m) cos(theta_m), forgetting G1 and wo.m.
const uint VNDF_PLANTED_NO_G1 = 2u;

// The furnace grid, mirrored in tests/bsdf_sampling.rs: invocation i estimates cell i % cells.
const uint FURNACE_SAMPLES = 64u;
const uint FURNACE_ROUGHNESS = 6u;
const uint FURNACE_ANGLES = 6u;
const float furnace_roughness[FURNACE_ROUGHNESS] = float[](0.0, 0.1, 0.25, 0.5, 0.75, 1.0);
const float furnace_degrees[FURNACE_ANGLES] = float[](0.0, 30.0, 60.0, 75.0, 85.0, 89.0);

layout(push_constant, std430) uniform BsdfTestParams {
    vec4 wo_alpha;       // view direction (MODE_VNDF, MODE_BSDF), GGX alpha (MODE_VNDF)
    vec4 base_metallic;
    vec4 specular_color_specular;
    vec4 roughness_ior;  // x roughness (ignored by MODE_FURNACE), y ior
    uint mode;
    uint variant;        // VNDF_HEITZ, VNDF_CAPS (or VNDF_PLANTED_NO_G1 in MODE_VNDF)
    uint count;          // invocations
    uint seed;
} params;

layout(set = SET_PASS, binding = 0, std430) writeonly buffer Records { vec4 records[]; };
// MODE_EVAL's inputs, four vec4s a point: (wo, roughness), (wi, ior), (base_color, metallic),
// (specular_color, specular). Every mode binds it; only MODE_EVAL reads it.
layout(set = SET_PASS, binding = 1, std430) readonly buffer Points { vec4 points[]; };

vec3 sample_planted_no_g1(float alpha, vec2 u) {
    // tan^2(theta) = alpha^2 u / (1 - u) inverts the CDF of D(m) cos(theta_m).
    float cos2 = 1.0 / (1.0 + alpha * alpha * u.x / (1.0 - u.x));
    float sin_t = sqrt(max(0.0, 1.0 - cos2));
    float phi = 2.0 * PI * u.y;
    return vec3(sin_t * cos(phi), sin_t * sin(phi), sqrt(cos2));
}

BsdfMaterial material(float roughness) {
    BsdfMaterial m;
    m.base_color = params.base_metallic.rgb;
    m.metallic = params.base_metallic.w;
    m.specular_color = params.specular_color_specular.rgb;
    m.specular = params.specular_color_specular.w;
    m.roughness = roughness;
    m.ior = params.roughness_ior.y;
    m.transmission = 0.0;
    m.thin_walled = true;
    m.eta = m.ior;
    m.clearcoat = 0.0;
    m.clearcoat_roughness = 0.0;
    m.coat_normal = vec3(0.0, 0.0, 1.0);
    m.sheen_color = vec3(0.0);
    m.sheen_roughness = 0.0;
    m.anisotropy = 0.0;
    m.iridescence = 0.0;
    m.iridescence_ior = 1.3;
    m.iridescence_thickness = 400.0;
    m.diffuse_transmission = 0.0;
    m.diffuse_transmission_color = vec3(1.0);
    return m;
}

vec3 rng_next3(inout Rng rng) {
    vec2 a = rng_next2(rng);
    return vec3(a, rng_next(rng));
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.count) {
        return;
    }
    Rng rng = rng_init(i, 0u, params.seed);
    vec3 wo = params.wo_alpha.xyz;
    vec4 r0 = vec4(0.0), r1 = vec4(0.0), r2 = vec4(0.0), r3 = vec4(0.0);
    if (params.mode == MODE_VNDF) {
        float alpha = params.wo_alpha.w;
        vec2 u = rng_next2(rng);
        vec3 m;
        if (params.variant == VNDF_CAPS) {
            m = sample_vndf_caps(wo, alpha, u);
        } else if (params.variant == VNDF_PLANTED_NO_G1) {
            m = sample_planted_no_g1(alpha, u);
        } else {
            m = sample_vndf_heitz(wo, alpha, u);
        }
        r0 = vec4(m, 1.0);
        r1.x = vndf_pdf(wo, m, alpha);
    } else if (params.mode == MODE_BSDF) {
        BsdfMaterial m = material(params.roughness_ior.x);
        BsdfSample s;
        bool ok = bsdf_sample(m, wo, rng_next3(rng), params.variant, s);
        r0 = vec4(s.wi, ok ? 1.0 : 0.0);
        r1 = vec4(s.weight, s.pdf);
        r2 = vec4(bsdf_eval(m, wo, s.wi), bsdf_pdf(m, wo, s.wi));
        // The Lambert BRDF base_color cos / pi, written as bsdf_eval writes its diffuse term, so
        // specular = 0 can be checked for exact equality.
        r3 = vec4(m.base_color * (INV_PI * max(s.wi.z, 0.0)), bsdf_specular_probability(m, wo));
    } else if (params.mode == MODE_EVAL) {
        vec4 p0 = points[4u * i + 0u];
        vec4 p1 = points[4u * i + 1u];
        vec4 p2 = points[4u * i + 2u];
        vec4 p3 = points[4u * i + 3u];
        BsdfMaterial m;
        m.base_color = p2.rgb;
        m.metallic = p2.w;
        m.specular_color = p3.rgb;
        m.specular = p3.w;
        m.roughness = p0.w;
        m.ior = p1.w;
        m.transmission = 0.0;
        m.thin_walled = true;
        m.eta = m.ior;
        m.clearcoat = 0.0;
        m.clearcoat_roughness = 0.0;
        m.coat_normal = vec3(0.0, 0.0, 1.0);
        m.sheen_color = vec3(0.0);
        m.sheen_roughness = 0.0;
        m.anisotropy = 0.0;
        m.iridescence = 0.0;
        m.iridescence_ior = 1.3;
        m.iridescence_thickness = 400.0;
        m.diffuse_transmission = 0.0;
        m.diffuse_transmission_color = vec3(1.0);
        r0 = vec4(bsdf_eval(m, p0.xyz, p1.xyz), bsdf_pdf(m, p0.xyz, p1.xyz));
        r1.x = bsdf_specular_probability(m, p0.xyz);
        float fused_pdf;
        vec3 fused = bsdf_eval_pdf_lobes(bsdf_lobes(m, p0.xyz), p0.xyz, p1.xyz, fused_pdf);
        r2 = vec4(fused, fused_pdf);
    } else {
        uint cell = i % (FURNACE_ROUGHNESS * FURNACE_ANGLES);
        BsdfMaterial m = material(furnace_roughness[cell % FURNACE_ROUGHNESS]);
        float theta = radians(furnace_degrees[cell / FURNACE_ROUGHNESS]);
        wo = vec3(sin(theta), 0.0, cos(theta));
        vec3 sum = vec3(0.0);
        uint rejected = 0u;
        for (uint k = 0u; k < FURNACE_SAMPLES; ++k) {
            BsdfSample s;
            if (bsdf_sample(m, wo, rng_next3(rng), params.variant, s)) {
                sum += s.weight;
            } else {
                rejected += 1u;
            }
        }
        r0 = vec4(sum / float(FURNACE_SAMPLES), float(rejected) / float(FURNACE_SAMPLES));
    }
    records[4u * i + 0u] = r0;
    records[4u * i + 1u] = r1;
    records[4u * i + 2u] = r2;
    records[4u * i + 3u] = r3;
}
