//! The GGX microfacet model in f64 for the sampling and furnace tests (tests/glass_bsdf.rs and
//! the clearcoat, sheen and anisotropy tests), written from Walter et al. 2007 and Heitz
//! 2014/2018.
#![allow(dead_code)]

use std::f64::consts::PI;

pub type V3 = [f64; 3];

pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn normalize(a: V3) -> V3 {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

pub fn v64(a: [f32; 3]) -> V3 {
    [a[0] as f64, a[1] as f64, a[2] as f64]
}

pub fn lambda(v: V3, a: f64) -> f64 {
    let t2 = (v[0] * v[0] + v[1] * v[1]) / (v[2] * v[2]);
    0.5 * ((1.0 + a * a * t2).sqrt() - 1.0)
}

pub fn ggx_d(m: V3, a: f64) -> f64 {
    if m[2] <= 0.0 {
        return 0.0;
    }
    let c2 = m[2] * m[2];
    let t2 = (1.0 - c2) / c2;
    1.0 / (PI * a * a * c2 * c2 * (1.0 + t2 / (a * a)).powi(2))
}

pub fn vndf(wo: V3, m: V3, a: f64) -> f64 {
    dot(wo, m).max(0.0) * ggx_d(m, a) / (wo[2] * (1.0 + lambda(wo, a)))
}

/// Smith's masking for one direction above the surface.
pub fn g1(v: V3, a: f64) -> f64 {
    if v[2] <= 0.0 {
        return 0.0;
    }
    1.0 / (1.0 + lambda(v, a))
}

/// Smith's height-correlated masking-shadowing, 1 / (1 + Lambda(wo) + Lambda(wi)).
pub fn g2(wo: V3, wi: V3, a: f64) -> f64 {
    if wo[2] <= 0.0 || wi[2] <= 0.0 {
        return 0.0;
    }
    1.0 / (1.0 + lambda(wo, a) + lambda(wi, a))
}

pub fn reflect(wo: V3, m: V3) -> V3 {
    add(scale(m, 2.0 * dot(wo, m)), scale(wo, -1.0))
}
