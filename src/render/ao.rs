//! Ray-traced ambient occlusion on the render graph. Each frame is one submission of passes:
//!
//! ```text
//! [clear accumulation] -> gbuffer (raster: depth, normal, velocity) -> ao trace -> [readback]
//! ```
//!
//! The G-buffer is rasterized with a sub-pixel jitter that changes every frame, and the trace
//! pass rebuilds each pixel's surface point from depth along the same jittered camera ray, so
//! with a still camera the running mean converges to the pixel's box-filtered AO. The
//! accumulation (r = g = b = mean AO, a = frames) lives across frames; depth, normal and
//! velocity are transient. Filters (temporal, spatial, A-Trous), half resolution and
//! interleaving are not here yet: see docs/ao-status.md.

use super::gpu_types::CameraConstants;
use super::pathtracer::camera_constants;
use super::scene_gpu::SceneGpu;
use crate::gpu::alloc::Versioned;
use crate::gpu::descriptors::{DynamicDescriptors, StaticDescriptors};
use crate::gpu::frames::{Frames, DEFAULT_FRAMES_IN_FLIGHT};
use crate::gpu::graphics_pipeline::{GraphicsDesc, GraphicsPipeline, VertexAttribute};
use crate::gpu::memory::{color_range, Buffer, Image, Location};
use crate::gpu::pipeline::ComputePipeline;
use crate::gpu::sampler::{Sampler, SamplerDesc};
use crate::gpu::uniforms::{DynamicUniforms, StaticUniform, StaticUniforms};
use crate::gpu::{Context, GpuError, GpuResult, RayTracingPath};
use crate::graph::{
    AccelId, Access, Bind, BufferId, Executor, FinalState, Graph, ImageDesc, ImageId,
    ImportedBuffer, ImportedImage, Imports, PassContext, PassKind, ResourceState, Sync,
};
use crate::scene::{Camera, Projection};
use crate::shaders;
pub use crate::shaders::blocks::{AoView, DrawConstants};
use ash::vk;
use std::sync::Arc;

pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
pub const NORMAL_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
pub const VELOCITY_FORMAT: vk::Format = vk::Format::R16G16_SNORM;
pub const ACCUMULATION_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// Near plane of the reversed infinite projection (depth = near / view distance).
pub const NEAR_PLANE: f32 = 1e-3;

#[derive(Clone, Debug)]
pub struct AoSettings {
    pub width: u32,
    pub height: u32,
    /// AO ray length in metres; `None` is unlimited (a miss is unoccluded).
    pub radius: Option<f32>,
    /// Rays per pixel per frame.
    pub rays: u32,
    pub seed: u32,
}

impl Default for AoSettings {
    fn default() -> Self {
        Self {
            width: 512,
            height: 512,
            radius: None,
            rays: 1,
            seed: 0,
        }
    }
}

/// The sub-pixel position of frame `k`'s G-buffer sample: the (2, 3) Halton sequence, so any
/// run of frames covers the pixel evenly and the mean is box-filtered.
pub fn jitter(k: u32) -> [f32; 2] {
    fn radical_inverse(mut i: u32, base: u32) -> f32 {
        let (mut f, mut r) = (1.0f64, 0.0f64);
        while i > 0 {
            f /= base as f64;
            r += f * (i % base) as f64;
            i /= base;
        }
        r as f32
    }
    [radical_inverse(k + 1, 2), radical_inverse(k + 1, 3)]
}

#[derive(Clone, Copy)]
struct Ids {
    tlas: AccelId,
    scene: BufferId,
    vertices: BufferId,
    indices: BufferId,
    accumulation: ImageId,
    depth: ImageId,
    normal: ImageId,
    velocity: ImageId,
    readback: BufferId,
}

#[derive(Clone, Copy)]
enum Job {
    Clear,
    GBuffer,
    Trace,
    Readback,
}

