//! Materials (spec Appendix B with KHR_materials_emissive_strength, KHR_materials_specular,
//! KHR_materials_ior, KHR_materials_transmission, KHR_materials_volume, KHR_materials_clearcoat,
//! KHR_materials_sheen, KHR_materials_anisotropy, KHR_materials_iridescence and
//! KHR_texture_transform on every slot; translucency.rs reads KHR_materials_diffuse_transmission
//! and KHR_materials_dispersion),
//! samplers and textures.

use glam::{Vec2, Vec3, Vec4};
use gltf::json;
use gltf::json::validation::Checked;
use gltf::json::Value;

use super::error::{object_name, Fault, GltfErrorKind, Result};
use super::translucency;
use crate::scene::{
    AlphaMode, Anisotropy, Clearcoat, Filter, Iridescence, Material, Sampler, Sheen, Texture,
    TextureRef, TextureTransform, Volume, Wrap,
};

/// The extension's members, read from JSON where the gltf crate does not parse it (the normal
/// texture's `extensions`).
fn transform_from_value(v: &Value) -> (TextureTransform, Option<u32>) {
    let pair = |key: &str, default: Vec2| -> Vec2 {
        match v.get(key).and_then(Value::as_array).map(Vec::as_slice) {
            Some([x, y]) => Vec2::new(
                x.as_f64().unwrap_or(default.x as f64) as f32,
                y.as_f64().unwrap_or(default.y as f64) as f32,
            ),
            _ => default,
        }
    };
    let transform = TextureTransform {
        offset: pair("offset", Vec2::ZERO),
        rotation: v.get("rotation").and_then(Value::as_f64).unwrap_or(0.0) as f32,
        scale: pair("scale", Vec2::ONE),
    };
    let tex_coord = v
        .get("texCoord")
        .and_then(Value::as_u64)
        .and_then(|t| u32::try_from(t).ok());
    (transform, tex_coord)
}

pub(super) struct Slots<'a> {
    root: &'a json::Root,
    pub(super) object: String,
}

impl Slots<'_> {
    fn texture_index(&self, slot: &str, index: usize) -> Result<u32> {
        if index < self.root.textures.len() {
            Ok(index as u32)
        } else {
            Err(Fault::new(
                GltfErrorKind::Invalid,
                self.object.clone(),
                format!("{slot}: texture {index} does not exist"),
            ))
        }
    }

    fn make(
        &self,
        slot: &str,
        index: usize,
        tex_coord: u32,
        transform: Option<(TextureTransform, Option<u32>)>,
    ) -> Result<TextureRef> {
        let texture = self.texture_index(slot, index)?;
        let (transform, override_tc) = transform.unwrap_or_default();
        let mut tex_coord = override_tc.unwrap_or(tex_coord);
        if tex_coord > 1 {
            log::warn!(
                "{}: {slot} reads TEXCOORD_{tex_coord}; only TEXCOORD_0 and TEXCOORD_1 are imported, TEXCOORD_0 is used",
                self.object
            );
            tex_coord = 0;
        }
        Ok(TextureRef {
            texture,
            tex_coord,
            transform,
        })
    }

    fn info(&self, slot: &str, info: &Option<json::texture::Info>) -> Result<Option<TextureRef>> {
        let Some(info) = info else { return Ok(None) };
        let transform = info
            .extensions
            .as_ref()
            .and_then(|e| e.texture_transform.as_ref())
            .map(|t| {
                (
                    TextureTransform {
                        offset: Vec2::from(t.offset.0),
                        rotation: t.rotation.0,
                        scale: Vec2::from(t.scale.0),
                    },
                    t.tex_coord,
                )
            });
        self.make(slot, info.index.value(), info.tex_coord, transform)
            .map(Some)
    }
}

