//! The glTF BSDF of shaders_glsl/lib/bsdf.glsl and ggx.glsl, tested through the GLSL itself
//! (shaders_glsl/tests/bsdf_sampling.comp):
//! - chi-square fits (the method of pbrt-v4's bsdfs_test and Mitsuba 3's chi2.py: 1e6 samples,
//!   bins expected under 5 pooled, significance 0.01 with a Sidak correction over every fit in this
//!   file) of both GGX visible-normal samplers against vndf_pdf, and of bsdf_sample() against the
//!   combined pdf, both mirrored here in f64 and integrated over each bin;
//! - per sample, that bsdf_sample's pdf and weight equal bsdf_pdf and bsdf_eval / bsdf_pdf (MIS);
//! - a planted sampler bug (no G1) that the same chi-square must reject;
//! - white furnaces: GGX with F = 1 against f64 quadrature; the full BSDF at most 1 and, two-sided,
//!   equal to the directional albedo of the independent model (tests/support/material_f64.rs),
//!   with the model's planted G1-for-G2 and F0-from-ior-1.4 variants rejected by the same
//!   comparison; specular 0 is exactly Lambert; and (CPU) that ggx_albedo_bound() in ggx.glsl
//!   really bounds the albedo;
//! - bsdf_eval and bsdf_pdf at 32768 random (wo, wi, material) points against that model to f32
//!   accuracy, and the same comparison rejecting its two planted variants.
//!
//! The f64 mirror of the pdf below (used for the chi-square bins) follows the GLSL; the model in
//! tests/support/material_f64.rs is written from the specifications instead and is the reference
//! for values.
//!
//! Binning: directions map to (v, phi) with tan^2(theta) = alpha^2 (1/(1-v)^2 - 1), the inverse CDF
//! of the GGX D(m) cos(theta_m) measure squeezed towards the horizon so its density stays bounded;
//! bins are as fine as the lobe is narrow at every alpha. Full-BSDF samples wi are binned by their
//! half vector h = normalize(wo + wi) in the same map, so the specular peak spreads over many bins.

use crate::common;
use crate::lobe_bins;
use crate::material_f64;

use crate::common::stats::{chi_square_p, gamma_q, sidak};
use ash::vk;
use lobe_bins::{bin_integrals, LobeMap, PHI_BINS, V_BINS};
use material_f64 as model;
use std::f64::consts::PI;
use std::sync::Arc;
use std::sync::OnceLock;
use std::time::Instant;
use vkrt::gpu::commands::{memory_barrier, one_shot, Access};
use vkrt::gpu::descriptors::DescriptorSet;
use vkrt::gpu::memory::{Buffer, Location};
use vkrt::gpu::pipeline::ComputePipeline;
use vkrt::gpu::Context;
use vkrt::shaders::TESTS_BSDF_SAMPLING_COMP;

const N: u32 = 1_000_000;

// Mirrors of the shader's constants.
const MODE_VNDF: u32 = 0;
const MODE_BSDF: u32 = 1;
const MODE_FURNACE: u32 = 2;
const MODE_EVAL: u32 = 3;
const VNDF_HEITZ: u32 = 0;
const VNDF_CAPS: u32 = 1;
const VNDF_PLANTED_NO_G1: u32 = 2;
const ALPHA_MIN: f64 = 1e-3;
const FURNACE_ROUGHNESS: [f64; 6] = [0.0, 0.1, 0.25, 0.5, 0.75, 1.0];
const FURNACE_DEGREES: [f64; 6] = [0.0, 30.0, 60.0, 75.0, 85.0, 89.0];
const FURNACE_SAMPLES: usize = 64;
/// Invocations per furnace cell; each averages FURNACE_SAMPLES samples.
const FURNACE_PER_CELL: usize = 2048;

const VNDF_ALPHAS: [f32; 4] = [0.05, 0.2, 0.5, 1.0];
const VNDF_DEGREES: [f32; 4] = [0.0, 30.0, 60.0, 85.0];
const BSDF_DEGREES: [f32; 3] = [0.0, 45.0, 80.0];

/// Every chi-square fit expected to pass, for the Sidak correction: 2 variants x 4 alphas x
/// 4 angles of VNDF, and each material at each angle of the full BSDF.
const CASES: usize =
    2 * VNDF_ALPHAS.len() * VNDF_DEGREES.len() + MATERIALS.len() * BSDF_DEGREES.len();

fn significance() -> f64 {
    1.0 - (1.0 - 0.01f64).powf(1.0 / CASES as f64)
}

#[derive(Clone, Copy, Debug)]
struct Material {
    name: &'static str,
    base: [f32; 3],
    metallic: f32,
    specular_color: [f32; 3],
    specular: f32,
    roughness: f32,
    ior: f32,
}

const fn dielectric(name: &'static str, base: [f32; 3], roughness: f32) -> Material {
    Material {
        name,
        base,
        metallic: 0.0,
        specular_color: [1.0; 3],
        specular: 1.0,
        roughness,
        ior: 1.5,
    }
}

const MATERIALS: [Material; 7] = [
    dielectric("rough dielectric", [0.8, 0.5, 0.3], 0.6),
    dielectric("smooth dielectric", [0.2, 0.4, 0.8], 0.15),
    Material {
        metallic: 1.0,
        ..dielectric("rough metal", [0.95, 0.64, 0.54], 0.4)
    },
    Material {
        metallic: 1.0,
        ..dielectric("mirror metal (roughness 0)", [0.9, 0.9, 0.9], 0.0)
    },
    Material {
        metallic: 0.5,
        ..dielectric("metallic 0.5", [0.9, 0.9, 0.3], 0.3)
    },
    Material {
        specular: 0.0,
        ..dielectric("specular 0", [0.7, 0.6, 0.5], 0.5)
    },
    Material {
        specular_color: [1.0, 0.2, 0.2],
        specular: 0.8,
        ior: 1.8,
        ..dielectric("tinted specular", [0.1, 0.1, 0.1], 0.25)
    },
];

