//! The glass of KHR_materials_transmission (shaders_glsl/lib/bsdf_dielectric.glsl through
//! lib/bsdf.glsl), tested through the GLSL itself (shaders_glsl/tests/material_sampling_body.glsl)
//! against an f64 model written from Walter et al. 2007 in pbrt-v4's form:
//! - chi-square fits of bsdf_sample(): each sample's event (reflected or transmitted) and the
//!   microfacet normal recovered from (wo, wi) (the half vector, Walter's generalised half vector
//!   for refraction, the unfolded reflection for thin walls), against the visible-normal density
//!   times the exact Fresnel split integrated over bins; entering glass, leaving it (total
//!   internal reflection) and thin-walled, at several roughnesses and angles, 1e6 samples each,
//!   significance 0.01 with a Sidak correction; a planted sampler that refracts by 1/eta fails;
//! - per sample, that the GLSL pdf and value match the model, and that the sampler's pdf and
//!   weight are bsdf_pdf and bsdf_eval / bsdf_pdf (MIS);
//! - that the model's pdf integrates to one minus the share of failed samples over the sphere
//!   (plain quadrature in (cos theta, phi): Walter's Jacobian is not assumed);
//! - energy: a smooth dielectric reflects plus transmits exactly 1 (the 1/eta^2 of radiance
//!   undone), with the reflected share the Fresnel reflectance; rough glass and thin walls at
//!   most 1; a planted glass without the 1/eta^2 fails;
//! - reciprocity: reflection and thin walls are symmetric, refraction obeys
//!   f(wi -> wo) = eta^2 f(wo -> wi) (radiance's generalised reciprocity); the planted glass
//!   without 1/eta^2 fails it.

use crate::common;
use crate::ggx_f64;
use crate::lobe_bins;
use crate::material_sampling;

use crate::common::stats::{chi_square_p, sidak};
use ggx_f64::{add, dot, ggx_d, lambda, normalize, reflect, scale, v64, vndf, V3};
use lobe_bins::{bin_integrals, integrate, LobeMap, PHI_BINS, V_BINS};
use material_sampling::{Params, MODE_FURNACE, MODE_PAIRS, MODE_SAMPLE};
use std::f64::consts::PI;
use vkrt::shaders::{
    Shader, TESTS_GLASS_SAMPLING_NO_ETA2_COMP, TESTS_GLASS_SAMPLING_SNELL_INVERTED_COMP,
    TESTS_MATERIAL_SAMPLING_COMP,
};

const N: u32 = 1_000_000;
const VNDF_HEITZ: u32 = 0;
const VNDF_CAPS: u32 = 1;
const ALPHA_MIN: f64 = 1e-3;
pub(crate) const IOR: f32 = 1.5;
const TINT: [f32; 3] = [0.9, 0.6, 0.3];

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Side {
    /// wo in air, the far side glass: eta = 1.5.
    Entering,
    /// wo inside glass: eta = 1 / 1.5, with total internal reflection past 41.8 degrees.
    Leaving,
    /// No volume: transmission unbent, Fresnel against air.
    Thin,
}

impl Side {
    pub(crate) fn eta(self) -> f32 {
        match self {
            Side::Leaving => 1.0 / IOR,
            _ => IOR,
        }
    }
}

const ROUGHNESS: [f32; 3] = [0.3, 0.6, 1.0];
const DEGREES: [f32; 3] = [0.0, 45.0, 80.0];
const SIDES: [Side; 3] = [Side::Entering, Side::Leaving, Side::Thin];

fn params(mode: u32, wo: [f32; 3], roughness: f32, side: Side, seed: u32) -> Params {
    Params {
        wo_roughness: [wo[0], wo[1], wo[2], roughness],
        base_metallic: [TINT[0], TINT[1], TINT[2], 0.0],
        ior_eta_transmission_specular: [IOR, side.eta(), 1.0, 1.0],
        coat: [0.0; 4],
        sheen: [0.0; 4],
        anisotropy: [0.0; 4],
        diffuse_transmission: [1.0, 1.0, 1.0, 0.0],
        mode,
        variant: VNDF_HEITZ,
        thin: (side == Side::Thin) as u32,
        seed,
    }
}

