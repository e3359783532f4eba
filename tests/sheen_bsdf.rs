//! KHR_materials_sheen (lib/bsdf_sheen.glsl's Charlie lobe, layered in lib/bsdf.glsl) through
//! the GLSL itself (shaders_glsl/tests/material_sampling_body.glsl), against an f64 model
//! written here from Estevez and Kulla 2017 and the glTF extension:
//! - the sheen albedo bound that scales the layers below is at or above the lobe's directional
//!   albedo, by f64 quadrature on a grid of roughnesses and angles that is not the fit's, and at
//!   most 0.08 above it; the lobe's own albedo stays below 1 there, where Estevez and Kulla's
//!   fitted Lambda alone exceeds 1 (a planted shader with the fit alone fails the furnace);
//! - chi-square fits of bsdf_sample() with a sheen (alone, over a dielectric, over a metal)
//!   against the mixture pdf in f64, 1e6 samples, 0.01 with a Sidak correction; a planted
//!   sampler that draws a cosine lobe for the uniform one it claims is rejected;
//! - per sample, the GLSL's lobe matches the model, and bsdf_sample's pdf and weight are
//!   bsdf_pdf and bsdf_eval / bsdf_pdf (MIS);
//! - white furnaces over sheen roughnesses, bases and angles, each within z se + 5e-4 of the
//!   layered albedo in f64 (the Charlie lobe by quadrature over the glTF base of
//!   tests/support/material_f64.rs, scaled by the shader's bound), z Sidak's at 0.01 over the
//!   cases: from above and from below; a planted sheen that attenuates the layers below twice
//!   fails from below, one without albedo scaling and the fit's Lambda alone exceed 1;
//! - the lobe is reciprocal.

use crate::common;

use crate::ggx_f64;
use crate::lobe_bins;
use crate::material_f64;
use crate::material_sampling;
use common::compute::Program;

use crate::common::stats::{chi_square_p, sidak};
use ggx_f64::{dot, g1, ggx_d, normalize, V3};
use lobe_bins::{reflected_counts, LobeMap, PHI_BINS, V_BINS};
use material_f64 as model;
use material_sampling::{
    check_reflected_samples, worst_reciprocity, Estimate, FurnaceJudge, Params, MODE_FURNACE,
    MODE_LOBES, MODE_PAIRS, MODE_SAMPLE, MODE_SHEEN,
};
use std::f64::consts::PI;
use std::sync::Arc;
use vkrt::gpu::Context;
use vkrt::shaders::{
    Shader, TESTS_MATERIAL_SAMPLING_COMP, TESTS_MATERIAL_SAMPLING_SHEEN_COSINE_COMP,
    TESTS_MATERIAL_SAMPLING_SHEEN_FIT_LAMBDA_COMP, TESTS_MATERIAL_SAMPLING_SHEEN_NO_SCALING_COMP,
    TESTS_MATERIAL_SAMPLING_SHEEN_TWICE_COMP,
};

const N: u32 = 1_000_000;
const SHEEN_ALPHA_MIN: f64 = 1e-3;

/// The Charlie model in f64.
mod charlie {
    use std::f64::consts::PI;

    pub fn alpha(roughness: f64) -> f64 {
        (roughness * roughness).max(super::SHEEN_ALPHA_MIN)
    }

    pub fn d(h: super::V3, a: f64) -> f64 {
        if h[2] <= 0.0 {
            return 0.0;
        }
        let sin2 = h[0] * h[0] + h[1] * h[1];
        (2.0 + 1.0 / a) * sin2.powf(0.5 / a) / (2.0 * PI)
    }

    /// Estevez and Kulla's fitted L(x), their Table 1.
    fn l(x: f64, a: f64) -> f64 {
        let t = (1.0 - a) * (1.0 - a);
        let lerp = |p1: f64, p0: f64| p1 + (p0 - p1) * t;
        let (pa, pb, pc) = (
            lerp(21.5473, 25.3245),
            lerp(3.82987, 3.32435),
            lerp(0.19823, 0.16801),
        );
        let (pd, pe) = (lerp(-1.97760, -1.27393), lerp(-4.32054, -4.85967));
        pa / (1.0 + pb * x.powf(pc)) + pd * x + pe
    }

