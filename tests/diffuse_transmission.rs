//! KHR_materials_diffuse_transmission: the Lambert transmission lobe of lib/bsdf.glsl through the
//! GLSL itself (shaders_glsl/tests/material_sampling_body.glsl) against an f64 model written here
//! from the extension (the diffuse base under the specular layer split into (1 - factor) base
//! colour reflected and factor colour transmitted, over tests/support/material_f64.rs's glTF
//! base), and through the path tracer against a closed form:
//! - chi-square fits of bsdf_sample() over both hemispheres against the mixture pdf in f64, 1e6
//!   samples, 0.01 with a Sidak correction; per sample the GLSL's pdf and f match the model, and
//!   bsdf_sample's pdf and weight are bsdf_pdf and bsdf_eval / bsdf_pdf (MIS), also where rough
//!   glass shares the far side; a planted sampler that draws the far side uniformly while its
//!   pdf says cosine is rejected;
//! - white furnaces: with white colours the total is the opaque base's, within z se + 5e-4; a
//!   planted lobe that takes its share before the specular layer fails from above;
//! - a glTF quad with the extension and both textures in a uniform environment renders
//!   (1 - t) base + t colour (specular 0, the closed form); a planted integrator whose light
//!   sampling ignores the far side (MIS then under-weights what BSDF sampling finds there) is
//!   rejected.

use crate::common;

use crate::ggx_f64;
use crate::lobe_bins;
use crate::material_f64;
use crate::material_sampling;
use common::compute::Program;

use crate::common::stats::{chi_square_p, sidak};
use crate::gltf_writer::{GltfWriter, LINEAR, REPEAT};
use ggx_f64::{g1, ggx_d, normalize, V3};
use glam::{Mat4, Vec2, Vec3};
use lobe_bins::{expected_counts, reflected_counts, LobeMap, PHI_BINS, V_BINS};
use material_f64 as model;
use material_sampling::{FurnaceJudge, Params, MODE_FURNACE, MODE_LOBES, MODE_SAMPLE};
use serde_json::json;
use std::f64::consts::PI;
use std::sync::Arc;
use vkrt::gpu::Context;
use vkrt::render::Backend;
use vkrt::scene::gltf::{load, LoadOptions};
use vkrt::scene::Environment;
use vkrt::shaders::{
    Shader, TESTS_MATERIAL_SAMPLING_COMP, TESTS_MATERIAL_SAMPLING_DT_NO_LAYERING_COMP,
    TESTS_MATERIAL_SAMPLING_DT_UNIFORM_COMP, TESTS_TRACE_DT_NO_FAR_NEE_RGEN,
};

const N: u32 = 1_000_000;

#[derive(Clone, Copy, Debug)]
struct Translucent {
    base: [f32; 3],
    color: [f32; 3],
    factor: f32,
    specular: f32,
    roughness: f32,
    /// KHR_materials_transmission's factor (rough glass beside the diffuse transmission).
    transmission: f32,
}

fn params(mode: u32, degrees: f32, m: &Translucent, seed: u32) -> Params {
    let t = degrees.to_radians();
    Params {
        wo_roughness: [t.sin(), 0.0, t.cos(), m.roughness],
        base_metallic: [m.base[0], m.base[1], m.base[2], 0.0],
        ior_eta_transmission_specular: [1.5, 1.5, m.transmission, m.specular],
        coat: [0.0; 4],
        sheen: [0.0; 4],
        anisotropy: [0.0; 4],
        diffuse_transmission: [m.color[0], m.color[1], m.color[2], m.factor],
        mode,
        variant: seed % 2,
        thin: 1,
        seed,
    }
}

/// The opaque glTF base the reflection is: the base colour's share (1 - factor) of it.
fn reflecting(m: &Translucent) -> model::Material {
    model::Material {
        base: m.base.map(|c| (1.0 - m.factor as f64) * c as f64),
        metallic: 0.0,
        specular_color: [1.0; 3],
        specular: m.specular as f64,
        roughness: m.roughness as f64,
        ior: 1.5,
    }
}

