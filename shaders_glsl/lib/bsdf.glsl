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
//
// Transmission (KHR_materials_transmission). The dielectric base becomes
//   (1 - transmission) (diffuse + specular, as above) + transmission glass
// with glass the rough dielectric of bsdf_dielectric.glsl (exact Fresnel, transmission tinted by
// the base colour, thin-walled or refracting by eta). A convex mix of lobes that each reflect
// and transmit at most 1 conserves energy. glTF's reference layers one specular reflection over
// mix(diffuse, btdf, transmission); the mix differs from it only in using the exact Fresnel for
// the transmissive share's reflection, which keeps the glass lobe's reflection and
// transmission one dielectric (R + T = 1 for a smooth interface, as Mitsuba's and pbrt's).
//
// Clearcoat (KHR_materials_clearcoat): a GGX lobe of the coat's roughness about the coat's own
// normal, with Schlick's Fresnel of IOR 1.5 (F0 0.04, as the extension fixes), weighted by the
// factor, over everything above scaled by 1 - factor E_coat(wo). E_coat is the same upper bound
// of the coat lobe's albedo (ggx_albedo_bound at the coat normal) that layers the diffuse, so
// the coated total stays at most 1 for any wo; the extension's own blend, 1 - factor F(n.v), is
// the smooth-coat limit of the same bound. Like the diffuse's, the bound ignores roughness, so a
// rough coat at grazing angles takes more from below than it reflects (white base, coat
// roughness 1: 0.40 in all at 85 degrees).
//
// Sheen (KHR_materials_sheen), under the coat and over everything else: the Charlie lobe of
// bsdf_sheen.glsl in the colour sheen_color, with the layers below scaled by
// 1 - max(sheen_color) E_sheen(wo), E_sheen an upper bound of its albedo, as the extension defines.
//
// Anisotropy (KHR_materials_anisotropy) stretches the specular lobe (dielectric and metal) along
// the local x axis, which the integrator's shading frame turns to the anisotropy direction:
// alpha_x = mix(alpha, 1, strength^2), alpha_y = alpha. The layering's bound holds for it (its
// albedo with F = 1 is at most 1, and tests/anisotropic_bsdf.rs checks the Schlick part by f64
// quadrature). The glass and the coat stay isotropic, as the extension asks.
//
// Iridescence (KHR_materials_iridescence): the thin film's reflectance (lib/iridescence.glsl) at
// the microfacet's v.h replaces the specular lobe's Schlick Fresnel by the factor, as the
// extension defines, over the dielectric's F0 (ior and specular colour) and over the metal's
// base colour; the dielectric share keeps its specular factor. The transmissive share (the glass
// lobe) mixes the film into its exact Fresnel by the same factor (bsdf_dielectric.glsl), with
// transmission taking what it does not reflect. The film may reflect more than Schlick where
// its interference is constructive, so the diffuse below is layered by the larger of the two
// (the film's reflectance at wo.z in the same Schlick-shaped bound). That is exact for smooth
// surfaces but not a bound for rough ones, whose microfacets see the film at other angles:
// tests/iridescence.rs measures white furnaces up to 1.006, so the "<= 1" above holds for
// iridescent materials only to that. The film's reflectance is capped at 1 per channel (the
// colour-matching integral can leave the Rec. 709 gamut above 1 for saturated colours).
//
// Diffuse transmission (KHR_materials_diffuse_transmission): of the diffuse base under the
// specular layer, the factor's share is a Lambert lobe on the far side in its own colour (not
// the base colour), the rest the diffuse reflection, so with white colours the total is that of
// the opaque base. Specular transmission (the glass lobe) takes its share first, as the
// extension says. The far side is where the path goes on: through a thin wall, or into the
// volume behind (the integrator's medium stack), with no IOR to bend it.
#ifndef VKRT_BSDF_GLSL
#define VKRT_BSDF_GLSL

#include "features.glsl"
#include "ggx.glsl"
#include "iridescence.glsl"
#include "sampling.glsl"