pub(crate) fn load_materials(root: &json::Root) -> Result<Vec<Material>> {
    let mut out = Vec::with_capacity(root.materials.len());
    for (i, m) in root.materials.iter().enumerate() {
        let object = object_name("material", i, m.name.as_deref());
        let slots = Slots {
            root,
            object: object.clone(),
        };
        let pbr = &m.pbr_metallic_roughness;
        let ext = m.extensions.as_ref();
        let strength = ext
            .and_then(|e| e.emissive_strength.as_ref())
            .map_or(1.0, |s| s.emissive_strength.0);
        let specular = ext.and_then(|e| e.specular.as_ref());
        let transmission = ext.and_then(|e| e.transmission.as_ref());
        if let Some(t) = transmission {
            let f = t.transmission_factor.0;
            if !(0.0..=1.0).contains(&f) {
                return Err(Fault::new(
                    GltfErrorKind::Invalid,
                    object,
                    format!("KHR_materials_transmission: transmissionFactor {f} is outside [0, 1]"),
                ));
            }
        }
        let clearcoat = match ext.and_then(|e| e.others.get("KHR_materials_clearcoat")) {
            Some(v) => load_clearcoat(&slots, v)?,
            None => None,
        };
        let sheen = match ext.and_then(|e| e.others.get("KHR_materials_sheen")) {
            Some(v) => Some(load_sheen(&slots, v)?),
            None => None,
        };
        let anisotropy = match ext.and_then(|e| e.others.get("KHR_materials_anisotropy")) {
            Some(v) => Some(load_anisotropy(&slots, v)?),
            None => None,
        };
        let iridescence = match ext.and_then(|e| e.others.get("KHR_materials_iridescence")) {
            Some(v) => Some(load_iridescence(&slots, v)?),
            None => None,
        };
        let diffuse_transmission =
            match ext.and_then(|e| e.others.get("KHR_materials_diffuse_transmission")) {
                Some(v) => Some(translucency::load_diffuse_transmission(&slots, v)?),
                None => None,
            };
        let dispersion = match ext.and_then(|e| e.others.get("KHR_materials_dispersion")) {
            Some(v) => translucency::load_dispersion(&slots, v)?,
            None => 0.0,
        };
        let volume = match ext.and_then(|e| e.volume.as_ref()) {
            Some(v) => load_volume(&slots, v)?,
            None => None,
        };
        let normal_texture = match &m.normal_texture {
            Some(n) => {
                let transform = n
                    .extensions
                    .as_ref()
                    .and_then(|e| e.others.get("KHR_texture_transform"))
                    .map(transform_from_value);
                Some(slots.make("normalTexture", n.index.value(), n.tex_coord, transform)?)
            }
            None => None,
        };
        if m.occlusion_texture.is_some() {
            log::debug!("{object}: occlusion texture ignored (a path tracer computes occlusion)");
        }
        let alpha_mode = match m.alpha_mode {
            Checked::Valid(json::material::AlphaMode::Opaque) => AlphaMode::Opaque,
            Checked::Valid(json::material::AlphaMode::Mask) => AlphaMode::Mask {
                cutoff: m.alpha_cutoff.map_or(0.5, |c| c.0),
            },
            Checked::Valid(json::material::AlphaMode::Blend) => AlphaMode::Blend,
            Checked::Invalid => {
                return Err(Fault::new(
                    GltfErrorKind::Parse,
                    object,
                    "invalid alphaMode",
                ))
            }
        };
        out.push(Material {
            name: m.name.clone().unwrap_or_else(|| format!("material {i}")),
            base_color: Vec4::from(pbr.base_color_factor.0),
            base_color_texture: slots.info("baseColorTexture", &pbr.base_color_texture)?,
            metallic: pbr.metallic_factor.0,
            roughness: pbr.roughness_factor.0,
            metallic_roughness_texture: slots
                .info("metallicRoughnessTexture", &pbr.metallic_roughness_texture)?,
            normal_scale: m.normal_texture.as_ref().map_or(1.0, |n| n.scale),
            normal_texture,
            emission: Vec3::from(m.emissive_factor.0) * strength,
            emissive_texture: slots.info("emissiveTexture", &m.emissive_texture)?,
            specular: specular.map_or(1.0, |s| s.specular_factor.0),
            specular_texture: match specular {
                Some(s) => slots.info("specularTexture", &s.specular_texture)?,
                None => None,
            },
            specular_color: specular.map_or(Vec3::ONE, |s| Vec3::from(s.specular_color_factor.0)),
            specular_color_texture: match specular {
                Some(s) => slots.info("specularColorTexture", &s.specular_color_texture)?,
                None => None,
            },
            ior: ext.and_then(|e| e.ior.as_ref()).map_or(1.5, |i| i.ior.0),
            transmission: transmission.map_or(0.0, |t| t.transmission_factor.0),
            transmission_texture: match transmission {
                Some(t) => slots.info("transmissionTexture", &t.transmission_texture)?,
                None => None,
            },
            volume,
            clearcoat,
            sheen,
            anisotropy,
            iridescence,
            diffuse_transmission,
            dispersion,
            alpha_mode,
        });
    }
    Ok(out)
}

