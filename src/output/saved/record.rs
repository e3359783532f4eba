//! The render record: what a path-traced EXR says about how it was made, in its `vkrt.*`
//! attributes, so that `vkrt render --resume` and `vkrt merge` can tell whether samples may be
//! combined, and which samples an image holds.
//!
//! Two images estimate the same pixels with the same sequence of samples exactly when their
//! [`RenderIdentity`] is equal: scene content, size, seed, sampler, path depth, clamp, VNDF
//! sampler, adaptive sampling and light sampler. The backend is recorded but not part of it (both backends compute one estimator).
//! The sample indices an image holds are its `done` ranges of the one sequence; a render asked
//! for `asked` and stopped early (a signal, a time limit) holds a prefix of it.

use std::collections::HashMap;
use std::ops::Range;

/// What must be equal for samples to be combined (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct RenderIdentity {
    /// `scene::hash::content_hash`.
    pub scene_hash: String,
    pub width: u32,
    pub height: u32,
    pub seed: u32,
    pub sampler: String,
    pub max_depth: u32,
    pub clamp: Option<f32>,
    pub vndf: String,
    /// Adaptive sampling as `adaptive_text` writes it ("off" without).
    pub adaptive: String,
    /// `LightSampler::name`.
    pub light_sampler: String,
}

/// A field on which two records differ: its attribute name and both values as written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mismatch {
    pub field: &'static str,
    pub ours: String,
    pub theirs: String,
}

impl RenderIdentity {
    fn fields(&self) -> [(&'static str, String); 9] {
        [
            ("vkrt.sceneHash", self.scene_hash.clone()),
            ("size", format!("{}x{}", self.width, self.height)),
            ("vkrt.seed", self.seed.to_string()),
            ("vkrt.sampler", self.sampler.clone()),
            ("vkrt.maxDepth", self.max_depth.to_string()),
            ("vkrt.clamp", clamp_text(self.clamp)),
            ("vkrt.vndf", self.vndf.clone()),
            ("vkrt.adaptive", self.adaptive.clone()),
            ("vkrt.lightSampler", self.light_sampler.clone()),
        ]
    }

    /// The first field on which `self` and `other` differ.
    pub fn mismatch(&self, other: &RenderIdentity) -> Option<Mismatch> {
        self.fields()
            .into_iter()
            .zip(other.fields())
            .find(|((_, a), (_, b))| a != b)
            .map(|((field, ours), (_, theirs))| Mismatch {
                field,
                ours,
                theirs,
            })
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct RenderRecord {
    pub identity: RenderIdentity,
    /// Samples per pixel each dispatch folded in: part of the f32 arithmetic, so a resume that
    /// must equal the uninterrupted render bit for bit keeps it.
    pub samples_per_dispatch: u32,
    /// "ray query" or "ray-tracing pipeline" (informative).
    pub backend: String,
    /// The sample indices the render was asked for.
    pub asked: Range<u32>,
    /// The sample indices it holds: sorted, disjoint, none empty.
    pub done: Vec<Range<u32>>,
}

/// A record that is missing or malformed: the attribute and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct RecordError {
    pub field: &'static str,
    pub message: String,
}

impl RenderRecord {
    /// Samples per pixel the image holds.
    pub fn samples_done(&self) -> u32 {
        self.done.iter().map(|r| r.end - r.start).sum()
    }

    /// True when it holds every sample it was asked for.
    pub fn complete(&self) -> bool {
        self.done == [self.asked.clone()]
    }

    /// The attributes beyond `output::ImageMeta`'s (which writes spp = samples done, seed,
    /// sampler and maxDepth).
    pub fn attributes(&self) -> Vec<(String, String)> {
        let attrs = [
            ("vkrt.sceneHash", self.identity.scene_hash.clone()),
            ("vkrt.clamp", clamp_text(self.identity.clamp)),
            ("vkrt.vndf", self.identity.vndf.clone()),
            ("vkrt.adaptive", self.identity.adaptive.clone()),
            ("vkrt.lightSampler", self.identity.light_sampler.clone()),
            (
                "vkrt.samplesPerDispatch",
                self.samples_per_dispatch.to_string(),
            ),
            ("vkrt.backend", self.backend.clone()),
            ("vkrt.sampleStart", self.asked.start.to_string()),
            ("vkrt.sampleEnd", self.asked.end.to_string()),
            (
                "vkrt.samplesAsked",
                (self.asked.end - self.asked.start).to_string(),
            ),
            ("vkrt.sampleRanges", ranges_text(&self.done)),
        ];
        attrs.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
    }

    /// The record of an EXR of `width` x `height` with the `vkrt.*` attributes `attrs` (as
    /// `output::read_exr_channels` gives them).
    pub fn from_attributes(
        width: u32,
        height: u32,
        attrs: &HashMap<String, String>,
    ) -> Result<RenderRecord, RecordError> {
        let text = |field: &'static str| -> Result<&str, RecordError> {
            attrs.get(field).map(String::as_str).ok_or(RecordError {
                field,
                message: "missing (not a path-traced image written by this version of vkrt)".into(),
            })
        };
        let number = |field: &'static str| -> Result<u32, RecordError> {
            let t = text(field)?;
            t.parse().map_err(|_| RecordError {
                field,
                message: format!("'{t}' is not a sample count or integer"),
            })
        };
        let clamp = match text("vkrt.clamp")? {
            "none" => None,
            t => Some(
                t.parse::<f32>()
                    .ok()
                    .filter(|c| c.is_finite() && *c > 0.0)
                    .ok_or(RecordError {
                        field: "vkrt.clamp",
                        message: format!("'{t}' is neither 'none' nor a positive number"),
                    })?,
            ),
        };
        let asked = number("vkrt.sampleStart")?..number("vkrt.sampleEnd")?;
        if asked.start >= asked.end {
            return Err(RecordError {
                field: "vkrt.sampleEnd",
                message: format!("{}..{} is an empty range", asked.start, asked.end),
            });
        }
        let done = parse_ranges(text("vkrt.sampleRanges")?).map_err(|message| RecordError {
            field: "vkrt.sampleRanges",
            message,
        })?;
        let record = RenderRecord {
            identity: RenderIdentity {
                scene_hash: text("vkrt.sceneHash")?.to_string(),
                width,
                height,
                seed: number("vkrt.seed")?,
                sampler: text("vkrt.sampler")?.to_string(),
                max_depth: number("vkrt.maxDepth")?,
                clamp,
                vndf: text("vkrt.vndf")?.to_string(),
                // Files from before adaptive sampling sampled every pixel.
                adaptive: (attrs.get("vkrt.adaptive").cloned()).unwrap_or_else(|| "off".into()),
                // Files from before the light BVH picked lights by power.
                light_sampler: (attrs.get("vkrt.lightSampler").cloned())
                    .unwrap_or_else(|| "power".into()),
            },
            samples_per_dispatch: number("vkrt.samplesPerDispatch")?,
            backend: attrs.get("vkrt.backend").cloned().unwrap_or_default(),
            asked,
            done,
        };
        let spp = number("vkrt.spp")?;
        if spp != record.samples_done() {
            return Err(RecordError {
                field: "vkrt.spp",
                message: format!(
                    "{spp} samples, but vkrt.sampleRanges holds {}",
                    record.samples_done()
                ),
            });
        }
        Ok(record)
    }
}