struct BsdfMaterial {
    vec3 base_color;     // linear, textures already applied
    float metallic;
    vec3 specular_color; // KHR_materials_specular specularColorFactor x texture (1 = default)
    float specular;      // specularFactor x texture alpha (1 = default)
    float roughness;     // perceptual glTF roughness; alpha = roughness^2
    float ior;           // 1.5 = default
    float transmission;  // KHR_materials_transmission factor x texture (0 = opaque)
    bool thin_walled;    // no KHR_materials_volume: transmission does not bend
    float eta;           // the far side's IOR over wo's side, for the glass lobe (the integrator's)
    float clearcoat;     // KHR_materials_clearcoat factor x texture (0 = none)
    float clearcoat_roughness;
    vec3 coat_normal;    // in the local frame (z = the shading normal)
    vec3 sheen_color;    // KHR_materials_sheen colour x texture (0 = none)
    float sheen_roughness;
    float anisotropy;    // KHR_materials_anisotropy strength x texture, along local x (0 = none)
    float iridescence;   // KHR_materials_iridescence factor x texture (0 = none)
    float iridescence_ior;
    float iridescence_thickness; // nm
    float diffuse_transmission;  // KHR_materials_diffuse_transmission factor x texture (0 = none)
    vec3 diffuse_transmission_color;
};

const uint VNDF_HEITZ = 0u;
const uint VNDF_CAPS = 1u;

#include "bsdf_dielectric.glsl"
#include "bsdf_sheen.glsl"

// wo reflected about a visible normal m drawn from GGX(alpha); false where m faces away from wo
// or the reflection leaves below the surface (single scattering's energy loss).
bool sample_ggx_reflection(vec3 wo, vec2 alpha, vec2 u, uint vndf_variant, out vec3 wi, out vec3 m) {
    m = vndf_variant == VNDF_CAPS ? sample_vndf_caps_aniso(wo, alpha, u) : sample_vndf_heitz_aniso(wo, alpha, u);
    wi = vec3(0.0, 0.0, 1.0);
    float wo_m = dot(wo, m);
    if (wo_m <= 0.0) {
        return false;
    }
    wi = normalize(2.0 * wo_m * m - wo);
    return wi.z > 0.0;
}

struct BsdfSample {
    vec3 wi;
    float pdf;        // == bsdf_pdf(m, wo, wi); BSDF_DELTA_PDF for an index-matched pass
    vec3 weight;      // bsdf_eval(m, wo, wi) / pdf
    bool transmitted; // wi is on the far side (wi.z < 0)
};

// Everything about a material seen from wo that eval, pdf and sample share.
struct BsdfLobes {
    vec3 f0;       // Schlick F0 and F90 of the specular lobe, dielectric and metal mixed
    vec3 f90;
    vec3 diffuse;  // albedo of the Lambert lobe: (1 - metallic) base (1 - dielectric E_spec bound)
    float alpha;   // the material's GGX width (the glass's; the specular lobe's across anisotropy)
    vec2 spec_alpha; // the specular lobe's widths along local x and y
    float p_spec;  // probability of sampling the specular lobe
    float p_glass; // ... the glass lobe (the diffuse lobe has the rest)
    float glass_weight; // (1 - metallic) transmission
    Glass glass;
    vec3 glass_albedo;  // the glass's reflectance plus transmittance at the normal (an estimate)
    float coat;         // the clearcoat factor
    float coat_albedo;  // the bound of the coat's albedo the layers below are scaled by
    float coat_alpha;
    float p_coat;       // probability of sampling the coat lobe
    vec3 coat_t;        // the coat's frame in the local frame
    vec3 coat_b;
    vec3 coat_n;
    vec3 sheen;         // the sheen lobe's colour, times what the coat leaves it
    float sheen_alpha;
    float sheen_lambda_o; // the sheen's masking Lambda at wo
    vec3 sheen_albedo;  // sheen times its albedo bound
    float p_sheen;      // probability of sampling the sheen lobe
    float iridescence;  // the film's factor (0: Schlick alone)
    float film_ior;
    float film_thickness;
    vec3 film_f0_dielectric; // the bases the film lies on: the dielectric's F0 and the metal's
    vec3 film_f0_metal;
    float film_w_dielectric; // the specular lobe's shares of each (what f0 and f90 sum)
    float film_w_metal;
    vec3 spec_albedo;   // the estimate of the specular lobe's albedo that weighs its choice
    vec3 diffuse_t;     // albedo of the Lambert transmission lobe (diffuse transmission)
    float p_dt;         // probability of sampling it
};

// The Lambert lobe's share of the samples.
float p_diffuse(BsdfLobes l) {
    return 1.0 - l.p_spec - l.p_glass - l.p_coat - l.p_sheen - l.p_dt;
}