    /// The integral of sin^n over [0, pi/2], by the midpoint rule on 20000 intervals (the
    /// integrand is smooth; its peak at pi/2 is 1/sqrt(n) wide, 50 intervals at n = 1002).
    fn sin_power_integral(n: f64) -> f64 {
        let steps = 20_000;
        let h = 0.5 * PI / steps as f64;
        (0..steps)
            .map(|i| ((i as f64 + 0.5) * h).sin().powf(n))
            .sum::<f64>()
            * h
    }

    /// The slope c of the lower bound c tan - 1/2 of the exact Smith Lambda of D.
    pub fn slope(a: f64) -> f64 {
        let k = 1.0 / a;
        (2.0 + k) * sin_power_integral(k + 2.0) / PI
    }

    /// Lambda as the renderer uses it: the fit, raised to the bound (`bounded`), or the fit
    /// alone.
    pub fn lambda(cos: f64, a: f64, slope: f64, bounded: bool) -> f64 {
        let c = cos.clamp(1e-6, 1.0);
        let fit = if c < 0.5 {
            l(c, a).exp()
        } else {
            (2.0 * l(0.5, a) - l(1.0 - c, a)).exp()
        };
        if !bounded {
            return fit;
        }
        let tan = (1.0 - c * c).max(0.0).sqrt() / c;
        fit.max(slope * tan - 0.5)
    }

    /// The exact Smith Lambda of D by quadrature: (integral of D max(0, v.m)) / cos - 1.
    pub fn exact_lambda(cos: f64, a: f64) -> f64 {
        let v = [(1.0 - cos * cos).sqrt(), 0.0, cos];
        let (nt, np) = (2000, 400);
        let mut s = 0.0;
        for i in 0..nt {
            // theta_m = pi/2 (1 - q^2): fine steps at the horizon, where D peaks.
            let q = (i as f64 + 0.5) / nt as f64;
            let theta = 0.5 * PI * (1.0 - q * q);
            let dtheta = PI * q / nt as f64;
            let mut ring = 0.0;
            for j in 0..np {
                let phi = (j as f64 + 0.5) / np as f64 * PI;
                let m = [
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ];
                ring += super::dot(v, m).max(0.0);
            }
            s += d([theta.sin(), 0.0, theta.cos()], a)
                * ring
                * (2.0 * PI / np as f64)
                * theta.sin()
                * dtheta;
        }
        s / cos - 1.0
    }

    /// f |wi.z| of the lobe with colour 1.
    pub fn f_cos(wo: super::V3, wi: super::V3, a: f64, slope: f64, bounded: bool) -> f64 {
        f_cos_from(wo, wi, a, slope, bounded, lambda(wo[2], a, slope, bounded))
    }

    fn f_cos_from(
        wo: super::V3,
        wi: super::V3,
        a: f64,
        slope: f64,
        bounded: bool,
        lambda_o: f64,
    ) -> f64 {
        if wo[2] <= 0.0 || wi[2] <= 0.0 {
            return 0.0;
        }
        let h = super::normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]);
        let g2 = 1.0 / (1.0 + lambda_o + lambda(wi[2], a, slope, bounded));
        d(h, a) * g2 / (4.0 * wo[2])
    }

    /// The directional albedo E(cos_o) with colour 1, by quadrature over wi: theta refined
    /// towards the horizon, where grazing views put the lobe.
    pub fn albedo(cos_o: f64, a: f64, bounded: bool) -> f64 {
        albedo_on(cos_o, a, bounded, 600, 300)
    }

    /// albedo on `nt` rings of `np` azimuths (for the convergence test).
    pub fn albedo_on(cos_o: f64, a: f64, bounded: bool, nt: usize, np: usize) -> f64 {
        let slope = slope(a);
        let wo = [(1.0 - cos_o * cos_o).sqrt(), 0.0, cos_o];
        let lambda_o = lambda(cos_o, a, slope, bounded);
        let mut s = 0.0;
        for i in 0..nt {
            let q = (i as f64 + 0.5) / nt as f64;
            let theta = 0.5 * PI * (1.0 - q * q);
            let dtheta = PI * q / nt as f64;
            // f_cos_from's G2, with Lambda(wi) once a ring.
            let g2 = 1.0 / (1.0 + lambda_o + lambda(theta.cos(), a, slope, bounded));
            let mut ring = 0.0;
            for j in 0..np {
                // Symmetric about the plane of wo: half the azimuths, twice.
                let phi = (j as f64 + 0.5) / np as f64 * PI;
                let wi = [
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ];
                let h = super::normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]);
                ring += d(h, a);
            }
            s += ring * g2 / (4.0 * wo[2]) * theta.sin() * dtheta;
        }
        s * 2.0 * PI / np as f64
    }
}

