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

mod formats;
mod pipelines;
mod settings;

pub use formats::*;
pub use settings::{interleave_offset, jitter, jitter_index, noise_schedule, AoFilter, AoSettings};

use super::gpu_types::CameraConstants;
use super::pathtracer::camera_constants;
use super::scene_gpu::SceneGpu;
use crate::gpu::alloc::Versioned;
use crate::gpu::descriptors::{DynamicDescriptors, StaticDescriptors};
use crate::gpu::frames::{FrameStart, Frames, DEFAULT_FRAMES_IN_FLIGHT};
use crate::gpu::memory::{color_range, upload_image, Buffer, Location};
use crate::gpu::sampler::{Sampler, SamplerDesc};
use crate::gpu::uniforms::DynamicUniforms;
use crate::gpu::{Context, GpuError, GpuResult, RayTracingPath};
use crate::graph::{
    AccelId, Access, Bind, BufferId, Executor, FinalState, Graph, ImageDesc, ImageId,
    ImportedBuffer, Imports, PassContext, PassKind, PassTimes, Plan, ResourceState, Sync,
};
use crate::render::blue_noise;
use crate::scene::{Camera, Projection};
pub use crate::shaders::blocks::{AoView, AtrousParams, DrawConstants, ResolveParams};
use ash::vk;
use pipelines::AoPipelines;
use std::sync::Arc;

/// Near plane of the reversed infinite projection (depth = near / view distance).
pub const NEAR_PLANE: f32 = 1e-3;

/// The AO image as read back: per pixel (rows top to bottom) the AO, the number of samples
/// behind it (0 on a surface: no sample reached the pixel yet, a hole) and whether the pixel is
/// background (nothing drawn: AO 1, support 0).
#[derive(Clone, Debug)]
pub struct AoImage {
    pub width: u32,
    pub height: u32,
    pub ao: Vec<f32>,
    pub support: Vec<f32>,
    pub background: Vec<bool>,
}

#[derive(Clone, Copy)]
struct Ids {
    tlas: AccelId,
    scene: BufferId,
    vertices: BufferId,
    indices: BufferId,
    blue_noise: ImageId,
    depth: ImageId,
    normal: ImageId,
    velocity: ImageId,
    albedo: ImageId,
    geometry: ImageId,
    prev_geometry: ImageId,
    raw: ImageId,
    history: ImageId,
    prev_history: ImageId,
    accumulation: ImageId,
    output: ImageId,
    readback: BufferId,
}

#[derive(Clone, Copy)]
enum Job {
    Clear,
    GBuffer,
    Prepare,
    Trace,
    Accumulate,
    Temporal,
    Spatial(ImageId),
    Atrous {
        source: ImageId,
        target: ImageId,
        step: i32,
    },
    /// The image the resolve pass reads, and where its sample count is.
    Resolve {
        result: ImageId,
        support_channel: u32,
        support_scale: f32,
        view: u32,
    },
    Readback,
}

/// Which persistent image a frame's graph resource is.
#[derive(Clone, Copy)]
enum Slot {
    Geometry(usize),
    History(usize),
    Accumulation,
    Output,
    BlueNoise,
}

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

/// The images whose size follows the settings.
struct Sized {
    geometry: [Persistent; 2],
    history: [Persistent; 2],
    accumulation: Persistent,
    output: Persistent,
    readback: Buffer,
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

    /// Renders `frames` more frames of the current camera and reads the last one back.
    pub fn render(&mut self, frames: u32, mut progress: impl FnMut(u32)) -> GpuResult<()> {
        for k in 0..frames {
            self.submit(k + 1 == frames)?;
            progress(k + 1);
        }
        self.frames.wait_all()
    }

