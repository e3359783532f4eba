//! The traversal ceiling (`vkrt bench --raw-rays`): how fast the device traces the path
//! tracer's own rays when nothing else runs, from the device time of the two timed passes of
//! render/techniques/pathtrace/raw_rays.rs (composed by `Compose::raw_rays`).

use crate::gpu::{Context, GpuError, GpuResult};
use crate::render::compose::Compose;
use crate::render::runtime::FrameRuntime;
use crate::render::scene_gpu::SceneGpu;
use crate::render::techniques::pathtrace::raw_rays::RawRays;
use crate::render::Backend;
use crate::scene::Camera;
use crate::session::RenderSettings;
use std::sync::Arc;

/// What the measured frames traced, and how long each timed pass took on the device.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RawRayReport {
    /// Samples per pixel measured.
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
    compose: Compose,
    rays: RawRays,
    settings: RenderSettings,
    backend: Backend,
}

impl RawRayBench {
    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        camera: &Camera,
        settings: RenderSettings,
    ) -> GpuResult<RawRayBench> {
        let backend = settings.backend.resolve(ctx)?;
        let (w, h) = (settings.width, settings.height);
        if w == 0 || h == 0 {
            return Err(GpuError::Invalid(format!("render size {w}x{h}")));
        }
        let features = scene.features;
        Ok(RawRayBench {
            runtime: FrameRuntime::new(ctx, scene, 1, "raw rays")?,
            compose: Compose::new(ctx)?,
            rays: RawRays::new(
                ctx,
                backend,
                &features,
                camera,
                w,
                h,
                settings.samples_per_dispatch,
            )?,
            settings,
            backend,
        })
    }

    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Measures `frames` frames of the settings' samples per dispatch each (sample indices from
    /// 0 on), after one unmeasured frame.
    pub fn measure(&mut self, frames: u32) -> GpuResult<RawRayReport> {
        let per_frame = self.rays.samples_per_dispatch();
        self.frame(frames * per_frame)?;
        let mut report = RawRayReport::default();
        for k in 0..frames {
            let r = self.frame(k * per_frame)?;
            report.samples += r.samples;
            report.path_rays += r.path_rays;
            report.path_seconds += r.path_seconds;
            report.raw_rays += r.raw_rays;
            report.raw_seconds += r.raw_seconds;
            report.raw_hits += r.raw_hits;
        }
        Ok(report)
    }

    /// One frame for the samples from `index` on, waited for.
    fn frame(&mut self, index: u32) -> GpuResult<RawRayReport> {
        let s = &self.settings;
        let per_frame = self.rays.samples_per_dispatch();
        let params = s.params(index, per_frame);
        let mut frame = self.runtime.begin()?;
        let declared = self.compose.raw_rays(&mut frame, &self.rays, &params);
        // A frame begun is always submitted, so the frame slots stay in step.
        let submitted = frame.submit()?;
        let read = declared?;
        let path = self.runtime.read(&read.path)?;
        let raw = self.runtime.read(&read.raw)?;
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
            samples: per_frame,
            path_rays: path[0].rays(),
            path_seconds: ms("trace")? * 1e-3,
            raw_rays: raw[0].rays(),
            raw_seconds: ms("replay")? * 1e-3,
            raw_hits: raw[0].hits as u64,
        })
    }
}
