#version 460
// Planted defect for tests/sheen_bsdf.rs: the layers below the sheen scaled by
// 1 - max(sheen_color) E_sheen twice; the furnace's lower bound must see the energy lost.
#extension GL_GOOGLE_include_directive : require

#include "material_sampling_too_dark.glsl"

void planted_darken(BsdfMaterial m, vec3 wo, inout BsdfLobes l) {
    float sheen_max = max(m.sheen_color.r, max(m.sheen_color.g, m.sheen_color.b));
    float below = max(0.0, 1.0 - sheen_max * sheen_albedo_bound(wo.z, m.sheen_roughness));
    l.f0 *= below;
    l.f90 *= below;
    l.diffuse *= below;
    l.glass_weight *= below;
}
