//! `vkrt render`: a still image, path traced or ambient occlusion, to EXR and/or PNG. Every
//! argument and output path is checked before the device is opened.

use super::args::{ModeArg, RenderArgs};
use super::render_pt;
use super::report::pass_summary;
use super::{check_image, check_validation, context, load_scene, upload, usage};
use anyhow::Context as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;
use vkrt::gpu::Context;
use vkrt::output::aov::Aov;
use vkrt::output::{self, ImageMeta, OutputFormat};
use vkrt::render::techniques::ao::AoSettings;
use vkrt::render::SceneGpu;
use vkrt::scene::Scene;
use vkrt::session::AoSession;

pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    if let (Some(frames), Some(fps)) = (&args.frames, args.fps) {
        return super::render_frames::run(&args, frames, fps);
    }
    check_image(
        args.width,
        args.height,
        args.spp.unwrap_or(render_pt::DEFAULT_SPP),
    )?;
    if args.samples_per_dispatch == 0 {
        return Err(usage("--samples-per-dispatch must be at least 1"));
    }
    if let Some(c) = args.clamp {
        if !(c.is_finite() && c > 0.0) {
            return Err(usage(format!("--clamp {c}: must be a positive number")));
        }
    }
    if let Some(t) = args.noise_threshold {
        if !(t.is_finite() && t > 0.0) {
            return Err(usage(format!(
                "--noise-threshold {t}: must be a positive number (0.01 to 0.1 is usual)"
            )));
        }
        if args.mode != ModeArg::Pt {
            return Err(usage(
                "--noise-threshold: adaptive sampling is the path tracer's",
            ));
        }
    }
    let outputs = check_outputs(&outputs(&args))?;
    // In the order given, each once.
    let aovs: Vec<Aov> = (args.aov.iter().enumerate())
        .filter(|(i, a)| !args.aov[..*i].contains(a))
        .map(|(_, a)| *a)
        .collect();
    if args.denoise {
        if args.mode == ModeArg::Ao {
            return Err(usage(
                "--denoise: the denoiser is for the path tracer, not --mode ao",
            ));
        }
        vkrt::denoise::available().map_err(|e| usage(format!("--denoise: {e}")))?;
    }
    if !aovs.is_empty() && args.mode == ModeArg::Ao {
        return Err(usage(
            "--aov: AOVs come with the path tracer, not --mode ao",
        ));
    }
    if let Some(dot) = &args.dump_graph {
        check_dump_path(dot)?;
    }
    let ao_radius = parse_ao_radius(&args.ao_radius)?;
    if args.ao_rays == 0 {
        return Err(usage("--ao-rays must be at least 1"));
    }
    if args.mode == ModeArg::Ao {
        for (flag, given) in [
            ("--samples", args.samples.is_some()),
            ("--resume", args.resume.is_some()),
            ("--time-limit", args.time_limit.is_some()),
        ] {
            if given {
                return Err(usage(format!(
                    "{flag}: sample ranges, resuming and time limits are for the path tracer, not --mode ao"
                )));
            }
        }
        let scene = load_scene(&args.scene, args.width as f32 / args.height as f32, false)?;
        let ctx = context(&args.device)?;
        let scene_gpu = upload(&ctx, &scene)?;
        return render_ao(&args, &ctx, &scene, scene_gpu, ao_radius, &outputs);
    }
    render_pt::run(&args, &outputs, &aovs)
}

/// `-o`'s paths, or out/render.exr and out/render.png.
pub(super) fn outputs(args: &RenderArgs) -> Vec<PathBuf> {
    if args.outputs.is_empty() {
        vec![
            PathBuf::from("out/render.exr"),
            PathBuf::from("out/render.png"),
        ]
    } else {
        args.outputs.clone()
    }
}