#[derive(Clone, Copy, Debug)]
struct Sheened {
    base: [f32; 3],
    metallic: f32,
    roughness: f32,
    specular: f32,
    sheen: [f32; 3],
    sheen_roughness: f32,
}

fn params(mode: u32, degrees: f32, m: &Sheened, seed: u32) -> Params {
    let t = degrees.to_radians();
    Params {
        wo_roughness: [t.sin(), 0.0, t.cos(), m.roughness],
        base_metallic: [m.base[0], m.base[1], m.base[2], m.metallic],
        ior_eta_transmission_specular: [1.5, 1.5, 0.0, m.specular],
        coat: [0.0; 4],
        sheen: [m.sheen[0], m.sheen[1], m.sheen[2], m.sheen_roughness],
        anisotropy: [0.0; 4],
        diffuse_transmission: [1.0, 1.0, 1.0, 0.0],
        mode,
        variant: seed % 2,
        thin: 1,
        seed,
    }
}

/// A sheen alone: no diffuse, no specular lobe.
fn sheen_only(sheen_roughness: f32) -> Sheened {
    Sheened {
        base: [0.0; 3],
        metallic: 0.0,
        roughness: 0.5,
        specular: 0.0,
        sheen: [1.0; 3],
        sheen_roughness,
    }
}

fn relative_error(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-30)
}

#[test]
fn the_charlie_lambda_bound_is_below_the_exact_lambda() {
    // The line c tan - 1/2 is claimed to be a lower bound of the exact Smith Lambda, tight at
    // grazing angles; and the fit alone is claimed to mask too little at low roughness.
    for roughness in [0.1f64, 0.3, 0.6, 1.0] {
        let a = charlie::alpha(roughness);
        let slope = charlie::slope(a);
        for cos in [0.9f64, 0.5, 0.2, 0.05, 0.01] {
            let exact = charlie::exact_lambda(cos, a);
            let tan = (1.0 - cos * cos).sqrt() / cos;
            let line = slope * tan - 0.5;
            let fit = charlie::lambda(cos, a, slope, false);
            println!(
                "roughness {roughness} cos {cos}: exact {exact:.4}, line {line:.4}, fit {fit:.4}"
            );
            assert!(
                line <= exact * (1.0 + 1e-3) + 1e-3,
                "the line is above the exact Lambda: {line} > {exact}"
            );
            if cos <= 0.05 {
                assert!(
                    relative_error(line, exact) < 0.02,
                    "the line is not tight at grazing: {line} against {exact}"
                );
            }
        }
    }
    let a = charlie::alpha(0.1);
    let (fit, exact) = (
        charlie::lambda(0.1, a, 0.0, false),
        charlie::exact_lambda(0.1, a),
    );
    assert!(
        fit < 0.5 * exact,
        "the fit was claimed to mask too little at roughness 0.1: {fit} against {exact}"
    );
}

const BOUND_ROUGHNESS: [f32; 13] = [
    0.0, 0.04, 0.12, 0.18, 0.26, 0.33, 0.45, 0.55, 0.66, 0.78, 0.88, 0.97, 1.0,
];
const BOUND_COS: [f64; 16] = [
    1.0, 0.9, 0.72, 0.55, 0.42, 0.33, 0.25, 0.18, 0.12, 0.08, 0.045, 0.025, 0.012, 0.006, 0.003,
    0.0015,
];

