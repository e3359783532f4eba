#version 460
// Planted defect for tests/anisotropic_bsdf.rs: the diffuse under the anisotropic specular lobe
// scaled by 1 - E_spec (its albedo bound with the anisotropic margin) twice; the furnace's lower
// bound must see the energy lost.
#extension GL_GOOGLE_include_directive : require

#include "material_sampling_too_dark.glsl"

void planted_darken(BsdfMaterial m, vec3 wo, inout BsdfLobes l) {
    float r = (m.ior - 1.0) / (m.ior + 1.0);
    vec3 f0 = min(vec3(r * r) * m.specular_color, vec3(1.0)) * m.specular;
    vec2 bound = ggx_albedo_bound(wo.z, m.roughness);
    if (l.spec_alpha.x != l.spec_alpha.y) {
        bound.y += GGX_ANISO_SCHLICK_MARGIN;
    }
    l.diffuse *= max(vec3(0.0), 1.0 - (f0 * bound.x + (vec3(m.specular) - f0) * bound.y));
}