/// `vkrt render --mode ao`: accumulates `--spp` frames of AO and writes R=G=B (PNG: the AO
/// sRGB-encoded, no tonemapping).
fn render_ao(
    args: &RenderArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    scene_gpu: Arc<SceneGpu>,
    radius: Option<f32>,
    outputs: &[(PathBuf, OutputFormat)],
) -> anyhow::Result<()> {
    let settings = AoSettings {
        width: args.width,
        height: args.height,
        radius,
        rays: args.ao_rays,
        seed: args.seed,
        half_res: args.ao_half_res,
        interleave: args.ao_interleave,
        filter: args.ao_filter,
        blue_noise: !args.ao_white_noise,
        ..AoSettings::default()
    };
    let mut ao = AoSession::new(ctx, scene_gpu, &scene.camera, settings)?;
    let start = Instant::now();
    let frames = args.spp.unwrap_or(render_pt::DEFAULT_SPP);
    ao.render(frames, |_| {})?;
    let rgba = ao.read_image()?;
    // The PNG is the display encoding the AO frame made on the GPU, as for the path tracer.
    let display = ao.read_display()?;
    let secs = start.elapsed().as_secs_f64();
    if let Some(times) = ao.pass_times() {
        println!(
            "vkrt: GPU time of the last AO frame: {}",
            pass_summary(times)
        );
    }
    if let Some(path) = &args.dump_graph {
        let dot = ao.graph_dot().context("no frame was rendered")?;
        std::fs::write(path, dot).with_context(|| format!("writing {}", path.display()))?;
    }
    let meta = ImageMeta {
        sampler: String::new(),
        spp: frames,
        seed: args.seed,
        scene: scene.name.clone(),
        max_depth: 0,
        denoiser: String::new(),
        attributes: Vec::new(),
    };
    for (path, format) in outputs {
        match format {
            OutputFormat::Exr => output::write_exr(path, args.width, args.height, &rgba, &meta)?,
            OutputFormat::Png => output::write_png_rgba8(path, args.width, args.height, &display)?,
        }
    }
    check_validation(ctx)?;
    println!(
        "vkrt: {} AO {}x{} {} frames x {} rays, radius {}, filter {}{}{} in {:.2} s; wrote {}",
        scene.name,
        args.width,
        args.height,
        frames,
        args.ao_rays,
        radius.map_or("inf".to_string(), |r| format!("{r}")),
        args.ao_filter,
        if args.ao_half_res {
            ", half resolution"
        } else {
            ""
        },
        if args.ao_interleave {
            ", interleaved"
        } else {
            ""
        },
        secs,
        vkrt::output::paths_text(outputs)
    );
    Ok(())
}

/// `--ao-radius`: a positive length or `inf`.
fn parse_ao_radius(text: &str) -> anyhow::Result<Option<f32>> {
    if text.eq_ignore_ascii_case("inf") {
        return Ok(None);
    }
    match text.parse::<f32>() {
        Ok(r) if r.is_infinite() && r > 0.0 => Ok(None),
        Ok(r) if r.is_finite() && r > 0.0 => Ok(Some(r)),
        _ => Err(usage(format!(
            "--ao-radius {text}: must be a positive number or inf"
        ))),
    }
}

/// Checks every output before any rendering, so a typo costs nothing and no half-written file is left.
fn check_outputs(outputs: &[PathBuf]) -> anyhow::Result<Vec<(PathBuf, OutputFormat)>> {
    if outputs.len() > 2 {
        return Err(usage(
            "-o may be given at most twice (one .exr and one .png)",
        ));
    }
    let mut checked = Vec::new();
    for path in outputs {
        let format = OutputFormat::from_path(path).map_err(|e| usage(e.to_string()))?;
        if checked.iter().any(|(_, f)| *f == format) {
            return Err(usage(format!(
                "{}: a second output of the same format",
                path.display()
            )));
        }
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&dir).map_err(|e| {
            usage(format!(
                "{}: cannot create directory {}: {e}",
                path.display(),
                dir.display()
            ))
        })?;
        let probe = dir.join(format!(".vkrt-write-test-{}", std::process::id()));
        std::fs::write(&probe, b"").map_err(|e| {
            usage(format!(
                "{}: directory {} is not writable: {e}",
                path.display(),
                dir.display()
            ))
        })?;
        let _ = std::fs::remove_file(&probe);
        if path.is_dir() {
            return Err(usage(format!("{}: is a directory", path.display())));
        }
        checked.push((path.clone(), format));
    }
    Ok(checked)
}

/// A `--dump-graph` path must be writable before the render starts.
fn check_dump_path(path: &Path) -> anyhow::Result<()> {
    if path.is_dir() {
        return Err(usage(format!(
            "--dump-graph {}: is a directory",
            path.display()
        )));
    }
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| {
            usage(format!(
                "--dump-graph {}: cannot create directory {}: {e}",
                path.display(),
                dir.display()
            ))
        })?;
    }
    Ok(())
}
