// The rough dielectric BSDF of Walter, Marschner, Li and Torrance 2007 ("Microfacet Models for
// Refraction through Rough Surfaces"): GGX, the height-correlated Smith G2, visible-normal
// sampling, and the exact unpolarised Fresnel reflectance of a dielectric interface, as
// KHR_materials_transmission's glass. Thin-walled (no KHR_materials_volume) it transmits without
// bending: the microfacet reflection mirrored through the surface, so a pane or a leaf passes an
// unshifted (if blurred) image while keeping the same Fresnel split.
//
// Local frame: +Z on wo's side (the integrator flips the shading normal to the ray's side), so
// wo.z > 0; reflection has wi.z > 0, transmission wi.z < 0. eta = eta_t / eta_i: the far side's
// IOR over wo's side (1.5 entering glass from air, 1/1.5 leaving it). Values are f |wi.z|, in
// radiance: transmission carries pbrt's and Mitsuba's 1 / eta^2 (radiance is compressed into the
// denser medium's smaller solid angle and expands leaving it); a closed object undoes it.
//
// KHR_materials_iridescence's film lies on the glass too: its reflectance (lib/iridescence.glsl,
// the extension's formula over the glass's F0) replaces the exact Fresnel by the factor, per
// channel, and transmission takes the rest, so reflection plus transmission stays 1 in every
// channel. The event is then chosen by the mean of the three channels' reflectances and each
// event weighted by its channel's share over that probability. The film is on the surface's
// outside; from inside a volume it is seen at the refracted angle outside, where a lossless
// stack reflects the same (and past the critical angle everything reflects, film or not).
#ifndef VKRT_BSDF_DIELECTRIC_GLSL
#define VKRT_BSDF_DIELECTRIC_GLSL

#include "features.glsl"
#include "ggx.glsl"
#include "iridescence.glsl"

// |eta - 1| below this is an index-matched interface: light passes straight through, a delta
// the integrator follows without weighting against light sampling (no rough lobe is defined
// there: Walter's half vector eta wi + wo vanishes).
const float GLASS_INDEX_MATCHED = 1.0e-3;
// The pdf that marks a sampled delta direction (power_heuristic(DELTA_PDF, p) = 1 for any
// finite p; the ray cone does not spread).
const float BSDF_DELTA_PDF = 1.0e30;

// Fresnel reflectance of unpolarised light arriving at cos_i (> 0) from the eta_i side; 1 past
// the critical angle.
float fresnel_dielectric(float cos_i, float eta) {
    float c = clamp(cos_i, 0.0, 1.0);
    float sin2_t = (1.0 - c * c) / (eta * eta);
    if (sin2_t >= 1.0) {
        return 1.0;
    }
    float cos_t = sqrt(1.0 - sin2_t);
    float r_parl = (eta * c - cos_t) / (eta * c + cos_t);
    float r_perp = (c - eta * cos_t) / (c + eta * cos_t);
    return 0.5 * (r_parl * r_parl + r_perp * r_perp);
}

// The refracted direction of wo through a facet m (dot(wo, m) > 0); false on total internal
// reflection.
bool refract_through(vec3 wo, vec3 m, float eta, out vec3 wt) {
    float c = dot(wo, m);
    float sin2_t = max(0.0, 1.0 - c * c) / (eta * eta);
    wt = vec3(0.0);
    if (sin2_t >= 1.0) {
        return false;
    }
    float cos_t = sqrt(1.0 - sin2_t);
    wt = -wo / eta + (c / eta - cos_t) * m;
    return true;
}

// The glass's masking-shadowing: height-correlated G2 (Heitz 2014), as pbrt-v4's dielectric and
// vkrt's reflection use, for a pair on either side (Lambda depends on z^2 only). Mitsuba 3's
// roughdielectric uses the separable G1(wo) G1(wi) instead, darker at grazing angles (4% at
// cos 0.1 for alpha 0.25); VKRT_TEST_SEPARABLE_G switches to it (and the reflection's, in
// ggx.glsl) so tests/glass_mitsuba.rs can compare like with like.
float glass_g2(vec3 wo, vec3 wi, float alpha) {
#ifdef VKRT_TEST_SEPARABLE_G
    return 1.0 / ((1.0 + ggx_lambda(wo, alpha)) * (1.0 + ggx_lambda(wi, alpha)));
#endif
    return 1.0 / (1.0 + ggx_lambda(wo, alpha) + ggx_lambda(wi, alpha));
}

