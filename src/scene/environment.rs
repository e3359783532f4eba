//! The environment: light from infinitely far away, which glTF itself cannot describe. Either a
//! uniform radiance or an equirectangular map, filtered bilinearly (repeating in u, clamped in v)
//! wherever a ray reaches it, and importance-sampled through an alias table over its texels (O(1)
//! to sample) in a way that follows the filtered map: see [`EnvironmentMap::weights`].
//!
//! Mapping (shared with shaders_glsl/lib/environment.glsl): +Y is up; u = 0.5 + atan2(x, -z) / 2pi,
//! v = acos(y) / pi, so the image centre looks down -Z (glTF's default view direction) and rows go
//! from the zenith down. A rotation turns the map about +Y.

use std::f32::consts::PI;
use std::path::Path;

use glam::Vec3;

use super::exr_header::check_exr_file;
use super::lights::{luminance, AliasTable};
use super::texture::{check_claimed_size, MAX_IMAGE_DIMENSION};

#[derive(Clone, Debug, Default, PartialEq)]
pub enum Environment {
    #[default]
    None,
    Uniform(Vec3),
    Map(EnvironmentMap),
}

#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentMap {
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// Linear RGB radiance, rows from the zenith down.
    pub texels: Vec<Vec3>,
    /// Radians about +Y by the right-hand rule: the map's content turns with it.
    pub rotation: f32,
}

#[derive(Debug, thiserror::Error)]
pub enum EnvironmentError {
    #[error("{path}: {message}")]
    Load { path: String, message: String },
}

fn read_exr(path: &Path) -> Result<(u32, u32, Vec<Vec3>), String> {
    check_exr_file(path)?;
    use exr::prelude::{ReadChannels, ReadLayers};
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, _| (size.width(), vec![Vec3::ZERO; size.area()]),
            |(w, px): &mut (usize, Vec<Vec3>), p, (r, g, b, _a): (f32, f32, f32, f32)| {
                if let Some(t) = px.get_mut(p.y() * *w + p.x()) {
                    *t = Vec3::new(r, g, b);
                }
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| format!("cannot decode the OpenEXR data: {e}"))?;
    let layer = image.layer_data;
    let (w, h) = (layer.size.width(), layer.size.height());
    let texels = layer.channel_data.pixels.1;
    Ok((w as u32, h as u32, texels))
}

/// The fewest bytes a Radiance HDR of `height` scanlines can hold: a 4-byte pixel or run-length
/// header for each.
fn hdr_min_bytes(height: u64) -> u64 {
    4 * height
}

fn read_hdr(path: &Path) -> Result<(u32, u32, Vec<Vec3>), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read: {e}"))?;
    if !bytes.starts_with(b"#?") {
        return Err("not a Radiance HDR file (it does not start with '#?')".into());
    }
    let format = image::ImageFormat::Hdr;
    let reader = || image::ImageReader::with_format(std::io::Cursor::new(&bytes[..]), format);
    let (width, height) = reader()
        .into_dimensions()
        .map_err(|e| format!("cannot read the Radiance HDR header: {e}"))?;
    check_claimed_size(
        "Radiance HDR header",
        u64::from(width),
        u64::from(height),
        bytes.len() as u64,
        |_, h| hdr_min_bytes(h),
    )?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_DIMENSION);
    limits.max_image_height = Some(MAX_IMAGE_DIMENSION);
    // RGB f32, what the decoder produces, and some slack.
    limits.max_alloc = Some(12 * u64::from(width) * u64::from(height) + (64 << 20));
    let mut reader = reader();
    reader.limits(limits);
    let img = reader
        .decode()
        .map_err(|e| match e {
            // The decoder's own words for it are "failed to fill whole buffer".
            image::ImageError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
                "cannot decode the Radiance HDR data: the file ends before its last scanline \
                 (truncated?)"
                    .to_string()
            }
            e => format!("cannot decode the Radiance HDR data: {e}"),
        })?
        .into_rgb32f();
    let (w, h) = img.dimensions();
    let texels = img.pixels().map(|p| Vec3::from(p.0)).collect();
    Ok((w, h, texels))
}

impl EnvironmentMap {
    /// Reads an equirectangular `.exr` or `.hdr` (Radiance RGBE) file. The size its header
    /// claims is checked (at most [`MAX_IMAGE_DIMENSION`] a side, and no more pixels than the
    /// file can hold) before anything is allocated for the pixels.
    pub fn load(path: &Path) -> Result<EnvironmentMap, EnvironmentError> {
        let fail = |message: String| EnvironmentError::Load {
            path: path.display().to_string(),
            message,
        };
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        std::fs::metadata(path).map_err(|e| fail(format!("cannot read: {e}")))?;
        let (width, height, texels) = match ext.as_str() {
            "exr" => read_exr(path).map_err(fail)?,
            "hdr" => read_hdr(path).map_err(fail)?,
            _ => return Err(fail("environment maps must be .exr or .hdr files".into())),
        };
        if width == 0 || height == 0 {
            return Err(fail("the image is empty".into()));
        }
        if texels.len() as u64 != u64::from(width) * u64::from(height) {
            return Err(fail(format!(
                "{} texels decoded for a {width}x{height} image",
                texels.len()
            )));
        }
        let map = EnvironmentMap {
            name: path.display().to_string(),
            width,
            height,
            texels,
            rotation: 0.0,
        };
        if let Some(i) = map
            .texels
            .iter()
            .position(|t| !t.is_finite() || t.min_element() < 0.0)
        {
            return Err(fail(format!(
                "texel ({}, {}) is negative or not finite",
                i as u32 % width,
                i as u32 / width
            )));
        }
        Ok(map)
    }

