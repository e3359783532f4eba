//! The distributions behind `vkrt compare`'s verdict and the suite's sampling tests: Student's t
//! (the block tests), the normal (their power), Pearson's chi-square goodness of fit (the
//! sampling tests, `common::stats` in the test binaries), and Sidak's family-wise correction.

/// Regularised upper incomplete gamma Q(a, x), Numerical Recipes style: the series for
/// x < a + 1, the continued fraction (modified Lentz) otherwise.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let ln_prefix = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * ln_prefix.exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        ln_prefix.exp() * h
    }
}

/// Lanczos approximation (g = 7, n = 9), good to about 1e-15 for positive arguments.
pub fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let s = C[0]
        + C[1..]
            .iter()
            .enumerate()
            .map(|(i, c)| c / (x + i as f64 + 1.0))
            .sum::<f64>();
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

/// Pearson's chi-square test of observed counts against expected counts. Bins expected to get
/// fewer than 5 samples are pooled into one, as in pbrt-v4 and Mitsuba 3. Returns the p-value,
/// or 0 if a sample fell where nothing was expected.
pub fn chi_square_p(observed: &[u64], expected: &[f64]) -> f64 {
    let (mut chi2, mut dof) = (0.0, 0i64);
    let (mut pooled_obs, mut pooled_exp) = (0.0, 0.0);
    for (&o, &e) in observed.iter().zip(expected) {
        if e == 0.0 {
            if o > 0 {
                return 0.0;
            }
        } else if e < 5.0 {
            pooled_obs += o as f64;
            pooled_exp += e;
        } else {
            chi2 += (o as f64 - e).powi(2) / e;
            dof += 1;
        }
    }
    if pooled_exp > 0.0 {
        chi2 += (pooled_obs - pooled_exp).powi(2) / pooled_exp;
        dof += 1;
    }
    dof -= 1;
    if dof <= 0 {
        return 1.0;
    }
    gamma_q(dof as f64 / 2.0, chi2 / 2.0)
}

/// Regularised incomplete beta I_x(a, b), by its continued fraction (Numerical Recipes' betacf,
/// modified Lentz), using the symmetry I_x(a, b) = 1 - I_{1-x}(b, a) where that converges faster.
pub fn beta_i(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - beta_i(b, a, 1.0 - x);
    }
    let tiny = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < tiny {
        d = tiny;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..10_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < tiny { tiny } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < tiny { tiny } else { c };
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < tiny { tiny } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < tiny { tiny } else { c };
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < 1e-15 {
            break;
        }
    }
    ln_front.exp() * h / a
}

/// Two-sided p-value of Student's t with `dof` degrees of freedom: P(|T| >= |t|).
pub fn student_t_two_sided_p(t: f64, dof: f64) -> f64 {
    if !t.is_finite() {
        return 0.0;
    }
    beta_i(0.5 * dof, 0.5, dof / (dof + t * t))
}

/// Welch's two-sample t-test of equal means from sample means, unbiased variances and sizes.
/// Returns the two-sided p-value (1 when both samples are constant and equal, 0 when they are
/// constant and differ).
pub fn welch_p(mean_a: f64, var_a: f64, n_a: f64, mean_b: f64, var_b: f64, n_b: f64) -> f64 {
    let (sa, sb) = (var_a / n_a, var_b / n_b);
    let se2 = sa + sb;
    if se2 <= 0.0 {
        return if mean_a == mean_b { 1.0 } else { 0.0 };
    }
    let t = (mean_a - mean_b) / se2.sqrt();
    // Welch-Satterthwaite degrees of freedom.
    let dof = se2 * se2 / (sa * sa / (n_a - 1.0) + sb * sb / (n_b - 1.0));
    student_t_two_sided_p(t, dof)
}

/// The per-test significance that keeps the family-wise false-positive rate at `alpha` over
/// `tests` independent tests (Sidak).
pub fn sidak(alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / tests.max(1) as f64)
}

