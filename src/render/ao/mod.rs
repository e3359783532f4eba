//! Ray-traced ambient occlusion on the render graph. Each frame is one submission of passes:
//!
//! ```text
//! gbuffer (raster, full resolution: depth, normal, velocity)
//!   -> prepare (AO-resolution normal and view depth, this frame's half of a ping-pong pair)
//!   -> trace (ray query; every AO pixel, or one of each 2x2 block when interleaving) -> raw
//!   -> filters off:  accumulate (float32 running mean of a still camera)
//!      temporal:     temporal (reprojected history, RG16_UNORM mean and count)
//!      full:         temporal -> spatial (5x5 same-surface reuse) -> A-Trous (3x3) x N
//!   -> resolve (G-buffer resolution; joint bilateral upsample at half resolution) -> [readback]
//! ```
//!
//! The G-buffer is rasterized with a sub-pixel jitter that changes every frame, and the trace
//! pass rebuilds each pixel's surface point from depth along the same jittered camera ray, so
//! with a still camera and filters off the running mean converges to the pixel's box-filtered
//! AO. The temporal pass needs the previous frame's geometry and history: those live in
//! ping-pong pairs imported into every frame's graph, with the state the last frame left them
//! in; the rest is transient.
//!
//! One frame (`submit`, here) runs through the files in this order:
//!
//! ```text
//! state.rs     settings, camera and the persistent images  -> this frame's view constants
//! graph.rs     declare: the passes above as a Graph + one Job per pass
//!              (the executor compiles it into a Plan)
//!              record: imports the real resources, binds and dispatches each Job
//! state.rs     end of frame: the exit states of the persistent images, the schedules advance
//! readback.rs  the last frame's AO image, read back on request
//! ```
//!
//! `formats.rs` holds the image formats and `Persistent`, `pipelines.rs` the pipelines and
//! `settings.rs` the options and their per-frame schedules (jitter, interleave, noise).

mod formats;
mod graph;
mod pipelines;
mod readback;
mod settings;
mod state;

pub use formats::*;
pub use readback::AoImage;
pub use settings::{interleave_offset, jitter, jitter_index, noise_schedule, AoFilter, AoSettings};

use super::gpu_types::CameraConstants;
use super::scene_gpu::SceneGpu;
use crate::gpu::alloc::Versioned;
use crate::gpu::descriptors::{DynamicDescriptors, StaticDescriptors};
use crate::gpu::frames::Frames;
use crate::gpu::sampler::Sampler;
use crate::gpu::uniforms::DynamicUniforms;
use crate::gpu::{Context, GpuError, GpuResult};
use crate::graph::{Executor, PassTimes, Plan, ResourceState};
use crate::scene::Camera;
pub use crate::shaders::blocks::{AoView, AtrousParams, DrawConstants, ResolveParams};
use pipelines::AoPipelines;
use state::Sized;
use std::sync::Arc;

/// Near plane of the reversed infinite projection (depth = near / view distance).
pub const NEAR_PLANE: f32 = 1e-3;

/// What the viewer shows of the AO pipeline: the AO (after the configured filters), one stage
/// of it, or the G-buffer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AoOutput {
    #[default]
    Ao,
    /// This frame's traced AO (untraced pixels show whatever the image held).
    Raw,
    /// The temporal history (the running mean with filters off).
    Temporal,
    /// The spatial pass's result (the temporal history unless the filter is `full`).
    Spatial,
    Normal,
    Depth,
    Velocity,
    /// The material's base colour (factor times texture).
    Albedo,
}

/// The AO technique with a frame machinery of its own (frames in flight, executor, descriptor
/// and uniform rings). Made and kept up to date in `state.rs`; each frame's passes are in
/// `graph.rs`.
pub struct AoRenderer {
    ctx: Arc<Context>,
    scene: Arc<SceneGpu>,
    /// The camera as last set (its constants are remade when the size changes).
    scene_camera: Camera,
    pipelines: AoPipelines,
    scene_set: StaticDescriptors,
    gbuffer_set: StaticDescriptors,
    sampler: Sampler,
    frames: Frames,
    executor: Executor,
    descriptors: DynamicDescriptors,
    uniforms: DynamicUniforms,
    camera: Versioned<CameraConstants>,
    camera_transform: glam::Mat4,
    prev_transform: glam::Mat4,
    prev_jitter: [f32; 2],
    view: Versioned<AoView>,
    sized: Sized,
    blue_noise: Persistent,
    last_plan: Option<Plan>,
    output_view: AoOutput,
    scene_state: ResourceState,
    tlas_state: ResourceState,
    clear_pending: bool,
    history_valid: bool,
    /// Frames submitted since the renderer was made: the jitter, interleave and noise schedules.
    frame: u32,
    /// Frames accumulated since the last reset (the `--spp` of a still camera).
    frames_done: u32,
    settings: AoSettings,
}

impl AoRenderer {
    /// Renders `frames` more frames of the current camera and reads the last one back.
    pub fn render(&mut self, frames: u32, mut progress: impl FnMut(u32)) -> GpuResult<()> {
        for k in 0..frames {
            self.submit(k + 1 == frames)?;
            progress(k + 1);
        }
        self.frames.wait_all()
    }

    /// One frame: its graph declared and compiled, recorded into the next frame in flight and
    /// submitted; then the state it left behind is kept for the next.
    fn submit(&mut self, readback: bool) -> GpuResult<()> {
        let (graph, ids, jobs, slots) = self.declare(readback);
        let plan = self
            .executor
            .compile(&graph)
            .map_err(|e| GpuError::Invalid(format!("AO graph: {e}")))?;
        let jitter = self.set_view();
        let start = self.frames.begin()?;
        self.descriptors.begin_frame(start.frame, start.completed)?;
        self.uniforms.begin_frame(start.frame, start.completed);
        if let Some(c) = start.completed {
            self.scene_set.retire(c);
            self.gbuffer_set.retire(c);
        }
        let recorded = self.record(&plan, ids, &jobs, start);
        self.frames.submit()?;
        recorded?;
        self.end_frame(plan, ids, &slots, jitter);
        Ok(())
    }

    /// The last frame's compiled graph as Graphviz DOT.
    pub fn graph_dot(&self) -> Option<String> {
        self.last_plan.as_ref().map(Plan::to_dot)
    }

    /// GPU time per graph pass of the newest completed frame whose timestamps could be read
    /// without waiting (None where the queue has no timestamps).
    pub fn pass_times(&mut self) -> Option<&PassTimes> {
        self.executor.poll_pass_times(self.frames.completed())
    }
}

impl Drop for AoRenderer {
    fn drop(&mut self) {
        if let Err(e) = self.frames.wait_all() {
            log::error!("waiting for the AO renderer's frames: {e}");
        }
    }
}
