//! Tileable blue noise for stratifying ambient-occlusion ray directions.
//!
//! Each pixel offsets its per-frame random numbers by a texel of this texture (a Cranley-Patterson
//! rotation). Every texel is still a uniform sample on (0,1), so each pixel's estimate stays
//! unbiased, but neighbouring texels are as far apart in value as possible: the error of one pixel
//! is anti-correlated with its neighbours' and the noise has almost no low-frequency energy.
//! Spatial filters (blur, A-Trous) remove high-frequency noise far better than white noise's flat
//! spectrum, so the same sample count looks cleaner after filtering.
//!
//! The texture is made with the void-and-cluster method of R. Ulichney, "The void-and-cluster
//! method for dither array generation", Proc. SPIE 1913 (1993). It is generated at load time
//! (tens of milliseconds) rather than shipped as an asset, and uses only std so build.rs may
//! `#[path]`-include it later.

use std::sync::OnceLock;

/// Side of the texture in texels; the ray-tracing passes tile it over the screen.
pub const SIZE: usize = 64;

/// Ulichney's filter width: narrower loses the isotropy of the pattern, wider lets the
/// pattern's low-frequency structure (clumps, strings) through.
const SIGMA: f64 = 1.5;

/// Fraction of ones in the initial binary pattern; Ulichney's choice (minority pixels well
/// below half so the initial relaxation has room to spread them).
const INITIAL_DENSITY_DIVISOR: usize = 10;

/// Kernel weights are fixed point so that energy updates are exact: adding then removing a dot
/// restores the field bit for bit, and ties compare equal instead of by rounding history.
const WEIGHT_SCALE: f64 = (1u64 << 20) as f64;

const SEED_R: u64 = 0x6a09_e667_f3bc_c908;
const SEED_G: u64 = 0xbb67_ae85_84ca_a73b;

/// The cached `SIZE * SIZE` blue-noise texels, row-major (row 0 at the top), two channels from
/// independent void-and-cluster arrays. Channel value `(rank + 0.5) / (SIZE * SIZE)`: uniform on
/// (0,1) with each of the `SIZE * SIZE` strata used exactly once.
pub fn texture() -> &'static [[f32; 2]] {
    static TEXTURE: OnceLock<Vec<[f32; 2]>> = OnceLock::new();
    TEXTURE.get_or_init(|| {
        let r = void_and_cluster(SIZE, SEED_R);
        let g = void_and_cluster(SIZE, SEED_G);
        let n = (SIZE * SIZE) as f32;
        r.iter()
            .zip(&g)
            .map(|(&r, &g)| [(r as f32 + 0.5) / n, (g as f32 + 0.5) / n])
            .collect()
    })
}

/// `texture()` as `SIZE * SIZE * 4` floats (r, g, 0, 1), rows top to bottom, ready to upload to an
/// `R32G32B32A32_SFLOAT` image (three-channel float formats are rarely sampleable).
pub fn texture_rgba32f() -> Vec<f32> {
    texture()
        .iter()
        .flat_map(|&[r, g]| [r, g, 0.0, 1.0])
        .collect()
}

/// A `size * size` void-and-cluster dither array: ranks in row-major order, a permutation of
/// `0..size * size`. Thresholding at any rank k (ranks < k) gives k dots as evenly spread as the
/// method can make them, on a torus, so the array tiles seamlessly.
pub fn void_and_cluster(size: usize, seed: u64) -> Vec<u16> {
    assert!(size > 0, "void_and_cluster: size must be positive");
    let n = size * size;
    assert!(
        n <= u16::MAX as usize + 1,
        "void_and_cluster: {size}x{size} has more ranks than u16 holds"
    );

    let prototype = initial_pattern(size, seed);
    let ones = prototype.iter().filter(|&&b| b).count();
    let mut rank = vec![0u16; n];

    // Phase 1: strip the prototype's dots tightest-cluster first, so the lowest ranks are the
    // dots that survive longest: the sparsest thresholds stay the most evenly spread.
    let mut field = Field::new(size, &prototype);
    for r in (0..ones).rev() {
        let p = field.tightest_cluster();
        field.remove(p);
        rank[p] = r as u16;
    }

    // Phases 2 and 3: fill the largest void one at a time. Ulichney switches at half density to
    // "tightest cluster of zeros" so that the majority pixels are handled as the minority; with a
    // toroidal kernel the energy of zeros is the kernel's total minus the energy of ones, so that
    // cluster is exactly this void and one loop serves both phases.
    let mut field = Field::new(size, &prototype);
    for r in ones..n {
        let p = field.largest_void();
        field.add(p);
        rank[p] = r as u16;
    }
    rank
}

