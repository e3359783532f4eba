//! The traversal ceiling's passes (`vkrt bench --raw-rays`): one sample per pixel traced three
//! times in one frame,
//!
//! ```text
//! trace  (the path tracer, timed)  ->  counters
//! record (the same sample with the ray log on)  ->  ray log  ->  replay (bare, timed)  ->  raw counters
//! ```
//!
//! The replay (pathtrace/raw_rays.*) reads each pixel's rays in the order its path traced them
//! and traces them opaque, with no hit fetch, shading or sampling around them. Both timed passes
//! run in one frame, so the ratio of their ray rates compares like with like: same rays, same
//! device state, same backend. `session::RawRayBench` times them.

use super::trace_pipeline::TracePipeline;
use super::TraceConfig;
use super::ACCUMULATION_FORMAT;
use crate::gpu::alloc::Versioned;
use crate::gpu::{Context, GpuResult};
use crate::graph::ImageDesc;
use crate::render::camera::camera_constants;
use crate::render::gpu_types::{
    CameraConstants, PathTraceParams, PathTraceStats, RawRayStats, LOGGED_RAY_SIZE,
};
use crate::render::runtime::{Frame, HostKey, Readback};
use crate::render::scene_gpu::SceneFeatures;
use crate::render::Backend;
use crate::scene::Camera;
use ash::vk;
use std::sync::Arc;

/// Rays the log keeps per pixel and sample; a pixel's rays past this many times its samples are
/// traced by the path tracer but not replayed (`RawRayReport::kept` says how many were).
pub const RAY_LOG_CAPACITY: u64 = 48;

const COUNTERS: HostKey<PathTraceStats> = HostKey::new("path counters");
const RAW_COUNTERS: HostKey<RawRayStats> = HostKey::new("raw counters");

/// The two timed passes' counters, as the host reads them.
#[derive(Clone, Copy, Debug)]
pub struct RawRaysOutputs {
    pub path: Readback<PathTraceStats>,
    pub raw: Readback<RawRayStats>,
}

/// The three tracers and the camera.
pub struct RawRays {
    trace: TracePipeline,
    record: TracePipeline,
    replay: TracePipeline,
    camera: Versioned<CameraConstants>,
    width: u32,
    height: u32,
    /// Samples each pixel's invocation traces per frame (the log holds that many paths).
    samples_per_dispatch: u32,
}

impl RawRays {
    /// `backend` must be resolved (not `Auto`); the path tracer and its ray-logging twin are
    /// specialized to `features` (the scene's), as a render's are.
    pub fn new(
        ctx: &Arc<Context>,
        backend: Backend,
        features: &SceneFeatures,
        camera: &Camera,
        width: u32,
        height: u32,
        samples_per_dispatch: u32,
    ) -> GpuResult<RawRays> {
        Ok(RawRays {
            trace: TracePipeline::path_trace(
                ctx,
                &TraceConfig {
                    backend,
                    features: *features,
                    aov: false,
                    adaptive: None,
                    raygen: None,
                    adaptive_fold: None,
                },
            )?,
            record: TracePipeline::record(ctx, backend, features)?,
            replay: TracePipeline::raw_rays(ctx, backend)?,
            camera: Versioned::unique(camera_constants(camera, width, height)),
            width,
            height,
            samples_per_dispatch: samples_per_dispatch.max(1),
        })
    }

    /// Samples per pixel in each frame.
    pub fn samples_per_dispatch(&self) -> u32 {
        self.samples_per_dispatch
    }

    /// Adds the frame's passes for the samples of `params` (`samples_per_dispatch` per pixel).
    pub fn add_passes<'a>(
        &'a self,
        frame: &mut Frame<'_, 'a>,
        params: &PathTraceParams,
    ) -> GpuResult<RawRaysOutputs> {
        let this = self;
        let (w, h) = (this.width, this.height);
        let pixels = w as u64 * h as u64;
        let stats_size = std::mem::size_of::<PathTraceStats>() as u64;
        let camera = frame.uniform(&this.camera)?;
        let scene = frame.scene_set(this.trace.layout())?;
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let (counters, path) = frame.host_buffer(COUNTERS, 1, usage)?;
        let (raw_counters, raw) = frame.host_buffer(RAW_COUNTERS, 1, usage)?;
        let g = frame.graph();
        let desc = ImageDesc::new_2d(w, h, ACCUMULATION_FORMAT);
        let samples = g.graph().transient_image("samples", desc);
        let record_samples = g.graph().transient_image("record samples", desc);
        let record_counters = g.graph().transient_buffer("record counters", stats_size);
        let log = g
            .graph()
            .transient_buffer("ray log", pixels * self.log_capacity() * LOGGED_RAY_SIZE);
        let counts = g.graph().transient_buffer("ray counts", pixels * 4);
        g.fill_buffer("clear counters", counters, 0);
        g.fill_buffer("clear raw counters", raw_counters, 0);
        g.fill_buffer("clear record counters", record_counters, 0);
        let pass = g
            .shader("trace", this.trace.pass())
            .static_set(scene)
            .uniform("camera", camera)
            .image("samples", samples)
            .buffer("stats", counters)
            .push(params);
        let trace = this.trace.launch(pass, w, h)?;
        // Nothing reads its samples: keep it for its counters and its time.
        g.keep(trace);
        let pass = g
            .shader("record", this.record.pass())
            .static_set(scene)
            .uniform("camera", camera)
            .image("samples", record_samples)
            .buffer("stats", record_counters)
            .buffer("ray_log", log)
            .buffer("ray_counts", counts)
            .push(params);
        this.record.launch(pass, w, h)?;
        let pass = g
            .shader("replay", this.replay.pass())
            .static_set(scene)
            .uniform("camera", camera)
            .buffer("ray_log", log)
            .buffer("ray_counts", counts)
            .buffer("raw_stats", raw_counters);
        let replay = this.replay.launch(pass, w, h)?;
        g.keep(replay);
        Ok(RawRaysOutputs { path, raw })
    }

    /// Rays the log keeps per pixel.
    fn log_capacity(&self) -> u64 {
        RAY_LOG_CAPACITY * self.samples_per_dispatch as u64
    }
}
