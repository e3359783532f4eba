//! KHR_materials_diffuse_transmission and KHR_materials_dispersion, which the gltf crate does not
//! parse: light through a material that is not clear glass, and glass whose IOR depends on the
//! wavelength.

use glam::Vec3;
use gltf::json::Value;

use super::error::{Fault, GltfErrorKind, Result};
use super::materials::{extension_object, texture_from_value, unit_color, unit_number, Slots};
use crate::scene::DiffuseTransmission;

/// KHR_materials_diffuse_transmission. Present is Some, even with the default factor 0.
pub(super) fn load_diffuse_transmission(slots: &Slots, v: &Value) -> Result<DiffuseTransmission> {
    const EXT: &str = "KHR_materials_diffuse_transmission";
    extension_object(slots, EXT, v)?;
    let color = unit_color(slots, EXT, v, "diffuseTransmissionColorFactor", Vec3::ONE)?;
    Ok(DiffuseTransmission {
        factor: unit_number(slots, EXT, v, "diffuseTransmissionFactor")?,
        texture: texture_from_value(
            slots,
            "diffuseTransmissionTexture",
            v.get("diffuseTransmissionTexture"),
        )?,
        color,
        color_texture: texture_from_value(
            slots,
            "diffuseTransmissionColorTexture",
            v.get("diffuseTransmissionColorTexture"),
        )?,
    })
}

/// KHR_materials_dispersion: `dispersion` (20 / the Abbe number), any finite number >= 0 (the
/// extension calls values over 1 exaggerated, not invalid).
pub(super) fn load_dispersion(slots: &Slots, v: &Value) -> Result<f32> {
    const EXT: &str = "KHR_materials_dispersion";
    extension_object(slots, EXT, v)?;
    match v.get("dispersion") {
        None => Ok(0.0),
        Some(x) => match x.as_f64() {
            Some(f) if f >= 0.0 && (f as f32).is_finite() => Ok(f as f32),
            _ => Err(Fault::new(
                GltfErrorKind::Invalid,
                slots.object.clone(),
                format!("{EXT}: dispersion {x} is not a number >= 0"),
            )),
        },
    }
}