fn view(degrees: f32) -> [f32; 3] {
    let t = degrees.to_radians();
    [t.sin(), 0.0, t.cos()]
}

// ---------------------------------------------------------------------------------------------
// The model, from Walter et al. 2007 and pbrt-v4's dielectric (f64)

fn unfold(w: V3) -> V3 {
    [w[0], w[1], -w[2]]
}

/// Fresnel reflectance of a dielectric for unpolarised light from the eta_i side (Born & Wolf).
pub(crate) fn fresnel(cos_i: f64, eta: f64) -> f64 {
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// Refraction of wo through m by eta = eta_t / eta_i; None on total internal reflection.
fn refract(wo: V3, m: V3, eta: f64) -> Option<V3> {
    let c = dot(wo, m);
    let sin2_t = (1.0 - c * c) / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let t = add(
        scale(wo, -1.0 / eta),
        scale(m, c / eta - (1.0 - sin2_t).sqrt()),
    );
    Some(t)
}

struct Glass {
    alpha: f64,
    eta: f64,
    thin: bool,
}

impl Glass {
    fn new(roughness: f32, side: Side) -> Glass {
        Glass {
            alpha: (roughness as f64).powi(2).max(ALPHA_MIN),
            eta: side.eta() as f64,
            thin: side == Side::Thin,
        }
    }

    /// (f |wi.z| without the tint, pdf) of the glass lobe.
    fn eval_pdf(&self, wo: V3, wi: V3) -> (f64, f64) {
        let a = self.alpha;
        let g2 = |wi: V3| 1.0 / (1.0 + lambda(wo, a) + lambda(wi, a));
        if wi[2] > 0.0 || self.thin {
            let reflected = wi[2] > 0.0;
            let wr = if reflected { wi } else { unfold(wi) };
            let h = normalize(add(wo, wr));
            if dot(wo, h) <= 0.0 || dot(wr, h) <= 0.0 {
                return (0.0, 0.0);
            }
            let f = fresnel(dot(wo, h), self.eta);
            let event = if reflected { f } else { 1.0 - f };
            let d = ggx_d(h, a);
            // f = event D G2 / (4 |wo.z| |wi.z|); pdf = event vndf(h) |dh/dwi| = event vndf / (4 wo.h)
            let value = event * d * g2(wr) / (4.0 * wo[2]);
            return (value, event * vndf(wo, h, a) / (4.0 * dot(wo, h)));
        }
        let eta = self.eta;
        let mut h = normalize(add(scale(wi, eta), wo));
        if h[2] < 0.0 {
            h = scale(h, -1.0);
        }
        let (woh, wih) = (dot(wo, h), dot(wi, h));
        if woh <= 0.0 || wih >= 0.0 {
            return (0.0, 0.0);
        }
        let t = 1.0 - fresnel(woh, eta);
        let denom = (wih + woh / eta).powi(2);
        // Walter eq. 21 with the radiance scale 1/eta^2, times |wi.z|; eq. 17's Jacobian.
        let value = t * ggx_d(h, a) * g2(wi) * wih.abs() * woh / (wo[2] * denom) / (eta * eta);
        (value, t * vndf(wo, h, a) * wih.abs() / denom)
    }

    /// The facet normal a sample came from, and whether it was transmitted.
    fn facet(&self, wo: V3, wi: V3) -> (V3, bool) {
        if wi[2] > 0.0 {
            return (normalize(add(wo, wi)), false);
        }
        if self.thin {
            return (normalize(add(wo, unfold(wi))), true);
        }
        let h = normalize(add(scale(wi, self.eta), wo));
        (if h[2] < 0.0 { scale(h, -1.0) } else { h }, true)
    }

    /// The density, over facet normals, of (reflected, transmitted) samples that are valid.
    fn facet_density(&self, wo: V3, m: V3) -> (f64, f64) {
        let c = dot(wo, m);
        if c <= 0.0 || m[2] <= 0.0 {
            return (0.0, 0.0);
        }
        let d = vndf(wo, m, self.alpha);
        let f = fresnel(c, self.eta);
        let r = reflect(wo, m);
        let reflected = if r[2] > 0.0 { f * d } else { 0.0 };
        let transmitted = if self.thin {
            if r[2] > 0.0 {
                (1.0 - f) * d
            } else {
                0.0
            }
        } else {
            match refract(wo, m, self.eta) {
                Some(t) if t[2] < 0.0 => (1.0 - f) * d,
                _ => 0.0,
            }
        };
        (reflected, transmitted)
    }
}

fn relative_error(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-30)
}

