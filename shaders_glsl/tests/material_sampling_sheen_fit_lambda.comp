#version 460
// Planted defect for tests/sheen_bsdf.rs: the sheen's masking from Estevez and Kulla's fit
// alone, without the lower bound; its albedo exceeds 1 at low roughness near grazing.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_SHEEN_FIT_LAMBDA

#include "material_sampling_body.glsl"