// ---------------------------------------------------------------------------------------------
// Dispatch

#[derive(Clone, Copy)]
struct Params {
    wo: [f32; 3],
    alpha: f32,
    material: Material,
    mode: u32,
    variant: u32,
    count: u32,
    seed: u32,
}

impl Params {
    fn words(&self) -> [u32; 20] {
        let m = &self.material;
        let f = [
            self.wo[0],
            self.wo[1],
            self.wo[2],
            self.alpha,
            m.base[0],
            m.base[1],
            m.base[2],
            m.metallic,
            m.specular_color[0],
            m.specular_color[1],
            m.specular_color[2],
            m.specular,
            m.roughness,
            m.ior,
            0.0,
            0.0,
        ];
        let mut w = [0u32; 20];
        for (dst, src) in w.iter_mut().zip(f) {
            *dst = src.to_bits();
        }
        w[16..].copy_from_slice(&[self.mode, self.variant, self.count, self.seed]);
        w
    }
}

/// One record per invocation: four vec4s (see the shader).
type Record = [[f32; 4]; 4];

struct Harness {
    ctx: Arc<Context>,
    pipeline: ComputePipeline,
    buffer: Buffer,
    /// MODE_EVAL's input points; bound in every mode (a binding the shader declares must be).
    points: Buffer,
    points_capacity: u32,
    set: DescriptorSet,
    capacity: u32,
}

/// Bytes of one MODE_EVAL input point: four vec4s.
const POINT_BYTES: u64 = 64;

impl Harness {
    fn new(ctx: &Arc<Context>, capacity: u32) -> Harness {
        Harness::with_points(ctx, capacity, 1)
    }

    fn with_points(ctx: &Arc<Context>, capacity: u32, points_capacity: u32) -> Harness {
        let shader = &TESTS_BSDF_SAMPLING_COMP;
        let pipeline = ComputePipeline::new(
            ctx,
            shader.spirv,
            &shader.layout,
            "tests/bsdf_sampling.comp",
        )
        .expect("pipeline");
        let buffer = Buffer::new(
            ctx,
            capacity as u64 * 64,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Location::Readback,
            "bsdf records",
        )
        .expect("buffer");
        let points = Buffer::new(
            ctx,
            points_capacity as u64 * POINT_BYTES,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Location::Upload,
            "bsdf eval points",
        )
        .expect("points buffer");
        let set = DescriptorSet::new(ctx, &pipeline.layout, 2, "bsdf sampling set").expect("set");
        set.write_buffer(0, &buffer).expect("write");
        set.write_buffer(1, &points).expect("write points");
        Harness {
            ctx: ctx.clone(),
            pipeline,
            buffer,
            points,
            points_capacity,
            set,
            capacity,
        }
    }

    /// bsdf_eval, bsdf_pdf and the lobe probability at each point, by MODE_EVAL.
    fn eval_points(&mut self, points: &[EvalPoint]) -> Vec<EvalResult> {
        let n = points.len() as u32;
        assert!(n <= self.points_capacity && n <= self.capacity);
        let words: Vec<[f32; 16]> = points.iter().map(EvalPoint::words).collect();
        self.points.write(0, &words).expect("write points");
        let records = self.run(&Params {
            wo: [0.0, 0.0, 1.0],
            alpha: 0.0,
            material: MATERIALS[0],
            mode: MODE_EVAL,
            variant: 0,
            count: n,
            seed: 0,
        });
        records
            .iter()
            .map(|r| EvalResult {
                eval: [r[0][0], r[0][1], r[0][2]],
                pdf: r[0][3],
                p_spec: r[1][0],
                fused: r[2],
            })
            .collect()
    }

    fn run(&self, params: &Params) -> Vec<Record> {
        assert!(params.count <= self.capacity);
        let ctx = &self.ctx;
        let words = params.words();
        one_shot(ctx, |cmd| unsafe {
            ctx.device
                .cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.pipeline.raw);
            ctx.device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                self.pipeline.layout.raw,
                2,
                &[self.set.raw],
                &[],
            );
            ctx.device.cmd_push_constants(
                cmd,
                self.pipeline.layout.raw,
                self.pipeline.layout.push_stages,
                0,
                bytemuck::cast_slice(&words),
            );
            ctx.device
                .cmd_dispatch(cmd, params.count.div_ceil(64), 1, 1);
            memory_barrier(ctx, cmd, Access::COMPUTE_WRITE, Access::HOST_READ);
        })
        .expect("dispatch");
        let flat: Vec<[f32; 4]> = self
            .buffer
            .read(0, params.count as usize * 4)
            .expect("read");
        flat.chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect()
    }
}

fn view(degrees: f32) -> [f32; 3] {
    let t = degrees.to_radians();
    [t.sin(), 0.0, t.cos()]
}

// ---------------------------------------------------------------------------------------------
// The GGX model in f64, mirroring lib/ggx.glsl and lib/bsdf.glsl

type V3 = [f64; 3];

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalize(a: V3) -> V3 {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

fn v64(a: [f32; 3]) -> V3 {
    [a[0] as f64, a[1] as f64, a[2] as f64]
}

fn alpha_of(roughness: f32) -> f64 {
    (roughness as f64 * roughness as f64).max(ALPHA_MIN)
}

fn lambda(v: V3, a: f64) -> f64 {
    let x = a * a * (v[0] * v[0] + v[1] * v[1]) / (v[2] * v[2]);
    x / (2.0 * (1.0 + (1.0 + x).sqrt()))
}

fn g1(v: V3, a: f64) -> f64 {
    if v[2] <= 0.0 {
        return 0.0;
    }
    1.0 / (1.0 + lambda(v, a))
}

fn ggx_d(m: V3, a: f64) -> f64 {
    if m[2] <= 0.0 {
        return 0.0;
    }
    let k = (m[0] * m[0] + m[1] * m[1]) / (a * a) + m[2] * m[2];
    1.0 / (PI * a * a * k * k)
}

fn vndf_pdf(wo: V3, m: V3, a: f64) -> f64 {
    g1(wo, a) * dot(wo, m).max(0.0) * ggx_d(m, a) / wo[2]
}

/// The pdf of bsdf_sample() given its lobe probability: VNDF-reflected and cosine lobes.
fn bsdf_pdf(wo: V3, wi: V3, a: f64, p_spec: f64) -> f64 {
    if wo[2] <= 0.0 || wi[2] <= 0.0 {
        return 0.0;
    }
    let h = normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]);
    let spec = g1(wo, a) * ggx_d(h, a) / (4.0 * wo[2]);
    p_spec * spec + (1.0 - p_spec) * wi[2] / PI
}

