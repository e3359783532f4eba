//! The ray-tracing-pipeline backend computes the same estimator as the ray-query backend: per
//! pixel, images from independent seeds agree within their noise (Welch's t-test on each
//! pixel's mean over several runs, Sidak-corrected over pixels), a planted difference (the
//! pipeline without MIS) is caught, and alpha-masked geometry is cut out identically.

use crate::common;

use common::{gpu, luminance_blocks as runs, pixels_that_differ, settings};
use glam::{Mat4, Vec2, Vec3};
use std::sync::Arc;
use vkrt::render::{Backend, SceneGpu};
use vkrt::scene::{
    builtin, AlphaMode, Filter, Image, Instance, Material, Mesh, Primitive, Sampler, Scene,
    Texture, TextureRef, Wrap,
};
use vkrt::session::{Progressive, RenderSettings};
use vkrt::shaders::TESTS_TRACE_NO_MIS_RGEN;

/// Family-wise significance over all pixels of one comparison.
const ALPHA: f64 = 0.01;

fn render(
    ctx: &Arc<vkrt::gpu::Context>,
    scene: &Arc<SceneGpu>,
    camera: &vkrt::scene::Camera,
    s: RenderSettings,
    spp: u32,
) -> Vec<f32> {
    let mut t = Progressive::new(ctx, scene.clone(), camera, s).expect("path tracer");
    let stats = t.render(spp, |_| {}).expect("render");
    assert_eq!(stats.invalid_samples, 0, "NaN/Inf samples");
    t.read_image().expect("readback")
}

/// Fraction of pixels whose means differ at the Sidak-corrected level.
fn rejected_fraction(a: &[Vec<f64>], b: &[Vec<f64>]) -> (usize, usize) {
    pixels_that_differ(a, b, ALPHA)
}

/// A glossy variant of the Cornell box: rough metal and a smooth dielectric, so GGX sampling,
/// the lobe choice and MIS against the light all matter.
fn glossy_cornell() -> Scene {
    let mut s = builtin::cornell_box();
    s.materials[0] = Material {
        metallic: 1.0,
        roughness: 0.35,
        ..Material::diffuse("white metal", Vec3::splat(0.8))
    };
    s.materials[1] = Material {
        roughness: 0.15,
        specular: 1.0,
        ..Material::diffuse("red plastic", Vec3::new(0.63, 0.065, 0.05))
    };
    s
}

/// 16 blocks of 256 samples per pixel on 12 x 12 pixels: enough power to see a biased
/// estimator at the Sidak-corrected level (7e-5 per pixel), in seconds on lavapipe.
const RUNS: u32 = 16;
const SPP: u32 = 256;

fn base() -> RenderSettings {
    settings(12, 12, 3, 1000)
}

/// The ray-query runs every comparison of a scene is made against.
fn query_runs(gpu: &common::GpuTest, scene: &Scene) -> Vec<Vec<f64>> {
    let s = RenderSettings {
        backend: Backend::Query,
        ..base()
    };
    runs(&gpu.ctx, scene, s, RUNS, SPP)
}

/// The pipeline's runs (independent seeds), with the planted raygen when `planted`.
fn pipeline_runs(gpu: &common::GpuTest, scene: &Scene, planted: bool) -> Vec<Vec<f64>> {
    let s = RenderSettings {
        backend: Backend::Pipeline,
        raygen_override: planted.then_some(&TESTS_TRACE_NO_MIS_RGEN),
        seed: 5000,
        ..base()
    };
    runs(&gpu.ctx, scene, s, RUNS, SPP)
}

fn compare(test: &str, query: &[Vec<f64>], pipeline: &[Vec<f64>]) -> (usize, usize) {
    let mean = |r: &[Vec<f64>]| r.iter().flatten().sum::<f64>() / (r.len() * r[0].len()) as f64;
    println!(
        "{test}: mean luminance query {:.4}, pipeline {:.4}",
        mean(query),
        mean(pipeline)
    );
    let (rejected, pixels) = rejected_fraction(query, pipeline);
    println!("{test}: {rejected} of {pixels} pixels rejected at family-wise alpha {ALPHA}");
    (rejected, pixels)
}