#[test]
fn the_sheen_albedo_bound_is_above_the_albedo() {
    let Some(gpu) = common::gpu("the_sheen_albedo_bound_is_above_the_albedo") else {
        return;
    };
    let program = Program::new(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_COMP);
    let (mut worst_short, mut worst_over, mut worst_lambda, mut most) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for &roughness in &BOUND_ROUGHNESS {
        let a = charlie::alpha(roughness as f64);
        let slope = charlie::slope(a);
        for &cos in &BOUND_COS {
            let degrees = cos.acos().to_degrees() as f32;
            let m = sheen_only(roughness);
            let r = program.draw(&params(MODE_SHEEN, degrees, &m, 1), 1)[0];
            // The shader sees cos through an f32 angle: use the cosine it had.
            let cos32 = (degrees.to_radians().cos()) as f64;
            let albedo = charlie::albedo(cos32, a, true);
            let bound = r[0] as f64;
            worst_lambda = worst_lambda.max(relative_error(
                r[1] as f64,
                charlie::lambda(cos32, a, slope, true),
            ));
            worst_short = worst_short.max(albedo - bound);
            worst_over = worst_over.max(bound - albedo);
            most = most.max(albedo);
            if albedo > bound {
                println!("roughness {roughness} cos {cos32:.4}: albedo {albedo:.4} above the bound {bound:.4}");
            }
        }
    }
    println!(
        "sheen albedo: at most {most:.4}; the bound short by {worst_short:.2e} at worst, above by {worst_over:.4}; Lambda against the model {worst_lambda:.1e}"
    );
    gpu.assert_no_validation_messages();
    assert!(worst_lambda < 1e-3, "the GLSL's Lambda is not the model's");
    assert!(
        most <= 1.0,
        "the lobe reflects more than it receives: {most}"
    );
    // 1e-3: the quadrature's own error, far below the bound's margin.
    assert!(
        worst_short <= 1e-3,
        "the bound is below the albedo by {worst_short}"
    );
    assert!(worst_over <= 0.08, "the bound is loose by {worst_over}");
}

#[test]
fn the_fitted_lambda_alone_would_reflect_more_than_one() {
    // Why the bound: f64 quadrature of the lobe with the fit alone, at roughness 0.15, 89 degrees.
    let a = charlie::alpha(0.15);
    let cos = 89.0f64.to_radians().cos();
    let (fit_only, shipped) = (
        charlie::albedo(cos, a, false),
        charlie::albedo(cos, a, true),
    );
    println!("roughness 0.15 at 89 degrees: albedo {fit_only:.3} with the fit alone, {shipped:.3} with the bound");
    assert!(fit_only > 1.1 && shipped < 1.0);
}

/// The pdf of bsdf_sample() from its lobe probabilities (the diffuse lobe has the rest).
fn pdf(wo: V3, wi: V3, m: &Sheened, p_spec: f64, p_sheen: f64) -> f64 {
    if wo[2] <= 0.0 || wi[2] <= 0.0 {
        return 0.0;
    }
    let a = (m.roughness as f64).powi(2).max(1e-3);
    let h = normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]);
    p_spec * g1(wo, a) * ggx_d(h, a) / (4.0 * wo[2])
        + p_sheen / (2.0 * PI)
        + (1.0 - p_spec - p_sheen) * wi[2] / PI
}

struct Fit {
    p: f64,
    p_spec: f64,
    p_sheen: f64,
    worst_model_pdf: f64,
    worst_model_f: f64,
    worst_mis_pdf: f64,
    worst_mis_weight: f64,
}

