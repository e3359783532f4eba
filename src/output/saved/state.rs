//! The estimator's state: what the GPU's persistent images hold after some samples, read back so
//! a render can be saved partway, resumed, or merged with renders of other sample ranges.
//!
//! ```text
//! Progressive::read_state -> RenderState -> layers of the EXR (`state.*`) -> from_channels
//!   -> Progressive::restore (resume: bit for bit)   or   RenderState::merge (parts: f64 sums)
//! ```
//!
//! The beauty's running mean is the EXR's RGB (or its `noisy` layer when RGB was denoised), kept
//! as the exact f32 values the GPU held; the per-pixel accepted samples are `state.N`. With AOVs,
//! their running state (post/accumulate_aov.comp) is `state.albedoDepth`, `state.normalHits`,
//! `state.position` and `state.moments`, RGBA each.

use crate::output::aov::{AovImages, AovState};
use crate::output::ExrLayer;
use std::collections::BTreeMap;

/// The AOV state images' names in the EXR's `state` layer, in `pathtrace::AOV_IMAGES` order.
pub const AOV_STATE_NAMES: [&str; 4] = ["albedoDepth", "normalHits", "position", "moments"];
/// Adaptive sampling's state images' names there, in `pathtrace::ADAPTIVE_IMAGES` order.
pub const ADAPTIVE_STATE_NAMES: [&str; 5] = [
    "adaptiveHalfA",
    "adaptiveHalfB",
    "adaptiveOutputA",
    "adaptiveOutputB",
    "adaptiveMoments",
];
const RGBA: [&str; 4] = ["R", "G", "B", "A"];

/// The persistent images of the path tracer, RGBA f32 per pixel, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderState {
    pub width: u32,
    pub height: u32,
    /// rgb: the running mean; a: the samples accepted (NaN/Inf samples are discarded).
    pub accumulation: Vec<f32>,
    /// The AOVs' running state, when the render traced them: albedo and depth means, normal
    /// mean and camera-ray hits, position mean, and the beauty's sum of squared deviations.
    pub aovs: Option<[Vec<f32>; 4]>,
    /// Adaptive sampling's state, when the render sampled adaptively: in
    /// `ADAPTIVE_IMAGES` order (render/techniques/pathtrace), halves A and B, their pictures
    /// as cut, and the moments with the converged flags.
    pub adaptive: Option<[Vec<f32>; 5]>,
}

impl RenderState {
    pub fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The beauty as written to an image: the running mean with alpha 1.
    pub fn beauty(&self) -> Vec<f32> {
        let mut rgba = self.accumulation.clone();
        for px in rgba.chunks_exact_mut(4) {
            px[3] = 1.0;
        }
        rgba
    }

    /// The finished AOVs (None without AOV state).
    pub fn aov_images(&self) -> Option<AovImages> {
        let [albedo_depth, normal_hits, position, moments] = self.aovs.as_ref()?;
        Some(AovImages::from_state(&AovState {
            accumulation: &self.accumulation,
            albedo_depth,
            normal_hits,
            position,
            moments,
        }))
    }

    /// The `state` layer of the EXR: `state.N`, and the AOV state when there is one.
    pub fn layer(&self) -> ExrLayer {
        let mut channels = vec![(
            "N".to_string(),
            self.accumulation.chunks_exact(4).map(|p| p[3]).collect(),
        )];
        let aovs = AOV_STATE_NAMES.iter().zip(self.aovs.iter().flatten());
        let adaptive = ADAPTIVE_STATE_NAMES
            .iter()
            .zip(self.adaptive.iter().flatten());
        for (name, image) in aovs.chain(adaptive) {
            for (c, letter) in RGBA.iter().enumerate() {
                channels.push((
                    format!("{name}.{letter}"),
                    image.iter().skip(c).step_by(4).copied().collect(),
                ));
            }
        }
        ExrLayer {
            name: "state".into(),
            channels,
            about: "the estimator's state, to resume or merge the render: N = samples accepted per pixel; with AOVs, their running means and the beauty's sum of squared deviations; with adaptive sampling, its halves, their cut pictures, moments and converged flags".into(),
        }
    }

