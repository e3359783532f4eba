// The GGX (Trowbridge-Reitz) microfacet distribution with the height-correlated Smith masking
// function, and visible-normal sampling. Local frame: +Z = the macro-surface normal; wo points
// towards the viewer; alpha is the GGX width (glTF: roughness^2).
#ifndef VKRT_GGX_GLSL
#define VKRT_GGX_GLSL

#include "sampling.glsl"

// The smallest alpha used. D peaks at 1 / (pi alpha^2): 3.2e5 here, far from f32 overflow, while
// alpha^2 = 1e-6 is still ~8 ulps of 1.0, so the half vector recomputed from wo + wi (error ~1e-7)
// moves D by ~1e-4 relative at the peak. Roughness 0 is therefore a very sharp but finite lobe.
const float GGX_ALPHA_MIN = 1.0e-3;

float ggx_alpha(float roughness) {
    return max(roughness * roughness, GGX_ALPHA_MIN);
}

// D(m) from sin^2 and cos^2 of theta_m: 1 / (pi alpha^2 (sin^2/alpha^2 + cos^2)^2). Written with
// sin^2 rather than 1 - cos^2 so a vector argument keeps full precision near the normal.
float ggx_d_sincos(float sin2, float cos2, float alpha) {
    float a2 = alpha * alpha;
    float k = sin2 / a2 + cos2;
    return 1.0 / (PI * a2 * k * k);
}

// NDF at a microfacet normal with cos(theta_m) = cos_m (zero below the surface).
float ggx_d(float cos_m, float alpha) {
    if (cos_m <= 0.0) {
        return 0.0;
    }
    float c2 = cos_m * cos_m;
    return ggx_d_sincos(max(0.0, 1.0 - c2), c2, alpha);
}

// The same for a unit vector m, precise near the normal where alpha is tiny.
float ggx_d_vec(vec3 m, float alpha) {
    if (m.z <= 0.0) {
        return 0.0;
    }
    return ggx_d_sincos(m.x * m.x + m.y * m.y, m.z * m.z, alpha);
}

// Anisotropic GGX (Heitz 2014, eq. 85): widths alpha.x along the local x axis, alpha.y along y.
// Equal widths take the isotropic path, so isotropic materials compute exactly what they did.
float ggx_d_aniso(vec3 m, vec2 alpha) {
    if (alpha.x == alpha.y) {
        return ggx_d_vec(m, alpha.x);
    }
    if (m.z <= 0.0) {
        return 0.0;
    }
    float k = (m.x * m.x) / (alpha.x * alpha.x) + (m.y * m.y) / (alpha.y * alpha.y) + m.z * m.z;
    return 1.0 / (PI * alpha.x * alpha.y * k * k);
}

// Smith Lambda for GGX, (sqrt(1 + alpha^2 tan^2) - 1) / 2, in the form that does not cancel when
// alpha tan(theta) is small.
float ggx_lambda(vec3 v, float alpha) {
    float z2 = v.z * v.z;
    if (z2 <= 0.0) {
        return 1.0e30;
    }
    float x = alpha * alpha * (v.x * v.x + v.y * v.y) / z2;
    return x / (2.0 * (1.0 + sqrt(1.0 + x)));
}

// Anisotropic Lambda: the isotropic one with alpha^2 tan^2 projected on v's azimuth.
float ggx_lambda_aniso(vec3 v, vec2 alpha) {
    if (alpha.x == alpha.y) {
        return ggx_lambda(v, alpha.x);
    }
    float z2 = v.z * v.z;
    if (z2 <= 0.0) {
        return 1.0e30;
    }
    float x = (alpha.x * alpha.x * v.x * v.x + alpha.y * alpha.y * v.y * v.y) / z2;
    return x / (2.0 * (1.0 + sqrt(1.0 + x)));
}

float smith_g1_aniso(vec3 v, vec2 alpha) {
    if (v.z <= 0.0) {
        return 0.0;
    }
    return 1.0 / (1.0 + ggx_lambda_aniso(v, alpha));
}

// VKRT_TEST_SEPARABLE_G: G1(wo) G1(wi), Mitsuba 3's masking, for tests/anisotropy_mitsuba.rs.
float smith_g2_aniso(vec3 wo, vec3 wi, vec2 alpha) {
    if (wo.z <= 0.0 || wi.z <= 0.0) {
        return 0.0;
    }
#ifdef VKRT_TEST_SEPARABLE_G
    return smith_g1_aniso(wo, alpha) * smith_g1_aniso(wi, alpha);
#endif
    return 1.0 / (1.0 + ggx_lambda_aniso(wo, alpha) + ggx_lambda_aniso(wi, alpha));
}

float smith_g1(vec3 v, float alpha) {
    if (v.z <= 0.0) {
        return 0.0;
    }
    return 1.0 / (1.0 + ggx_lambda(v, alpha));
}

// Height-correlated masking-shadowing (Heitz 2014, "Understanding the Masking-Shadowing Function").
float smith_g2(vec3 wo, vec3 wi, float alpha) {
    if (wo.z <= 0.0 || wi.z <= 0.0) {
        return 0.0;
    }
    return 1.0 / (1.0 + ggx_lambda(wo, alpha) + ggx_lambda(wi, alpha));
}

