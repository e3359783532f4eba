//! Image output: linear float EXR with render metadata, and tonemapped sRGB PNG.
//!
//! Both writers go through a temporary file in the target directory and a rename, so a failed or
//! interrupted write never leaves a truncated image where a finished one is expected.

use std::collections::HashMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use exr::prelude::{AttributeValue, Encoding, Image, Layer, LayerAttributes, SmallVec, Text};
use exr::prelude::{ReadChannels, ReadLayers, WritableImage};

/// The crate version, written into every EXR.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

type BoxError = Box<dyn std::error::Error + Send + Sync>;

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{}: unknown image extension (accepted: .exr, .png)", .path.display())]
    UnknownExtension { path: PathBuf },
    #[error("{}: {len} values are not a {width}x{height} RGBA image", .path.display())]
    BadSize {
        path: PathBuf,
        width: u32,
        height: u32,
        len: usize,
    },
    #[error("{}: {action} failed", .path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: encoding the image failed", .path.display())]
    Encode {
        path: PathBuf,
        #[source]
        source: BoxError,
    },
    #[error("{}: decoding the image failed", .path.display())]
    Decode {
        path: PathBuf,
        #[source]
        source: BoxError,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    Exr,
    Png,
}

impl OutputFormat {
    pub fn from_path(path: &Path) -> Result<OutputFormat, OutputError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("exr") => Ok(OutputFormat::Exr),
            Some("png") => Ok(OutputFormat::Png),
            _ => Err(OutputError::UnknownExtension {
                path: path.to_owned(),
            }),
        }
    }
}

/// How an image was made; stored in the EXR header so a file explains itself.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ImageMeta {
    /// The path tracer's sampler (`vkrt.sampler`); empty for images that have none (AO).
    pub sampler: String,
    pub spp: u32,
    pub seed: u32,
    pub scene: String,
    pub max_depth: u32,
    /// The denoiser that made RGB (`vkrt.denoiser`; the noisy image is then the layer `noisy`);
    /// empty for an image as rendered.
    pub denoiser: String,
    /// More text attributes, each key `vkrt.*` (a path-traced image's render record).
    pub attributes: Vec<(String, String)>,
}

fn check_size(path: &Path, width: u32, height: u32, rgba: &[f32]) -> Result<(), OutputError> {
    let expected = width as usize * height as usize * 4;
    if width == 0 || height == 0 || rgba.len() != expected {
        return Err(OutputError::BadSize {
            path: path.to_owned(),
            width,
            height,
            len: rgba.len(),
        });
    }
    Ok(())
}