struct Glass {
    vec3 tint;            // what transmission multiplies (glTF: the base colour)
    float eta;
    float fresnel_scale;  // KHR_materials_specular's factor on the reflectance
    float alpha;
    bool thin;
    float film;           // KHR_materials_iridescence's factor (0: the exact Fresnel alone)
    float film_ior;
    float film_thickness; // nm
    vec3 film_f0;         // the glass's F0 under the film (its IOR and specular colour)
};

float glass_reflectance(Glass g, float cos_om) {
    return min(1.0, g.fresnel_scale * fresnel_dielectric(cos_om, g.eta));
}

bool glass_index_matched(Glass g) {
    return !g.thin && abs(g.eta - 1.0) < GLASS_INDEX_MATCHED;
}

// Whether the film changes the glass's Fresnel. Not at an index-matched interface: that is a
// straight pass, sampled as a delta with no reflection, so a film there would be evaluated
// (by light sampling) but never sampled.
bool glass_has_film(Glass g) {
#ifdef VKRT_PLANTED_GLASS_NO_FILM
    return false; // (Planted, tests/iridescent_glass.rs: the glass without its film.)
#endif
    return FEATURE_IRIDESCENCE && g.film > 0.0 && !glass_index_matched(g);
}

// The reflectance per channel at a facet seen at cos_om: the exact Fresnel, with the film mixed
// in by its factor.
vec3 glass_fresnel(Glass g, float cos_om) {
    float fr = glass_reflectance(g, cos_om);
    if (glass_has_film(g) && fr < 1.0) {
        // The angle on the film's side: cos_om itself unless wo is inside the volume (eta < 1).
        float c = clamp(cos_om, 0.0, 1.0);
        if (!g.thin && g.eta < 1.0) {
            c = sqrt(max(0.0, 1.0 - (1.0 - c * c) / (g.eta * g.eta)));
        }
        vec3 film = iridescence_fresnel(1.0, g.film_ior, c, g.film_thickness, g.film_f0);
        film = min(vec3(1.0), g.fresnel_scale * film);
        return mix(vec3(fr), film, g.film);
    }
    return vec3(fr);
}

// The probability of choosing reflection given the channels' reflectances: their mean, or,
// without a film (three equal channels), the reflectance itself, bit for bit as before the film
// (the reference images are bit-exact).
float glass_reflect_probability(Glass g, vec3 f) {
    return glass_has_film(g) ? (f.x + f.y + f.z) / 3.0 : f.x;
}


// The mirror image through the surface plane of a thin-walled transmission direction: the
// reflection it was made from.
vec3 glass_thin_unfold(vec3 wi) {
    return vec3(wi.xy, -wi.z);
}

// The radiance scale across a refraction, 1 / eta^2 (VKRT_PLANTED_GLASS_NO_ETA2:
// tests/glass_bsdf.rs shows that dropping it is seen).
float glass_radiance_scale(float eta) {
#ifdef VKRT_PLANTED_GLASS_NO_ETA2
    return 1.0;
#endif
    return 1.0 / (eta * eta);
}

// f |wi.z| of the lobe and its solid-angle pdf given the lobe is chosen.
vec3 glass_eval_pdf(Glass g, vec3 wo, vec3 wi, out float pdf) {
    pdf = 0.0;
    if (wo.z <= 0.0 || wi.z == 0.0) {
        return vec3(0.0);
    }
    bool reflected = wi.z > 0.0;
    if (reflected || g.thin) {
        vec3 wr = reflected ? wi : glass_thin_unfold(wi);
        vec3 h = normalize(wo + wr);
        float woh = dot(wo, h);
        if (woh <= 0.0 || dot(wr, h) <= 0.0) {
            return vec3(0.0);
        }
        vec3 fr = glass_fresnel(g, woh);
        float pr = glass_reflect_probability(g, fr);
        vec3 event = reflected ? fr : 1.0 - fr;
        float d = ggx_d_vec(h, g.alpha);
        // As the specular lobe: D G2 / (4 wo.z wr.z) times |wi.z| = wr.z; pdf G1 D / (4 wo.z).
        pdf = (reflected ? pr : 1.0 - pr) * smith_g1(wo, g.alpha) * d / (4.0 * wo.z);
        vec3 f = event * d * glass_g2(wo, wr, g.alpha) / (4.0 * wo.z);
        return reflected ? f : g.tint * f;
    }
    if (glass_index_matched(g)) {
        return vec3(0.0); // a delta: only sampling finds it
    }
    // Walter's generalised half vector, turned to wo's side.
    vec3 h = g.eta * wi + wo;
    if (dot(h, h) <= 0.0) {
        return vec3(0.0);
    }
    h = normalize(h);
    if (h.z < 0.0) {
        h = -h;
    }
    float woh = dot(wo, h);
    float wih = dot(wi, h);
    if (woh <= 0.0 || wih >= 0.0) {
        return vec3(0.0); // a facet seen from behind by one of the two directions
    }
    vec3 fr = glass_fresnel(g, woh);
    vec3 ft = 1.0 - fr;
    float denom = wih + woh / g.eta;
    float denom2 = denom * denom;
    float d = ggx_d_vec(h, g.alpha);
    // dh/dwi = |wi.h| / (wi.h + wo.h / eta)^2 (Walter eq. 17 in pbrt-v4's form).
    pdf = (1.0 - glass_reflect_probability(g, fr)) * vndf_pdf(wo, h, g.alpha) * (-wih / denom2);
    vec3 f = ft * d * glass_g2(wo, wi, g.alpha) * (-wih) * woh / (wo.z * denom2) * glass_radiance_scale(g.eta);
    return g.tint * f;
}