// ---------------------------------------------------------------------------------------------
// Sampling

struct Fit {
    p: f64,
    transmitted: f64,
    failed: f64,
    worst_model_pdf: f64,
    worst_model_value: f64,
    worst_mis_pdf: f64,
    worst_mis_weight: f64,
}

fn draw(
    ctx: &std::sync::Arc<vkrt::gpu::Context>,
    shader: &Shader,
    p: &Params,
    n: u32,
) -> Vec<[f32; 4]> {
    common::compute::draw_vec4s(ctx, shader, p, n)
}

fn fit(
    ctx: &std::sync::Arc<vkrt::gpu::Context>,
    shader: &Shader,
    (roughness, degrees, side): (f32, f32, Side),
    variant: u32,
    seed: u32,
) -> Fit {
    let wo32 = view(degrees);
    let mut p = params(MODE_SAMPLE, wo32, roughness, side, seed);
    p.variant = variant;
    let records = draw(ctx, shader, &p, 3 * N);
    let wo = v64(wo32);
    let glass = Glass::new(roughness, side);
    let map = LobeMap { alpha: glass.alpha };
    let bins = V_BINS * PHI_BINS;
    let mut hist = vec![0u64; 2 * bins + 1];
    let (mut worst_model_pdf, mut worst_model_value) = (0.0f64, 0.0f64);
    let (mut worst_mis_pdf, mut worst_mis_weight) = (0.0f64, 0.0f64);
    let mut transmitted = 0u64;
    for r in records.chunks_exact(3) {
        let flag = r[0][3];
        if flag == 0.0 {
            hist[2 * bins] += 1;
            continue;
        }
        let wi = v64([r[0][0], r[0][1], r[0][2]]);
        let trans = flag == 2.0;
        assert_eq!(
            trans,
            wi[2] < 0.0,
            "{side:?}: the flag disagrees with wi {wi:?}"
        );
        let (weight, pdf) = (r[1], r[1][3] as f64);
        let (eval, pdf_eval) = (r[2], r[2][3] as f64);
        assert!(
            (dot(wi, wi).sqrt() - 1.0).abs() < 1e-5 && pdf > 0.0 && pdf.is_finite(),
            "{side:?}: bad sample wi {wi:?} pdf {pdf}"
        );
        worst_mis_pdf = worst_mis_pdf.max(relative_error(pdf, pdf_eval));
        for c in 0..3 {
            assert!(
                weight[c].is_finite() && weight[c] >= 0.0,
                "weight {weight:?}"
            );
            let want = eval[c] as f64 / pdf_eval;
            worst_mis_weight =
                worst_mis_weight.max((weight[c] as f64 - want).abs() / want.max(1e-3));
        }
        let (value, model_pdf) = glass.eval_pdf(wo, wi);
        worst_model_pdf = worst_model_pdf.max(relative_error(pdf_eval, model_pdf));
        let tint = if trans { TINT[1] as f64 } else { 1.0 };
        worst_model_value = worst_model_value.max(relative_error(eval[1] as f64, tint * value));
        let (m, t) = glass.facet(wo, wi);
        transmitted += t as u64;
        hist[t as usize * bins + map.bin(m)] += 1;
    }
    let reflected_density = |v: f64, phi: f64| {
        let (m, jac) = map.dir(v, phi);
        glass.facet_density(wo, m).0 * jac
    };
    let transmitted_density = |v: f64, phi: f64| {
        let (m, jac) = map.dir(v, phi);
        glass.facet_density(wo, m).1 * jac
    };
    let reflects = |v: f64, phi: f64| glass.facet_density(wo, map.dir(v, phi).0).0 > 0.0;
    let transmits = |v: f64, phi: f64| glass.facet_density(wo, map.dir(v, phi).0).1 > 0.0;
    let mut expected: Vec<f64> = bin_integrals(&reflected_density, &reflects)
        .into_iter()
        .chain(bin_integrals(&transmitted_density, &transmits))
        .map(|p| p * N as f64)
        .collect();
    let total: f64 = expected.iter().sum::<f64>() / N as f64;
    expected.push((N as f64 * (1.0 - total)).max(1e-3));
    Fit {
        p: chi_square_p(&hist, &expected),
        transmitted: transmitted as f64 / N as f64,
        failed: hist[2 * bins] as f64 / N as f64,
        worst_model_pdf,
        worst_model_value,
        worst_mis_pdf,
        worst_mis_weight,
    }
}