// The coat's Fresnel: IOR 1.5.
const float COAT_F0 = 0.04;

vec3 coat_local(BsdfLobes l, vec3 v) {
    return vec3(dot(v, l.coat_t), dot(v, l.coat_b), dot(v, l.coat_n));
}

// f |wi.z| of the coat lobe (without its factor) and its solid-angle pdf, reflection only.
float coat_eval_pdf(BsdfLobes l, vec3 wo, vec3 wi, out float pdf) {
    pdf = 0.0;
    vec3 wo_c = coat_local(l, wo);
    vec3 wi_c = coat_local(l, wi);
    if (wo_c.z <= 0.0 || wi_c.z <= 0.0 || wi.z <= 0.0) {
        return 0.0;
    }
    vec3 h = coat_local(l, normalize(wo + wi));
    float d = ggx_d_vec(h, l.coat_alpha);
    float w = clamp(1.0 - dot(wo_c, h), 0.0, 1.0);
    float w2 = w * w;
    float fresnel = COAT_F0 + (1.0 - COAT_F0) * (w2 * w2 * w);
    pdf = smith_g1(wo_c, l.coat_alpha) * d / (4.0 * wo_c.z);
    // F D G2 / (4 wo_c.z wi_c.z) times the cosine at the coat's own normal: the lobe then
    // reflects at most its albedo bound E_coat, as the layering assumes. (The cosine at the
    // shading normal, as for a normal-mapped BRDF, reflected 1.08 with a white base, the coat
    // normal tilted 17 degrees, at 85 degrees.)
    return fresnel * d * smith_g2(wo_c, wi_c, l.coat_alpha) / (4.0 * wo_c.z);
}

vec3 fresnel_schlick(vec3 f0, vec3 f90, float cos_vh) {
    float w = clamp(1.0 - cos_vh, 0.0, 1.0);
    float w2 = w * w;
    return f0 + (f90 - f0) * (w2 * w2 * w);
}

// The lobes' thin film over a base of F0 `base_f0`, capped at 1 per channel.
vec3 film_over(BsdfLobes l, float cos_vh, vec3 base_f0) {
    return min(vec3(1.0), iridescence_fresnel(1.0, l.film_ior, cos_vh, l.film_thickness, base_f0));
}

// The thin film's reflectance over the specular lobe's two bases, by their shares.
vec3 film_fresnel(BsdfLobes l, float cos_vh) {
    vec3 f = vec3(0.0);
    if (l.film_w_dielectric > 0.0) {
        f += l.film_w_dielectric * film_over(l, cos_vh, l.film_f0_dielectric);
    }
    if (l.film_w_metal > 0.0) {
        f += l.film_w_metal * film_over(l, cos_vh, l.film_f0_metal);
    }
    return f;
}

// The specular lobe's Fresnel at the microfacet's v.h: Schlick, with the film mixed in.
vec3 specular_fresnel(BsdfLobes l, float cos_vh) {
    vec3 schlick = fresnel_schlick(l.f0, l.f90, cos_vh);
    // (Not `!FEATURE_IRIDESCENCE || ...`: spirq cannot evaluate a negated specialization constant.)
    if (FEATURE_IRIDESCENCE && l.iridescence > 0.0) {
        return mix(schlick, film_fresnel(l, cos_vh), l.iridescence);
    }
    return schlick;
}

