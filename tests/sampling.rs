//! Chi-square goodness of fit of samples drawn by the GLSL sampling routines themselves, against
//! their pdfs integrated over bins (the method of pbrt-v4's bsdfs_test and Mitsuba 3's chi2.py):
//! 1e6 samples, bins expected under 5 pooled, significance 0.01 with a Sidak correction.

use crate::common;

use crate::common::stats::chi_square_p;
use std::f64::consts::PI;
use std::sync::Arc;
use vkrt::gpu::Context;
use vkrt::shaders::TESTS_SAMPLING_COMP;

const N: u32 = 1_000_000;
/// Cases tested in this file, for the Sidak correction.
const CASES: f64 = 3.0;

fn alpha() -> f64 {
    1.0 - (1.0 - 0.01f64).powf(1.0 / CASES)
}

fn draw(ctx: &Arc<Context>, routine: u32, seed: u32) -> Vec<[f32; 4]> {
    common::compute::draw_vec4s(ctx, &TESTS_SAMPLING_COMP, &[routine, N, seed], N)
}

const THETA_BINS: usize = 16;
const PHI_BINS: usize = 32;

fn hemisphere_histogram(samples: &[[f32; 4]]) -> Vec<u64> {
    let mut hist = vec![0u64; THETA_BINS * PHI_BINS];
    for s in samples {
        let (x, y, z) = (s[0] as f64, s[1] as f64, s[2] as f64);
        let theta = z.clamp(-1.0, 1.0).acos();
        let phi = y.atan2(x).rem_euclid(2.0 * PI);
        let t = ((theta / (PI / 2.0)) * THETA_BINS as f64).min(THETA_BINS as f64 - 1.0) as usize;
        let p = ((phi / (2.0 * PI)) * PHI_BINS as f64).min(PHI_BINS as f64 - 1.0) as usize;
        hist[t * PHI_BINS + p] += 1;
    }
    hist
}

/// Expected counts per (theta, phi) bin: the solid-angle pdf integrated over each bin, in closed
/// form since both pdfs depend on theta alone.
fn hemisphere_expected(cdf_theta: impl Fn(f64) -> f64) -> Vec<f64> {
    let mut e = Vec::with_capacity(THETA_BINS * PHI_BINS);
    for t in 0..THETA_BINS {
        let (t0, t1) = (
            t as f64 / THETA_BINS as f64 * PI / 2.0,
            (t + 1) as f64 / THETA_BINS as f64 * PI / 2.0,
        );
        let p = (cdf_theta(t1) - cdf_theta(t0)) / PHI_BINS as f64;
        e.extend(std::iter::repeat_n(p * N as f64, PHI_BINS));
    }
    e
}

#[test]
fn cosine_hemisphere_sampling_fits_cos_over_pi() {
    let Some(gpu) = common::gpu("cosine_hemisphere_sampling_fits_cos_over_pi") else {
        return;
    };
    let samples = draw(&gpu.ctx, 0, 1);
    for s in &samples {
        let len = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
        assert!(
            (len - 1.0).abs() < 1e-5 && s[2] >= 0.0,
            "bad direction {s:?}"
        );
    }
    let hist = hemisphere_histogram(&samples);
    // P(theta < t) = sin^2 t for pdf cos/pi.
    let p = chi_square_p(&hist, &hemisphere_expected(|t| t.sin().powi(2)));
    assert!(
        p > alpha(),
        "cosine sampling: p = {p:.3e} < {:.3e}",
        alpha()
    );
    // The same test rejects the uniform-hemisphere pdf (P(theta < t) = 1 - cos t): it can fail.
    let wrong = chi_square_p(&hist, &hemisphere_expected(|t| 1.0 - t.cos()));
    assert!(
        wrong < 1e-12,
        "the test cannot tell cosine from uniform sampling (p = {wrong:.3e})"
    );
}

#[test]
fn triangle_sampling_is_uniform() {
    let Some(gpu) = common::gpu("triangle_sampling_is_uniform") else {
        return;
    };
    let samples = draw(&gpu.ctx, 1, 2);
    const G: usize = 20;
    let mut hist = vec![0u64; G * G];
    for s in &samples {
        assert!(
            (s[0] + s[1] + s[2] - 1.0).abs() < 1e-5 && s.iter().take(3).all(|&b| b >= 0.0),
            "bad barycentrics {s:?}"
        );
        let i = ((s[1] as f64 * G as f64) as usize).min(G - 1);
        let j = ((s[2] as f64 * G as f64) as usize).min(G - 1);
        hist[i * G + j] += 1;
    }
    // Cells of the unit square against the triangle b1 + b2 <= 1: inside, cut in half along the
    // diagonal, or outside; uniform density 2 on the triangle.
    let cell = 1.0 / (G * G) as f64;
    let expected: Vec<f64> = (0..G * G)
        .map(|k| {
            let (i, j) = (k / G, k % G);
            let area = if i + j + 2 <= G {
                cell
            } else if i + j + 1 == G {
                cell / 2.0
            } else {
                0.0
            };
            2.0 * area * N as f64
        })
        .collect();
    let p = chi_square_p(&hist, &expected);
    assert!(
        p > alpha(),
        "triangle sampling: p = {p:.3e} < {:.3e}",
        alpha()
    );
}

#[test]
fn random_numbers_are_uniform_in_pairs() {
    let Some(gpu) = common::gpu("random_numbers_are_uniform_in_pairs") else {
        return;
    };
    let samples = draw(&gpu.ctx, 2, 3);
    const G: usize = 32;
    let mut hist = vec![0u64; G * G];
    for s in &samples {
        assert!(
            s.iter().all(|&u| (0.0..1.0).contains(&u)),
            "out of [0,1): {s:?}"
        );
        // Consecutive draws of one stream (1st, 3rd) must be independent too.
        let i = (s[0] as f64 * G as f64) as usize;
        let j = (s[2] as f64 * G as f64) as usize;
        hist[i * G + j] += 1;
    }
    let expected = vec![N as f64 / (G * G) as f64; G * G];
    let p = chi_square_p(&hist, &expected);
    assert!(p > alpha(), "rng: p = {p:.3e} < {:.3e}", alpha());
}