struct GlassSample {
    vec3 wi;
    float pdf;        // given the lobe is chosen (BSDF_DELTA_PDF for an index-matched pass)
    vec3 weight;      // f |wi.z| / pdf, from the sampled facet (exact, with no D to cancel)
    bool transmitted;
};

// `u.x` chooses reflection or transmission by the facet's reflectance, `u.yz` the facet.
bool glass_sample(Glass g, vec3 wo, vec3 u, uint vndf_variant, out GlassSample s) {
    s.wi = vec3(0.0, 0.0, 1.0);
    s.pdf = 0.0;
    s.weight = vec3(0.0);
    s.transmitted = false;
    if (wo.z <= 0.0) {
        return false;
    }
    if (glass_index_matched(g)) {
        // No reflection, no bending: a straight pass (Fresnel 0 at eta 1).
        s.wi = -wo;
        s.pdf = BSDF_DELTA_PDF;
        s.weight = g.tint;
        s.transmitted = true;
        return true;
    }
    vec3 m = vndf_variant == VNDF_CAPS ? sample_vndf_caps(wo, g.alpha, u.yz) : sample_vndf_heitz(wo, g.alpha, u.yz);
    float wom = dot(wo, m);
    if (wom <= 0.0) {
        return false;
    }
    vec3 fr = glass_fresnel(g, wom);
    float pr = glass_reflect_probability(g, fr);
    float vndf = vndf_pdf(wo, m, g.alpha);
    float g1 = smith_g1(wo, g.alpha);
    if (u.x < pr || g.thin) {
        vec3 wr = normalize(2.0 * wom * m - wo);
        if (wr.z <= 0.0) {
            return false;
        }
        bool reflect = u.x < pr;
        float p_event = reflect ? pr : 1.0 - pr;
        vec3 event = reflect ? fr : 1.0 - fr;
        s.wi = reflect ? wr : glass_thin_unfold(wr);
        s.pdf = p_event * vndf / (4.0 * wom);
        // f |wi.z| / pdf = event D G2 / (4 wo.z) / (p_event G1 wo.m D / (wo.z 4 wo.m))
        //                = (event / p_event) G2 / G1; without a film event = p_event, and the
        // ratio is left out rather than computed (a GPU's division need not give exactly 1).
        vec3 split = glass_has_film(g) ? event / p_event : vec3(1.0);
        vec3 w = split * (glass_g2(wo, wr, g.alpha) / g1);
        s.weight = reflect ? w : g.tint * w;
        s.transmitted = !reflect;
        return s.pdf > 0.0;
    }
    vec3 wt;
#ifdef VKRT_PLANTED_GLASS_SNELL_INVERTED
    if (!refract_through(wo, m, 1.0 / g.eta, wt)) {
#else
    if (!refract_through(wo, m, g.eta, wt)) {
#endif
        return false; // the reflectance was 1 unless fresnel_scale < 1: that share is lost
    }
    wt = normalize(wt);
    float wim = dot(wt, m);
    if (wt.z >= 0.0 || wim >= 0.0) {
        return false;
    }
    float denom = wim + wom / g.eta;
    s.wi = wt;
    s.pdf = (1.0 - pr) * vndf * (-wim / (denom * denom));
    // f |wi.z| / pdf = (1 - F) / (1 - pr) G2 / (G1 eta^2): D and the Jacobian cancel (and the
    // ratio without a film, as above).
    vec3 split = glass_has_film(g) ? (1.0 - fr) / (1.0 - pr) : vec3(1.0);
    s.weight = g.tint * (split * (glass_g2(wo, wt, g.alpha) / g1 * glass_radiance_scale(g.eta)));
    s.transmitted = true;
    return s.pdf > 0.0;
}

#endif
