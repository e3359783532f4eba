//! KHR_materials_dispersion (lib/dispersion.glsl, the channel a path keeps in
//! lib/pathtrace.glsl, the channel's IOR in lib/media.glsl):
//! - the GLSL's IOR against the two-term Cauchy form in f64, its A and B solved here from the
//!   Abbe number's definition (n_d at 587.6 nm, n_F - n_C = (n_d - 1) / V): within 1e-3 of the
//!   spread (the extension's rounded constants: 6.4e-4 at 380 nm) over 380-780 nm, four IORs and four
//!   dispersions; at dispersion 0 exactly the IOR; a planted shader that reads the dispersion as
//!   the Abbe number is rejected;
//! - energy: a smooth dispersive glass sphere in a white furnace stays white in every channel
//!   (each channel's estimate is 3 x itself a third of the time); a planted integrator that
//!   forgets the 1/3 pdf is rejected;
//! - each channel renders as glass of that channel's IOR: a dispersive sphere in front of an
//!   emitter against three renders without dispersion at n_C, n_d and n_F, channel by channel,
//!   pixel by pixel and over the sphere; a planted integrator that leaves the volume at the
//!   base IOR is rejected, and so is the IOR of one line for another's (the test sees
//!   dispersion);
//! - at dispersion 0 the path tracer renders today's glass bit for bit, with the feature
//!   specialized in (another object disperses) or out.

use crate::common;

use crate::common::stats::{sidak, welch_p};
use common::compute::Program;
use glam::{Mat4, Vec3, Vec4};
use std::sync::Arc;
use vkrt::gpu::Context;
use vkrt::render::{Backend, SceneGpu};
use vkrt::scene::{
    builtin, Camera, Environment, Instance, Material, Mesh, Primitive, Projection, Scene, Volume,
};
use vkrt::session::{Progressive, RenderSettings};
use vkrt::shaders::{
    Shader, TESTS_DISPERSION_AS_ABBE_COMP, TESTS_DISPERSION_COMP,
    TESTS_TRACE_DISPERSION_EXIT_BASE_IOR_RGEN, TESTS_TRACE_DISPERSION_NO_PDF_RGEN,
};

const LAMBDA_F: f64 = 486.1;
const LAMBDA_D: f64 = 587.6;
const LAMBDA_C: f64 = 656.3;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GridParams {
    iors: [f32; 4],
    dispersions: [f32; 4],
}

const IORS: [f32; 4] = [1.2, 1.5, 1.76, 2.4];
const DISPERSIONS: [f32; 4] = [0.0, 0.33, 1.0, 2.04];

/// n(lambda) = A + B / lambda^2 through n_d with the Abbe number's spread, in f64.
fn cauchy(ior: f64, dispersion: f64, lambda: f64) -> f64 {
    if dispersion == 0.0 {
        return ior;
    }
    let abbe = 20.0 / dispersion;
    let b = (ior - 1.0) / (abbe * (LAMBDA_F.powi(-2) - LAMBDA_C.powi(-2)));
    let a = ior - b / (LAMBDA_D * LAMBDA_D);
    (a + b / (lambda * lambda)).max(1.0)
}

/// The worst miss of the shader's IOR from the Cauchy form, relative to the spread
/// n_F - n_C = (n_d - 1) / V, and whether dispersion 0 gave the IOR exactly.
fn worst_against_cauchy(ctx: &Arc<Context>, shader: &Shader) -> (f64, bool) {
    let program = Program::new(ctx, shader);
    let records = program.draw(
        &GridParams {
            iors: IORS,
            dispersions: DISPERSIONS,
        },
        1616,
    );
    let (mut worst, mut exact) = (0.0f64, true);
    for r in &records {
        let (ior, dispersion, lambda) = (r[0] as f64, r[1] as f64, r[2] as f64);
        if dispersion == 0.0 {
            exact &= r[3] == r[0];
            continue;
        }
        let spread = (ior - 1.0) * dispersion / 20.0;
        worst = worst.max((r[3] as f64 - cauchy(ior, dispersion, lambda)).abs() / spread);
    }
    (worst, exact)
}