/// A textureInfo (or normalTextureInfo) the gltf crate leaves as JSON: index, texCoord and
/// KHR_texture_transform.
pub(super) fn texture_from_value(
    slots: &Slots,
    slot: &str,
    v: Option<&Value>,
) -> Result<Option<TextureRef>> {
    let Some(v) = v else { return Ok(None) };
    let Some(index) = v.get("index").and_then(Value::as_u64) else {
        return Err(Fault::new(
            GltfErrorKind::Invalid,
            slots.object.clone(),
            format!("{slot}: no texture index"),
        ));
    };
    let tex_coord = match v.get("texCoord") {
        None => 0,
        Some(t) => match t.as_u64().and_then(|t| u32::try_from(t).ok()) {
            Some(t) => t,
            None => {
                return Err(Fault::new(
                    GltfErrorKind::Invalid,
                    slots.object.clone(),
                    format!("{slot}: texCoord {t} is not a texture set index"),
                ))
            }
        },
    };
    let transform = v
        .get("extensions")
        .and_then(|e| e.get("KHR_texture_transform"))
        .map(transform_from_value);
    slots
        .make(
            slot,
            usize::try_from(index).unwrap_or(usize::MAX),
            tex_coord,
            transform,
        )
        .map(Some)
}

/// KHR_materials_clearcoat (the gltf crate does not parse it). clearcoatFactor 0 (its default)
/// is no coat.
fn load_clearcoat(slots: &Slots, v: &Value) -> Result<Option<Clearcoat>> {
    let number = |key: &str| unit_number(slots, "KHR_materials_clearcoat", v, key);
    let factor = number("clearcoatFactor")?;
    let roughness = number("clearcoatRoughnessFactor")?;
    if factor == 0.0 {
        return Ok(None);
    }
    let normal = v.get("clearcoatNormalTexture");
    Ok(Some(Clearcoat {
        factor,
        texture: texture_from_value(slots, "clearcoatTexture", v.get("clearcoatTexture"))?,
        roughness,
        roughness_texture: texture_from_value(
            slots,
            "clearcoatRoughnessTexture",
            v.get("clearcoatRoughnessTexture"),
        )?,
        normal_texture: texture_from_value(slots, "clearcoatNormalTexture", normal)?,
        normal_scale: normal
            .and_then(|n| n.get("scale"))
            .and_then(Value::as_f64)
            .unwrap_or(1.0) as f32,
    }))
}

/// Member `key` of extension `ext`'s object `v`: a number in [0, 1], 0 when absent.
pub(super) fn unit_number(slots: &Slots, ext: &str, v: &Value, key: &str) -> Result<f32> {
    match v.get(key) {
        None => Ok(0.0),
        Some(x) => match x.as_f64() {
            Some(f) if (0.0..=1.0).contains(&f) => Ok(f as f32),
            _ => Err(Fault::new(
                GltfErrorKind::Invalid,
                slots.object.clone(),
                format!("{ext}: {key} {x} is not a number in [0, 1]"),
            )),
        },
    }
}

/// An extension's value must be a JSON object (its members' defaults apply to `{}`).
pub(super) fn extension_object(slots: &Slots, ext: &str, v: &Value) -> Result<()> {
    if v.is_object() {
        Ok(())
    } else {
        Err(Fault::new(
            GltfErrorKind::Invalid,
            slots.object.clone(),
            format!("{ext}: {v} is not an object"),
        ))
    }
}

/// KHR_materials_sheen (the gltf crate does not parse it). Present is a sheen, even with the
/// default black colour (which the spec says disables the layer).
fn load_sheen(slots: &Slots, v: &Value) -> Result<Sheen> {
    const EXT: &str = "KHR_materials_sheen";
    extension_object(slots, EXT, v)?;
    let color = unit_color(slots, EXT, v, "sheenColorFactor", Vec3::ZERO)?;
    Ok(Sheen {
        color,
        color_texture: texture_from_value(slots, "sheenColorTexture", v.get("sheenColorTexture"))?,
        roughness: unit_number(slots, EXT, v, "sheenRoughnessFactor")?,
        roughness_texture: texture_from_value(
            slots,
            "sheenRoughnessTexture",
            v.get("sheenRoughnessTexture"),
        )?,
    })
}

