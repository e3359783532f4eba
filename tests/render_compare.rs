//! `vkrt compare`'s verdict on real renders (the library it runs, `vkrt::compare`), where the
//! noise is a path tracer's: heavy-tailed, with the channels moving together.
//!
//! - **False positives and power.** Two independent 768 x 576 renders of the Cornell box (the
//!   independent sampler, whose variance estimate is unbiased) cut into 300 pairs of 32 x 32
//!   crops, about 340 with content: independent comparisons of two renders of the same image.
//!   At alpha 0.01 at most about 1% are called different, a count unlikely at 5%; each crop made
//!   brighter by its reported detectable bias is caught about 95% of the time, by a quarter of
//!   it rarely.
//! - **Planted defects** in a small textured scene, each called different where an honest
//!   render is not: the light 2% darker, the texture missing, the camera moved by a pixel.

use crate::common::{estimate, gpu, settings};
use crate::gltf_writer::GltfWriter;
use glam::{Mat4, Vec2, Vec3};
use serde_json::json;
use std::sync::Arc;
use vkrt::compare::verdict::{verdict, POWER};
use vkrt::compare::{compare, report, Estimate, Options};
use vkrt::render::{SamplerKind, SceneGpu};
use vkrt::scene::{builtin, Camera, Environment, Projection, Scene};
use vkrt::session::{Progressive, RenderSettings};

const CROP: u32 = 32;

fn pick<T: Copy>(v: &[T], idx: &[usize]) -> Vec<T> {
    idx.iter().map(|&i| v[i]).collect()
}

/// The `x0, y0` crop of `e`, CROP x CROP.
fn crop(e: &Estimate, x0: u32, y0: u32) -> Estimate {
    let idx: Vec<usize> = (y0..y0 + CROP)
        .flat_map(|y| (x0..x0 + CROP).map(move |x| (y * e.width + x) as usize))
        .collect();
    Estimate {
        variance: Some(pick(e.variance.as_ref().expect("variance"), &idx)),
        samples: Some(pick(e.samples.as_ref().expect("samples"), &idx)),
        ..Estimate::from_mean(
            format!("crop ({x0}, {y0})"),
            CROP,
            CROP,
            pick(&e.mean, &idx),
        )
    }
}

/// `e` with its mean (and so its noise) scaled by `gain`.
fn scaled(e: &Estimate, gain: f64) -> Estimate {
    Estimate {
        mean: e.mean.iter().map(|m| m.map(|v| v * gain)).collect(),
        variance: (e.variance.as_ref())
            .map(|v| v.iter().map(|x| x.map(|v| v * gain * gain)).collect()),
        ..e.clone()
    }
}

/// P(X <= k) for X ~ Binomial(n, p).
fn binomial_cdf(k: usize, n: usize, p: f64) -> f64 {
    let ln_choose = |i: usize| {
        use vkrt::compare::stats::ln_gamma;
        ln_gamma(n as f64 + 1.0) - ln_gamma(i as f64 + 1.0) - ln_gamma((n - i) as f64 + 1.0)
    };
    (0..=k.min(n))
        .map(|i| (ln_choose(i) + i as f64 * p.ln() + (n - i) as f64 * (1.0 - p).ln()).exp())
        .sum()
}

fn tracer(ctx: &Arc<vkrt::gpu::Context>, scene: &Scene, s: RenderSettings) -> Progressive {
    let scene_gpu = Arc::new(SceneGpu::upload(ctx, scene).expect("upload"));
    Progressive::new(ctx, scene_gpu, &scene.camera, s).expect("path tracer")
}

/// Samples `first..first + spp` of `t`'s sequence, as an estimate.
fn samples(t: &mut Progressive, first: u32, spp: u32, name: &str) -> Estimate {
    t.start_at(first).expect("restart");
    let stats = t.render(spp, |_| {}).expect("render");
    assert_eq!(stats.invalid_samples, 0, "NaN/Inf samples");
    estimate(t, name)
}

#[test]
fn independent_renders_agree_at_about_alpha_and_the_reported_bias_is_caught() {
    let Some(gpu) = gpu("independent_renders_agree_at_about_alpha_and_the_reported_bias_is_caught")
    else {
        return;
    };
    let (gx, gy) = (24, 18);
    let (w, h) = (gx * CROP, gy * CROP);
    let s = RenderSettings {
        aov: true,
        sampler: SamplerKind::Independent,
        ..settings(w, h, 4, 11)
    };
    let mut t = tracer(&gpu.ctx, &builtin::cornell_box(), s);
    let (a, b) = (samples(&mut t, 0, 8, "a"), samples(&mut t, 8, 8, "b"));
    gpu.assert_no_validation_messages();
    let o = Options::default();
    let (mut false_positives, mut caught, mut caught_quarter, mut biases) = (0, 0, 0, Vec::new());
    let crops: Vec<(u32, u32)> = (0..gy)
        .flat_map(|y| (0..gx).map(move |x| (x * CROP, y * CROP)))
        .collect();
    // Crops of black (outside the box) carry no test: nothing there can differ or be biased.
    let mut used = 0;
    for &(x, y) in &crops {
        let (ca, cb) = (crop(&a, x, y), crop(&b, x, y));
        let v = verdict(&ca, &cb, &o).expect("verdict");
        let Some(bias) = v.detectable_bias() else {
            continue;
        };
        used += 1;
        false_positives += !v.same() as usize;
        biases.push(bias);
        caught += !verdict(&scaled(&ca, 1.0 + bias), &cb, &o)
            .expect("verdict")
            .same() as usize;
        let quarter = scaled(&ca, 1.0 + bias / 4.0);
        caught_quarter += !verdict(&quarter, &cb, &o).expect("verdict").same() as usize;
    }
    let n = used as f64;
    assert!(used >= 300, "only {used} crops with content");
    biases.sort_by(f64::total_cmp);
    println!(
        "{used} of {} crop pairs with content: {false_positives} called different at alpha {}; detectable bias {:.3} \
         (median; {:.3} to {:.3}) caught {:.3} (stated {POWER}), a quarter of it {:.3}",
        crops.len(),
        o.alpha,
        biases[biases.len() / 2],
        biases[0],
        biases[biases.len() - 1],
        caught as f64 / n,
        caught_quarter as f64 / n
    );
    // Binomial(300, 0.01): P(X >= 9) = 0.004; at 5% P(X <= 8) = 0.03.
    assert!(
        false_positives <= 8,
        "{false_positives} of 300 false positives"
    );
    assert!(
        (0.88..=0.995).contains(&(caught as f64 / n)),
        "the detectable bias was caught {caught} of 300 times"
    );
    assert!(
        caught_quarter as f64 / n < 0.1,
        "a quarter caught {caught_quarter} of 300 times"
    );
}

