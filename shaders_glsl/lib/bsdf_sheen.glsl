// The sheen of KHR_materials_sheen: Estevez and Kulla 2017's "Charlie" microfibre lobe,
//   f = sheen_color D(h) G2(wo, wi) / (4 wo.z wi.z),   D = (2 + 1/a) sin^(1/a)(theta_h) / (2 pi),
// with a = sheenRoughness^2, and G2 the height-correlated Smith masking 1 / (1 + L(wo) + L(wi)).
//
// L is the paper's fit of the Smith Lambda of D, raised where it falls below c tan(theta) - 1/2:
// that line is a lower bound of the exact Lambda of D (the azimuthal integral of
// max(0, wo.m) is convex in the facet's height, so its tangent bounds it), exact in the limit of
// grazing views, with c = (2 + 1/a) I(1/a + 2) / pi and I(n) the integral of sin^n over
// [0, pi/2]. The fit alone masks too little at low roughness: the lobe's directional albedo
// reached 2.6 at roughness 0.03, 1.5 at 0.15 and 1.05 at 0.25 near grazing (f64 quadrature,
// tests/sheen_bsdf.rs), where with the bound it stays below 0.98. (The Ashikhmin V the Khronos
// sample viewer uses reaches 2.7.) Sampled uniformly over the hemisphere: the lobe has most of
// its energy at grazing wi, where a cosine lobe draws least.
//
// Albedo scaling (the extension's): everything below the sheen is scaled by
// 1 - max(sheen_color) E(wo.z), E the lobe's directional albedo with colour 1, so the layer
// reflects at most 1. E here is sheen_albedo_bound(): a polynomial fit of E, from f64 quadrature,
// raised by SHEEN_ALBEDO_MARGIN so that it is above E everywhere (tests/sheen_bsdf.rs checks on
// a grid of its own); it is at most 0.07 above E, so a sheen darkens what is under it by at most
// that much more than it reflects.
#ifndef VKRT_BSDF_SHEEN_GLSL
#define VKRT_BSDF_SHEEN_GLSL

#include "sampling.glsl"

// Roughness 0 is a thin rim at grazing angles, 1/a = 1000 in the exponent.
const float SHEEN_ALPHA_MIN = 1.0e-3;

float sheen_alpha(float roughness) {
    return max(roughness * roughness, SHEEN_ALPHA_MIN);
}

float charlie_d(vec3 h, float alpha) {
    if (h.z <= 0.0) {
        return 0.0;
    }
    float inv = 1.0 / alpha;
    float sin2 = h.x * h.x + h.y * h.y;
    return (2.0 + inv) * pow(sin2, 0.5 * inv) * (0.5 * INV_PI);
}

// Estevez and Kulla's fit, L(x) = a / (1 + b x^c) + d x + e, its parameters interpolated by
// (1 - alpha)^2 between those fitted at alpha 0 and 1.
float charlie_l(float x, float alpha) {
    float t = (1.0 - alpha) * (1.0 - alpha);
    float a = mix(21.5473, 25.3245, t);
    float b = mix(3.82987, 3.32435, t);
    float c = mix(0.19823, 0.16801, t);
    float d = mix(-1.97760, -1.27393, t);
    float e = mix(-4.32054, -4.85967, t);
    return a / (1.0 + b * pow(x, c)) + d * x + e;
}

// c(alpha) of the lower bound c tan - 1/2: with n = 1/alpha + 2 and x = n / 2,
// I(n) = sqrt(pi) / 2 Gamma(x + 1/2) / Gamma(x + 1), the Gamma ratio from its asymptotic series
// (for every alpha <= 1 at most 3e-4 above the exact ratio, 1e-6 at alpha 0.1).
float charlie_lambda_slope(float alpha) {
    float k = 1.0 / alpha;
    float x = 0.5 * (k + 2.0);
    float ix = 1.0 / x;
    float ratio = inversesqrt(x) * (1.0 + ix * (-0.125 + ix * (0.0078125 + ix * 0.0048828125)));
    return (2.0 + k) * (0.5 * sqrt(PI)) * ratio * INV_PI;
}

