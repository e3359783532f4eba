//! `vkrt bench --denoise`: what Open Image Denoise is worth on a scene. relMSE against a
//! high-spp reference of the noisy image at 4, 16, 64 and 256 spp and of the denoised one at
//! 4, 16 and 64, the time each denoise takes, and the sample count at which the noisy image
//! reaches the error of the denoised one at 16 spp.

use super::args::BenchArgs;
use super::bench_samplers::{reference, settings};
use std::sync::Arc;
use std::time::{Duration, Instant};
use vkrt::gpu::Context;
use vkrt::render::{PathTracer, PathTracerSettings, SamplerKind, SceneGpu};
use vkrt::scene::Scene;

/// The noisy image's sample counts, and those also denoised.
const NOISY: [u32; 4] = [4, 16, 64, 256];
const DENOISED: [u32; 3] = [4, 16, 64];
/// The denoised sample count the noisy image is matched against.
const MATCH: u32 = 16;

pub fn run(
    args: &BenchArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    scene_gpu: &Arc<SceneGpu>,
) -> anyhow::Result<()> {
    let reference = reference(args, ctx, scene, scene_gpu)?;
    let settings = PathTracerSettings {
        aov: true,
        ..settings(args, SamplerKind::default(), 0)
    };
    let (w, h) = (args.width, args.height);
    let mut t = PathTracer::new(ctx, scene_gpu.clone(), &scene.camera, settings)?;
    println!("| scene | size | spp | render (s) | relMSE noisy | relMSE denoised | denoise (s) |");
    println!("|---|---|---|---|---|---|---|");
    let (mut done, mut render_time) = (0, Duration::ZERO);
    let mut noisy_errors = Vec::new();
    let mut matched = None;
    for spp in NOISY {
        let start = Instant::now();
        t.render(spp - done, |_| {})?;
        render_time += start.elapsed();
        done = spp;
        let image = t.read_image()?;
        let noisy = reference.relmse_against(&image);
        noisy_errors.push((spp, noisy));
        let (mut denoised, mut seconds) = (String::from("-"), String::from("-"));
        if DENOISED.contains(&spp) {
            let aov = t.read_aovs()?;
            let start = Instant::now();
            let rgba = vkrt::denoise::denoise(w, h, &image, &aov)?;
            let secs = start.elapsed().as_secs_f64();
            let e = reference.relmse_against(&rgba);
            if spp == MATCH {
                matched = Some(e);
            }
            denoised = format!("{e:.4e}");
            seconds = format!("{secs:.3}");
        }
        println!(
            "| {} | {w}x{h} | {spp} | {:.2} | {noisy:.4e} | {denoised} | {seconds} |",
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
    Ok(())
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
