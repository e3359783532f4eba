//! The viewer's real-time denoiser (src/render/svgf/, SVGF), through its headless front end with
//! the path tracer at one sample a pixel a frame, against a path-traced reference:
//! - a still camera: the error falls frame by frame, from well below the noisy first frame's to
//!   below the accumulation's at the same samples; a planted one-sample history fails it;
//! - an orbit: the error of every frame stays within a bound (ghosting: a history that does not
//!   follow the surfaces), measured per frame as the AO orbit test measures its (tests/ao.rs),
//!   and the picture flickers far less than the undenoised one; planted reprojection that takes
//!   the same pixel however the camera moved fails it.
//!
//! Every test runs under the validation layer (common::gpu), which fails it on any message.

use crate::common;

use glam::{Vec3, Vec4Swizzles};
use std::sync::Arc;
use vkrt::compare::metrics::Reference;
use vkrt::render::techniques::svgf::{SvgfOutput, SvgfSettings, TemporalShader};
use vkrt::render::SceneGpu;
use vkrt::scene::{Camera, Scene};
use vkrt::session::Progressive;
use vkrt::session::SvgfSession;

const W: u32 = 48;
const H: u32 = 48;
const DEPTH: u32 = 8;

fn pt(seed: u32) -> vkrt::session::RenderSettings {
    common::settings(W, H, DEPTH, seed)
}

fn settings() -> SvgfSettings {
    SvgfSettings {
        width: W,
        height: H,
        ..SvgfSettings::default()
    }
}

fn renderer(
    gpu: &common::GpuTest,
    scene: &Arc<SceneGpu>,
    camera: &Camera,
    temporal: Option<TemporalShader>,
) -> SvgfSession {
    SvgfSession::new(
        &gpu.ctx,
        scene.clone(),
        camera,
        settings(),
        &pt(5),
        temporal,
    )
    .expect("svgf renderer")
}

fn reference(gpu: &common::GpuTest, scene: &Scene, camera: &Camera, spp: u32) -> Reference {
    let mut scene = scene.clone();
    scene.camera = camera.clone();
    let halves: Vec<Vec<f32>> = [101, 202]
        .iter()
        .map(|&seed| common::render(&gpu.ctx, &scene, pt(seed), spp))
        .collect();
    Reference::from_halves(&halves[0], &halves[1])
}

/// relMSE of SVGF after each of `checkpoints` frames of a still camera, and of the path tracer's
/// accumulation at the same samples.
fn still_errors(
    gpu: &common::GpuTest,
    scene: &Scene,
    reference: &Reference,
    temporal: Option<TemporalShader>,
    checkpoints: &[u32],
) -> Vec<(u32, f64, f64)> {
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, scene).expect("upload"));
    // Independent samples: each frame as noisy as a real-time frame is. (With Sobol and roulette
    // from bounce 5 a 48x48 frame is clean enough that after 64 frames the plain accumulation
    // matches the filter, and the test would no longer be about filtering.)
    let independent = vkrt::session::RenderSettings {
        sampler: vkrt::render::SamplerKind::Independent,
        ..pt(5)
    };
    let mut r = SvgfSession::new(
        &gpu.ctx,
        scene_gpu.clone(),
        &scene.camera,
        settings(),
        &independent,
        temporal,
    )
    .expect("svgf renderer");
    let mut out = Vec::new();
    let mut frames = 0;
    for &k in checkpoints {
        while frames < k {
            r.render_frame().expect("frame");
            frames += 1;
        }
        let svgf = reference.relmse_against(&r.read_image().expect("image"));
        let noisy = reference.relmse_against(&r.read_noisy().expect("noisy"));
        out.push((k, svgf, noisy));
    }
    out
}

const CHECKPOINTS: [u32; 7] = [1, 2, 4, 8, 16, 32, 64];