fn fit(ctx: &Arc<Context>, shader: &Shader, m: &Sheened, degrees: f32, seed: u32) -> Fit {
    let program = Program::new(ctx, shader);
    let lobes = program.draw(&params(MODE_LOBES, degrees, m, seed), 1);
    let (p_spec, p_sheen) = (lobes[0][0] as f64, lobes[0][3] as f64);
    let records = program.draw(&params(MODE_SAMPLE, degrees, m, seed), 3 * N);
    let t = (degrees as f64).to_radians();
    let wo = [t.sin(), 0.0, t.cos()];
    let pure = m.specular == 0.0 && m.base == [0.0; 3];
    let a_sheen = charlie::alpha(m.sheen_roughness as f64);
    let slope = charlie::slope(a_sheen);
    let map = LobeMap {
        alpha: if pure {
            0.7
        } else {
            (m.roughness as f64).powi(2).max(1e-3)
        },
    };
    let (mut worst_model_pdf, mut worst_model_f) = (0.0f64, 0.0f64);
    let sampled = check_reflected_samples(&records, V_BINS * PHI_BINS, |wi, eval, pdf_eval| {
        worst_model_pdf =
            worst_model_pdf.max(relative_error(pdf_eval, pdf(wo, wi, m, p_spec, p_sheen)));
        if pure {
            // Absolute against the lobe's scale: f32's pow and exp at the rim.
            let model = charlie::f_cos(wo, wi, a_sheen, slope, true);
            worst_model_f = worst_model_f.max((eval[0] as f64 - model).abs() / model.max(1e-2));
        }
        map.bin(normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]))
    });
    let expected = reflected_counts(
        &|v, phi| map.dir(v, phi),
        wo,
        &|wi| pdf(wo, wi, m, p_spec, p_sheen),
        N,
    );
    Fit {
        p: chi_square_p(&sampled.hist, &expected),
        p_spec,
        p_sheen,
        worst_model_pdf,
        worst_model_f,
        worst_mis_pdf: sampled.worst_mis_pdf,
        worst_mis_weight: sampled.worst_mis_weight,
    }
}

const MATERIALS: [Sheened; 3] = [
    Sheened {
        base: [0.0; 3],
        metallic: 0.0,
        roughness: 0.5,
        specular: 0.0,
        sheen: [1.0; 3],
        sheen_roughness: 0.3,
    },
    Sheened {
        base: [0.6, 0.3, 0.2],
        metallic: 0.0,
        roughness: 0.5,
        specular: 1.0,
        sheen: [0.8, 0.8, 1.0],
        sheen_roughness: 0.6,
    },
    Sheened {
        base: [0.9, 0.6, 0.2],
        metallic: 1.0,
        roughness: 0.3,
        specular: 1.0,
        sheen: [0.5, 0.5, 0.5],
        sheen_roughness: 0.1,
    },
];
const DEGREES: [f32; 3] = [0.0, 45.0, 80.0];

#[test]
fn sheen_sampling_fits_its_pdf_and_agrees_with_eval() {
    let Some(gpu) = common::gpu("sheen_sampling_fits_its_pdf_and_agrees_with_eval") else {
        return;
    };
    let alpha = sidak(0.01, MATERIALS.len() * DEGREES.len());
    let mut failures = Vec::new();
    for (i, m) in MATERIALS.iter().enumerate() {
        for (j, &degrees) in DEGREES.iter().enumerate() {
            let f = fit(
                &gpu.ctx,
                &TESTS_MATERIAL_SAMPLING_COMP,
                m,
                degrees,
                (11 + 3 * i + j) as u32,
            );
            println!(
                "{m:?} at {degrees}: p {:.3e}, p_spec {:.3}, p_sheen {:.3}, model pdf {:.1e} f {:.1e}, MIS pdf {:.1e} weight {:.1e}",
                f.p, f.p_spec, f.p_sheen, f.worst_model_pdf, f.worst_model_f, f.worst_mis_pdf, f.worst_mis_weight
            );
            assert!(f.p_sheen > 0.0, "{m:?}: the sheen is never sampled");
            if f.p < alpha
                || f.worst_model_pdf > 1e-3
                || f.worst_model_f > 1e-3
                || f.worst_mis_pdf > 1e-3
                || f.worst_mis_weight > 1e-3
            {
                failures.push(format!("{m:?} at {degrees}"));
            }
        }
    }
    // The planted sampler draws a cosine lobe and claims the uniform one.
    let planted = fit(
        &gpu.ctx,
        &TESTS_MATERIAL_SAMPLING_SHEEN_COSINE_COMP,
        &MATERIALS[0],
        45.0,
        5,
    );
    println!("planted cosine sampling: p {:.3e}", planted.p);
    gpu.assert_no_validation_messages();
    assert!(failures.is_empty(), "rejected: {failures:?}");
    assert!(
        planted.p < alpha,
        "the fit passed a sheen sampler that is not its pdf (p {})",
        planted.p
    );
}

// ---------------------------------------------------------------------------------------------
// Furnace

/// The cosine of the view the shader gets (an f32 angle's f32 cosine).
fn cos_of(degrees: f32) -> f64 {
    degrees.to_radians().cos() as f64
}

