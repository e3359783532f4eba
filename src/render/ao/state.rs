//! The AO renderer's state across frames: what it is made with, the images that persist, and
//! how settings, the camera and each finished frame change them.
//!
//! ```text
//! new(settings, camera) -> pipelines, the scene and G-buffer sets, the persistent images
//! set_camera / set_settings / reset -> camera constants, images remade on a resize,
//!                                      "forget every sample" (clear_pending, history_valid)
//! per frame:  set_view    settings + frame count + last frame's camera -> AoView constants
//!             (graph.rs declares and records the frame)
//!             end_frame   the plan's exit states -> each persistent image's state; counters on
//! ```
//!
//! The persistent images are the ping-pong pairs (geometry, history) that the temporal pass
//! reads last frame's half of, the float32 accumulation, the output and the blue noise; the
//! graph imports each with the state the previous frame left it in (`Slot` says which is which).

use super::graph::Ids;
use super::pipelines::AoPipelines;
use super::settings::{jitter, jitter_index, noise_schedule, AoFilter, AoSettings};
use super::{
    check_formats, AoOutput, AoRenderer, AoView, Persistent, ACCUMULATION_FORMAT, GEOMETRY_FORMAT,
    HISTORY_FORMAT, NEAR_PLANE, OUTPUT_FORMAT,
};
use crate::gpu::alloc::Versioned;
use crate::gpu::descriptors::{DynamicDescriptors, StaticDescriptors};
use crate::gpu::frames::{Frames, DEFAULT_FRAMES_IN_FLIGHT};
use crate::gpu::memory::{upload_image, Buffer, Location};
use crate::gpu::sampler::{Sampler, SamplerDesc};
use crate::gpu::uniforms::DynamicUniforms;
use crate::gpu::{Context, GpuError, GpuResult, RayTracingPath};
use crate::graph::{Executor, ImageId, Plan, ResourceState};
use crate::render::blue_noise;
use crate::render::pathtracer::camera_constants;
use crate::render::scene_gpu::SceneGpu;
use crate::scene::{Camera, Projection};
use ash::vk;
use std::sync::Arc;

/// Which persistent image a frame's graph resource is.
#[derive(Clone, Copy)]
pub(super) enum Slot {
    Geometry(usize),
    History(usize),
    Accumulation,
    Output,
    BlueNoise,
}

/// The images whose size follows the settings.
pub(super) struct Sized {
    pub(super) geometry: [Persistent; 2],
    pub(super) history: [Persistent; 2],
    pub(super) accumulation: Persistent,
    pub(super) output: Persistent,
    pub(super) readback: Buffer,
}

impl Sized {
    fn new(ctx: &Arc<Context>, settings: &AoSettings) -> GpuResult<Sized> {
        let (w, h) = (settings.width, settings.height);
        let ao = settings.ao_size();
        let storage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED;
        let pair = |format, name: &str| -> GpuResult<[Persistent; 2]> {
            Ok([
                Persistent::new(ctx, ao, format, storage, &format!("{name} 0"))?,
                Persistent::new(ctx, ao, format, storage, &format!("{name} 1"))?,
            ])
        };
        Ok(Sized {
            geometry: pair(GEOMETRY_FORMAT, "ao geometry")?,
            history: pair(HISTORY_FORMAT, "ao history")?,
            accumulation: Persistent::new(
                ctx,
                ao,
                ACCUMULATION_FORMAT,
                storage | vk::ImageUsageFlags::TRANSFER_DST,
                "ao accumulation",
            )?,
            output: Persistent::new(
                ctx,
                (w, h),
                OUTPUT_FORMAT,
                vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
                "ao image",
            )?,
            readback: Buffer::new(
                ctx,
                w as u64 * h as u64 * 16,
                vk::BufferUsageFlags::TRANSFER_DST,
                Location::Readback,
                "ao readback",
            )?,
        })
    }
}

