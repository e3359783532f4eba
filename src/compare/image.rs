//! One side of a comparison: a render as an estimate, its per-pixel mean with, when the file
//! says, the variance of that mean and the samples behind it.
//!
//! From an EXR: RGB is the mean (a denoised file's `noisy` layer, since a denoised image is not
//! an estimate whose noise the variance describes); `variance.R/G/B` (`vkrt render --aov
//! variance`) the variance of the mean; `state.N` the samples each pixel accepted, or else the
//! header's `vkrt.spp` for every pixel. A Mitsuba or Cycles EXR has RGB alone.

use std::path::{Path, PathBuf};

use crate::output::read_exr_channels;

/// A comparison's input that cannot be used, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {what}", path.display())]
pub struct ImageError {
    pub path: PathBuf,
    pub what: String,
}

/// A render as an estimate: rows top to bottom, RGB per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// Where it came from (named in messages); empty for an image made in memory.
    pub path: PathBuf,
    pub width: u32,
    pub height: u32,
    pub mean: Vec<[f64; 3]>,
    /// The variance of each pixel's mean, per channel; infinite where it is unknown (a pixel of
    /// fewer than 2 samples).
    pub variance: Option<Vec<[f64; 3]>>,
    /// The samples behind each pixel's mean.
    pub samples: Option<Vec<f64>>,
    /// Which layer the mean was read from: "RGB", or "noisy" for a denoised file.
    pub layer: &'static str,
}

impl Estimate {
    /// An image with no noise information (`path` only names it).
    pub fn from_mean(
        path: impl Into<PathBuf>,
        width: u32,
        height: u32,
        mean: Vec<[f64; 3]>,
    ) -> Self {
        Estimate {
            path: path.into(),
            width,
            height,
            mean,
            variance: None,
            samples: None,
            layer: "RGB",
        }
    }

    /// From two independent halves of one render (RGB per pixel), as another renderer's
    /// reference can be made to carry its noise: the mean of the halves, and each pixel's variance
    /// of it from their difference, (a - b)^2 / 4, an estimate of one degree of freedom
    /// (`samples` counts the halves).
    pub fn from_halves(
        path: impl Into<PathBuf>,
        width: u32,
        height: u32,
        a: &[[f64; 3]],
        b: &[[f64; 3]],
    ) -> Self {
        let mean = a
            .iter()
            .zip(b)
            .map(|(a, b)| [0, 1, 2].map(|c| 0.5 * (a[c] + b[c])));
        let variance = a
            .iter()
            .zip(b)
            .map(|(a, b)| [0, 1, 2].map(|c| (a[c] - b[c]).powi(2) / 4.0));
        Estimate {
            variance: Some(variance.collect()),
            samples: Some(vec![2.0; a.len()]),
            ..Estimate::from_mean(path, width, height, mean.collect())
        }
    }

    /// From linear RGBA rows (alpha ignored).
    pub fn from_rgba(path: impl Into<PathBuf>, width: u32, height: u32, rgba: &[f32]) -> Self {
        let mean = (rgba.chunks_exact(4))
            .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect();
        Estimate::from_mean(path, width, height, mean)
    }

    pub fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The mean as linear RGBA f32 with alpha 1 (what FLIP and the PNGs take).
    pub fn rgba(&self) -> Vec<f32> {
        (self.mean.iter())
            .flat_map(|m| [m[0] as f32, m[1] as f32, m[2] as f32, 1.0])
            .collect()
    }

    /// Reads an EXR: its mean, and its variance and samples where it has them.
    pub fn read(path: &Path) -> Result<Estimate, ImageError> {
        let fail = |what: String| ImageError {
            path: path.to_owned(),
            what,
        };
        let exr = read_exr_channels(path).map_err(|e| fail(strip_path(&e.to_string(), path)))?;
        let n = exr.width as usize * exr.height as usize;
        let denoised = exr
            .attributes
            .get("vkrt.denoiser")
            .is_some_and(|d| !d.is_empty());
        let (prefix, layer) = match denoised && exr.channels.contains_key("noisy.R") {
            true => ("noisy.", "noisy"),
            false => ("", "RGB"),
        };
        let rgb = |prefix: &str| -> Option<[&Vec<f32>; 3]> {
            let get = |c: &str| exr.channels.get(&format!("{prefix}{c}"));
            Some([get("R")?, get("G")?, get("B")?])
        };
        let Some(colour) = rgb(prefix) else {
            let names: Vec<&str> = exr.channels.keys().map(String::as_str).collect();
            return Err(fail(format!(
                "no {prefix}R, {prefix}G and {prefix}B channels to compare (it has {})",
                names.join(", ")
            )));
        };
        let mean: Vec<[f64; 3]> = (0..n).map(|i| colour.map(|c| c[i] as f64)).collect();
        if let Some(i) = mean.iter().position(|m| m.iter().any(|v| !v.is_finite())) {
            return Err(fail(format!(
                "pixel ({}, {}) of its {layer} is {:?}, not a finite value",
                i % exr.width as usize,
                i / exr.width as usize,
                mean[i]
            )));
        }
        let variance = match rgb("variance.") {
            None => None,
            Some(v) => {
                let v: Vec<[f64; 3]> = (0..n).map(|i| v.map(|c| c[i] as f64)).collect();
                if let Some(i) = v
                    .iter()
                    .position(|v| v.iter().any(|x| x.is_nan() || *x < 0.0))
                {
                    return Err(fail(format!(
                        "pixel ({}, {}) has variance {:?}, not a number >= 0",
                        i % exr.width as usize,
                        i / exr.width as usize,
                        v[i]
                    )));
                }
                Some(v)
            }
        };
        let spp = match exr.attributes.get("vkrt.spp") {
            None => None,
            Some(s) => Some(
                s.parse::<u32>()
                    .map_err(|_| fail(format!("its vkrt.spp {s:?} is not a sample count")))?,
            ),
        };
        let samples = match (exr.channels.get("state.N"), spp) {
            (Some(counts), _) => {
                if let Some(c) = counts.iter().find(|c| !c.is_finite() || **c < 0.0) {
                    return Err(fail(format!("state.N holds {c}, not a sample count")));
                }
                Some(counts.iter().map(|&c| c as f64).collect())
            }
            (None, Some(spp)) => Some(vec![f64::from(spp); n]),
            (None, None) => None,
        };
        Ok(Estimate {
            path: path.to_owned(),
            width: exr.width,
            height: exr.height,
            mean,
            variance,
            samples,
            layer,
        })
    }
}

/// The output layer's messages start with the path; ours adds it once.
fn strip_path(message: &str, path: &Path) -> String {
    let p = path.display().to_string();
    (message.strip_prefix(&p))
        .map(|rest| rest.trim_start_matches([':', ' ']).to_string())
        .unwrap_or_else(|| message.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::tests::TempDir;

    /// A file without the colour channels (luminance only) names what it has.
    #[test]
    fn a_file_without_rgb_names_its_channels() {
        use exr::prelude::{Image, SpecificChannels, WritableImage};
        let dir = TempDir::new("compare-y");
        let path = dir.0.join("y.exr");
        let channels = SpecificChannels::build()
            .with_channel::<f32>("Y")
            .with_pixel_fn(|_| (0.5f32,));
        Image::from_channels((4, 4), channels)
            .write()
            .to_file(&path)
            .expect("write");
        let e = Estimate::read(&path).expect_err("no RGB");
        assert_eq!(
            e.to_string(),
            format!(
                "{}: no R, G and B channels to compare (it has Y)",
                path.display()
            )
        );
    }
}
