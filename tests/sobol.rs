//! The sampler's Sobol points (shaders_glsl/lib/sobol.glsl), drawn on the device:
//! - they match the sobol_burley crate (0.5) bit for bit, including the reseeded blocks past 2^16;
//! - the first two dimensions form a (0,2)-net at every power-of-two prefix (white noise does not);
//! - each dimension pair is uniform (chi-square) across pixels, and pixels are uncorrelated;
//! - 4D sets are independent across pixels (chi-square of a joint histogram, correlation) and
//!   uncorrelated within one pixel; a planted shared scramble seed (tests/sobol_shared_seed.comp)
//!   fails every one of these.
//!
//! Significance 0.01 with a Sidak correction over the statistical cases of this file.

use crate::common;

use crate::common::stats::{chi_square_p, sidak};
use std::sync::Arc;
use vkrt::gpu::Context;
use vkrt::shaders::{Shader, TESTS_SOBOL_COMP, TESTS_SOBOL_SHARED_SEED_COMP};

/// Statistical cases in this file that must pass (the Sidak correction).
const CASES: usize = 7;

#[derive(Clone, Copy)]
#[repr(u32)]
enum Mode {
    Indices = 0,
    Pixels = 1,
    /// Two sets of one sample, one point per pixel.
    SetsAcrossPixels = 2,
    /// Two sets of one pixel, one point per sample.
    SetsOfOnePixel = 3,
}

fn draw(
    ctx: &Arc<Context>,
    shader: &Shader,
    mode: Mode,
    first: u32,
    count: u32,
    seed: u32,
    set: u32,
) -> Vec<[f32; 4]> {
    let params = [mode as u32, first, count, seed, set];
    common::compute::draw_vec4s(ctx, shader, &params, count)
}

#[test]
fn the_glsl_matches_sobol_burley_bit_for_bit() {
    let Some(gpu) = common::gpu("the_glsl_matches_sobol_burley_bit_for_bit") else {
        return;
    };
    let mut seeds = vec![0u32, 1, 2, 3, 0xdead_beef, u32::MAX];
    let mut x = 0x1234_5678u32;
    for _ in 0..26 {
        x = sobol_burley::parts::hash(x);
        seeds.push(x);
    }
    let mut compared = 0usize;
    for &seed in &seeds {
        // The start, the end of the crate's 2^16 range and across it: past 2^16 each block of
        // 2^16 is the crate's sequence under a reseed.
        for first in [0u32, 65536 - 2048, 65536, 3 * 65536 + 5] {
            let points = draw(
                &gpu.ctx,
                &TESTS_SOBOL_COMP,
                Mode::Indices,
                first,
                4096,
                seed,
                0,
            );
            for (k, p) in points.iter().enumerate() {
                let index = first + k as u32;
                let block = index >> 16;
                let block_seed = match block {
                    0 => seed,
                    b => sobol_burley::parts::hash(seed ^ b.wrapping_mul(0x9e37_79b9)),
                };
                let want = sobol_burley::sample_4d(index & 0xffff, 0, block_seed);
                let got = p.map(f32::to_bits);
                assert_eq!(
                    got,
                    want.map(f32::to_bits),
                    "index {index}, seed {seed:#x}: GLSL {p:?}, crate {want:?}"
                );
                compared += 1;
            }
        }
    }
    println!("{compared} 4D points identical to sobol_burley::sample_4d");
    gpu.assert_no_validation_messages();
}

/// Whether `points` (first two coordinates) have exactly one point in every elementary interval
/// of area 1/n, n = points.len() = 2^m: every split of m bits between x and y.
fn is_0_2_net(points: &[[f32; 2]]) -> bool {
    let n = points.len();
    let m = n.trailing_zeros();
    assert_eq!(n, 1 << m);
    (0..=m).all(|a| {
        let b = m - a;
        let mut seen = vec![false; n];
        points.iter().all(|p| {
            let i = ((p[0] as f64) * (1u64 << a) as f64) as usize;
            let j = ((p[1] as f64) * (1u64 << b) as f64) as usize;
            let cell = (i << b) | j;
            !std::mem::replace(&mut seen[cell], true)
        })
    })
}

#[test]
fn the_first_two_dimensions_form_a_0_2_net_at_power_of_two_prefixes() {
    let Some(gpu) = common::gpu("the_first_two_dimensions_form_a_0_2_net_at_power_of_two_prefixes")
    else {
        return;
    };
    for seed in [0u32, 7, 0xabcd_ef01] {
        let points = draw(
            &gpu.ctx,
            &TESTS_SOBOL_COMP,
            Mode::Indices,
            0,
            1 << 14,
            seed,
            0,
        );
        let xy: Vec<[f32; 2]> = points.iter().map(|p| [p[0], p[1]]).collect();
        for m in 0..=14 {
            assert!(
                is_0_2_net(&xy[..1 << m]),
                "seed {seed:#x}: the first 2^{m} points are not a (0,2)-net"
            );
        }
    }
    // The check can fail: white noise (a 64-bit LCG) is no net from 16 points on.
    let mut state = 0x853c_49e6_748f_ea9bu64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let noise: Vec<[f32; 2]> = (0..16).map(|_| [next(), next()]).collect();
    assert!(!is_0_2_net(&noise), "white noise passed the net check");
    gpu.assert_no_validation_messages();
}

