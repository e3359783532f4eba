//! The scene's materials as the shaders' material table (`MaterialData` in scene.glsl): factors,
//! flags and one texture slot per texture the material names.

use super::textures::TextureSet;
use crate::render::gpu_types::{GpuMaterial, GpuTextureSlot};
use crate::scene::{AlphaMode, Material, TextureRef};

fn texture_slot(r: &Option<TextureRef>, textures: &TextureSet, srgb: bool) -> GpuTextureSlot {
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
        base_color_tex: texture_slot(&m.base_color_texture, textures, true),
        metallic_roughness_tex: texture_slot(&m.metallic_roughness_texture, textures, false),
        normal_tex: texture_slot(&m.normal_texture, textures, false),
        emissive_tex: texture_slot(&m.emissive_texture, textures, true),
        specular_tex: texture_slot(&m.specular_texture, textures, false),
        specular_color_tex: texture_slot(&m.specular_color_texture, textures, true),
        transmission_tex: texture_slot(&m.transmission_texture, textures, false),
        clearcoat_tex: texture_slot(&m.clearcoat.and_then(|c| c.texture), textures, false),
        clearcoat_roughness_tex: texture_slot(
            &m.clearcoat.and_then(|c| c.roughness_texture),
            textures,
            false,
        ),
        clearcoat_normal_tex: texture_slot(
            &m.clearcoat.and_then(|c| c.normal_texture),
            textures,
            false,
        ),
        sheen_color_tex: texture_slot(&m.sheen.and_then(|s| s.color_texture), textures, true),
        sheen_roughness_tex: texture_slot(
            &m.sheen.and_then(|s| s.roughness_texture),
            textures,
            false,
        ),
        anisotropy_tex: texture_slot(&m.anisotropy.and_then(|a| a.texture), textures, false),
        iridescence_tex: texture_slot(&m.iridescence.and_then(|i| i.texture), textures, false),
        iridescence_thickness_tex: texture_slot(
            &m.iridescence.and_then(|i| i.thickness_texture),
            textures,
            false,
        ),
        diffuse_transmission_tex: texture_slot(
            &m.diffuse_transmission.and_then(|d| d.texture),
            textures,
            false,
        ),
        diffuse_transmission_color_tex: texture_slot(
            &m.diffuse_transmission.and_then(|d| d.color_texture),
            textures,
            true,
        ),
    }
}