#[test]
fn the_dispersed_ior_is_the_cauchy_fit_through_the_abbe_lines() {
    let Some(gpu) = common::gpu("the_dispersed_ior_is_the_cauchy_fit_through_the_abbe_lines")
    else {
        return;
    };
    // The f64 form itself: n_d at the d line, the Abbe spread between F and C.
    for ior in [1.3, 1.5, 2.4] {
        for dispersion in [0.2, 1.0, 2.0] {
            let abbe = 20.0 / dispersion;
            let spread = cauchy(ior, dispersion, LAMBDA_F) - cauchy(ior, dispersion, LAMBDA_C);
            assert!((cauchy(ior, dispersion, LAMBDA_D) - ior).abs() < 1e-12);
            assert!((spread - (ior - 1.0) / abbe).abs() < 1e-12);
        }
    }
    let (worst, exact) = worst_against_cauchy(&gpu.ctx, &TESTS_DISPERSION_COMP);
    let (planted, _) = worst_against_cauchy(&gpu.ctx, &TESTS_DISPERSION_AS_ABBE_COMP);
    println!("worst miss from Cauchy: {worst:.2e} of the spread; planted (V = dispersion): {planted:.2e}");
    gpu.assert_no_validation_messages();
    assert!(exact, "dispersion 0 changed the IOR");
    assert!(
        worst < 1e-3,
        "the IOR misses the Cauchy form by {worst} of the spread"
    );
    assert!(
        planted > 1e-3,
        "the check passed the Abbe number read as the dispersion"
    );
}

// ---------------------------------------------------------------------------------------------
// Through the path tracer

const IOR: f32 = 1.5;
const DISPERSION: f32 = 2.0;

fn glass(ior: f32, dispersion: f32) -> Material {
    Material {
        name: "glass".into(),
        base_color: Vec4::ONE,
        metallic: 0.0,
        roughness: 0.0,
        ior,
        transmission: 1.0,
        volume: Some(Volume {
            thickness: 1.0,
            ..Volume::default()
        }),
        dispersion,
        ..Material::default()
    }
}

/// n at a channel's wavelength (lib/dispersion.glsl's lines: C, d, F).
fn channel_ior(c: usize) -> f32 {
    cauchy(
        IOR as f64,
        DISPERSION as f64,
        [LAMBDA_C, LAMBDA_D, LAMBDA_F][c],
    ) as f32
}

/// A unit glass sphere of `material`, and behind it (when `emitter`) a white emitting square
/// facing it, smaller than the sphere's image, so its refracted edges move with the IOR.
fn sphere_scene(material: Material, emitter: bool, camera: Camera) -> Scene {
    let mut meshes = vec![Mesh::single("sphere", builtin::sphere(5, 0))];
    let mut materials = vec![material];
    let mut instances = vec![Instance {
        mesh: 0,
        transform: Mat4::IDENTITY,
    }];
    if emitter {
        let (h, z) = (0.6, -2.5);
        meshes.push(Mesh::single(
            "emitter",
            Primitive {
                positions: vec![
                    Vec3::new(-h, -h, z),
                    Vec3::new(h, -h, z),
                    Vec3::new(h, h, z),
                    Vec3::new(-h, h, z),
                ],
                indices: vec![0, 1, 2, 0, 2, 3],
                material: 1,
                ..Primitive::default()
            },
        ));
        materials.push(Material::emitter("emitter", Vec3::ZERO, Vec3::splat(4.0)));
        instances.push(Instance {
            mesh: 1,
            transform: Mat4::IDENTITY,
        });
    }
    Scene::new("dispersion", meshes, materials, instances, camera)
}

fn pipeline(width: u32, max_depth: u32, seed: u32) -> RenderSettings {
    RenderSettings {
        backend: Backend::Pipeline,
        ..common::settings(width, width, max_depth, seed)
    }
}

