// The glTF 2.0 metallic-roughness BRDF (glTF spec, Appendix B) with KHR_materials_specular:
// a GGX specular lobe (alpha = roughness^2, height-correlated Smith G2, Schlick Fresnel) over a
// Lambert diffuse base, mixed by metallic. Local shading frame: +Z = shading normal; wo points to
// the viewer, wi to the light; both unit vectors.
//
// Layering. Appendix B's fresnel_mix weights the diffuse by 1 - F(v.h) at the wi being evaluated;
// integrated over wi that is not the energy the specular lobe took (which is the integral of F over
// the visible normals), and with a white base it reflects ~1.12 at alpha 0.3, 89 degrees (F0 0.04).
// Here the diffuse is instead weighted by 1 - E_spec(wo), an upper bound of the dielectric lobe's
// directional albedo from ggx_albedo_bound() ("albedo scaling", as in Dassault's Enterprise PBR
// and Kulla and Conty 2017): 1 - F0 - (F90 - F0) ((1 - wo.z)^5 + 0.003), i.e. Schlick at the
// shading normal. Then for any wo the total albedo is
//   (1 - metallic) (base (1 - bound) + E_spec) + metallic E_metal <= 1   when base <= 1,
// and with specular = 0 the bound is exactly 0, so the BRDF is exactly base (1 - metallic) / pi
// (plus the metal lobe when metallic > 0). The costs: the diffuse weight depends on wo only, so
// the BRDF is not reciprocal (harmless for a unidirectional path tracer); and the bound ignores
// roughness, so rough dielectrics lose diffuse towards grazing that their specular lobe does not
// reflect (F0 0.04, roughness 0.5: diffuse weight 0.59 at 80 degrees where 0.86 would conserve
// energy). A roughness-aware bound would tighten this; it must stay an upper bound.
#ifndef VKRT_BSDF_GLSL
#define VKRT_BSDF_GLSL

#include "ggx.glsl"
#include "sampling.glsl"

struct BsdfMaterial {
    vec3 base_color;     // linear, textures already applied
    float metallic;
    vec3 specular_color; // KHR_materials_specular specularColorFactor x texture (1 = default)
    float specular;      // specularFactor x texture alpha (1 = default)
    float roughness;     // perceptual glTF roughness; alpha = roughness^2
    float ior;           // 1.5 = default
};

const uint VNDF_HEITZ = 0u;
const uint VNDF_CAPS = 1u;

struct BsdfSample {
    vec3 wi;
    float pdf;   // == bsdf_pdf(m, wo, wi)
    vec3 weight; // bsdf_eval(m, wo, wi) / pdf
};

// Everything about a material seen from wo that eval, pdf and sample share.
struct BsdfLobes {
    vec3 f0;       // Schlick F0 and F90 of the specular lobe, dielectric and metal mixed
    vec3 f90;
    vec3 diffuse;  // albedo of the Lambert lobe: (1 - metallic) base (1 - dielectric E_spec bound)
    float alpha;
    float p_spec;  // probability of sampling the specular lobe
};

vec3 fresnel_schlick(vec3 f0, vec3 f90, float cos_vh) {
    float w = clamp(1.0 - cos_vh, 0.0, 1.0);
    float w2 = w * w;
    return f0 + (f90 - f0) * (w2 * w2 * w);
}

BsdfLobes bsdf_lobes(BsdfMaterial m, vec3 wo) {
    BsdfLobes l;
    l.alpha = ggx_alpha(m.roughness);
    float r = (m.ior - 1.0) / max(m.ior + 1.0, 1.0e-6);
    vec3 f0_dielectric = min(vec3(r * r) * m.specular_color, vec3(1.0)) * m.specular;
    vec3 f90_dielectric = vec3(m.specular);
    // Schlick is linear in (F0, F90), so mix(dielectric, metal, metallic) of the two specular
    // lobes is one lobe with mixed F0 and F90 (glTF's conductor Fresnel has F0 = base, F90 = 1).
    l.f0 = mix(f0_dielectric, m.base_color, m.metallic);
    l.f90 = mix(f90_dielectric, vec3(1.0), m.metallic);
    vec2 bound = ggx_albedo_bound(wo.z, m.roughness);
    vec3 e_dielectric = f0_dielectric * bound.x + (f90_dielectric - f0_dielectric) * bound.y;
    l.diffuse = (1.0 - m.metallic) * m.base_color * max(vec3(0.0), 1.0 - e_dielectric);
    // Lobe choice by estimated albedo: the same bound for the specular lobe's reflectance.
    vec3 e_spec = l.f0 * bound.x + (l.f90 - l.f0) * bound.y;
    float w_spec = max(0.0, e_spec.x + e_spec.y + e_spec.z);
    float w_diffuse = max(0.0, l.diffuse.x + l.diffuse.y + l.diffuse.z);
    l.p_spec = w_spec + w_diffuse > 0.0 ? w_spec / (w_spec + w_diffuse) : 0.0;
    return l;
}