/// A checkered floor under a uniform sky, with a square above it casting a soft shadow: the
/// texture, the light and the camera each change the picture.
fn checker_scene(dir: &std::path::Path) -> Scene {
    let mut w = GltfWriter::new();
    let n = 32u32;
    let texels: Vec<u8> = (0..n * n)
        .flat_map(|i| match (i % n + i / n) % 2 {
            0 => [220, 200, 160, 255],
            _ => [60, 90, 140, 255],
        })
        .collect();
    let image = w.png_image(n, n, &texels);
    let sampler = w.sampler(9728, 9728, 33071, 33071);
    let texture = w.texture(image, sampler);
    let floor = w.add(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": texture},
            "metallicFactor": 0.0, "roughnessFactor": 1.0}}),
    );
    let grey = w.add(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 1.0}}),
    );
    // The floor fills the view: no sky is seen, whose noiseless pixels would catch any bias.
    let quad = |y: f32, half: f32| {
        [
            Vec3::new(-half, y, half),
            Vec3::new(half, y, half),
            Vec3::new(half, y, -half),
            Vec3::new(-half, y, -half),
        ]
    };
    let uv = [Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
    let ground = w.quad_mesh(quad(0.0, 4.0), Vec3::Y, uv, None, floor);
    let mut top = quad(0.5, 0.35);
    top.reverse();
    let cover = w.quad_mesh(top, -Vec3::Y, uv, None, grey);
    let nodes = [
        w.node(json!({ "mesh": ground })),
        w.node(json!({ "mesh": cover })),
    ];
    w.scene(&nodes);
    let path = dir.join("checker.gltf");
    w.write_embedded(&path);
    let mut scene =
        vkrt::scene::gltf::load(&path, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    scene.environment = Environment::Uniform(Vec3::ONE);
    scene.camera = Camera {
        transform: Mat4::look_at_rh(Vec3::new(0.0, 1.6, 1.6), Vec3::ZERO, Vec3::Y).inverse(),
        projection: Projection::Perspective {
            yfov: 0.7,
            aspect_ratio: None,
        },
    };
    scene
}

#[test]
fn a_darker_light_a_missing_texture_and_a_moved_camera_are_caught() {
    let Some(gpu) = gpu("a_darker_light_a_missing_texture_and_a_moved_camera_are_caught") else {
        return;
    };
    let dir = crate::common::cli::temp_dir("checker");
    let scene = checker_scene(&dir);
    let (w, h) = (48, 32);
    let s = RenderSettings {
        aov: true,
        ..settings(w, h, 3, 5)
    };
    let render = |scene: &Scene, first: u32, spp: u32, name: &str| {
        samples(&mut tracer(&gpu.ctx, scene, s.clone()), first, spp, name)
    };
    let reference = render(&scene, 0, 512, "reference");
    let o = Options::default();
    let judge = |test: Estimate| {
        let c = compare(test, reference.clone(), &o).expect("compare");
        println!("{}\n", report::text(&c));
        c
    };
    let honest = judge(render(&scene, 512, 64, "honest"));
    let bias = honest.verdict.detectable_bias().expect("a detectable bias");
    let mut darker = scene.clone();
    darker.environment = Environment::Uniform(Vec3::splat(0.98));
    let mut untextured = scene.clone();
    for m in &mut untextured.materials {
        m.base_color_texture = None;
    }
    let mut moved = scene.clone();
    // One pixel at the floor's centre: 2 d tan(yfov / 2) / h of the eye's distance d.
    let pixel = 2.0 * (1.6f32 * 2f32.sqrt()) * (0.35f32).tan() / h as f32;
    moved.camera.transform =
        Mat4::from_translation(Vec3::new(pixel, 0.0, 0.0)) * moved.camera.transform;
    let planted = [
        ("the light 2% darker", darker),
        ("the texture missing", untextured),
        ("the camera moved by a pixel", moved),
    ];
    let mut passed = Vec::new();
    for (what, scene) in &planted {
        let c = judge(render(scene, 512, 64, what));
        if c.verdict.same() {
            passed.push(*what);
        }
    }
    gpu.assert_no_validation_messages();
    assert!(
        honest.verdict.same(),
        "an honest render differs:\n{}",
        report::text(&honest)
    );
    // The 2% defect must be within the test's power, or its catching would be luck.
    assert!(
        bias < 0.02,
        "detectable bias {bias}: 2% is beyond this test's power"
    );
    assert!(passed.is_empty(), "passed as the same: {passed:?}");
}