/// An extension's colour member: three numbers in [0, 1], or `default` when absent.
pub(super) fn unit_color(
    slots: &Slots,
    ext: &str,
    v: &Value,
    key: &str,
    default: Vec3,
) -> Result<Vec3> {
    let Some(x) = v.get(key) else {
        return Ok(default);
    };
    let unit = |c: &Value| c.as_f64().filter(|f| (0.0..=1.0).contains(f));
    match x.as_array().map(Vec::as_slice) {
        Some([r, g, b]) => match (unit(r), unit(g), unit(b)) {
            (Some(r), Some(g), Some(b)) => Ok(Vec3::new(r as f32, g as f32, b as f32)),
            _ => Err(bad_color(slots, ext, key, x)),
        },
        _ => Err(bad_color(slots, ext, key, x)),
    }
}

fn bad_color(slots: &Slots, ext: &str, key: &str, x: &Value) -> Fault {
    Fault::new(
        GltfErrorKind::Invalid,
        slots.object.clone(),
        format!("{ext}: {key} {x} is not 3 numbers in [0, 1]"),
    )
}

/// KHR_materials_iridescence (the gltf crate does not parse it). Present is Some, even with the
/// default factor 0.
fn load_iridescence(slots: &Slots, v: &Value) -> Result<Iridescence> {
    const EXT: &str = "KHR_materials_iridescence";
    extension_object(slots, EXT, v)?;
    let d = Iridescence::default();
    // A number of at least `min`, or the default when absent.
    let at_least = |key: &str, min: f64, default: f32, what: &str| -> Result<f32> {
        match v.get(key) {
            None => Ok(default),
            Some(x) => match x.as_f64() {
                Some(f) if f >= min && f.is_finite() => Ok(f as f32),
                _ => Err(Fault::new(
                    GltfErrorKind::Invalid,
                    slots.object.clone(),
                    format!("{EXT}: {key} {x} is not {what}"),
                )),
            },
        }
    };
    let thickness_min = at_least(
        "iridescenceThicknessMinimum",
        0.0,
        d.thickness_min,
        "a number of nm >= 0",
    )?;
    let thickness_max = at_least(
        "iridescenceThicknessMaximum",
        0.0,
        d.thickness_max,
        "a number of nm >= 0",
    )?;
    Ok(Iridescence {
        factor: unit_number(slots, EXT, v, "iridescenceFactor")?,
        texture: texture_from_value(slots, "iridescenceTexture", v.get("iridescenceTexture"))?,
        ior: at_least("iridescenceIor", 1.0, d.ior, "a number >= 1")?,
        thickness_min,
        thickness_max,
        thickness_texture: texture_from_value(
            slots,
            "iridescenceThicknessTexture",
            v.get("iridescenceThicknessTexture"),
        )?,
    })
}

/// KHR_materials_anisotropy (the gltf crate does not parse it). Present is Some, even with the
/// default strength 0.
fn load_anisotropy(slots: &Slots, v: &Value) -> Result<Anisotropy> {
    const EXT: &str = "KHR_materials_anisotropy";
    extension_object(slots, EXT, v)?;
    let rotation = match v.get("anisotropyRotation") {
        None => 0.0,
        Some(x) => match x.as_f64().map(|f| f as f32) {
            Some(f) if f.is_finite() => f,
            _ => {
                return Err(Fault::new(
                    GltfErrorKind::Invalid,
                    slots.object.clone(),
                    format!("{EXT}: anisotropyRotation {x} is not a finite number (radians)"),
                ))
            }
        },
    };
    Ok(Anisotropy {
        strength: unit_number(slots, EXT, v, "anisotropyStrength")?,
        rotation,
        texture: texture_from_value(slots, "anisotropyTexture", v.get("anisotropyTexture"))?,
    })
}

/// KHR_materials_volume; thicknessFactor 0 (its default) declares the material thin-walled.
fn load_volume(slots: &Slots, v: &json::extensions::material::Volume) -> Result<Option<Volume>> {
    let distance = v.attenuation_distance.0;
    if distance.is_nan() || distance <= 0.0 {
        return Err(Fault::new(
            GltfErrorKind::Invalid,
            slots.object.clone(),
            format!("KHR_materials_volume: attenuationDistance {distance} is not positive"),
        ));
    }
    let color = Vec3::from(v.attenuation_color.0);
    if !(color.min_element() >= 0.0 && color.max_element() <= 1.0) {
        return Err(Fault::new(
            GltfErrorKind::Invalid,
            slots.object.clone(),
            format!("KHR_materials_volume: attenuationColor {color} is outside [0, 1]"),
        ));
    }
    let thickness = v.thickness_factor.0;
    if thickness.is_nan() || thickness < 0.0 {
        return Err(Fault::new(
            GltfErrorKind::Invalid,
            slots.object.clone(),
            format!("KHR_materials_volume: thicknessFactor {thickness} is negative"),
        ));
    }
    if thickness == 0.0 {
        return Ok(None);
    }
    Ok(Some(Volume {
        thickness,
        thickness_texture: slots.info("thicknessTexture", &v.thickness_texture)?,
        attenuation_color: color,
        attenuation_distance: distance,
    }))
}