/// Writes through `write` into a temporary sibling of `path`, then renames it into place. The
/// temporary is removed on any failure; it is in the same directory so the rename cannot cross
/// file systems.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    // Unique per process and call, so concurrent writers of one name never share a temporary.
    static COUNTER: AtomicU32 = AtomicU32::new(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(
        ".{name}.{}-{}.tmp",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let io = |action: &'static str| {
        move |source| OutputError::Io {
            path: path.to_owned(),
            action,
            source,
        }
    };

    let file = File::create(&tmp).map_err(io("creating a temporary file"))?;
    let result = (|| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        let file = out
            .into_inner()
            .map_err(|e| e.into_error())
            .map_err(io("writing"))?;
        file.sync_all().map_err(io("writing"))?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(io("renaming the temporary file into place"))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// OpenEXR text attributes are plain bytes; UTF-8 keeps any scene name intact (exr's `Text::from`
/// would panic outside Latin-1).
fn text(s: &str) -> Text {
    Text::from_bytes_unchecked(SmallVec::from_slice(s.as_bytes()))
}

/// An integer attribute, or its decimal text where it does not fit OpenEXR's only integer type.
fn int_attribute(v: u32) -> AttributeValue {
    match i32::try_from(v) {
        Ok(i) => AttributeValue::I32(i),
        Err(_) => AttributeValue::Text(text(&v.to_string())),
    }
}

/// Channels written beside the beauty's RGBA in the same part: OpenEXR's layer convention, where
/// `albedo.R` is channel R of layer albedo (what oiiotool, Nuke and Blender group as layers).
#[derive(Clone, Debug, PartialEq)]
pub struct ExrLayer {
    /// The channels' prefix; empty for top-level channels, such as OpenEXR's standard depth `Z`.
    pub name: String,
    /// Channel names within the layer and their values, one per pixel, rows top to bottom.
    pub channels: Vec<(String, Vec<f32>)>,
    /// What the layer holds, as the text attribute `vkrt.layer.<name>` (`vkrt.layer.Z` for `Z`).
    pub about: String,
}

impl ExrLayer {
    /// The layer's full channel names (`albedo.R`, ..., or `Z`).
    pub fn channel_names(&self) -> Vec<String> {
        self.channels
            .iter()
            .map(|(c, _)| match self.name.is_empty() {
                true => c.clone(),
                false => format!("{}.{c}", self.name),
            })
            .collect()
    }

    fn key(&self) -> String {
        match self.name.is_empty() {
            true => self
                .channels
                .first()
                .map_or(String::new(), |(c, _)| c.clone()),
            false => self.name.clone(),
        }
    }
}

/// Writes linear float32 RGBA with vkrt.* header attributes (spp, seed and maxDepth as integers
/// where they fit in an i32, scene and version as text). Rows are top to bottom.
pub fn write_exr(
    path: &Path,
    width: u32,
    height: u32,
    rgba: &[f32],
    meta: &ImageMeta,
) -> Result<(), OutputError> {
    write_exr_layers(path, width, height, rgba, &[], meta)
}

/// `write_exr` with `layers` beside the RGBA, in one part (single-part files open everywhere).
pub fn write_exr_layers(
    path: &Path,
    width: u32,
    height: u32,
    rgba: &[f32],
    layers: &[ExrLayer],
    meta: &ImageMeta,
) -> Result<(), OutputError> {
    use exr::prelude::{AnyChannel, AnyChannels, FlatSamples};
    check_size(path, width, height, rgba)?;
    let (w, area) = (width as usize, width as usize * height as usize);
    let mut channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = ["R", "G", "B", "A"]
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let values = rgba.iter().skip(c).step_by(4).copied().collect();
            AnyChannel::new(*name, FlatSamples::F32(values))
        })
        .collect();
    let mut attributes = LayerAttributes {
        software_name: Some(text(&format!("vkrt {VERSION}"))),
        ..Default::default()
    };
    for layer in layers {
        for (name, (_, values)) in layer.channel_names().into_iter().zip(&layer.channels) {
            if values.len() != area {
                return Err(OutputError::BadSize {
                    path: path.to_owned(),
                    width,
                    height,
                    len: values.len(),
                });
            }
            if channels.iter().any(|c| c.name.to_string() == name) {
                return Err(OutputError::Encode {
                    path: path.to_owned(),
                    source: format!("channel {name} appears twice").into(),
                });
            }
            channels.push(AnyChannel::new(
                name.as_str(),
                FlatSamples::F32(values.clone()),
            ));
        }
        attributes.other.insert(
            text(&format!("vkrt.layer.{}", layer.key())),
            AttributeValue::Text(text(&layer.about)),
        );
    }
    for (key, value) in [
        ("vkrt.spp", int_attribute(meta.spp)),
        ("vkrt.seed", int_attribute(meta.seed)),
        ("vkrt.maxDepth", int_attribute(meta.max_depth)),
        ("vkrt.scene", AttributeValue::Text(text(&meta.scene))),
        ("vkrt.version", AttributeValue::Text(text(VERSION))),
    ] {
        attributes.other.insert(text(key), value);
    }
    for (key, value) in meta.attributes.iter().map(|(k, v)| (k.as_str(), v)).chain([
        ("vkrt.sampler", &meta.sampler),
        ("vkrt.denoiser", &meta.denoiser),
    ]) {
        if !value.is_empty() {
            attributes
                .other
                .insert(text(key), AttributeValue::Text(text(value)));
        }
    }
    // ZIP is lossless and, unlike PIZ, does well on noisy float data.
    let layer = Layer::new(
        (w, height as usize),
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels),
    );
    let image = Image::from_layer(layer);
    write_atomically(path, |out| {
        image
            .write()
            .to_buffered(out)
            .map_err(|e| exr_error(path, "writing", e))
    })
}