#[test]
fn cornell_box_agrees_between_backends() {
    let test = "cornell_box_agrees_between_backends";
    let Some(gpu) = gpu(test) else {
        return;
    };
    let scene = builtin::cornell_box();
    let (rejected, pixels) = compare(
        test,
        &query_runs(&gpu, &scene),
        &pipeline_runs(&gpu, &scene, false),
    );
    assert!(
        (rejected as f64) / (pixels as f64) <= ALPHA,
        "{rejected} of {pixels} pixels differ"
    );
}

/// The glossy scene agrees between backends, and the same comparison against the same
/// ray-query runs rejects a pipeline without MIS: the negative control shares the reference
/// runs instead of rendering them again.
#[test]
fn glossy_scene_agrees_between_backends_and_a_pipeline_without_mis_does_not() {
    let test = "glossy_scene_agrees_between_backends_and_a_pipeline_without_mis_does_not";
    let Some(gpu) = gpu(test) else {
        return;
    };
    let scene = glossy_cornell();
    let query = query_runs(&gpu, &scene);
    let (rejected, pixels) = compare(test, &query, &pipeline_runs(&gpu, &scene, false));
    assert!(
        (rejected as f64) / (pixels as f64) <= ALPHA,
        "{rejected} of {pixels} pixels differ"
    );
    let (rejected, pixels) = compare(
        &format!("{test} (planted: no MIS)"),
        &query,
        &pipeline_runs(&gpu, &scene, true),
    );
    // It must fail the very criterion the equivalence test passes, and by a wide margin.
    assert!(
        (rejected as f64) / (pixels as f64) > 10.0 * ALPHA,
        "only {rejected} of {pixels} pixels rejected: the test cannot see a missing MIS"
    );
}

#[test]
fn same_seed_gives_the_same_image_on_both_backends() {
    same_seed_same_image(
        "same_seed_gives_the_same_image_on_both_backends",
        glossy_cornell(),
    );
}

/// The glossy Cornell box as one mesh of many primitives (BLAS geometries), one instance: the
/// pipeline backend once selected hit record k for geometry k (SBT stride 1 with one hit group)
/// and lost every primitive after the first.
#[test]
fn a_mesh_of_many_primitives_renders_the_same_on_both_backends() {
    let mut scene = glossy_cornell();
    assert!(scene
        .instances
        .iter()
        .all(|i| i.transform == Mat4::IDENTITY));
    let primitives = scene.meshes.drain(..).flat_map(|m| m.primitives).collect();
    scene.meshes = vec![Mesh {
        name: "everything".into(),
        primitives,
    }];
    scene.instances = vec![Instance {
        mesh: 0,
        transform: Mat4::IDENTITY,
    }];
    same_seed_same_image(
        "a_mesh_of_many_primitives_renders_the_same_on_both_backends",
        scene,
    );
}

fn same_seed_same_image(test: &str, scene: Scene) {
    let Some(gpu) = gpu(test) else {
        return;
    };
    let gpu_scene = Arc::new(SceneGpu::upload(&gpu.ctx, &scene).expect("upload"));
    let base = settings(32, 32, 8, 3);
    let q = render(
        &gpu.ctx,
        &gpu_scene,
        &scene.camera,
        RenderSettings {
            backend: Backend::Query,
            ..base.clone()
        },
        8,
    );
    let p = render(
        &gpu.ctx,
        &gpu_scene,
        &scene.camera,
        RenderSettings {
            backend: Backend::Pipeline,
            ..base
        },
        8,
    );
    let identical = q
        .iter()
        .zip(&p)
        .filter(|(a, b)| a.to_bits() == b.to_bits())
        .count();
    let worst = q
        .iter()
        .zip(&p)
        .map(|(a, b)| (a - b).abs() / a.abs().max(1e-3))
        .fold(0.0f32, f32::max);
    println!(
        "same seed: {identical}/{} values bit-identical, worst relative difference {worst:.2e}",
        q.len()
    );
    // The two backends run the same integrator on the same random numbers, and both report the
    // closest hit; only traversal inside the driver differs, so the paths are the same.
    assert_eq!(
        identical,
        q.len(),
        "same seed, different images (worst {worst:.2e})"
    );
}