/// Adaptive sampling as recorded: "off", or "threshold T, min-spp N" (T as Rust prints the f32,
/// which reads back exactly).
pub fn adaptive_text(adaptive: Option<crate::render::Adaptive>) -> String {
    adaptive.map_or("off".into(), |a| {
        format!("threshold {}, min-spp {}", a.threshold, a.min_spp)
    })
}

/// `--clamp` as recorded: "none" or the number (Rust prints the shortest text that reads back
/// to the same f32, so the comparison is exact).
pub fn clamp_text(clamp: Option<f32>) -> String {
    clamp.map_or("none".into(), |c| c.to_string())
}

/// `A..B,C..D`; empty for no samples.
pub fn ranges_text(ranges: &[Range<u32>]) -> String {
    ranges
        .iter()
        .map(|r| format!("{}..{}", r.start, r.end))
        .collect::<Vec<_>>()
        .join(",")
}

/// One range `A..B` with A < B (the command line's `--samples`).
pub fn parse_range(text: &str) -> Result<Range<u32>, String> {
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| format!("'{text}' is not a range A..B"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<u32>()
            .map_err(|_| format!("'{s}' in '{text}' is not a sample index"))
    };
    let (a, b) = (parse(a)?, parse(b)?);
    if a >= b {
        return Err(format!(
            "{a}..{b} is empty: the end must be after the start"
        ));
    }
    Ok(a..b)
}

/// Ranges as `ranges_text` writes them: sorted, disjoint, none empty.
pub fn parse_ranges(text: &str) -> Result<Vec<Range<u32>>, String> {
    let ranges = match text.is_empty() {
        true => Vec::new(),
        false => text
            .split(',')
            .map(parse_range)
            .collect::<Result<Vec<_>, _>>()?,
    };
    if ranges.windows(2).any(|w| w[0].end > w[1].start) {
        return Err(format!("'{text}' is not sorted and disjoint"));
    }
    Ok(ranges)
}

