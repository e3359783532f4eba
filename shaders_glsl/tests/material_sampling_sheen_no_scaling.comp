#version 460
// Planted defect for tests/sheen_bsdf.rs: a sheen that does not scale the layers below by its
// albedo; the white furnace must see the energy it adds.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_SHEEN_NO_SCALING

#include "material_sampling_body.glsl"
