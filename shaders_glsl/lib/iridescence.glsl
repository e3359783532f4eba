// KHR_materials_iridescence: the reflectance of a thin film over the base (Belcour and Barla
// 2017, "A Practical Extension to Microfacet Theory for the Modeling of Varying Iridescence", in
// the form the extension specifies). Light reflected by the film's top and by the base beneath it
// interferes; the paper sums the Airy series of the two interfaces in closed form, and integrates
// its oscillating terms against the CIE colour-matching functions analytically, each function
// fitted by Gaussians whose Fourier transform is again Gaussian. The extension takes Schlick's
// approximation for both interfaces' reflectances (depolarised: one amplitude, a phase shift of 0
// or pi by which side is denser) and the first two orders of the series. The result is linear
// Rec. 709, negative values clamped.
// tests/iridescence.rs checks it against an f64 transcription of the extension and, for the
// physics, against the Airy reflectance integrated over the spectrum.
#ifndef VKRT_IRIDESCENCE_GLSL
#define VKRT_IRIDESCENCE_GLSL

#include "sampling.glsl"

float iridescence_schlick(float f0, float c) {
    float w = clamp(1.0 - c, 0.0, 1.0);
    float w2 = w * w;
    return f0 + (1.0 - f0) * (w2 * w2 * w);
}

vec3 iridescence_schlick3(vec3 f0, float c) {
    float w = clamp(1.0 - c, 0.0, 1.0);
    float w2 = w * w;
    return f0 + (1.0 - f0) * (w2 * w2 * w);
}

// The interference term of optical path difference opd (nm) and phase shift `shift`, integrated
// against the colour-matching functions: the Fourier transform of the paper's Gaussian fits
// (its Table 1 and supplemental), in XYZ normalised by the fits' integral, then in Rec. 709.
vec3 iridescence_sensitivity(float opd, vec3 shift) {
    float phase = 2.0 * PI * opd * 1.0e-9;
    const vec3 val = vec3(5.4856e-13, 4.4201e-13, 5.2481e-13);
    const vec3 pos = vec3(1.6810e+06, 1.7953e+06, 2.2084e+06);
    const vec3 var = vec3(4.3278e+09, 9.3046e+09, 6.6121e+09);
    vec3 xyz = val * sqrt(2.0 * PI * var) * cos(pos * phase + shift) * exp(-(phase * phase) * var);
    xyz.x += 9.7470e-14 * sqrt(2.0 * PI * 4.5282e+09) * cos(2.2399e+06 * phase + shift.x) * exp(-4.5282e+09 * phase * phase);
    xyz /= 1.0685e-7;
    const mat3 XYZ_TO_REC709 = mat3(
        3.2404542, -0.9692660, 0.0556434,
        -1.5371385, 1.8760108, -0.2040259,
        -0.4985314, 0.0415560, 1.0572252);
    return XYZ_TO_REC709 * xyz;
}

// The film's reflectance for light arriving at cos_1 to the (micro)surface from a medium of IOR
// outside_ior, over a base of normal-incidence reflectance base_f0 (per channel), for a film of
// IOR film_ior and `thickness` nm.
vec3 iridescence_fresnel(float outside_ior, float film_ior, float cos_1, float thickness, vec3 base_f0) {
    // A film thinning to nothing fades into the outside medium (thickness 0 keeps a residue of
    // the interference terms, about 1%: the material turns the film off there).
    float eta_2 = mix(outside_ior, film_ior, smoothstep(0.0, 0.03, thickness));
    float sin2_2 = (outside_ior / eta_2) * (outside_ior / eta_2) * (1.0 - cos_1 * cos_1);
    float cos2_2 = 1.0 - sin2_2;
    if (cos2_2 < 0.0) {
        return vec3(1.0); // total internal reflection at the film's top
    }
    float cos_2 = sqrt(cos2_2);

    // The top interface, outside -> film.
    float r0_12 = (eta_2 - outside_ior) / (eta_2 + outside_ior);
    float r12 = iridescence_schlick(r0_12 * r0_12, cos_1);
    float t121 = 1.0 - r12;
    float phi12 = eta_2 < outside_ior ? PI : 0.0;
    float phi21 = PI - phi12;

    // The bottom interface, film -> base (the base's IOR from its F0 seen from air).
    vec3 sqrt_f0 = sqrt(clamp(base_f0, vec3(0.0), vec3(0.9999)));
    vec3 eta_3 = (1.0 + sqrt_f0) / (1.0 - sqrt_f0);
    vec3 r0_23 = (eta_3 - eta_2) / (eta_3 + eta_2);
    vec3 r23 = iridescence_schlick3(r0_23 * r0_23, cos_2);
    vec3 phi23 = vec3(eta_3.x < eta_2 ? PI : 0.0, eta_3.y < eta_2 ? PI : 0.0, eta_3.z < eta_2 ? PI : 0.0);

#ifdef VKRT_PLANTED_IRIDESCENCE_ONE_PASS
    float opd = eta_2 * thickness * cos_2; // tests/iridescence.rs: the path down, not down and up
#else
    float opd = 2.0 * eta_2 * thickness * cos_2;
#endif
    vec3 phi = vec3(phi21) + phi23;

    // The Airy sum: the order-0 (incoherent) term, then orders 1 and 2 of the interference.
    vec3 r123 = clamp(r12 * r23, 1e-5, 0.9999);
    vec3 amp123 = sqrt(r123);
    vec3 rs = t121 * t121 * r23 / (1.0 - r123);
    vec3 reflectance = r12 + rs;
    vec3 cm = rs - t121;
    for (int m = 1; m <= 2; ++m) {
        cm *= amp123;
        reflectance += cm * 2.0 * iridescence_sensitivity(float(m) * opd, float(m) * phi);
    }
    return max(reflectance, vec3(0.0));
}

#endif
