//! The verdict: are two renders estimates of the same image?
//!
//! The image is cut into blocks of `block` x `block` pixels (the last row and column of blocks
//! may be smaller). For each block and each of R, G and B, and for the whole image per channel,
//! the difference of the two means is tested against zero:
//!
//! ```text
//! d = sum_i (t_i - r_i) / m        var(d) = sum_i (vt_i + vr_i + rounding_i) / m^2
//! z = d / sqrt(var(d))             two-sided Student-t p with Welch-Satterthwaite dof
//! ```
//!
//! over the block's m pixels, with vt and vr the variances of each pixel's mean. Each pixel's
//! variance is estimated from its n samples, so carries n - 1 degrees of freedom; the block's
//! follow by Satterthwaite. `rounding` allows each value a relative 1e-4 (f32 accumulation over
//! thousands of samples errs by about that; a constant sky seen directly has no noise, and two
//! drivers may round it differently). The tests' family-wise false-positive rate is `alpha`, by Sidak: each test
//! rejects at 1 - (1 - alpha)^(1/T) for T tests. Sidak's bound holds for the tests' correlated
//! normal statistics (the whole image against its blocks, a block's three channels), so the
//! rate is at most `alpha`, and below it where the channels' noise is alike.
//!
//! **Power** (power.rs): the smallest uniform relative bias this family catches with 95%
//! probability, given these variances.

use super::image::{Estimate, ImageError};
use super::stats::{sidak, t_or_normal_two_sided_p};

/// The relative allowance of each value for rounding (module docs).
pub const ROUNDING: f64 = 1e-4;
/// The probability of detection that `Verdict::detectable_bias` is quoted at.
pub const POWER: f64 = 0.95;

/// How the comparison is made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The family-wise false-positive rate.
    pub alpha: f64,
    /// The side of a block, in pixels.
    pub block: u32,
    /// The reference's samples per pixel when it has no variance layer: its noise is then taken
    /// as the test's per-sample variance over these samples. None: the samples the file records
    /// (`state.N`, `vkrt.spp`), or else the reference counts as exact.
    pub reference_spp: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            alpha: 0.01,
            block: 8,
            reference_spp: None,
        }
    }
}

/// Where one side's noise came from.
#[derive(Clone, Debug, PartialEq)]
pub enum Noise {
    /// Its own variance layer.
    Layer,
    /// The other side's per-sample variance over this side's samples (it has no variance layer).
    Scaled { spp: String },
    /// None: the reference counts as exact.
    Exact,
}

impl Noise {
    pub fn describe(&self) -> String {
        match self {
            Noise::Layer => "its variance layer".into(),
            Noise::Scaled { spp } => format!(
                "no variance layer: the other image's per-sample variance over {spp} samples"
            ),
            Noise::Exact => "no variance layer: counted as exact".into(),
        }
    }
}

/// A region a test covers: pixels x..x+w, y..y+h.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    pub x: u32,
    pub y: u32,
    pub w: u32,
    pub h: u32,
}

/// One test of the family.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockTest {
    pub region: Region,
    /// Whether the region is the whole image.
    pub whole: bool,
    /// 0, 1, 2: R, G, B.
    pub channel: usize,
    /// The pixels that entered (those with a known variance on both sides).
    pub pixels: usize,
    pub mean_test: f64,
    pub mean_reference: f64,
    /// The standard error of the difference of the means.
    pub se: f64,
    pub z: f64,
    pub dof: f64,
    pub p: f64,
}

impl BlockTest {
    /// The difference relative to the reference's mean.
    pub fn relative(&self) -> f64 {
        (self.mean_test - self.mean_reference) / self.mean_reference.abs().max(1e-12)
    }

    pub fn describe(&self) -> String {
        let c = ["R", "G", "B"][self.channel];
        let Region { x, y, w, h } = self.region;
        let at = match self.whole {
            true => "the whole image".to_string(),
            false => format!("pixels {x}..{}, {y}..{}", x + w, y + h),
        };
        format!(
            "{c} of {at}: {:.5} vs {:.5} ({:+.2}%), z {:+.2}, p {:.1e}",
            self.mean_test,
            self.mean_reference,
            100.0 * self.relative(),
            self.z,
            self.p
        )
    }
}

/// The family's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    pub options: Options,
    pub test_noise: Noise,
    pub reference_noise: Noise,
    pub tests: Vec<BlockTest>,
    /// The per-test level: a test with p below it rejects.
    pub level: f64,
    /// Pixels left out for an unknown variance (fewer than 2 samples).
    pub pixels_left_out: usize,
    /// The correlation of the channels' noise: of (t - r) / sqrt(vt + vr) over the pixels.
    pub channel_correlation: [[f64; 3]; 3],
}

