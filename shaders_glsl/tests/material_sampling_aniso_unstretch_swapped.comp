#version 460
// Planted defect for tests/anisotropic_bsdf.rs: the spherical-caps VNDF sampler unstretches
// with the two widths swapped; the chi-square fit must reject it.
#extension GL_GOOGLE_include_directive : require
#define VKRT_PLANTED_ANISO_UNSTRETCH_SWAPPED

#include "material_sampling_body.glsl"
