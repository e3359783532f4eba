//! Walker's alias table, the discrete distribution the shader samples lights from, and the column
//! arithmetic it shares with GLSL. Pure numbers that know nothing of what the weights belong to;
//! its tests check the table statistically against the pmf it claims.

/// Walker's alias table (built with Vose's method): O(1) sampling of a discrete distribution with
/// two uniforms, which is what the shader does.
#[derive(Clone, Debug, PartialEq)]
pub struct AliasTable {
    /// Probability of keeping column i rather than taking its alias.
    pub prob: Vec<f32>,
    pub alias: Vec<u32>,
    /// The normalised distribution the table reproduces; the shader needs it for MIS pdfs.
    pub pmf: Vec<f32>,
}

impl AliasTable {
    /// None when there is nothing to sample: no weights, a zero total, or a weight that is negative
    /// or not finite (a corrupt scene should not turn into a silently wrong distribution).
    pub fn new(weights: &[f32]) -> Option<AliasTable> {
        if weights.is_empty() || weights.iter().any(|w| !w.is_finite() || *w < 0.0) {
            return None;
        }
        // f64 so that a million tiny weights next to a huge one still sum and scale accurately.
        let total: f64 = weights.iter().map(|&w| f64::from(w)).sum();
        if total <= 0.0 || !total.is_finite() {
            return None;
        }
        let n = weights.len();
        let mut scaled: Vec<f64> = weights
            .iter()
            .map(|&w| f64::from(w) * n as f64 / total)
            .collect();
        let mut prob = vec![0.0f32; n];
        let mut alias: Vec<u32> = (0..n as u32).collect();

        // Reversed so that low indices are paired first; only the order of the work changes.
        let mut small: Vec<usize> = (0..n).rev().filter(|&i| scaled[i] < 1.0).collect();
        let mut large: Vec<usize> = (0..n).rev().filter(|&i| scaled[i] >= 1.0).collect();
        while let (Some(&l), Some(&g)) = (small.last(), large.last()) {
            small.pop();
            large.pop();
            prob[l] = scaled[l].clamp(0.0, 1.0) as f32;
            alias[l] = g as u32;
            scaled[g] = (scaled[g] + scaled[l]) - 1.0;
            if scaled[g] < 1.0 {
                small.push(g);
            } else {
                large.push(g);
            }
        }
        // Whatever is left is 1 up to rounding. A zero weight can only be left over through
        // rounding too, and must still never be sampled: send it wholly to the heaviest entry.
        let heaviest = (0..n)
            .max_by(|&a, &b| weights[a].total_cmp(&weights[b]))
            .unwrap_or(0);
        for i in large.into_iter().chain(small) {
            if weights[i] > 0.0 {
                prob[i] = 1.0;
                alias[i] = i as u32;
            } else {
                prob[i] = 0.0;
                alias[i] = heaviest as u32;
            }
        }
        let pmf = weights
            .iter()
            .map(|&w| (f64::from(w) / total) as f32)
            .collect();
        Some(AliasTable { prob, alias, pmf })
    }

    pub fn len(&self) -> usize {
        self.prob.len()
    }

    pub fn is_empty(&self) -> bool {
        self.prob.is_empty()
    }

    /// Exactly the shader's arithmetic, so CPU statistics test what the GPU will do.
    /// `bits`: 32 random bits for the column (floor(bits x n / 2^32), as `rng_index` in GLSL, so
    /// tables of more than 2^24 entries are sampled whole); `u2` uniform in [0, 1).
    pub fn sample(&self, bits: u32, u2: f32) -> u32 {
        let i = alias_column(bits, self.prob.len());
        if u2 < self.prob[i] {
            i as u32
        } else {
            self.alias[i]
        }
    }
}

