#version 460
// Planted defect for tests/clearcoat_bsdf.rs: the layers below the clearcoat scaled by
// 1 - E_coat twice; the furnace's lower bound must see the energy lost.
#extension GL_GOOGLE_include_directive : require

#include "material_sampling_too_dark.glsl"

void planted_darken(BsdfMaterial m, vec3 wo, inout BsdfLobes l) {
    float below = 1.0 - l.coat_albedo;
    l.f0 *= below;
    l.f90 *= below;
    l.diffuse *= below;
    l.glass_weight *= below;
    l.sheen *= below;
    l.sheen_albedo *= below;
}