    /// The state an EXR holds: the running mean from the channels `{rgb}R`, `{rgb}G`, `{rgb}B`
    /// (`rgb` is "" or "noisy."), the samples from `state.N`, the AOV state when all of it is
    /// there. The error names what is missing or malformed.
    pub fn from_channels(
        width: u32,
        height: u32,
        channels: &BTreeMap<String, Vec<f32>>,
        rgb: &str,
    ) -> Result<RenderState, String> {
        let n = width as usize * height as usize;
        let get = |name: &str| -> Result<&Vec<f32>, String> {
            let values = channels
                .get(name)
                .ok_or_else(|| format!("no channel {name}"))?;
            if values.len() != n {
                return Err(format!(
                    "channel {name} has {} values, not {n}",
                    values.len()
                ));
            }
            Ok(values)
        };
        let interleave = |names: [String; 4]| -> Result<Vec<f32>, String> {
            let planes = names
                .iter()
                .map(|c| get(c))
                .collect::<Result<Vec<_>, _>>()?;
            Ok((0..n)
                .flat_map(|i| planes.iter().map(move |p| p[i]))
                .collect())
        };
        let accumulation = interleave([
            format!("{rgb}R"),
            format!("{rgb}G"),
            format!("{rgb}B"),
            "state.N".into(),
        ])?;
        if let Some(bad) = accumulation.chunks_exact(4).position(|p| {
            !(p[3] >= 0.0 && p[3].fract() == 0.0) || p[..3].iter().any(|v| !v.is_finite())
        }) {
            return Err(format!(
                "pixel ({}, {}) holds no valid state (mean {:?}, samples {})",
                bad % width as usize,
                bad / width as usize,
                &accumulation[4 * bad..4 * bad + 3],
                accumulation[4 * bad + 3]
            ));
        }
        let present = AOV_STATE_NAMES
            .iter()
            .filter(|name| channels.contains_key(&format!("state.{name}.R")))
            .count();
        let aovs = match present {
            0 => None,
            _ => {
                let mut images = Vec::with_capacity(4);
                for name in AOV_STATE_NAMES {
                    images.push(interleave(RGBA.map(|c| format!("state.{name}.{c}")))?);
                }
                images.try_into().ok()
            }
        };
        let adaptive = match channels.contains_key("state.adaptiveMoments.R") {
            false => None,
            true => {
                let mut images = Vec::with_capacity(5);
                for name in ADAPTIVE_STATE_NAMES {
                    images.push(interleave(RGBA.map(|c| format!("state.{name}.{c}")))?);
                }
                images.try_into().ok()
            }
        };
        Ok(RenderState {
            width,
            height,
            accumulation,
            aovs,
            adaptive,
        })
    }

