//! The traversal ceiling (`vkrt bench --raw-rays`): how fast the device traces the path
//! tracer's own rays when nothing else runs. Each measured frame traces one sample per pixel
//! three times:
//!
//! ```text
//! trace  (the path tracer, timed)  ->  counters
//! record (the same sample with the ray log on)  ->  ray log  ->  replay (bare, timed)  ->  raw counters
//! ```
//!
//! The replay (pathtrace/raw_rays.*) reads each pixel's rays in the order its path traced them
//! and traces them opaque, with no hit fetch, shading or sampling around them. Both timed passes
//! run in one frame, so the ratio of their ray rates compares like with like: same rays, same
//! device state, same backend.

use super::gpu_types::{CameraConstants, PathTraceStats, RawRayStats, LOGGED_RAY_SIZE};
use super::pathtrace::ACCUMULATION_FORMAT;
use super::pathtracer::{camera_constants, Backend, PathTracerSettings};
use super::runtime::FrameRuntime;
use super::scene_gpu::SceneGpu;
use super::tracer::Tracer;
use crate::gpu::alloc::Versioned;
use crate::gpu::{Context, GpuError, GpuResult};
use crate::graph::ImageDesc;
use crate::scene::Camera;
use ash::vk;
use std::sync::Arc;

/// Rays the log keeps per pixel; a path's rays past this are traced by the path tracer but not
/// replayed (`RawRayReport::kept` says how many were).
pub const RAY_LOG_CAPACITY: u64 = 48;

const COUNTERS: &str = "path counters";
const RAW_COUNTERS: &str = "raw counters";

/// What the measured frames traced, and how long each timed pass took on the device.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RawRayReport {
    /// Samples per pixel measured (one frame each).
    pub samples: u32,
    /// Rays the path tracer traced, and its passes' device time.
    pub path_rays: u64,
    pub path_seconds: f64,
    /// Rays the replay traced (the logged ones that fit), and its passes' device time.
    pub raw_rays: u64,
    pub raw_seconds: f64,
    /// Replayed rays that hit something.
    pub raw_hits: u64,
}

impl RawRayReport {
    pub fn path_rate(&self) -> f64 {
        self.path_rays as f64 / self.path_seconds.max(1e-12)
    }

    /// The traversal ceiling: bare rays per second.
    pub fn raw_rate(&self) -> f64 {
        self.raw_rays as f64 / self.raw_seconds.max(1e-12)
    }

    /// The path tracer's ray rate as a share of the ceiling.
    pub fn ratio(&self) -> f64 {
        self.path_rate() / self.raw_rate().max(1e-12)
    }

    /// The share of the path tracer's rays the replay traced (below 1 only where paths were
    /// longer than the log).
    pub fn kept(&self) -> f64 {
        self.raw_rays as f64 / (self.path_rays as f64).max(1.0)
    }
}

/// The headless ceiling measurement: a frame runtime of its own and the three tracers.
pub struct RawRayBench {
    runtime: FrameRuntime,
    trace: Tracer,
    record: Tracer,
    replay: Tracer,
    camera: Versioned<CameraConstants>,
    settings: PathTracerSettings,
    backend: Backend,
}