impl AoRenderer {
    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        camera: &Camera,
        settings: AoSettings,
    ) -> GpuResult<AoRenderer> {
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
        let pipelines = AoPipelines::new(ctx)?;

        let trace = &pipelines.trace;
        let mut scene_set = StaticDescriptors::new(ctx, &trace.layout, 0, "ao scene set")?;
        // The shader uses the TLAS and the frame constants; the optimizer drops the rest of
        // scene.glsl's bindings, but write whatever the layout kept.
        let present: Vec<_> = scene
            .set0_descriptors()
            .into_iter()
            .filter(|(n, _)| trace.layout.reflected.binding_by_name(n).is_some())
            .collect();
        scene_set.write(&present)?;
        if trace.layout.reflected.binding_by_name("textures").is_some()
            && !scene.textures.descriptors.is_empty()
        {
            scene_set.push_group(&scene.textures.descriptors, None)?;
        }

        // The G-buffer's materials and textures (its set 2: the fragment stage cannot declare
        // set 0's acceleration structure).
        let gb = &pipelines.gbuffer.layout;
        let mut gbuffer_set = StaticDescriptors::new(ctx, gb, 2, "ao g-buffer materials")?;
        let materials: Vec<_> = scene
            .set0_descriptors()
            .into_iter()
            .filter(|(n, _)| *n == "Materials")
            .collect();
        gbuffer_set.write(&materials)?;
        if !scene.textures.descriptors.is_empty() {
            gbuffer_set.push_group(&scene.textures.descriptors, None)?;
        }

        let sampler = Sampler::new(
            ctx,
            &SamplerDesc {
                mag_filter: vk::Filter::NEAREST,
                min_filter: vk::Filter::NEAREST,
                mipmap_mode: vk::SamplerMipmapMode::NEAREST,
                use_mips: false,
                address_u: vk::SamplerAddressMode::CLAMP_TO_EDGE,
                address_v: vk::SamplerAddressMode::CLAMP_TO_EDGE,
            },
            "ao g-buffer sampler",
        )?;
        let (w, h) = (settings.width, settings.height);
        let sized = Sized::new(ctx, &settings)?;
        let mut noise = Persistent::new(
            ctx,
            (blue_noise::SIZE as u32, blue_noise::SIZE as u32),
            vk::Format::R32G32B32A32_SFLOAT,
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            "ao blue noise",
        )?;
        upload_image(
            ctx,
            &noise.image,
            &[bytemuck::cast_slice(&blue_noise::texture_rgba32f())],
            vk::PipelineStageFlags2::COMPUTE_SHADER,
        )?;
        noise.state = ResourceState::uploaded(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
        let mut executor = Executor::new(ctx);
        executor.enable_timestamps(DEFAULT_FRAMES_IN_FLIGHT);
        Ok(AoRenderer {
            ctx: ctx.clone(),
            scene,
            scene_camera: camera.clone(),
            pipelines,
            scene_set,
            gbuffer_set,
            sampler,
            frames: Frames::new(ctx, DEFAULT_FRAMES_IN_FLIGHT, "ao")?,
            executor,
            descriptors: DynamicDescriptors::new(ctx, DEFAULT_FRAMES_IN_FLIGHT, 64),
            uniforms: DynamicUniforms::new(ctx, 4096),
            camera: Versioned::new(2, camera_constants(camera, w, h)),
            camera_transform: camera.transform,
            prev_transform: camera.transform,
            prev_jitter: [0.5; 2],
            view: Versioned::new(1, bytemuck::Zeroable::zeroed()),
            sized,
            blue_noise: noise,
            last_plan: None,
            output_view: AoOutput::Ao,
            scene_state: ResourceState::uploaded(vk::ImageLayout::UNDEFINED),
            tlas_state: ResourceState::uploaded(vk::ImageLayout::UNDEFINED),
            clear_pending: true,
            history_valid: false,
            frame: 0,
            frames_done: 0,
            settings,
        })
    }

    pub fn settings(&self) -> &AoSettings {
        &self.settings
    }

    /// Frames accumulated since the last reset (the `--spp` of an AO render).
    pub fn frames_done(&self) -> u32 {
        self.frames_done
    }

    /// Moves the camera for the next frame. The temporal history follows it by reprojection; the
    /// unfiltered running mean (filters off) only holds for a still camera, so it restarts.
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

    /// Changes the settings. The images are made again when the size or resolution changes;
    /// either way every sample is forgotten.
    pub fn set_settings(&mut self, settings: AoSettings) -> GpuResult<()> {
        settings.check().map_err(GpuError::Invalid)?;
        let resized = (settings.width, settings.height, settings.half_res)
            != (
                self.settings.width,
                self.settings.height,
                self.settings.half_res,
            );
        if resized {
            self.frames.wait_all()?;
            self.sized = Sized::new(&self.ctx, &settings)?;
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

    /// What the next frames show (the viewer's stage and G-buffer views).
    pub fn set_output(&mut self, output: AoOutput) {
        self.output_view = output;
    }

    /// Forgets every sample: the next frame starts from nothing.
    pub fn reset(&mut self) {
        self.clear_pending = true;
        self.history_valid = false;
        self.frames_done = 0;
    }

    /// The persistent image behind a graph resource of this frame.
    pub(super) fn persistent(&self, slot: Slot) -> &Persistent {
        match slot {
            Slot::Geometry(i) => &self.sized.geometry[i],
            Slot::History(i) => &self.sized.history[i],
            Slot::Accumulation => &self.sized.accumulation,
            Slot::Output => &self.sized.output,
            Slot::BlueNoise => &self.blue_noise,
        }
    }

    fn persistent_mut(&mut self, slot: Slot) -> &mut Persistent {
        match slot {
            Slot::Geometry(i) => &mut self.sized.geometry[i],
            Slot::History(i) => &mut self.sized.history[i],
            Slot::Accumulation => &mut self.sized.accumulation,
            Slot::Output => &mut self.sized.output,
            Slot::BlueNoise => &mut self.blue_noise,
        }
    }

    /// Sets this frame's view constants and returns its jitter (the next frame's `prev_jitter`).
    pub(super) fn set_view(&mut self) -> [f32; 2] {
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
            history_valid: self.history_valid as u32,
            blue_noise: s.blue_noise as u32,
            history_fade: s.history_fade,
            max_history: s.max_history,
            spatial_full_count: s.spatial_full_count,
            atrous_full_count: s.atrous_full_count,
            camera_still: (self.prev_transform == self.camera_transform) as u32,
        });
        jitter
    }

    /// After a frame's submission: each persistent resource keeps the state the frame left it
    /// in (the next frame's graph imports it from there), and the schedules move on.
    pub(super) fn end_frame(
        &mut self,
        plan: Plan,
        ids: Ids,
        slots: &[(ImageId, Slot)],
        jitter: [f32; 2],
    ) {
        for &(id, slot) in slots {
            if let Some(state) = plan.exit_state(id.0) {
                self.persistent_mut(slot).state = state.clone();
            }
        }
        if let Some(state) = plan.exit_state(ids.scene.0) {
            self.scene_state = state.clone();
        }
        if let Some(state) = plan.exit_state(ids.tlas.0) {
            self.tlas_state = state.clone();
        }
        self.clear_pending = false;
        self.history_valid = true;
        self.prev_transform = self.camera_transform;
        self.prev_jitter = jitter;
        self.frame += 1;
        self.frames_done += 1;
        self.last_plan = Some(plan);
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
