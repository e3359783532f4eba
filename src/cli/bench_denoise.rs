//! `vkrt bench --denoise`: what the denoisers are worth on a scene. relMSE and FLIP against a
//! high-spp reference of the noisy image at 4, 16, 64 and 256 spp and of Open Image Denoise's
//! at 4, 16 and 64, the time each denoise takes, and the sample count at which the noisy image
//! reaches the error of the denoised one at 16 spp; then the viewer's SVGF (one sample a frame)
//! after 1, 4, 16 and 64 frames of a still camera, and after 16 frames of an orbit.

use super::args::BenchArgs;
use super::bench_samplers::{reference, settings};
use std::sync::Arc;
use std::time::{Duration, Instant};
use vkrt::compare::metrics::flip;
use vkrt::gpu::Context;
use vkrt::render::techniques::svgf::SvgfSettings;
use vkrt::render::{SamplerKind, SceneGpu};
use vkrt::scene::{Camera, Scene};
use vkrt::session::SvgfSession;
use vkrt::session::{Progressive, RenderSettings};

/// The noisy image's sample counts, and those also denoised.
const NOISY: [u32; 4] = [4, 16, 64, 256];
const DENOISED: [u32; 3] = [4, 16, 64];
/// The denoised sample count the noisy image is matched against.
const MATCH: u32 = 16;
/// SVGF's frames of a still camera measured, and the orbit's (after as many still frames).
const SVGF_STILL: [u32; 4] = [1, 4, 16, 64];
const SVGF_ORBIT: u32 = 16;
const ORBIT_DEGREES: f32 = 1.0;