BsdfLobes bsdf_lobes(BsdfMaterial m, vec3 wo) {
    BsdfLobes l;
    l.alpha = ggx_alpha(m.roughness);
    l.spec_alpha = vec2(l.alpha);
    if (m.anisotropy > 0.0) {
        float s = min(m.anisotropy, 1.0);
        l.spec_alpha.x = mix(l.alpha, 1.0, s * s);
    }
    float r = (m.ior - 1.0) / max(m.ior + 1.0, 1.0e-6);
    vec3 f0_dielectric = min(vec3(r * r) * m.specular_color, vec3(1.0)) * m.specular;
    vec3 f90_dielectric = vec3(m.specular);
    float transmission = clamp(m.transmission, 0.0, 1.0);
    // The coat, and what it leaves the layers below (exactly 1 without a coat).
    l.coat = m.clearcoat;
    l.coat_alpha = ggx_alpha(m.clearcoat_roughness);
    l.coat_t = vec3(1.0, 0.0, 0.0);
    l.coat_b = vec3(0.0, 1.0, 0.0);
    l.coat_n = vec3(0.0, 0.0, 1.0);
    float e_coat = 0.0;
    if (l.coat > 0.0) {
        if (m.coat_normal.z > 0.0 && dot(wo, m.coat_normal) > 0.0) {
            l.coat_n = m.coat_normal;
        }
        onb(l.coat_n, l.coat_t, l.coat_b);
        vec2 coat_bound = ggx_albedo_bound(dot(wo, l.coat_n), m.clearcoat_roughness);
        e_coat = min(1.0, l.coat * (COAT_F0 * coat_bound.x + (1.0 - COAT_F0) * coat_bound.y));
    }
    l.coat_albedo = e_coat;
#ifdef VKRT_PLANTED_COAT_NO_LAYERING
    float below = 1.0; // tests/clearcoat_bsdf.rs: a coat that takes nothing from the base
#else
    float below = 1.0 - e_coat;
#endif
    // The sheen, and what it leaves the layers below (exactly what the coat left without one).
    l.sheen = vec3(0.0);
    l.sheen_alpha = 1.0;
    l.sheen_lambda_o = 0.0;
    l.sheen_albedo = vec3(0.0);
    float sheen_max = max(m.sheen_color.r, max(m.sheen_color.g, m.sheen_color.b));
    if (sheen_max > 0.0) {
        l.sheen = below * m.sheen_color;
        l.sheen_alpha = sheen_alpha(m.sheen_roughness);
        l.sheen_lambda_o = charlie_lambda(wo.z, l.sheen_alpha);
        float e_sheen = sheen_albedo_bound(wo.z, m.sheen_roughness);
        l.sheen_albedo = l.sheen * e_sheen;
#ifndef VKRT_PLANTED_SHEEN_NO_SCALING
        below *= max(0.0, 1.0 - sheen_max * e_sheen);
#endif
    }
    float opaque = (1.0 - m.metallic) * (1.0 - transmission);
    // Schlick is linear in (F0, F90), so the weighted sum of the opaque dielectric's and the
    // metal's specular lobes is one lobe with summed F0 and F90 (glTF's conductor Fresnel has
    // F0 = base, F90 = 1).
    l.f0 = below * (opaque * f0_dielectric + m.metallic * m.base_color);
    l.f90 = below * (opaque * f90_dielectric + vec3(m.metallic));
    vec2 bound = ggx_albedo_bound(wo.z, m.roughness);
    if (l.spec_alpha.x != l.spec_alpha.y) {
        bound.y += GGX_ANISO_SCHLICK_MARGIN;
    }
    vec3 e_dielectric = f0_dielectric * bound.x + (f90_dielectric - f0_dielectric) * bound.y;
    l.iridescence = FEATURE_IRIDESCENCE ? clamp(m.iridescence, 0.0, 1.0) : 0.0;
    l.film_ior = m.iridescence_ior;
    l.film_thickness = m.iridescence_thickness;
    l.film_f0_dielectric = min(vec3(r * r) * m.specular_color, vec3(1.0));
    l.film_f0_metal = m.base_color;
    l.film_w_dielectric = below * opaque * m.specular;
    l.film_w_metal = below * m.metallic;
    vec3 e_lobe = l.f0 * bound.x + (l.f90 - l.f0) * bound.y;
    if (l.iridescence > 0.0) {
        // The film's reflectance at the view angle in the same bound's shape (F0 = F90 = it),
        // each base's evaluated once for both the lobe's estimate and the diffuse's layering.
        vec3 film = vec3(0.0);
        if (l.film_w_dielectric > 0.0) {
            vec3 film_dielectric = film_over(l, wo.z, l.film_f0_dielectric);
            film += l.film_w_dielectric * film_dielectric;
#ifndef VKRT_PLANTED_IRIDESCENCE_NO_LAYERING
            // (Planted, tests/iridescence.rs: the diffuse layered by Schlick alone.)
            vec3 e_film = m.specular * film_dielectric * bound.x;
            e_dielectric = max(e_dielectric, mix(e_dielectric, e_film, l.iridescence));
#endif
        }
        if (l.film_w_metal > 0.0) {
            film += l.film_w_metal * film_over(l, wo.z, l.film_f0_metal);
        }
        e_lobe = mix(e_lobe, film * bound.x, l.iridescence);
    }
    // Diffuse transmission takes its share of the diffuse base below the specular layer, as
    // the extension's mix(diffuse_brdf, diffuse_btdf) inside fresnel_mix does, so the white
    // furnace's total stays that of the opaque base.
    float dt = FEATURE_DIFFUSE_TRANSMISSION ? clamp(m.diffuse_transmission, 0.0, 1.0) : 0.0;
    vec3 under_specular = below * opaque * max(vec3(0.0), 1.0 - e_dielectric);
    l.diffuse = under_specular * (1.0 - dt) * m.base_color;
#ifdef VKRT_PLANTED_DT_NO_LAYERING
    l.diffuse_t = below * opaque * dt * m.diffuse_transmission_color; // tests/diffuse_transmission.rs
#else
    l.diffuse_t = under_specular * dt * m.diffuse_transmission_color;
#endif
    l.glass_weight = below * (1.0 - m.metallic) * transmission;
    l.glass.tint = m.base_color;
    l.glass.eta = m.eta;
    l.glass.fresnel_scale = m.specular;
    l.glass.alpha = l.alpha;
    l.glass.thin = m.thin_walled;
    l.glass.film = l.iridescence;
    l.glass.film_ior = l.film_ior;
    l.glass.film_thickness = l.film_thickness;
    l.glass.film_f0 = l.film_f0_dielectric;
    // Lobe choice by estimated albedo: the same bound for the specular lobe's reflectance, and
    // the glass's reflectance at the normal plus the tinted rest.
    vec3 e_spec = e_lobe;
    l.spec_albedo = e_lobe;
    float w_spec = max(0.0, e_spec.x + e_spec.y + e_spec.z);
    float w_diffuse = max(0.0, l.diffuse.x + l.diffuse.y + l.diffuse.z);
    l.glass_albedo = vec3(0.0);
    if (l.glass_weight > 0.0) {
        vec3 fr = glass_fresnel(l.glass, wo.z);
        l.glass_albedo = l.glass_weight * (fr + (1.0 - fr) * l.glass.tint);
    }
    float w_glass = max(0.0, l.glass_albedo.x + l.glass_albedo.y + l.glass_albedo.z);
    float w_coat = 3.0 * e_coat;
    float w_dt = max(0.0, l.diffuse_t.x + l.diffuse_t.y + l.diffuse_t.z);
    float w_sum = w_spec + w_diffuse + w_glass + w_coat + w_dt;
    l.p_sheen = 0.0;
    if (sheen_max > 0.0) {
        float w_sheen = l.sheen_albedo.x + l.sheen_albedo.y + l.sheen_albedo.z;
        w_sum += w_sheen;
        l.p_sheen = w_sum > 0.0 ? w_sheen / w_sum : 0.0;
    }
    l.p_spec = w_sum > 0.0 ? w_spec / w_sum : 0.0;
    l.p_glass = w_sum > 0.0 ? w_glass / w_sum : 0.0;
    l.p_coat = w_sum > 0.0 ? w_coat / w_sum : 0.0;
    l.p_dt = w_sum > 0.0 ? w_dt / w_sum : 0.0;
    return l;
}