    fn declare(&self, readback: bool) -> (Graph, Ids, Vec<Job>, Vec<(ImageId, Slot)>) {
        let (w, h) = (self.settings.width, self.settings.height);
        let (aw, ah) = self.settings.ao_size();
        let filter = self.settings.filter;
        let cur = (self.frame % 2) as usize;
        let prev = 1 - cur;
        let mut g = Graph::new();
        let mut slots = Vec::new();
        let imported = |initial: &ResourceState| ImportedBuffer {
            size: 0,
            initial: initial.clone(),
            final_state: None,
        };
        let tlas = g.import_accel("tlas", imported(&self.tlas_state));
        let scene = g.import_buffer("scene buffers", imported(&self.scene_state));
        let vertices = g.import_buffer("scene vertices", imported(&self.scene_state));
        let indices = g.import_buffer("scene indices", imported(&self.scene_state));
        let mut persistent = |g: &mut Graph, name: &str, slot: Slot| {
            let id = g.import_image(name, self.persistent(slot).import());
            slots.push((id, slot));
            id
        };
        let blue_noise = persistent(&mut g, "ao blue noise", Slot::BlueNoise);
        let geometry = persistent(&mut g, "ao geometry", Slot::Geometry(cur));
        let prev_geometry = persistent(&mut g, "previous ao geometry", Slot::Geometry(prev));
        let history = persistent(&mut g, "ao history", Slot::History(cur));
        let prev_history = persistent(&mut g, "previous ao history", Slot::History(prev));
        let accumulation = persistent(&mut g, "ao accumulation", Slot::Accumulation);
        let output = persistent(&mut g, "ao image", Slot::Output);
        let depth = g.transient_image("depth", ImageDesc::new_2d(w, h, DEPTH_FORMAT));
        let normal = g.transient_image("normal", ImageDesc::new_2d(w, h, NORMAL_FORMAT));
        let velocity = g.transient_image("velocity", ImageDesc::new_2d(w, h, VELOCITY_FORMAT));
        let albedo = g.transient_image("albedo", ImageDesc::new_2d(w, h, ALBEDO_FORMAT));
        let raw = g.transient_image("ao raw", ImageDesc::new_2d(aw, ah, RAW_FORMAT));
        let readback_buffer = g.import_buffer(
            "ao readback",
            ImportedBuffer {
                size: w as u64 * h as u64 * 16,
                initial: ResourceState::idle(vk::ImageLayout::UNDEFINED),
                final_state: Some(FinalState {
                    layout: vk::ImageLayout::UNDEFINED,
                    sync: Sync::new(vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
                }),
            },
        );

        let mut jobs = Vec::new();
        g.pass("gbuffer", PassKind::Graphics)
            .buffer(vertices, Access::VertexInput)
            .buffer(indices, Access::VertexInput)
            .image(depth, Access::DepthAttachmentClear)
            .image(normal, Access::ColorAttachmentClear)
            .image(velocity, Access::ColorAttachmentClear)
            .image(albedo, Access::ColorAttachmentClear);
        jobs.push(Job::GBuffer);
        g.pass("ao prepare", PassKind::Compute)
            .buffer(scene, Access::UniformRead)
            .image(depth, Access::SampledRead)
            .image(normal, Access::SampledRead)
            .image(geometry, Access::StorageWrite);
        jobs.push(Job::Prepare);
        g.pass("ao trace", PassKind::Compute)
            .accel(tlas, Access::AccelerationStructureRead)
            .buffer(scene, Access::UniformRead)
            .image(geometry, Access::SampledRead)
            .image(blue_noise, Access::SampledRead)
            .image(raw, Access::StorageWrite);
        jobs.push(Job::Trace);

        let mut stage_spatial = None;
        // The filters' last image, and where its sample count is (channel, scale).
        let (result, support_channel, support_scale) = match filter {
            AoFilter::Off => {
                if self.clear_pending {
                    g.pass("clear ao accumulation", PassKind::Transfer)
                        .image(accumulation, Access::TransferDst);
                    jobs.push(Job::Clear);
                }
                g.pass("ao accumulate", PassKind::Compute)
                    .image(raw, Access::SampledRead)
                    .image(accumulation, Access::StorageReadWrite);
                jobs.push(Job::Accumulate);
                (accumulation, 3, 1.0)
            }
            AoFilter::Temporal | AoFilter::Full => {
                g.pass("ao temporal", PassKind::Compute)
                    .image(raw, Access::SampledRead)
                    .image(geometry, Access::SampledRead)
                    .image(prev_geometry, Access::SampledRead)
                    .image(prev_history, Access::SampledRead)
                    .image(velocity, Access::SampledRead)
                    .image(history, Access::StorageWrite);
                jobs.push(Job::Temporal);
                if filter == AoFilter::Temporal {
                    (history, 1, 255.0)
                } else {
                    let spatial =
                        g.transient_image("ao spatial", ImageDesc::new_2d(aw, ah, FILTERED_FORMAT));
                    g.pass("ao spatial", PassKind::Compute)
                        .image(history, Access::SampledRead)
                        .image(geometry, Access::SampledRead)
                        .image(spatial, Access::StorageWrite);
                    jobs.push(Job::Spatial(spatial));
                    let mut source = spatial;
                    for i in 0..self.settings.atrous_iterations {
                        let target = g.transient_image(
                            &format!("ao a-trous {i}"),
                            ImageDesc::new_2d(aw, ah, FILTERED_FORMAT),
                        );
                        g.pass(&format!("ao a-trous {i}"), PassKind::Compute)
                            .image(source, Access::SampledRead)
                            .image(history, Access::SampledRead)
                            .image(geometry, Access::SampledRead)
                            .image(target, Access::StorageWrite);
                        jobs.push(Job::Atrous {
                            source,
                            target,
                            step: 1 << i,
                        });
                        source = target;
                    }
                    stage_spatial = Some(spatial);
                    (source, 1, 1.0)
                }
            }
        };
        // The viewer's stage and G-buffer views: the image the stage wrote, shown as it is.
        let temporal = if filter == AoFilter::Off {
            accumulation
        } else {
            history
        };
        let (result, view) = match self.output_view {
            AoOutput::Ao => (result, 0),
            AoOutput::Normal => (result, 1),
            AoOutput::Depth => (result, 2),
            AoOutput::Velocity => (result, 3),
            AoOutput::Albedo => (result, 5),
            AoOutput::Raw => (raw, 4),
            AoOutput::Temporal => (temporal, 4),
            AoOutput::Spatial => (stage_spatial.unwrap_or(temporal), 4),
        };
        let resolve = Job::Resolve {
            result,
            support_channel,
            support_scale,
            view,
        };
        g.pass("ao resolve", PassKind::Compute)
            .image(result, Access::SampledRead)
            .image(depth, Access::SampledRead)
            .image(normal, Access::SampledRead)
            .image(geometry, Access::SampledRead)
            .image(velocity, Access::SampledRead)
            .image(albedo, Access::SampledRead)
            .image(output, Access::StorageWrite);
        jobs.push(resolve);
        if readback {
            g.pass("ao readback", PassKind::Transfer)
                .image(output, Access::TransferSrc)
                .buffer(readback_buffer, Access::TransferDst);
            jobs.push(Job::Readback);
        }
        let ids = Ids {
            tlas,
            scene,
            vertices,
            indices,
            blue_noise,
            depth,
            normal,
            velocity,
            albedo,
            geometry,
            prev_geometry,
            raw,
            history,
            prev_history,
            accumulation,
            output,
            readback: readback_buffer,
        };
        (g, ids, jobs, slots)
    }

    fn persistent(&self, slot: Slot) -> &Persistent {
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

    fn submit(&mut self, readback: bool) -> GpuResult<()> {
        let (graph, ids, jobs, slots) = self.declare(readback);
        let plan = self
            .executor
            .compile(&graph)
            .map_err(|e| GpuError::Invalid(format!("AO graph: {e}")))?;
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
        for (id, slot) in slots {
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

    fn record(&mut self, plan: &Plan, ids: Ids, jobs: &[Job], start: FrameStart) -> GpuResult<()> {
        let camera = self.uniforms.push(&self.camera)?;
        let view = self.uniforms.push(&self.view)?;
        let cur = (self.frame % 2) as usize;
        let mut imports = Imports::default();
        imports
            .accel(ids.tlas, &self.scene.tlas)
            .logical(ids.scene.0)
            .buffer(ids.vertices, &self.scene.vertices)
            .buffer(ids.indices, &self.scene.indices)
            .image(ids.blue_noise, &self.blue_noise.image)
            .image(ids.geometry, &self.sized.geometry[cur].image)
            .image(ids.prev_geometry, &self.sized.geometry[1 - cur].image)
            .image(ids.history, &self.sized.history[cur].image)
            .image(ids.prev_history, &self.sized.history[1 - cur].image)
            .image(ids.accumulation, &self.sized.accumulation.image)
            .image(ids.output, &self.sized.output.image)
            .buffer(ids.readback, &self.sized.readback);
        let scene_set = self.scene_set.bind(start.frame);
        let gbuffer_set = self.gbuffer_set.bind(start.frame);
        let (w, h) = (self.settings.width, self.settings.height);
        let (aw, ah) = self.settings.ao_size();
        let interleave = self.settings.interleave;
        let (p, scene, sampler) = (&self.pipelines, &self.scene, self.sampler.raw);
        let view_binds = [
            ("camera", Bind::Uniform(camera)),
            ("ao_view", Bind::Uniform(view)),
        ];
        let with_view = |rest: &[(&'static str, Bind)]| -> Vec<(&'static str, Bind)> {
            view_binds
                .iter()
                .cloned()
                .chain(rest.iter().cloned())
                .collect()
        };
        let sampled = |id| Bind::Sampled(id, sampler);
        self.executor.execute(
            plan,
            start.cmd,
            start.frame,
            &imports,
            &mut self.descriptors,
            &mut self.frames,
            |pass, pc: &mut PassContext<'_>| {
                match jobs[pass.0 as usize] {
                    Job::Clear => {
                        let (image, layout) =
                            (pc.image(ids.accumulation)?, pc.layout(ids.accumulation)?);
                        let clear = vk::ClearColorValue { float32: [0.0; 4] };
                        // SAFETY: the graph put the image in `layout` for a transfer write.
                        unsafe {
                            pc.device().cmd_clear_color_image(
                                pc.cmd,
                                image,
                                layout,
                                &clear,
                                &[color_range()],
                            )
                        };
                    }
                    Job::GBuffer => {
                        pc.begin_rendering(
                            &[
                                (ids.normal, [0.0; 4]),
                                (ids.velocity, [0.0; 4]),
                                (ids.albedo, [0.0; 4]),
                            ],
                            Some((ids.depth, 0.0)),
                            vk::Extent2D {
                                width: w,
                                height: h,
                            },
                        )?;
                        pc.bind_graphics(&p.gbuffer, &[gbuffer_set], &view_binds)?;
                        pc.bind_vertex_index(ids.vertices, ids.indices)?;
                        for d in &scene.draws {
                            pc.push_constants_to(
                                &p.gbuffer.layout,
                                &DrawConstants {
                                    world_from_object: d.world_from_object.to_cols_array_2d(),
                                    material: d.material,
                                    ..bytemuck::Zeroable::zeroed()
                                },
                            );
                            pc.draw_indexed(d.index_count, d.first_index, d.vertex_offset as i32);
                        }
                        pc.end_rendering();
                    }
                    Job::Prepare => {
                        pc.bind_compute(
                            &p.prepare,
                            &[],
                            &with_view(&[
                                ("depth", sampled(ids.depth)),
                                ("normals", sampled(ids.normal)),
                                ("ao_geometry", Bind::Image(ids.geometry)),
                            ]),
                        )?;
                        let (gx, gy) = p.prepare.groups_for(aw, ah);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Trace => {
                        pc.bind_compute(
                            &p.trace,
                            &[scene_set],
                            &with_view(&[
                                ("ao_geometry", sampled(ids.geometry)),
                                ("blue_noise", sampled(ids.blue_noise)),
                                ("raw", Bind::Image(ids.raw)),
                            ]),
                        )?;
                        let (tw, th) = if interleave {
                            (aw.div_ceil(2), ah.div_ceil(2))
                        } else {
                            (aw, ah)
                        };
                        let (gx, gy) = p.trace.groups_for(tw, th);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Accumulate => {
                        pc.bind_compute(
                            &p.accumulate,
                            &[],
                            &with_view(&[
                                ("raw", sampled(ids.raw)),
                                ("accumulation", Bind::Image(ids.accumulation)),
                            ]),
                        )?;
                        let (gx, gy) = p.accumulate.groups_for(aw, ah);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Temporal => {
                        pc.bind_compute(
                            &p.temporal,
                            &[],
                            &with_view(&[
                                ("raw", sampled(ids.raw)),
                                ("ao_geometry", sampled(ids.geometry)),
                                ("prev_geometry", sampled(ids.prev_geometry)),
                                ("prev_history", sampled(ids.prev_history)),
                                ("velocity", sampled(ids.velocity)),
                                ("history", Bind::Image(ids.history)),
                            ]),
                        )?;
                        let (gx, gy) = p.temporal.groups_for(aw, ah);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Spatial(target) => {
                        pc.bind_compute(
                            &p.spatial,
                            &[],
                            &with_view(&[
                                ("history", sampled(ids.history)),
                                ("ao_geometry", sampled(ids.geometry)),
                                ("spatial", Bind::Image(target)),
                            ]),
                        )?;
                        let (gx, gy) = p.spatial.groups_for(aw, ah);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Atrous {
                        source,
                        target,
                        step,
                    } => {
                        pc.bind_compute(
                            &p.atrous,
                            &[],
                            &with_view(&[
                                ("source", sampled(source)),
                                ("history", sampled(ids.history)),
                                ("ao_geometry", sampled(ids.geometry)),
                                ("filtered", Bind::Image(target)),
                            ]),
                        )?;
                        pc.push_constants(&p.atrous, &AtrousParams { step });
                        let (gx, gy) = p.atrous.groups_for(aw, ah);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Resolve {
                        result,
                        support_channel,
                        support_scale,
                        view,
                    } => {
                        pc.bind_compute(
                            &p.resolve,
                            &[],
                            &with_view(&[
                                ("result", sampled(result)),
                                ("depth", sampled(ids.depth)),
                                ("normals", sampled(ids.normal)),
                                ("ao_geometry", sampled(ids.geometry)),
                                ("velocity", sampled(ids.velocity)),
                                ("albedo", sampled(ids.albedo)),
                                ("ao_image", Bind::Image(ids.output)),
                            ]),
                        )?;
                        pc.push_constants(
                            &p.resolve,
                            &ResolveParams {
                                support_channel,
                                support_scale,
                                view,
                            },
                        );
                        let (gx, gy) = p.resolve.groups_for(w, h);
                        pc.dispatch(gx, gy, 1);
                    }
                    Job::Readback => {
                        let region = [vk::BufferImageCopy::default()
                            .image_subresource(
                                vk::ImageSubresourceLayers::default()
                                    .aspect_mask(vk::ImageAspectFlags::COLOR)
                                    .layer_count(1),
                            )
                            .image_extent(vk::Extent3D {
                                width: w,
                                height: h,
                                depth: 1,
                            })];
                        let (raw, layout, dst) = (
                            pc.image(ids.output)?,
                            pc.layout(ids.output)?,
                            pc.buffer(ids.readback)?,
                        );
                        // SAFETY: the image is in TRANSFER_SRC and the buffer holds it.
                        unsafe {
                            pc.device()
                                .cmd_copy_image_to_buffer(pc.cmd, raw, layout, dst, &region)
                        };
                    }
                }
                Ok(())
            },
        )?;
        Ok(())
    }

    /// The AO image and its sample support, as of the last `render` call.
    pub fn read_ao(&mut self) -> GpuResult<AoImage> {
        self.frames.wait_all()?;
        let (w, h) = (self.settings.width, self.settings.height);
        let rgba: Vec<f32> = self.sized.readback.read(0, (w * h * 4) as usize)?;
        Ok(AoImage {
            width: w,
            height: h,
            ao: rgba.chunks_exact(4).map(|p| p[0]).collect(),
            support: rgba.chunks_exact(4).map(|p| p[3].max(0.0)).collect(),
            background: rgba.chunks_exact(4).map(|p| p[3] < 0.0).collect(),
        })
    }

    /// The output image's colour as linear RGB plus alpha 1 (the AO, or a G-buffer view), rows
    /// top to bottom, as of the last `render` call.
    pub fn read_rgba(&mut self) -> GpuResult<Vec<f32>> {
        self.frames.wait_all()?;
        let (w, h) = (self.settings.width, self.settings.height);
        let mut rgba: Vec<f32> = self.sized.readback.read(0, (w * h * 4) as usize)?;
        for p in rgba.chunks_exact_mut(4) {
            p[3] = 1.0;
        }
        Ok(rgba)
    }

    /// The AO as linear RGBA (r = g = b = AO, alpha 1), rows top to bottom, as of the last
    /// `render` call.
    pub fn read_image(&mut self) -> GpuResult<Vec<f32>> {
        let image = self.read_ao()?;
        Ok(image.ao.iter().flat_map(|&a| [a, a, a, 1.0]).collect())
    }
}

impl Drop for AoRenderer {
    fn drop(&mut self) {
        if let Err(e) = self.frames.wait_all() {
            log::error!("waiting for the AO renderer's frames: {e}");
        }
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