/// Every channel of an EXR's first part by full name (values as f32, rows top to bottom), with
/// its width, height and `vkrt.*` attributes.
pub struct ExrChannels {
    pub width: u32,
    pub height: u32,
    pub channels: std::collections::BTreeMap<String, Vec<f32>>,
    pub attributes: HashMap<String, String>,
}

pub fn read_exr_channels(path: &Path) -> Result<ExrChannels, OutputError> {
    check_exr(path)?;
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| exr_error(path, "reading", e))?;
    let layer = &image.layer_data;
    let channels = layer
        .channel_data
        .list
        .iter()
        .map(|c| {
            (
                String::from_utf8_lossy(c.name.bytes()).into_owned(),
                c.sample_data.values_as_f32().collect(),
            )
        })
        .collect();
    Ok(ExrChannels {
        width: layer.size.width() as u32,
        height: layer.size.height() as u32,
        channels,
        attributes: vkrt_attributes(image.attributes.other.iter().chain(&layer.attributes.other)),
    })
}

/// The header's claimed size against the file, before the exr crate allocates from it.
fn check_exr(path: &Path) -> Result<(), OutputError> {
    std::fs::metadata(path).map_err(|source| OutputError::Io {
        path: path.to_owned(),
        action: "reading",
        source,
    })?;
    crate::scene::exr_header::check_exr_file(path).map_err(|message| OutputError::Decode {
        path: path.to_owned(),
        source: message.into(),
    })
}

/// An exr-crate error as ours: I/O failures keep their io::Error; the rest are format errors.
fn exr_error(path: &Path, action: &'static str, e: exr::error::Error) -> OutputError {
    match e {
        exr::error::Error::Io(source) => OutputError::Io {
            path: path.to_owned(),
            action,
            source,
        },
        e if action == "reading" => OutputError::Decode {
            path: path.to_owned(),
            source: e.into(),
        },
        e => OutputError::Encode {
            path: path.to_owned(),
            source: e.into(),
        },
    }
}

/// Reads an EXR's first RGBA layer as f32 (rows top to bottom) and its vkrt.* attributes as strings.
/// An EXR read back: width, height, RGBA pixels and the `vkrt.*` attributes.
pub type ExrImage = (u32, u32, Vec<f32>, HashMap<String, String>);

pub fn read_exr(path: &Path) -> Result<ExrImage, OutputError> {
    check_exr(path)?;
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size, _| (size.width(), vec![0.0f32; 4 * size.area()]),
            |(w, px): &mut (usize, Vec<f32>), p, (r, g, b, a): (f32, f32, f32, f32)| {
                let i = 4 * (p.y() * *w + p.x());
                px[i..i + 4].copy_from_slice(&[r, g, b, a]);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| exr_error(path, "reading", e))?;
    let layer = &image.layer_data;
    let attributes = vkrt_attributes(image.attributes.other.iter().chain(&layer.attributes.other));
    let (w, h) = (layer.size.width() as u32, layer.size.height() as u32);
    Ok((w, h, layer.channel_data.pixels.1.clone(), attributes))
}

/// The `vkrt.*` attributes as strings. Custom attributes of a single-part file may be filed as
/// image- or layer-level, so callers pass both.
fn vkrt_attributes<'a>(
    all: impl Iterator<Item = (&'a Text, &'a AttributeValue)>,
) -> HashMap<String, String> {
    let mut attributes = HashMap::new();
    for (key, value) in all {
        let key = String::from_utf8_lossy(key.bytes()).into_owned();
        if !key.starts_with("vkrt.") {
            continue;
        }
        let value = match value {
            AttributeValue::I32(i) => i.to_string(),
            AttributeValue::Text(t) => String::from_utf8_lossy(t.bytes()).into_owned(),
            other => format!("{other:?}"),
        };
        attributes.insert(key, value);
    }
    attributes
}