/// The transmission lobe's albedo: the colour's share of what the specular bound leaves.
fn transmitted_albedo(m: &Translucent, cos_o: f64) -> V3 {
    let f0 = model::dielectric_f0(&reflecting(m), model::Variant::Exact);
    std::array::from_fn(|c| {
        let under = (1.0 - model::albedo_bound(f0[c], m.specular as f64, cos_o)).max(0.0);
        under * m.factor as f64 * m.color[c] as f64
    })
}

/// The lobe probabilities bsdf.glsl gives (opaque materials): each lobe's estimated albedo
/// summed over channels, over all of them.
fn lobe_probabilities(m: &Translucent, cos_o: f64) -> (f64, f64) {
    let r = reflecting(m);
    let f0 = model::dielectric_f0(&r, model::Variant::Exact);
    let diffuse = model::diffuse_albedo(&r, cos_o, model::Variant::Exact);
    let dt = transmitted_albedo(m, cos_o);
    let w_spec: f64 = (0..3)
        .map(|c| model::albedo_bound(f0[c], r.specular, cos_o))
        .sum();
    let (w_diffuse, w_dt): (f64, f64) = (diffuse.iter().sum(), dt.iter().sum());
    let sum = w_spec + w_diffuse + w_dt;
    (w_spec / sum, w_dt / sum)
}

/// bsdf_pdf and the red of bsdf_eval (f |cos_i|) in f64.
fn model_pdf_f(m: &Translucent, wo: V3, wi: V3) -> (f64, f64) {
    let (p_spec, p_dt) = lobe_probabilities(m, wo[2]);
    if wi[2] < 0.0 {
        let cos = -wi[2];
        return (p_dt * cos / PI, transmitted_albedo(m, wo[2])[0] * cos / PI);
    }
    let r = reflecting(m);
    let a = model::alpha(r.roughness);
    let h = normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]);
    let pdf = p_spec * g1(wo, a) * ggx_d(h, a) / (4.0 * wo[2]) + (1.0 - p_spec - p_dt) * wi[2] / PI;
    (pdf, model::eval_cos(&r, wo, wi, model::Variant::Exact)[0])
}

fn relative_error(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-30)
}

struct Fit {
    p: f64,
    p_dt: f64,
    worst_model: f64,
    worst_mis: f64,
}

/// Samples binned by half vector above (matched to the lobe) and by direction below.
fn fit(ctx: &Arc<Context>, shader: &Shader, m: &Translucent, degrees: f32, seed: u32) -> Fit {
    let program = Program::new(ctx, shader);
    let lobes = program.draw(&params(MODE_LOBES, degrees, m, seed), 2);
    let records = program.draw(&params(MODE_SAMPLE, degrees, m, seed), 3 * N);
    let t = (degrees as f64).to_radians();
    let wo = [t.sin(), 0.0, t.cos()];
    let glass = m.transmission > 0.0;
    let above = LobeMap {
        alpha: model::alpha(m.roughness as f64),
    };
    let below = LobeMap { alpha: 1.0 };
    let bins = V_BINS * PHI_BINS;
    let mut hist = vec![0u64; 2 * bins + 1];
    let (mut worst_model, mut worst_mis) = (0.0f64, 0.0f64);
    for r in records.chunks_exact(3) {
        if r[0][3] == 0.0 {
            hist[2 * bins] += 1;
            continue;
        }
        let wi = [r[0][0] as f64, r[0][1] as f64, r[0][2] as f64];
        assert_eq!(
            r[0][3] == 2.0,
            wi[2] < 0.0,
            "the transmitted flag at {wi:?}"
        );
        let (pdf_sampled, pdf_eval) = (r[1][3] as f64, r[2][3] as f64);
        worst_mis = worst_mis.max(relative_error(pdf_sampled, pdf_eval));
        for (weight, eval) in r[1][..3].iter().zip(&r[2][..3]) {
            let want = *eval as f64 / pdf_eval;
            worst_mis = worst_mis.max((*weight as f64 - want).abs() / want.max(1e-3));
        }
        if !glass {
            let (pdf, f) = model_pdf_f(m, wo, wi);
            worst_model = worst_model
                .max(relative_error(pdf_eval, pdf))
                .max((r[2][0] as f64 - f).abs() / f.max(1e-2));
        }
        hist[if wi[2] > 0.0 {
            above.bin(normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]))
        } else {
            bins + below.bin([wi[0], wi[1], -wi[2]])
        }] += 1;
    }
    // Glass has no f64 model here: its samples check MIS consistency only.
    let p = if glass {
        1.0
    } else {
        // (reflected_counts evaluates the pdf wherever its quadrature lands, below the horizon
        // too: only the reflection's share belongs to these bins.)
        let reflected_pdf = |wi: V3| {
            if wi[2] > 0.0 {
                model_pdf_f(m, wo, wi).0
            } else {
                0.0
            }
        };
        let mut expected = reflected_counts(&|v, phi| above.dir(v, phi), wo, &reflected_pdf, N);
        expected.pop();
        let p_dt = lobe_probabilities(m, wo[2]).1;
        let density = |v: f64, phi: f64| {
            let (d, jac) = below.dir(v, phi);
            p_dt * d[2] / PI * jac
        };
        expected.extend(expected_counts(&density, &|_, _| true, N));
        // One remainder (failed samples) for both hemispheres.
        expected.pop();
        let total: f64 = expected.iter().sum();
        expected.push((N as f64 - total).max(1e-3));
        chi_square_p(&hist, &expected)
    };
    Fit {
        p,
        p_dt: lobes[1][0] as f64,
        worst_model,
        worst_mis,
    }
}

