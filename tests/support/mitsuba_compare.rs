//! vkrt against Mitsuba 3 on the same glTF (tests/glass_mitsuba.rs, tests/anisotropy_mitsuba.rs),
//! as a user would make the comparison with `vkrt compare`: the scene loaded from
//! tests/data/<folder>/, vkrt's render with its variance layer, and Mitsuba's image either as a
//! Mitsuba EXR is, without one (the mean of its two halves, stated as 2 x 16384 spp), or with
//! the variance its halves give (`MitsubaNoise`). `vkrt::compare` tests blocks of 8 x 8 pixels
//! and the whole image per channel at a family-wise 1%.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::Arc;
use vkrt::compare::{compare, report, Comparison, Estimate, Options};
use vkrt::output::read_exr;
use vkrt::render::{Backend, SceneGpu};
use vkrt::scene::gltf::{load, LoadOptions};
use vkrt::scene::{Environment, Scene};
use vkrt::session::{Progressive, RenderSettings};
use vkrt::shaders::Shader;

pub const WIDTH: u32 = 64;
pub const HEIGHT: u32 = 48;
/// Mitsuba's samples per pixel: its two halves together.
pub const MITSUBA_SPP: f64 = 2.0 * 16384.0;

fn data(folder: &str, name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(folder)
        .join(name)
}

/// tests/data/<folder>/<file>, lit by its emitters alone, as `vkrt render` does for a file with
/// an emitter brighter than 1.
pub fn scene(folder: &str, file: &str) -> Scene {
    let mut scene = load(
        &data(folder, file),
        &LoadOptions {
            camera: None,
            aspect: WIDTH as f32 / HEIGHT as f32,
            ..LoadOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    scene.environment = Environment::None;
    scene
}

/// vkrt's render of `spp` samples through `raygen` (an AOV raygen: the variance layer).
pub fn vkrt_render(
    ctx: &Arc<vkrt::gpu::Context>,
    scene: &Scene,
    raygen: &'static Shader,
    depth: u32,
    spp: u32,
) -> Estimate {
    let settings = RenderSettings {
        backend: Backend::Pipeline,
        raygen_override: Some(raygen),
        aov: true,
        width: WIDTH,
        height: HEIGHT,
        max_depth: depth,
        seed: 77,
        ..Default::default()
    };
    let gpu_scene = Arc::new(SceneGpu::upload(ctx, scene).expect("upload"));
    let mut t = Progressive::new(ctx, gpu_scene, &scene.camera, settings).expect("path tracer");
    let stats = t.render(spp, |_| {}).expect("render");
    assert_eq!(stats.invalid_samples, 0, "NaN/Inf samples");
    crate::common::estimate(&mut t, "vkrt")
}

/// What Mitsuba's reference says of its noise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MitsubaNoise {
    /// Nothing, as a Mitsuba EXR: its 32768 spp are stated, and its per-sample variance taken as
    /// vkrt's.
    Stated,
    /// Its two halves' difference. Where Mitsuba's estimator is noisier per sample than vkrt's
    /// (glass: its volpath finds the light through the dielectric by BSDF sampling alone), the
    /// stated samples would understate its noise.
    Halves,
}

/// Mitsuba's image as `noise` has it.
pub fn mitsuba_reference(folder: &str, noise: MitsubaNoise) -> Estimate {
    let [a, b] = mitsuba_halves(folder).map(|h| {
        (h.chunks_exact(3))
            .map(|p| [p[0], p[1], p[2]])
            .collect::<Vec<_>>()
    });
    let name = format!("tests/data/{folder}/mitsuba");
    let halves = Estimate::from_halves(name, WIDTH, HEIGHT, &a, &b);
    match noise {
        MitsubaNoise::Halves => halves,
        MitsubaNoise::Stated => Estimate {
            variance: None,
            samples: None,
            ..halves
        },
    }
}

pub fn mitsuba_halves(folder: &str) -> [Vec<f64>; 2] {
    ["mitsuba_half_a.exr", "mitsuba_half_b.exr"].map(|f| {
        let (w, h, rgba, _) = read_exr(&data(folder, f)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((w, h), (WIDTH, HEIGHT), "{f}");
        rgba.chunks_exact(4)
            .flat_map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect()
    })
}

/// vkrt's render against Mitsuba's, by the library `vkrt compare` uses.
pub fn against_mitsuba(vkrt: Estimate, mitsuba: Estimate) -> Comparison {
    let options = Options {
        reference_spp: mitsuba.variance.is_none().then_some(MITSUBA_SPP),
        ..Options::default()
    };
    compare(vkrt, mitsuba, &options).unwrap_or_else(|e| panic!("{e}"))
}

pub fn show(what: &str, c: &Comparison) {
    println!("{what}:\n{}", report::text(c));
}

/// tests/data/<folder>/<file> rendered by vkrt through `raygen` (2048 spp, so vkrt's noise
/// dominates Mitsuba's 32768) agrees with Mitsuba's image, and through `planted` (256 spp: a
/// planted defect needs far fewer samples to be seen) does not.
pub fn assert_agrees_and_planted_does_not(
    gpu: &crate::common::GpuTest,
    folder: &str,
    file: &str,
    depth: u32,
    raygen: &'static Shader,
    planted: (&'static Shader, &str),
    noise: MitsubaNoise,
) {
    let scene = scene(folder, file);
    let c = against_mitsuba(
        vkrt_render(&gpu.ctx, &scene, raygen, depth, 2048),
        mitsuba_reference(folder, noise),
    );
    show("vkrt (separable G) vs Mitsuba", &c);
    let p = against_mitsuba(
        vkrt_render(&gpu.ctx, &scene, planted.0, depth, 256),
        mitsuba_reference(folder, noise),
    );
    show(&format!("planted ({}) vs Mitsuba", planted.1), &p);
    gpu.assert_no_validation_messages();
    assert!(
        c.verdict.same(),
        "vkrt and Mitsuba disagree:\n{}",
        report::text(&c)
    );
    assert!(
        !p.verdict.same(),
        "the comparison passed the planted defect ({}):\n{}",
        planted.1,
        report::text(&p)
    );
}
