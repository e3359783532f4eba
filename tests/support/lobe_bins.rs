//! Binning of directions for the chi-square fits of lobes (tests/bsdf_sampling.rs,
//! tests/glass_bsdf.rs and the layered materials' tests): a map of the hemisphere matched to a
//! GGX lobe's width, and adaptive Gauss-Legendre integrals of a density over its bins (also the
//! layered materials' directional albedos).
#![allow(dead_code)]

use std::f64::consts::PI;

type V3 = [f64; 3];

pub const V_BINS: usize = 32;
pub const PHI_BINS: usize = 32;

/// (v, phi) in [0,1) x [0, 2 pi) <-> unit vectors with z > 0, tan^2(theta) = alpha^2 (1/w^2 - 1),
/// w = 1 - v. With q = sqrt(w^2 + alpha^2 (1 - w^2)): cos = w / q, sin = alpha sqrt(1 - w^2) / q,
/// and the solid angle per unit v and phi is alpha^2 / q^3 (bounded: alpha^2 at v = 0, 1/alpha
/// at the horizon).
pub struct LobeMap {
    pub alpha: f64,
}

impl LobeMap {
    pub fn dir(&self, v: f64, phi: f64) -> (V3, f64) {
        let a = self.alpha;
        let w = 1.0 - v;
        let q = (w * w + a * a * (1.0 - w * w)).sqrt();
        let (cos, sin) = (w / q, a * (1.0 - w * w).max(0.0).sqrt() / q);
        ([sin * phi.cos(), sin * phi.sin(), cos], a * a / (q * q * q))
    }

    pub fn bin(&self, d: V3) -> usize {
        let t = (d[0] * d[0] + d[1] * d[1]) / (d[2] * d[2] * self.alpha * self.alpha);
        let v = 1.0 - 1.0 / (1.0 + t).sqrt();
        let phi = d[1].atan2(d[0]).rem_euclid(2.0 * PI);
        let i = ((v * V_BINS as f64) as usize).min(V_BINS - 1);
        let j = ((phi / (2.0 * PI) * PHI_BINS as f64) as usize).min(PHI_BINS - 1);
        i * PHI_BINS + j
    }
}

/// Integral of f over a rectangle: 3x3 Gauss-Legendre on sub-cells, a sub-cell split in four (up
/// to `depth` times) while `inside` differs among its corners and centre, because the pdfs jump to
/// zero at the horizon and a fixed rule resolves a jump poorly.
pub fn integrate(
    f: &dyn Fn(f64, f64) -> f64,
    inside: &dyn Fn(f64, f64) -> bool,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    depth: u32,
) -> f64 {
    let (xm, ym) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    if depth > 0 {
        let k = [(x0, y0), (x1, y0), (x0, y1), (x1, y1), (xm, ym)]
            .iter()
            .filter(|&&(x, y)| inside(x, y))
            .count();
        if k != 0 && k != 5 {
            return [
                (x0, xm, y0, ym),
                (xm, x1, y0, ym),
                (x0, xm, ym, y1),
                (xm, x1, ym, y1),
            ]
            .iter()
            .map(|&r| integrate(f, inside, r, depth - 1))
            .sum();
        }
    }
    const X: [f64; 3] = [-0.774_596_669_241_483_4, 0.0, 0.774_596_669_241_483_4];
    const W: [f64; 3] = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];
    let (hx, hy) = (0.5 * (x1 - x0), 0.5 * (y1 - y0));
    let mut s = 0.0;
    for (xi, wx) in X.iter().zip(W) {
        for (yi, wy) in X.iter().zip(W) {
            s += wx * wy * f(xm + hx * xi, ym + hy * yi);
        }
    }
    s * hx * hy
}