const MATERIALS: [Translucent; 4] = [
    Translucent {
        base: [0.8, 0.5, 0.3],
        color: [0.3, 0.9, 0.6],
        factor: 0.6,
        specular: 1.0,
        roughness: 0.4,
        transmission: 0.0,
    },
    Translucent {
        base: [0.2; 3],
        color: [1.0; 3],
        factor: 1.0,
        specular: 1.0,
        roughness: 0.8,
        transmission: 0.0,
    },
    Translucent {
        base: [0.5, 0.5, 0.5],
        color: [0.9, 0.4, 0.4],
        factor: 0.5,
        specular: 0.0,
        roughness: 1.0,
        transmission: 0.0,
    },
    Translucent {
        base: [0.7, 0.7, 0.9],
        color: [0.8, 0.6, 0.4],
        factor: 0.5,
        specular: 1.0,
        roughness: 0.5,
        transmission: 0.5,
    },
];
const DEGREES: [f32; 3] = [0.0, 45.0, 80.0];

#[test]
fn diffuse_transmission_sampling_fits_its_pdf_and_agrees_with_eval() {
    let Some(gpu) = common::gpu("diffuse_transmission_sampling_fits_its_pdf_and_agrees_with_eval")
    else {
        return;
    };
    let alpha = sidak(0.01, 3 * DEGREES.len());
    let mut failures = Vec::new();
    for (i, m) in MATERIALS.iter().enumerate() {
        // The glass case checks MIS consistency only, which one view covers.
        let degrees_of: &[f32] = if m.transmission > 0.0 {
            &[45.0]
        } else {
            &DEGREES
        };
        for (j, &degrees) in degrees_of.iter().enumerate() {
            let f = fit(
                &gpu.ctx,
                &TESTS_MATERIAL_SAMPLING_COMP,
                m,
                degrees,
                (21 + 3 * i + j) as u32,
            );
            println!(
                "{m:?} at {degrees}: p {:.3e}, p_dt {:.3}, model {:.1e}, MIS {:.1e}",
                f.p, f.p_dt, f.worst_model, f.worst_mis
            );
            assert!(f.p_dt > 0.0, "{m:?}: the transmission is never sampled");
            if f.p < alpha || f.worst_model > 1e-3 || f.worst_mis > 1e-3 {
                failures.push(format!("{m:?} at {degrees}"));
            }
        }
    }
    let planted = fit(
        &gpu.ctx,
        &TESTS_MATERIAL_SAMPLING_DT_UNIFORM_COMP,
        &MATERIALS[0],
        45.0,
        5,
    );
    println!("planted uniform transmission: p {:.3e}", planted.p);
    gpu.assert_no_validation_messages();
    assert!(failures.is_empty(), "rejected: {failures:?}");
    assert!(
        planted.p < alpha,
        "the fit passed a transmission sampler that is not its pdf (p {})",
        planted.p
    );
}