/// Sorted, with touching ranges joined: the ranges of a merge of parts that hold `ranges`, or
/// the first pair that overlaps (by their indices in `ranges`).
pub fn union(ranges: &[Range<u32>]) -> Result<Vec<Range<u32>>, (usize, usize)> {
    let mut order: Vec<usize> = (0..ranges.len()).collect();
    order.sort_by_key(|&i| (ranges[i].start, ranges[i].end));
    for w in order.windows(2) {
        if ranges[w[0]].end > ranges[w[1]].start {
            return Err((w[0], w[1]));
        }
    }
    let mut out: Vec<Range<u32>> = Vec::new();
    for &i in &order {
        let r = ranges[i].clone();
        match out.last_mut() {
            Some(last) if last.end == r.start => last.end = r.end,
            _ => out.push(r),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record() -> RenderRecord {
        RenderRecord {
            identity: RenderIdentity {
                scene_hash: "0123456789abcdef".into(),
                width: 8,
                height: 4,
                seed: 3,
                sampler: "sobol".into(),
                max_depth: 5,
                clamp: Some(10.5),
                vndf: "caps".into(),
                adaptive: "off".into(),
                light_sampler: "uniform".into(),
            },
            samples_per_dispatch: 2,
            backend: "ray query".into(),
            asked: 16..48,
            done: std::iter::once(16..30).collect(),
        }
    }

    fn attributes(r: &RenderRecord) -> HashMap<String, String> {
        let mut a: HashMap<String, String> = r.attributes().into_iter().collect();
        let i = &r.identity;
        a.insert("vkrt.spp".into(), r.samples_done().to_string());
        a.insert("vkrt.seed".into(), i.seed.to_string());
        a.insert("vkrt.sampler".into(), i.sampler.clone());
        a.insert("vkrt.maxDepth".into(), i.max_depth.to_string());
        a
    }

    #[test]
    fn records_round_trip_and_name_what_is_missing_or_different() {
        let r = record();
        let a = attributes(&r);
        assert_eq!(RenderRecord::from_attributes(8, 4, &a), Ok(r.clone()));
        assert!(!r.complete());
        assert_eq!(r.samples_done(), 14);
        for field in [
            "vkrt.sceneHash",
            "vkrt.clamp",
            "vkrt.sampleRanges",
            "vkrt.seed",
        ] {
            let mut b = a.clone();
            b.remove(field);
            let e = RenderRecord::from_attributes(8, 4, &b).unwrap_err();
            assert_eq!(e.field, field);
        }
        let mut b = a.clone();
        b.insert("vkrt.spp".into(), "15".into());
        assert_eq!(
            RenderRecord::from_attributes(8, 4, &b).unwrap_err().field,
            "vkrt.spp"
        );

        let mut other = r.identity.clone();
        assert_eq!(r.identity.mismatch(&other), None);
        other.clamp = None;
        let m = r.identity.mismatch(&other).expect("differs");
        assert_eq!(
            (m.field, m.ours.as_str(), m.theirs.as_str()),
            ("vkrt.clamp", "10.5", "none")
        );
        // A file from before the light BVH picked lights by power, and says so by omission.
        let mut b = a.clone();
        b.remove("vkrt.lightSampler");
        let old = RenderRecord::from_attributes(8, 4, &b).expect("an older file");
        assert_eq!(old.identity.light_sampler, "power");
        let m = r.identity.mismatch(&old.identity).expect("differs");
        assert_eq!(m.field, "vkrt.lightSampler");
        let mut other = r.identity.clone();
        other.width = 9;
        assert_eq!(r.identity.mismatch(&other).map(|m| m.field), Some("size"));
    }

    #[test]
    fn ranges_parse_join_and_refuse_overlaps() {
        assert_eq!(parse_range("0..16"), Ok(0..16));
        assert!(parse_range("16..16").is_err());
        assert!(parse_range("5").is_err());
        assert!(parse_range("a..3").is_err());
        assert_eq!(parse_ranges(""), Ok(vec![]));
        assert_eq!(parse_ranges("0..4,8..9"), Ok(vec![0..4, 8..9]));
        assert!(parse_ranges("0..4,3..9").is_err());
        assert_eq!(union(&[8..16, 0..8, 20..24]), Ok(vec![0..16, 20..24]));
        assert_eq!(union(&[0..8, 16..20, 7..9]), Err((0, 2)));
    }
}
