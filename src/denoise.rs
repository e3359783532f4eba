//! Final-frame denoising with Intel Open Image Denoise 2.x (the `denoise` feature, crate `oidn`),
//! as OIDN's documentation recommends for final frames: the albedo and normal AOVs (output/aov.rs
//! gives them as OIDN asks: first non-mirror hit, same pixel filter) are each denoised first by
//! their own `RT` filter, and the beauty's `RT` filter then takes them with `cleanAux`, trusting
//! their detail instead of treating it as possible noise. Without the prefilter, `cleanAux`
//! would keep the auxiliaries' noise (through glass, at textured edges) in the result. It runs
//! on the CPU device, so it is the same on every machine vkrt runs on.

#[cfg(feature = "denoise")]
mod ffi;

use crate::output::aov::AovImages;
use crate::output::ExrLayer;

/// What the denoiser is called in the EXR's `vkrt.denoiser`.
pub const DENOISER: &str = "Open Image Denoise 2.5 RT filter (hdr; albedo and normal each \
                            prefiltered by their own RT filter, then cleanAux)";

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

/// The denoised beauty, guided by `aov`'s albedo and normal, each prefiltered (`prefilter`)
/// and given with `cleanAux`. `rgba` is linear HDR radiance (rows top to bottom, alpha
/// ignored); so is the result, with alpha 1.
///
/// Pixels where no camera ray hit anything keep their rendered value: they see the
/// environment directly, with no path noise (a uniform one's value is exact), and the filter
/// could only carry the neighbouring surfaces' noise into them. With cleanAux it did: on
/// DamagedHelmet under a uniform sky its FLIP over those pixels was 1.5x the old denoiser's.
pub fn denoise(
    width: u32,
    height: u32,
    rgba: &[f32],
    aov: &AovImages,
) -> Result<Vec<f32>, DenoiseError> {
    let clean = prefilter(width, height, aov)?;
    let mut out = denoise_guided(width, height, rgba, &clean, true)?;
    for ((px, noisy), depth) in out
        .chunks_exact_mut(4)
        .zip(rgba.chunks_exact(4))
        .zip(&aov.depth)
    {
        if depth.is_infinite() {
            px[..3].copy_from_slice(&noisy[..3]);
        }
    }
    Ok(out)
}

/// Albedo and normal images, one value per pixel, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Auxiliaries {
    pub albedo: Vec<[f32; 3]>,
    pub normal: Vec<[f32; 3]>,
}

impl Auxiliaries {
    /// `aov`'s as rendered, noise included.
    pub fn noisy(aov: &AovImages) -> Auxiliaries {
        Auxiliaries {
            albedo: aov.albedo.clone(),
            normal: aov.normal.clone(),
        }
    }
}

/// `aov`'s albedo and normal, each denoised by an `RT` filter given it alone (OIDN has
/// weights trained for each), as `cleanAux` expects them.
pub fn prefilter(width: u32, height: u32, aov: &AovImages) -> Result<Auxiliaries, DenoiseError> {
    check_size(
        width,
        height,
        &[("albedo", aov.albedo.len()), ("normal", aov.normal.len())],
    )?;
    let [albedo, normal] = run_prefilter(width, height, &flat(&aov.albedo), &flat(&aov.normal))?;
    let unflat = |v: Vec<f32>| v.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    Ok(Auxiliaries {
        albedo: unflat(albedo),
        normal: unflat(normal),
    })
}

/// The beauty's `RT` filter alone, guided by `aux` and told with `clean_aux` whether they are
/// noise-free. `denoise` is this with prefiltered auxiliaries and `clean_aux`; noisy ones
/// without it are OIDN's interactive mode (and vkrt's denoiser before issue 30).
pub fn denoise_guided(
    width: u32,
    height: u32,
    rgba: &[f32],
    aux: &Auxiliaries,
    clean_aux: bool,
) -> Result<Vec<f32>, DenoiseError> {
    check_size(
        width,
        height,
        &[
            ("color", rgba.len() / 4),
            ("albedo", aux.albedo.len()),
            ("normal", aux.normal.len()),
        ],
    )?;
    let color: Vec<f32> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let clean = run(
        width,
        height,
        &color,
        &flat(&aux.albedo),
        &flat(&aux.normal),
        clean_aux,
    )?;
    Ok(clean
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 1.0])
        .collect())
}

fn flat(v: &[[f32; 3]]) -> Vec<f32> {
    v.iter().flatten().copied().collect()
}

fn check_size(
    width: u32,
    height: u32,
    images: &[(&'static str, usize)],
) -> Result<(), DenoiseError> {
    let want = width as usize * height as usize;
    match images.iter().find(|(_, len)| *len != want) {
        Some(&(what, len)) => Err(DenoiseError::BadSize {
            what,
            len,
            want,
            width,
            height,
        }),
        None => Ok(()),
    }
}

#[cfg(feature = "denoise")]
fn run(
    width: u32,
    height: u32,
    color: &[f32],
    albedo: &[f32],
    normal: &[f32],
    clean_aux: bool,
) -> Result<Vec<f32>, DenoiseError> {
    let device = ffi::Device::cpu().map_err(DenoiseError::Oidn)?;
    let images = ffi::Images {
        color: Some(color),
        albedo: Some(albedo),
        normal: Some(normal),
    };
    ffi::rt(&device, width, height, &images, true, clean_aux).map_err(DenoiseError::Oidn)
}

#[cfg(feature = "denoise")]
fn run_prefilter(
    width: u32,
    height: u32,
    albedo: &[f32],
    normal: &[f32],
) -> Result<[Vec<f32>; 2], DenoiseError> {
    let device = ffi::Device::cpu().map_err(DenoiseError::Oidn)?;
    let albedo_alone = ffi::Images {
        color: None,
        albedo: Some(albedo),
        normal: None,
    };
    let normal_alone = ffi::Images {
        color: None,
        albedo: None,
        normal: Some(normal),
    };
    let filter = |images| ffi::rt(&device, width, height, images, false, false);
    Ok([
        filter(&albedo_alone).map_err(DenoiseError::Oidn)?,
        filter(&normal_alone).map_err(DenoiseError::Oidn)?,
    ])
}

#[cfg(not(feature = "denoise"))]
fn run(_: u32, _: u32, _: &[f32], _: &[f32], _: &[f32], _: bool) -> Result<Vec<f32>, DenoiseError> {
    Err(DenoiseError::NotBuilt)
}

#[cfg(not(feature = "denoise"))]
fn run_prefilter(_: u32, _: u32, _: &[f32], _: &[f32]) -> Result<[Vec<f32>; 2], DenoiseError> {
    Err(DenoiseError::NotBuilt)
}
