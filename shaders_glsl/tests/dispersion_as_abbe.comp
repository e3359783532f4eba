#version 460
// Planted defect for tests/dispersion.rs: the dispersion read as the Abbe number itself (V =
// dispersion, not 20 / dispersion); the comparison with the Cauchy form must reject it.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_DISPERSION_AS_ABBE

#include "dispersion_body.glsl"
