#version 460
// Planted defect for tests/clearcoat_bsdf.rs: a clearcoat that takes nothing from the layers
// below it; the white furnace must see the energy it adds.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_COAT_NO_LAYERING

#include "material_sampling_body.glsl"
