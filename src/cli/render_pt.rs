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
use super::test_hold::TestHold;
use super::{check_validation, context, load_scene, process_start, resolve_backend, upload, usage};
use anyhow::Context as _;
use std::ops::Range;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use vkrt::output::aov::Aov;
use vkrt::output::saved::part::{read_part, Part};
use vkrt::output::saved::record::{adaptive_text, parse_range, ranges_text, RenderIdentity};
use vkrt::output::OutputFormat;
use vkrt::process_memory::{mib, ProcessMemory};
use vkrt::render::Vndf;
use vkrt::scene::hash::content_hash;
use vkrt::session::job::RenderJob;
use vkrt::session::{Progress, RenderEnd, RenderLimits};
use vkrt::session::{Progressive, RenderSettings};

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
    if let Some(c) = args.checkpoint {
        if !(c.is_finite() && c > 0.0) {
            return Err(usage(format!(
                "--checkpoint {c}: must be a positive number of seconds"
            )));
        }
    }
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
    let loading = Instant::now();
    let mut scene = load_scene(&scene_args, args.width as f32 / args.height as f32, true)?;
    let load_time = loading.elapsed();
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
        let needs_aovs = !asked_aovs.is_empty() || args.denoise;
        job(args, &scene, outputs.to_vec(), asked_aovs, &asked, None)
            .check_resume(part, needs_aovs)
            .map_err(|e| usage(e.to_string()))?;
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
    let upload_timings = scene_gpu.timings;
    let (light_count, light_bytes) = (scene_gpu.light_count, scene_gpu.light_bytes);
    let after_upload = (ProcessMemory::now().resident, ctx.allocated_bytes());
    let settings = RenderSettings {
        backend,
        width: args.width,
        height: args.height,
        max_depth: args.max_depth,
        seed: args.seed,
        clamp: args.clamp,
        samples_per_dispatch: args.samples_per_dispatch,
        vndf: args.vndf,
        sampler: args.sampler,
        light_sampler: args.light_sampler,
        aov: trace_aovs,
        adaptive: args.adaptive(),
        checkpoint_every: Some(checkpoint_every(args)),
        // The suite's stand-in for a lost device (tests/long_render.rs); only the tests' build
        // reads it.
        #[cfg(feature = "test-support")]
        fail_at_frame: std::env::var("VKRT_INJECT_DEVICE_LOST")
            .ok()
            .and_then(|v| v.parse().ok()),
        ..Default::default()
    };
    let mut tracer = Progressive::new(&ctx, scene_gpu, &cameras[0].1, settings)?;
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
            hold: TestHold::from_env(),
            job: job(
                args,
                &scene,
                frame_outputs,
                &aovs,
                &asked,
                Some(tracer.backend()),
            ),
            scene: &scene,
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
    let t = |d: Duration| d.as_secs_f64();
    println!(
        "vkrt: timings: load {:.3} s, upload {:.3} s (blas {:.3} s, tlas {:.3} s), first frame {:.3} s; memory: peak rss {:.1} MiB, rss after upload {:.1} MiB, device {:.1} MiB",
        t(load_time),
        t(upload_timings.total),
        t(upload_timings.blas),
        t(upload_timings.tlas),
        tracer
            .first_frame_done()
            .map_or(f64::NAN, |f| t(f.duration_since(process_start()))),
        mib(ProcessMemory::now().peak),
        mib(after_upload.0),
        mib(after_upload.1),
    );
    log::info!("textures uploaded in {:.3} s", t(upload_timings.textures));
    println!(
        "vkrt: {light_count} lights: light set and BVH built in {:.3} s; light table {:.2} MiB, light BVH {:.2} MiB on the device",
        t(upload_timings.lights),
        mib(light_bytes.0 as u64),
        mib(light_bytes.1 as u64),
    );
    check_validation(&ctx)?;
    Ok(())
}

/// `dir/name.ext` as `dir/name.NNNN.ext`: camera `index`'s file (`--camera all`) or frame
/// `index`'s (`--frames`), numbered as image sequences are.
pub(super) fn numbered(path: &std::path::Path, index: usize) -> PathBuf {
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
        adaptive: adaptive_text(args.adaptive()),
        light_sampler: args.light_sampler.name().into(),
    }
}

/// The job of `scene` through its current camera (hashed once: every checkpoint and the final
/// image record it).
fn job(
    args: &RenderArgs,
    scene: &vkrt::scene::Scene,
    outputs: Vec<(PathBuf, OutputFormat)>,
    aovs: &[Aov],
    asked: &Range<u32>,
    backend: Option<vkrt::render::Backend>,
) -> RenderJob {
    RenderJob {
        identity: identity(args, scene),
        scene_name: scene.name.clone(),
        samples_per_dispatch: args.samples_per_dispatch,
        backend: backend.map_or("", |b| b.name()).into(),
        outputs,
        aovs: aovs.to_vec(),
        asked: asked.clone(),
    }
}

/// One image: a camera's sample range, saved with its record and state.
struct Frame<'a> {
    args: &'a RenderArgs,
    hold: TestHold,
    job: RenderJob,
    scene: &'a vkrt::scene::Scene,
    time_limit: Option<Duration>,
}

