//! KHR_materials_clearcoat (lib/bsdf.glsl's coat lobe) through the GLSL itself
//! (shaders_glsl/tests/material_sampling_body.glsl):
//! - chi-square fits of bsdf_sample() on coated dielectrics and metals against the three-lobe
//!   pdf written here in f64 (the coat's GGX, the base's GGX, the cosine lobe) with the GLSL's
//!   lobe probabilities, binned by half vector in the map of the coat's width; 1e6 samples, 0.01
//!   with a Sidak correction; a planted sampler that draws the coat with the base's width is
//!   rejected;
//! - per sample, bsdf_sample's pdf and weight are bsdf_pdf and bsdf_eval / bsdf_pdf (MIS), also
//!   with the coat's normal tilted away from the base's (a clearcoat normal map);
//! - white furnaces over roughnesses, tilts and angles, coated white dielectrics and metals, each
//!   within z se + 1e-4 of the layered albedo in f64 (the coat lobe and the glTF base of
//!   tests/support/material_f64.rs by quadrature, layered as bsdf.glsl documents), z Sidak's at
//!   0.01 over the cases: from above and from below. A planted coat that attenuates the layers
//!   below twice (too dark) and one that takes nothing from them (too bright) both fail.

use crate::common;

use crate::ggx_f64;
use crate::lobe_bins;
use crate::material_f64;
use crate::material_sampling;
use common::compute::Program;

use crate::common::stats::{chi_square_p, sidak};
use ggx_f64::{dot, g1, g2, ggx_d, normalize, V3};
use lobe_bins::{reflected_counts, reflected_integral, LobeMap, PHI_BINS, V_BINS};
use material_f64 as model;
use material_sampling::{
    check_reflected_samples, Estimate, FurnaceJudge, Params, MODE_FURNACE, MODE_LOBES, MODE_SAMPLE,
};
use std::f64::consts::PI;
use std::sync::Arc;
use vkrt::gpu::Context;
use vkrt::shaders::{
    Shader, TESTS_MATERIAL_SAMPLING_COAT_BASE_ALPHA_COMP,
    TESTS_MATERIAL_SAMPLING_COAT_NO_LAYERING_COMP, TESTS_MATERIAL_SAMPLING_COAT_TWICE_COMP,
    TESTS_MATERIAL_SAMPLING_COMP,
};

const N: u32 = 1_000_000;
const ALPHA_MIN: f64 = 1e-3;

#[derive(Clone, Copy, Debug)]
struct Coated {
    base: [f32; 3],
    metallic: f32,
    roughness: f32,
    coat: f32,
    coat_roughness: f32,
    /// The coat normal's tilt from the base normal, radians about y.
    tilt: f32,
}

fn params(mode: u32, degrees: f32, m: &Coated, seed: u32) -> Params {
    let t = degrees.to_radians();
    Params {
        wo_roughness: [t.sin(), 0.0, t.cos(), m.roughness],
        base_metallic: [m.base[0], m.base[1], m.base[2], m.metallic],
        ior_eta_transmission_specular: [1.5, 1.5, 0.0, 1.0],
        coat: [m.coat, m.coat_roughness, m.tilt, 0.0],
        sheen: [0.0; 4],
        anisotropy: [0.0; 4],
        diffuse_transmission: [1.0, 1.0, 1.0, 0.0],
        mode,
        variant: seed % 2,
        thin: 1,
        seed,
    }
}

fn alpha(roughness: f32) -> f64 {
    (roughness as f64).powi(2).max(ALPHA_MIN)
}

fn relative_error(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-30)
}

/// The pdf of bsdf_sample() over a coat with an untilted normal, from its lobe probabilities.
fn pdf(wo: V3, wi: V3, m: &Coated, p_spec: f64, p_coat: f64) -> f64 {
    if wo[2] <= 0.0 || wi[2] <= 0.0 {
        return 0.0;
    }
    let h = normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]);
    let lobe = |a: f64| g1(wo, a) * ggx_d(h, a) / (4.0 * wo[2]);
    p_coat * lobe(alpha(m.coat_roughness))
        + p_spec * lobe(alpha(m.roughness))
        + (1.0 - p_spec - p_coat) * wi[2] / PI
}

struct Fit {
    p: f64,
    p_spec: f64,
    p_coat: f64,
    worst_model: f64,
    worst_mis_pdf: f64,
    worst_mis_weight: f64,
}