impl Verdict {
    pub fn rejected(&self) -> impl Iterator<Item = &BlockTest> {
        self.tests.iter().filter(|t| t.p < self.level)
    }

    /// The smallest uniform relative bias caught with probability `POWER` (power.rs, a
    /// simulation: computed on each call); None if no bias up to 1000x is.
    pub fn detectable_bias(&self) -> Option<f64> {
        super::power::detectable_bias(&self.tests, self.level, &self.channel_correlation)
    }

    pub fn same(&self) -> bool {
        self.rejected().next().is_none()
    }

    /// The `n` tests with the smallest p.
    pub fn worst(&self, n: usize) -> Vec<&BlockTest> {
        let mut all: Vec<&BlockTest> = self.tests.iter().collect();
        all.sort_by(|a, b| a.p.total_cmp(&b.p).then(b.z.abs().total_cmp(&a.z.abs())));
        all.truncate(n);
        all
    }
}

/// Each pixel's variance and its degrees of freedom, for one side.
struct Side {
    variance: Vec<[f64; 3]>,
    dof: Vec<f64>,
    noise: Noise,
}

fn dof_of(samples: Option<&Vec<f64>>, i: usize) -> f64 {
    samples.map_or(f64::INFINITY, |s| s[i] - 1.0)
}

/// A pixel count range as text: `8`, or `4 to 16` where pixels differ (adaptive sampling).
pub(super) fn samples_text(samples: &[f64]) -> String {
    let (lo, hi) = (samples.iter().copied()).fold((f64::INFINITY, 0.0f64), |(lo, hi), s| {
        (lo.min(s), hi.max(s))
    });
    match lo == hi {
        true => format!("{lo}"),
        false => format!("{lo} to {hi}"),
    }
}

/// The noise of each side: its own layer, scaled from the other's, or (the reference) none.
fn sides(test: &Estimate, reference: &Estimate, o: &Options) -> Result<(Side, Side), ImageError> {
    let n = test.pixels();
    let own = |e: &Estimate| {
        e.variance.as_ref().map(|v| Side {
            variance: v.clone(),
            dof: (0..n).map(|i| dof_of(e.samples.as_ref(), i)).collect(),
            noise: Noise::Layer,
        })
    };
    // `from`'s per-sample variance over `to_samples`.
    let scaled = |from: &Estimate, to_samples: &[f64]| -> Option<Side> {
        let (v, s) = (from.variance.as_ref()?, from.samples.as_ref()?);
        Some(Side {
            variance: (0..n)
                .map(|i| v[i].map(|x| x * s[i] / to_samples[i]))
                .collect(),
            dof: (0..n).map(|i| s[i] - 1.0).collect(),
            noise: Noise::Scaled {
                spp: samples_text(to_samples),
            },
        })
    };
    let fail = |e: &Estimate, what: String| ImageError {
        path: e.path.clone(),
        what,
    };
    if o.reference_spp.is_some() && reference.variance.is_some() {
        return Err(fail(
            reference,
            "has a variance layer of its own; --reference-spp is for a reference without one"
                .into(),
        ));
    }
    let test_side = match own(test) {
        Some(s) => s,
        None => (test.samples.as_ref())
            .and_then(|s| scaled(reference, s))
            .ok_or_else(|| {
                fail(
                    test,
                    "has no variance layer (render it with --aov variance), and its noise cannot \
                     be inferred from the reference's"
                        .into(),
                )
            })?,
    };
    let reference_side = match own(reference) {
        Some(s) => s,
        None => {
            let stated = o.reference_spp.map(|s| vec![s; n]);
            match stated.as_ref().or(reference.samples.as_ref()) {
                Some(samples) => scaled(test, samples).ok_or_else(|| {
                    fail(
                        test,
                        "records no samples per pixel (state.N or vkrt.spp), so the \
                             reference's noise cannot be scaled from it"
                            .into(),
                    )
                })?,
                None => Side {
                    variance: vec![[0.0; 3]; n],
                    dof: vec![f64::INFINITY; n],
                    noise: Noise::Exact,
                },
            }
        }
    };
    Ok((test_side, reference_side))
}

