//! The push constants and modes of shaders_glsl/tests/material_sampling_body.glsl (the glass and
//! clearcoat, sheen and anisotropy tests' shader).
#![allow(dead_code)]

use crate::common::compute::Program;

pub const MODE_SAMPLE: u32 = 0;
pub const MODE_PAIRS: u32 = 1;
pub const MODE_FURNACE: u32 = 2;
pub const MODE_LOBES: u32 = 3;
pub const MODE_SHEEN: u32 = 4;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Params {
    pub wo_roughness: [f32; 4],
    pub base_metallic: [f32; 4],
    pub ior_eta_transmission_specular: [f32; 4],
    /// Clearcoat factor, its roughness, the coat normal's tilt (radians about y).
    pub coat: [f32; 4],
    /// Sheen colour and roughness.
    pub sheen: [f32; 4],
    /// Anisotropy strength (along local x); iridescence factor, film IOR, thickness (nm).
    pub anisotropy: [f32; 4],
    /// Diffuse transmission colour and factor.
    pub diffuse_transmission: [f32; 4],
    pub mode: u32,
    /// VNDF_HEITZ (0) or VNDF_CAPS (1).
    pub variant: u32,
    pub thin: u32,
    pub seed: u32,
}

/// What the per-sample checks of MODE_SAMPLE records found: a histogram over `bins` bins plus
/// one for failed samples, and the worst relative disagreement of bsdf_sample's pdf with
/// bsdf_pdf and of its weight with bsdf_eval / bsdf_pdf (MIS needs both).
pub struct Sampled {
    pub hist: Vec<u64>,
    pub worst_mis_pdf: f64,
    pub worst_mis_weight: f64,
}

fn relative_error(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-30)
}

/// Checks reflected samples (records of three vec4s: wi and its flag, weight and pdf, eval and
/// pdf); `visit(wi, eval, pdf_eval)` returns a sample's bin and may check it against a model.
pub fn check_reflected_samples(
    records: &[[f32; 4]],
    bins: usize,
    mut visit: impl FnMut([f64; 3], [f32; 4], f64) -> usize,
) -> Sampled {
    let mut s = Sampled {
        hist: vec![0u64; bins + 1],
        worst_mis_pdf: 0.0,
        worst_mis_weight: 0.0,
    };
    for r in records.chunks_exact(3) {
        if r[0][3] == 0.0 {
            s.hist[bins] += 1;
            continue;
        }
        let wi = [r[0][0] as f64, r[0][1] as f64, r[0][2] as f64];
        let (weight, pdf_sampled) = (r[1], r[1][3] as f64);
        let (eval, pdf_eval) = (r[2], r[2][3] as f64);
        assert!(
            wi[2] > 0.0 && pdf_sampled > 0.0,
            "bad sample {wi:?} pdf {pdf_sampled}"
        );
        s.worst_mis_pdf = s.worst_mis_pdf.max(relative_error(pdf_sampled, pdf_eval));
        for c in 0..3 {
            assert!(
                weight[c].is_finite() && weight[c] >= 0.0,
                "weight {weight:?}"
            );
            let want = eval[c] as f64 / pdf_eval;
            s.worst_mis_weight = s
                .worst_mis_weight
                .max((weight[c] as f64 - want).abs() / want.max(1e-3));
        }
        s.hist[visit(wi, eval, pdf_eval)] += 1;
    }
    s
}

/// The cells of a MODE_FURNACE draw, each the mean of FURNACE_SAMPLES (256) samples.
pub const FURNACE_CELLS: u32 = 4096;

/// The mean MODE_FURNACE albedo (red) over 4096 cells of 256 samples.
pub fn furnace(program: &Program, params: &Params) -> f64 {
    furnace_estimate(program, params).mean
}

/// A furnace's albedo and the standard error of it, measured from the spread of the cells'
/// means (independent: the generator is seeded by the cell's index).
#[derive(Clone, Copy, Debug)]
pub struct Estimate {
    pub mean: f64,
    pub se: f64,
}

pub fn furnace_estimate(program: &Program, params: &Params) -> Estimate {
    let records = program.draw(params, FURNACE_CELLS);
    let n = records.len() as f64;
    let mean = records.iter().map(|r| r[0] as f64).sum::<f64>() / n;
    let var = records
        .iter()
        .map(|r| (r[0] as f64 - mean).powi(2))
        .sum::<f64>()
        / (n - 1.0);
    Estimate {
        mean,
        se: (var / n).sqrt(),
    }
}