fn cases() -> Vec<(f32, f32, Side)> {
    let mut out = Vec::new();
    for &side in &SIDES {
        for &r in &ROUGHNESS {
            for &d in &DEGREES {
                out.push((r, d, side));
            }
        }
    }
    out
}

#[test]
fn glass_sampling_fits_the_walter_model() {
    let Some(gpu) = common::gpu("glass_sampling_fits_the_walter_model") else {
        return;
    };
    let cases = cases();
    let alpha = sidak(0.01, cases.len());
    let mut failures = Vec::new();
    for (k, &(roughness, degrees, side)) in cases.iter().enumerate() {
        // Both visible-normal samplers, alternately.
        let variant = if k % 2 == 0 { VNDF_HEITZ } else { VNDF_CAPS };
        let f = fit(
            &gpu.ctx,
            &TESTS_MATERIAL_SAMPLING_COMP,
            (roughness, degrees, side),
            variant,
            11 + k as u32,
        );
        println!(
            "{side:?} roughness {roughness} at {degrees} deg (VNDF {variant}): p {:.3e}, transmitted {:.4}, failed {:.4}, \
             model pdf {:.1e} value {:.1e}, MIS pdf {:.1e} weight {:.1e}",
            f.p, f.transmitted, f.failed, f.worst_model_pdf, f.worst_model_value, f.worst_mis_pdf, f.worst_mis_weight
        );
        // f32 against f64: entering glass and thin walls agree to 1e-5. Leaving glass, Walter's
        // half vector eta wi + wo (eta = 1/1.5) is short near the critical angle and f32 loses
        // digits there: 1.7e-3 seen, in the pdf and value alike (and between the sampled facet's
        // pdf and the recomputed one, which only MIS weights use).
        if f.p < alpha
            || f.worst_model_pdf > 5e-3
            || f.worst_model_value > 5e-3
            || f.worst_mis_pdf > 5e-3
            || f.worst_mis_weight > 1e-3
        {
            failures.push(format!("{side:?} roughness {roughness} at {degrees} deg"));
        }
    }
    gpu.assert_no_validation_messages();
    assert!(failures.is_empty(), "rejected: {failures:?}");
}

#[test]
fn glass_chi_square_rejects_a_sampler_with_snell_inverted() {
    let Some(gpu) = common::gpu("glass_chi_square_rejects_a_sampler_with_snell_inverted") else {
        return;
    };
    // Entering glass at 45 degrees, where a refraction by 1/eta goes elsewhere (and not TIR).
    let f = fit(
        &gpu.ctx,
        &TESTS_GLASS_SAMPLING_SNELL_INVERTED_COMP,
        (0.6, 45.0, Side::Entering),
        VNDF_HEITZ,
        5,
    );
    let alpha = sidak(0.01, cases().len());
    println!("planted: p {:.3e}", f.p);
    assert!(
        f.p < alpha,
        "the chi-square passed a sampler refracting by 1/eta (p {})",
        f.p
    );
}