/// Measured (lavapipe, 48x48 Cornell box, depth 8, independent samples, reference 2 x 1024 spp):
/// relMSE after 1, 2, 4, 8, 16, 32, 64 frames 9.5e-2, 7.9e-2, 3.3e-2, 2.0e-2, 1.5e-2, 5.8e-3,
/// 2.8e-3 against the accumulation's 2.7e-1 ... 4.5e-3 (2.8x lower on the first frame, 1.6x after
/// 64); the planted one-sample history rises and never falls below the first frame's.
#[test]
fn a_still_camera_lowers_the_error_frame_by_frame() {
    let Some(gpu) = common::gpu("a_still_camera_lowers_the_error_frame_by_frame") else {
        return;
    };
    let scene = vkrt::scene::builtin::cornell_box();
    let reference = reference(&gpu, &scene, &scene.camera, 1024);
    let check = |errors: &[(u32, f64, f64)]| -> Result<(), String> {
        for w in errors.windows(2) {
            if w[1].1 >= w[0].1 {
                return Err(format!(
                    "the error rose from {:.4e} after {} frames to {:.4e} after {}",
                    w[0].1, w[0].0, w[1].1, w[1].0
                ));
            }
        }
        let (_, first, first_noisy) = errors[0];
        if first * 2.5 >= first_noisy {
            return Err(format!(
                "the first frame: relMSE {first:.4e} against the noisy {first_noisy:.4e}"
            ));
        }
        let &(k, last, last_noisy) = errors.last().unwrap();
        if last >= last_noisy {
            return Err(format!(
                "after {k} frames: relMSE {last:.4e}, the accumulation's {last_noisy:.4e}"
            ));
        }
        Ok(())
    };
    let errors = still_errors(&gpu, &scene, &reference, None, &CHECKPOINTS);
    for (k, svgf, noisy) in &errors {
        println!(
            "still, {k:3} frames: relMSE SVGF {svgf:.4e}, accumulation {noisy:.4e} ({:.1}x)",
            noisy / svgf
        );
    }
    println!("the reference's own relMSE {:.2e}", reference.own_relmse());
    check(&errors).unwrap();

    let planted = still_errors(
        &gpu,
        &scene,
        &reference,
        Some(&vkrt::shaders::TESTS_SVGF_NO_HISTORY_COMP),
        &CHECKPOINTS,
    );
    for (k, svgf, _) in &planted {
        println!("planted one-sample history, {k:3} frames: relMSE {svgf:.4e}");
    }
    let rejected = check(&planted);
    println!("planted: {rejected:?}");
    assert!(rejected.is_err(), "the planted one-sample history passed");
}

/// The camera of frame `k` of an orbit (`degrees` a frame) about the Cornell box's vertical axis.
fn orbit(camera: &Camera, k: u32, degrees: f32) -> Camera {
    let centre = Vec3::new(0.0, 0.5, 0.0);
    let eye = camera.transform.w_axis.xyz();
    let rotation = glam::Quat::from_rotation_y((degrees * k as f32).to_radians());
    let mut c = Camera::look_at(centre + rotation * (eye - centre), centre, camera.yfov());
    c.projection = camera.projection;
    c
}

/// Per-pose references along an orbit: two independent halves of `spp` samples from one path
/// tracer each (a pipeline build costs lavapipe seconds).
fn orbit_references(
    gpu: &common::GpuTest,
    scene: &Scene,
    poses: &[Camera],
    spp: u32,
) -> Vec<Reference> {
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, scene).expect("upload"));
    let mut halves: Vec<Vec<Vec<f32>>> = Vec::new();
    for seed in [101, 202] {
        let mut tracer = Progressive::new(&gpu.ctx, scene_gpu.clone(), &poses[0], pt(seed))
            .expect("path tracer");
        halves.push(
            poses
                .iter()
                .map(|pose| {
                    tracer.set_camera(pose).expect("camera");
                    tracer.render(spp, |_| {}).expect("render");
                    tracer.read_image().expect("image")
                })
                .collect(),
        );
    }
    (0..poses.len())
        .map(|k| Reference::from_halves(&halves[0][k], &halves[1][k]))
        .collect()
}

/// Mean absolute frame-to-frame difference of `sequence`'s displayed luminance (tonemapped, as
/// the viewer shows it) over pixels where the references' moved by under 0.01 (static regions),
/// as tests/ao.rs measures flicker.
fn flicker(sequence: &[Vec<f32>], references: &[Vec<f32>]) -> f64 {
    let y = |p: &[f32]| {
        let t = vkrt::output::tonemap([p[0], p[1], p[2]]);
        0.2126 * t[0] as f64 + 0.7152 * t[1] as f64 + 0.0722 * t[2] as f64
    };
    let (mut sum, mut count) = (0.0f64, 0usize);
    for k in 1..sequence.len() {
        let pixels = sequence[k]
            .chunks_exact(4)
            .zip(sequence[k - 1].chunks_exact(4))
            .zip(
                references[k]
                    .chunks_exact(4)
                    .zip(references[k - 1].chunks_exact(4)),
            );
        for ((a, b), (ra, rb)) in pixels {
            if (y(ra) - y(rb)).abs() < 0.01 {
                sum += (y(a) - y(b)).abs();
                count += 1;
            }
        }
    }
    sum / count as f64
}

/// One pass along the orbit: per pose, SVGF's image and the path tracer's one-sample image.
fn orbit_sequence(
    gpu: &common::GpuTest,
    scene: &Scene,
    poses: &[Camera],
    temporal: Option<TemporalShader>,
) -> (Vec<Vec<f32>>, Vec<Vec<f32>>) {
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, scene).expect("upload"));
    let mut r = renderer(gpu, &scene_gpu, &poses[0], temporal);
    // Looking at the start first, as a user does before orbiting.
    for _ in 0..16 {
        r.render_frame().expect("warm-up");
    }
    let mut svgf = Vec::new();
    let mut noisy = Vec::new();
    for pose in poses {
        r.set_camera(pose);
        r.render_frame().expect("frame");
        svgf.push(r.read_image().expect("image"));
        noisy.push(r.read_noisy().expect("noisy"));
    }
    (svgf, noisy)
}

