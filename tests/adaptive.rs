//! Adaptive sampling (shaders_glsl/lib/adaptive_fold.glsl): the closed forms hold under it, the
//! stopping rule cannot bias a pixel by stopping on a lucky run (a planted self-decided rule
//! does), converged pixels take no more samples, the render ends once all have, and a resumed
//! render is the one never stopped, bit for bit.

use crate::common;
use std::sync::Arc;
use vkrt::render::{Adaptive, SamplerKind, SceneGpu};
use vkrt::scene::{builtin, AlphaMode, Scene};
use vkrt::session::{Progressive, RenderSettings};
use vkrt::shaders;

const SIZE: u32 = 32;

fn tracer(
    ctx: &Arc<vkrt::gpu::Context>,
    scene: &Scene,
    adaptive: Adaptive,
    planted: bool,
) -> Progressive {
    tracer_with(ctx, scene, adaptive, planted, SamplerKind::Independent)
}

fn tracer_with(
    ctx: &Arc<vkrt::gpu::Context>,
    scene: &Scene,
    adaptive: Adaptive,
    planted: bool,
    sampler: SamplerKind,
) -> Progressive {
    let gpu = Arc::new(SceneGpu::upload(ctx, scene).expect("upload"));
    let settings = RenderSettings {
        adaptive: Some(adaptive),
        adaptive_fold_override: planted.then_some(&shaders::TESTS_ADAPTIVE_SELF_DECIDED_COMP),
        samples_per_dispatch: 2,
        sampler,
        ..common::settings(SIZE, SIZE, 8, 11)
    };
    Progressive::new(ctx, gpu, &scene.camera, settings).expect("tracer")
}

/// The mean over pixels of channel 0 and its standard error, from the pixels' own spread (the
/// pixels are independent estimates of one value).
fn mean_and_error(rgba: &[f32]) -> (f64, f64) {
    let v: Vec<f64> = rgba.chunks(4).map(|p| p[0] as f64).collect();
    let (mean, var) = common::mean_var(&v);
    (mean, (var / v.len() as f64).sqrt())
}

/// Inside an emitting sphere (radiance 1, albedo 0) cut out with BLEND alpha 0.1: a camera ray
/// sees the emitter with probability 0.1 and nothing otherwise, so every pixel's value is 0.1
/// and its samples are mostly 0. Most pixels' first samples are all 0: a rule that trusts their
/// variance stops them there, at 0.
fn mostly_dark() -> Scene {
    let mut scene = builtin::furnace_sphere(1.0, 0.0);
    scene.materials[0].base_color.w = 0.1;
    scene.materials[0].alpha_mode = AlphaMode::Blend;
    scene
}

#[test]
fn the_rule_cannot_bias_a_pixel_by_stopping_on_a_lucky_run() {
    let Some(gpu) = common::gpu("the_rule_cannot_bias_a_pixel_by_stopping_on_a_lucky_run") else {
        return;
    };
    let strict = Adaptive {
        threshold: 0.01,
        min_spp: 8,
    };
    // What the pixels converge to: the coverage hash's own frequency, near 0.1.
    let scene = mostly_dark();
    let gpu_scene = Arc::new(SceneGpu::upload(&gpu.ctx, &scene).expect("upload"));
    let uniform_settings = RenderSettings {
        sampler: SamplerKind::Independent,
        ..common::settings(SIZE, SIZE, 8, 12)
    };
    let mut uniform =
        Progressive::new(&gpu.ctx, gpu_scene, &scene.camera, uniform_settings).expect("tracer");
    uniform.render(256, |_| {}).expect("render");
    let (want, want_error) = mean_and_error(&uniform.read_image().expect("image"));
    for planted in [false, true] {
        let mut pt = tracer(&gpu.ctx, &mostly_dark(), strict, planted);
        pt.render(64, |_| {}).expect("render");
        let image = pt.read_image().expect("image");
        let counts = pt.read_sample_counts().expect("counts");
        let stopped = counts.iter().filter(|&&n| n < 64.0).count();
        let (mean, error) = mean_and_error(&image);
        let z = (mean - want) / (error * error + want_error * want_error).sqrt();
        eprintln!(
            "{}: mean {mean:.4} +- {error:.4} against {want:.4} +- {want_error:.4} (z {z:.1}), {stopped} of {} pixels stopped early",
            if planted { "self-decided (planted)" } else { "cross-fitted" },
            counts.len()
        );
        // The lucky runs are common: the test is only meaningful if pixels do stop on them.
        assert!(
            stopped > counts.len() / 4,
            "only {stopped} pixels stopped early: the scene does not exercise the rule"
        );
        match planted {
            false => assert!(z.abs() < 4.0, "biased: mean {mean} +- {error}, not {want}"),
            true => assert!(
                z < -4.0,
                "the planted self-decided rule was not caught: mean {mean} +- {error}"
            ),
        }
    }
}