#[test]
fn the_model_pdf_integrates_to_the_share_of_valid_samples() {
    // Plain quadrature over the sphere in (cos theta, phi): Walter's Jacobian is not assumed.
    // Roughness 0.6 at 45 degrees: a lobe the grid resolves; failures (reflections below the
    // surface, refractions that end above it) come from the facet measure instead.
    for side in SIDES {
        let glass = Glass::new(0.6, side);
        let wo = v64(view(45.0));
        let pdf = |z: f64, phi: f64| {
            let s = (1.0 - z * z).max(0.0).sqrt();
            glass.eval_pdf(wo, [s * phi.cos(), s * phi.sin(), z]).1
        };
        let always = |_: f64, _: f64| true;
        let (nz, np) = (400, 200);
        let mut sphere = 0.0;
        for i in 0..nz {
            for j in 0..np {
                let (z0, z1) = (
                    -1.0 + 2.0 * i as f64 / nz as f64,
                    -1.0 + 2.0 * (i + 1) as f64 / nz as f64,
                );
                let (p0, p1) = (
                    2.0 * PI * j as f64 / np as f64,
                    2.0 * PI * (j + 1) as f64 / np as f64,
                );
                sphere += integrate(&pdf, &always, (z0, z1, p0, p1), 0);
            }
        }
        let map = LobeMap { alpha: glass.alpha };
        let valid = |v: f64, phi: f64| {
            let (m, jac) = map.dir(v, phi);
            let (r, t) = glass.facet_density(wo, m);
            (r + t) * jac
        };
        let inside = |v: f64, phi: f64| valid(v, phi) > 0.0;
        let facets: f64 = bin_integrals(&valid, &inside).iter().sum();
        println!("{side:?}: pdf over the sphere {sphere:.5}, valid facets {facets:.5}");
        assert!(
            (sphere - facets).abs() < 2e-3,
            "{side:?}: the pdf integrates to {sphere} but {facets} of the samples are valid"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Energy

/// Mean weight, mean weight with radiance's 1/eta^2 undone, transmitted share, failed share.
fn furnace(
    ctx: &std::sync::Arc<vkrt::gpu::Context>,
    shader: &Shader,
    roughness: f32,
    degrees: f32,
    side: Side,
) -> [f64; 4] {
    let cells = 4096u32;
    let mut p = params(MODE_FURNACE, view(degrees), roughness, side, 3);
    p.base_metallic = [1.0, 1.0, 1.0, 0.0];
    let records = draw(ctx, shader, &p, cells);
    let mut out = [0.0; 4];
    for r in &records {
        for c in 0..4 {
            out[c] += r[c] as f64 / cells as f64;
        }
    }
    out
}

#[test]
fn a_smooth_dielectric_reflects_plus_transmits_one() {
    let Some(gpu) = common::gpu("a_smooth_dielectric_reflects_plus_transmits_one") else {
        return;
    };
    let samples = 4096.0 * 256.0;
    for side in [Side::Entering, Side::Leaving, Side::Thin] {
        for degrees in [0.0f32, 30.0, 60.0, 80.0] {
            let [_, unscaled, transmitted, failed] =
                furnace(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_COMP, 0.0, degrees, side);
            let eta = side.eta() as f64;
            let r = fresnel((degrees as f64).to_radians().cos(), eta);
            let sigma = (r * (1.0 - r) / samples).sqrt().max(1e-6);
            println!("{side:?} at {degrees}: R + T {unscaled:.6}, transmitted {transmitted:.5} (1 - F = {:.5}), failed {failed}", 1.0 - r);
            assert!(
                (unscaled - 1.0).abs() < 1e-3,
                "{side:?} at {degrees}: R + T = {unscaled}"
            );
            // A facet within 1e-3 of the normal whose f32 refraction lands on the wrong side:
            // 5 in a million at 80 degrees.
            assert!(
                failed < 1e-5,
                "{side:?} at {degrees}: {failed} of the samples failed"
            );
            assert!(
                (transmitted - (1.0 - r)).abs() < 5.0 * sigma + 1e-4,
                "{side:?} at {degrees}: transmitted {transmitted}, Fresnel says {}",
                1.0 - r
            );
        }
    }
    gpu.assert_no_validation_messages();
}

#[test]
fn rough_glass_loses_energy_but_never_gains_it() {
    let Some(gpu) = common::gpu("rough_glass_loses_energy_but_never_gains_it") else {
        return;
    };
    for side in SIDES {
        for roughness in [0.1f32, 0.3, 0.6, 1.0] {
            for degrees in [0.0f32, 45.0, 80.0, 89.0] {
                let [_, unscaled, _, failed] = furnace(
                    &gpu.ctx,
                    &TESTS_MATERIAL_SAMPLING_COMP,
                    roughness,
                    degrees,
                    side,
                );
                println!("{side:?} roughness {roughness} at {degrees}: albedo {unscaled:.5}, failed {failed:.4}");
                // 4096 x 256 samples of weights at most ~1: a standard error under 1e-3.
                assert!(
                    unscaled <= 1.0 + 3e-3,
                    "{side:?} roughness {roughness} at {degrees}: albedo {unscaled}"
                );
                // Single scattering loses what the facets send below the surface (half of it for
                // roughness 1 seen from inside), but a lobe that vanished would be seen.
                assert!(
                    unscaled > 0.3,
                    "{side:?} roughness {roughness} at {degrees}: albedo {unscaled}"
                );
            }
        }
    }
    gpu.assert_no_validation_messages();
}

#[test]
fn energy_test_rejects_glass_without_the_eta_squared() {
    let Some(gpu) = common::gpu("energy_test_rejects_glass_without_the_eta_squared") else {
        return;
    };
    let [_, unscaled, _, _] = furnace(
        &gpu.ctx,
        &TESTS_GLASS_SAMPLING_NO_ETA2_COMP,
        0.0,
        0.0,
        Side::Entering,
    );
    println!("planted: R + T {unscaled}");
    assert!(
        (unscaled - 1.0).abs() > 1e-2,
        "R + T = {unscaled} with the 1/eta^2 missing"
    );
}

// ---------------------------------------------------------------------------------------------
// Reciprocity

/// The worst relative departure from reciprocity (reflection and thin walls) and from
/// f(wi -> wo) = eta^2 f(wo -> wi) (refraction) over random pairs with a value.
fn reciprocity(
    ctx: &std::sync::Arc<vkrt::gpu::Context>,
    shader: &Shader,
    side: Side,
) -> (f64, usize) {
    let pairs = 65536u32;
    let records = draw(
        ctx,
        shader,
        &params(MODE_PAIRS, [0.0, 0.0, 1.0], 0.5, side, 9),
        4 * pairs,
    );
    let eta = side.eta() as f64;
    let (mut worst, mut checked) = (0.0f64, 0usize);
    for r in records.chunks_exact(4) {
        let (wo, wi) = (
            v64([r[0][0], r[0][1], r[0][2]]),
            v64([r[1][0], r[1][1], r[1][2]]),
        );
        let forward = r[2][1] as f64 / wi[2].abs(); // green: the tint is applied both ways
        let backward = r[3][1] as f64 / wo[2].abs();
        if forward < 1e-3 || wo[2] < 0.05 || wi[2].abs() < 0.05 {
            continue;
        }
        let want = if wi[2] < 0.0 && side != Side::Thin {
            eta * eta
        } else {
            1.0
        };
        worst = worst.max(relative_error(backward, want * forward));
        checked += 1;
    }
    (worst, checked)
}

#[test]
fn glass_is_reciprocal_up_to_eta_squared() {
    let Some(gpu) = common::gpu("glass_is_reciprocal_up_to_eta_squared") else {
        return;
    };
    for side in SIDES {
        let (worst, checked) = reciprocity(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_COMP, side);
        println!("{side:?}: worst {worst:.2e} over {checked} pairs");
        assert!(checked > 1000, "{side:?}: only {checked} pairs had a value");
        // f32: the two directions' half vectors are computed from different sums (1.8e-3 seen).
        assert!(worst < 5e-3, "{side:?}: reciprocity off by {worst}");
    }
    let (planted, _) = reciprocity(&gpu.ctx, &TESTS_GLASS_SAMPLING_NO_ETA2_COMP, Side::Entering);
    println!("planted (no 1/eta^2): worst {planted:.2e}");
    assert!(
        planted > 0.1,
        "reciprocity passed glass without 1/eta^2 (worst {planted})"
    );
    gpu.assert_no_validation_messages();
}