// Solid-angle pdf of the specular lobe's reflected direction, G1(wo) D(m) / (4 wo.z): the visible
// normal density vndf_pdf / (4 wo.m) with wo.m cancelled, m the half vector of (wo, wi).
float bsdf_specular_pdf(vec3 wo, vec3 m, vec2 alpha) {
    return smith_g1_aniso(wo, alpha) * ggx_d_aniso(m, alpha) / (4.0 * wo.z);
}

vec3 bsdf_eval_lobes(BsdfLobes l, vec3 wo, vec3 wi) {
    if (wo.z <= 0.0 || wi.z == 0.0) {
        return vec3(0.0);
    }
    vec3 f = vec3(0.0);
    if (l.glass_weight > 0.0) {
        float glass_pdf;
        f = l.glass_weight * glass_eval_pdf(l.glass, wo, wi, glass_pdf);
    }
    if (wi.z < 0.0) {
        return f + l.diffuse_t * (INV_PI * -wi.z);
    }
    if (l.coat > 0.0) {
        float coat_pdf;
        f += vec3(l.coat * coat_eval_pdf(l, wo, wi, coat_pdf));
    }
    vec3 h = normalize(wo + wi); // wo.z, wi.z > 0: never zero
    if (l.p_sheen > 0.0) {
        f += l.sheen * sheen_eval(wo, wi, h, l.sheen_alpha, l.sheen_lambda_o);
    }
    f += l.diffuse * (INV_PI * wi.z);
    vec3 fresnel = specular_fresnel(l, dot(wo, h));
    // f_spec cos = F D G2 / (4 wo.z wi.z) * wi.z
    f += fresnel * (ggx_d_aniso(h, l.spec_alpha) * smith_g2_aniso(wo, wi, l.spec_alpha) / (4.0 * wo.z));
    return f;
}

