//! The AO technique's state across frames: what it is made with, and how settings, the camera
//! and each frame change it.
//!
//! ```text
//! new(settings, camera) -> pipelines, sampler, camera and view constants
//! set_camera / set_settings / reset -> camera constants, "forget every sample"
//!                                      (clear_pending, reset_pending)
//! per frame (passes.rs, add_passes):
//!     set_view     settings + frame count + last frame's camera + whether the runtime's
//!                  history holds anything -> AoView constants
//!     begin_frame  the schedules advance; whether the accumulation is cleared first
//! ```
//!
//! The images that persist (geometry and history pairs, the accumulation, the blue noise) are
//! the frame runtime's, asked for by name each frame; a resize remakes them there.

use super::pipelines::AoPipelines;
use super::settings::{jitter, jitter_index, noise_schedule, AoFilter, AoSettings};
use super::{check_formats, Ao, AoOutput, AoView, NEAR_PLANE};
use crate::gpu::alloc::Versioned;
use crate::gpu::sampler::{Sampler, SamplerDesc};
use crate::gpu::{Context, GpuError, GpuResult, RayTracingPath};
use crate::render::camera::camera_constants;
use crate::render::scene_gpu::SceneGpu;
use crate::render::techniques::ao::blue_noise;
use crate::scene::{Camera, Projection};
use std::sync::Arc;

impl Ao {
    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        camera: &Camera,
        settings: AoSettings,
    ) -> GpuResult<Ao> {
        settings.check().map_err(GpuError::Invalid)?;
        if !ctx.caps.supports(RayTracingPath::RayQuery) {
            return Err(GpuError::Unsupported(format!(
                "{}: AO traces with ray queries ({})",
                ctx.report.name,
                ctx.caps.describe()
            )));
        }
        check_perspective(camera)?;
        check_formats(ctx)?;
        let sampler = Sampler::new(ctx, &SamplerDesc::NEAREST_CLAMP, "ao g-buffer sampler")?;
        let (w, h) = (settings.width, settings.height);
        Ok(Ao {
            scene,
            scene_camera: camera.clone(),
            pipelines: AoPipelines::new(ctx)?,
            sampler,
            camera: Versioned::unique(camera_constants(camera, w, h)),
            camera_transform: camera.transform,
            prev_transform: camera.transform,
            prev_jitter: [0.5; 2],
            view: Versioned::unique(bytemuck::Zeroable::zeroed()),
            output_view: AoOutput::Ao,
            clear_pending: true,
            // A new technique trusts no history a runtime may still hold under its keys.
            reset_pending: true,
            frame: 0,
            frames_done: 0,
            settings,
        })
    }

    pub fn settings(&self) -> &AoSettings {
        &self.settings
    }

    /// Frames accumulated since the last reset.
    pub fn frames_done(&self) -> u32 {
        self.frames_done
    }

    /// Looks through `camera` from the next frame on. With filters off a move restarts the
    /// running mean; the temporal filters reproject their history instead.
    pub fn set_camera(&mut self, camera: &Camera) -> GpuResult<()> {
        check_perspective(camera)?;
        let constants = camera_constants(camera, self.settings.width, self.settings.height);
        let moved = self.camera.set(constants);
        self.camera_transform = camera.transform;
        self.scene_camera = camera.clone();
        if moved && self.settings.filter == AoFilter::Off {
            self.clear_pending = true;
            self.frames_done = 0;
        }
        Ok(())
    }

    /// New settings; every sample so far is forgotten (a resize remakes the runtime's images).
    pub fn set_settings(&mut self, settings: AoSettings) -> GpuResult<()> {
        settings.check().map_err(GpuError::Invalid)?;
        if (settings.width, settings.height) != (self.settings.width, self.settings.height) {
            self.camera.set(camera_constants(
                &self.scene_camera,
                settings.width,
                settings.height,
            ));
        }
        self.settings = settings;
        self.reset();
        Ok(())
    }

    /// What the resolve pass shows: the AO, one of its stages, or a G-buffer channel.
    pub fn set_output(&mut self, output: AoOutput) {
        self.output_view = output;
    }

    /// Forgets every sample: the next frame clears the accumulation and ignores the history.
    pub fn reset(&mut self) {
        self.clear_pending = true;
        self.reset_pending = true;
        self.frames_done = 0;
    }

    /// This frame's view constants from the settings, the frame count and last frame's camera;
    /// returns this frame's jitter.
    pub(super) fn set_view(&mut self, history_valid: bool) -> [f32; 2] {
        // Taken whatever the runtime says: a reset asked for before the first frame is spent.
        let reset = std::mem::take(&mut self.reset_pending);
        let history_valid = history_valid && !reset;
        let s = &self.settings;
        let frame = self.frame;
        let jitter = jitter(jitter_index(frame, s.interleave));
        let (noise_offset, noise_shift) = noise_schedule(s.seed, frame, blue_noise::SIZE as u32);
        self.view.set(AoView {
            prev_world_from_camera: self.prev_transform.to_cols_array_2d(),
            jitter,
            prev_jitter: self.prev_jitter,
            noise_offset,
            noise_shift,
            near_plane: NEAR_PLANE,
            ao_radius: s.radius.unwrap_or(0.0),
            frame_index: frame,
            ao_rays: s.rays,
            ao_seed: s.seed,
            trace_scale: s.trace_scale(),
            interleave: s.interleave as u32,
            history_valid: history_valid as u32,
            blue_noise: s.blue_noise as u32,
            history_fade: s.history_fade,
            max_history: s.max_history,
            spatial_full_count: s.spatial_full_count,
            atrous_full_count: s.atrous_full_count,
            camera_still: (self.prev_transform == self.camera_transform) as u32,
        });
        jitter
    }

    /// Advances the schedules past this frame (its constants are already set); returns whether
    /// the frame clears the accumulation first.
    pub(super) fn begin_frame(&mut self, jitter: [f32; 2]) -> bool {
        let clear = std::mem::take(&mut self.clear_pending);
        self.prev_transform = self.camera_transform;
        self.prev_jitter = jitter;
        self.frame += 1;
        self.frames_done += 1;
        clear
    }
}

fn check_perspective(camera: &Camera) -> GpuResult<()> {
    if matches!(camera.projection, Projection::Perspective { .. }) {
        Ok(())
    } else {
        Err(GpuError::Unsupported(
            "AO renders perspective cameras only (so far)".into(),
        ))
    }
}