#[test]
fn a_dispersive_sphere_in_a_furnace_stays_white() {
    let Some(gpu) = common::gpu("a_dispersive_sphere_in_a_furnace_stays_white") else {
        return;
    };
    let camera = Camera {
        transform: Mat4::from_translation(Vec3::new(0.0, 0.0, 3.0)),
        projection: Projection::Orthographic { ymag: 0.65 },
    };
    let mut scene = sphere_scene(glass(IOR, DISPERSION), false, camera);
    scene.environment = Environment::Uniform(Vec3::ONE);
    let rgba = common::render(&gpu.ctx, &scene, pipeline(16, 16, 5), 1024);
    common::assert_converges_to(&rgba, [1.0; 3], 4.0, "dispersive furnace");
    let mut planted = pipeline(16, 16, 5);
    planted.raygen_override = Some(&TESTS_TRACE_DISPERSION_NO_PDF_RGEN);
    let rgba = common::render(&gpu.ctx, &scene, planted, 1024);
    let (mean, _) = common::mean_and_standard_error(&rgba, 2);
    println!("planted without the pdf: mean blue {mean:.4}");
    gpu.assert_no_validation_messages();
    assert!(common::converges_in_channel(&rgba, 2, 1.0, 4.0).is_err());
}

const SIZE: u32 = 40;
const BLOCKS: u32 = 8;
const BLOCK_SPP: u32 = 64;

/// Per block, per pixel, one channel: BLOCKS independent estimates (disjoint sample indices of
/// one render, as common::luminance_blocks).
fn channel_blocks(ctx: &Arc<Context>, scene: &Scene, s: RenderSettings) -> Vec<Vec<[f64; 3]>> {
    let gpu_scene = Arc::new(SceneGpu::upload(ctx, scene).expect("upload"));
    let mut t = Progressive::new(ctx, gpu_scene, &scene.camera, s).expect("path tracer");
    let mut previous: Option<Vec<[f64; 3]>> = None;
    let mut out = Vec::new();
    for k in 1..=BLOCKS {
        let stats = t.render(BLOCK_SPP, |_| {}).expect("render");
        assert_eq!(stats.invalid_samples, 0, "NaN/Inf samples");
        let image = t.read_image().expect("readback");
        let mean: Vec<[f64; 3]> = image
            .chunks_exact(4)
            .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect();
        let (n, m) = (f64::from(k), f64::from(k - 1));
        out.push(match &previous {
            None => mean.clone(),
            Some(prev) => mean
                .iter()
                .zip(prev)
                .map(|(now, before)| std::array::from_fn(|c| n * now[c] - m * before[c]))
                .collect(),
        });
        previous = Some(mean);
    }
    out
}

fn mean_var(x: &[f64]) -> (f64, f64) {
    common::mean_var(x)
}

/// How channel `c` of `a` compares with channel `c` of `b`: pixels whose block means differ
/// (Welch, Sidak over the pixels at 0.01), and the p of the image means' difference.
fn compare(a: &[Vec<[f64; 3]>], b: &[Vec<[f64; 3]>], c: usize) -> (usize, f64) {
    let pixels = a[0].len();
    let level = sidak(0.01, pixels);
    let n = a.len() as f64;
    let mut rejected = 0;
    for p in 0..pixels {
        let xa: Vec<f64> = a.iter().map(|r| r[p][c]).collect();
        let xb: Vec<f64> = b.iter().map(|r| r[p][c]).collect();
        let ((ma, va), (mb, vb)) = (mean_var(&xa), mean_var(&xb));
        if (va > 0.0 || vb > 0.0) && welch_p(ma, va, n, mb, vb, n) < level {
            rejected += 1;
        }
    }
    let image = |x: &[Vec<[f64; 3]>]| -> Vec<f64> {
        x.iter()
            .map(|r| r.iter().map(|p| p[c]).sum::<f64>() / pixels as f64)
            .collect()
    };
    let ((ma, va), (mb, vb)) = (mean_var(&image(a)), mean_var(&image(b)));
    (rejected, welch_p(ma, va, n, mb, vb, n))
}