float bsdf_pdf_lobes(BsdfLobes l, vec3 wo, vec3 wi) {
    if (wo.z <= 0.0 || wi.z == 0.0) {
        return 0.0;
    }
    float pdf = 0.0;
    if (l.p_glass > 0.0) {
        glass_eval_pdf(l.glass, wo, wi, pdf);
        pdf *= l.p_glass;
    }
    if (wi.z < 0.0) {
        return pdf + l.p_dt * (-wi.z * INV_PI);
    }
    if (l.p_coat > 0.0) {
        float coat_pdf;
        coat_eval_pdf(l, wo, wi, coat_pdf);
        pdf += l.p_coat * coat_pdf;
    }
    if (l.p_sheen > 0.0) {
        pdf += l.p_sheen * sheen_pdf(wi);
    }
    float spec = bsdf_specular_pdf(wo, normalize(wo + wi), l.spec_alpha);
    return pdf + l.p_spec * spec + p_diffuse(l) * (wi.z * INV_PI);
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
    if (wo.z <= 0.0 || wi.z == 0.0) {
        return vec3(0.0);
    }
    vec3 f = vec3(0.0);
    if (l.glass_weight > 0.0 || l.p_glass > 0.0) {
        float glass_pdf;
        f = l.glass_weight * glass_eval_pdf(l.glass, wo, wi, glass_pdf);
        pdf = l.p_glass * glass_pdf;
    }
    if (wi.z < 0.0) {
        pdf += l.p_dt * (-wi.z * INV_PI);
        return f + l.diffuse_t * (INV_PI * -wi.z);
    }
    if (l.coat > 0.0 || l.p_coat > 0.0) {
        float coat_pdf;
        f += vec3(l.coat * coat_eval_pdf(l, wo, wi, coat_pdf));
        pdf += l.p_coat * coat_pdf;
    }
    vec3 h = normalize(wo + wi);
    if (l.p_sheen > 0.0) {
        f += l.sheen * sheen_eval(wo, wi, h, l.sheen_alpha, l.sheen_lambda_o);
        pdf += l.p_sheen * sheen_pdf(wi);
    }
    f += l.diffuse * (INV_PI * wi.z);
    float d = ggx_d_aniso(h, l.spec_alpha);
    vec3 fresnel = specular_fresnel(l, dot(wo, h));
    f += fresnel * (d * smith_g2_aniso(wo, wi, l.spec_alpha) / (4.0 * wo.z));
    float spec = smith_g1_aniso(wo, l.spec_alpha) * d / (4.0 * wo.z);
    pdf += l.p_spec * spec + p_diffuse(l) * (wi.z * INV_PI);
    return f;
}