pub struct AoRenderer {
    scene: Arc<SceneGpu>,
    gbuffer: GraphicsPipeline,
    trace: ComputePipeline,
    scene_set: StaticDescriptors,
    sampler: Sampler,
    frames: Frames,
    executor: Executor,
    descriptors: DynamicDescriptors,
    uniforms: DynamicUniforms,
    statics: StaticUniforms,
    camera: StaticUniform,
    camera_transform: glam::Mat4,
    view: Versioned<AoView>,
    accumulation: Image,
    readback: Buffer,
    accumulation_state: ResourceState,
    scene_state: ResourceState,
    tlas_state: ResourceState,
    clear_pending: bool,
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
        let (w, h) = (settings.width, settings.height);
        if w == 0 || h == 0 || settings.rays == 0 {
            return Err(GpuError::Invalid(format!(
                "AO render size {w}x{h} with {} rays a pixel",
                settings.rays
            )));
        }
        if !ctx.caps.supports(RayTracingPath::RayQuery) {
            return Err(GpuError::Unsupported(format!(
                "{}: AO traces with ray queries ({})",
                ctx.report.name,
                ctx.caps.describe()
            )));
        }
        if !matches!(camera.projection, Projection::Perspective { .. }) {
            return Err(GpuError::Unsupported(
                "AO renders perspective cameras only (so far)".into(),
            ));
        }
        let attributes = [
            VertexAttribute {
                location: 0,
                format: vk::Format::R32G32B32A32_SFLOAT,
                offset: 0,
            },
            VertexAttribute {
                location: 1,
                format: vk::Format::R32G32B32A32_SFLOAT,
                offset: 16,
            },
        ];
        let gbuffer = GraphicsPipeline::new(
            ctx,
            shaders::AO_GBUFFER_VERT.spirv,
            shaders::AO_GBUFFER_FRAG.spirv,
            &shaders::AO_GBUFFER_PIPELINE,
            &GraphicsDesc {
                vertex_stride: std::mem::size_of::<super::gpu_types::GpuVertex>() as u32,
                attributes: &attributes,
                color_formats: &[NORMAL_FORMAT, VELOCITY_FORMAT],
                depth_format: Some(DEPTH_FORMAT),
                depth_compare: vk::CompareOp::GREATER,
                // Both sides are surfaces to AO (the normal is turned to face the camera).
                cull: vk::CullModeFlags::NONE,
                front_face: vk::FrontFace::COUNTER_CLOCKWISE,
            },
            "ao/gbuffer",
        )?;
        let t = &shaders::AO_TRACE_COMP;
        let trace = ComputePipeline::new(ctx, t.spirv, &t.layout, t.path)?;

        let mut scene_set = StaticDescriptors::new(ctx, &trace.layout, 0, "ao scene set")?;
        let all = scene.set0_descriptors();
        // The shader uses the TLAS and the frame constants; the optimizer drops the rest of
        // scene.glsl's bindings, but write whatever the layout kept.
        let present: Vec<_> = all
            .into_iter()
            .filter(|(n, _)| trace.layout.reflected.binding_by_name(n).is_some())
            .collect();
        scene_set.write(&present)?;
        if trace.layout.reflected.binding_by_name("textures").is_some()
            && !scene.textures.descriptors.is_empty()
        {
            scene_set.push_group(&scene.textures.descriptors, None)?;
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
        let frames = Frames::new(ctx, DEFAULT_FRAMES_IN_FLIGHT, "ao")?;
        let mut statics = StaticUniforms::new(ctx, 4096);
        let camera_uniform = statics.allocate(&camera_constants(camera, w, h), "ao camera")?;
        let accumulation = Image::new_2d(
            ctx,
            w,
            h,
            ACCUMULATION_FORMAT,
            vk::ImageUsageFlags::STORAGE
                | vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::TRANSFER_DST,
            "ao accumulation",
        )?;
        let readback = Buffer::new(
            ctx,
            w as u64 * h as u64 * 16,
            vk::BufferUsageFlags::TRANSFER_DST,
            Location::Readback,
            "ao readback",
        )?;
        let uploaded = ResourceState::written(
            vk::ImageLayout::UNDEFINED,
            Sync::new(
                vk::PipelineStageFlags2::ALL_COMMANDS,
                vk::AccessFlags2::MEMORY_WRITE,
            ),
        );
        Ok(AoRenderer {
            scene,
            gbuffer,
            trace,
            scene_set,
            sampler,
            frames,
            executor: Executor::new(ctx),
            descriptors: DynamicDescriptors::new(ctx, DEFAULT_FRAMES_IN_FLIGHT, 64),
            uniforms: DynamicUniforms::new(ctx, 4096),
            statics,
            camera: camera_uniform,
            camera_transform: camera.transform,
            view: Versioned::new(1, bytemuck::Zeroable::zeroed()),
            accumulation,
            readback,
            accumulation_state: ResourceState::idle(vk::ImageLayout::UNDEFINED),
            scene_state: uploaded.clone(),
            tlas_state: uploaded,
            clear_pending: true,
            frames_done: 0,
            settings,
        })
    }

    pub fn settings(&self) -> &AoSettings {
        &self.settings
    }

    /// Frames accumulated so far (the `--spp` of an AO render).
    pub fn frames_done(&self) -> u32 {
        self.frames_done
    }

