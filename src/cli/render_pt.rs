//! `vkrt render` with the path tracer: a range of the sample sequence (`--spp`, `--samples`),
//! optionally continuing a saved render (`--resume`), stopped early by a signal or
//! `--time-limit`, and written with its render record and state so it can be resumed or merged:
//!
//! ```text
//! resume file? -> range -> scene (hash) -> identity checked against the file -> device, upload
//! -> restore or start_at -> render_limited (signals, deadline) -> read_state -> EXR/PNG
//! ```

use super::args::RenderArgs;
use super::interrupt::{Interrupt, Interrupted};
use super::report::{frame_summary, mega_rate, pass_summary};
use super::{check_validation, context, load_scene, process_start, resolve_backend, upload, usage};
use anyhow::Context as _;
use std::ops::Range;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use vkrt::output::{self, ExrLayer, ImageMeta, OutputFormat};
use vkrt::render::aov::Aov;
use vkrt::render::part::{read_part, Part};
use vkrt::render::pathtracer::{RenderEnd, RenderLimits};
use vkrt::render::record::{parse_range, ranges_text, RenderIdentity, RenderRecord};
use vkrt::render::{PathTracer, PathTracerSettings, Vndf};
use vkrt::scene::hash::content_hash;

pub const DEFAULT_SPP: u32 = 256;

pub fn vndf_name(v: Vndf) -> &'static str {
    match v {
        Vndf::Heitz => "heitz",
        Vndf::SphericalCaps => "caps",
    }
}

pub(super) fn run(
    args: &RenderArgs,
    outputs: &[(PathBuf, OutputFormat)],
    asked_aovs: &[Aov],
) -> anyhow::Result<()> {
    let time_limit = match args.time_limit {
        None => None,
        Some(t) if t.is_finite() && t > 0.0 => Some(Duration::from_secs_f64(t)),
        Some(t) => {
            return Err(usage(format!(
                "--time-limit {t}: must be a positive number of seconds"
            )))
        }
    };
    let resume = match &args.resume {
        None => None,
        Some(path) => Some(read_part(path).map_err(|e| match e.is_content() {
            true => usage(format!("--resume: {e}")),
            false => anyhow::Error::new(e).context("--resume"),
        })?),
    };
    let asked = asked_range(args, resume.as_ref())?;
    let all_cameras = args.scene.camera.as_deref() == Some("all");
    if all_cameras && resume.is_some() {
        return Err(usage(
            "--camera all --resume: resume each frame from its own file with --camera INDEX",
        ));
    }
    let mut scene_args = args.scene.clone();
    if all_cameras {
        scene_args.camera = None;
    }
    let mut scene = load_scene(&scene_args, args.width as f32 / args.height as f32, true)?;
    let cameras: Vec<(Option<usize>, vkrt::scene::Camera)> = match all_cameras {
        false => vec![(None, scene.camera.clone())],
        true => (scene.cameras.iter().enumerate())
            .map(|(i, c)| (Some(i), c.camera.clone()))
            .collect(),
    };
    if cameras.is_empty() {
        return Err(usage(format!(
            "--camera all: '{}' places no camera",
            scene.name
        )));
    }
    if let Some(part) = &resume {
        check_resume(part, &identity(args, &scene), args, &asked, asked_aovs)?;
    }
    // The union of the AOVs asked for and those the resumed file has, each once, in order.
    let mut aovs: Vec<Aov> = asked_aovs.to_vec();
    for a in resume.iter().flat_map(|p| &p.aovs) {
        if !aovs.contains(a) {
            aovs.push(*a);
        }
    }
    let trace_aovs =
        !aovs.is_empty() || args.denoise || resume.as_ref().is_some_and(|p| p.state.aovs.is_some());
    if !aovs.is_empty() && !outputs.iter().any(|(_, f)| *f == OutputFormat::Exr) {
        return Err(usage(
            "--aov: the AOVs are layers of an .exr output; give -o FILE.exr",
        ));
    }

    let ctx = context(&args.device)?;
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
        aov: trace_aovs,
        ..Default::default()
    };
    let mut tracer = PathTracer::new(&ctx, scene_gpu, &cameras[0].1, settings)?;
    let interrupt = Interrupt::install()?;
    let limits = RenderLimits {
        deadline: time_limit.map(|t| process_start() + t),
        interrupt: Some(interrupt.flag()),
    };
    let mut resume = resume;
    for (k, (index, camera)) in cameras.iter().enumerate() {
        if k > 0 {
            tracer.set_camera(camera)?;
        }
        scene.camera = camera.clone();
        let frame_outputs: Vec<(PathBuf, OutputFormat)> = match index {
            None => outputs.to_vec(),
            Some(i) => (outputs.iter())
                .map(|(p, f)| (numbered(p, *i), *f))
                .collect(),
        };
        let frame = Frame {
            args,
            scene: &scene,
            outputs: &frame_outputs,
            aovs: &aovs,
            asked: asked.clone(),
            time_limit,
        };
        let end = frame.render(&mut tracer, resume.take(), &limits, &interrupt)?;
        if let Some(i) = index {
            if end == RenderEnd::TimeLimit && k + 1 < cameras.len() {
                println!(
                    "vkrt: time limit: cameras {}..{} not rendered (camera {i} is partial)",
                    i + 1,
                    cameras.len()
                );
                break;
            }
        }
    }
    check_validation(&ctx)?;
    Ok(())
}

