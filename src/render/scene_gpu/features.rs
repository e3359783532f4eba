//! Which of the integrator's features a scene uses, read from the tables the shaders read (the
//! uploaded materials and lights, the environment's kind), so a feature is on exactly when the
//! shader would meet its data. The path tracer's pipelines are specialized with them
//! (shaders_glsl/lib/features.glsl says what each constant gates).

use crate::gpu::specialization::Specialization;
use crate::render::gpu_types::{GpuLight, GpuMaterial, GpuTextureSlot, NO_TEXTURE};
use crate::scene::lights::LightKind;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SceneFeatures {
    pub textures: bool,
    pub normal_maps: bool,
    pub alpha: bool,
    pub transmission: bool,
    pub volumes: bool,
    pub clearcoat: bool,
    pub sheen: bool,
    pub anisotropy: bool,
    pub iridescence: bool,
    pub diffuse_transmission: bool,
    pub dispersion: bool,
    pub environment_map: bool,
    pub punctual_lights: bool,
}

impl SceneFeatures {
    /// Every feature: the general integrator, the shaders' defaults.
    pub const ALL: SceneFeatures = SceneFeatures {
        textures: true,
        normal_maps: true,
        alpha: true,
        transmission: true,
        volumes: true,
        clearcoat: true,
        sheen: true,
        anisotropy: true,
        iridescence: true,
        diffuse_transmission: true,
        dispersion: true,
        environment_map: true,
        punctual_lights: true,
    };

    /// What the uploaded tables use. Each test is the shader's own condition for running the
    /// feature's code (a factor above zero, a slot with a texture), so a feature left off is
    /// code that would have done nothing.
    pub fn of(materials: &[GpuMaterial], lights: &[GpuLight], environment_map: bool) -> Self {
        let has = |slot: &GpuTextureSlot| slot.offset_index[2].to_bits() != NO_TEXTURE;
        let any = |f: &dyn Fn(&GpuMaterial) -> bool| materials.iter().any(f);
        SceneFeatures {
            textures: any(&|m| slots(m).iter().any(has)),
            normal_maps: any(&|m| has(&m.normal_tex) || has(&m.clearcoat_normal_tex)),
            alpha: any(&|m| m.flags[0] != 0),
            transmission: any(&|m| m.transmission_sigma_a[0] > 0.0),
            volumes: any(&|m| m.flags[1] != 0),
            clearcoat: any(&|m| m.clearcoat[0] > 0.0),
            sheen: any(&|m| m.sheen[..3].iter().any(|&c| c > 0.0)),
            anisotropy: any(&|m| m.anisotropy[0] > 0.0),
            iridescence: any(&|m| m.iridescence[0] > 0.0),
            diffuse_transmission: any(&|m| m.diffuse_transmission[3] > 0.0),
            // media.glsl's material_dispersion: only a refracting (volume) transmission.
            dispersion: any(&|m| {
                m.dispersion[0] > 0.0 && m.transmission_sigma_a[0] > 0.0 && m.flags[1] != 0
            }),
            environment_map,
            punctual_lights: lights.iter().any(|l| {
                [LightKind::Point, LightKind::Spot, LightKind::Directional]
                    .iter()
                    .any(|&k| l.info[0] == k as u32)
            }),
        }
    }

    /// Each feature with its constant's name in lib/features.glsl.
    pub fn named(&self) -> [(&'static str, bool); 13] {
        [
            ("FEATURE_TEXTURES", self.textures),
            ("FEATURE_NORMAL_MAPS", self.normal_maps),
            ("FEATURE_ALPHA", self.alpha),
            ("FEATURE_TRANSMISSION", self.transmission),
            ("FEATURE_VOLUMES", self.volumes),
            ("FEATURE_CLEARCOAT", self.clearcoat),
            ("FEATURE_SHEEN", self.sheen),
            ("FEATURE_ANISOTROPY", self.anisotropy),
            ("FEATURE_ENVIRONMENT_MAP", self.environment_map),
            ("FEATURE_PUNCTUAL_LIGHTS", self.punctual_lights),
            ("FEATURE_IRIDESCENCE", self.iridescence),
            ("FEATURE_DIFFUSE_TRANSMISSION", self.diffuse_transmission),
            ("FEATURE_DISPERSION", self.dispersion),
        ]
    }

    pub fn specialization(&self) -> Specialization {
        Specialization {
            values: self.named().to_vec(),
        }
    }
}

impl std::fmt::Display for SceneFeatures {
    /// The features on, lower case without the prefix ("textures, alpha"), or "none".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let on: Vec<String> = (self.named().iter())
            .filter(|(_, on)| *on)
            .map(|(name, _)| {
                name.trim_start_matches("FEATURE_")
                    .to_lowercase()
                    .replace('_', " ")
            })
            .collect();
        match on.is_empty() {
            true => write!(f, "none"),
            false => write!(f, "{}", on.join(", ")),
        }
    }
}

