//! Ray-traced ambient occlusion on the render graph. Each frame is one submission of passes:
//!
//! ```text
//! gbuffer (raster, full resolution: depth, normal, velocity)
//!   -> prepare (AO-resolution normal and view depth, this frame's half of a ping-pong pair)
//!   -> trace (ray query; every AO pixel, or one of each 2x2 block when interleaving) -> raw
//!   -> filters off:  accumulate (float32 running mean of a still camera)
//!      temporal:     temporal (reprojected history, RG16_UNORM mean and count)
//!      full:         temporal -> spatial (5x5 same-surface reuse) -> A-Trous (3x3) x N
//!   -> resolve (G-buffer resolution; joint bilateral upsample at half resolution)
//! ```
//!
//! The G-buffer is rasterized with a sub-pixel jitter that changes every frame, and the trace
//! pass rebuilds each pixel's surface point from depth along the same jittered camera ray, so
//! with a still camera and filters off the running mean converges to the pixel's box-filtered
//! AO. The temporal pass needs the previous frame's geometry and history: those are the frame
//! runtime's history pairs (this frame writes one image, reads the other, and the runtime swaps
//! them and keeps their states); the rest is transient.
//!
//! The technique is `Ao`: its state (technique.rs) and `add_passes` (passes.rs), which adds one
//! frame's passes to a frame of a runtime; render/compose.rs ends its chain with the display
//! pass, and `session::AoSession` is the headless front end. `blue_noise.rs` holds its noise,
//! `formats.rs` holds the image formats, `pipelines.rs` the pipelines and `settings.rs` the
//! options and their per-frame schedules (jitter, interleave, noise).

pub mod blue_noise;
mod formats;
mod passes;
mod pipelines;
mod settings;
mod technique;

pub use formats::*;
pub use passes::AoOutputs;
pub use settings::{interleave_offset, jitter, jitter_index, noise_schedule, AoFilter, AoSettings};

use crate::gpu::alloc::Versioned;
use crate::gpu::sampler::Sampler;
use crate::render::gpu_types::CameraConstants;
use crate::render::scene_gpu::SceneGpu;
use crate::scene::Camera;
pub use crate::shaders::blocks::{AoView, AtrousParams, DrawConstants, ResolveParams};
use pipelines::AoPipelines;
use std::sync::Arc;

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

/// The AO technique's persistent state (technique.rs); `add_passes` (passes.rs) adds its
/// frames.
pub struct Ao {
    scene: Arc<SceneGpu>,
    scene_camera: Camera,
    pipelines: AoPipelines,
    sampler: Sampler,
    camera: Versioned<CameraConstants>,
    camera_transform: glam::Mat4,
    prev_transform: glam::Mat4,
    prev_jitter: [f32; 2],
    view: Versioned<AoView>,
    output_view: AoOutput,
    clear_pending: bool,
    /// The next frame ignores the history (`reset`); whether it holds anything otherwise is the
    /// runtime's answer.
    reset_pending: bool,
    frame: u32,
    frames_done: u32,
    settings: AoSettings,
}