/// Initial binary pattern: random dots, then relaxed by moving the tightest cluster's dot to the
/// largest void until that move would put it back where it came from.
fn initial_pattern(size: usize, seed: u64) -> Vec<bool> {
    let n = size * size;
    let ones = (n / INITIAL_DENSITY_DIVISOR).clamp(1, n);
    let mut rng = SplitMix64(seed);
    let order = shuffled(n, &mut rng);
    let mut pattern = vec![false; n];
    for &p in &order[..ones] {
        pattern[p] = true;
    }

    let mut field = Field::new(size, &pattern);
    // Convergence is the usual outcome (each move lowers the pattern's total energy unless ties
    // cycle); the cap only guarantees termination, and any pattern is still a valid start.
    for _ in 0..(n * 4).max(16) {
        let cluster = field.tightest_cluster();
        field.remove(cluster);
        let void = field.largest_void();
        field.add(void);
        if void == cluster {
            break;
        }
    }
    field.dots
}

/// A binary pattern with its Gaussian energy, kept up to date incrementally: each add or remove
/// touches only the truncated kernel's (2r+1)^2 texels instead of recomputing the whole field.
struct Field {
    size: usize,
    radius: usize,
    /// Row-major (2r+1)^2 weights for offsets -r..=r in y then x.
    kernel: Vec<u32>,
    energy: Vec<u32>,
    dots: Vec<bool>,
}

impl Field {
    fn new(size: usize, dots: &[bool]) -> Self {
        // Beyond 3 sigma the weights are below 1% of the centre. The radius stays below size/2
        // so that no two kernel offsets wrap onto the same texel (which would double-count it).
        let radius = ((3.0 * SIGMA).ceil() as usize).min((size - 1) / 2);
        let side = 2 * radius + 1;
        let mut kernel = Vec::with_capacity(side * side);
        for dy in -(radius as i64)..=radius as i64 {
            for dx in -(radius as i64)..=radius as i64 {
                let d2 = (dx * dx + dy * dy) as f64;
                let w = (-d2 / (2.0 * SIGMA * SIGMA)).exp();
                kernel.push((w * WEIGHT_SCALE).round() as u32);
            }
        }
        let mut field = Self {
            size,
            radius,
            kernel,
            energy: vec![0; size * size],
            dots: vec![false; size * size],
        };
        for (p, _) in dots.iter().enumerate().filter(|(_, &b)| b) {
            field.add(p);
        }
        field
    }

    fn splat(&mut self, p: usize, add: bool) {
        let size = self.size;
        let (px, py) = (p % size, p / size);
        let side = 2 * self.radius + 1;
        for ky in 0..side {
            // Adding size before subtracting the radius keeps the wrap in unsigned arithmetic.
            let y = (py + size + ky - self.radius) % size;
            for kx in 0..side {
                let x = (px + size + kx - self.radius) % size;
                let w = self.kernel[ky * side + kx];
                let e = &mut self.energy[y * size + x];
                *e = if add { *e + w } else { *e - w };
            }
        }
    }

    fn add(&mut self, p: usize) {
        debug_assert!(!self.dots[p]);
        self.dots[p] = true;
        self.splat(p, true);
    }

    fn remove(&mut self, p: usize) {
        debug_assert!(self.dots[p]);
        self.dots[p] = false;
        self.splat(p, false);
    }

    /// The dot with the highest energy; ties go to the lowest index so the result depends only
    /// on the seed.
    fn tightest_cluster(&self) -> usize {
        let mut best = None;
        for (p, (&e, &dot)) in self.energy.iter().zip(&self.dots).enumerate() {
            if dot && best.is_none_or(|(_, be)| e > be) {
                best = Some((p, e));
            }
        }
        best.expect("tightest_cluster: no dots").0
    }

    /// The empty texel with the lowest energy; ties go to the lowest index.
    fn largest_void(&self) -> usize {
        let mut best = None;
        for (p, (&e, &dot)) in self.energy.iter().zip(&self.dots).enumerate() {
            if !dot && best.is_none_or(|(_, be)| e < be) {
                best = Some((p, e));
            }
        }
        best.expect("largest_void: no empty texels").0
    }
}