/// The sheened material's directional albedo (red), from the layering bsdf.glsl documents:
/// sheen E_sheen + max(0, 1 - max(sheen) E_bound) E_base, with E_sheen the Charlie lobe's albedo
/// by quadrature (`charlie::albedo`), E_base material_f64's glTF base, and E_bound the bound
/// the shader scales by (`bound`, from MODE_SHEEN): a fitted polynomial that is part of the
/// material's definition and that `the_sheen_albedo_bound_is_above_the_albedo` checks, so the
/// model takes it rather than a copy of the fit.
fn expected_albedo(m: &Sheened, cos_o: f64, bound: f64) -> f64 {
    let sheen = m.sheen[0] as f64;
    let sheen_max = m.sheen.iter().fold(0.0f32, |a, &b| a.max(b)) as f64;
    let lobe = charlie::albedo(cos_o, charlie::alpha(m.sheen_roughness as f64), true);
    let base = model::Material {
        base: ggx_f64::v64(m.base),
        metallic: m.metallic as f64,
        specular_color: [1.0; 3],
        specular: m.specular as f64,
        roughness: m.roughness as f64,
        ior: 1.5,
    };
    let ggx = model::lobe_albedo(cos_o, model::alpha(base.roughness), model::Variant::Exact);
    let below = model::directional_albedo(&base, ggx, cos_o, model::Variant::Exact)[0];
    sheen * lobe + (1.0 - sheen_max * bound).max(0.0) * below
}

/// The bound of the sheen's albedo the shader scales the layers below by, seen from `degrees`.
fn shader_bound(program: &Program, m: &Sheened, degrees: f32) -> f64 {
    program.draw(&params(MODE_SHEEN, degrees, m, 1), 1)[0][0] as f64 / m.sheen[0] as f64
}

/// What separates the model from the shader other than the sampling under test, in absolute
/// albedo: the shader's Lambda slope from an asymptotic series (at most 3e-4 relative above the
/// exact one, which moves Lambda by at most 3e-4 (Lambda + 1/2) and so G2 and the lobe's albedo,
/// below 1, by at most 3e-4); f32's pow(sin^2, 1/(2a)) at exponents up to 500 (1e-7 in the
/// logarithm, 5e-5 relative); charlie::albedo's quadrature (within 2e-6 of a grid twice as
/// fine each way at the furnace's points, `the_sheen_albedo_quadrature_has_converged`) and
/// material_f64's (~1e-9). 5e-4 covers their sum with room for the shader's other f32
/// arithmetic (~1e-5); it is comparable to the standard errors near grazing and far below the
/// planted defect's miss.
const MODEL_TOLERANCE: f64 = 5e-4;
/// Family-wise significance over the furnace's cases.
const FURNACE_ALPHA: f64 = 0.01;
const FURNACE_ROUGHNESS: [f32; 5] = [0.0, 0.1, 0.3, 0.6, 1.0];
const FURNACE_DEGREES: [f32; 4] = [0.0, 60.0, 85.0, 89.0];

#[test]
fn the_sheen_albedo_quadrature_has_converged() {
    let mut worst = (0.0f64, String::new());
    for &roughness in &FURNACE_ROUGHNESS {
        let a = charlie::alpha(roughness as f64);
        for &degrees in &FURNACE_DEGREES {
            let cos = cos_of(degrees);
            let (coarse, fine) = (
                charlie::albedo(cos, a, true),
                charlie::albedo_on(cos, a, true, 1200, 600),
            );
            let d = (coarse - fine).abs();
            println!("roughness {roughness} at {degrees}: {coarse:.6} and {fine:.6} finer");
            if d > worst.0 {
                worst = (d, format!("roughness {roughness} at {degrees}"));
            }
        }
    }
    println!("worst difference {:.1e} at {}", worst.0, worst.1);
    assert!(worst.0 < 1e-5, "not converged: {worst:?}");
}

fn furnace(program: &Program, m: &Sheened, degrees: f32) -> Estimate {
    material_sampling::furnace_estimate(program, &params(MODE_FURNACE, degrees, m, 3))
}

