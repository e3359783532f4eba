#version 460
// Planted defect for tests/diffuse_transmission.rs: the diffuse transmission drawn uniformly over
// the far hemisphere while its pdf says cosine; the chi-square fit must reject it.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_DT_UNIFORM

#include "material_sampling_body.glsl"