/// Sebastiano Vigna's splitmix64: tiny, well mixed even from adjacent seeds, and std-only.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n by Lemire's multiply-shift; the bias (n / 2^64) is far below anything a
    /// few thousand draws can see.
    fn below(&mut self, n: usize) -> usize {
        ((self.next() as u128 * n as u128) >> 64) as usize
    }
}

/// Fisher-Yates shuffle of 0..n.
fn shuffled(n: usize, rng: &mut SplitMix64) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.below(i + 1);
        v.swap(i, j);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: usize = SIZE * SIZE;

    fn assert_permutation(ranks: &[u16], n: usize) {
        assert_eq!(ranks.len(), n);
        let mut seen = vec![false; n];
        for &r in ranks {
            let r = r as usize;
            assert!(r < n, "rank {r} out of range 0..{n}");
            assert!(!seen[r], "rank {r} appears twice");
            seen[r] = true;
        }
    }

    /// White noise with the same rank structure: a seeded shuffle, so the baselines below are
    /// measured rather than assumed.
    fn white_ranks(size: usize, seed: u64) -> Vec<u16> {
        let order = shuffled(size * size, &mut SplitMix64(seed));
        let mut ranks = vec![0u16; size * size];
        for (r, &p) in order.iter().enumerate() {
            ranks[p] = r as u16;
        }
        ranks
    }

    fn dots(ranks: &[u16], keep: impl Fn(usize) -> bool) -> Vec<(i64, i64)> {
        ranks
            .iter()
            .enumerate()
            .filter(|(_, &r)| keep(r as usize))
            .map(|(p, _)| ((p % SIZE) as i64, (p / SIZE) as i64))
            .collect()
    }

    /// (minimum, mean) over dots of the toroidal distance to the nearest other dot.
    fn nearest_neighbour(dots: &[(i64, i64)]) -> (f64, f64) {
        let s = SIZE as i64;
        let wrap = |d: i64| {
            let d = d.rem_euclid(s);
            d.min(s - d)
        };
        let mut min = f64::INFINITY;
        let mut sum = 0.0;
        for (i, &(x0, y0)) in dots.iter().enumerate() {
            let mut nearest = i64::MAX;
            for (j, &(x1, y1)) in dots.iter().enumerate() {
                if i != j {
                    let (dx, dy) = (wrap(x1 - x0), wrap(y1 - y0));
                    nearest = nearest.min(dx * dx + dy * dy);
                }
            }
            let d = (nearest as f64).sqrt();
            min = min.min(d);
            sum += d;
        }
        (min, sum / dots.len() as f64)
    }

    /// Variance of the 4x4 block means of rank / N: the energy of the lowest frequencies, which
    /// blue noise should almost lack.
    fn block_variance(ranks: &[u16]) -> f64 {
        const B: usize = 4;
        let blocks = SIZE / B;
        let means: Vec<f64> = (0..blocks * blocks)
            .map(|b| {
                let (bx, by) = (b % blocks, b / blocks);
                let mut sum = 0.0;
                for y in by * B..(by + 1) * B {
                    for x in bx * B..(bx + 1) * B {
                        sum += ranks[y * SIZE + x] as f64 / N as f64;
                    }
                }
                sum / (B * B) as f64
            })
            .collect();
        let mean = means.iter().sum::<f64>() / means.len() as f64;
        means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / means.len() as f64
    }

    #[test]
    fn ranks_are_a_permutation() {
        for size in [1, 2, 5, 16, 64] {
            assert_permutation(&void_and_cluster(size, 7), size * size);
        }
    }

    #[test]
    fn deterministic_per_seed() {
        assert_eq!(void_and_cluster(16, 3), void_and_cluster(16, 3));
        assert_ne!(void_and_cluster(16, 3), void_and_cluster(16, 4));
        assert_eq!(
            void_and_cluster(SIZE, SEED_R),
            void_and_cluster(SIZE, SEED_R)
        );
    }

    /// At 10% density (the prototype, ranked in phase 1) and at 90% seen from the empty side
    /// (the last ranks, placed in phase 3), the shipped textures' dots keep a minimum spacing of
    /// 2 and are much further from their nearest neighbour than random dots.
    ///
    /// Measured over 32 seeds, blue noise's mean nearest-neighbour distance is 1.49-1.54x white
    /// noise's, so the bound is 1.4x of a baseline averaged over several shuffles: random dots
    /// (1.0x, spread about 0.04) cannot reach it, and a change of seed cannot trip it. The
    /// spacing of 2 holds for the shipped seeds; about a third of other seeds leave one diagonal
    /// pair (1.41) at 10%, which the Gaussian energy tolerates in exchange for fewer moderate
    /// neighbours elsewhere.
    #[test]
    fn thresholds_are_evenly_spread() {
        let k = N / 10;
        let white_mean = (0..8)
            .map(|s| nearest_neighbour(&dots(&white_ranks(SIZE, 99 + s), |r| r < k)).1)
            .sum::<f64>()
            / 8.0;
        let white_min = nearest_neighbour(&dots(&white_ranks(SIZE, 99), |r| r < k)).0;
        for seed in [SEED_R, SEED_G] {
            let blue = void_and_cluster(SIZE, seed);
            for (name, low) in [("ranks < 10%", true), ("ranks >= 90%", false)] {
                let (min, mean) =
                    nearest_neighbour(&dots(&blue, |r| if low { r < k } else { r >= N - k }));
                println!(
                    "seed {seed:#x} {name}: min NN distance {min:.3}, mean NN {mean:.3}; \
                     white noise min {white_min:.3}, mean {white_mean:.3} (ratio {:.3})",
                    mean / white_mean
                );
                assert!(
                    min >= 2.0,
                    "seed {seed:#x} {name}: min NN distance {min:.3} < 2 \
                     (white noise: {white_min:.3})"
                );
                assert!(
                    mean >= 1.4 * white_mean,
                    "seed {seed:#x} {name}: mean NN distance {mean:.3} < 1.4 x white noise's \
                     {white_mean:.3} (ratio {:.3})",
                    mean / white_mean
                );
            }
        }
    }

    /// Measured over 32 seeds the ratio is 0.13-0.21; white noise is about 1 by construction.
    #[test]
    fn low_frequencies_are_suppressed() {
        let expected_white = (1.0 / 12.0) / 16.0;
        let white = block_variance(&white_ranks(SIZE, 99));
        // Guards the baseline itself: a broken shuffle would make the comparison meaningless.
        assert!(
            (white / expected_white - 1.0).abs() < 0.3,
            "white baseline {white:.3e} far from its expectation {expected_white:.3e}"
        );
        for seed in [SEED_R, SEED_G] {
            let blue = block_variance(&void_and_cluster(SIZE, seed));
            println!(
                "seed {seed:#x} 4x4 block-mean variance: blue {blue:.3e}, white {white:.3e} \
                 (expected {expected_white:.3e}), blue / expected white {:.4}",
                blue / expected_white
            );
            assert!(
                blue < 0.25 * expected_white,
                "seed {seed:#x} block variance {blue:.3e} not below 0.25 x white's \
                 {expected_white:.3e} (ratio {:.4})",
                blue / expected_white
            );
        }
    }

    #[test]
    fn texture_channels_are_uniform_strata_and_uncorrelated() {
        let t = texture();
        assert_eq!(t.len(), N);
        for c in 0..2 {
            let ranks: Vec<u16> = t
                .iter()
                .map(|texel| {
                    let v = texel[c];
                    assert!(v > 0.0 && v < 1.0, "channel {c} value {v} outside (0,1)");
                    (v * N as f32 - 0.5).round() as u16
                })
                .collect();
            assert_permutation(&ranks, N);
        }
        let mean = |c: usize| t.iter().map(|v| v[c] as f64).sum::<f64>() / N as f64;
        let (mr, mg) = (mean(0), mean(1));
        let (mut cov, mut vr, mut vg) = (0.0, 0.0, 0.0);
        for v in t {
            let (r, g) = (v[0] as f64 - mr, v[1] as f64 - mg);
            cov += r * g;
            vr += r * r;
            vg += g * g;
        }
        let pearson = cov / (vr * vg).sqrt();
        println!("channel correlation: Pearson r = {pearson:.4}");
        assert!(
            pearson.abs() < 0.1,
            "channels correlated: Pearson r = {pearson:.4}"
        );
    }

    #[test]
    fn rgba32f_layout() {
        let t = texture();
        let rgba = texture_rgba32f();
        assert_eq!(rgba.len(), N * 4);
        for (i, texel) in t.iter().enumerate() {
            assert_eq!(rgba[i * 4..i * 4 + 4], [texel[0], texel[1], 0.0, 1.0]);
        }
    }
}