fn reflect(wo: V3, h: V3) -> V3 {
    let c = dot(wo, h);
    [
        2.0 * c * h[0] - wo[0],
        2.0 * c * h[1] - wo[1],
        2.0 * c * h[2] - wo[2],
    ]
}

// ---------------------------------------------------------------------------------------------
// The lobe-matched map, binning and bin integrals

// (tests/support/lobe_bins.rs)

fn relative_error(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-30)
}

// ---------------------------------------------------------------------------------------------
// 1. Visible-normal sampling

/// Draws m with one VNDF variant and returns the chi-square p-value of its (v, phi) histogram
/// against vndf_pdf integrated over the bins; also checks every sample and its GLSL pdf.
fn vndf_fit(h: &Harness, variant: u32, alpha: f32, degrees: f32, seed: u32) -> f64 {
    let wo32 = view(degrees);
    let records = h.run(&Params {
        wo: wo32,
        alpha,
        material: MATERIALS[0],
        mode: MODE_VNDF,
        variant,
        count: N,
        seed,
    });
    let (wo, a) = (v64(wo32), alpha as f64);
    let map = LobeMap { alpha: a };
    let mut hist = vec![0u64; V_BINS * PHI_BINS];
    let mut worst_pdf = 0.0f64;
    for r in &records {
        let m = v64([r[0][0], r[0][1], r[0][2]]);
        assert!(
            (dot(m, m).sqrt() - 1.0).abs() < 1e-5 && m[2] >= 0.0,
            "variant {variant}: bad normal {m:?}"
        );
        if variant != VNDF_PLANTED_NO_G1 {
            assert!(
                dot(wo, m) > -1e-6,
                "variant {variant}: invisible normal {m:?} for {wo:?}"
            );
            let want = vndf_pdf(wo, m, a);
            if want > 1e-6 {
                worst_pdf = worst_pdf.max(relative_error(r[1][0] as f64, want));
            }
        }
        if m[2] > 0.0 {
            hist[map.bin(m)] += 1;
        }
    }
    assert!(
        worst_pdf < 1e-3,
        "GLSL vndf_pdf differs from the f64 mirror by {worst_pdf:.2e} (relative)"
    );
    let f = |v: f64, phi: f64| {
        let (m, jac) = map.dir(v, phi);
        vndf_pdf(wo, m, a) * jac
    };
    let inside = |v: f64, phi: f64| dot(wo, map.dir(v, phi).0) > 0.0;
    let integrals = bin_integrals(&f, &inside);
    let total: f64 = integrals.iter().sum();
    assert!(
        (total - 1.0).abs() < 1e-4,
        "vndf_pdf integrates to {total} over the hemisphere (alpha {alpha}, {degrees} deg)"
    );
    let expected: Vec<f64> = integrals.iter().map(|p| p * N as f64).collect();
    chi_square_p(&hist, &expected)
}

#[test]
fn vndf_sampling_fits_the_visible_normal_pdf() {
    let Some(gpu) = common::gpu("vndf_sampling_fits_the_visible_normal_pdf") else {
        return;
    };
    let start = Instant::now();
    let h = Harness::new(&gpu.ctx, N);
    let mut failures = Vec::new();
    let mut seed = 100;
    for (variant, name) in [(VNDF_HEITZ, "Heitz 2018"), (VNDF_CAPS, "spherical caps")] {
        for alpha in VNDF_ALPHAS {
            for degrees in VNDF_DEGREES {
                seed += 1;
                let p = vndf_fit(&h, variant, alpha, degrees, seed);
                println!("VNDF {name:14} alpha {alpha:4} view {degrees:2} deg: p = {p:.3e}");
                if p <= significance() {
                    failures.push(format!("{name} alpha {alpha} {degrees} deg: p = {p:.3e}"));
                }
            }
        }
    }
    println!(
        "significance {:.3e} (Sidak over {CASES}); {:.1} s",
        significance(),
        start.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "VNDF fits rejected: {failures:#?}");
}