fn slots(m: &GpuMaterial) -> [GpuTextureSlot; 17] {
    [
        m.base_color_tex,
        m.metallic_roughness_tex,
        m.normal_tex,
        m.emissive_tex,
        m.specular_tex,
        m.specular_color_tex,
        m.transmission_tex,
        m.clearcoat_tex,
        m.clearcoat_roughness_tex,
        m.clearcoat_normal_tex,
        m.sheen_color_tex,
        m.sheen_roughness_tex,
        m.anisotropy_tex,
        m.iridescence_tex,
        m.iridescence_thickness_tex,
        m.diffuse_transmission_tex,
        m.diffuse_transmission_color_tex,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plain() -> GpuMaterial {
        let none = GpuTextureSlot {
            offset_index: [0.0, 0.0, f32::from_bits(NO_TEXTURE), 0.0],
            ..GpuTextureSlot::default()
        };
        GpuMaterial {
            base_color: [0.8; 4],
            anisotropy: [0.0, 1.0, 0.0, 0.0],
            clearcoat: [0.0, 0.0, 1.0, 0.0],
            base_color_tex: none,
            metallic_roughness_tex: none,
            normal_tex: none,
            emissive_tex: none,
            specular_tex: none,
            specular_color_tex: none,
            transmission_tex: none,
            clearcoat_tex: none,
            clearcoat_roughness_tex: none,
            clearcoat_normal_tex: none,
            sheen_color_tex: none,
            sheen_roughness_tex: none,
            anisotropy_tex: none,
            iridescence_tex: none,
            iridescence_thickness_tex: none,
            diffuse_transmission_tex: none,
            diffuse_transmission_color_tex: none,
            ..GpuMaterial::default()
        }
    }

    fn with_texture(mut slot: GpuTextureSlot) -> GpuTextureSlot {
        slot.offset_index[2] = f32::from_bits(3);
        slot
    }

    #[test]
    fn a_plain_scene_uses_nothing_and_each_feature_is_seen_alone() {
        let light = |kind: LightKind| GpuLight {
            info: [kind as u32, 0, 0, 0],
            ..GpuLight::default()
        };
        let triangle = [light(LightKind::Triangle), light(LightKind::Environment)];
        assert_eq!(
            SceneFeatures::of(&[plain()], &triangle, false).to_string(),
            "none"
        );
        let cases: Vec<(&str, GpuMaterial)> = vec![
            ("textures", {
                let mut m = plain();
                m.emissive_tex = with_texture(m.emissive_tex);
                m
            }),
            ("alpha", {
                let mut m = plain();
                m.flags[0] = 2;
                m
            }),
            ("transmission", {
                let mut m = plain();
                m.transmission_sigma_a[0] = 0.5;
                m
            }),
            ("volumes", {
                let mut m = plain();
                m.flags[1] = 1;
                m
            }),
            ("clearcoat", {
                let mut m = plain();
                m.clearcoat[0] = 1.0;
                m
            }),
            ("sheen", {
                let mut m = plain();
                m.sheen[2] = 0.1;
                m
            }),
            ("anisotropy", {
                let mut m = plain();
                m.anisotropy[0] = 0.3;
                m
            }),
            ("iridescence", {
                let mut m = plain();
                m.iridescence[0] = 0.5;
                m
            }),
            ("diffuse transmission", {
                let mut m = plain();
                m.diffuse_transmission[3] = 0.5;
                m
            }),
        ];
        for (name, m) in cases {
            let f = SceneFeatures::of(&[plain(), m], &triangle, false);
            assert_eq!(f.to_string(), name);
        }
        // Dispersion bends refraction only: thin-walled glass has none to specialize.
        let mut glass = plain();
        glass.dispersion[0] = 0.5;
        glass.transmission_sigma_a[0] = 1.0;
        assert_eq!(
            SceneFeatures::of(&[glass], &triangle, false).to_string(),
            "transmission"
        );
        glass.flags[1] = 1;
        assert_eq!(
            SceneFeatures::of(&[glass], &triangle, false).to_string(),
            "transmission, volumes, dispersion"
        );
        let mut normal = plain();
        normal.clearcoat_normal_tex = with_texture(normal.clearcoat_normal_tex);
        assert_eq!(
            SceneFeatures::of(&[normal], &triangle, false).to_string(),
            "textures, normal maps"
        );
        for kind in [LightKind::Point, LightKind::Spot, LightKind::Directional] {
            let f = SceneFeatures::of(&[plain()], &[light(kind)], false);
            assert_eq!(f.to_string(), "punctual lights", "{kind:?}");
        }
        assert_eq!(
            SceneFeatures::of(&[plain()], &triangle, true).to_string(),
            "environment map"
        );
        assert_eq!(
            SceneFeatures::ALL.specialization().values.len(),
            SceneFeatures::ALL.named().len()
        );
    }
}