    /// Sampling weights: luminance x sin(theta) of each texel's centre. The sampler picks a texel
    /// by its weight and moves from its centre by a tent (triangle) offset a texel wide either
    /// way, so its density in (u, v) is these weights interpolated bilinearly, as the radiance
    /// is: the pdf in solid angle follows the filtered map, and is positive wherever it is.
    /// Zero-luminance texels that still carry colour keep a tiny weight, so no direction that
    /// emits is impossible to sample.
    pub fn weights(&self) -> Vec<f32> {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut out = Vec::with_capacity(w * h);
        for y in 0..h {
            let sin_theta = (PI * (y as f32 + 0.5) / h as f32).sin();
            for x in 0..w {
                let t = self.texels[y * w + x];
                let l = luminance(t).max(if t.max_element() > 0.0 { 1e-6 } else { 0.0 });
                out.push(l * sin_theta);
            }
        }
        out
    }

    /// The filtered radiance at map coordinates (u, v) in [0,1]^2: bilinear between the four
    /// nearest texel centres, repeating in u and clamped in v (as lib/environment.glsl reads it).
    pub fn bilinear(&self, u: f32, v: f32) -> Vec3 {
        let (w, h) = (self.width as i64, self.height as i64);
        let (px, py) = (u * w as f32 - 0.5, v * h as f32 - 0.5);
        let (fx, fy) = (px.floor(), py.floor());
        let (ax, ay) = (px - fx, py - fy);
        let x0 = (fx as i64).rem_euclid(w);
        let x1 = (x0 + 1) % w;
        let y0 = (fy as i64).clamp(0, h - 1);
        let y1 = (fy as i64 + 1).clamp(0, h - 1);
        let t = |x: i64, y: i64| self.texels[(y * w + x) as usize];
        let top = t(x0, y0).lerp(t(x1, y0), ax);
        let bottom = t(x0, y1).lerp(t(x1, y1), ax);
        top.lerp(bottom, ay)
    }

    pub fn distribution(&self) -> Option<AliasTable> {
        AliasTable::new(&self.weights())
    }

    /// Mean radiance over the sphere (solid-angle weighted), for light selection.
    pub fn mean_radiance(&self) -> Vec3 {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut sum = Vec3::ZERO;
        let mut weight = 0.0;
        for y in 0..h {
            let s = (PI * (y as f32 + 0.5) / h as f32).sin();
            for x in 0..w {
                sum += self.texels[y * w + x] * s;
            }
            weight += s * w as f32;
        }
        sum / weight.max(1e-12)
    }
}

/// World direction to map coordinates in [0,1)^2, before rotation (see the module comment).
pub fn direction_to_uv(d: Vec3, rotation: f32) -> (f32, f32) {
    let phi = d.x.atan2(-d.z) + rotation;
    let u = (0.5 + phi / (2.0 * PI)).rem_euclid(1.0);
    let v = d.y.clamp(-1.0, 1.0).acos() / PI;
    (u, v)
}

pub fn uv_to_direction(u: f32, v: f32, rotation: f32) -> Vec3 {
    let phi = (u - 0.5) * 2.0 * PI - rotation;
    let theta = v * PI;
    let (st, ct) = theta.sin_cos();
    Vec3::new(st * phi.sin(), ct, -st * phi.cos())
}

