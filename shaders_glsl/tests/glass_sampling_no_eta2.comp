#version 460
// Planted defect for tests/glass_bsdf.rs: the glass without the 1/eta^2 of radiance across a
// refraction; the reciprocity and energy tests must reject it.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_GLASS_NO_ETA2

#include "material_sampling_body.glsl"
