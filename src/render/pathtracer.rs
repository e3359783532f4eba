//! The progressive path tracer's settings and its headless front end. The technique itself
//! (pathtrace.rs) traces with ray queries in compute or with the ray-tracing pipeline
//! (`Backend`), one integrator for both. `PathTracer` composes it with a frame runtime
//! (runtime/): each submission is one frame that traces a batch of dispatches, folds each
//! into the running mean, tonemaps and reads back. Frames are sized by measured time and kept
//! in flight two at a time: per-frame command pools, descriptor ring slots, uniform ring memory
//! and readback buffers are recycled when the frame's fence signals, never by waiting for the
//! device to go idle.

use super::aov::AovImages;
use super::gpu_types::{CameraConstants, PathTraceParams, PathTraceStats};
use super::pathtrace::{PathTrace, AOV_IMAGES, COUNTERS};
use super::runtime::FrameRuntime;
use super::scene_gpu::SceneGpu;
use super::state::RenderState;
use crate::gpu::frames::DEFAULT_FRAMES_IN_FLIGHT;
use crate::gpu::{Context, GpuError, GpuResult, RayTracingPath};
use crate::graph::{FrameReport, PassTimes, Plan};
use crate::scene::{Camera, Projection};
use crate::shaders;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Clone, Debug)]
pub struct PathTracerSettings {
    pub width: u32,
    pub height: u32,
    /// Bounces: 0 = emitted light only, 1 = direct lighting, ...
    pub max_depth: u32,
    pub seed: u32,
    /// Firefly clamp on each sample's largest component; `None` keeps the estimate unbiased.
    pub clamp: Option<f32>,
    /// Samples each dispatch takes per pixel. Part of the result's arithmetic (the running mean
    /// folds them in together), so it is fixed per render; submissions batch whole dispatches.
    pub samples_per_dispatch: u32,
    /// Wall time a submission should take; GPUs kill submissions that run for seconds.
    pub target_submission: Duration,
    /// Which GGX visible-normal sampler draws specular bounces (both give the same estimator).
    pub vndf: Vndf,
    /// Where each path's random numbers come from.
    pub sampler: SamplerKind,
    /// Submissions the GPU may have queued while the CPU records the next.
    pub frames_in_flight: usize,
    /// Ray queries in compute or the ray-tracing pipeline; both compute the same estimator.
    pub backend: Backend,
    /// Trace the AOVs beside the beauty (`read_aovs`); the beauty is the same either way.
    pub aov: bool,
    /// Copy the estimator's state to host memory this often while rendering (a `Checkpoint`,
    /// taken in a frame's readback without waiting for the GPU): what a render whose device is
    /// lost can still save. None: never.
    pub checkpoint_every: Option<Duration>,
    /// Tests only: a different raygen shader for the pipeline backend (a planted bug).
    #[doc(hidden)]
    pub raygen_override: Option<&'static shaders::Shader>,
    /// Tests only: waiting for this frame (or a later one) fails as if the device were lost.
    #[doc(hidden)]
    pub fail_at_frame: Option<u64>,
}

impl PathTracerSettings {
    /// The push constants of a dispatch of `samples` samples per pixel from `sample_index` on.
    pub fn params(&self, sample_index: u32, samples: u32) -> PathTraceParams {
        PathTraceParams {
            sample_index,
            samples_per_dispatch: samples,
            seed: self.seed,
            max_depth: self.max_depth,
            clamp_radiance: self.clamp.unwrap_or(0.0),
            vndf_variant: self.vndf.shader_value(),
            sampler_kind: self.sampler.shader_value(),
        }
    }
}

/// How rays are traced. Also the command line's `--backend auto|query|pipeline`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// Ray queries where the device has them, else the ray-tracing pipeline.
    #[default]
    Auto,
    /// `VK_KHR_ray_query` from a compute shader.
    Query,
    /// `VK_KHR_ray_tracing_pipeline`: raygen, miss, closest-hit and any-hit shaders.
    Pipeline,
}

