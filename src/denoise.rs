//! Final-frame denoising with Intel Open Image Denoise 2.x (the `denoise` feature, crate `oidn`):
//! its `RT` filter on the beauty, guided by the albedo and normal AOVs of the same samples
//! (output/aov.rs gives them as OIDN asks: first non-mirror hit, same pixel filter). It runs on the
//! CPU device, so it is the same on every machine vkrt runs on.

use crate::output::aov::AovImages;
use crate::output::ExrLayer;

/// What the denoiser is called in the EXR's `vkrt.denoiser`.
pub const DENOISER: &str = "Open Image Denoise 2.5 RT filter (hdr, albedo and normal)";

#[derive(Debug, thiserror::Error)]
pub enum DenoiseError {
    #[error(
        "this vkrt was built without Open Image Denoise (cargo feature `denoise`): run \
         scripts/setup.sh, which installs it into .oidn, and build with the default features"
    )]
    NotBuilt,
    #[error("Open Image Denoise: {0}")]
    Oidn(String),
    #[error("denoise: {what} has {len} pixels, not {want} ({width}x{height})")]
    BadSize {
        what: &'static str,
        len: usize,
        want: usize,
        width: u32,
        height: u32,
    },
}

/// The beauty as rendered, as the EXR layer `noisy` beside the denoised R, G, B.
pub fn noisy_layer(rgba: &[f32]) -> ExrLayer {
    ExrLayer {
        name: "noisy".into(),
        channels: (0..3)
            .map(|c| {
                let name = ["R", "G", "B"][c].to_string();
                (name, rgba.iter().skip(c).step_by(4).copied().collect())
            })
            .collect(),
        about: "the beauty as rendered, before denoising (R, G, B are the denoised image)".into(),
    }
}

/// Whether `denoise` can run in this build.
pub fn available() -> Result<(), DenoiseError> {
    match cfg!(feature = "denoise") {
        true => Ok(()),
        false => Err(DenoiseError::NotBuilt),
    }
}

/// The denoised beauty, guided by `aov`'s albedo and normal. `rgba` is linear HDR radiance
/// (rows top to bottom, alpha ignored); so is the result, with alpha 1.
pub fn denoise(
    width: u32,
    height: u32,
    rgba: &[f32],
    aov: &AovImages,
) -> Result<Vec<f32>, DenoiseError> {
    let pixels = width as usize * height as usize;
    for (what, len) in [
        ("color", rgba.len() / 4),
        ("albedo", aov.albedo.len()),
        ("normal", aov.normal.len()),
    ] {
        if len != pixels {
            return Err(DenoiseError::BadSize {
                what,
                len,
                want: pixels,
                width,
                height,
            });
        }
    }
    let color: Vec<f32> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let flat = |v: &[[f32; 3]]| v.iter().flatten().copied().collect::<Vec<f32>>();
    let clean = run(
        width,
        height,
        &color,
        &flat(&aov.albedo),
        &flat(&aov.normal),
    )?;
    Ok(clean
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 1.0])
        .collect())
}

#[cfg(feature = "denoise")]
fn run(
    width: u32,
    height: u32,
    color: &[f32],
    albedo: &[f32],
    normal: &[f32],
) -> Result<Vec<f32>, DenoiseError> {
    let fail = |e: oidn::Error| DenoiseError::Oidn(e.to_string());
    let device = oidn::Device::cpu().map_err(fail)?;
    let mut output = vec![0.0f32; color.len()];
    oidn::RayTracing::try_new(&device)
        .map_err(fail)?
        .hdr(true)
        .srgb(false)
        .filter_quality(oidn::Quality::High)
        .image_dimensions(width as usize, height as usize)
        .albedo_normal(albedo, normal)
        .filter(color, &mut output)
        .map_err(fail)?;
    device.get_error().map_err(fail)?;
    Ok(output)
}

#[cfg(not(feature = "denoise"))]
fn run(_: u32, _: u32, _: &[f32], _: &[f32], _: &[f32]) -> Result<Vec<f32>, DenoiseError> {
    Err(DenoiseError::NotBuilt)
}