/// The Khronos PBR Neutral tone mapper (KhronosGroup/ToneMapping, PBR_Neutral): keeps base colours
/// faithful up to about 0.8 and compresses highlights towards white. Input linear Rec.709, output
/// linear in [0, 1]. Negative input, outside its domain, is clamped to 0 first.
pub fn tonemap(rgb: [f32; 3]) -> [f32; 3] {
    const START_COMPRESSION: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    let mut c = rgb.map(|v| v.max(0.0));

    let x = c[0].min(c[1]).min(c[2]);
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    c = c.map(|v| v - offset);

    let peak = c[0].max(c[1]).max(c[2]);
    if peak < START_COMPRESSION {
        return c;
    }
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    c = c.map(|v| v * new_peak / peak);

    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c.map(|v| v + (new_peak - v) * g)
}

/// The exact piecewise sRGB transfer function (IEC 61966-2-1), input clamped to [0, 1].
pub fn linear_to_srgb(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// Linear RGBA in [0, 1] (AO, G-buffer views: no tonemap) as 8-bit sRGB, alpha opaque: the
/// reference the GPU display encoding (post/encode_srgb.comp) is tested against.
pub fn srgb_rgba8(rgba: &[f32]) -> Vec<u8> {
    let e = |v: f32| (linear_to_srgb(v) * 255.0 + 0.5) as u8;
    rgba.chunks_exact(4)
        .flat_map(|p| [e(p[0]), e(p[1]), e(p[2]), 255])
        .collect()
}

/// Tonemapped, sRGB-encoded 8-bit values of one linear pixel; alpha is always opaque. A pixel with
/// any NaN or infinite channel is written black, so a numerical bug shows as a dark speck rather
/// than a saturated one that looks like a firefly.
fn encode_pixel(px: &[f32]) -> [u8; 4] {
    if px[..3].iter().any(|v| !v.is_finite()) {
        return [0, 0, 0, 255];
    }
    let c = tonemap([px[0], px[1], px[2]]).map(|v| (linear_to_srgb(v) * 255.0 + 0.5) as u8);
    [c[0], c[1], c[2], 255]
}

/// Writes a tonemapped (Khronos PBR Neutral) sRGB 8-bit RGBA PNG from linear RGBA, rows top to bottom.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[f32]) -> Result<(), OutputError> {
    check_size(path, width, height, rgba)?;
    let bytes: Vec<u8> = rgba.chunks_exact(4).flat_map(encode_pixel).collect();
    write_png_rgba8(path, width, height, &bytes)
}

/// The 8-bit sRGB RGBA values of `write_png`, as the tonemap pass makes them on the GPU.
pub fn tonemap_to_rgba8(rgba: &[f32]) -> Vec<u8> {
    rgba.chunks_exact(4).flat_map(encode_pixel).collect()
}

