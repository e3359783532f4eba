//! `vkrt render`: a still image, path traced or ambient occlusion, to EXR and/or PNG. Every
//! argument and output path is checked before the device is opened.

use super::args::{ModeArg, RenderArgs};
use super::report::{frame_summary, mega_rate, pass_summary};
use super::{check_image, check_validation, context, load_scene, resolve_backend, upload, usage};
use anyhow::Context as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;
use vkrt::gpu::Context;
use vkrt::output::{self, ExrLayer, ImageMeta, OutputFormat};
use vkrt::render::ao::{AoRenderer, AoSettings};
use vkrt::render::aov::Aov;
use vkrt::render::{PathTracer, PathTracerSettings, SceneGpu};
use vkrt::scene::Scene;

pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    check_image(args.width, args.height, args.spp)?;
    if args.samples_per_dispatch == 0 {
        return Err(usage("--samples-per-dispatch must be at least 1"));
    }
    if let Some(c) = args.clamp {
        if !(c.is_finite() && c > 0.0) {
            return Err(usage(format!("--clamp {c}: must be a positive number")));
        }
    }
    let outputs = if args.outputs.is_empty() {
        vec![
            PathBuf::from("out/render.exr"),
            PathBuf::from("out/render.png"),
        ]
    } else {
        args.outputs.clone()
    };
    let outputs = check_outputs(&outputs)?;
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
    if !aovs.is_empty() {
        if args.mode == ModeArg::Ao {
            return Err(usage(
                "--aov: AOVs come with the path tracer, not --mode ao",
            ));
        }
        if !outputs.iter().any(|(_, f)| *f == OutputFormat::Exr) {
            return Err(usage(
                "--aov: the AOVs are layers of an .exr output; give -o FILE.exr",
            ));
        }
    }
    if let Some(dot) = &args.dump_graph {
        check_dump_path(dot)?;
    }
    let scene = load_scene(
        &args.scene,
        args.width as f32 / args.height as f32,
        args.mode == ModeArg::Pt,
    )?;

    let ao_radius = parse_ao_radius(&args.ao_radius)?;
    if args.ao_rays == 0 {
        return Err(usage("--ao-rays must be at least 1"));
    }

    let ctx = context(&args.device)?;
    if args.mode == ModeArg::Ao {
        let scene_gpu = upload(&ctx, &scene)?;
        return render_ao(&args, &ctx, &scene, scene_gpu, ao_radius, &outputs);
    }
    let backend = resolve_backend(&ctx, args.backend)?;
    let scene_gpu = upload(&ctx, &scene)?;
    let settings = PathTracerSettings {
        backend,
        width: args.width,
        height: args.height,
        max_depth: args.max_depth,
        seed: args.seed,
        clamp: args.clamp,
        samples_per_dispatch: args.samples_per_dispatch,
        vndf: args.vndf,
        sampler: args.sampler,
        aov: !aovs.is_empty() || args.denoise,
        ..Default::default()
    };
    let mut tracer = PathTracer::new(&ctx, scene_gpu, &scene.camera, settings)?;

    let bar = indicatif::ProgressBar::new(args.spp as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{bar:40}] {pos}/{len} spp  {msg}  eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let pixels = args.width as f64 * args.height as f64;
    let start = Instant::now();
    let stats = tracer.render(args.spp, |done| {
        let secs = start.elapsed().as_secs_f64().max(1e-9);
        bar.set_message(format!(
            "{:.2} Msamples/s",
            mega_rate(done as f64 * pixels, secs)
        ));
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    let elapsed = start.elapsed();
    let mut rgba = tracer.read_image()?;
    let mut tonemapped = tracer.read_tonemapped()?;
    let images = match tracer.settings().aov {
        true => Some(tracer.read_aovs()?),
        false => None,
    };
    let mut layers: Vec<ExrLayer> = match &images {
        Some(images) => aovs.iter().map(|&a| images.layer(a)).collect(),
        None => Vec::new(),
    };
    let mut denoiser = String::new();
    if let (true, Some(images)) = (args.denoise, &images) {
        let start = Instant::now();
        let clean = vkrt::denoise::denoise(args.width, args.height, &rgba, images)?;
        println!(
            "vkrt: denoised in {:.2} s ({})",
            start.elapsed().as_secs_f64(),
            vkrt::denoise::DENOISER
        );
        layers.push(vkrt::denoise::noisy_layer(&rgba));
        rgba = clean;
        // The PNG is tonemapped from the denoised image on the CPU (the GPU pass's reference).
        tonemapped = output::tonemap_to_rgba8(&rgba);
        denoiser = vkrt::denoise::DENOISER.into();
    }

    let meta = ImageMeta {
        sampler: args.sampler.name().into(),
        spp: args.spp,
        seed: args.seed,
        scene: scene.name.clone(),
        max_depth: args.max_depth,
        denoiser,
    };
    for (path, format) in &outputs {
        match format {
            OutputFormat::Exr => {
                output::write_exr_layers(path, args.width, args.height, &rgba, &layers, &meta)?
            }
            OutputFormat::Png => {
                output::write_png_rgba8(path, args.width, args.height, &tonemapped)?
            }
        }
    }
    if let Some(path) = &args.dump_graph {
        let dot = tracer.graph_dot().context("no frame was rendered")?;
        std::fs::write(path, dot).with_context(|| format!("writing {}", path.display()))?;
    }
    check_validation(&ctx)?;
    let secs = elapsed.as_secs_f64();
    println!(
        "vkrt: {} {}x{} {} spp in {:.2} s: {:.2} Msamples/s, {:.2} Mrays/s{}; wrote {}",
        scene.name,
        args.width,
        args.height,
        args.spp,
        secs,
        mega_rate(pixels * args.spp as f64, secs),
        mega_rate(stats.rays as f64, secs),
        if stats.invalid_samples > 0 {
            format!(", {} NaN/Inf samples discarded", stats.invalid_samples)
        } else {
            String::new()
        },
        outputs
            .iter()
            .map(|(p, _)| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "vkrt: {} submissions; last frame: {}",
        stats.submissions,
        frame_summary(&tracer.last_frame_report())
    );
    if let Some(times) = tracer.pass_times() {
        println!("vkrt: GPU time of the last frame: {}", pass_summary(times));
    }
    Ok(())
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
    let mut ao = AoRenderer::new(ctx, scene_gpu, &scene.camera, settings)?;
    let start = Instant::now();
    ao.render(args.spp, |_| {})?;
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
        spp: args.spp,
        seed: args.seed,
        scene: scene.name.clone(),
        max_depth: 0,
        denoiser: String::new(),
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
        args.spp,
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
        outputs
            .iter()
            .map(|(p, _)| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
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
