//! KHR_materials_clearcoat (lib/bsdf.glsl's coat lobe) through the GLSL itself
//! (shaders_glsl/tests/material_sampling_body.glsl):
//! - chi-square fits of bsdf_sample() on coated dielectrics and metals against the three-lobe
//!   pdf written here in f64 (the coat's GGX, the base's GGX, the cosine lobe) with the GLSL's
//!   lobe probabilities, binned by half vector in the map of the coat's width; 1e6 samples, 0.01
//!   with a Sidak correction; a planted sampler that draws the coat with the base's width is
//!   rejected;
//! - per sample, bsdf_sample's pdf and weight are bsdf_pdf and bsdf_eval / bsdf_pdf (MIS), also
//!   with the coat's normal tilted away from the base's (a clearcoat normal map);
//! - white furnaces at most 1 over roughnesses and angles, coated white dielectrics and metals;
//!   a planted coat that takes nothing from the layers below fails.

mod common;

use common::compute::Program;
#[path = "support/ggx_f64.rs"]
mod ggx_f64;
#[path = "support/lobe_bins.rs"]
mod lobe_bins;
#[path = "support/material_sampling.rs"]
mod material_sampling;

use ggx_f64::{g1, ggx_d, normalize, V3};
use lobe_bins::{reflected_counts, LobeMap, PHI_BINS, V_BINS};
use material_sampling::{check_reflected_samples, Params, MODE_FURNACE, MODE_LOBES, MODE_SAMPLE};
use std::f64::consts::PI;
use std::sync::Arc;
use vkrt::gpu::Context;
use vkrt::shaders::{
    Shader, TESTS_MATERIAL_SAMPLING_COAT_BASE_ALPHA_COMP,
    TESTS_MATERIAL_SAMPLING_COAT_NO_LAYERING_COMP, TESTS_MATERIAL_SAMPLING_COMP,
};
use vkrt::stats::{chi_square_p, sidak};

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

fn furnace(program: &Program, m: &Coated, degrees: f32) -> f64 {
    material_sampling::furnace(program, &params(MODE_FURNACE, degrees, m, 3))
}

#[test]
fn a_clearcoat_never_adds_energy() {
    let Some(gpu) = common::gpu("a_clearcoat_never_adds_energy") else {
        return;
    };
    let shipped = Program::new(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_COMP);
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
                        let albedo = furnace(&shipped, &m, degrees);
                        // 4096 x 256 samples of weights near 1: a standard error near 1e-3.
                        assert!(albedo <= 1.0 + 5e-3, "{m:?} at {degrees}: albedo {albedo}");
                        println!("{m:?} at {degrees}: albedo {albedo:.4}");
                    }
                }
            }
        }
    }
    // The planted coat that leaves the base untouched: a smooth white metal under a smooth
    // coat at 80 degrees reflects about 1 + the coat's Fresnel.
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
    let shipped = furnace(&shipped, &m, 80.0);
    println!("white metal under a coat at 80 degrees: albedo {shipped:.4}, planted without layering {planted:.4}");
    assert!(
        planted > 1.0 + 5e-3,
        "the furnace passed a coat without layering (albedo {planted})"
    );
    gpu.assert_no_validation_messages();
}
