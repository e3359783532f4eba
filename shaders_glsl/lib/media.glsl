// The media a path is inside: the closed meshes with KHR_materials_volume whose front faces it
// has refracted into and not yet left, innermost last. They give each segment its Beer-Lambert
// absorption and each interface the IOR on either side, so a path that leaves a glass is back in
// air (or in the water the glass stands in). Thin-walled materials never enter the stack.
//
// Depth MEDIA_DEPTH covers liquid in a glass in a room with a margin; a deeper nesting keeps the
// outer MEDIA_DEPTH and forgets the newest (its absorption and IOR are then those of the medium
// around it). A path leaving through a back face removes that material wherever it is in the
// stack, so overlapping volumes (a liquid modelled slightly into its glass) cannot wedge it.
// Paths start in air: a camera inside a volume sees it as air until it crosses a boundary.
#ifndef VKRT_MEDIA_GLSL
#define VKRT_MEDIA_GLSL

#include "dispersion.glsl"
#include "features.glsl"
#include "scene.glsl"

const uint MEDIA_DEPTH = 4u;
const uint NO_MEDIUM = 0xFFFFFFFFu;

struct Media {
    uint count;
    uint material[MEDIA_DEPTH];
};

Media media_air() {
    Media m;
    m.count = 0u;
    for (uint i = 0u; i < MEDIA_DEPTH; ++i) {
        m.material[i] = NO_MEDIUM;
    }
    return m;
}

bool material_has_volume(uint material) {
    return FEATURE_VOLUMES && materials[material].flags.y != 0u;
}

// The material's dispersion where it refracts (a transmissive volume; lib/dispersion.glsl), else 0.
// src/render/scene_gpu/features.rs turns FEATURE_DISPERSION on by the same condition.
float material_dispersion(uint material) {
    // (Not `!FEATURE_DISPERSION || ...`: spirq cannot evaluate a negated specialization constant.)
    if (FEATURE_DISPERSION && material != NO_MEDIUM) {
        bool refracts = materials[material].flags.y != 0u && materials[material].transmission_sigma_a.x > 0.0;
        return refracts ? materials[material].dispersion.x : 0.0;
    }
    return 0.0;
}

// The medium's IOR, at the wavelength of the path's channel once it has one.
float medium_ior(uint material, uint channel) {
    if (material == NO_MEDIUM) {
        return 1.0;
    }
    float ior = materials[material].metallic_roughness_specular_ior.w;
    if (FEATURE_DISPERSION && channel < NO_CHANNEL) {
        ior = dispersed_ior(ior, material_dispersion(material), CHANNEL_WAVELENGTH_NM[channel]);
    }
    return ior;
}

vec3 medium_sigma_a(uint material) {
    return material == NO_MEDIUM ? vec3(0.0) : materials[material].transmission_sigma_a.yzw;
}

uint media_top(Media m) {
    return m.count == 0u ? NO_MEDIUM : m.material[m.count - 1u];
}

// The innermost medium other than `material`: where a path leaving `material` ends up.
uint media_outside_of(Media m, uint material) {
    for (uint k = m.count; k > 0u; --k) {
        if (m.material[k - 1u] != material) {
            return m.material[k - 1u];
        }
    }
    return NO_MEDIUM;
}

void media_enter(inout Media m, uint material) {
    if (m.count < MEDIA_DEPTH) {
        m.material[m.count] = material;
        m.count += 1u;
    }
}

void media_leave(inout Media m, uint material) {
    for (uint k = m.count; k > 0u; --k) {
        if (m.material[k - 1u] == material) {
            for (uint j = k - 1u; j + 1u < m.count; ++j) {
                m.material[j] = m.material[j + 1u];
            }
            m.count -= 1u;
            m.material[m.count] = NO_MEDIUM;
            return;
        }
    }
}

// Beer-Lambert transmittance over `distance` in `material`'s medium (distance may be DISTANT:
// an absorbing medium then lets nothing through, a clear one everything).
vec3 medium_transmittance(uint material, float distance) {
    vec3 sigma = medium_sigma_a(material);
    return exp(-sigma * min(distance, 1.0e30));
}

// The medium on the far side of a surface of `material` crossed by a path now in `m`, seen from
// the hit's side (`front_face`: arriving on the counter-clockwise side, from outside).
uint media_beyond(Media m, uint material, bool front_face) {
    if (!material_has_volume(material)) {
        return media_top(m);
    }
    return front_face ? material : media_outside_of(m, material);
}

// The glass lobe's eta at that surface: the far side's IOR over the near side's, at the
// wavelength of the path's channel (NO_CHANNEL: none yet).
float media_eta(Media m, uint material, bool front_face, uint channel) {
    if (!material_has_volume(material)) {
        // Thin-walled: glTF's Fresnel of the material against air (no refraction to disperse).
        return medium_ior(material, NO_CHANNEL);
    }
    float ior = medium_ior(material, channel);
#ifdef VKRT_PLANTED_DISPERSION_EXIT_BASE_IOR
    if (!front_face) {
        ior = medium_ior(material, NO_CHANNEL); // tests/dispersion.rs: leaving at the base IOR
    }
#endif
    uint beyond = front_face ? media_top(m) : media_outside_of(m, material);
    float other = medium_ior(beyond, channel);
    return front_face ? ior / other : other / ior;
}

// A refraction through that surface: the path is now beyond it.
void media_cross(inout Media m, uint material, bool front_face) {
    if (!material_has_volume(material)) {
        return;
    }
    if (front_face) {
        media_enter(m, material);
    } else {
        media_leave(m, material);
    }
}

#endif