// ---------------------------------------------------------------------------------------------
// Furnace

/// The total albedo (red) of a translucent material: the opaque base of colour
/// (1 - factor) base + factor colour (bsdf.glsl layers both under the one specular bound).
fn expected_albedo(m: &Translucent, cos_o: f64) -> f64 {
    let mut base = reflecting(m);
    base.base[0] += m.factor as f64 * m.color[0] as f64;
    let lobe = model::lobe_albedo(cos_o, model::alpha(base.roughness), model::Variant::Exact);
    model::directional_albedo(&base, lobe, cos_o, model::Variant::Exact)[0]
}

const FURNACE_FACTORS: [f32; 2] = [0.3, 1.0];
const FURNACE_ROUGHNESS: [f32; 2] = [0.2, 0.7];
const FURNACE_DEGREES: [f32; 3] = [0.0, 60.0, 85.0];

fn white(factor: f32, roughness: f32) -> Translucent {
    Translucent {
        base: [1.0; 3],
        color: [1.0; 3],
        factor,
        specular: 1.0,
        roughness,
        transmission: 0.0,
    }
}

#[test]
fn white_translucent_furnaces_match_the_opaque_base() {
    let Some(gpu) = common::gpu("white_translucent_furnaces_match_the_opaque_base") else {
        return;
    };
    let program = Program::new(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_COMP);
    let cases = FURNACE_FACTORS.len() * FURNACE_ROUGHNESS.len() * FURNACE_DEGREES.len();
    let mut judge = FurnaceJudge::new(0.01, cases, 5e-4);
    let mut seed = 100;
    for &factor in &FURNACE_FACTORS {
        for &roughness in &FURNACE_ROUGHNESS {
            for &degrees in &FURNACE_DEGREES {
                let m = white(factor, roughness);
                seed += 1;
                let estimate = material_sampling::furnace_estimate(
                    &program,
                    &params(MODE_FURNACE, degrees, &m, seed),
                );
                let cos_o = degrees.to_radians().cos() as f64;
                judge.case(
                    &format!("factor {factor} roughness {roughness} at {degrees}"),
                    estimate,
                    expected_albedo(&m, cos_o),
                );
            }
        }
    }
    let planted = Program::new(&gpu.ctx, &TESTS_MATERIAL_SAMPLING_DT_NO_LAYERING_COMP);
    let m = white(1.0, 0.2);
    let estimate =
        material_sampling::furnace_estimate(&planted, &params(MODE_FURNACE, 85.0, &m, 7));
    let j = judge.planted(
        "transmission not under the specular layer",
        estimate,
        expected_albedo(&m, 85f32.to_radians().cos() as f64),
    );
    assert!(
        j.estimate.mean > 1.0,
        "the planted lobe should gain energy: {j:?}"
    );
    gpu.assert_no_validation_messages();
    judge.assert_shipped_cases_passed();
}

// ---------------------------------------------------------------------------------------------
// Through the path tracer

