#version 460
// Planted defect for tests/glass_bsdf.rs: the sampler refracts by 1/eta instead of eta (eval and
// pdf unchanged); the chi-square fit must reject it.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_GLASS_SNELL_INVERTED

#include "material_sampling_body.glsl"