impl RawRayBench {
    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        camera: &Camera,
        settings: PathTracerSettings,
    ) -> GpuResult<RawRayBench> {
        let backend = settings.backend.resolve(ctx)?;
        let (w, h) = (settings.width, settings.height);
        if w == 0 || h == 0 {
            return Err(GpuError::Invalid(format!("render size {w}x{h}")));
        }
        Ok(RawRayBench {
            runtime: FrameRuntime::new(ctx, scene, 1, "raw rays")?,
            trace: Tracer::path_trace(ctx, backend, None, false)?,
            record: Tracer::record(ctx, backend)?,
            replay: Tracer::raw_rays(ctx, backend)?,
            camera: Versioned::unique(camera_constants(camera, w, h)),
            settings,
            backend,
        })
    }

    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Measures `samples` samples per pixel (sample indices 0..samples), one frame each, after
    /// one unmeasured frame.
    pub fn measure(&mut self, samples: u32) -> GpuResult<RawRayReport> {
        self.frame(samples)?;
        let mut report = RawRayReport::default();
        for k in 0..samples {
            let r = self.frame(k)?;
            report.samples += 1;
            report.path_rays += r.path_rays;
            report.path_seconds += r.path_seconds;
            report.raw_rays += r.raw_rays;
            report.raw_seconds += r.raw_seconds;
            report.raw_hits += r.raw_hits;
        }
        Ok(report)
    }

    /// One frame for sample `index`, waited for.
    fn frame(&mut self, index: u32) -> GpuResult<RawRayReport> {
        let s = &self.settings;
        let (w, h) = (s.width, s.height);
        let params = s.params(index, 1);
        let pixels = w as u64 * h as u64;
        let stats_size = std::mem::size_of::<PathTraceStats>() as u64;
        let mut frame = self.runtime.begin()?;
        let declared = (|| -> GpuResult<()> {
            let camera = frame.uniform(&self.camera)?;
            let scene = frame.scene_set(self.trace.layout())?;
            let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
            let counters = frame.host_buffer(COUNTERS, stats_size, usage)?;
            let raw_counters = frame.host_buffer(
                RAW_COUNTERS,
                std::mem::size_of::<RawRayStats>() as u64,
                usage,
            )?;
            let g = frame.graph();
            let desc = ImageDesc::new_2d(w, h, ACCUMULATION_FORMAT);
            let samples = g.graph().transient_image("samples", desc);
            let record_samples = g.graph().transient_image("record samples", desc);
            let record_counters = g.graph().transient_buffer("record counters", stats_size);
            let log = g
                .graph()
                .transient_buffer("ray log", pixels * RAY_LOG_CAPACITY * LOGGED_RAY_SIZE);
            let counts = g.graph().transient_buffer("ray counts", pixels * 4);
            g.fill_buffer("clear counters", counters, 0);
            g.fill_buffer("clear raw counters", raw_counters, 0);
            g.fill_buffer("clear record counters", record_counters, 0);
            let pass = g
                .shader("trace", self.trace.pass())
                .static_set(scene)
                .uniform("camera", camera)
                .image("samples", samples)
                .buffer("stats", counters)
                .push(&params);
            let trace = self.trace.launch(pass, w, h)?;
            // Nothing reads its samples: keep it for its counters and its time.
            g.keep(trace);
            let pass = g
                .shader("record", self.record.pass())
                .static_set(scene)
                .uniform("camera", camera)
                .image("samples", record_samples)
                .buffer("stats", record_counters)
                .buffer("ray_log", log)
                .buffer("ray_counts", counts)
                .push(&params);
            self.record.launch(pass, w, h)?;
            let pass = g
                .shader("replay", self.replay.pass())
                .static_set(scene)
                .uniform("camera", camera)
                .buffer("ray_log", log)
                .buffer("ray_counts", counts)
                .buffer("raw_stats", raw_counters);
            let replay = self.replay.launch(pass, w, h)?;
            g.keep(replay);
            Ok(())
        })();
        // A frame begun is always submitted, so the frame slots stay in step.
        let submitted = frame.submit()?;
        declared?;
        self.runtime.wait(submitted.frame)?;
        let path: Vec<PathTraceStats> = self.runtime.read_frame(COUNTERS, submitted.frame, 1)?;
        let raw: Vec<RawRayStats> = self.runtime.read_frame(RAW_COUNTERS, submitted.frame, 1)?;
        let device = self.runtime.ctx().report.name.clone();
        let times = self
            .runtime
            .pass_times()
            .filter(|t| t.frame == submitted.frame)
            .ok_or_else(|| {
                GpuError::Unsupported(format!(
                    "{device}: no pass timestamps (the raw-ray bench times passes on the device)"
                ))
            })?;
        let ms = |name: &str| {
            times
                .get(name)
                .ok_or_else(|| GpuError::Invalid(format!("the frame has no pass '{name}'")))
        };
        Ok(RawRayReport {
            samples: 1,
            path_rays: path[0].rays(),
            path_seconds: ms("trace")? * 1e-3,
            raw_rays: raw[0].rays(),
            raw_seconds: ms("replay")? * 1e-3,
            raw_hits: raw[0].hits as u64,
        })
    }
}
