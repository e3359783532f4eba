// Runs the renderer's layered material (lib/bsdf.glsl: the glass of lib/bsdf_dielectric.glsl, the
// clearcoat, the sheen, anisotropy) for tests/glass_bsdf.rs, tests/clearcoat_bsdf.rs,
// tests/sheen_bsdf.rs, tests/anisotropic_bsdf.rs, tests/iridescence.rs and
// tests/diffuse_transmission.rs. One vec4 an invocation; a sample
// or a pair spans several invocations, which redraw the same numbers (the generator is seeded by
// the sample's index).

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "bsdf.glsl"
#include "rng.glsl"

const uint MODE_SAMPLE = 0u;  // sample k = i / 3: (wi, flags: 0 failed, 1 reflected, 2 transmitted),
                              // (weight, pdf), (bsdf_eval(wi), bsdf_pdf(wi))
const uint MODE_PAIRS = 1u;   // pair k = i / 4 of random directions wo (z > 0), wi (anywhere):
                              // (wo, 0), (wi, 0), (f(wo, wi) |wi.z|, pdf), and the same seen
                              // from the other side: wo' = mirror(wi), wi' = mirror(wo), eta' = 1/eta
const uint MODE_LOBES = 3u;   // (p_spec, p_coat, p_glass, p_sheen) seen from wo, and next
                              // (p_dt, 0, 0, 0)
const uint MODE_SHEEN = 4u;   // (the sheen's albedo bound x its colour's red, its Lambda at wo,
                              //  p_sheen, 0) seen from wo
const uint MODE_FURNACE = 2u; // (mean weight.r, mean weight.r x eta^2 where transmitted,
                              //  fraction transmitted, fraction failed) over FURNACE_SAMPLES

const uint FURNACE_SAMPLES = 256u;

layout(push_constant, std430) uniform GlassTestParams {
    vec4 wo_roughness;      // view direction (MODE_SAMPLE, MODE_FURNACE), roughness
    vec4 base_metallic;
    vec4 ior_eta_transmission_specular;
    vec4 coat;              // clearcoat factor, its roughness, the coat normal's tilt (radians, about y)
    vec4 sheen;             // sheen colour, its roughness
    vec4 anisotropy;        // strength (along local x); iridescence factor, film IOR, thickness (nm)
    vec4 diffuse_transmission; // colour, factor
    uint mode;
    uint variant;           // VNDF_HEITZ, VNDF_CAPS
    uint thin;              // 1: thin-walled
    uint seed;
} params;

layout(set = SET_PASS, binding = 0, std430) writeonly buffer Records { vec4 records[]; };

BsdfMaterial material(float eta) {
    BsdfMaterial m;
    m.base_color = params.base_metallic.rgb;
    m.metallic = params.base_metallic.w;
    m.specular_color = vec3(1.0);
    m.specular = params.ior_eta_transmission_specular.w;
    m.roughness = params.wo_roughness.w;
    m.ior = params.ior_eta_transmission_specular.x;
    m.transmission = params.ior_eta_transmission_specular.z;
    m.thin_walled = params.thin != 0u;
    m.eta = eta;
    m.clearcoat = params.coat.x;
    m.clearcoat_roughness = params.coat.y;
    m.coat_normal = vec3(sin(params.coat.z), 0.0, cos(params.coat.z));
    m.sheen_color = params.sheen.rgb;
    m.sheen_roughness = params.sheen.w;
    m.anisotropy = params.anisotropy.x;
    m.iridescence = params.anisotropy.y;
    m.iridescence_ior = params.anisotropy.z;
    m.iridescence_thickness = params.anisotropy.w;
    m.diffuse_transmission = params.diffuse_transmission.w;
    m.diffuse_transmission_color = params.diffuse_transmission.rgb;
    return m;
}

vec3 rng_next3(inout Rng rng) {
    vec2 a = rng_next2(rng);
    return vec3(a, rng_next(rng));
}

vec3 uniform_sphere(vec2 u) {
    float z = 1.0 - 2.0 * u.x;
    float r = sqrt(max(0.0, 1.0 - z * z));
    float phi = 2.0 * PI * u.y;
    return vec3(r * cos(phi), r * sin(phi), z);
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    float eta = params.ior_eta_transmission_specular.y;
    vec4 r = vec4(0.0);
    if (params.mode == MODE_SAMPLE) {
        uint k = i / 3u;
        Rng rng = rng_init(k, 0u, params.seed);
        BsdfMaterial m = material(eta);
        vec3 wo = params.wo_roughness.xyz;
        BsdfSample s;
        bool ok = bsdf_sample(m, wo, rng_next3(rng), params.variant, s);
        uint part = i % 3u;
        if (part == 0u) {
            r = vec4(s.wi, ok ? (s.transmitted ? 2.0 : 1.0) : 0.0);
        } else if (part == 1u) {
            r = vec4(s.weight, s.pdf);
        } else {
            r = vec4(bsdf_eval(m, wo, s.wi), bsdf_pdf(m, wo, s.wi));
        }
    } else if (params.mode == MODE_PAIRS) {
        uint k = i / 4u;
        Rng rng = rng_init(k, 1u, params.seed);
        vec3 wo = uniform_sphere(rng_next2(rng));
        wo.z = abs(wo.z);
        vec3 wi = uniform_sphere(rng_next2(rng));
        uint part = i % 4u;
        if (part == 0u) {
            r = vec4(wo, 0.0);
        } else if (part == 1u) {
            r = vec4(wi, 0.0);
        } else if (part == 2u) {
            BsdfMaterial m = material(eta);
            r = vec4(bsdf_eval(m, wo, wi), bsdf_pdf(m, wo, wi));
        } else {
            // The reverse path seen from wi's side: that side's frame has z turned around when wi
            // is on the far side, and the far side is then wo's.
            bool far = wi.z < 0.0;
            vec3 wo2 = far ? vec3(wi.xy, -wi.z) : wi;
            vec3 wi2 = far ? vec3(wo.xy, -wo.z) : wo;
            BsdfMaterial m = material(far && params.thin == 0u ? 1.0 / eta : eta);
            r = vec4(bsdf_eval(m, wo2, wi2), bsdf_pdf(m, wo2, wi2));
        }
    } else if (params.mode == MODE_SHEEN) {
        BsdfLobes l = bsdf_lobes(material(eta), params.wo_roughness.xyz);
        r = vec4(l.sheen_albedo.r, l.sheen_lambda_o, l.p_sheen, 0.0);
    } else if (params.mode == MODE_LOBES) {
        BsdfLobes l = bsdf_lobes(material(eta), params.wo_roughness.xyz);
        r = i == 0u ? vec4(l.p_spec, l.p_coat, l.p_glass, l.p_sheen) : vec4(l.p_dt, 0.0, 0.0, 0.0);
    } else {
        Rng rng = rng_init(i, 2u, params.seed);
        BsdfMaterial m = material(eta);
        vec3 wo = params.wo_roughness.xyz;
        float sum = 0.0, unscaled = 0.0, transmitted = 0.0, failed = 0.0;
        for (uint k = 0u; k < FURNACE_SAMPLES; ++k) {
            BsdfSample s;
            if (bsdf_sample(m, wo, rng_next3(rng), params.variant, s)) {
                sum += s.weight.r;
                float scale = s.transmitted && params.thin == 0u ? eta * eta : 1.0;
                unscaled += s.weight.r * scale;
                transmitted += s.transmitted ? 1.0 : 0.0;
            } else {
                failed += 1.0;
            }
        }
        r = vec4(sum, unscaled, transmitted, failed) / float(FURNACE_SAMPLES);
    }
    records[i] = r;
}
