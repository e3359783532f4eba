//! glTF metallic-roughness materials with the extensions vkrt reads (KHR_materials_emissive_strength,
//! KHR_materials_specular, KHR_materials_ior, KHR_materials_transmission, KHR_materials_volume,
//! KHR_materials_clearcoat, KHR_materials_sheen, KHR_materials_anisotropy,
//! KHR_materials_iridescence, KHR_materials_diffuse_transmission, KHR_materials_dispersion,
//! KHR_texture_transform).

use glam::{Vec2, Vec3, Vec4};

/// KHR_texture_transform: uv' = T(offset) R(rotation) S(scale) uv.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureTransform {
    pub offset: Vec2,
    /// Radians, counter-clockwise in UV space as the extension defines it.
    pub rotation: f32,
    pub scale: Vec2,
}

impl Default for TextureTransform {
    fn default() -> Self {
        Self {
            offset: Vec2::ZERO,
            rotation: 0.0,
            scale: Vec2::ONE,
        }
    }
}

impl TextureTransform {
    /// The 2x3 matrix (columns) of the extension's reference code: translation x rotation x scale.
    pub fn matrix(&self) -> [Vec2; 3] {
        let (s, c) = self.rotation.sin_cos();
        [
            Vec2::new(c * self.scale.x, -s * self.scale.x),
            Vec2::new(s * self.scale.y, c * self.scale.y),
            self.offset,
        ]
    }

    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let [a, b, t] = self.matrix();
        a * uv.x + b * uv.y + t
    }
}

/// A material slot's texture: which texture, which UV set, and how the UVs are transformed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    pub texture: u32,
    pub tex_coord: u32,
    pub transform: TextureTransform,
}

impl TextureRef {
    pub fn new(texture: u32) -> TextureRef {
        TextureRef {
            texture,
            tex_coord: 0,
            transform: TextureTransform::default(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlphaMode {
    Opaque,
    /// Texels with alpha below the cutoff are holes for every ray.
    Mask {
        cutoff: f32,
    },
    /// Treated as stochastic coverage: a ray passes a texel with probability 1 - alpha.
    Blend,
}

/// How many texture slots a material has (`Material::texture_slots`).
pub const TEXTURE_SLOTS: usize = 17;

/// The glTF 2.0 metallic-roughness material (spec Appendix B) with KHR_materials_specular.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Linear RGBA factor; multiplied by the (sRGB-decoded) texture.
    pub base_color: Vec4,
    pub base_color_texture: Option<TextureRef>,
    pub metallic: f32,
    pub roughness: f32,
    /// Metalness in B, roughness in G.
    pub metallic_roughness_texture: Option<TextureRef>,
    pub normal_texture: Option<TextureRef>,
    pub normal_scale: f32,
    /// emissiveFactor x KHR_materials_emissive_strength, linear radiance.
    pub emission: Vec3,
    pub emissive_texture: Option<TextureRef>,
    /// KHR_materials_specular: specularFactor (texture alpha) and specularColorFactor (texture rgb).
    pub specular: f32,
    pub specular_texture: Option<TextureRef>,
    pub specular_color: Vec3,
    pub specular_color_texture: Option<TextureRef>,
    /// KHR_materials_ior; glTF's default 1.5 otherwise.
    pub ior: f32,
    /// KHR_materials_transmission: the fraction of the dielectric base that is a rough
    /// dielectric BTDF instead of the diffuse lobe (factor x texture red).
    pub transmission: f32,
    pub transmission_texture: Option<TextureRef>,
    /// KHR_materials_volume; `None` is thin-walled (no extension, or thicknessFactor 0).
    pub volume: Option<Volume>,
    /// KHR_materials_clearcoat: a GGX coat over everything else.
    pub clearcoat: Option<Clearcoat>,
    /// KHR_materials_sheen: a Charlie sheen layer over the base, under the coat.
    pub sheen: Option<Sheen>,
    /// KHR_materials_anisotropy: stretches the base's GGX specular lobe along a direction.
    pub anisotropy: Option<Anisotropy>,
    /// KHR_materials_iridescence: a thin film over the base, its Fresnel in place of Schlick's.
    pub iridescence: Option<Iridescence>,
    /// KHR_materials_diffuse_transmission: a Lambertian transmission lobe sharing the diffuse
    /// base's energy.
    pub diffuse_transmission: Option<DiffuseTransmission>,
    /// KHR_materials_dispersion: 20 / the Abbe number (0: none). It bends a refracting
    /// (volume) transmission by wavelength; a thin-walled material does not refract, so it reads
    /// nothing there.
    pub dispersion: f32,
    pub alpha_mode: AlphaMode,
}

/// KHR_materials_diffuse_transmission: of the diffuse base under the specular layer, the share
/// `factor` leaves through the far side as Lambertian transmission in `color`, the rest is the
/// diffuse reflection of the base colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffuseTransmission {
    /// diffuseTransmissionFactor (x texture alpha).
    pub factor: f32,
    pub texture: Option<TextureRef>,
    /// diffuseTransmissionColorFactor (linear, x texture rgb, an sRGB texture).
    pub color: Vec3,
    pub color_texture: Option<TextureRef>,
}

impl Default for DiffuseTransmission {
    /// The extension's defaults.
    fn default() -> Self {
        Self {
            factor: 0.0,
            texture: None,
            color: Vec3::ONE,
            color_texture: None,
        }
    }
}

/// KHR_materials_iridescence: a dielectric thin film on the surface (Belcour and Barla 2017).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iridescence {
    /// iridescenceFactor (x texture red): how much of the Fresnel is the film's.
    pub factor: f32,
    pub texture: Option<TextureRef>,
    /// iridescenceIor: the film's IOR.
    pub ior: f32,
    /// The film's thickness in nm: mix(minimum, maximum, thickness texture green), the maximum
    /// without a texture.
    pub thickness_min: f32,
    pub thickness_max: f32,
    pub thickness_texture: Option<TextureRef>,
}

impl Default for Iridescence {
    /// The extension's defaults.
    fn default() -> Self {
        Self {
            factor: 0.0,
            texture: None,
            ior: 1.3,
            thickness_min: 100.0,
            thickness_max: 400.0,
            thickness_texture: None,
        }
    }
}

/// KHR_materials_sheen: back-scattering of fibres (Estevez and Kulla 2017's Charlie lobe).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sheen {
    /// sheenColorFactor (linear, x texture rgb, an sRGB texture).
    pub color: Vec3,
    pub color_texture: Option<TextureRef>,
    /// sheenRoughnessFactor (x texture alpha); the Charlie alpha is roughness^2.
    pub roughness: f32,
    pub roughness_texture: Option<TextureRef>,
}