/// A checker-alpha quad in front of an emitter, camera looking through it: the cut-out pattern
/// must be the same, bit for bit, whichever backend traces (MASK) — and the same in expectation
/// for BLEND.
#[test]
fn alpha_masked_geometry_is_cut_out_identically() {
    let Some(gpu) = gpu("alpha_masked_geometry_is_cut_out_identically") else {
        return;
    };
    for mode in [AlphaMode::Mask { cutoff: 0.5 }, AlphaMode::Blend] {
        let mut scene = builtin::lit_plane(0.5, 1.0, 4.0, 0.8, true);
        // 4x4 checker: alpha 0 and 255.
        let pixels: Vec<u8> = (0..16)
            .flat_map(|i| {
                let on = ((i % 4) + (i / 4)) % 2 == 0;
                [255, 255, 255, if on { 255 } else { 0 }]
            })
            .collect();
        scene.images.push(Image {
            name: "checker".into(),
            width: 4,
            height: 4,
            pixels,
        });
        scene.samplers.push(Sampler {
            mag_filter: Filter::Nearest,
            min_filter: Filter::Nearest,
            mipmap_filter: None,
            wrap_s: Wrap::Repeat,
            wrap_t: Wrap::Repeat,
        });
        scene.textures.push(Texture {
            name: "checker".into(),
            image: 0,
            sampler: 0,
        });
        let mut m = Material {
            alpha_mode: mode,
            ..Material::diffuse("checker", Vec3::splat(0.5))
        };
        if matches!(mode, AlphaMode::Blend) {
            m.base_color.w = 0.5;
        } else {
            m.base_color_texture = Some(TextureRef::new(0));
        }
        let h = 0.3f32;
        let quad = Primitive {
            positions: vec![
                Vec3::new(-h, 0.25, -h),
                Vec3::new(h, 0.25, -h),
                Vec3::new(h, 0.25, h),
                Vec3::new(-h, 0.25, h),
            ],
            uv0: vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(0.0, 1.0),
            ],
            indices: vec![0, 3, 2, 0, 2, 1],
            material: scene.materials.len() as u32,
            ..Primitive::default()
        };
        scene.materials.push(m);
        scene.meshes.push(Mesh::single("checker", quad));
        scene.instances.push(Instance {
            mesh: scene.meshes.len() as u32 - 1,
            transform: Mat4::IDENTITY,
        });
        // From above the quad, looking down through it at the lit floor, wide enough to see
        // the whole checker.
        scene.camera =
            vkrt::scene::Camera::look_at(Vec3::new(0.0, 0.9, 0.0), Vec3::ZERO, 60f32.to_radians());
        let gpu_scene = Arc::new(SceneGpu::upload(&gpu.ctx, &scene).expect("upload"));
        let base = settings(32, 32, 3, 9);
        let q = render(
            &gpu.ctx,
            &gpu_scene,
            &scene.camera,
            RenderSettings {
                backend: Backend::Query,
                ..base.clone()
            },
            4,
        );
        let p = render(
            &gpu.ctx,
            &gpu_scene,
            &scene.camera,
            RenderSettings {
                backend: Backend::Pipeline,
                ..base
            },
            4,
        );
        let identical = q
            .iter()
            .zip(&p)
            .filter(|(a, b)| a.to_bits() == b.to_bits())
            .count();
        println!("{mode:?}: {identical}/{} values bit-identical", q.len());
        assert_eq!(
            identical,
            q.len(),
            "{mode:?}: the backends cut different holes"
        );
    }
}