fn wrap(w: &Checked<json::texture::WrappingMode>) -> Wrap {
    match w {
        Checked::Valid(json::texture::WrappingMode::ClampToEdge) => Wrap::ClampToEdge,
        Checked::Valid(json::texture::WrappingMode::MirroredRepeat) => Wrap::MirroredRepeat,
        _ => Wrap::Repeat,
    }
}

pub(crate) fn sampler(s: &json::texture::Sampler) -> Sampler {
    use json::texture::{MagFilter as Mag, MinFilter as Min};
    let mag_filter = match s.mag_filter {
        Some(Checked::Valid(Mag::Nearest)) => Filter::Nearest,
        _ => Filter::Linear,
    };
    let (min_filter, mipmap_filter) = match s.min_filter {
        Some(Checked::Valid(Min::Nearest)) => (Filter::Nearest, None),
        Some(Checked::Valid(Min::Linear)) => (Filter::Linear, None),
        Some(Checked::Valid(Min::NearestMipmapNearest)) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(Checked::Valid(Min::LinearMipmapNearest)) => (Filter::Linear, Some(Filter::Nearest)),
        Some(Checked::Valid(Min::NearestMipmapLinear)) => (Filter::Nearest, Some(Filter::Linear)),
        _ => (Filter::Linear, Some(Filter::Linear)),
    };
    Sampler {
        mag_filter,
        min_filter,
        mipmap_filter,
        wrap_s: wrap(&s.wrap_s),
        wrap_t: wrap(&s.wrap_t),
    }
}

/// The image a texture samples: KHR_texture_basisu's KTX2 image where the texture has one
/// (its `source`, if any, is the fallback for readers without the extension), else `source`.
fn texture_source(t: &json::Texture) -> std::result::Result<usize, String> {
    let basisu = t
        .extensions
        .as_ref()
        .and_then(|e| e.others.get("KHR_texture_basisu"));
    match basisu {
        Some(ext) => match ext.get("source").and_then(json::Value::as_u64) {
            Some(i) => Ok(i as usize),
            None => Err("KHR_texture_basisu has no source image".into()),
        },
        // gltf-json marks a missing `source` as u32::MAX (allow_empty_texture).
        None if t.source.value() == u32::MAX as usize => {
            Err("has no source image (and no KHR_texture_basisu image)".into())
        }
        None => Ok(t.source.value()),
    }
}

/// Samplers (glTF's, then `Sampler::gltf_default()` once if some texture has none) and textures,
/// index for index with the file's.
pub(crate) fn load_textures(root: &json::Root) -> Result<(Vec<Sampler>, Vec<Texture>)> {
    let mut samplers: Vec<Sampler> = root.samplers.iter().map(sampler).collect();
    let mut default_sampler = None;
    let mut textures = Vec::with_capacity(root.textures.len());
    for (i, t) in root.textures.iter().enumerate() {
        let object = object_name("texture", i, t.name.as_deref());
        let image =
            texture_source(t).map_err(|m| Fault::new(GltfErrorKind::Invalid, &object, m))?;
        if image >= root.images.len() {
            return Err(Fault::new(
                GltfErrorKind::Invalid,
                object,
                format!("image {image} does not exist"),
            ));
        }
        let sampler = match t.sampler {
            Some(s) if s.value() < samplers.len() => s.value() as u32,
            Some(s) => {
                return Err(Fault::new(
                    GltfErrorKind::Invalid,
                    object,
                    format!("sampler {} does not exist", s.value()),
                ))
            }
            None => *default_sampler.get_or_insert_with(|| {
                samplers.push(Sampler::gltf_default());
                samplers.len() as u32 - 1
            }),
        };
        textures.push(Texture {
            name: t.name.clone().unwrap_or_else(|| format!("texture {i}")),
            image: image as u32,
            sampler,
        });
    }
    Ok((samplers, textures))
}