const BINS: usize = 16;

/// Chi-square p of the joint histogram of coordinates `a` and `b` against uniform.
fn pair_p(points: &[[f32; 4]], a: usize, b: usize) -> f64 {
    let mut hist = vec![0u64; BINS * BINS];
    for p in points {
        let i = ((p[a] * BINS as f32) as usize).min(BINS - 1);
        let j = ((p[b] * BINS as f32) as usize).min(BINS - 1);
        hist[i * BINS + j] += 1;
    }
    let expected = vec![points.len() as f64 / (BINS * BINS) as f64; BINS * BINS];
    chi_square_p(&hist, &expected)
}

/// Pearson correlation of coordinate `a` of consecutive points with coordinate `b` of the
/// point `lag` later (lag 0: of the same point).
fn correlation(points: &[[f32; 4]], a: usize, b: usize, lag: usize) -> f64 {
    let n = points.len() - lag;
    let xs: Vec<f64> = points[..n].iter().map(|p| p[a] as f64).collect();
    let ys: Vec<f64> = points[lag..].iter().map(|p| p[b] as f64).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (mx, my) = (mean(&xs), mean(&ys));
    let cov: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let vx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let vy: f64 = ys.iter().map(|y| (y - my).powi(2)).sum();
    cov / (vx * vy).sqrt()
}

#[test]
fn every_dimension_pair_is_uniform_across_pixels_and_pixels_are_uncorrelated() {
    let Some(gpu) =
        common::gpu("every_dimension_pair_is_uniform_across_pixels_and_pixels_are_uncorrelated")
    else {
        return;
    };
    let alpha = sidak(0.01, CASES);
    // Sample 5 of set 3, one per pixel, over 2^16 pixels.
    let n = 1u32 << 16;
    let points = draw(&gpu.ctx, &TESTS_SOBOL_COMP, Mode::Pixels, 5, n, 11, 3);
    for (a, b) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
        let p = pair_p(&points, a, b);
        println!("pixels: dimensions ({a}, {b}) chi-square p = {p:.4}");
        assert!(
            p > alpha,
            "dimensions ({a}, {b}) are not uniform across pixels: p = {p}"
        );
    }
    // Neighbouring pixels (lag 1) and pixels a row apart (lag 256) share nothing.
    let bound = 5.0 / (n as f64).sqrt();
    for lag in [1, 256] {
        let r = correlation(&points, 0, 0, lag);
        assert!(r.abs() < bound, "pixels {lag} apart correlate: r = {r}");
    }
    gpu.assert_no_validation_messages();
}

/// Across pixels, two 4D sets of one sample are independent (a joint chi-square of set 2's x and
/// set 3's x, and their correlation); within one pixel, over samples, they are uncorrelated. One
/// pixel's joint histogram is not a chi-square case: with both marginals stratified its counts
/// are not multinomial (the crate itself gives a spread of values there). A planted shared
/// scramble seed (the two sets the same points) fails every check.
#[test]
fn dimension_sets_are_independent_and_a_shared_scramble_seed_is_caught() {
    let Some(gpu) =
        common::gpu("dimension_sets_are_independent_and_a_shared_scramble_seed_is_caught")
    else {
        return;
    };
    let alpha = sidak(0.01, CASES);
    let n = 1u32 << 16;
    let check = |shader: &Shader| {
        let across = draw(&gpu.ctx, shader, Mode::SetsAcrossPixels, 9, n, 5, 2);
        let within = draw(&gpu.ctx, shader, Mode::SetsOfOnePixel, 0, n, 5, 2);
        (
            pair_p(&across, 0, 2),
            correlation(&across, 0, 2, 0),
            correlation(&within, 0, 2, 0),
        )
    };
    let bound = 5.0 / (n as f64).sqrt();
    let (p, r_across, r_within) = check(&TESTS_SOBOL_COMP);
    println!("sets: chi-square p = {p:.4}, r across pixels {r_across:.5}, within {r_within:.5}");
    assert!(
        p > alpha,
        "4D sets 2 and 3 are not independent across pixels: p = {p}"
    );
    assert!(
        r_across.abs() < bound && r_within.abs() < bound,
        "4D sets 2 and 3 correlate"
    );
    let (p, r_across, r_within) = check(&TESTS_SOBOL_SHARED_SEED_COMP);
    println!("planted shared seed: p = {p:.3e}, r across {r_across:.5}, within {r_within:.5}");
    assert!(
        p < alpha && r_across > 0.5 && r_within > 0.5,
        "a shared scramble seed went unnoticed: p = {p}, r = {r_across}, {r_within}"
    );
    gpu.assert_no_validation_messages();
}