/// `dir/name.ext` as `dir/name.NNNN.ext`: camera `index`'s file (`--camera all`), numbered as
/// image sequences are.
fn numbered(path: &std::path::Path, index: usize) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}.{index:04}.{ext}"))
}

/// What identifies this render of `scene` (through its current camera).
fn identity(args: &RenderArgs, scene: &vkrt::scene::Scene) -> RenderIdentity {
    let t = Instant::now();
    let scene_hash = content_hash(scene);
    log::info!(
        "scene hash {scene_hash} in {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    RenderIdentity {
        scene_hash,
        width: args.width,
        height: args.height,
        seed: args.seed,
        sampler: args.sampler.name().into(),
        max_depth: args.max_depth,
        clamp: args.clamp,
        vndf: vndf_name(args.vndf).into(),
    }
}

/// One image: a camera's sample range, saved with its record and state.
struct Frame<'a> {
    args: &'a RenderArgs,
    scene: &'a vkrt::scene::Scene,
    outputs: &'a [(PathBuf, OutputFormat)],
    aovs: &'a [Aov],
    asked: Range<u32>,
    time_limit: Option<Duration>,
}

impl Frame<'_> {
    /// Renders the frame (from `resume` when given) until done or stopped, and writes it. A
    /// signal is the error `Interrupted` once the samples are saved.
    fn render(
        &self,
        tracer: &mut PathTracer,
        resume: Option<Part>,
        limits: &RenderLimits<'_>,
        interrupt: &Interrupt,
    ) -> anyhow::Result<RenderEnd> {
        let Frame {
            args,
            scene,
            outputs,
            aovs,
            time_limit,
            ..
        } = *self;
        let asked = self.asked.clone();
        let backend = tracer.backend();
        let before = resume.as_ref().map_or(0, |p| p.record.samples_done());
        match resume {
            Some(part) => tracer.restore(part.state, asked.start + before)?,
            None => tracer.start_at(asked.start)?,
        }
        let todo = asked.end - asked.start - before;
        println!(
            "vkrt: rendering samples {}..{} of '{}' at {}x{}{}",
            asked.start + before,
            asked.end,
            scene.name,
            args.width,
            args.height,
            match &args.resume {
                Some(p) => format!(" (resuming {}, which holds {before})", p.display()),
                None => String::new(),
            }
        );
        let bar = indicatif::ProgressBar::new((asked.end - asked.start) as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{bar:40}] {pos}/{len} spp  {msg}  eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_position(before as u64);
        let pixels = args.width as f64 * args.height as f64;
        let start = Instant::now();
        let (stats, end) = tracer.render_limited(todo, limits, |done| {
            let secs = start.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!(
                "{:.2} Msamples/s",
                mega_rate(done as f64 * pixels, secs)
            ));
            bar.set_position((before + done) as u64);
        })?;
        bar.finish_and_clear();
        let elapsed = start.elapsed();
        let stopped_at = process_start().elapsed();
        let done = before + stats.samples_per_pixel;
        let signal = interrupt.received();
        if done == 0 {
            return match signal {
            Some((name, status)) => Err(Interrupted {
                status,
                message: format!("interrupted by {name} before any sample finished; nothing written"),
            }
            .into()),
            None => Err(anyhow::anyhow!(
                "--time-limit {:.3} s: no sample fits (vkrt had run {:.3} s before the first); nothing written",
                time_limit.unwrap_or_default().as_secs_f64(),
                stopped_at.as_secs_f64()
            )),
        };
        }

        let state = tracer.read_state()?;
        let mut tonemapped = tracer.read_tonemapped()?;
        let record = RenderRecord {
            identity: identity(args, scene),
            samples_per_dispatch: args.samples_per_dispatch,
            backend: backend.name().into(),
            asked: asked.clone(),
            done: std::iter::once(asked.start..asked.start + done).collect(),
        };
        let images = state.aov_images();
        let mut layers: Vec<ExrLayer> = match &images {
            Some(images) => aovs.iter().map(|&a| images.layer(a)).collect(),
            None => Vec::new(),
        };
        let mut rgba = state.beauty();
        let mut denoiser = String::new();
        match (args.denoise, &images) {
            // A render cut short by a signal saves at once: the denoise is for the finished one.
            (true, Some(_)) if signal.is_some() => {
                println!("vkrt: not denoised: the render was interrupted (resume it, or denoise after vkrt merge)")
            }
            (true, Some(images)) => {
                let t = Instant::now();
                let clean = vkrt::denoise::denoise(args.width, args.height, &rgba, images)?;
                println!(
                    "vkrt: denoised in {:.2} s ({})",
                    t.elapsed().as_secs_f64(),
                    vkrt::denoise::DENOISER
                );
                layers.push(vkrt::denoise::noisy_layer(&rgba));
                rgba = clean;
                tonemapped = output::tonemap_to_rgba8(&rgba);
                denoiser = vkrt::denoise::DENOISER.into();
            }
            _ => {}
        }
        layers.push(state.layer());
        let meta = ImageMeta {
            sampler: args.sampler.name().into(),
            spp: done,
            seed: args.seed,
            scene: scene.name.clone(),
            max_depth: args.max_depth,
            denoiser,
            attributes: record.attributes(),
        };
        for (path, format) in outputs {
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
        let secs = elapsed.as_secs_f64();
        let rendered = stats.samples_per_pixel;
        let written = outputs
            .iter()
            .map(|(p, _)| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ");
        println!(
            "vkrt: {} {}x{} {} spp in {:.2} s: {:.2} Msamples/s, {:.2} Mrays/s{}; wrote {}",
            scene.name,
            args.width,
            args.height,
            rendered,
            secs,
            mega_rate(pixels * rendered as f64, secs),
            mega_rate(stats.rays as f64, secs),
            if stats.invalid_samples > 0 {
                format!(", {} NaN/Inf samples discarded", stats.invalid_samples)
            } else {
                String::new()
            },
            written
        );
        println!(
            "vkrt: {} submissions; last frame: {}",
            stats.submissions,
            frame_summary(&tracer.last_frame_report())
        );
        if let Some(times) = tracer.pass_times() {
            println!("vkrt: GPU time of the last frame: {}", pass_summary(times));
        }
        let saved = format!(
            "saved {done} of {} samples per pixel (samples {}) to {written}",
            asked.end - asked.start,
            ranges_text(&record.done),
        );
        let exr = outputs.iter().find(|(_, f)| *f == OutputFormat::Exr);
        let how_to_go_on = exr.map_or(
            " (no .exr output: the samples cannot be resumed)".to_string(),
            |(p, _)| format!("; go on with --resume {}", p.display()),
        );
        match (end, signal) {
            (_, Some((name, status))) => Err(Interrupted {
                status,
                message: format!("interrupted by {name}: {saved}{how_to_go_on}"),
            }
            .into()),
            (RenderEnd::TimeLimit, None) => {
                println!(
                "vkrt: time limit of {:.3} s reached at {:.3} s (longest submission {:.3} s): {saved}{how_to_go_on}",
                time_limit.unwrap_or_default().as_secs_f64(),
                stopped_at.as_secs_f64(),
                tracer.longest_submission().as_secs_f64(),
            );
                Ok(end)
            }
            _ => Ok(end),
        }
    }
}

