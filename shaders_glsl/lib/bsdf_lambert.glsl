#ifndef VKRT_BSDF_LAMBERT_GLSL
#define VKRT_BSDF_LAMBERT_GLSL

#include "sampling.glsl"

vec3 lambert_eval(vec3 albedo) {
    return albedo * INV_PI;
}

float lambert_pdf(float cos_theta) {
    return max(cos_theta, 0.0) * INV_PI;
}

#endif