// Density of visible normals seen from wo: G1(wo) max(0, wo.m) D(m) / wo.z (integrates to 1).
float vndf_pdf(vec3 wo, vec3 m, float alpha) {
    if (wo.z <= 0.0) {
        return 0.0;
    }
    return smith_g1(wo, alpha) * max(0.0, dot(wo, m)) * ggx_d_vec(m, alpha) / wo.z;
}

float vndf_pdf_aniso(vec3 wo, vec3 m, vec2 alpha) {
    if (wo.z <= 0.0) {
        return 0.0;
    }
    return smith_g1_aniso(wo, alpha) * max(0.0, dot(wo, m)) * ggx_d_aniso(m, alpha) / wo.z;
}

// Heitz 2018, "Sampling the GGX Distribution of Visible Normals" (JCGT 7(4)), listing 1: stretch
// to the alpha = 1 configuration, sample the projected hemisphere as a disk warped towards the
// view, unstretch. The stretch is per axis, so one routine serves anisotropic widths.
vec3 sample_vndf_heitz_aniso(vec3 wo, vec2 alpha, vec2 u) {
    vec3 vh = normalize(vec3(alpha.x * wo.x, alpha.y * wo.y, wo.z));
    float lensq = vh.x * vh.x + vh.y * vh.y;
    vec3 t1 = lensq > 0.0 ? vec3(-vh.y, vh.x, 0.0) * inversesqrt(lensq) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(vh, t1);
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    float p1 = r * cos(phi);
    float p2 = r * sin(phi);
    float s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * sqrt(max(0.0, 1.0 - p1 * p1)) + s * p2;
    vec3 nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    return normalize(vec3(alpha.x * nh.x, alpha.y * nh.y, max(0.0, nh.z)));
}

vec3 sample_vndf_heitz(vec3 wo, float alpha, vec2 u) {
    return sample_vndf_heitz_aniso(wo, vec2(alpha), u);
}

// Dupuy and Benyoub 2023, "Sampling Visible GGX Normals with Spherical Caps" (listing 3): in the
// stretched configuration the visible normal is (a uniform direction on the spherical cap
// z >= -wo.z) + wo, normalised; no tangent frame needed.
vec3 sample_vndf_caps_aniso(vec3 wo, vec2 alpha, vec2 u) {
    vec3 v = normalize(vec3(alpha.x * wo.x, alpha.y * wo.y, wo.z));
    float phi = 2.0 * PI * u.x;
    float z = (1.0 - u.y) * (1.0 + v.z) - v.z;
    float sin_theta = sqrt(clamp(1.0 - z * z, 0.0, 1.0));
    vec3 h = vec3(sin_theta * cos(phi), sin_theta * sin(phi), z) + v;
#ifdef VKRT_PLANTED_ANISO_UNSTRETCH_SWAPPED
    alpha = alpha.yx; // tests/anisotropic_bsdf.rs: unstretched along the wrong axes
#endif
    return normalize(vec3(alpha.x * h.x, alpha.y * h.y, max(0.0, h.z)));
}

vec3 sample_vndf_caps(vec3 wo, float alpha, vec2 u) {
    return sample_vndf_caps_aniso(wo, vec2(alpha), u);
}

// Upper bounds of two directional albedos of the GGX specular lobe, for energy bookkeeping:
//   E1(wo) = integral of D G2 / (4 wo.z) over wi.z > 0             (the lobe's albedo with F = 1)
//   B(wo)  = integral of (1 - wo.h)^5 D G2 / (4 wo.z) over wi.z > 0
// so a Schlick lobe with F0 <= F90 reflects F0 E1 + (F90 - F0) B <= F0 bound.x + (F90 - F0) bound.y.
// E1 <= 1 because G2 <= G1 (tests/bsdf_sampling.rs checks it in a furnace); B <= (1 - wo.z)^5 +
// 0.003 for every roughness (f64 quadrature in the same test: B is (1 - wo.z)^5 as alpha -> 0,
// less for rough lobes at grazing, at most 0.0026 more for rough lobes around wo.z = 0.6).
// A 33x17 table of tight bounds was tried first: dynamically indexed constant arrays are copied
// to scratch memory per invocation on lavapipe and made sampling 65x slower.
const float GGX_SCHLICK_ALBEDO_MARGIN = 0.003;
// An anisotropic lobe seen across its stretch tilts its facets away from wo, where the view
// plane's tilt towards wo cannot make up for it: B exceeds the isotropic bound by up to 0.0014
// (strength 0.5, wo.z 0.4, f64 quadrature in tests/anisotropic_bsdf.rs), so anisotropic lobes
// add this to the margin.
const float GGX_ANISO_SCHLICK_MARGIN = 0.002;

vec2 ggx_albedo_bound(float cos_o, float roughness) {
    float w = clamp(1.0 - cos_o, 0.0, 1.0);
    float w2 = w * w;
    return vec2(1.0, w2 * w2 * w + GGX_SCHLICK_ALBEDO_MARGIN);
}

#endif