/// floor(bits x n / 2^32): a uniform column of n from 32 random bits, the GLSL `rng_index`.
pub fn alias_column(bits: u32, n: usize) -> usize {
    ((u64::from(bits) * n as u64) >> 32) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::stats::{chi_square_p, gamma_q, ln_gamma};

    /// 24-bit uniforms from a 64-bit LCG, like a shader turning random bits into a float.
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }

        fn next_bits(&mut self) -> u32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 32) as u32
        }
    }

    #[test]
    fn chi_square_helper_matches_known_values() {
        // Q(k/2, x/2) is the chi-square survival function; reference values from tables.
        assert!((gamma_q(0.5, 3.841_458_820_694_124 / 2.0) - 0.05).abs() < 1e-9);
        assert!((gamma_q(5.0, 23.209_251_158_954_356 / 2.0) - 0.01).abs() < 1e-9);
        assert!((gamma_q(50.0, 124.342 / 2.0) - 0.05).abs() < 1e-5);
        assert!((gamma_q(1.0, 2.0) - (-2.0f64).exp()).abs() < 1e-12);
        assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-12);
    }

    fn check_reconstruction(weights: &[f32]) {
        let t = AliasTable::new(weights).unwrap();
        let n = weights.len();
        let total: f64 = weights.iter().map(|&w| f64::from(w)).sum();
        let mut mass: Vec<f64> = t.prob.iter().map(|&p| f64::from(p)).collect();
        for j in 0..n {
            mass[t.alias[j] as usize] += 1.0 - f64::from(t.prob[j]);
        }
        for i in 0..n {
            let got = mass[i] / n as f64;
            assert!(
                (got - f64::from(t.pmf[i])).abs() < 1e-5,
                "entry {i}: table gives {got}, pmf {}",
                t.pmf[i]
            );
            assert!((f64::from(t.pmf[i]) - f64::from(weights[i]) / total).abs() < 1e-7);
            assert!((0.0..=1.0).contains(&t.prob[i]));
            if weights[i] == 0.0 {
                assert_eq!(t.prob[i], 0.0, "zero weight {i} must never be kept");
                assert!(
                    weights[t.alias[i] as usize] > 0.0,
                    "zero weight {i} must alias a positive one"
                );
            }
        }
    }

    #[test]
    fn alias_table_reconstructs_the_pmf() {
        check_reconstruction(&[1.0]);
        check_reconstruction(&[0.0, 3.0]);
        check_reconstruction(&[2.0; 7]);
        check_reconstruction(&[1e6, 1e-6, 0.0, 1e-3, 0.0, 1.0]);
        let mut r = Lcg(7);
        let many: Vec<f32> = (0..5000)
            .map(|i| {
                if i % 13 == 0 {
                    0.0
                } else {
                    r.next().powi(4) * 100.0
                }
            })
            .collect();
        check_reconstruction(&many);
        // Many equal tiny weights next to one huge one stress the rounding of the leftovers.
        let mut skewed = vec![1e-4f32; 10_000];
        skewed[1234] = 1e5;
        skewed[17] = 0.0;
        check_reconstruction(&skewed);
    }

    #[test]
    fn alias_table_rejects_bad_weights() {
        assert!(AliasTable::new(&[]).is_none());
        assert!(AliasTable::new(&[0.0, 0.0]).is_none());
        assert!(AliasTable::new(&[1.0, -1.0]).is_none());
        assert!(AliasTable::new(&[1.0, f32::NAN]).is_none());
        assert!(AliasTable::new(&[1.0, f32::INFINITY]).is_none());
    }

    #[test]
    fn alias_table_samples_fit_the_pmf() {
        // Zeros, a dominant entry and entries too rare for their own bin (pooled).
        let weights = [
            0.0, 1.0, 2.0, 0.0, 5.0, 1e-5, 3.5, 0.0, 10.0, 0.25, 2e-6, 0.7, 4.0, 0.0, 1.0,
        ];
        let table = AliasTable::new(&weights).unwrap();
        let samples = 1_000_000u64;
        let mut counts = vec![0u64; weights.len()];
        let mut rng = Lcg(0x9e37_79b9_7f4a_7c15);
        for _ in 0..samples {
            counts[table.sample(rng.next_bits(), rng.next()) as usize] += 1;
        }
        for (i, &w) in weights.iter().enumerate() {
            if w == 0.0 {
                assert_eq!(counts[i], 0, "zero-weight entry {i} was sampled");
            }
        }
        let expected: Vec<f64> = table
            .pmf
            .iter()
            .map(|&p| f64::from(p) * samples as f64)
            .collect();
        let p = chi_square_p(&counts, &expected);
        assert!(
            p > 0.01,
            "chi-square p-value {p}: counts {counts:?} expected {expected:?}"
        );
        // The test must also have the power to notice a wrong table: shift 1% of entry 8's mass.
        let mut wrong = expected.clone();
        wrong[8] *= 0.99;
        wrong[4] += expected[8] * 0.01;
        assert!(chi_square_p(&counts, &wrong) < 1e-6);
    }

    #[test]
    fn sample_edges() {
        let t = AliasTable::new(&[0.0, 1.0]).unwrap();
        // The largest bits still land on the last column.
        assert_eq!(t.sample(u32::MAX, 0.0), 1);
        assert_eq!(t.sample(0, 0.0), 1);
        assert_eq!(t.sample(0, 0.999_999_9), 1);
        // Every column of a table larger than 2^24 is reachable (a 24-bit float would skip odd
        // ones at 2^25 entries).
        let n = (1usize << 25) + 3;
        for column in [1usize, 7, n - 1] {
            let bits = (((column as u64) << 32).div_ceil(n as u64)) as u32;
            assert_eq!(alias_column(bits, n), column);
        }
        assert_eq!(alias_column(u32::MAX, n), n - 1);
    }
}