impl Environment {
    /// Radiance arriving from direction `d` (filtered as the shader filters it).
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        match self {
            Environment::None => Vec3::ZERO,
            Environment::Uniform(l) => *l,
            Environment::Map(m) => {
                let (u, v) = direction_to_uv(d, m.rotation);
                m.bilinear(u, v)
            }
        }
    }

    /// Mean radiance over all directions.
    pub fn mean_radiance(&self) -> Vec3 {
        match self {
            Environment::None => Vec3::ZERO,
            Environment::Uniform(l) => *l,
            Environment::Map(m) => m.mean_radiance(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uv_mapping_round_trips_and_centre_looks_down_minus_z() {
        let (u, v) = direction_to_uv(-Vec3::Z, 0.0);
        assert!((u - 0.5).abs() < 1e-6 && (v - 0.5).abs() < 1e-6);
        let (_, v) = direction_to_uv(Vec3::Y, 0.0);
        assert!(v.abs() < 1e-6, "the top row is the zenith");
        for rot in [0.0, 1.0, -2.5] {
            for &(u, v) in &[(0.1, 0.2), (0.7, 0.9), (0.5, 0.5), (0.99, 0.01)] {
                let d = uv_to_direction(u, v, rot);
                assert!((d.length() - 1.0).abs() < 1e-5);
                let (u2, v2) = direction_to_uv(d, rot);
                assert!(
                    (u - u2).abs() < 1e-4 && (v - v2).abs() < 1e-4,
                    "({u},{v}) rot {rot}"
                );
            }
        }
        // Right-hand rule about +Y: the centre of the map, -Z, turns to -X.
        let d = uv_to_direction(0.5, 0.5, PI / 2.0);
        assert!((d + Vec3::X).length() < 1e-5, "{d}");
    }

    #[test]
    fn weights_follow_luminance_times_sin_theta() {
        let map = EnvironmentMap {
            name: "t".into(),
            width: 2,
            height: 2,
            texels: vec![
                Vec3::ONE,
                Vec3::ZERO,
                Vec3::splat(2.0),
                Vec3::new(0.0, 0.0, 1.0),
            ],
            rotation: 0.0,
        };
        let w = map.weights();
        let s = (PI * 0.25).sin();
        assert!((w[0] - s).abs() < 1e-6);
        assert_eq!(w[1], 0.0);
        assert!((w[2] - 2.0 * s).abs() < 1e-6);
        assert!(w[3] > 0.0, "blue still carries light and must be sampled");
    }

    #[test]
    fn the_lookup_is_bilinear_repeating_in_u_and_clamped_in_v() {
        let map = EnvironmentMap {
            name: "t".into(),
            width: 2,
            height: 2,
            texels: vec![Vec3::ZERO, Vec3::ONE, Vec3::splat(2.0), Vec3::splat(4.0)],
            rotation: 0.0,
        };
        // Texel centres are exact; halfway between is the mean; the seam blends the last
        // column with the first; above the top centre the top row holds.
        assert_eq!(map.bilinear(0.25, 0.25), Vec3::ZERO);
        assert_eq!(map.bilinear(0.75, 0.75), Vec3::splat(4.0));
        assert_eq!(map.bilinear(0.5, 0.25), Vec3::splat(0.5));
        assert_eq!(map.bilinear(0.0, 0.25), Vec3::splat(0.5));
        assert!((map.bilinear(0.999_999, 0.25).x - 0.5).abs() < 1e-5);
        assert_eq!(map.bilinear(0.25, 0.0), Vec3::ZERO);
        assert_eq!(map.bilinear(0.25, 0.5), Vec3::splat(1.0));
        assert_eq!(map.bilinear(0.5, 1.0), Vec3::splat(3.0));
    }

    fn temp(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("vkrt-env-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir.join(name)
    }

    #[test]
    fn maps_load_from_exr_and_hdr() {
        let (w, h) = (4u32, 2u32);
        let texels: Vec<Vec3> = (0..w * h).map(|i| Vec3::new(i as f32, 0.5, 2.0)).collect();
        let exr = temp("sky.exr");
        let rgba: Vec<f32> = texels.iter().flat_map(|t| [t.x, t.y, t.z, 1.0]).collect();
        let meta = crate::output::ImageMeta {
            sampler: String::new(),
            spp: 1,
            seed: 0,
            scene: "sky".into(),
            max_depth: 0,
            denoiser: String::new(),
            attributes: Vec::new(),
        };
        crate::output::write_exr(&exr, w, h, &rgba, &meta).expect("write exr");
        let map = EnvironmentMap::load(&exr).expect("load exr");
        assert_eq!((map.width, map.height), (w, h));
        assert_eq!(map.texels, texels);

        let hdr = temp("sky.hdr");
        let pixels: Vec<image::Rgb<f32>> =
            texels.iter().map(|t| image::Rgb(t.to_array())).collect();
        let file = std::fs::File::create(&hdr).expect("create hdr");
        image::codecs::hdr::HdrEncoder::new(std::io::BufWriter::new(file))
            .encode(&pixels, w as usize, h as usize)
            .expect("write hdr");
        let map = EnvironmentMap::load(&hdr).expect("load hdr");
        assert_eq!((map.width, map.height), (w, h));
        for (a, b) in map.texels.iter().zip(&texels) {
            // RGBE keeps 8 bits of mantissa per channel against the largest one.
            assert!(
                (*a - *b).abs().max_element() <= b.max_element() / 128.0,
                "{a} vs {b}"
            );
        }
    }

    #[test]
    fn bad_maps_are_errors_naming_the_file() {
        let junk = temp("junk.hdr");
        std::fs::write(&junk, b"not an image").expect("write");
        let e = EnvironmentMap::load(&junk)
            .expect_err("junk must fail")
            .to_string();
        assert!(
            e.contains("junk.hdr") && e.contains("not a Radiance HDR"),
            "{e}"
        );
        let png = temp("sky.png");
        std::fs::write(&png, b"").expect("write");
        let e = EnvironmentMap::load(&png)
            .expect_err("png must fail")
            .to_string();
        assert!(e.contains("sky.png") && e.contains(".exr or .hdr"), "{e}");
        let e = EnvironmentMap::load(&temp("missing.exr"))
            .expect_err("missing")
            .to_string();
        assert!(e.contains("missing.exr"), "{e}");
    }
}
