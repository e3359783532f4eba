//! SVGF's state across frames: its pipelines, the camera of this frame and the last, a pending
//! reset, what it shows. The history images are the frame runtime's, asked for by name each
//! frame (passes.rs), and the runtime says whether they hold anything; a resize remakes them.

use super::{SvgfOutput, SvgfSettings, SvgfView, TemporalShader};
use crate::gpu::alloc::Versioned;
use crate::gpu::pipeline::ComputePipeline;
use crate::gpu::sampler::{Sampler, SamplerDesc};
use crate::gpu::{Context, GpuError, GpuResult};
use crate::render::camera::camera_constants;
use crate::render::gpu_types::CameraConstants;
use crate::scene::Camera;
use crate::shaders;
use std::sync::Arc;

pub(super) struct SvgfPipelines {
    pub temporal: ComputePipeline,
    pub variance: ComputePipeline,
    pub atrous: ComputePipeline,
    pub remodulate: ComputePipeline,
}

pub struct Svgf {
    pub(super) pipelines: SvgfPipelines,
    pub(super) sampler: Sampler,
    pub(super) camera: Versioned<CameraConstants>,
    pub(super) view: Versioned<SvgfView>,
    scene_camera: Camera,
    camera_transform: glam::Mat4,
    prev_transform: glam::Mat4,
    /// The next frame ignores the history (`reset`).
    reset_pending: bool,
    output: SvgfOutput,
    pub(super) settings: SvgfSettings,
    frames_done: u32,
}

impl Svgf {
    /// `temporal` replaces the temporal stage's shader (tests plant defects with it).
    pub fn new(
        ctx: &Arc<Context>,
        camera: &Camera,
        settings: SvgfSettings,
        temporal: Option<TemporalShader>,
    ) -> GpuResult<Svgf> {
        settings.check().map_err(GpuError::Invalid)?;
        let pipeline = |s: &shaders::Shader| ComputePipeline::new(ctx, s.spirv, &s.layout, s.path);
        let pipelines = SvgfPipelines {
            temporal: pipeline(temporal.unwrap_or(&shaders::SVGF_TEMPORAL_COMP))?,
            variance: pipeline(&shaders::SVGF_VARIANCE_COMP)?,
            atrous: pipeline(&shaders::SVGF_ATROUS_COMP)?,
            remodulate: pipeline(&shaders::SVGF_REMODULATE_COMP)?,
        };
        let sampler = Sampler::new(ctx, &SamplerDesc::NEAREST_CLAMP, "svgf sampler")?;
        let (w, h) = (settings.width, settings.height);
        Ok(Svgf {
            pipelines,
            sampler,
            camera: Versioned::unique(camera_constants(camera, w, h)),
            view: Versioned::unique(bytemuck::Zeroable::zeroed()),
            scene_camera: camera.clone(),
            camera_transform: camera.transform,
            prev_transform: camera.transform,
            // A new technique trusts no history a runtime may still hold under its keys.
            reset_pending: true,
            output: SvgfOutput::Image,
            settings,
            frames_done: 0,
        })
    }

    pub fn settings(&self) -> &SvgfSettings {
        &self.settings
    }

    /// Frames filtered since the last reset.
    pub fn frames_done(&self) -> u32 {
        self.frames_done
    }

    /// Looks through `camera` from the next frame on; the history is reprojected, not dropped.
    pub fn set_camera(&mut self, camera: &Camera) {
        let (w, h) = (self.settings.width, self.settings.height);
        self.camera.set(camera_constants(camera, w, h));
        self.camera_transform = camera.transform;
        self.scene_camera = camera.clone();
    }

    pub fn set_output(&mut self, output: SvgfOutput) {
        self.output = output;
    }

    /// Forgets the history: the next frame starts from its own sample.
    pub fn reset(&mut self) {
        self.reset_pending = true;
        self.frames_done = 0;
    }

    /// This frame's view constants, with `history_valid` from the runtime; advances past the
    /// frame (its constants are set).
    pub(super) fn begin_frame(&mut self, history_valid: bool) {
        // Taken whatever the runtime says: a reset asked for before the first frame is spent.
        let reset = std::mem::take(&mut self.reset_pending);
        let history_valid = history_valid && !reset;
        let s = &self.settings;
        self.view.set(SvgfView {
            prev_camera_from_world: self.prev_transform.inverse().to_cols_array_2d(),
            history_valid: history_valid as u32,
            camera_still: (self.prev_transform == self.camera_transform) as u32,
            max_history: s.max_history,
            still_max_history: s.still_max_history,
            phi_luminance: s.phi_luminance,
            atrous_full_count: s.atrous_full_count,
            output_view: self.output.shader_value(),
            ..bytemuck::Zeroable::zeroed()
        });
        self.prev_transform = self.camera_transform;
        self.frames_done += 1;
    }
}