fn fit(ctx: &Arc<Context>, shader: &Shader, m: &Coated, degrees: f32, seed: u32) -> Fit {
    let program = Program::new(ctx, shader);
    let lobes = program.draw(&params(MODE_LOBES, degrees, m, seed), 1);
    let (p_spec, p_coat) = (lobes[0][0] as f64, lobes[0][1] as f64);
    let records = program.draw(&params(MODE_SAMPLE, degrees, m, seed), 3 * N);
    let t = (degrees as f64).to_radians();
    let wo = [t.sin(), 0.0, t.cos()];
    let map = LobeMap {
        alpha: alpha(m.coat_roughness),
    };
    let mut worst_model = 0.0f64;
    let sampled = check_reflected_samples(&records, V_BINS * PHI_BINS, |wi, _, pdf_eval| {
        if m.tilt == 0.0 {
            worst_model = worst_model.max(relative_error(pdf_eval, pdf(wo, wi, m, p_spec, p_coat)));
        }
        map.bin(normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]))
    });
    let mut p = 1.0;
    if m.tilt == 0.0 {
        let expected = reflected_counts(
            &|v, phi| map.dir(v, phi),
            wo,
            &|wi| pdf(wo, wi, m, p_spec, p_coat),
            N,
        );
        p = chi_square_p(&sampled.hist, &expected);
    }
    Fit {
        p,
        p_spec,
        p_coat,
        worst_model,
        worst_mis_pdf: sampled.worst_mis_pdf,
        worst_mis_weight: sampled.worst_mis_weight,
    }
}

const MATERIALS: [Coated; 4] = [
    Coated {
        base: [0.8, 0.5, 0.3],
        metallic: 0.0,
        roughness: 0.6,
        coat: 1.0,
        coat_roughness: 0.2,
        tilt: 0.0,
    },
    Coated {
        base: [0.2, 0.3, 0.8],
        metallic: 0.0,
        roughness: 0.3,
        coat: 0.5,
        coat_roughness: 0.4,
        tilt: 0.0,
    },
    Coated {
        base: [0.9, 0.6, 0.2],
        metallic: 1.0,
        roughness: 0.5,
        coat: 1.0,
        coat_roughness: 0.1,
        tilt: 0.0,
    },
    // A clearcoat normal map's tilt: no closed-form bins, but MIS consistency.
    Coated {
        base: [0.8, 0.5, 0.3],
        metallic: 0.0,
        roughness: 0.6,
        coat: 1.0,
        coat_roughness: 0.2,
        tilt: 0.3,
    },
];
const DEGREES: [f32; 3] = [0.0, 45.0, 80.0];

#[test]
fn clearcoat_sampling_fits_its_pdf_and_agrees_with_eval() {
    let Some(gpu) = common::gpu("clearcoat_sampling_fits_its_pdf_and_agrees_with_eval") else {
        return;
    };
    let alpha = sidak(0.01, (MATERIALS.len() - 1) * DEGREES.len());
    let mut failures = Vec::new();
    for (i, m) in MATERIALS.iter().enumerate() {
        for (j, &degrees) in DEGREES.iter().enumerate() {
            let f = fit(
                &gpu.ctx,
                &TESTS_MATERIAL_SAMPLING_COMP,
                m,
                degrees,
                (7 + 3 * i + j) as u32,
            );
            println!(
                "{m:?} at {degrees}: p {:.3e}, p_spec {:.3}, p_coat {:.3}, model pdf {:.1e}, MIS pdf {:.1e} weight {:.1e}",
                f.p, f.p_spec, f.p_coat, f.worst_model, f.worst_mis_pdf, f.worst_mis_weight
            );
            assert!(f.p_coat > 0.0, "{m:?}: the coat is never sampled");
            if f.p < alpha
                || f.worst_model > 1e-3
                || f.worst_mis_pdf > 1e-3
                || f.worst_mis_weight > 1e-3
            {
                failures.push(format!("{m:?} at {degrees}"));
            }
        }
    }
    // The planted sampler draws the coat with the base's width (0.6 against 0.2).
    let planted = fit(
        &gpu.ctx,
        &TESTS_MATERIAL_SAMPLING_COAT_BASE_ALPHA_COMP,
        &MATERIALS[0],
        45.0,
        5,
    );
    println!(
        "planted coat drawn with the base's width: p {:.3e}",
        planted.p
    );
    gpu.assert_no_validation_messages();
    assert!(failures.is_empty(), "rejected: {failures:?}");
    assert!(
        planted.p < alpha,
        "the fit passed a coat drawn with the base's width (p {})",
        planted.p
    );
}