/// Writes 8-bit RGBA that is already tonemapped and encoded (the GPU tonemap pass's output).
pub fn write_png_rgba8(
    path: &Path,
    width: u32,
    height: u32,
    bytes: &[u8],
) -> Result<(), OutputError> {
    use image::ImageEncoder;
    if width == 0 || height == 0 || bytes.len() != width as usize * height as usize * 4 {
        return Err(OutputError::BadSize {
            path: path.to_owned(),
            width,
            height,
            len: bytes.len(),
        });
    }
    write_atomically(path, |out| {
        image::codecs::png::PngEncoder::new(out)
            .write_image(bytes, width, height, image::ExtendedColorType::Rgba8)
            .map_err(|e| match e {
                image::ImageError::IoError(source) => OutputError::Io {
                    path: path.to_owned(),
                    action: "writing",
                    source,
                },
                e => OutputError::Encode {
                    path: path.to_owned(),
                    source: e.into(),
                },
            })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty directory under the system temp dir, removed when dropped.
    struct TempDir(PathBuf);
    impl TempDir {
        fn new(tag: &str) -> Self {
            let dir =
                std::env::temp_dir().join(format!("vkrt-output-{tag}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }
        fn entries(&self) -> Vec<String> {
            let mut v: Vec<String> = std::fs::read_dir(&self.0)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        }
    }
    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn meta() -> ImageMeta {
        ImageMeta {
            sampler: "sobol".into(),
            spp: 1024,
            seed: 0xdead_beef,
            scene: "cornell ü".into(),
            max_depth: 8,
            denoiser: String::new(),
            attributes: Vec::new(),
        }
    }

    #[test]
    fn format_from_extension() {
        assert_eq!(
            OutputFormat::from_path(Path::new("a/b.exr")).unwrap(),
            OutputFormat::Exr
        );
        assert_eq!(
            OutputFormat::from_path(Path::new("B.PNG")).unwrap(),
            OutputFormat::Png
        );
        assert_eq!(
            OutputFormat::from_path(Path::new("c.Exr")).unwrap(),
            OutputFormat::Exr
        );
        for bad in ["out.jpg", "out", "exr", "out.exr.tmp"] {
            let e = OutputFormat::from_path(Path::new(bad)).unwrap_err();
            let msg = e.to_string();
            assert!(matches!(e, OutputError::UnknownExtension { .. }));
            assert!(
                msg.contains(bad) && msg.contains(".exr") && msg.contains(".png"),
                "{msg}"
            );
        }
    }

    #[test]
    fn exr_round_trip_is_bit_exact() {
        let dir = TempDir::new("exr");
        let (w, h) = (7u32, 5u32);
        let mut rgba: Vec<f32> = (0..w * h * 4)
            .map(|i| (i as f32 * 0.37).sin() * 10.0f32.powi(i as i32 % 7 - 3))
            .collect();
        rgba[..8].copy_from_slice(&[
            -0.0,
            1e-40,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            0.18,
            1.0,
        ]);
        let path = dir.0.join("image.exr");
        write_exr(&path, w, h, &rgba, &meta()).unwrap();
        assert_eq!(
            dir.entries(),
            ["image.exr"],
            "the temporary file must be gone"
        );

        let (rw, rh, back, attrs) = read_exr(&path).unwrap();
        assert_eq!((rw, rh), (w, h));
        let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&rgba));
        assert_eq!(attrs["vkrt.spp"], "1024");
        assert_eq!(
            attrs["vkrt.seed"],
            0xdead_beefu32.to_string(),
            "too big for i32: stored as text"
        );
        assert_eq!(attrs["vkrt.maxDepth"], "8");
        assert_eq!(attrs["vkrt.scene"], "cornell ü");
        assert_eq!(attrs["vkrt.version"], VERSION);
        assert_eq!(attrs["vkrt.sampler"], "sobol");
        // An image with no sampler (AO) has no such attribute.
        let plain = dir.0.join("plain.exr");
        let m = ImageMeta {
            sampler: String::new(),
            ..meta()
        };
        write_exr(&plain, 1, 1, &[1.0, 2.0, 3.0, 1.0], &m).unwrap();
        assert!(!read_exr(&plain).unwrap().3.contains_key("vkrt.sampler"));
    }

    #[test]
    fn exr_integer_attributes_are_integers() {
        let dir = TempDir::new("exr-int");
        let path = dir.0.join("a.exr");
        let m = ImageMeta { seed: 42, ..meta() };
        write_exr(&path, 1, 1, &[1.0, 2.0, 3.0, 1.0], &m).unwrap();
        let image = exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes();
        let image = image.from_file(&path).unwrap();
        let other: HashMap<_, _> = image
            .attributes
            .other
            .iter()
            .chain(&image.layer_data[0].attributes.other)
            .collect();
        for key in ["vkrt.spp", "vkrt.seed", "vkrt.maxDepth"] {
            assert!(
                matches!(other[&text(key)], AttributeValue::I32(_)),
                "{key}: {:?}",
                other[&text(key)]
            );
        }
        for key in ["vkrt.scene", "vkrt.version"] {
            assert!(
                matches!(other[&text(key)], AttributeValue::Text(_)),
                "{key}"
            );
        }
    }

    #[test]
    fn tonemap_reference_values() {
        // Below the compression start the mapper only subtracts the toe offset: 0.18 - 0.04.
        let t = tonemap([0.18; 3]);
        assert!(t.iter().all(|&v| (v - 0.14).abs() < 1e-6), "{t:?}");
        // Grey 1.0: 0.96 after the offset, compressed to 1 - 0.24^2 / (0.96 + 0.24 - 0.76).
        let expected = 1.0 - 0.24f32 * 0.24 / 0.44;
        let t = tonemap([1.0; 3]);
        assert!(
            t.iter().all(|&v| (v - expected).abs() < 1e-6),
            "{t:?} vs {expected}"
        );
        assert_eq!(tonemap([0.0; 3]), [0.0; 3]);
        assert_eq!(tonemap([-1.0, 0.0, -5.0]), [0.0; 3]);
        // Bright colours stay in range and desaturate towards white.
        let t = tonemap([100.0, 10.0, 1.0]);
        assert!(t.iter().all(|&v| (0.0..=1.0).contains(&v)), "{t:?}");
        assert!(t[2] > 0.5);
        // Monotone in grey.
        let mut last = -1.0;
        for i in 0..1000 {
            let v = tonemap([i as f32 * 0.02; 3])[0];
            assert!(v >= last);
            last = v;
        }
    }

    #[test]
    fn srgb_transfer_function() {
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        assert_eq!(linear_to_srgb(2.0), linear_to_srgb(1.0));
        assert_eq!(linear_to_srgb(-1.0), 0.0);
        // The two pieces meet (to within the standard's rounding of the break point).
        let (lo, hi) = (linear_to_srgb(0.003_130_8), linear_to_srgb(0.003_130_81));
        assert!(
            (lo - hi).abs() < 1e-6 && (lo - 0.040_45).abs() < 1e-5,
            "{lo} {hi}"
        );
        assert!((linear_to_srgb(0.5) - 0.735_356_6).abs() < 1e-6);
    }

    #[test]
    fn png_has_expected_pixels() {
        let dir = TempDir::new("png");
        let path = dir.0.join("image.png");
        let (w, h) = (3u32, 2u32);
        #[rustfmt::skip]
        let rgba = [
            0.0, 0.0, 0.0, 1.0,     0.18, 0.18, 0.18, 0.5,     1.0, 0.0, 0.0, 1.0,
            f32::NAN, 1.0, 1.0, 1.0, f32::INFINITY, 0.0, 0.0, 1.0, 1e6, 1e6, 1e6, 0.0,
        ];
        write_png(&path, w, h, &rgba).unwrap();
        assert_eq!(dir.entries(), ["image.png"]);
        let img = image::open(&path).unwrap().to_rgba8();
        assert_eq!(img.dimensions(), (w, h));
        // 0.18 tonemaps to 0.14 (see tonemap_reference_values); encode it here without the code under test.
        let srgb = 1.055 * 0.14f64.powf(1.0 / 2.4) - 0.055;
        let mid = (srgb * 255.0).round() as u8;
        assert_eq!(mid, 105);
        assert_eq!(img.get_pixel(0, 0).0, [0, 0, 0, 255]);
        assert_eq!(
            img.get_pixel(1, 0).0,
            [mid, mid, mid, 255],
            "alpha is always opaque"
        );
        assert_eq!(img.get_pixel(0, 1).0, [0, 0, 0, 255], "NaN pixel is black");
        assert_eq!(img.get_pixel(1, 1).0, [0, 0, 0, 255], "Inf pixel is black");
        assert_eq!(img.get_pixel(2, 1).0, [255, 255, 255, 255]);
        let red = img.get_pixel(2, 0).0;
        assert!(red[0] > 200 && red[1] < 60 && red[1] == red[2], "{red:?}");
    }

    #[test]
    fn missing_directory_fails_naming_the_path_and_leaves_nothing() {
        let dir = TempDir::new("missing");
        let missing = dir.0.join("no/such/dir");
        for (path, result) in [
            (
                missing.join("a.exr"),
                write_exr(&missing.join("a.exr"), 1, 1, &[0.0; 4], &meta()),
            ),
            (
                missing.join("a.png"),
                write_png(&missing.join("a.png"), 1, 1, &[0.0; 4]),
            ),
        ] {
            let e = result.unwrap_err();
            assert!(matches!(e, OutputError::Io { .. }), "{e:?}");
            assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        }
        assert!(dir.entries().is_empty());
    }

    #[test]
    fn failed_rename_removes_the_temporary() {
        // The target is a directory, so everything up to the rename succeeds and the rename fails.
        let dir = TempDir::new("rename");
        let target = dir.0.join("taken.exr");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("keep"), b"x").unwrap();
        let e = write_exr(&target, 2, 1, &[1.0; 8], &meta()).unwrap_err();
        assert!(
            matches!(e, OutputError::Io { .. }) && e.to_string().contains("taken.exr"),
            "{e}"
        );
        assert_eq!(dir.entries(), ["taken.exr"]);
        let e = write_png(&target, 2, 1, &[1.0; 8]).unwrap_err();
        assert!(matches!(e, OutputError::Io { .. }), "{e}");
        assert_eq!(dir.entries(), ["taken.exr"]);
    }

    #[test]
    fn wrong_buffer_size_is_rejected_before_touching_disk() {
        let dir = TempDir::new("size");
        let path = dir.0.join("a.exr");
        let e = write_exr(&path, 2, 2, &[0.0; 15], &meta()).unwrap_err();
        assert!(
            matches!(e, OutputError::BadSize { len: 15, .. }) && e.to_string().contains("a.exr"),
            "{e}"
        );
        assert!(matches!(
            write_png(&path, 0, 0, &[]),
            Err(OutputError::BadSize { .. })
        ));
        assert!(dir.entries().is_empty());
    }

    #[test]
    fn layers_round_trip_by_channel_name_in_place() {
        let dir = TempDir::new("layers");
        let path = dir.0.join("layers.exr");
        let (w, h) = (5u32, 3u32);
        let n = (w * h) as usize;
        // Every value says where it came from: channel c, pixel i.
        let value = |c: usize, i: usize| (100 * c + i) as f32;
        let rgba: Vec<f32> = (0..4 * n).map(|k| value(k % 4, k / 4)).collect();
        let albedo = ExrLayer {
            name: "albedo".into(),
            channels: ["R", "G", "B"]
                .iter()
                .enumerate()
                .map(|(c, name)| (name.to_string(), (0..n).map(|i| value(4 + c, i)).collect()))
                .collect(),
            about: "what albedo is".into(),
        };
        let depth = ExrLayer {
            name: String::new(),
            channels: vec![("Z".into(), (0..n).map(|i| value(7, i)).collect())],
            about: "depth".into(),
        };
        write_exr_layers(&path, w, h, &rgba, &[albedo, depth.clone()], &meta()).unwrap();
        let back = read_exr_channels(&path).unwrap();
        assert_eq!((back.width, back.height), (w, h));
        let names = ["R", "G", "B", "A", "albedo.R", "albedo.G", "albedo.B", "Z"];
        assert_eq!(back.channels.len(), names.len());
        for (c, name) in names.iter().enumerate() {
            let want: Vec<f32> = (0..n).map(|i| value(c, i)).collect();
            assert_eq!(back.channels[*name], want, "channel {name}");
        }
        assert_eq!(back.attributes["vkrt.layer.albedo"], "what albedo is");
        assert_eq!(back.attributes["vkrt.layer.Z"], "depth");
        // The RGBA reader still reads the beauty of a layered file.
        let (_, _, beauty, _) = read_exr(&path).unwrap();
        assert_eq!(beauty, rgba);

        // A layer of the wrong size or a channel named twice is refused, and nothing is left.
        let short = ExrLayer {
            channels: vec![("Z".into(), vec![0.0; n - 1])],
            ..depth.clone()
        };
        let other = dir.0.join("other.exr");
        let e = write_exr_layers(&other, w, h, &rgba, &[short], &meta()).unwrap_err();
        assert!(matches!(e, OutputError::BadSize { .. }), "{e}");
        let e =
            write_exr_layers(&other, w, h, &rgba, &[depth.clone(), depth], &meta()).unwrap_err();
        assert!(e.to_string().contains("other.exr"), "{e}");
        assert_eq!(dir.entries(), ["layers.exr"]);
    }
}
