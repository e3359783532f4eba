//! OpenEXR files: linear float RGBA, layers beside it in the same part, and `vkrt.*` header
//! attributes that say how the image was made. `write` makes them, `read` reads them back (the
//! saved-render parts, the tests); this module holds the vocabulary both share.

use std::path::Path;

use exr::prelude::{SmallVec, Text};

use super::OutputError;

mod read;
mod write;

pub use read::{read_exr, read_exr_channels, ExrChannels, ExrImage};
pub use write::{write_exr, write_exr_layers};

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

/// OpenEXR text attributes are plain bytes; UTF-8 keeps any scene name intact (exr's `Text::from`
/// would panic outside Latin-1).
fn text(s: &str) -> Text {
    Text::from_bytes_unchecked(SmallVec::from_slice(s.as_bytes()))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::tests::{meta, TempDir};
    use crate::output::VERSION;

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