#[test]
fn each_channel_renders_as_glass_of_its_own_ior() {
    let Some(gpu) = common::gpu("each_channel_renders_as_glass_of_its_own_ior") else {
        return;
    };
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 32f32.to_radians());
    let render = |material: Material, s: RenderSettings| {
        let scene = sphere_scene(material, true, camera.clone());
        channel_blocks(&gpu.ctx, &scene, s)
    };
    let dispersive = render(glass(IOR, DISPERSION), pipeline(SIZE, 8, 11));
    let references: Vec<_> = (0..3)
        .map(|c| render(glass(channel_ior(c), 0.0), pipeline(SIZE, 8, 20 + c as u32)))
        .collect();
    let mut planted_settings = pipeline(SIZE, 8, 11);
    planted_settings.raygen_override = Some(&TESTS_TRACE_DISPERSION_EXIT_BASE_IOR_RGEN);
    let planted = render(glass(IOR, DISPERSION), planted_settings);
    gpu.assert_no_validation_messages();
    // The pictures, to look at: the dispersive sphere (colour fringes at the emitter's refracted
    // edges) and glass of the d line's IOR.
    let dir = crate::common::cli::temp_dir("dispersion");
    for (name, blocks) in [("dispersive", &dispersive), ("n_d", &references[1])] {
        let rgba: Vec<f32> = (0..blocks[0].len())
            .flat_map(|p| {
                let mean =
                    |c: usize| blocks.iter().map(|b| b[p][c]).sum::<f64>() / blocks.len() as f64;
                [mean(0) as f32, mean(1) as f32, mean(2) as f32, 1.0]
            })
            .collect();
        let path = dir.join(format!("{name}.png"));
        vkrt::output::write_png(&path, SIZE, SIZE, &rgba).expect("png");
        println!("wrote {}", path.display());
    }
    // Three channels' image means, family-wise 0.01.
    let level = sidak(0.01, 3);
    let mut failures = Vec::new();
    let mut planted_seen = false;
    for (c, reference) in references.iter().enumerate() {
        let (pixels, p) = compare(&dispersive, reference, c);
        let (planted_pixels, planted_p) = compare(&planted, reference, c);
        println!(
            "channel {c} (n {:.4}): {pixels} pixels differ, image p {p:.3e}; planted: {planted_pixels} pixels, p {planted_p:.3e}",
            channel_ior(c)
        );
        if pixels > 0 || p < level {
            failures.push(c);
        }
        planted_seen |= planted_pixels > 0 || planted_p < level;
    }
    // The test sees dispersion at all: blue through glass of the d line's IOR is not blue
    // through glass of the F line's.
    let (wrong_pixels, wrong_p) = compare(&references[1], &references[2], 2);
    println!("blue at n_d against n_F: {wrong_pixels} pixels differ, p {wrong_p:.3e}");
    assert!(
        failures.is_empty(),
        "channels {failures:?} differ from glass of their IOR"
    );
    assert!(
        planted_seen,
        "the comparison passed a path leaving the glass at the base IOR"
    );
    assert!(
        wrong_pixels > 0 || wrong_p < level,
        "the comparison cannot tell n_d from n_F"
    );
}

#[test]
fn dispersion_zero_renders_todays_glass_bit_for_bit() {
    let Some(gpu) = common::gpu("dispersion_zero_renders_todays_glass_bit_for_bit") else {
        return;
    };
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 32f32.to_radians());
    let plain = sphere_scene(glass(IOR, 0.0), true, camera.clone());
    // The same scene with a dispersive material that no primitive uses: FEATURE_DISPERSION is
    // on (the table has it), so the channel logic is compiled in and must not touch the path.
    let mut with_feature = plain.clone();
    with_feature.materials.push(glass(IOR, DISPERSION));
    let a = common::render(&gpu.ctx, &plain, pipeline(16, 8, 4), 16);
    let b = common::render(&gpu.ctx, &with_feature, pipeline(16, 8, 4), 16);
    let features = |scene: &Scene| {
        SceneGpu::upload(&gpu.ctx, scene)
            .expect("upload")
            .features
            .dispersion
    };
    assert!(!features(&plain) && features(&with_feature));
    gpu.assert_no_validation_messages();
    assert!(
        a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
        "dispersion 0 is not today's glass"
    );
}