// Solid-angle pdf of the specular lobe's reflected direction, G1(wo) D(m) / (4 wo.z): the visible
// normal density vndf_pdf / (4 wo.m) with wo.m cancelled, m the half vector of (wo, wi).
float bsdf_specular_pdf(vec3 wo, vec3 m, float alpha) {
    return smith_g1(wo, alpha) * ggx_d_vec(m, alpha) / (4.0 * wo.z);
}

vec3 bsdf_eval_lobes(BsdfLobes l, vec3 wo, vec3 wi) {
    if (wo.z <= 0.0 || wi.z <= 0.0) {
        return vec3(0.0);
    }
    vec3 f = l.diffuse * (INV_PI * wi.z);
    vec3 h = normalize(wo + wi); // wo.z, wi.z > 0: never zero
    vec3 fresnel = fresnel_schlick(l.f0, l.f90, dot(wo, h));
    // f_spec cos = F D G2 / (4 wo.z wi.z) * wi.z
    f += fresnel * (ggx_d_vec(h, l.alpha) * smith_g2(wo, wi, l.alpha) / (4.0 * wo.z));
    return f;
}

float bsdf_pdf_lobes(BsdfLobes l, vec3 wo, vec3 wi) {
    if (wo.z <= 0.0 || wi.z <= 0.0) {
        return 0.0;
    }
    float spec = bsdf_specular_pdf(wo, normalize(wo + wi), l.alpha);
    return l.p_spec * spec + (1.0 - l.p_spec) * (wi.z * INV_PI);
}

vec3 bsdf_eval(BsdfMaterial m, vec3 wo, vec3 wi) {
    return bsdf_eval_lobes(bsdf_lobes(m, wo), wo, wi);
}

float bsdf_pdf(BsdfMaterial m, vec3 wo, vec3 wi) {
    return bsdf_pdf_lobes(bsdf_lobes(m, wo), wo, wi);
}

// The probability that bsdf_sample picks the specular lobe from wo (for tests and diagnostics).
float bsdf_specular_probability(BsdfMaterial m, vec3 wo) {
    return bsdf_lobes(m, wo).p_spec;
}

// eval and pdf of one direction together, sharing the half vector and D(h): the same values as
// bsdf_eval_lobes and bsdf_pdf_lobes, bit for bit.
vec3 bsdf_eval_pdf_lobes(BsdfLobes l, vec3 wo, vec3 wi, out float pdf) {
    pdf = 0.0;
    if (wo.z <= 0.0 || wi.z <= 0.0) {
        return vec3(0.0);
    }
    vec3 f = l.diffuse * (INV_PI * wi.z);
    vec3 h = normalize(wo + wi);
    float d = ggx_d_vec(h, l.alpha);
    vec3 fresnel = fresnel_schlick(l.f0, l.f90, dot(wo, h));
    f += fresnel * (d * smith_g2(wo, wi, l.alpha) / (4.0 * wo.z));
    float spec = smith_g1(wo, l.alpha) * d / (4.0 * wo.z);
    pdf = l.p_spec * spec + (1.0 - l.p_spec) * (wi.z * INV_PI);
    return f;
}

// Samples wi from the lobes seen from wo (bsdf_lobes(m, wo), computed once per bounce by the
// integrator and shared with next-event estimation).
bool bsdf_sample_lobes(BsdfLobes l, vec3 wo, vec3 u, uint vndf_variant, out BsdfSample s) {
    s.wi = vec3(0.0, 0.0, 1.0);
    s.pdf = 0.0;
    s.weight = vec3(0.0);
    if (wo.z <= 0.0) {
        return false;
    }
    if (u.x < l.p_spec) {
        vec3 mn = vndf_variant == VNDF_CAPS ? sample_vndf_caps(wo, l.alpha, u.yz)
                                            : sample_vndf_heitz(wo, l.alpha, u.yz);
        float wo_m = dot(wo, mn);
        if (wo_m <= 0.0) {
            return false;
        }
        vec3 wi = normalize(2.0 * wo_m * mn - wo);
        if (wi.z <= 0.0) {
            return false; // reflected below the surface: the single-scattering energy loss
        }
        // From the sampled normal, not the recomputed half vector: the tests compare the two.
        float spec_pdf = vndf_pdf(wo, mn, l.alpha) / (4.0 * wo_m);
        s.wi = wi;
        s.pdf = l.p_spec * spec_pdf + (1.0 - l.p_spec) * (wi.z * INV_PI);
        if (!(s.pdf > 0.0)) {
            return false;
        }
        s.weight = bsdf_eval_lobes(l, wo, wi) / s.pdf;
        return true;
    }
    vec3 wi = sample_cosine_hemisphere(u.yz);
    if (wi.z <= 0.0) {
        return false;
    }
    float pdf;
    vec3 f = bsdf_eval_pdf_lobes(l, wo, wi, pdf);
    s.wi = wi;
    s.pdf = pdf;
    if (!(s.pdf > 0.0)) {
        return false;
    }
    s.weight = f / s.pdf;
    return true;
}

bool bsdf_sample(BsdfMaterial m, vec3 wo, vec3 u, uint vndf_variant, out BsdfSample s) {
    return bsdf_sample_lobes(bsdf_lobes(m, wo), wo, u, vndf_variant, s);
}

#endif