impl Default for Sheen {
    fn default() -> Self {
        Self {
            color: Vec3::ZERO,
            color_texture: None,
            roughness: 0.0,
            roughness_texture: None,
        }
    }
}

/// KHR_materials_anisotropy: the specular lobe's roughness along the anisotropy direction is
/// mix(alpha, 1, strength^2); across it, alpha.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Anisotropy {
    /// anisotropyStrength in [0, 1] (x texture blue).
    pub strength: f32,
    /// anisotropyRotation: radians, counter-clockwise from the tangent in tangent space.
    pub rotation: f32,
    /// anisotropyTexture: rg the direction in tangent space (as a normal map's xy), b strength.
    pub texture: Option<TextureRef>,
}

/// KHR_materials_clearcoat: a dielectric coat (IOR 1.5) with its own roughness and normal map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearcoat {
    /// clearcoatFactor (x texture red): the coat's weight.
    pub factor: f32,
    pub texture: Option<TextureRef>,
    /// clearcoatRoughnessFactor (x texture green); GGX alpha = roughness^2.
    pub roughness: f32,
    pub roughness_texture: Option<TextureRef>,
    pub normal_texture: Option<TextureRef>,
    pub normal_scale: f32,
}

impl Default for Clearcoat {
    fn default() -> Self {
        Self {
            factor: 0.0,
            texture: None,
            roughness: 0.0,
            roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
        }
    }
}

/// KHR_materials_volume: the mesh encloses a homogeneous absorbing medium behind the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Volume {
    /// thicknessFactor (x texture green): a rasterizer's stand-in for the distance a refracted
    /// ray travels inside. The path tracer measures that distance on the mesh itself, as the
    /// extension advises, so it reads neither; they are kept for `vkrt info` and the viewer.
    pub thickness: f32,
    pub thickness_texture: Option<TextureRef>,
    /// Light that travels attenuation_distance inside is attenuation_color of what it was.
    pub attenuation_color: Vec3,
    /// Metres; infinite (the extension's default) is no absorption.
    pub attenuation_distance: f32,
}

impl Default for Volume {
    fn default() -> Self {
        Self {
            thickness: 0.0,
            thickness_texture: None,
            attenuation_color: Vec3::ONE,
            attenuation_distance: f32::INFINITY,
        }
    }
}

impl Volume {
    /// Beer-Lambert's absorption coefficient per metre, -ln(colour) / distance (0: none). A
    /// colour channel of 0 absorbs everything: a finite coefficient large enough that nothing
    /// survives a micrometre, so the shader never multiplies infinity by zero.
    pub fn sigma_a(&self) -> Vec3 {
        if !(self.attenuation_distance.is_finite() && self.attenuation_distance > 0.0) {
            return Vec3::ZERO;
        }
        let c = self.attenuation_color.clamp(Vec3::splat(1e-30), Vec3::ONE);
        Vec3::new(-c.x.ln(), -c.y.ln(), -c.z.ln()) / self.attenuation_distance
    }
}

