#version 460
// Planted defect for tests/clearcoat_bsdf.rs: the coat lobe drawn with the base's GGX width
// while its pdf has the coat's; the chi-square fit must reject it.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_COAT_BASE_ALPHA

#include "material_sampling_body.glsl"
