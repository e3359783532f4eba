#version 460
// Planted defect for tests/sheen_bsdf.rs: the sheen lobe drawn from a cosine lobe while its pdf
// says uniform; the chi-square fit must reject it.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_SHEEN_COSINE

#include "material_sampling_body.glsl"