// ---------------------------------------------------------------------------------------------
// Furnace

/// The coat lobe's Fresnel (KHR_materials_clearcoat fixes IOR 1.5).
const COAT_F0: f64 = 0.04;

/// The view the shader gets: an f32 angle's f32 sine and cosine.
fn wo_of(degrees: f32) -> V3 {
    let t = degrees.to_radians();
    [t.sin() as f64, 0.0, t.cos() as f64]
}

/// The coat's frame (t, b, n) in the local frame: its normal tilted about y, or the shading
/// normal where the tilted one faces away from wo (as bsdf.glsl's layering documents). The lobe
/// is isotropic, so any tangent serves.
fn coat_frame(m: &Coated, wo: V3) -> [V3; 3] {
    let (s, c) = (m.tilt.sin() as f64, m.tilt.cos() as f64);
    if c > 0.0 && s * wo[0] + c * wo[2] > 0.0 {
        [[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]]
    } else {
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    }
}

/// The coat lobe's directional albedo without its factor: the integral over wi of
/// F D G2 / (4 wo_c.z) (f times the cosine at the coat's normal, F Schlick's with F0 0.04),
/// over directions above both the coat's and the shading normal's horizons.
fn coat_lobe_albedo(m: &Coated, wo: V3) -> f64 {
    let [t, b, n] = coat_frame(m, wo);
    let local = |v: V3| [dot(v, t), dot(v, b), dot(v, n)];
    let wo_c = local(wo);
    let a = alpha(m.coat_roughness);
    if n[2] == 1.0 {
        // Untilted: no second horizon, and material_f64's quadrature in the lobe's own variable.
        let e = model::lobe_albedo(wo_c[2], a, model::Variant::Exact);
        return COAT_F0 * e.e1 + (1.0 - COAT_F0) * e.schlick;
    }
    // In the coat's frame, the shading normal's horizon is a cut through the lobe.
    let up = local([0.0, 0.0, 1.0]);
    let map = LobeMap { alpha: a };
    reflected_integral(
        &|v, phi| map.dir(v, phi),
        wo_c,
        &|wi, h| {
            let fresnel = COAT_F0 + (1.0 - COAT_F0) * (1.0 - dot(wo_c, h)).powi(5);
            fresnel * ggx_d(h, a) * g2(wo_c, wi, a) / (4.0 * wo_c[2])
        },
        &|wi| wi[2] > 0.0 && dot(wi, up) > 0.0,
    )
}

/// The coated material's directional albedo (red), from the layering bsdf.glsl documents:
/// coat E_lobe + (1 - min(1, coat E_bound(wo.n_c))) E_base, E_bound the Schlick bound
/// F0 + (1 - F0) ((1 - cos)^5 + 0.003) and E_base material_f64's glTF base (diffuse under the
/// specular lobe's bound, mixed with the metal by metallic).
fn expected_albedo(m: &Coated, wo: V3) -> f64 {
    let [_, _, n] = coat_frame(m, wo);
    let coat = m.coat as f64;
    let bound = (coat * model::albedo_bound(COAT_F0, 1.0, dot(wo, n))).min(1.0);
    let base = model::Material {
        base: ggx_f64::v64(m.base),
        metallic: m.metallic as f64,
        specular_color: [1.0; 3],
        specular: 1.0,
        roughness: m.roughness as f64,
        ior: 1.5,
    };
    let lobe = model::lobe_albedo(wo[2], model::alpha(base.roughness), model::Variant::Exact);
    let below = model::directional_albedo(&base, lobe, wo[2], model::Variant::Exact)[0];
    coat * coat_lobe_albedo(m, wo) + (1.0 - bound) * below
}

/// What separates the model from the shader other than the sampling under test, in absolute
/// albedo: the quadratures (material_f64's, converged to ~1e-9; reflected_integral's for the
/// tilted coat, within 2e-5 of it untilted, `the_coat_albedo_quadratures_agree`), the shader's
/// f32 arithmetic (relative ~1e-6 per operation, 1e-5 over a sample) and its f32 tilt
/// (sin and cos within 1e-7). 1e-4 covers these many times over and is a tenth of a typical
/// standard error; it is not what lets a defect through (the planted one misses by over 150 se).
const MODEL_TOLERANCE: f64 = 1e-4;
/// Family-wise significance over the furnace's cases.
const FURNACE_ALPHA: f64 = 0.01;