/// Tests `test` against `reference`: the same size, and noise known for at least the test.
pub fn verdict(test: &Estimate, reference: &Estimate, o: &Options) -> Result<Verdict, ImageError> {
    if (test.width, test.height) != (reference.width, reference.height) {
        return Err(ImageError {
            path: test.path.clone(),
            what: format!(
                "is {}x{}, but {} is {}x{}",
                test.width,
                test.height,
                reference.path.display(),
                reference.width,
                reference.height
            ),
        });
    }
    let (ts, rs) = sides(test, reference, o)?;
    let (w, h, b) = (test.width, test.height, o.block.max(1));
    let known = |i: usize| {
        (0..3).all(|c| ts.variance[i][c].is_finite() && rs.variance[i][c].is_finite())
            && ts.dof[i] > 0.0
            && rs.dof[i] > 0.0
    };
    let usable: Vec<bool> = (0..test.pixels()).map(known).collect();
    let mut regions: Vec<(Region, bool)> = Vec::new();
    for y in (0..h).step_by(b as usize) {
        for x in (0..w).step_by(b as usize) {
            let region = Region {
                x,
                y,
                w: b.min(w - x),
                h: b.min(h - y),
            };
            regions.push((region, false));
        }
    }
    regions.push((Region { x: 0, y: 0, w, h }, true));
    let level = sidak(o.alpha, 3 * regions.len());
    let mut tests = Vec::with_capacity(3 * regions.len());
    for &(region, whole) in &regions {
        for c in 0..3 {
            let (mut st, mut sr, mut var, mut dof_terms, mut m) = (0.0, 0.0, 0.0, 0.0, 0usize);
            for y in region.y..region.y + region.h {
                for x in region.x..region.x + region.w {
                    let i = (y * w + x) as usize;
                    if !usable[i] {
                        continue;
                    }
                    let (t, r) = (test.mean[i][c], reference.mean[i][c]);
                    let (vt, vr) = (ts.variance[i][c], rs.variance[i][c]);
                    st += t;
                    sr += r;
                    var += vt + vr + (ROUNDING * t.abs().max(r.abs())).powi(2);
                    dof_terms += vt * vt / ts.dof[i] + vr * vr / rs.dof[i];
                    m += 1;
                }
            }
            if m == 0 {
                continue;
            }
            let mf = m as f64;
            let (d, se) = ((st - sr) / mf, var.sqrt() / mf);
            let z = if d == 0.0 {
                0.0
            } else if se == 0.0 {
                d.signum() * f64::INFINITY
            } else {
                d / se
            };
            let dof = match dof_terms > 0.0 {
                true => var * var / dof_terms,
                false => f64::INFINITY,
            };
            let p = t_or_normal_two_sided_p(z, dof);
            tests.push(BlockTest {
                region,
                whole,
                channel: c,
                pixels: m,
                mean_test: st / mf,
                mean_reference: sr / mf,
                se,
                z,
                dof,
                p,
            });
        }
    }
    let channel_correlation = correlation(test, reference, &ts, &rs, &usable);
    Ok(Verdict {
        options: *o,
        test_noise: ts.noise,
        reference_noise: rs.noise,
        tests,
        level,
        pixels_left_out: usable.iter().filter(|u| !**u).count(),
        channel_correlation,
    })
}

/// The correlation of the channels' standardized differences over the usable pixels with noise
/// in every channel; the identity with fewer than 16 such pixels.
fn correlation(
    test: &Estimate,
    reference: &Estimate,
    ts: &Side,
    rs: &Side,
    usable: &[bool],
) -> [[f64; 3]; 3] {
    let mut e: Vec<[f64; 3]> = Vec::new();
    for (i, _) in usable.iter().enumerate().filter(|(_, u)| **u) {
        let v = [0, 1, 2].map(|c| ts.variance[i][c] + rs.variance[i][c]);
        if v.iter().all(|&v| v > 0.0) {
            e.push([0, 1, 2].map(|c| (test.mean[i][c] - reference.mean[i][c]) / v[c].sqrt()));
        }
    }
    let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if e.len() < 16 {
        return r;
    }
    let n = e.len() as f64;
    let mean = [0, 1, 2].map(|c| e.iter().map(|x| x[c]).sum::<f64>() / n);
    let cov = |a: usize, b: usize| {
        e.iter()
            .map(|x| (x[a] - mean[a]) * (x[b] - mean[b]))
            .sum::<f64>()
            / n
    };
    for (a, row) in r.iter_mut().enumerate() {
        for (b, x) in row.iter_mut().enumerate().filter(|(b, _)| *b != a) {
            *x = (cov(a, b) / (cov(a, a) * cov(b, b)).sqrt()).clamp(-1.0, 1.0);
        }
    }
    r
}