impl Backend {
    /// The backend `Auto` means on `ctx`, or an error if the device lacks the one asked for.
    pub fn resolve(self, ctx: &Context) -> GpuResult<Backend> {
        let query = ctx.caps.supports(RayTracingPath::RayQuery);
        let pipeline = ctx.caps.supports(RayTracingPath::Pipeline) && ctx.rt_pipeline.is_some();
        match self {
            Backend::Auto if query => Ok(Backend::Query),
            Backend::Auto if pipeline => Ok(Backend::Pipeline),
            Backend::Query if query => Ok(Backend::Query),
            Backend::Pipeline if pipeline => Ok(Backend::Pipeline),
            wanted => Err(GpuError::Unsupported(format!(
                "{} cannot trace with {} ({})",
                ctx.report.name,
                match wanted {
                    Backend::Query => "ray queries (VK_KHR_ray_query)",
                    Backend::Pipeline => "the ray-tracing pipeline (VK_KHR_ray_tracing_pipeline)",
                    Backend::Auto => "either ray queries or the ray-tracing pipeline",
                },
                ctx.caps.describe()
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Backend::Auto => "auto",
            Backend::Query => "ray query",
            Backend::Pipeline => "ray-tracing pipeline",
        }
    }
}

/// GGX visible-normal sampling: Heitz 2018 or Dupuy & Benyoub 2023 (spherical caps). Also the
/// command line's `--vndf heitz|caps`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Vndf {
    /// Heitz 2018, "Sampling the GGX Distribution of Visible Normals".
    Heitz,
    /// Dupuy and Benyoub 2023, "Sampling Visible GGX Normals with Spherical Caps".
    #[default]
    #[value(name = "caps")]
    SphericalCaps,
}

impl Vndf {
    /// The shader's VNDF_HEITZ / VNDF_CAPS.
    pub fn shader_value(self) -> u32 {
        match self {
            Vndf::Heitz => 0,
            Vndf::SphericalCaps => 1,
        }
    }
}

/// Where a path's random numbers come from. Also the command line's `--sampler`; both are
/// counter-based on (pixel, sample index, seed) and give the same estimator (unbiased either way).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum SamplerKind {
    /// Shuffled, Owen-scrambled Sobol points padded in 4D sets (Burley 2020): lower error at
    /// the same sample count.
    #[default]
    Sobol,
    /// One PCG hash stream per sample (white noise): the goldens' sampler.
    Independent,
}

impl SamplerKind {
    /// The shader's SAMPLER_SOBOL / SAMPLER_INDEPENDENT (lib/sampler.glsl).
    pub fn shader_value(self) -> u32 {
        match self {
            SamplerKind::Independent => 0,
            SamplerKind::Sobol => 1,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Sobol => "sobol",
            SamplerKind::Independent => "independent",
        }
    }
}

/// Camera constants for an image of `width` x `height`; the image's aspect wins over glTF's
/// aspectRatio. Ray-cone terms: a perspective pixel subtends 2 tan(yfov/2) / height radians; an
/// orthographic one is 2 ymag / height metres wide and does not spread.
pub fn camera_constants(camera: &Camera, width: u32, height: u32) -> CameraConstants {
    let aspect = width as f32 / height as f32;
    let (projection, half, spread, pixel_width) = match camera.projection {
        Projection::Perspective { yfov, .. } => {
            let t = (yfov * 0.5).tan();
            (0, t, 2.0 * t / height as f32, 0.0)
        }
        Projection::Orthographic { ymag } => (1, ymag, 0.0, 2.0 * ymag / height as f32),
    };
    CameraConstants {
        world_from_camera: camera.transform.to_cols_array_2d(),
        tan_half_fov_y: half,
        aspect,
        width,
        height,
        projection,
        pixel_spread: spread,
        pixel_width,
        camera_pad: 0,
    }
}

impl Default for PathTracerSettings {
    fn default() -> Self {
        Self {
            width: 512,
            height: 512,
            max_depth: 32,
            seed: 0,
            clamp: None,
            samples_per_dispatch: 1,
            target_submission: Duration::from_millis(100),
            vndf: Vndf::default(),
            sampler: SamplerKind::default(),
            frames_in_flight: DEFAULT_FRAMES_IN_FLIGHT,
            backend: Backend::Auto,
            aov: false,
            checkpoint_every: None,
            raygen_override: None,
            fail_at_frame: None,
        }
    }
}

#[derive(Clone, Copy, Debug, Default)]
pub struct RenderStats {
    pub samples_per_pixel: u32,
    pub rays: u64,
    pub invalid_samples: u64,
    pub gpu_time: Duration,
    pub submissions: u32,
    /// Bytes the submissions copied into host-visible memory.
    pub host_bytes: u64,
}

impl RenderStats {
    pub fn rays_per_second(&self) -> f64 {
        self.rays as f64 / self.gpu_time.as_secs_f64().max(1e-9)
    }
}

/// A submitted frame not yet seen complete.
struct InFlight {
    frame: u64,
    samples: u32,
    dispatches: u32,
    host_bytes: u64,
    submitted: Instant,
    /// Its readback holds the whole state (the AOVs' too): a checkpoint once it completes.
    checkpoint: bool,
    /// The sample index after its dispatches.
    next_sample: u32,
}

/// The estimator's state as of a completed frame, in host memory.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    pub state: RenderState,
    /// The sample index the state goes on from (samples before it are in it).
    pub next_sample: u32,
    pub taken: Instant,
}