#[test]
fn a_sheen_furnace_reflects_its_f64_albedo() {
    let Some(gpu) = common::gpu("a_sheen_furnace_reflects_its_f64_albedo") else {
        return;
    };
    let shipped = Program::new(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_COMP);
    let mut cases = Vec::new();
    for &sheen_roughness in &FURNACE_ROUGHNESS {
        for (base, metallic, specular) in [
            ([1.0f32; 3], 0.0f32, 1.0f32),
            ([1.0; 3], 1.0, 1.0),
            ([0.0; 3], 0.0, 0.0),
        ] {
            for &degrees in &FURNACE_DEGREES {
                let m = Sheened {
                    base,
                    metallic,
                    roughness: 0.5,
                    specular,
                    sheen: [1.0; 3],
                    sheen_roughness,
                };
                cases.push((m, degrees));
            }
        }
    }
    let mut judge = FurnaceJudge::new(FURNACE_ALPHA, cases.len(), MODEL_TOLERANCE);
    for (m, degrees) in &cases {
        let bound = shader_bound(&shipped, m, *degrees);
        let expected = expected_albedo(m, cos_of(*degrees), bound);
        judge.case(
            &format!("{m:?} at {degrees}"),
            furnace(&shipped, m, *degrees),
            expected,
        );
    }
    let white_metal = Sheened {
        base: [1.0; 3],
        metallic: 1.0,
        roughness: 0.1,
        specular: 1.0,
        sheen: [1.0; 3],
        sheen_roughness: 0.5,
    };
    // Planted too dark: the layers below the sheen scaled by 1 - E_bound twice, over a white
    // dielectric at normal incidence, where the sheen's bound is least.
    let dielectric = Sheened {
        base: [1.0; 3],
        metallic: 0.0,
        roughness: 0.5,
        specular: 1.0,
        sheen: [1.0; 3],
        sheen_roughness: 0.3,
    };
    let twice = Program::new(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_SHEEN_TWICE_COMP);
    for m in [dielectric, white_metal] {
        let expected = expected_albedo(&m, cos_of(0.0), shader_bound(&shipped, &m, 0.0));
        judge.planted(
            &format!("a sheen that attenuates the base twice, {m:?}"),
            furnace(&twice, &m, 0.0),
            expected,
        );
    }
    // Planted too bright (the upper bound alone rejects these).
    let planted: [(&Shader, Sheened, f32, &str); 2] = [
        // Without albedo scaling, a white metal under a white sheen reflects 1 + E_sheen.
        (
            &TESTS_MATERIAL_SAMPLING_SHEEN_NO_SCALING_COMP,
            white_metal,
            80.0,
            "a sheen without albedo scaling over a white metal",
        ),
        // The fit's Lambda alone: the lobe by itself reflects more than 1 near grazing.
        (
            &TESTS_MATERIAL_SAMPLING_SHEEN_FIT_LAMBDA_COMP,
            sheen_only(0.15),
            89.0,
            "the fit's Lambda alone, a roughness-0.15 sheen by itself",
        ),
    ];
    for (shader, m, degrees, what) in planted {
        let wrong = furnace(&Program::new(&gpu.ctx, shader), &m, degrees).mean;
        let shipped = furnace(&shipped, &m, degrees).mean;
        println!("{what} at {degrees} degrees: albedo {wrong:.4}, shipped {shipped:.4}");
        assert!(wrong > 1.0 + 5e-3, "the furnace passed {what} ({wrong})");
    }
    gpu.assert_no_validation_messages();
    judge.assert_shipped_cases_passed();
}

#[test]
fn the_sheen_lobe_is_reciprocal() {
    let Some(gpu) = common::gpu("the_sheen_lobe_is_reciprocal") else {
        return;
    };
    for roughness in [0.2f32, 0.5, 1.0] {
        let m = sheen_only(roughness);
        let pairs = 20_000u32;
        let records = common::compute::draw_vec4s(
            &gpu.ctx,
            &TESTS_MATERIAL_SAMPLING_COMP,
            &params(MODE_PAIRS, 0.0, &m, 9),
            4 * pairs,
        );
        let (worst, checked) = worst_reciprocity(&records);
        println!(
            "sheen roughness {roughness}: {checked} pairs, worst relative difference {worst:.1e}"
        );
        assert!(checked > 1000 && worst < 1e-3, "not reciprocal: {worst}");
    }
    gpu.assert_no_validation_messages();
}
