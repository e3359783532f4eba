// KHR_materials_dispersion: an IOR that depends on the wavelength, from the Abbe number V as the
// extension defines it (two terms of Cauchy's equation, n(lambda) = A + B / lambda^2, through
// n_d at 587.6 nm with n_F - n_C = (n_d - 1) / V):
//   n(lambda) = max(n_d + (n_d - 1) / V (523655 / lambda^2 - 1.5168), 1),   V = 20 / dispersion.
// An RGB path tracer has no wavelength, so a path that meets a dispersive interface keeps one
// colour channel from then on, chosen with probability 1/3 (its throughput becomes 3 times that
// channel alone: an unbiased estimate of each channel), and every dispersive IOR it meets is
// taken at that channel's wavelength. The channels stand for Fraunhofer's C, d and F lines, the
// three the Abbe number is defined by: green keeps the material's IOR (within 8e-6 x dispersion
// of n_d - 1, the formula's rounded constants) and the spread from red to blue is the Abbe
// number's (n_d - 1) / V to 0.04%. A path picks its channel at the first dispersive surface it
// meets, whichever lobe it then samples: unbiased, at the price of colour noise in what the
// glass reflects too.
#ifndef VKRT_DISPERSION_GLSL
#define VKRT_DISPERSION_GLSL

const uint NO_CHANNEL = 3u;
const vec3 CHANNEL_WAVELENGTH_NM = vec3(656.3, 587.6, 486.1);

float dispersed_ior(float ior, float dispersion, float lambda_nm) {
    if (dispersion <= 0.0) {
        return ior; // exactly today's glass
    }
#ifdef VKRT_PLANTED_DISPERSION_AS_ABBE
    float inv_abbe = 1.0 / dispersion; // tests/dispersion.rs: the Abbe number read as given
#else
    float inv_abbe = dispersion / 20.0;
#endif
    return max(ior + (ior - 1.0) * inv_abbe * (523655.0 / (lambda_nm * lambda_nm) - 1.5168), 1.0);
}

// The factor on a path's throughput when it keeps `channel`.
vec3 channel_weight(uint channel) {
    vec3 w = vec3(0.0);
    w[channel] = 3.0;
    return w;
}

#endif