fn srgb_to_linear(c: u8) -> f64 {
    let c = c as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

const QUAD_BASE: [f32; 3] = [0.8, 0.2, 0.2];
const QUAD_COLOR: [f32; 3] = [0.2, 0.9, 0.4];
const QUAD_FACTOR: f32 = 0.9;
/// The factor texture's alpha (its rgb are 0: reading the wrong channel gives no transmission).
const FACTOR_TEXEL: [u8; 4] = [0, 0, 0, 170];
const COLOR_TEXEL: [u8; 4] = [255, 160, 255, 0];

/// A thin quad filling an orthographic view, specular 0, with both textures (1 x 1).
fn quad_gltf() -> GltfWriter {
    let mut w = GltfWriter::new();
    w.use_extension("KHR_materials_diffuse_transmission", true);
    w.use_extension("KHR_materials_specular", false);
    let sampler = w.sampler(LINEAR, LINEAR, REPEAT, REPEAT);
    let factor_image = w.png_image(1, 1, &FACTOR_TEXEL);
    let color_image = w.png_image(1, 1, &COLOR_TEXEL);
    let factor_tex = w.texture(factor_image, sampler);
    let color_tex = w.texture(color_image, sampler);
    let material = w.add(
        "materials",
        json!({
            "pbrMetallicRoughness": {
                "baseColorFactor": [QUAD_BASE[0], QUAD_BASE[1], QUAD_BASE[2], 1.0],
                "metallicFactor": 0.0,
                "roughnessFactor": 1.0,
            },
            "extensions": {
                "KHR_materials_specular": { "specularFactor": 0.0 },
                "KHR_materials_diffuse_transmission": {
                    "diffuseTransmissionFactor": QUAD_FACTOR,
                    "diffuseTransmissionTexture": { "index": factor_tex },
                    "diffuseTransmissionColorFactor": QUAD_COLOR,
                    "diffuseTransmissionColorTexture": { "index": color_tex },
                },
            },
        }),
    );
    let p = [
        Vec3::new(-2.0, -2.0, 0.0),
        Vec3::new(2.0, -2.0, 0.0),
        Vec3::new(2.0, 2.0, 0.0),
        Vec3::new(-2.0, 2.0, 0.0),
    ];
    let mesh = w.quad_mesh(p, Vec3::Z, [Vec2::ZERO; 4], None, material);
    let quad = w.node(json!({ "mesh": mesh }));
    let camera = w.orthographic_camera(1.0, 1.0, &Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)));
    w.scene(&[quad, camera]);
    w
}

/// (1 - t) base + t colour in a uniform environment of radiance 1: all the light reaching the
/// quad, from either side, is 1.
fn quad_expected() -> [f64; 3] {
    let t = QUAD_FACTOR as f64 * FACTOR_TEXEL[3] as f64 / 255.0;
    std::array::from_fn(|c| {
        let color = QUAD_COLOR[c] as f64 * srgb_to_linear(COLOR_TEXEL[c]);
        (1.0 - t) * QUAD_BASE[c] as f64 + t * color
    })
}

#[test]
fn a_translucent_quad_in_a_furnace_renders_the_closed_form() {
    let Some(gpu) = common::gpu("a_translucent_quad_in_a_furnace_renders_the_closed_form") else {
        return;
    };
    let dir = crate::common::cli::temp_dir("diffuse-transmission");
    let path = dir.join("quad.gltf");
    quad_gltf().write_embedded(&path);
    let mut scene = load(&path, &LoadOptions::default()).expect("the quad loads");
    scene.environment = Environment::Uniform(Vec3::ONE);
    let expected = quad_expected();
    let mut settings = common::settings(16, 16, 2, 3);
    settings.backend = Backend::Pipeline;
    let rgba = common::render(&gpu.ctx, &scene, settings, 256);
    common::assert_converges_to(&rgba, expected, 4.0, "translucent quad");
    let mut planted = common::settings(16, 16, 2, 3);
    planted.backend = Backend::Pipeline;
    planted.raygen_override = Some(&TESTS_TRACE_DT_NO_FAR_NEE_RGEN);
    let rgba = common::render(&gpu.ctx, &scene, planted, 256);
    let missed = (0..3).any(|c| common::converges_in_channel(&rgba, c, expected[c], 4.0).is_err());
    println!(
        "planted: mean red {:.4}",
        common::mean_and_standard_error(&rgba, 0).0
    );
    gpu.assert_no_validation_messages();
    assert!(
        missed,
        "the furnace passed an integrator that ignores lights on the far side"
    );
}