impl Default for Material {
    /// glTF's defaults: white, metallic 1, roughness 1, specular 1, IOR 1.5, opaque. (glTF's
    /// doubleSided is not kept: vkrt shades both faces of every triangle, see README.)
    fn default() -> Self {
        Self {
            name: String::new(),
            base_color: Vec4::ONE,
            base_color_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            emission: Vec3::ZERO,
            emissive_texture: None,
            specular: 1.0,
            specular_texture: None,
            specular_color: Vec3::ONE,
            specular_color_texture: None,
            ior: 1.5,
            transmission: 0.0,
            transmission_texture: None,
            volume: None,
            clearcoat: None,
            sheen: None,
            anisotropy: None,
            iridescence: None,
            diffuse_transmission: None,
            dispersion: 0.0,
            alpha_mode: AlphaMode::Opaque,
        }
    }
}

impl Material {
    /// A pure Lambertian reflector: no specular lobe at all (KHR_materials_specular factor 0).
    pub fn diffuse(name: &str, base_color: Vec3) -> Self {
        Self {
            name: name.into(),
            base_color: base_color.extend(1.0),
            metallic: 0.0,
            roughness: 1.0,
            specular: 0.0,
            ..Self::default()
        }
    }

    /// A Lambertian reflector whose front face also emits `emission`.
    pub fn emitter(name: &str, base_color: Vec3, emission: Vec3) -> Self {
        Self {
            emission,
            ..Self::diffuse(name, base_color)
        }
    }

    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }

    /// True when some rays may pass through the surface (the any-hit / candidate path is needed).
    pub fn is_cutout(&self) -> bool {
        !matches!(self.alpha_mode, AlphaMode::Opaque)
    }

    /// True when some light passes straight through the surface (KHR_materials_transmission;
    /// diffuse transmission scatters, so AO rays do not see through it).
    pub fn is_transmissive(&self) -> bool {
        self.transmission > 0.0
    }

    /// Every texture the material names, the volume's thickness (which nothing samples) too.
    pub fn texture_refs(&self) -> impl Iterator<Item = &TextureRef> {
        let thickness = self
            .volume
            .as_ref()
            .and_then(|v| v.thickness_texture.as_ref());
        self.texture_uses().map(|(r, _)| r).chain(thickness)
    }

    /// Every texture the shaders sample, with whether its slot holds colour (sRGB-encoded, as
    /// glTF defines base colour, emissive, specular colour, sheen colour and diffuse
    /// transmission colour) rather than data. The upload makes one view per (texture, space).
    pub fn texture_uses(&self) -> impl Iterator<Item = (&TextureRef, bool)> {
        self.texture_slots()
            .into_iter()
            .filter_map(|(r, srgb)| r.map(|r| (r, srgb)))
    }

    /// The sampled slots in the material table's order (`MaterialData`'s `*_tex` members, which
    /// the upload destructures this into), each with its colour space: the one list of them, so
    /// the views uploaded and the slots that read them cannot disagree.
    pub fn texture_slots(&self) -> [(Option<&TextureRef>, bool); TEXTURE_SLOTS] {
        let clearcoat = self.clearcoat.as_ref();
        let sheen = self.sheen.as_ref();
        let iridescence = self.iridescence.as_ref();
        let dt = self.diffuse_transmission.as_ref();
        [
            (self.base_color_texture.as_ref(), true),
            (self.metallic_roughness_texture.as_ref(), false),
            (self.normal_texture.as_ref(), false),
            (self.emissive_texture.as_ref(), true),
            (self.specular_texture.as_ref(), false),
            (self.specular_color_texture.as_ref(), true),
            (self.transmission_texture.as_ref(), false),
            (clearcoat.and_then(|c| c.texture.as_ref()), false),
            (clearcoat.and_then(|c| c.roughness_texture.as_ref()), false),
            (clearcoat.and_then(|c| c.normal_texture.as_ref()), false),
            (sheen.and_then(|s| s.color_texture.as_ref()), true),
            (sheen.and_then(|s| s.roughness_texture.as_ref()), false),
            (
                self.anisotropy.as_ref().and_then(|a| a.texture.as_ref()),
                false,
            ),
            (iridescence.and_then(|i| i.texture.as_ref()), false),
            (
                iridescence.and_then(|i| i.thickness_texture.as_ref()),
                false,
            ),
            (dt.and_then(|d| d.texture.as_ref()), false),
            (dt.and_then(|d| d.color_texture.as_ref()), true),
        ]
    }
}