    /// Accumulates `frames` more frames of a still camera.
    pub fn render(&mut self, frames: u32, mut progress: impl FnMut(u32)) -> GpuResult<()> {
        for k in 0..frames {
            self.submit(k + 1 == frames)?;
            progress(k + 1);
        }
        self.frames.wait_all()
    }

    fn declare(&self, readback: bool) -> (Graph, Ids, Vec<Job>) {
        let (w, h) = (self.settings.width, self.settings.height);
        let mut g = Graph::new();
        let imported = |initial: &ResourceState| ImportedBuffer {
            size: 0,
            initial: initial.clone(),
            final_state: None,
        };
        let tlas = g.import_accel("tlas", imported(&self.tlas_state));
        let scene = g.import_buffer("scene buffers", imported(&self.scene_state));
        let vertices = g.import_buffer("scene vertices", imported(&self.scene_state));
        let indices = g.import_buffer("scene indices", imported(&self.scene_state));
        let accumulation = g.import_image(
            "ao accumulation",
            ImportedImage {
                desc: ImageDesc::new_2d(w, h, ACCUMULATION_FORMAT),
                initial: self.accumulation_state.clone(),
                final_state: None,
            },
        );
        let depth = g.transient_image("depth", ImageDesc::new_2d(w, h, DEPTH_FORMAT));
        let normal = g.transient_image("normal", ImageDesc::new_2d(w, h, NORMAL_FORMAT));
        let velocity = g.transient_image("velocity", ImageDesc::new_2d(w, h, VELOCITY_FORMAT));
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
        if self.clear_pending {
            g.pass("clear ao accumulation", PassKind::Transfer)
                .image(accumulation, Access::TransferDst);
            jobs.push(Job::Clear);
        }
        g.pass("gbuffer", PassKind::Graphics)
            .buffer(vertices, Access::VertexInput)
            .buffer(indices, Access::VertexInput)
            .image(depth, Access::DepthAttachmentClear)
            .image(normal, Access::ColorAttachmentClear)
            .image(velocity, Access::ColorAttachmentClear);
        jobs.push(Job::GBuffer);
        g.pass("ao trace", PassKind::Compute)
            .accel(tlas, Access::AccelerationStructureRead)
            .buffer(scene, Access::UniformRead)
            .image(depth, Access::SampledRead)
            .image(normal, Access::SampledRead)
            .image(accumulation, Access::StorageReadWrite);
        jobs.push(Job::Trace);
        if readback {
            g.pass("ao readback", PassKind::Transfer)
                .image(accumulation, Access::TransferSrc)
                .buffer(readback_buffer, Access::TransferDst);
            jobs.push(Job::Readback);
        }
        let ids = Ids {
            tlas,
            scene,
            vertices,
            indices,
            accumulation,
            depth,
            normal,
            velocity,
            readback: readback_buffer,
        };
        (g, ids, jobs)
    }

    fn submit(&mut self, readback: bool) -> GpuResult<()> {
        let (graph, ids, jobs) = self.declare(readback);
        let plan = self
            .executor
            .compile(&graph)
            .map_err(|e| GpuError::Invalid(format!("AO graph: {e}")))?;
        let k = self.frames_done;
        let camera = self.camera_transform.to_cols_array_2d();
        self.view.set(AoView {
            prev_world_from_camera: camera,
            jitter: jitter(k),
            near_plane: NEAR_PLANE,
            ao_radius: self.settings.radius.unwrap_or(0.0),
            frame_index: k,
            ao_rays: self.settings.rays,
            ao_seed: self.settings.seed,
            ..bytemuck::Zeroable::zeroed()
        });
        let start = self.frames.begin()?;
        self.descriptors.begin_frame(start.frame, start.completed)?;
        self.uniforms.begin_frame(start.frame, start.completed);
        if let Some(c) = start.completed {
            self.statics.retire(c);
            self.scene_set.retire(c);
        }
        let recorded = self.record(&plan, ids, &jobs, start);
        self.frames.submit()?;
        recorded?;
        let exit = |r: crate::graph::ResourceId| plan.exit_state(r).cloned().unwrap_or_default();
        self.accumulation_state = exit(ids.accumulation.0);
        self.scene_state = exit(ids.scene.0);
        self.tlas_state = exit(ids.tlas.0);
        self.clear_pending = false;
        self.frames_done += 1;
        Ok(())
    }

