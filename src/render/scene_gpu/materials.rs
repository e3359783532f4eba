//! The scene's materials as the shaders' material table (`MaterialData` in scene.glsl): factors,
//! flags and one texture slot per texture the material names.

use super::textures::TextureSet;
use crate::render::gpu_types::{GpuMaterial, GpuTextureSlot};
use crate::scene::{AlphaMode, Material, TextureRef};

fn texture_slot(r: Option<&TextureRef>, textures: &TextureSet, srgb: bool) -> GpuTextureSlot {
    let Some(r) = r else {
        return GpuTextureSlot::none();
    };
    let Some(index) = textures.slot(r.texture, srgb) else {
        return GpuTextureSlot::none();
    };
    let [a, b, t] = r.transform.matrix();
    GpuTextureSlot {
        transform: [a.x, a.y, b.x, b.y],
        offset_index: [
            t.x,
            t.y,
            f32::from_bits(index),
            f32::from_bits(r.tex_coord.min(1)),
        ],
    }
}

pub(super) fn gpu_material(m: &Material, textures: &TextureSet) -> GpuMaterial {
    let (alpha_mode, cutoff) = match m.alpha_mode {
        AlphaMode::Opaque => (0, 0.0),
        AlphaMode::Mask { cutoff } => (1, cutoff),
        AlphaMode::Blend => (2, 0.0),
    };
    // In MaterialData's order, each in the colour space its view was uploaded in (rustfmt
    // would put the pattern on one line).
    #[rustfmt::skip]
    let [
        base_color_tex, metallic_roughness_tex, normal_tex, emissive_tex, specular_tex,
        specular_color_tex, transmission_tex, clearcoat_tex, clearcoat_roughness_tex,
        clearcoat_normal_tex, sheen_color_tex, sheen_roughness_tex, anisotropy_tex,
        iridescence_tex, iridescence_thickness_tex, diffuse_transmission_tex,
        diffuse_transmission_color_tex,
    ] = m.texture_slots().map(|(r, srgb)| texture_slot(r, textures, srgb));
    GpuMaterial {
        base_color: m.base_color.to_array(),
        emission_normal_scale: [m.emission.x, m.emission.y, m.emission.z, m.normal_scale],
        metallic_roughness_specular_ior: [m.metallic, m.roughness, m.specular, m.ior],
        specular_color_alpha_cutoff: [
            m.specular_color.x,
            m.specular_color.y,
            m.specular_color.z,
            cutoff,
        ],
        transmission_sigma_a: {
            let sigma = m.volume.map_or(glam::Vec3::ZERO, |v| v.sigma_a());
            [m.transmission, sigma.x, sigma.y, sigma.z]
        },
        clearcoat: m.clearcoat.map_or([0.0, 0.0, 1.0, 0.0], |c| {
            [c.factor, c.roughness, c.normal_scale, 0.0]
        }),
        sheen: m
            .sheen
            .map_or([0.0; 4], |s| [s.color.x, s.color.y, s.color.z, s.roughness]),
        anisotropy: m.anisotropy.map_or([0.0, 1.0, 0.0, 0.0], |a| {
            [a.strength, a.rotation.cos(), a.rotation.sin(), 0.0]
        }),
        iridescence: m.iridescence.map_or([0.0, 1.3, 100.0, 400.0], |i| {
            [i.factor, i.ior, i.thickness_min, i.thickness_max]
        }),
        diffuse_transmission: m.diffuse_transmission.map_or([1.0, 1.0, 1.0, 0.0], |d| {
            [d.color.x, d.color.y, d.color.z, d.factor]
        }),
        dispersion: [m.dispersion, 0.0, 0.0, 0.0],
        flags: [alpha_mode, m.volume.is_some() as u32, 0, 0],
        base_color_tex,
        metallic_roughness_tex,
        normal_tex,
        emissive_tex,
        specular_tex,
        specular_color_tex,
        transmission_tex,
        clearcoat_tex,
        clearcoat_roughness_tex,
        clearcoat_normal_tex,
        sheen_color_tex,
        sheen_roughness_tex,
        anisotropy_tex,
        iridescence_tex,
        iridescence_thickness_tex,
        diffuse_transmission_tex,
        diffuse_transmission_color_tex,
    }
}