fn furnace(program: &Program, m: &Coated, degrees: f32) -> Estimate {
    material_sampling::furnace_estimate(program, &params(MODE_FURNACE, degrees, m, 3))
}

#[test]
fn the_coat_albedo_quadratures_agree() {
    // reflected_integral (used for tilted coats) against material_f64's quadrature untilted,
    // where both apply: it bounds the former's error.
    let mut worst = 0.0f64;
    for coat_roughness in [0.0f32, 0.3, 1.0] {
        for degrees in [0.0f32, 60.0, 89.0] {
            let wo = wo_of(degrees);
            let m = Coated {
                base: [1.0; 3],
                metallic: 0.0,
                roughness: 0.5,
                coat: 1.0,
                coat_roughness,
                tilt: 0.0,
            };
            let a = alpha(coat_roughness);
            let map = LobeMap { alpha: a };
            let binned = reflected_integral(
                &|v, phi| map.dir(v, phi),
                wo,
                &|wi, h| {
                    let fresnel = COAT_F0 + (1.0 - COAT_F0) * (1.0 - dot(wo, h)).powi(5);
                    fresnel * ggx_d(h, a) * g2(wo, wi, a) / (4.0 * wo[2])
                },
                &|wi| wi[2] > 0.0,
            );
            let exact = coat_lobe_albedo(&m, wo);
            println!("coat roughness {coat_roughness} at {degrees}: {exact:.7} and {binned:.7}");
            worst = worst.max((binned - exact).abs());
        }
    }
    assert!(worst < 2e-5, "the quadratures differ by {worst}");
}

#[test]
fn a_clearcoat_furnace_reflects_its_f64_albedo() {
    let Some(gpu) = common::gpu("a_clearcoat_furnace_reflects_its_f64_albedo") else {
        return;
    };
    let shipped = Program::new(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_COMP);
    let mut cases = Vec::new();
    for metallic in [0.0f32, 1.0] {
        for roughness in [0.0f32, 0.5] {
            for coat_roughness in [0.0f32, 0.3, 1.0] {
                for tilt in [0.0f32, 0.3] {
                    for degrees in [0.0f32, 60.0, 85.0, 89.0] {
                        let m = Coated {
                            base: [1.0; 3],
                            metallic,
                            roughness,
                            coat: 1.0,
                            coat_roughness,
                            tilt,
                        };
                        cases.push((m, degrees));
                    }
                }
            }
        }
    }
    let mut judge = FurnaceJudge::new(FURNACE_ALPHA, cases.len(), MODEL_TOLERANCE);
    for (m, degrees) in &cases {
        let expected = expected_albedo(m, wo_of(*degrees));
        judge.case(
            &format!("{m:?} at {degrees}"),
            furnace(&shipped, m, *degrees),
            expected,
        );
    }
    // Planted too dark: the layers below the coat scaled by 1 - E_coat twice. At normal
    // incidence, where E_coat is least (0.043), over a white dielectric and a white metal.
    let twice = Program::new(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_COAT_TWICE_COMP);
    for metallic in [0.0f32, 1.0] {
        let m = Coated {
            base: [1.0; 3],
            metallic,
            roughness: 0.5,
            coat: 1.0,
            coat_roughness: 0.3,
            tilt: 0.0,
        };
        judge.planted(
            &format!("a coat that attenuates the base twice, metallic {metallic}"),
            furnace(&twice, &m, 0.0),
            expected_albedo(&m, wo_of(0.0)),
        );
    }
    // Planted too bright: the coat that leaves the base untouched; a smooth white metal under
    // a smooth coat at 80 degrees reflects about 1 + the coat's Fresnel.
    let m = Coated {
        base: [1.0; 3],
        metallic: 1.0,
        roughness: 0.1,
        coat: 1.0,
        coat_roughness: 0.1,
        tilt: 0.0,
    };
    let planted = furnace(
        &Program::new(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_COAT_NO_LAYERING_COMP),
        &m,
        80.0,
    );
    judge.planted(
        "a coat without layering",
        planted,
        expected_albedo(&m, wo_of(80.0)),
    );
    assert!(
        planted.mean > 1.0 + 5e-3,
        "the coat without layering is not brighter than white: {}",
        planted.mean
    );
    gpu.assert_no_validation_messages();
    judge.assert_shipped_cases_passed();
}