    fn record(
        &mut self,
        plan: &crate::graph::Plan,
        ids: Ids,
        jobs: &[Job],
        start: crate::gpu::frames::FrameStart,
    ) -> GpuResult<()> {
        self.statics.flush(start.cmd, &mut self.frames)?;
        let camera = self
            .statics
            .binding(self.camera)
            .ok_or_else(|| GpuError::Invalid("AO camera constants were freed".into()))?;
        let view = self.uniforms.push(&self.view)?;
        let mut imports = Imports::default();
        imports
            .accel(ids.tlas, &self.scene.tlas)
            .logical(ids.scene.0)
            .buffer(ids.vertices, &self.scene.vertices)
            .buffer(ids.indices, &self.scene.indices)
            .image(ids.accumulation, &self.accumulation)
            .buffer(ids.readback, &self.readback);
        let scene_set = self.scene_set.bind(start.frame);
        let (w, h) = (self.settings.width, self.settings.height);
        let (gbuffer, trace, scene, sampler) =
            (&self.gbuffer, &self.trace, &self.scene, self.sampler.raw);
        self.executor.execute(
            plan,
            start.cmd,
            start.frame,
            &imports,
            &mut self.descriptors,
            &mut self.frames,
            |pass, pc: &mut PassContext<'_>| match jobs[pass.0 as usize] {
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
                    Ok(())
                }
                Job::GBuffer => {
                    pc.begin_rendering(
                        &[(ids.normal, [0.0; 4]), (ids.velocity, [0.0; 4])],
                        Some((ids.depth, 0.0)),
                        vk::Extent2D {
                            width: w,
                            height: h,
                        },
                    )?;
                    pc.bind_graphics(
                        gbuffer,
                        &[],
                        &[
                            ("camera", Bind::Uniform(camera)),
                            ("ao_view", Bind::Uniform(view)),
                        ],
                    )?;
                    pc.bind_vertex_index(ids.vertices, ids.indices)?;
                    for d in &scene.draws {
                        pc.push_constants_to(
                            &gbuffer.layout,
                            &DrawConstants {
                                world_from_object: d.world_from_object.to_cols_array_2d(),
                            },
                        );
                        pc.draw_indexed(d.index_count, d.first_index, d.vertex_offset as i32);
                    }
                    pc.end_rendering();
                    Ok(())
                }
                Job::Trace => {
                    pc.bind_compute(
                        trace,
                        &[scene_set],
                        &[
                            ("camera", Bind::Uniform(camera)),
                            ("ao_view", Bind::Uniform(view)),
                            ("depth", Bind::Sampled(ids.depth, sampler)),
                            ("normals", Bind::Sampled(ids.normal, sampler)),
                            ("accumulation", Bind::Image(ids.accumulation)),
                        ],
                    )?;
                    let (gx, gy) = trace.groups_for(w, h);
                    pc.dispatch(gx, gy, 1);
                    Ok(())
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
                        pc.image(ids.accumulation)?,
                        pc.layout(ids.accumulation)?,
                        pc.buffer(ids.readback)?,
                    );
                    // SAFETY: the image is in TRANSFER_SRC and the buffer holds it.
                    unsafe {
                        pc.device()
                            .cmd_copy_image_to_buffer(pc.cmd, raw, layout, dst, &region)
                    };
                    Ok(())
                }
            },
        )?;
        Ok(())
    }

    /// The accumulated AO as linear RGBA (r = g = b = AO, alpha 1), rows top to bottom, as of
    /// the last `render` call.
    pub fn read_image(&mut self) -> GpuResult<Vec<f32>> {
        self.frames.wait_all()?;
        let n = (self.settings.width * self.settings.height * 4) as usize;
        let mut rgba: Vec<f32> = self.readback.read(0, n)?;
        for px in rgba.chunks_exact_mut(4) {
            px[3] = 1.0;
        }
        Ok(rgba)
    }
}

impl Drop for AoRenderer {
    fn drop(&mut self) {
        if let Err(e) = self.frames.wait_all() {
            log::error!("waiting for the AO renderer's frames: {e}");
        }
    }
}

/// Camera constants the AO passes see (the path tracer's).
pub fn ao_camera(camera: &Camera, width: u32, height: u32) -> CameraConstants {
    camera_constants(camera, width, height)
}

#[cfg(test)]
mod tests {
    use super::jitter;

    #[test]
    fn jitter_is_inside_the_pixel_and_stratified() {
        let n = 64;
        let mut cells = [0u32; 16];
        for k in 0..n {
            let [x, y] = jitter(k);
            assert!(
                (0.0..1.0).contains(&x) && (0.0..1.0).contains(&y),
                "{k}: {x} {y}"
            );
            cells[(x * 4.0) as usize * 4 + (y * 4.0) as usize] += 1;
        }
        // Halton (2, 3): 64 points put 4 in each of 4 x 4 cells, give or take one.
        assert!(cells.iter().all(|&c| (3..=5).contains(&c)), "{cells:?}");
    }
}