/// The sample indices to hold at the end: `--samples`, `0..--spp`, or the resumed file's.
fn asked_range(args: &RenderArgs, resume: Option<&Part>) -> anyhow::Result<Range<u32>> {
    let given = match (&args.samples, args.spp) {
        (Some(text), _) => Some(parse_range(text).map_err(|e| usage(format!("--samples: {e}")))?),
        (None, Some(0)) => return Err(usage("--spp must be at least 1")),
        (None, Some(spp)) => Some(0..spp),
        (None, None) => None,
    };
    Ok(match (given, resume) {
        (Some(r), _) => r,
        (None, Some(part)) => part.record.asked.clone(),
        (None, None) => 0..DEFAULT_SPP,
    })
}

/// A resumed file must be of this render: the same identity, dispatch size and start, holding
/// one prefix of the range, with AOV state if AOVs are asked for. Each failure is a usage error
/// (exit 2) naming the field.
fn check_resume(
    part: &Part,
    identity: &RenderIdentity,
    args: &RenderArgs,
    asked: &Range<u32>,
    aovs: &[Aov],
) -> anyhow::Result<()> {
    let file = part.path.display();
    let differs = |field: &str, theirs: String, ours: String| {
        usage(format!(
            "--resume {file}: {field} is {theirs} in the file but {ours} here; resume with the settings it was made with"
        ))
    };
    if let Some(m) = part.record.identity.mismatch(identity) {
        return Err(differs(m.field, m.ours, m.theirs));
    }
    let r = &part.record;
    if r.samples_per_dispatch != args.samples_per_dispatch {
        return Err(differs(
            "vkrt.samplesPerDispatch",
            r.samples_per_dispatch.to_string(),
            args.samples_per_dispatch.to_string(),
        ));
    }
    if r.asked.start != asked.start {
        return Err(differs(
            "vkrt.sampleStart",
            r.asked.start.to_string(),
            asked.start.to_string(),
        ));
    }
    let end = asked.start + r.samples_done();
    if r.done.len() > 1 || r.done.first().is_some_and(|d| d.start != asked.start) {
        return Err(usage(format!(
            "--resume {file}: vkrt.sampleRanges is {}, not one range from {}: combine such files with vkrt merge",
            ranges_text(&r.done),
            asked.start
        )));
    }
    if end > asked.end {
        return Err(usage(format!(
            "--resume {file}: it holds samples up to {end}, beyond the {}..{} asked for",
            asked.start, asked.end
        )));
    }
    if (!aovs.is_empty() || args.denoise) && part.state.aovs.is_none() {
        return Err(usage(format!(
            "--resume {file}: state has no AOVs, so --aov and --denoise cannot go on from it"
        )));
    }
    Ok(())
}