float charlie_lambda(float cos_theta, float alpha) {
    float c = clamp(cos_theta, 1.0e-6, 1.0);
    float fit = c < 0.5 ? exp(charlie_l(c, alpha)) : exp(2.0 * charlie_l(0.5, alpha) - charlie_l(1.0 - c, alpha));
    float tan_theta = sqrt(max(0.0, 1.0 - c * c)) / c;
#ifdef VKRT_PLANTED_SHEEN_FIT_LAMBDA
    return fit; // tests/sheen_bsdf.rs: the fit alone, whose albedo exceeds 1 at low roughness
#else
    return max(fit, charlie_lambda_slope(alpha) * tan_theta - 0.5);
#endif
}

// f |wi.z| of the lobe with colour 1, given the half vector h of (wo, wi) and Lambda at wo;
// reflection only.
float sheen_eval(vec3 wo, vec3 wi, vec3 h, float alpha, float lambda_o) {
    if (wo.z <= 0.0 || wi.z <= 0.0) {
        return 0.0;
    }
    float g2 = 1.0 / (1.0 + lambda_o + charlie_lambda(wi.z, alpha));
    return charlie_d(h, alpha) * g2 / (4.0 * wo.z);
}

float sheen_pdf(vec3 wi) {
    return wi.z > 0.0 ? 0.5 * INV_PI : 0.0;
}

vec3 sample_uniform_hemisphere(vec2 u) {
    float z = u.x;
    float r = sqrt(max(0.0, 1.0 - z * z));
    float phi = 2.0 * PI * u.y;
    return vec3(r * cos(phi), r * sin(phi), z);
}

const float SHEEN_ALBEDO_MARGIN = 0.040;

// An upper bound of the lobe's directional albedo E(cos_o) with colour 1: a least-squares
// polynomial in w = 2 r / (r + sqrt(cos_o)) - 1 and 2 r - 1, r = sqrt(alpha), fitted to f64
// quadrature of E over 21 roughnesses and 35 angles (scripts/sheen_albedo_fit.py), plus the
// largest amount by which it fell short.
float sheen_albedo_bound(float cos_o, float roughness) {
    float r = sqrt(sheen_alpha(roughness));
    float w = 2.0 * r / (r + sqrt(max(cos_o, 0.0))) - 1.0;
    float rc = 2.0 * r - 1.0;
    float c0 = (((-5.54289557e-02 * rc + -8.28681141e-02) * rc + 2.31987670e-01) * rc + -3.14526469e-01) * rc + 3.75702202e-01;
    float c1 = (((-5.55441439e-01 * rc + 4.99373674e-01) * rc + 1.23757601e-01) * rc + 6.44466504e-02) * rc + 1.02780855e+00;
    float c2 = (((2.01049852e+00 * rc + 2.13824883e-01) * rc + -6.99036896e-01) * rc + 5.97616196e-01) * rc + -4.94180351e-01;
    float c3 = (((-1.17720785e+01 * rc + -7.92641068e+00) * rc + 3.88975191e+00) * rc + 8.91304575e-03) * rc + -6.79271877e-01;
    float c4 = (((1.90222683e+01 * rc + 3.37957916e+01) * rc + 7.53606176e+00) * rc + -2.15219545e+00) * rc + 1.90941608e+00;
    float c5 = (((-9.10174370e+00 * rc + -5.35523224e+01) * rc + -4.29994507e+01) * rc + -2.34054756e+00) * rc + -6.53265297e-01;
    float c6 = (((4.19290543e+00 * rc + 3.02611084e+01) * rc + 4.91665535e+01) * rc + 1.54209099e+01) * rc + -2.34091926e+00;
    float c7 = (((-2.85999775e+00 * rc + -5.56898737e+00) * rc + -1.52954283e+01) * rc + -1.17023268e+01) * rc + 1.43821001e+00;
    return clamp(((((((c7 * w + c6) * w + c5) * w + c4) * w + c3) * w + c2) * w + c1) * w + c0 + SHEEN_ALBEDO_MARGIN, 0.0, 1.0);
}

#endif