/// The standard normal's cumulative distribution, from erfc = Q(1/2, x^2) (good to about 1e-15).
pub fn normal_cdf(x: f64) -> f64 {
    let tail = 0.5 * gamma_q(0.5, 0.5 * x * x);
    if x >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// Above this many degrees of freedom Student's t is taken as the normal (their critical values
/// differ by under 1e-4 at p = 1e-6; the t's continued fraction slows as the root of dof).
pub const NORMAL_DOF: f64 = 1e5;

/// Two-sided p of Student's t, or of the normal above `NORMAL_DOF` degrees of freedom.
pub fn t_or_normal_two_sided_p(t: f64, dof: f64) -> f64 {
    if !t.is_finite() {
        return 0.0;
    }
    match dof < NORMAL_DOF {
        true => student_t_two_sided_p(t, dof),
        // erfc(|t| / sqrt 2), without 1 - cdf's cancellation in the tail.
        false => gamma_q(0.5, 0.5 * t * t),
    }
}

/// The |t| whose two-sided p (`t_or_normal_two_sided_p`) with `dof` degrees of freedom is `p`,
/// by bisection. 0 < p <= 1.
pub fn student_t_critical(p: f64, dof: f64) -> f64 {
    let p_of = |t: f64| t_or_normal_two_sided_p(t, dof);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while p_of(hi) > p && hi < 1e6 {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if p_of(mid) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Standard normal draws from a seeded xorshift64* by Box-Muller: the power's simulation and the
/// tests' synthetic images, reproducible from their seeds.
pub struct Normals(u64);

impl Normals {
    pub fn new(seed: u64) -> Normals {
        Normals(seed.max(1))
    }

    /// Uniform on (0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incomplete_beta_and_student_t_match_tables() {
        // I_x(1, 1) = x; I_x(a, 1) = x^a.
        assert!((beta_i(1.0, 1.0, 0.3) - 0.3).abs() < 1e-12);
        assert!((beta_i(2.5, 1.0, 0.4) - 0.4f64.powf(2.5)).abs() < 1e-12);
        // Student t critical values: t(0.975, 10) = 2.228139, t(0.995, 3) = 5.840909,
        // t(0.9995, 30) = 3.645959 (two-sided p = 0.05, 0.01, 0.001).
        assert!((student_t_two_sided_p(2.228_139, 10.0) - 0.05).abs() < 1e-6);
        assert!((student_t_two_sided_p(5.840_909, 3.0) - 0.01).abs() < 1e-6);
        assert!((student_t_two_sided_p(3.645_959, 30.0) - 0.001).abs() < 1e-6);
        assert!((student_t_two_sided_p(0.0, 7.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn welch_test_and_sidak() {
        // Equal means: p = 1; a difference of many standard errors: p tiny.
        assert!((welch_p(1.0, 0.5, 10.0, 1.0, 0.7, 12.0) - 1.0).abs() < 1e-12);
        assert!(welch_p(0.0, 1.0, 50.0, 2.0, 1.0, 50.0) < 1e-12);
        assert_eq!(welch_p(3.0, 0.0, 4.0, 3.0, 0.0, 4.0), 1.0);
        assert_eq!(welch_p(3.0, 0.0, 4.0, 3.5, 0.0, 4.0), 0.0);
        // Normal and t quantiles: z(0.975) = 1.959964, t(0.995, 3) = 5.840909.
        assert!((normal_cdf(1.959_964) - 0.975).abs() < 1e-6);
        assert!((normal_cdf(-1.959_964) - 0.025).abs() < 1e-6);
        assert!((student_t_critical(0.05, f64::INFINITY) - 1.959_964).abs() < 1e-5);
        assert!((student_t_critical(0.01, 3.0) - 5.840_909).abs() < 1e-5);
        let a = sidak(0.01, 1000);
        assert!((1.0 - (1.0 - a).powi(1000) - 0.01).abs() < 1e-12);
    }
}