    /// The state of all the parts' samples together, as if one render had taken them: means
    /// weighted by their samples (depth and position by their camera-ray hits), and the sums of
    /// squared deviations by Chan et al.'s pairwise update generalised to k parts. Sums are f64,
    /// so the result differs from a single render only by that render's own f32 rounding. Parts
    /// must share the size and all have AOV state or none.
    ///
    /// `beauty_weights`, one per part, replace the per-pixel sample counts as the beauty's
    /// weights: adaptively sampled parts are each unbiased, but their counts depend on their
    /// samples, so weighting by them would not be; fixed weights (the samples each part was
    /// given) keep the merge unbiased. Their adaptive state is not merged (nothing resumes it).
    pub fn merge(
        parts: &[&RenderState],
        beauty_weights: Option<&[f64]>,
    ) -> Result<RenderState, String> {
        if beauty_weights.is_some_and(|w| {
            w.len() != parts.len()
                || w.iter()
                    .any(|w| w.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater))
        }) {
            return Err("one positive beauty weight per part".into());
        }
        let first = parts.first().ok_or("nothing to merge")?;
        let (w, h) = (first.width, first.height);
        if let Some(p) = parts.iter().find(|p| (p.width, p.height) != (w, h)) {
            return Err(format!(
                "sizes differ: {w}x{h} and {}x{}",
                p.width, p.height
            ));
        }
        let with_aovs = first.aovs.is_some();
        if parts.iter().any(|p| p.aovs.is_some() != with_aovs) {
            return Err("some parts have AOV state and others do not".into());
        }
        let n = first.pixels();
        let mut accumulation = vec![0.0f32; 4 * n];
        let mut aovs = with_aovs.then(|| std::array::from_fn(|_| vec![0.0f32; 4 * n]));
        for i in 0..n {
            let px =
                |image: &[f32]| -> [f64; 4] { std::array::from_fn(|c| image[4 * i + c] as f64) };
            let acc: Vec<[f64; 4]> = parts.iter().map(|p| px(&p.accumulation)).collect();
            let total: f64 = acc.iter().map(|a| a[3]).sum();
            let weighted = |values: &[[f64; 4]], weights: &[f64], c: usize| -> f64 {
                let w: f64 = weights.iter().sum();
                match w > 0.0 {
                    true => {
                        values
                            .iter()
                            .zip(weights)
                            .map(|(v, w)| v[c] * w)
                            .sum::<f64>()
                            / w
                    }
                    false => 0.0,
                }
            };
            let counts: Vec<f64> = acc.iter().map(|a| a[3]).collect();
            let beauty = match beauty_weights {
                // A part with no samples at a pixel has no estimate there to weigh.
                Some(w) => (w.iter().zip(&counts))
                    .map(|(w, n)| if *n > 0.0 { *w } else { 0.0 })
                    .collect(),
                None => counts.clone(),
            };
            let mean: [f64; 3] = std::array::from_fn(|c| weighted(&acc, &beauty, c));
            for c in 0..3 {
                accumulation[4 * i + c] = mean[c] as f32;
            }
            accumulation[4 * i + 3] = total as f32;
            let Some(out) = aovs.as_mut() else {
                continue;
            };
            let state = |k: usize| -> Vec<[f64; 4]> {
                parts
                    .iter()
                    .map(|p| px(&p.aovs.as_ref().expect("checked")[k]))
                    .collect()
            };
            let (ad, nh, pos, m2) = (state(0), state(1), state(2), state(3));
            let hits: Vec<f64> = nh.iter().map(|v| v[3]).collect();
            for c in 0..3 {
                out[0][4 * i + c] = weighted(&ad, &counts, c) as f32;
                out[1][4 * i + c] = weighted(&nh, &counts, c) as f32;
                out[2][4 * i + c] = weighted(&pos, &hits, c) as f32;
                let spread: f64 = acc.iter().map(|a| a[3] * (a[c] - mean[c]).powi(2)).sum();
                out[3][4 * i + c] = (m2.iter().map(|v| v[c]).sum::<f64>() + spread) as f32;
            }
            out[0][4 * i + 3] = weighted(&ad, &hits, 3) as f32;
            out[1][4 * i + 3] = hits.iter().sum::<f64>() as f32;
        }
        Ok(RenderState {
            width: w,
            height: h,
            accumulation,
            aovs,
            adaptive: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A state made from explicit per-pixel samples, the way the shaders fold them.
    fn state_of(samples: &[Vec<[f32; 3]>], depth_hit: bool) -> RenderState {
        let n = samples.len();
        let mut acc = vec![0.0f32; 4 * n];
        let mut aovs: [Vec<f32>; 4] = std::array::from_fn(|_| vec![0.0f32; 4 * n]);
        for (i, s) in samples.iter().enumerate() {
            let k = s.len() as f64;
            if s.is_empty() {
                continue;
            }
            for c in 0..3 {
                let mean = s.iter().map(|v| v[c] as f64).sum::<f64>() / k;
                acc[4 * i + c] = mean as f32;
                let m2: f64 = s.iter().map(|v| (v[c] as f64 - mean).powi(2)).sum();
                aovs[3][4 * i + c] = m2 as f32;
                aovs[0][4 * i + c] = 0.5;
                aovs[1][4 * i + c] = [0.0, 1.0, 0.0][c];
                aovs[2][4 * i + c] = c as f32;
            }
            acc[4 * i + 3] = k as f32;
            aovs[0][4 * i + 3] = if depth_hit { 2.0 } else { 0.0 };
            aovs[1][4 * i + 3] = if depth_hit { k as f32 } else { 0.0 };
        }
        RenderState {
            width: n as u32,
            height: 1,
            accumulation: acc,
            aovs: Some(aovs),
            adaptive: None,
        }
    }

    #[test]
    fn merging_parts_equals_the_state_of_all_their_samples() {
        // Pixel 0: three parts of different sizes; pixel 1: one part has no samples.
        let all: Vec<[f32; 3]> = (0..12)
            .map(|k| [k as f32, (k * k) as f32 * 0.1, 1.0])
            .collect();
        let split = |ranges: [std::ops::Range<usize>; 3]| -> Vec<RenderState> {
            ranges
                .iter()
                .map(|r| state_of(&[all[r.clone()].to_vec(), all[r.clone()].to_vec()], true))
                .collect()
        };
        let parts = split([0..3, 3..10, 10..12]);
        let merged = RenderState::merge(&parts.iter().collect::<Vec<_>>(), None).expect("merge");
        let whole = state_of(&[all.clone(), all.clone()], true);
        for (a, b) in merged.accumulation.iter().zip(&whole.accumulation) {
            assert!((a - b).abs() <= 1e-5 * b.abs().max(1.0), "{a} vs {b}");
        }
        for (k, (m, w)) in merged
            .aovs
            .iter()
            .flatten()
            .zip(whole.aovs.iter().flatten())
            .enumerate()
        {
            for (a, b) in m.iter().zip(w) {
                assert!(
                    (a - b).abs() <= 1e-4 * b.abs().max(1.0),
                    "AOV state {k}: {a} vs {b}"
                );
            }
        }
        // A part with no samples changes nothing.
        let empty = state_of(&[vec![], vec![]], false);
        let with_empty = RenderState::merge(&[&merged, &empty], None).expect("merge");
        assert_eq!(with_empty, merged);
        // Dropping the variance's spread term (the planted defect of a naive merge) is caught.
        let naive_m2: f32 = parts.iter().map(|p| p.aovs.as_ref().unwrap()[3][0]).sum();
        let true_m2 = whole.aovs.as_ref().unwrap()[3][0];
        assert!((naive_m2 - true_m2).abs() > 1.0, "{naive_m2} vs {true_m2}");
    }

    #[test]
    fn the_state_round_trips_through_exr_channels() {
        let s = state_of(&[vec![[1.0, 2.0, 3.0]; 3], vec![[0.5; 3]; 2]], true);
        let layer = s.layer();
        let mut channels = BTreeMap::new();
        for (name, values) in layer.channel_names().into_iter().zip(&layer.channels) {
            channels.insert(name, values.1.clone());
        }
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            channels.insert(
                name.to_string(),
                s.accumulation.iter().skip(c).step_by(4).copied().collect(),
            );
        }
        assert_eq!(
            RenderState::from_channels(2, 1, &channels, "").expect("read"),
            s
        );
        channels.remove("state.N");
        let e = RenderState::from_channels(2, 1, &channels, "").unwrap_err();
        assert!(e.contains("state.N"), "{e}");
    }

    /// Adaptive parts weigh by the samples each was given: a pixel that took 2 samples in one
    /// part and 30 in the other is the parts' mean weighted 1:1 (each was given 32), not 2:30.
    #[test]
    fn adaptive_parts_merge_with_fixed_weights() {
        let a = state_of(&[vec![[1.0; 3]; 2]], false);
        let b = state_of(&[vec![[3.0; 3]; 30]], false);
        let counted = RenderState::merge(&[&a, &b], None).expect("merge");
        let fixed = RenderState::merge(&[&a, &b], Some(&[32.0, 32.0])).expect("merge");
        assert!((counted.accumulation[0] - (2.0 + 90.0) / 32.0).abs() < 1e-6);
        assert!((fixed.accumulation[0] - 2.0).abs() < 1e-6);
        assert_eq!(fixed.accumulation[3], 32.0);
        assert!(RenderState::merge(&[&a, &b], Some(&[1.0])).is_err());
    }
}