impl Frame<'_> {
    /// Renders the frame (from `resume` when given) until done or stopped, and writes it. A
    /// signal is the error `Interrupted` once the samples are saved.
    fn render(
        &self,
        tracer: &mut Progressive,
        resume: Option<Part>,
        limits: &RenderLimits<'_>,
        interrupt: &Interrupt,
    ) -> anyhow::Result<RenderEnd> {
        let Frame {
            args,
            scene,
            time_limit,
            ..
        } = *self;
        let asked = self.job.asked.clone();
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
        let mut checkpoint_error = None;
        let mut hold_samples = self.hold.samples;
        let rendered = tracer.render_limited(todo, limits, |p| match p {
            Progress::Samples(done) => {
                if std::mem::take(&mut hold_samples) {
                    println!("vkrt: test hold: {done} samples done, waiting for a signal");
                    TestHold::wait(|| interrupt.received().is_some());
                }
                let secs = start.elapsed().as_secs_f64().max(1e-9);
                bar.set_message(format!(
                    "{:.2} Msamples/s",
                    mega_rate(done as f64 * pixels, secs)
                ));
                bar.set_position((before + done) as u64);
            }
            // With --checkpoint, every checkpoint is also written, so a killed run can resume.
            Progress::Checkpoint(c) if args.checkpoint.is_some() && checkpoint_error.is_none() => {
                let done = c.next_sample - asked.start;
                if let Err(e) = self.job.save(&c.state, done, None, false) {
                    checkpoint_error = Some(e);
                }
            }
            Progress::Checkpoint(_) => {}
        });
        bar.finish_and_clear();
        if let Some(e) = checkpoint_error {
            return Err(e.context("writing a checkpoint"));
        }
        let (stats, end) = match rendered {
            Ok(r) => r,
            Err(e) => return Err(self.save_after_failure(tracer, e.into(), before)),
        };
        let elapsed = start.elapsed();
        let stopped_at = process_start().elapsed();
        let done = before + stats.samples_per_pixel;
        let signal = interrupt.received();
        if signal.is_some() && self.hold.save {
            println!("vkrt: test hold: saving waits for a second signal");
            TestHold::wait(|| false);
        }
        if done == 0 {
            return match signal {
                Some((name, status)) => Err(Interrupted {
                    status,
                    message: format!(
                        "interrupted by {name} before any sample finished; nothing written"
                    ),
                }
                .into()),
                None => Err(anyhow::anyhow!(
                    "--time-limit {:.3} s: no sample fits (vkrt had run {:.3} s before the first); nothing written",
                    time_limit.unwrap_or_default().as_secs_f64(),
                    stopped_at.as_secs_f64()
                )),
            };
        }

        let (state, tonemapped) = tracer.read_state_and_picture()?;
        // A render cut short by a signal saves at once: the denoise is for the finished one.
        let denoise = args.denoise && signal.is_none();
        if args.denoise && !denoise {
            println!("vkrt: not denoised: the render was interrupted (resume it, or denoise after vkrt merge)");
        }
        let (record, written) = self.job.save(&state, done, Some(tonemapped), denoise)?;
        if let Some(path) = &args.dump_graph {
            let dot = tracer.graph_dot().context("no frame was rendered")?;
            std::fs::write(path, dot).with_context(|| format!("writing {}", path.display()))?;
        }
        let secs = elapsed.as_secs_f64();
        let rendered = stats.samples_per_pixel;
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
            "vkrt: {} submissions, {:.0} bytes copied to the host per submission; last frame: {}",
            stats.submissions,
            stats.host_bytes as f64 / stats.submissions.max(1) as f64,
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
        match (end, signal) {
            (_, Some((name, status))) => Err(Interrupted {
                status,
                message: format!("interrupted by {name}: {saved}{}", self.how_to_go_on()),
            }
            .into()),
            (RenderEnd::TimeLimit, None) => {
                println!(
                    "vkrt: time limit of {:.3} s reached at {:.3} s (longest submission {:.3} s): {saved}{}",
                    time_limit.unwrap_or_default().as_secs_f64(),
                    stopped_at.as_secs_f64(),
                    tracer.longest_submission().as_secs_f64(),
                    self.how_to_go_on()
                );
                Ok(end)
            }
            _ => Ok(end),
        }
    }

    /// `; go on with --resume FILE.exr`, or why the samples cannot be resumed.
    fn how_to_go_on(&self) -> String {
        let exr = self
            .job
            .outputs
            .iter()
            .find(|(_, f)| *f == OutputFormat::Exr);
        exr.map_or(
            " (no .exr output: the samples cannot be resumed)".to_string(),
            |(p, _)| format!("; go on with --resume {}", p.display()),
        )
    }

    /// After the render failed (the device lost, or any other error): the newest checkpoint is
    /// written, from host memory, without touching the device again.
    fn save_after_failure(
        &self,
        tracer: &Progressive,
        error: anyhow::Error,
        before: u32,
    ) -> anyhow::Error {
        let Some(c) = tracer.checkpoint() else {
            let kept = match (before, &self.args.resume) {
                (0, _) | (_, None) => String::new(),
                (n, Some(p)) => format!(" ({} still holds its {n})", p.display()),
            };
            return error.context(format!(
                "the render failed before its first checkpoint (one every {:.0} s): no samples saved{kept}",
                checkpoint_every(self.args).as_secs_f64()
            ));
        };
        let done = c.next_sample - self.job.asked.start;
        let age = c.taken.elapsed().as_secs_f64();
        match self.job.save(&c.state, done, None, false) {
            Ok((record, written)) => error.context(format!(
                "the render failed; saved its last checkpoint, {done} of {} samples per pixel (samples {}, taken {age:.1} s before), to {written}{}",
                self.job.asked.end - self.job.asked.start,
                ranges_text(&record.done),
                self.how_to_go_on()
            )),
            Err(e) => error.context(format!("the render failed, and so did saving its checkpoint: {e:#}")),
        }
    }
}

/// How often the state is copied to host memory: `--checkpoint`, or every 10 s (the most a lost
/// device costs).
pub fn checkpoint_every(args: &RenderArgs) -> Duration {
    Duration::from_secs_f64(args.checkpoint.unwrap_or(10.0))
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