/// z with P(|Z| > z) = alpha for a standard normal Z (bisection on the chi-square-1 tail).
pub fn two_sided_z(alpha: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let z = 0.5 * (lo + hi);
        if crate::common::stats::gamma_q(0.5, 0.5 * z * z) > alpha {
            lo = z;
        } else {
            hi = z;
        }
    }
    0.5 * (lo + hi)
}

/// A furnace judged from both sides against an f64 expectation: it passes where
/// |mean - expected| <= z se + model_tolerance. `miss` is (mean - expected) / se.
#[derive(Clone, Copy, Debug)]
pub struct Judged {
    pub expected: f64,
    pub estimate: Estimate,
    pub tolerance: f64,
    pub miss: f64,
    pub pass: bool,
}

pub fn judge(estimate: Estimate, expected: f64, z: f64, model_tolerance: f64) -> Judged {
    let tolerance = z * estimate.se + model_tolerance;
    let error = estimate.mean - expected;
    Judged {
        expected,
        estimate,
        tolerance,
        miss: if estimate.se > 0.0 {
            error / estimate.se
        } else if error == 0.0 {
            0.0
        } else {
            error.signum() * f64::INFINITY
        },
        pass: error.abs() <= tolerance,
    }
}

/// One material's furnace cases judged against their f64 expectations with one z (two-sided,
/// Sidak-corrected over the cases). Shipped cases' misses are collected, so that every case is
/// printed before the test fails; planted cases must be rejected at once.
pub struct FurnaceJudge {
    pub z: f64,
    model_tolerance: f64,
    failures: Vec<String>,
}

impl FurnaceJudge {
    pub fn new(alpha: f64, cases: usize, model_tolerance: f64) -> FurnaceJudge {
        FurnaceJudge {
            z: two_sided_z(crate::common::stats::sidak(alpha, cases)),
            model_tolerance,
            failures: Vec::new(),
        }
    }

    fn judged(&self, what: &str, estimate: Estimate, expected: f64) -> Judged {
        let j = judge(estimate, expected, self.z, self.model_tolerance);
        println!(
            "{what}: f64 {:.5}, furnace {:.5} se {:.1e} ({:+.1} se, tolerance {:.1e})",
            j.expected, j.estimate.mean, j.estimate.se, j.miss, j.tolerance
        );
        j
    }

    /// A shipped case. The model must keep the layering's promise (at most 1) as well.
    pub fn case(&mut self, what: &str, estimate: Estimate, expected: f64) -> Judged {
        assert!(expected <= 1.0, "{what}: the model reflects {expected}");
        let j = self.judged(what, estimate, expected);
        if !j.pass {
            self.failures.push(format!("{what}: {j:?}"));
        }
        j
    }

    /// A planted defect, which the same check must reject.
    pub fn planted(&self, what: &str, estimate: Estimate, expected: f64) -> Judged {
        let j = self.judged(&format!("planted {what}"), estimate, expected);
        assert!(!j.pass, "the furnace passed {what}: {j:?}");
        j
    }

    pub fn assert_shipped_cases_passed(&self) {
        assert!(self.failures.is_empty(), "rejected: {:#?}", self.failures);
    }
}

/// From MODE_PAIRS records, the worst relative difference between f(wo, wi) and f(wi, wo)
/// (red, each without its cosine) over pairs both above the surface by more than 0.01 and not
/// both near zero, and how many pairs were compared.
pub fn worst_reciprocity(records: &[[f32; 4]]) -> (f64, usize) {
    let (mut worst, mut checked) = (0.0f64, 0);
    for r in records.chunks_exact(4) {
        let (wo, wi) = (r[0], r[1]);
        if wi[2] <= 0.01 || wo[2] <= 0.01 {
            continue;
        }
        let forward = r[2][0] as f64 / wi[2] as f64;
        let backward = r[3][0] as f64 / wo[2] as f64;
        if forward.max(backward) < 1e-4 {
            continue;
        }
        checked += 1;
        worst = worst.max(relative_error(forward, backward));
    }
    (worst, checked)
}