const ORBIT_DEGREES: f32 = 1.0;

/// Motion: 20 frames of an orbit (1 degree a frame) after 16 frames of looking at the start.
/// Every frame's relMSE against that pose's reference stays within a bound (a history that does
/// not follow the surfaces leaves ghosts of where edges were), and static regions flicker far
/// less than the one-sample images the filter starts from. Measured: see issue 16's note.
#[test]
fn an_orbit_keeps_ghosting_within_a_bound_and_does_not_flicker() {
    let Some(gpu) = common::gpu("an_orbit_keeps_ghosting_within_a_bound_and_does_not_flicker")
    else {
        return;
    };
    let scene = vkrt::scene::builtin::cornell_box();
    let poses: Vec<Camera> = (1..=20)
        .map(|k| orbit(&scene.camera, k, ORBIT_DEGREES))
        .collect();
    let references = orbit_references(&gpu, &scene, &poses, 128);
    let means: Vec<Vec<f32>> = references.iter().map(|r| r.mean_rgba()).collect();
    let measure = |temporal: Option<TemporalShader>, what: &str| -> (f64, f64, f64) {
        let (svgf, noisy) = orbit_sequence(&gpu, &scene, &poses, temporal);
        let errors: Vec<f64> = svgf
            .iter()
            .zip(&references)
            .map(|(image, r)| r.relmse_against(image))
            .collect();
        let noisy_errors: Vec<f64> = noisy
            .iter()
            .zip(&references)
            .map(|(image, r)| r.relmse_against(image))
            .collect();
        let worst = errors.iter().cloned().fold(0.0, f64::max);
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let noisy_mean = noisy_errors.iter().sum::<f64>() / noisy_errors.len() as f64;
        let ratio = flicker(&noisy, &means) / flicker(&svgf, &means);
        println!(
            "{what}: relMSE mean {mean:.4e}, worst frame {worst:.4e} (one sample: mean \
             {noisy_mean:.4e}); flicker {ratio:.1}x less than one sample; per frame {:?}",
            errors
                .iter()
                .map(|e| format!("{e:.3e}"))
                .collect::<Vec<_>>()
        );
        (worst, mean, ratio)
    };
    let check = |(worst, mean, ratio): (f64, f64, f64)| -> Result<(), String> {
        if worst >= MAX_WORST || mean >= MAX_MEAN {
            return Err(format!(
                "relMSE worst frame {worst:.4e} (bound {MAX_WORST}), mean {mean:.4e} (bound \
                 {MAX_MEAN})"
            ));
        }
        if ratio < MIN_FLICKER_FACTOR {
            return Err(format!("flicker only {ratio:.1}x less than one sample's"));
        }
        Ok(())
    };
    check(measure(None, "SVGF")).unwrap();
    let planted = check(measure(
        Some(&vkrt::shaders::TESTS_SVGF_NO_REPROJECTION_COMP),
        "planted: no reprojection",
    ));
    println!("planted: {planted:?}");
    assert!(planted.is_err(), "the planted same-pixel history passed");
}

/// The orbit's bounds. Measured (lavapipe, 48x48, depth 8, references 2 x 128 spp): relMSE worst
/// frame 0.070, mean 0.032, flicker 7.1x less than one sample's; planted same-pixel history:
/// worst 0.152, mean 0.063 (its ghosts grow frame by frame), flicker 14.7x less.
const MAX_WORST: f64 = 0.1;
const MAX_MEAN: f64 = 0.045;
const MIN_FLICKER_FACTOR: f64 = 5.0;

/// The debug views: after `n` frames of a still camera every pixel's history is `n` long (shown
/// as n / max_history), and the variance view shows a finite, positive noise estimate.
#[test]
fn debug_views_show_the_history_length_and_the_variance() {
    let Some(gpu) = common::gpu("debug_views_show_the_history_length_and_the_variance") else {
        return;
    };
    let scene = vkrt::scene::builtin::cornell_box();
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &scene).expect("upload"));
    let mut r = renderer(&gpu, &scene_gpu, &scene.camera, None);
    r.set_output(SvgfOutput::History);
    let frames = 6;
    for _ in 0..frames {
        r.render_frame().expect("frame");
    }
    let want = frames as f32 / settings().max_history;
    let history = r.read_image().expect("image");
    let full = history
        .chunks_exact(4)
        .filter(|p| (p[0] - want).abs() < 1e-6)
        .count();
    assert_eq!(
        full,
        (W * H) as usize,
        "pixels showing a history of {frames}"
    );
    r.set_output(SvgfOutput::Variance);
    r.render_frame().expect("frame");
    let sigma: Vec<f32> = r
        .read_image()
        .expect("image")
        .chunks_exact(4)
        .map(|p| p[0])
        .collect();
    assert!(sigma.iter().all(|s| s.is_finite() && *s >= 0.0));
    let positive = sigma.iter().filter(|&&s| s > 0.0).count();
    assert!(
        positive > sigma.len() / 2,
        "{positive} pixels with a noise estimate"
    );
}