/// What `render_limited` reports as it goes.
pub enum Progress<'a> {
    /// Samples per pixel done so far in this call.
    Samples(u32),
    /// A checkpoint was taken (`PathTracerSettings::checkpoint_every`).
    Checkpoint(&'a Checkpoint),
}

/// When `PathTracer::render_limited` stops before the samples asked for.
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderLimits<'a> {
    /// Submit nothing that would finish after this (as far as the last frame's time per
    /// dispatch tells); what is in flight then completes.
    pub deadline: Option<Instant>,
    /// Set from elsewhere (a signal): submit nothing more; what is in flight completes.
    pub interrupt: Option<&'a AtomicBool>,
}

/// How `render_limited` ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RenderEnd {
    /// Every sample asked for is in the image.
    Complete,
    /// `RenderLimits::interrupt` was set.
    Interrupted,
    /// The next dispatch would have passed `RenderLimits::deadline`.
    TimeLimit,
}

/// Keys of the host buffers the readback pass fills.
const LINEAR: &str = "linear readback";
const PNG: &str = "png readback";

/// The headless progressive renderer: a frame runtime of its own (frames in flight, rings,
/// the scene set) composed with the path-trace technique, reading both images back every
/// frame. `vkrt render`, `bench` and the tests render through it; the viewer composes the
/// technique with its own runtime instead.
pub struct PathTracer {
    runtime: FrameRuntime,
    technique: PathTrace,
    backend: Backend,
    in_flight: VecDeque<InFlight>,
    last_completion: Option<Instant>,
    /// The plan and counts of the last frame with trace dispatches (or of the reset frame).
    last_plan: Option<Plan>,
    last_report: FrameReport,
    settings: PathTracerSettings,
    /// Samples per pixel submitted since the last reset or restore.
    samples_done: u32,
    /// The sample index of the first of them (a sample range's start, or where a resumed
    /// render goes on).
    first_sample: u32,
    /// Wall time per dispatch of the last completed frame (`RenderLimits::deadline`).
    dispatch_time: Option<Duration>,
    /// The longest a frame with samples took, since the tracer was made.
    longest: Duration,
    checkpoint: Option<Checkpoint>,
    last_checkpoint: Instant,
    /// When the first frame with samples was seen complete.
    first_frame_done: Option<Instant>,
    batch: u32,
    totals: RenderStats,
}