#[test]
fn the_furnace_holds_and_converged_pixels_stop() {
    let Some(gpu) = common::gpu("the_furnace_holds_and_converged_pixels_stop") else {
        return;
    };
    // Emission 0.5, albedo 0.5: every pixel is 1 (to within 0.5^9 at depth 8: 0.998).
    let scene = builtin::furnace_sphere(0.5, 0.5);
    let want = 1.0 - 0.5f64.powi(9);
    let adaptive = Adaptive {
        threshold: 0.05,
        min_spp: 8,
    };
    // Both samplers: with Sobol each half is a sequence under its own scramble.
    for sampler in [SamplerKind::Independent, SamplerKind::Sobol] {
        let mut pt = tracer_with(&gpu.ctx, &scene, adaptive, false, sampler);
        let stats = pt.render(512, |_| {}).expect("render");
        let image = pt.read_image().expect("image");
        let counts = pt.read_sample_counts().expect("counts");
        let (mean, error) = mean_and_error(&image);
        assert!(
            ((mean - want) / error).abs() < 4.0,
            "furnace under adaptive sampling ({sampler:?}): {mean} +- {error}, want {want}"
        );
        // The furnace converges long before 512 samples: every pixel stops, and the render with it.
        let most = counts.iter().fold(0.0f32, |a, &b| a.max(b));
        assert!(most < 512.0, "a pixel took all 512 samples");
        assert!(
            counts.iter().all(|&n| n >= 8.0),
            "a pixel stopped before --min-spp"
        );
        assert_eq!(
            stats.samples_per_pixel, 512,
            "a converged render is complete"
        );
    }
}

#[test]
fn a_resumed_adaptive_render_is_the_one_never_stopped() {
    let Some(gpu) = common::gpu("a_resumed_adaptive_render_is_the_one_never_stopped") else {
        return;
    };
    let ctx = &gpu.ctx;
    let scene = builtin::cornell_box();
    let adaptive = Adaptive {
        threshold: 0.1,
        min_spp: 4,
    };
    let mut whole = tracer(ctx, &scene, adaptive, false);
    whole.render(48, |_| {}).expect("render");
    let want = whole.read_state().expect("state");

    let mut first = tracer(ctx, &scene, adaptive, false);
    first.render(20, |_| {}).expect("render");
    let state = first.read_state().expect("state");
    assert!(
        state.adaptive.is_some(),
        "the state holds no adaptive images"
    );
    // Through the EXR's channels, as a file resumes.
    let layer = state.layer();
    let mut channels: std::collections::BTreeMap<String, Vec<f32>> = (layer.channels.iter())
        .map(|(name, values)| (format!("state.{name}"), values.clone()))
        .collect();
    for (c, name) in ["R", "G", "B"].iter().enumerate() {
        channels.insert(
            name.to_string(),
            state
                .accumulation
                .iter()
                .skip(c)
                .step_by(4)
                .copied()
                .collect(),
        );
    }
    let read = vkrt::output::saved::state::RenderState::from_channels(SIZE, SIZE, &channels, "")
        .expect("state from channels");
    assert!(
        read == state,
        "the state does not survive the EXR's channels"
    );
    let mut second = tracer(ctx, &scene, adaptive, false);
    second.restore(read, 20).expect("restore");
    second.render(28, |_| {}).expect("render");
    let got = second.read_state().expect("state");
    assert!(
        got.accumulation == want.accumulation && got.adaptive == want.adaptive,
        "resumed at sample 20, the adaptive render differs from the one never stopped"
    );
}