// A direction some lobe drew, completed as a sample of the whole mixture: its pdf and eval / pdf.
bool bsdf_complete_sample(BsdfLobes l, vec3 wo, vec3 wi, inout BsdfSample s) {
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

// Samples wi from the lobes seen from wo (bsdf_lobes(m, wo), computed once per bounce by the
// integrator and shared with next-event estimation).
bool bsdf_sample_lobes(BsdfLobes l, vec3 wo, vec3 u, uint vndf_variant, out BsdfSample s) {
    s.wi = vec3(0.0, 0.0, 1.0);
    s.pdf = 0.0;
    s.weight = vec3(0.0);
    s.transmitted = false;
    if (wo.z <= 0.0) {
        return false;
    }
    if (u.x >= 1.0 - l.p_glass) {
        // The glass lobe, with u.x stretched back to [0, 1) to choose its event.
        GlassSample g;
        float ug = clamp((u.x - (1.0 - l.p_glass)) / l.p_glass, 0.0, 0.99999994);
        if (!glass_sample(l.glass, wo, vec3(ug, u.yz), vndf_variant, g)) {
            return false;
        }
        s.wi = g.wi;
        s.transmitted = g.transmitted;
        if (g.transmitted && (l.p_dt <= 0.0 || g.pdf >= BSDF_DELTA_PDF)) {
            // Only the glass lobe reaches the far side (or a delta does, which the diffuse
            // transmission cannot): its own weight is the whole one.
            s.pdf = g.pdf >= BSDF_DELTA_PDF ? BSDF_DELTA_PDF : l.p_glass * g.pdf;
            s.weight = g.weight * (l.glass_weight / l.p_glass);
            return s.pdf > 0.0;
        }
        return bsdf_complete_sample(l, wo, g.wi, s);
    }
    if (u.x >= 1.0 - l.p_glass - l.p_dt) {
        // Diffuse transmission: a cosine lobe on the far side.
#ifdef VKRT_PLANTED_DT_UNIFORM
        vec3 wi = sample_uniform_hemisphere(u.yz); // tests/diffuse_transmission.rs: not its pdf
#else
        vec3 wi = sample_cosine_hemisphere(u.yz);
#endif
        wi.z = -wi.z;
        s.transmitted = true;
        return wi.z < 0.0 && bsdf_complete_sample(l, wo, wi, s);
    }
    if (u.x >= l.p_spec && u.x < l.p_spec + l.p_coat) {
        // The coat lobe, about the coat's normal.
        vec3 wo_c = coat_local(l, wo);
        vec3 wi_c, mc;
#ifdef VKRT_PLANTED_COAT_BASE_ALPHA
        float drawn_alpha = l.alpha; // tests/clearcoat_bsdf.rs: drawn with the base's width
#else
        float drawn_alpha = l.coat_alpha;
#endif
        if (wo_c.z <= 0.0 || !sample_ggx_reflection(wo_c, vec2(drawn_alpha), u.yz, vndf_variant, wi_c, mc)) {
            return false;
        }
        vec3 wi = wi_c.x * l.coat_t + wi_c.y * l.coat_b + wi_c.z * l.coat_n;
        return wi.z > 0.0 && bsdf_complete_sample(l, wo, wi, s);
    }
    if (u.x >= l.p_spec + l.p_coat && u.x < l.p_spec + l.p_coat + l.p_sheen) {
#ifdef VKRT_PLANTED_SHEEN_COSINE
        vec3 wi = sample_cosine_hemisphere(u.yz); // tests/sheen_bsdf.rs: not the pdf it claims
#else
        vec3 wi = sample_uniform_hemisphere(u.yz);
#endif
        return wi.z > 0.0 && bsdf_complete_sample(l, wo, wi, s);
    }
    if (u.x < l.p_spec) {
        vec3 wi, mn;
        if (!sample_ggx_reflection(wo, l.spec_alpha, u.yz, vndf_variant, wi, mn)) {
            return false;
        }
        // From the sampled normal, not the recomputed half vector: the tests compare the two.
        float spec_pdf = vndf_pdf_aniso(wo, mn, l.spec_alpha) / (4.0 * dot(wo, mn));
        s.wi = wi;
        s.pdf = l.p_spec * spec_pdf + p_diffuse(l) * (wi.z * INV_PI);
        if (l.p_sheen > 0.0) {
            s.pdf += l.p_sheen * sheen_pdf(wi);
        }
        if (l.p_coat > 0.0) {
            float coat_pdf;
            coat_eval_pdf(l, wo, wi, coat_pdf);
            s.pdf += l.p_coat * coat_pdf;
        }
        if (l.p_glass > 0.0) {
            float glass_pdf;
            glass_eval_pdf(l.glass, wo, wi, glass_pdf);
            s.pdf += l.p_glass * glass_pdf;
        }
        if (!(s.pdf > 0.0)) {
            return false;
        }
        s.weight = bsdf_eval_lobes(l, wo, wi) / s.pdf;
        return true;
    }
    vec3 wi = sample_cosine_hemisphere(u.yz);
    return wi.z > 0.0 && bsdf_complete_sample(l, wo, wi, s);
}

bool bsdf_sample(BsdfMaterial m, vec3 wo, vec3 u, uint vndf_variant, out BsdfSample s) {
    return bsdf_sample_lobes(bsdf_lobes(m, wo), wo, u, vndf_variant, s);
}

#endif