impl PathTracer {
    /// The backend this tracer traces with (never `Auto`).
    pub fn backend(&self) -> Backend {
        self.backend
    }

    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        camera: &Camera,
        settings: PathTracerSettings,
    ) -> GpuResult<PathTracer> {
        let backend = settings.backend.resolve(ctx)?;
        let (w, h) = (settings.width, settings.height);
        if w == 0 || h == 0 || settings.samples_per_dispatch == 0 || settings.frames_in_flight == 0
        {
            return Err(GpuError::Invalid(format!(
                "render size {w}x{h} with {} samples per dispatch and {} frames in flight",
                settings.samples_per_dispatch, settings.frames_in_flight
            )));
        }
        let technique = PathTrace::new(
            ctx,
            backend,
            settings.raygen_override,
            settings.aov,
            camera,
            w,
            h,
        )?;
        let runtime = FrameRuntime::new(ctx, scene, settings.frames_in_flight, "path tracer")?;
        let mut pt = PathTracer {
            runtime,
            technique,
            backend,
            in_flight: VecDeque::new(),
            last_completion: None,
            last_plan: None,
            last_report: FrameReport::default(),
            settings,
            samples_done: 0,
            first_sample: 0,
            dispatch_time: None,
            longest: Duration::ZERO,
            checkpoint: None,
            last_checkpoint: Instant::now(),
            first_frame_done: None,
            batch: 1,
            totals: RenderStats::default(),
        };
        pt.reset()?;
        Ok(pt)
    }

    pub fn settings(&self) -> &PathTracerSettings {
        &self.settings
    }

    /// Samples per pixel submitted since the last reset or restore.
    pub fn samples_done(&self) -> u32 {
        self.samples_done
    }

    /// The longest a submission with samples took (from when the GPU could start it to when it
    /// was seen done): what a deadline can be overrun by, and what a GPU watchdog sees.
    pub fn longest_submission(&self) -> Duration {
        self.longest
    }

    /// When the first frame with samples completed (the time to the first pixel).
    pub fn first_frame_done(&self) -> Option<Instant> {
        self.first_frame_done
    }

    /// The newest checkpoint since the last reset or restore (`checkpoint_every`).
    pub fn checkpoint(&self) -> Option<&Checkpoint> {
        self.checkpoint.as_ref()
    }

    /// The sample index the next dispatch starts at.
    pub fn next_sample(&self) -> u32 {
        self.first_sample + self.samples_done
    }

    pub fn totals(&self) -> RenderStats {
        self.totals
    }

    /// The counts of the last frame with trace dispatches (or of the reset frame before any).
    pub fn last_frame_report(&self) -> FrameReport {
        self.last_report
    }

    /// The last frame's compiled graph as Graphviz DOT.
    pub fn graph_dot(&self) -> Option<String> {
        self.last_plan.as_ref().map(Plan::to_dot)
    }

    /// Looks through `camera` from now on and restarts the accumulation (the viewer moves it).
    pub fn set_camera(&mut self, camera: &Camera) -> GpuResult<()> {
        self.technique.set_camera(camera);
        self.reset()
    }

    /// Changes the path depth and firefly clamp (per-dispatch parameters) and restarts.
    pub fn set_quality(&mut self, max_depth: u32, clamp: Option<f32>) -> GpuResult<()> {
        if max_depth == 0 || clamp.is_some_and(|c| !(c.is_finite() && c > 0.0)) {
            return Err(GpuError::Invalid(format!(
                "max depth {max_depth}, clamp {clamp:?}"
            )));
        }
        self.settings.max_depth = max_depth;
        self.settings.clamp = clamp;
        self.reset()
    }

    /// GPU time per graph pass of the newest completed frame whose timestamps could be read
    /// without waiting (None where the queue has no timestamps).
    pub fn pass_times(&mut self) -> Option<&PassTimes> {
        self.runtime.pass_times()
    }

    /// Clears the accumulation: the next sample is sample 0 again. The clear is a pass of a
    /// frame submitted now (with no dispatches), so the image reads as black at once.
    pub fn reset(&mut self) -> GpuResult<()> {
        self.drain(&mut RenderStats::default(), &mut |_| {})?;
        self.technique.restart();
        self.samples_done = 0;
        self.first_sample = 0;
        self.checkpoint = None;
        self.last_checkpoint = Instant::now();
        self.totals = RenderStats::default();
        self.submit(0, 0)?;
        Ok(())
    }

    /// Clears the accumulation, and the next sample is sample `first` of the sequence: a render
    /// of the sample range `first..`, whose image merges with other ranges' (`RenderState::merge`).
    pub fn start_at(&mut self, first: u32) -> GpuResult<()> {
        self.reset()?;
        self.first_sample = first;
        Ok(())
    }

    /// Goes on from `state` (read back by `read_state`, from a render with these settings) with
    /// sample `next` of the sequence: the samples then fold into the same f32 state as they
    /// would have in the render that stopped, so the result is the same bit for bit.
    pub fn restore(&mut self, state: RenderState, next: u32) -> GpuResult<()> {
        self.drain(&mut RenderStats::default(), &mut |_| {})?;
        self.technique.restore(state)?;
        self.samples_done = 0;
        self.first_sample = next;
        self.checkpoint = None;
        self.last_checkpoint = Instant::now();
        self.totals = RenderStats::default();
        self.submit(0, 0)?;
        Ok(())
    }

    /// Adds `samples` samples per pixel. `progress` is called as each submission completes,
    /// with the samples done so far in this call.
    pub fn render(
        &mut self,
        samples: u32,
        mut progress: impl FnMut(u32),
    ) -> GpuResult<RenderStats> {
        let (stats, _) = self.render_limited(samples, &RenderLimits::default(), |p| {
            if let Progress::Samples(n) = p {
                progress(n)
            }
        })?;
        Ok(stats)
    }

    /// `render` that stops early, at a whole dispatch, when `limits` say so; the stats and the
    /// image are of the samples done (`RenderStats::samples_per_pixel`).
    pub fn render_limited(
        &mut self,
        samples: u32,
        limits: &RenderLimits<'_>,
        mut progress: impl FnMut(Progress<'_>),
    ) -> GpuResult<(RenderStats, RenderEnd)> {
        let mut call = RenderStats::default();
        let mut submitted = 0;
        let mut end = RenderEnd::Complete;
        while submitted < samples {
            if limits.interrupt.is_some_and(|i| i.load(Ordering::Relaxed)) {
                end = RenderEnd::Interrupted;
                break;
            }
            if self.in_flight.len() >= self.runtime.frames_in_flight() {
                self.complete_oldest(&mut call, &mut progress)?;
                continue;
            }
            let mut dispatches = self
                .batch
                .min((samples - submitted).div_ceil(self.settings.samples_per_dispatch));
            if let Some(deadline) = limits.deadline {
                let left = deadline.saturating_duration_since(Instant::now());
                let fit = match self.dispatch_time {
                    _ if left.is_zero() => 0,
                    // Nothing measured yet: one dispatch, alone, measures it.
                    None if self.in_flight.is_empty() => 1,
                    None => 0,
                    Some(t) => {
                        let queued: u32 = self.in_flight.iter().map(|f| f.dispatches).sum();
                        let fit = (left.as_secs_f64() / t.as_secs_f64().max(1e-9)).floor();
                        (fit.min(u32::MAX as f64) as u32).saturating_sub(queued)
                    }
                };
                if fit == 0 {
                    // Frames in flight finish first, and their times may show room after all.
                    if self.in_flight.is_empty() || left.is_zero() {
                        end = RenderEnd::TimeLimit;
                        break;
                    }
                    self.complete_oldest(&mut call, &mut progress)?;
                    continue;
                }
                dispatches = dispatches.min(fit);
            }
            // One checkpoint in flight at a time, each at least `checkpoint_every` apart.
            let checkpoint = self
                .settings
                .checkpoint_every
                .is_some_and(|every| self.last_checkpoint.elapsed() >= every)
                && !self.in_flight.iter().any(|f| f.checkpoint);
            let added = self.submit_reading(dispatches, samples - submitted, checkpoint)?;
            if checkpoint {
                if let Some(f) = self.in_flight.back_mut() {
                    f.checkpoint = true;
                }
                self.last_checkpoint = Instant::now();
            }
            submitted += added;
        }
        self.drain(&mut call, &mut progress)?;
        self.totals.samples_per_pixel += call.samples_per_pixel;
        self.totals.rays += call.rays;
        self.totals.invalid_samples += call.invalid_samples;
        self.totals.gpu_time += call.gpu_time;
        self.totals.submissions += call.submissions;
        self.totals.host_bytes += call.host_bytes;
        if call.invalid_samples > 0 {
            log::warn!("{} NaN/Inf samples were discarded", call.invalid_samples);
        }
        Ok((call, end))
    }

    /// Waits for every frame in flight, accounting for them in `call`.
    fn drain(
        &mut self,
        call: &mut RenderStats,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> GpuResult<()> {
        while !self.in_flight.is_empty() {
            self.complete_oldest(call, progress)?;
        }
        Ok(())
    }

    /// Waits for the oldest frame in flight and reads its counters.
    fn complete_oldest(
        &mut self,
        call: &mut RenderStats,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> GpuResult<()> {
        let Some(f) = self.in_flight.pop_front() else {
            return Ok(());
        };
        if self.settings.fail_at_frame.is_some_and(|n| f.frame >= n) {
            return Err(GpuError::Vulkan {
                what: "vkWaitForFences (a device loss injected for a test)",
                result: ash::vk::Result::ERROR_DEVICE_LOST,
            });
        }
        self.runtime.wait(f.frame)?;
        let now = Instant::now();
        // Busy time: from when the GPU could start it (submitted, and the frame before it
        // done) to when it was seen done.
        let began = self
            .last_completion
            .map_or(f.submitted, |c| c.max(f.submitted));
        let elapsed = now.saturating_duration_since(began);
        self.last_completion = Some(now);
        if f.samples == 0 {
            return Ok(());
        }
        self.dispatch_time = Some(elapsed / f.dispatches.max(1));
        self.first_frame_done.get_or_insert(now);
        self.longest = self.longest.max(elapsed);
        let s: Vec<PathTraceStats> = self.runtime.read_frame(COUNTERS, f.frame, 1)?;
        call.rays += s[0].rays();
        call.invalid_samples += s[0].invalid_samples as u64;
        call.gpu_time += elapsed;
        call.submissions += 1;
        call.host_bytes += f.host_bytes;
        call.samples_per_pixel += f.samples;
        // Grow batches while submissions are short; shrink them if one ran long.
        let target = self.settings.target_submission;
        if elapsed * 2 < target && self.batch < 4096 {
            self.batch *= 2;
        } else if elapsed > target * 2 && self.batch > 1 {
            self.batch /= 2;
        }
        progress(Progress::Samples(call.samples_per_pixel));
        if f.checkpoint {
            let n = (self.settings.width * self.settings.height * 4) as usize;
            let accumulation = self.runtime.read_frame::<f32>(LINEAR, f.frame, n)?;
            let aovs = match self.settings.aov {
                false => None,
                true => {
                    let mut state = Vec::with_capacity(AOV_IMAGES.len());
                    for (key, _, _) in AOV_IMAGES {
                        state.push(self.runtime.read_frame::<f32>(key, f.frame, n)?);
                    }
                    state.try_into().ok()
                }
            };
            let checkpoint = self.checkpoint.insert(Checkpoint {
                state: RenderState {
                    width: self.settings.width,
                    height: self.settings.height,
                    accumulation,
                    aovs,
                },
                next_sample: f.next_sample,
                taken: Instant::now(),
            });
            progress(Progress::Checkpoint(checkpoint));
        }
        Ok(())
    }

    /// Records and submits one frame of `dispatches` dispatches (at most `limit` samples);
    /// returns the samples per pixel it adds.
    fn submit(&mut self, dispatches: u32, limit: u32) -> GpuResult<u32> {
        self.submit_reading(dispatches, limit, false)
    }

    /// `submit`, also reading the AOVs' state back when `aovs`.
    fn submit_reading(&mut self, dispatches: u32, limit: u32, aovs: bool) -> GpuResult<u32> {
        let mut params = Vec::with_capacity(dispatches as usize);
        let mut added = 0;
        for _ in 0..dispatches {
            let n = self.settings.samples_per_dispatch.min(limit - added);
            if n == 0 {
                break;
            }
            params.push(self.settings.params(self.next_sample() + added, n));
            added += n;
        }
        let mut frame = self.runtime.begin()?;
        let declared = self
            .technique
            .add_passes(&mut frame, &params)
            .and_then(|out| {
                let mut images = vec![(LINEAR, out.accumulation), (PNG, out.tonemapped)];
                if let (true, Some(ids)) = (aovs, out.aovs) {
                    images.extend(AOV_IMAGES.iter().map(|(key, _, _)| *key).zip(ids));
                }
                frame.read_back("readback", &images)
            });
        // A frame begun is always submitted, so the frame slots stay in step.
        let submitted = frame.submit()?;
        declared?;
        self.samples_done += added;
        if added > 0 || self.last_plan.is_none() {
            self.last_report = submitted.report;
            self.last_plan = self.runtime.last_plan().cloned();
        }
        self.in_flight.push_back(InFlight {
            frame: submitted.frame,
            samples: added,
            dispatches: params.len() as u32,
            host_bytes: submitted.host_bytes,
            submitted: Instant::now(),
            checkpoint: false,
            next_sample: self.next_sample(),
        });
        Ok(added)
    }

    /// Waits for the last frame and reads what its readback pass copied into `key`.
    fn read_latest<T: bytemuck::Pod>(&mut self, key: &str, count: usize) -> GpuResult<Vec<T>> {
        self.drain(&mut RenderStats::default(), &mut |_| {})?;
        self.runtime.read_latest(key, count)
    }

    /// The image so far as linear RGBA (alpha 1), rows top to bottom.
    pub fn read_image(&mut self) -> GpuResult<Vec<f32>> {
        let mut rgba = self.read_accumulation()?;
        // Alpha holds the per-pixel sample count; the output is opaque.
        for px in rgba.chunks_exact_mut(4) {
            px[3] = 1.0;
        }
        Ok(rgba)
    }

    /// Per-pixel accepted sample counts (the accumulation's alpha), for tests and diagnostics.
    pub fn read_sample_counts(&mut self) -> GpuResult<Vec<f32>> {
        Ok(self
            .read_accumulation()?
            .chunks_exact(4)
            .map(|p| p[3])
            .collect())
    }

    /// The image so far tonemapped (Khronos PBR Neutral) and sRGB-encoded on the GPU: 8-bit
    /// RGBA, alpha 255, rows top to bottom (what a PNG holds).
    pub fn read_tonemapped(&mut self) -> GpuResult<Vec<u8>> {
        let n = (self.settings.width * self.settings.height * 4) as usize;
        self.read_latest(PNG, n)
    }

    /// The AOVs of the image so far (`settings.aov` must be on): one frame with no samples
    /// reads their state back with the accumulation, and `AovImages` finishes them.
    pub fn read_aovs(&mut self) -> GpuResult<AovImages> {
        if !self.settings.aov {
            return Err(GpuError::Invalid(
                "the path tracer was made without AOVs".into(),
            ));
        }
        self.read_state()?
            .aov_images()
            .ok_or_else(|| GpuError::Invalid("AOV readback".into()))
    }

    /// The estimator's state so far: the accumulation, and the AOVs' state when it traces
    /// them (one frame with no samples reads them back with the accumulation).
    pub fn read_state(&mut self) -> GpuResult<RenderState> {
        self.drain(&mut RenderStats::default(), &mut |_| {})?;
        let aovs = match self.settings.aov {
            false => None,
            true => {
                self.submit_reading(0, 0, true)?;
                let n = (self.settings.width * self.settings.height * 4) as usize;
                let mut state = Vec::with_capacity(AOV_IMAGES.len());
                for (key, _, _) in AOV_IMAGES {
                    state.push(self.runtime.read_latest::<f32>(key, n)?);
                }
                Some(
                    state
                        .try_into()
                        .map_err(|_| GpuError::Invalid("AOV readback".into()))?,
                )
            }
        };
        Ok(RenderState {
            width: self.settings.width,
            height: self.settings.height,
            accumulation: self.read_accumulation()?,
            aovs,
        })
    }

    /// The accumulation image as stored: rgb = running mean, a = samples accepted.
    fn read_accumulation(&mut self) -> GpuResult<Vec<f32>> {
        let n = (self.settings.width * self.settings.height * 4) as usize;
        self.read_latest(LINEAR, n)
    }
}
