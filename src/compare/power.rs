//! The power of the verdict's family of tests: the smallest uniform relative bias b (the test
//! image (1 + b) times the truth) that it catches with probability `POWER`.
//!
//! The tests are not independent: the whole image's test is the pixel-weighted sum of its
//! blocks', and a block's three channels share their paths' noise. A product of the tests'
//! miss probabilities would overstate the power (by a third of the bias where the channels move
//! together), so the family is simulated. Each draw takes every block's noise as a correlated
//! normal 3-vector (the channels' correlation estimated from the images, `channel_correlation`),
//! sums the whole image's from the blocks' exactly, and finds the smallest b at which some test
//! rejects: a test of shift delta = b |mean_r| / se and noise e rejects once
//! b > (c - e) |mean_r|^-1 se, or at once if |e| > c. The detectable bias is the draws'
//! `POWER` quantile. The draws are seeded, so a comparison's number is reproducible.

use std::collections::HashMap;

use super::stats::{student_t_critical, Normals};
use super::verdict::{BlockTest, POWER};

/// Draws: enough for the 95% quantile to within about 0.5% of itself, fewer on huge images.
fn draws(tests: usize) -> usize {
    (2e7 / tests.max(1) as f64).clamp(400.0, 4000.0) as usize
}

/// Critical |t| per test at `level`, cached on the log of the dof in 1% steps (a block's dof
/// differ little, and the critical value moves by far less than 1% between them).
pub(super) fn criticals(tests: &[BlockTest], level: f64) -> Vec<f64> {
    let mut cache: HashMap<i64, f64> = HashMap::new();
    (tests.iter())
        .map(|t| {
            let dof = t.dof.max(1.0);
            let key = match dof.is_finite() {
                true => (dof.ln() * 100.0).round() as i64,
                false => i64::MAX,
            };
            *cache
                .entry(key)
                .or_insert_with(|| student_t_critical(level, dof))
        })
        .collect()
}

/// The lower-triangular Cholesky factor of a correlation matrix, nudged towards the identity so
/// that an estimate at the edge of positive definiteness (channels that move as one) factors.
fn cholesky(r: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut a = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            a[i][j] = 0.999 * r[i][j] + if i == j { 0.001 } else { 0.0 };
        }
    }
    let mut l = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            l[i][j] = match i == j {
                true => (a[i][i] - s).max(1e-12).sqrt(),
                false => (a[i][j] - s) / l[j][j],
            };
        }
    }
    l
}

/// The smallest uniform relative bias caught with probability `POWER` by `tests` (regions in
/// channel triples, the whole image's last) at per-test `level`; None beyond 1000x.
pub fn detectable_bias(
    tests: &[BlockTest],
    level: f64,
    correlation: &[[f64; 3]; 3],
) -> Option<f64> {
    let (blocks, whole) = tests.split_last_chunk::<3>()?;
    let crit = criticals(tests, level);
    let l = cholesky(correlation);
    // The bias each unit of noise is worth, and the whole image's weight on each block's noise:
    // z_whole = sum_k a_k z_k with a_k = m_k se_k / (M se_whole).
    let scale = |t: &BlockTest| match t.mean_reference == 0.0 {
        true => f64::INFINITY,
        false => t.se / t.mean_reference.abs(),
    };
    let weight: Vec<f64> = (blocks.iter().enumerate())
        .map(|(i, t)| {
            let w = &whole[i % 3];
            match w.se > 0.0 {
                true => t.pixels as f64 * t.se / (w.pixels as f64 * w.se),
                false => 0.0,
            }
        })
        .collect();
    // The smallest b at which a test of noise e, critical value c and scale s rejects.
    let first = |e: f64, c: f64, s: f64| -> f64 {
        match e.abs() > c {
            true => 0.0,
            false => (c - e) * s,
        }
    };
    let mut normals = Normals::new(0x5eed_b1a5);
    let n = draws(tests.len());
    let mut found = Vec::with_capacity(n);
    for _ in 0..n {
        let (mut best, mut sum) = (f64::INFINITY, [0.0f64; 3]);
        for (k, region) in blocks.chunks_exact(3).enumerate() {
            let u = [normals.next(), normals.next(), normals.next()];
            for (c, t) in region.iter().enumerate() {
                let e: f64 = (0..=c).map(|j| l[c][j] * u[j]).sum();
                sum[c] += weight[3 * k + c] * e;
                best = best.min(first(e, crit[3 * k + c], scale(t)));
            }
        }
        for (c, t) in whole.iter().enumerate() {
            best = best.min(first(sum[c], crit[blocks.len() + c], scale(t)));
        }
        found.push(best);
    }
    found.sort_by(f64::total_cmp);
    let b = found[((POWER * n as f64).ceil() as usize).clamp(1, n) - 1];
    (b <= 1e3).then_some(b)
}