#[test]
fn vndf_chi_square_rejects_a_sampler_without_g1() {
    let Some(gpu) = common::gpu("vndf_chi_square_rejects_a_sampler_without_g1") else {
        return;
    };
    let h = Harness::new(&gpu.ctx, N);
    // D(m) cos(theta_m) equals the visible-normal density only at normal incidence; away from it
    // the missing G1(wo) max(0, wo.m) / wo.z must be plain to the same test.
    for (alpha, degrees) in [(0.5, 60.0), (0.2, 30.0), (1.0, 85.0)] {
        let p = vndf_fit(&h, VNDF_PLANTED_NO_G1, alpha, degrees, 7);
        println!("planted no-G1 sampler, alpha {alpha}, {degrees} deg: p = {p:.3e}");
        assert!(
            p < 1e-12,
            "the chi-square test accepts a VNDF sampler without G1 (alpha {alpha}, {degrees} deg): p = {p:.3e}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 2. The full BSDF: distribution and MIS consistency

struct BsdfFit {
    p: f64,
    p_spec: f64,
    rejected: f64,
    worst_pdf: f64,
    worst_weight: f64,
    worst_mirror: f64,
}

fn bsdf_fit(h: &Harness, m: &Material, degrees: f32, variant: u32, seed: u32) -> BsdfFit {
    let wo32 = view(degrees);
    let records = h.run(&Params {
        wo: wo32,
        alpha: 0.0,
        material: *m,
        mode: MODE_BSDF,
        variant,
        count: N,
        seed,
    });
    let (wo, a) = (v64(wo32), alpha_of(m.roughness));
    let p_spec = records[0][3][3] as f64;
    let map = LobeMap { alpha: a };
    let mut hist = vec![0u64; V_BINS * PHI_BINS + 1];
    let (mut worst_pdf, mut worst_weight, mut worst_mirror) = (0.0f64, 0.0f64, 0.0f64);
    let lambert = m.specular == 0.0 && m.metallic == 0.0;
    for r in &records {
        assert_eq!(
            r[3][3] as f64, p_spec,
            "{}: p_spec varies between samples",
            m.name
        );
        if r[0][3] == 0.0 {
            hist[V_BINS * PHI_BINS] += 1;
            continue;
        }
        let wi = v64([r[0][0], r[0][1], r[0][2]]);
        let (weight, pdf) = ([r[1][0], r[1][1], r[1][2]], r[1][3] as f64);
        let (eval, pdf_eval) = ([r[2][0], r[2][1], r[2][2]], r[2][3] as f64);
        assert!(
            (dot(wi, wi).sqrt() - 1.0).abs() < 1e-5 && wi[2] > 0.0 && pdf > 0.0,
            "{}: bad sample wi {wi:?} pdf {pdf}",
            m.name
        );
        // MIS: the sampler's pdf and weight are the separately evaluated ones.
        worst_pdf = worst_pdf.max(relative_error(pdf, pdf_eval));
        for c in 0..3 {
            assert!(
                weight[c].is_finite() && weight[c] >= 0.0,
                "{}: weight {weight:?}",
                m.name
            );
            let want = eval[c] as f64 / pdf_eval;
            worst_weight = worst_weight.max((weight[c] as f64 - want).abs() / want.max(1e-3));
        }
        worst_mirror = worst_mirror.max(relative_error(pdf_eval, bsdf_pdf(wo, wi, a, p_spec)));
        if lambert {
            // specular 0 is exactly Lambert: the same float expression as base_color cos / pi.
            assert_eq!(
                [r[2][0], r[2][1], r[2][2]],
                [r[3][0], r[3][1], r[3][2]],
                "{}: eval is not exactly Lambert",
                m.name
            );
            assert!(
                relative_error(pdf, wi[2] / PI) < 1e-6,
                "{}: pdf {pdf} is not cos/pi",
                m.name
            );
            for c in 0..3 {
                let want = m.base[c] as f64 * wi[2] / PI;
                assert!(
                    relative_error(eval[c] as f64, want) < 1e-6,
                    "{}: eval {eval:?}",
                    m.name
                );
            }
        }
        let hv = normalize([wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]]);
        hist[map.bin(hv)] += 1;
    }
    // Density of h = normalize(wo + wi) over (v, phi): pdf(wi) |d wi / d h| = pdf(wi) 4 (wo.h).
    let f = |v: f64, phi: f64| {
        let (hv, jac) = map.dir(v, phi);
        let c = dot(wo, hv);
        if c <= 0.0 {
            return 0.0;
        }
        bsdf_pdf(wo, reflect(wo, hv), a, p_spec) * 4.0 * c * jac
    };
    let inside = |v: f64, phi: f64| {
        let hv = map.dir(v, phi).0;
        dot(wo, hv) > 0.0 && reflect(wo, hv)[2] > 0.0
    };
    let integrals = bin_integrals(&f, &inside);
    let total: f64 = integrals.iter().sum();
    let mut expected: Vec<f64> = integrals.iter().map(|p| p * N as f64).collect();
    // The specular lobe's samples reflected below the surface are returned as failures. Never
    // exactly zero: f32 rounding may reject a sample the exact sampler would not.
    expected.push((N as f64 * (1.0 - total)).max(1e-3));
    BsdfFit {
        p: chi_square_p(&hist, &expected),
        p_spec,
        rejected: hist[V_BINS * PHI_BINS] as f64 / N as f64,
        worst_pdf,
        worst_weight,
        worst_mirror,
    }
}

#[test]
fn bsdf_sampling_fits_bsdf_pdf_and_agrees_with_eval() {
    let Some(gpu) = common::gpu("bsdf_sampling_fits_bsdf_pdf_and_agrees_with_eval") else {
        return;
    };
    let start = Instant::now();
    let h = Harness::new(&gpu.ctx, N);
    let mut failures = Vec::new();
    let mut k = 0u32;
    for m in &MATERIALS {
        for degrees in BSDF_DEGREES {
            k += 1;
            // Alternate the VNDF variant: the distribution must be the same.
            let variant = if k.is_multiple_of(2) {
                VNDF_HEITZ
            } else {
                VNDF_CAPS
            };
            let fit = bsdf_fit(&h, m, degrees, variant, 1000 + k);
            println!(
                "BSDF {:27} view {degrees:2} deg (vndf {variant}): p = {:.3e}, p_spec {:.3}, rejected {:.4}, \
                 pdf vs bsdf_pdf {:.1e}, weight vs eval/pdf {:.1e}, bsdf_pdf vs f64 {:.1e}",
                m.name, fit.p, fit.p_spec, fit.rejected, fit.worst_pdf, fit.worst_weight, fit.worst_mirror
            );
            if fit.p <= significance() {
                failures.push(format!("{} {degrees} deg: p = {:.3e}", m.name, fit.p));
            }
            assert!(
                fit.worst_pdf < 1e-3 && fit.worst_weight < 1e-3,
                "{} {degrees} deg: sampled pdf/weight disagree with bsdf_pdf/bsdf_eval ({:.2e}, {:.2e})",
                m.name,
                fit.worst_pdf,
                fit.worst_weight
            );
            assert!(
                fit.worst_mirror < 2e-3,
                "{} {degrees} deg: GLSL bsdf_pdf differs from the f64 mirror by {:.2e}",
                m.name,
                fit.worst_mirror
            );
        }
    }
    println!(
        "significance {:.3e} (Sidak over {CASES}); {:.1} s",
        significance(),
        start.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "BSDF fits rejected: {failures:#?}");
}

// ---------------------------------------------------------------------------------------------
// 3. White furnaces

/// Mean and standard error per furnace cell of channel `c`, from the per-invocation means.
fn furnace_cells(records: &[Record], c: usize) -> Vec<(f64, f64)> {
    let cells = FURNACE_ROUGHNESS.len() * FURNACE_DEGREES.len();
    (0..cells)
        .map(|cell| {
            let xs: Vec<f64> = records
                .iter()
                .skip(cell)
                .step_by(cells)
                .map(|r| r[0][c] as f64)
                .collect();
            let n = xs.len() as f64;
            let mean = xs.iter().sum::<f64>() / n;
            let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
            (mean, (var / n).sqrt())
        })
        .collect()
}

fn furnace(h: &Harness, m: &Material, variant: u32, seed: u32) -> Vec<Record> {
    let count = (FURNACE_PER_CELL * FURNACE_ROUGHNESS.len() * FURNACE_DEGREES.len()) as u32;
    println!(
        "furnace {}: {} samples per cell",
        m.name,
        FURNACE_PER_CELL * FURNACE_SAMPLES
    );
    h.run(&Params {
        wo: [0.0, 0.0, 1.0],
        alpha: 0.0,
        material: *m,
        mode: MODE_FURNACE,
        variant,
        count,
        seed,
    })
}

#[test]
fn white_furnace_ggx_with_f_one_matches_quadrature() {
    let Some(gpu) = common::gpu("white_furnace_ggx_with_f_one_matches_quadrature") else {
        return;
    };
    // Metal with base 1: F0 = F90 = 1, so F = 1 and there is no diffuse lobe. The weight of a
    // sample is G2/G1 (or 0 below the surface): its mean is the single-scattering albedo.
    let metal = Material {
        metallic: 1.0,
        ..dielectric("white metal", [1.0; 3], 0.0)
    };
    let h = Harness::new(&gpu.ctx, (FURNACE_PER_CELL * 36) as u32);
    for (variant, seed) in [(VNDF_HEITZ, 11), (VNDF_CAPS, 12)] {
        let cells = furnace_cells(&furnace(&h, &metal, variant, seed), 0);
        for (k, &(mean, se)) in cells.iter().enumerate() {
            let (r, deg) = (
                FURNACE_ROUGHNESS[k % FURNACE_ROUGHNESS.len()],
                FURNACE_DEGREES[k / FURNACE_ROUGHNESS.len()],
            );
            let alpha = (r * r).max(ALPHA_MIN);
            let want = model::lobe_albedo(deg.to_radians().cos(), alpha, model::Variant::Exact).e1;
            let tol = 4.0 * se + 2e-5;
            println!(
                "furnace F=1 vndf {variant}: roughness {r:4} view {deg:2} deg: E = {mean:.5} +- {se:.1e}, quadrature {want:.5}"
            );
            assert!(
                mean <= 1.0 + tol,
                "E = {mean} > 1 (roughness {r}, {deg} deg)"
            );
            assert!(
                (mean - want).abs() <= tol,
                "E = {mean} +- {se:.1e} but quadrature gives {want} (roughness {r}, {deg} deg)"
            );
        }
    }
}

/// The materials of the full-BSDF furnace (the roughness comes from the furnace grid).
fn full_furnace_materials() -> [Material; 5] {
    let white = dielectric("white dielectric", [1.0; 3], 0.0);
    [
        white,
        Material {
            metallic: 0.5,
            name: "white, metallic 0.5",
            ..white
        },
        // F0 = 0, F90 = 1: all of the specular energy is the grazing Schlick term.
        Material {
            ior: 1.0,
            name: "ior 1 (F0 0, F90 1)",
            ..white
        },
        // F0 clamps to 1 in red: no diffuse left there.
        Material {
            ior: 3.0,
            specular_color: [4.0, 1.0, 0.25],
            name: "ior 3, specular colour (4, 1, 0.25)",
            ..white
        },
        Material {
            specular: 0.0,
            name: "specular 0",
            ..white
        },
    ]
}

/// One furnace cell's estimate: material, channel, roughness, view, mean and standard error.
#[derive(Clone, Copy, Debug)]
struct FurnaceCell {
    material: usize,
    channel: usize,
    roughness: f64,
    degrees: f64,
    mean: f64,
    se: f64,
}

/// The full-BSDF furnace on the GPU, once per test binary: the test and its planted control
/// judge the same estimates.
fn full_furnace(h: &Harness) -> &'static [FurnaceCell] {
    static CELLS: OnceLock<Vec<FurnaceCell>> = OnceLock::new();
    CELLS.get_or_init(|| {
        let mut out = Vec::new();
        for (i, m) in full_furnace_materials().iter().enumerate() {
            let records = furnace(h, m, i as u32 % 2, 20 + i as u32);
            for c in 0..3 {
                for (k, &(mean, se)) in furnace_cells(&records, c).iter().enumerate() {
                    out.push(FurnaceCell {
                        material: i,
                        channel: c,
                        roughness: FURNACE_ROUGHNESS[k % FURNACE_ROUGHNESS.len()],
                        degrees: FURNACE_DEGREES[k / FURNACE_ROUGHNESS.len()],
                        mean,
                        se,
                    });
                }
            }
        }
        out
    })
}

/// Two-sided family-wise significance of the furnace-vs-model comparison over all its cells.
const FURNACE_ALPHA: f64 = 0.01;

/// Cells whose estimate differs from the model's directional albedo (f64 quadrature) beyond
/// their noise: two-sided normal p-value (each cell averages 131072 samples) below the Sidak
/// level over all cells, the deviation first reduced by an absolute 2e-6 for the quadrature
/// (converged to 1e-8, tests/furnace_materials.rs) and f32 accumulation of the means (relative 1e-6 of values near 1). Returns
/// (failures, cells, largest |z|).
fn furnace_against_model(cells: &[FurnaceCell], variant: model::Variant) -> (usize, usize, f64) {
    let materials = full_furnace_materials();
    let level = sidak(FURNACE_ALPHA, cells.len());
    let mut lobes = std::collections::HashMap::new();
    let (mut failures, mut worst) = (0, 0.0f64);
    for cell in cells {
        let m = &materials[cell.material];
        let model_m = model::Material {
            base: v64(m.base),
            metallic: m.metallic as f64,
            specular_color: v64(m.specular_color),
            specular: m.specular as f64,
            roughness: cell.roughness,
            ior: m.ior as f64,
        };
        // The shader's own f32 view: cos(radians(degrees)) in f32.
        let cos_o = (cell.degrees as f32).to_radians().cos() as f64;
        let key = (cell.roughness.to_bits(), cell.degrees.to_bits());
        let lobe = *lobes
            .entry(key)
            .or_insert_with(|| model::lobe_albedo(cos_o, model::alpha(cell.roughness), variant));
        let want = model::directional_albedo(&model_m, lobe, cos_o, variant)[cell.channel];
        let deviation = ((cell.mean - want).abs() - 2e-6).max(0.0);
        let z = if cell.se > 0.0 {
            deviation / cell.se
        } else if deviation > 0.0 {
            f64::INFINITY
        } else {
            0.0
        };
        worst = worst.max(z);
        if gamma_q(0.5, 0.5 * z * z) < level {
            failures += 1;
            if failures <= 5 {
                println!(
                    "  {variant:?}: {} channel {} roughness {} view {} deg: E = {:.5} +- {:.1e}, model {want:.5} (z {z:.1})",
                    m.name, cell.channel, cell.roughness, cell.degrees, cell.mean, cell.se
                );
            }
        }
    }
    (failures, cells.len(), worst)
}

/// At most 1 (energy conservation), and not less than the material reflects: each cell against
/// the model's directional albedo, two-sided (the planted controls are in the next test).
#[test]
fn white_furnace_full_bsdf_reflects_at_most_one() {
    let Some(gpu) = common::gpu("white_furnace_full_bsdf_reflects_at_most_one") else {
        return;
    };
    let materials = full_furnace_materials();
    let h = Harness::new(&gpu.ctx, (FURNACE_PER_CELL * 36) as u32);
    let cells = full_furnace(&h);
    for (i, m) in materials.iter().enumerate() {
        let mut lowest = f64::MAX;
        for cell in cells.iter().filter(|c| c.material == i) {
            let (mean, se, c) = (cell.mean, cell.se, cell.channel);
            let (r, deg) = (cell.roughness, cell.degrees);
            if c == 0 {
                println!(
                    "furnace {:36} roughness {r:4} view {deg:2} deg: E = {mean:.5} +- {se:.1e}",
                    m.name
                );
            }
            assert!(
                mean <= 1.0 + 4.0 * se + 1e-5,
                "{} channel {c}: E = {mean} +- {se:.1e} > 1 (roughness {r}, {deg} deg)",
                m.name
            );
            lowest = lowest.min(mean);
            if m.specular == 0.0 {
                // Lambert with albedo 1: every weight is 1 (up to rounding), nothing lost.
                assert!((mean - 1.0).abs() < 1e-5, "{}: E = {mean}", m.name);
            }
        }
        println!("furnace {}: lowest E {lowest:.4}", m.name);
    }
    // And not less than it should be: every cell is the model's directional albedo.
    let (failures, n, worst) = furnace_against_model(cells, model::Variant::Exact);
    println!("furnace vs the f64 model: {failures} of {n} cells rejected, largest |z| {worst:.2}");
    assert_eq!(
        failures, 0,
        "{failures} of {n} furnace cells differ from the model's albedo"
    );
}

#[test]
fn white_furnace_full_bsdf_rejects_planted_models() {
    let Some(gpu) = common::gpu("white_furnace_full_bsdf_rejects_planted_models") else {
        return;
    };
    let h = Harness::new(&gpu.ctx, (FURNACE_PER_CELL * 36) as u32);
    let cells = full_furnace(&h);
    for variant in [model::Variant::G1NotG2, model::Variant::IorLow] {
        let (failures, n, worst) = furnace_against_model(cells, variant);
        println!("furnace vs the {variant:?} model: {failures} of {n} cells rejected, largest |z| {worst:.1}");
        assert!(
            failures > 0,
            "the furnace comparison accepts the {variant:?} model"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 4. The albedo bound behind the diffuse weight (CPU)

#[test]
fn schlick_albedo_bound_bounds_the_ggx_albedo() {
    // ggx_albedo_bound() claims B(wo) <= (1 - wo.z)^5 + margin at every roughness, where B is the
    // albedo of the (1 - wo.h)^5 part of a Schlick lobe; bsdf.glsl's energy bound rests on it.
    let mut closest = (f64::MAX, 0.0, 0.0);
    for i in 0..=48 {
        for j in 0..=32 {
            let (x, r) = (i as f64 / 48.0, j as f64 / 32.0);
            let cos_o = x * x;
            let b = model::lobe_albedo(cos_o, model::alpha(r), model::Variant::Exact).schlick;
            let slack = (1.0 - cos_o).powi(5) + model::ALBEDO_MARGIN - b;
            if slack < closest.0 {
                closest = (slack, cos_o, r);
            }
        }
    }
    println!(
        "closest approach of B to its bound: {:.5} at cos {:.3}, roughness {:.3}",
        closest.0, closest.1, closest.2
    );
    assert!(
        closest.0 > 0.0,
        "B exceeds its bound by {:.5} at cos {:.3}, roughness {:.3}",
        -closest.0,
        closest.1,
        closest.2
    );
}

// ---------------------------------------------------------------------------------------------
// 5. bsdf_eval and bsdf_pdf against the independent f64 model (tests/support/material_f64.rs)

/// Random (wo, wi, material) points compared with the model.
const EVAL_POINTS: usize = 1 << 15;

/// One MODE_EVAL input: the f32 values the GPU sees; the model reads the same values widened.
#[derive(Clone, Copy, Debug)]
struct EvalPoint {
    wo: [f32; 3],
    wi: [f32; 3],
    base: [f32; 3],
    metallic: f32,
    specular_color: [f32; 3],
    specular: f32,
    roughness: f32,
    ior: f32,
}

impl EvalPoint {
    fn words(&self) -> [f32; 16] {
        let (wo, wi, b, c) = (self.wo, self.wi, self.base, self.specular_color);
        [
            wo[0],
            wo[1],
            wo[2],
            self.roughness,
            wi[0],
            wi[1],
            wi[2],
            self.ior,
            b[0],
            b[1],
            b[2],
            self.metallic,
            c[0],
            c[1],
            c[2],
            self.specular,
        ]
    }

    fn material(&self) -> model::Material {
        model::Material {
            base: v64(self.base),
            metallic: self.metallic as f64,
            specular_color: v64(self.specular_color),
            specular: self.specular as f64,
            roughness: self.roughness as f64,
            ior: self.ior as f64,
        }
    }
}

#[derive(Debug)]
struct EvalResult {
    eval: [f32; 3],
    pdf: f32,
    p_spec: f32,
    /// bsdf_eval_pdf_lobes's (eval, pdf): the integrator's one call for both.
    fused: [f32; 4],
}

/// splitmix64: the points must not depend on the code under test's random numbers.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// `value` with probability `p`, else `otherwise()`.
    fn pick(&mut self, p: f64, value: f64, otherwise: impl FnOnce(&mut Self) -> f64) -> f64 {
        if self.next() < p {
            value
        } else {
            otherwise(self)
        }
    }
}

fn from_cos(cos: f64, phi: f64) -> V3 {
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    [sin * phi.cos(), sin * phi.sin(), cos]
}

fn f32s(v: V3) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

/// A cosine near the horizon, log-uniform in [1e-4, 0.05].
fn grazing_cos(r: &mut SplitMix) -> f64 {
    1e-4 * 500f64.powf(r.next())
}

/// Materials over the whole parameter space (with the glTF defaults and the ends of each range
/// often, where the formulas have their special cases), views down to cos 1e-4, and lights
/// uniform, grazing, below the surface and concentrated around the mirror direction, where the
/// specular lobe dominates and is hardest to get right.
fn eval_points(seed: u64) -> Vec<EvalPoint> {
    let mut r = SplitMix(seed);
    (0..EVAL_POINTS)
        .map(|_| {
            let all_one = r.next() < 0.1;
            let base = [0; 3].map(|_| if all_one { 1.0 } else { r.next() as f32 });
            let metallic = r.pick(0.3, 0.0, |r| r.pick(0.3, 1.0, SplitMix::next));
            let roughness = r.pick(0.1, 0.0, |r| r.pick(0.1, 1.0, SplitMix::next));
            let specular = r.pick(0.3, 1.0, |r| r.pick(0.15, 0.0, SplitMix::next));
            let white = r.next() < 0.4;
            let specular_color = [0; 3].map(|_| if white { 1.0 } else { 3.0 * r.next() as f32 });
            let ior = r.pick(0.3, 1.5, |r| r.pick(0.07, 1.0, |r| 1.0 + 2.0 * r.next()));
            let cos_o = if r.next() < 0.2 {
                grazing_cos(&mut r)
            } else {
                r.next().max(1e-4)
            };
            let wo = from_cos(cos_o, 2.0 * PI * r.next());
            let kind = r.next();
            let wi = if kind < 0.4 {
                // Around the mirror direction: a half vector from GGX's D cos at this alpha.
                let a = alpha_of(roughness as f32);
                let u = r.next();
                let t2 = a * a * u / (1.0 - u);
                let h = from_cos(1.0 / (1.0 + t2).sqrt(), 2.0 * PI * r.next());
                reflect(wo, h)
            } else if kind < 0.7 {
                from_cos(r.next(), 2.0 * PI * r.next())
            } else if kind < 0.85 {
                from_cos(grazing_cos(&mut r), 2.0 * PI * r.next())
            } else {
                from_cos(-r.next(), 2.0 * PI * r.next())
            };
            EvalPoint {
                wo: f32s(wo),
                wi: f32s(normalize(wi)),
                base,
                metallic: metallic as f32,
                specular_color,
                specular: specular as f32,
                roughness: roughness as f32,
                ior: ior as f32,
            }
        })
        .collect()
}

/// How closely bsdf_eval and bsdf_pdf (f32) must match the exact model.
///
/// Every term of both is a product of non-negative factors and the terms are summed without
/// cancellation, so f32 rounding (2^-24 = 6e-8 an operation, a few dozen operations) stays a
/// relative error of order 1e-6, except where the inputs' own rounding is amplified:
/// - D near its peak: the GLSL recomputes h = normalize(wo + wi) in f32, an angular error
///   delta of about 2e-7, and d ln D / d theta_h is at most about 2 / alpha, so D errs by up to
///   ~4e-7 / alpha relative (4e-4 at the alpha floor 1e-3). 1e-6 / alpha allows 2.5 times that.
/// - The diffuse weight 1 - E_bound with E_bound near 1 (F0 clamped near 1) cancels: an
///   absolute error of ~1e-7 in the weight, at most 1e-7 base cos / pi in the value; pdf's
///   1 - p_spec likewise. The absolute floor 1e-7 covers both.
///
/// The planted defects change values by 1% to 100%, far outside this.
fn eval_tolerance(model_value: f64, alpha: f64) -> f64 {
    (3e-5 + 1e-6 / alpha) * model_value.abs() + 1e-7
}

#[derive(Debug, Default)]
struct EvalComparison {
    eval_failures: usize,
    pdf_failures: usize,
    /// Points where either fails.
    failures: usize,
    /// Largest |gpu - model| / tolerance over eval channels and pdf.
    worst_ratio: f64,
    worst: String,
    /// Largest relative error of eval and pdf where the model value exceeds 1e-3.
    worst_relative: f64,
    /// Failures among the points with glTF's default ior 1.5, and those points.
    default_ior: (usize, usize),
}

fn compare_with_model(
    points: &[EvalPoint],
    gpu: &[EvalResult],
    variant: model::Variant,
) -> EvalComparison {
    let mut c = EvalComparison::default();
    for (p, g) in points.iter().zip(gpu) {
        let m = p.material();
        let (wo, wi) = (v64(p.wo), v64(p.wi));
        let a = model::alpha(m.roughness);
        let want = model::eval_cos(&m, wo, wi, variant);
        let want_pdf = model::pdf(&m, wo, wi, variant);
        let mut eval_bad = false;
        let mut check = |got: f64, want: f64, what: &str, bad: &mut bool| {
            let ratio = (got - want).abs() / eval_tolerance(want, a);
            if ratio > 1.0 {
                *bad = true;
            }
            if want > 1e-3 {
                c.worst_relative = c.worst_relative.max((got - want).abs() / want);
            }
            if ratio > c.worst_ratio {
                c.worst_ratio = ratio;
                c.worst = format!(
                    "{what}: gpu {got:.7e} model {want:.7e} at {p:?} (p_spec gpu {})",
                    g.p_spec
                );
            }
        };
        for (&got, want) in g.eval.iter().zip(want) {
            check(got as f64, want, "eval", &mut eval_bad);
        }
        let mut pdf_bad = false;
        check(g.pdf as f64, want_pdf, "pdf", &mut pdf_bad);
        c.eval_failures += eval_bad as usize;
        c.pdf_failures += pdf_bad as usize;
        c.failures += (eval_bad || pdf_bad) as usize;
        if p.ior == 1.5 {
            c.default_ior.0 += (eval_bad || pdf_bad) as usize;
            c.default_ior.1 += 1;
        }
    }
    c
}

/// bsdf_eval and bsdf_pdf at the same random points, against one variant of the model.
fn gpu_against_model(test: &str, variant: model::Variant) -> Option<EvalComparison> {
    let gpu = common::gpu(test)?;
    let points = eval_points(0x5eed_0013);
    let mut h = Harness::with_points(&gpu.ctx, EVAL_POINTS as u32, EVAL_POINTS as u32);
    let results = h.eval_points(&points);
    let c = compare_with_model(&points, &results, variant);
    println!(
        "{variant:?} model vs GPU at {EVAL_POINTS} points: {} fail (eval {}, pdf {}); worst |error| / tolerance {:.3}, \
         worst relative error (values > 1e-3) {:.2e}; at ior 1.5: {} of {} fail\n  worst: {}",
        c.failures,
        c.eval_failures,
        c.pdf_failures,
        c.worst_ratio,
        c.worst_relative,
        c.default_ior.0,
        c.default_ior.1,
        c.worst
    );
    Some(c)
}

#[test]
fn bsdf_eval_and_pdf_match_the_independent_model() {
    let Some(c) = gpu_against_model(
        "bsdf_eval_and_pdf_match_the_independent_model",
        model::Variant::Exact,
    ) else {
        return;
    };
    assert_eq!(
        c.failures, 0,
        "bsdf_eval/bsdf_pdf differ from the f64 model at {} of {EVAL_POINTS} points; worst {}",
        c.failures, c.worst
    );
}

/// The integrator evaluates a light sample's BSDF value and pdf in one call that shares the
/// half vector and D(h): it must give what bsdf_eval and bsdf_pdf give (checked against the
/// model above), bit for bit, at every point.
#[test]
fn the_fused_eval_and_pdf_equal_the_separate_ones() {
    let Some(gpu) = common::gpu("the_fused_eval_and_pdf_equal_the_separate_ones") else {
        return;
    };
    let points = eval_points(0x5eed_0013);
    let mut h = Harness::with_points(&gpu.ctx, EVAL_POINTS as u32, EVAL_POINTS as u32);
    let results = h.eval_points(&points);
    let differ: Vec<_> = results
        .iter()
        .enumerate()
        .filter(|(_, r)| {
            let separate = [r.eval[0], r.eval[1], r.eval[2], r.pdf];
            separate
                .iter()
                .zip(&r.fused)
                .any(|(a, b)| a.to_bits() != b.to_bits())
        })
        .collect();
    assert!(
        differ.is_empty(),
        "{} of {EVAL_POINTS} points differ; first: {:?}",
        differ.len(),
        differ.first()
    );
}

#[test]
fn model_comparison_rejects_f0_from_ior_1_4() {
    let Some(c) = gpu_against_model(
        "model_comparison_rejects_f0_from_ior_1_4",
        model::Variant::IorLow,
    ) else {
        return;
    };
    // Points that do not see the dielectric F0 (metallic 1, or specular 0) cannot fail; most do.
    assert!(
        c.failures > EVAL_POINTS / 4,
        "F0 from ior - 0.1 fails at only {} of {EVAL_POINTS} points",
        c.failures
    );
}

#[test]
fn model_comparison_rejects_g1_instead_of_g2() {
    let Some(c) = gpu_against_model(
        "model_comparison_rejects_g1_instead_of_g2",
        model::Variant::G1NotG2,
    ) else {
        return;
    };
    // Only eval sees G2; smooth lobes away from grazing have G1 = G2 to f32 accuracy.
    assert!(
        c.eval_failures > EVAL_POINTS / 10,
        "G1 in place of G2 fails at only {} of {EVAL_POINTS} points",
        c.eval_failures
    );
}