/// Integrals of a density over (v, phi) on every bin (4x4 sub-cells each).
pub fn bin_integrals(f: &dyn Fn(f64, f64) -> f64, inside: &dyn Fn(f64, f64) -> bool) -> Vec<f64> {
    let (dv, dp) = (1.0 / V_BINS as f64, 2.0 * PI / PHI_BINS as f64);
    let mut out = vec![0.0; V_BINS * PHI_BINS];
    for i in 0..V_BINS {
        for j in 0..PHI_BINS {
            let mut s = 0.0;
            for a in 0..4 {
                for b in 0..4 {
                    let v0 = (i as f64 + a as f64 / 4.0) * dv;
                    let p0 = (j as f64 + b as f64 / 4.0) * dp;
                    s += integrate(f, inside, (v0, v0 + dv / 4.0, p0, p0 + dp / 4.0), 5);
                }
            }
            out[i * PHI_BINS + j] = s;
        }
    }
    out
}

/// Expected counts of `n` samples over the bins of `density`, plus the remainder (failed or
/// outside every bin) as one more bin.
pub fn expected_counts(
    density: &dyn Fn(f64, f64) -> f64,
    inside: &dyn Fn(f64, f64) -> bool,
    n: u32,
) -> Vec<f64> {
    let n = n as f64;
    let mut expected: Vec<f64> = bin_integrals(density, inside)
        .iter()
        .map(|x| x * n)
        .collect();
    let total: f64 = expected.iter().sum::<f64>() / n;
    expected.push((n * (1.0 - total)).max(1e-3));
    expected
}

/// expected_counts for directions reflected about half vectors h = dir(v, phi) (with the solid
/// angle of h per unit v and phi): the density of h is pdf(wi) 4 (wo.h) for wi = reflect(wo, h).
pub fn reflected_counts(
    dir: &dyn Fn(f64, f64) -> (V3, f64),
    wo: V3,
    pdf: &dyn Fn(V3) -> f64,
    n: u32,
) -> Vec<f64> {
    let dot = |a: V3, b: V3| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let reflect = |h: V3| {
        let c = 2.0 * dot(wo, h);
        [c * h[0] - wo[0], c * h[1] - wo[1], c * h[2] - wo[2]]
    };
    let density = |v: f64, phi: f64| {
        let (h, jac) = dir(v, phi);
        let c = dot(wo, h);
        if c <= 0.0 {
            return 0.0;
        }
        pdf(reflect(h)) * 4.0 * c * jac
    };
    let inside = |v: f64, phi: f64| {
        let h = dir(v, phi).0;
        dot(wo, h) > 0.0 && reflect(h)[2] > 0.0
    };
    expected_counts(&density, &inside, n)
}

/// The integral over wi of `f_cos(wi, h)` (a BSDF times its cosine) for directions reflected
/// about half vectors h = dir(v, phi) that face wo and give a wi that `keep` accepts, by
/// bin_integrals: d omega_i = 4 (wo.h) d omega_h. The cut where wi leaves what `keep` accepts is
/// resolved by bin_integrals' subdivision; a map matched to the lobe resolves the lobe.
pub fn reflected_integral(
    dir: &dyn Fn(f64, f64) -> (V3, f64),
    wo: V3,
    f_cos: &dyn Fn(V3, V3) -> f64,
    keep: &dyn Fn(V3) -> bool,
) -> f64 {
    let dot = |a: V3, b: V3| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let reflect = |h: V3| {
        let c = 2.0 * dot(wo, h);
        [c * h[0] - wo[0], c * h[1] - wo[1], c * h[2] - wo[2]]
    };
    let inside = |v: f64, phi: f64| {
        let h = dir(v, phi).0;
        dot(wo, h) > 0.0 && keep(reflect(h))
    };
    let density = |v: f64, phi: f64| {
        let (h, jac) = dir(v, phi);
        let c = dot(wo, h);
        let wi = reflect(h);
        if c <= 0.0 || !keep(wi) {
            return 0.0;
        }
        f_cos(wi, h) * 4.0 * c * jac
    };
    bin_integrals(&density, &inside).iter().sum()
}
