#version 460
// Planted defect for tests/diffuse_transmission.rs: the diffuse transmission not layered under
// the specular lobe (its share of the base taken before the specular's); the white furnace must see
// it reflect and transmit more than the model.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_DT_NO_LAYERING

#include "material_sampling_body.glsl"