pub fn run(
    args: &BenchArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    scene_gpu: &Arc<SceneGpu>,
) -> anyhow::Result<()> {
    let reference = reference(args, ctx, scene, scene_gpu)?;
    let settings = RenderSettings {
        aov: true,
        ..settings(args, SamplerKind::default(), 0)
    };
    let (w, h) = (args.width, args.height);
    let mut t = Progressive::new(ctx, scene_gpu.clone(), &scene.camera, settings.clone())?;
    let reference_image = reference.mean_rgba();
    let errors = |image: &[f32]| {
        (
            reference.relmse_against(image),
            flip(&reference_image, image, w, h),
        )
    };
    println!(
        "| scene | size | spp | render (s) | relMSE noisy | FLIP noisy | relMSE OIDN | FLIP OIDN \
         | denoise (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let (mut done, mut render_time) = (0, Duration::ZERO);
    let mut noisy_errors = Vec::new();
    let mut matched = None;
    for spp in NOISY {
        let start = Instant::now();
        t.render(spp - done, |_| {})?;
        render_time += start.elapsed();
        done = spp;
        let image = t.read_image()?;
        let (noisy, noisy_flip) = errors(&image);
        noisy_errors.push((spp, noisy));
        let (mut denoised, mut seconds) = (String::from("- | -"), String::from("-"));
        if DENOISED.contains(&spp) {
            let aov = t.read_aovs()?;
            let start = Instant::now();
            let rgba = vkrt::denoise::denoise(w, h, &image, &aov)?;
            let secs = start.elapsed().as_secs_f64();
            let (e, f) = errors(&rgba);
            if spp == MATCH {
                matched = Some(e);
            }
            denoised = format!("{e:.4e} | {f:.4}");
            seconds = format!("{secs:.3}");
        }
        println!(
            "| {} | {w}x{h} | {spp} | {:.2} | {noisy:.4e} | {noisy_flip:.4} | {denoised} | \
             {seconds} |",
            scene.name,
            render_time.as_secs_f64()
        );
    }
    if let Some(target) = matched {
        println!(
            "the noisy image reaches the denoised {MATCH}-spp relMSE {target:.4e} at {}",
            matching_spp(&noisy_errors, target)
        );
    }
    svgf(args, ctx, scene, scene_gpu, &settings, &errors)
}

/// SVGF as the viewer runs it: the path tracer at one sample a pixel a frame, filtered. A still
/// camera against the reference; an orbit about the scene's centre (after as many still frames)
/// against a reference of its last pose.
fn svgf(
    args: &BenchArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    scene_gpu: &Arc<SceneGpu>,
    pt: &RenderSettings,
    errors: &dyn Fn(&[f32]) -> (f64, f64),
) -> anyhow::Result<()> {
    let (w, h) = (args.width, args.height);
    let settings = SvgfSettings {
        width: w,
        height: h,
        ..SvgfSettings::default()
    };
    let make = || {
        SvgfSession::new(
            ctx,
            scene_gpu.clone(),
            &scene.camera,
            settings.clone(),
            pt,
            None,
        )
    };
    // The orbit's last pose has a reference of its own, made first so the table is one piece.
    let poses: Vec<Camera> = (1..=SVGF_ORBIT).map(|k| orbit(scene, k)).collect();
    let last = poses
        .last()
        .expect("an orbit of at least one frame")
        .clone();
    let mut end = scene.clone();
    end.camera = last;
    let end_reference = reference(args, ctx, &end, scene_gpu)?;
    let end_image = end_reference.mean_rgba();
    println!(
        "| scene | size | SVGF | frames | relMSE accumulated | FLIP accumulated | relMSE SVGF \
         | FLIP SVGF | ms a frame |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut r = make()?;
    let (mut done, mut time) = (0, Duration::ZERO);
    for frames in SVGF_STILL {
        let start = Instant::now();
        while done < frames {
            r.render_frame()?;
            done += 1;
        }
        time += start.elapsed();
        let (noisy, noisy_flip) = errors(&r.read_noisy()?);
        let (e, f) = errors(&r.read_image()?);
        println!(
            "| {} | {w}x{h} | still | {frames} | {noisy:.4e} | {noisy_flip:.4} | {e:.4e} | {f:.4} \
             | {:.1} |",
            scene.name,
            time.as_secs_f64() * 1e3 / done as f64
        );
    }
    let mut r = make()?;
    for _ in 0..SVGF_ORBIT {
        r.render_frame()?;
    }
    let start = Instant::now();
    for pose in &poses {
        r.set_camera(pose);
        r.render_frame()?;
    }
    let ms = start.elapsed().as_secs_f64() * 1e3 / poses.len() as f64;
    let moved = |image: &[f32]| {
        (
            end_reference.relmse_against(image),
            flip(&end_image, image, w, h),
        )
    };
    let (noisy, noisy_flip) = moved(&r.read_noisy()?);
    let (e, f) = moved(&r.read_image()?);
    println!(
        "| {} | {w}x{h} | orbit, {ORBIT_DEGREES} deg a frame | {SVGF_ORBIT} | {noisy:.4e} \
         | {noisy_flip:.4} | {e:.4e} | {f:.4} | {ms:.1} |",
        scene.name
    );
    println!(
        "(in the orbit, 'accumulated' is the path tracer's one sample since the camera last moved)"
    );
    Ok(())
}

/// The camera of frame `k` of an orbit about the vertical axis through the scene's centre.
fn orbit(scene: &Scene, k: u32) -> Camera {
    let centre = scene
        .bounds()
        .map(|(lo, hi)| (lo + hi) * 0.5)
        .unwrap_or(glam::Vec3::ZERO);
    let turn = glam::Mat4::from_translation(centre)
        * glam::Mat4::from_rotation_y((ORBIT_DEGREES * k as f32).to_radians())
        * glam::Mat4::from_translation(-centre);
    let mut camera = scene.camera.clone();
    camera.transform = turn * camera.transform;
    camera
}

/// The sample count at which relMSE reaches `target`: interpolated on log-log axes between the
/// measured counts that bracket it, or extrapolated past the last one at relMSE ~ 1/spp (an
/// unbiased estimator's rate).
fn matching_spp(errors: &[(u32, f64)], target: f64) -> String {
    let log = |v: f64| v.max(1e-300).ln();
    for pair in errors.windows(2) {
        let ((a, ea), (b, eb)) = (pair[0], pair[1]);
        if ea >= target && target >= eb && ea > eb {
            let f = (log(ea) - log(target)) / (log(ea) - log(eb));
            let spp = (log(a as f64) + f * (log(b as f64) - log(a as f64))).exp();
            return format!("{spp:.0} spp (interpolated)");
        }
    }
    match (errors.first(), errors.last()) {
        (Some(&(a, ea)), _) if target > ea => format!("under {a} spp"),
        (_, Some(&(b, eb))) => format!(
            "about {:.0} spp (extrapolated as 1/spp)",
            b as f64 * eb / target
        ),
        _ => "-".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::matching_spp;

    #[test]
    fn matching_interpolates_on_log_log_axes_and_extrapolates_as_one_over_spp() {
        let errors = [(4, 0.4), (16, 0.1), (64, 0.025), (256, 0.00625)];
        assert_eq!(matching_spp(&errors, 0.05), "32 spp (interpolated)");
        assert_eq!(
            matching_spp(&errors, 0.001),
            "about 1600 spp (extrapolated as 1/spp)"
        );
        assert_eq!(matching_spp(&errors, 1.0), "under 4 spp");
    }
}
