//! One path-tracer frame (one submission) as render-graph passes:
//!
//! ```text
//! clear counters -> trace 0 -> accumulate 0 -> ... -> trace k -> accumulate k -> tonemap -> readback
//!                   (trace k+1 runs beside accumulate k: they share only the counters' chain)
//! ```
//!
//! Each trace writes its dispatch's sample sum and count into a transient image that only the
//! following accumulate reads, so the sample images of dispatches two apart share one physical
//! image, and the tonemapped image (alive only at the end of the frame) aliases their memory.
//! The accumulation is imported: it lives across frames, and the state each frame leaves it in
//! is the state the next one starts from. Readback copies the running mean and the tonemapped
//! bytes into this frame slot's host-visible buffers, read after the frame's fence.

use super::gpu_types::{PathTraceParams, PostParams};
use crate::gpu::alloc::Versioned;
use crate::gpu::descriptors::BoundSet;
use crate::gpu::error::GpuResult;
use crate::gpu::pipeline::ComputePipeline;
use crate::gpu::rt_pipeline::RayTracingPipeline;
use crate::gpu::uniforms::{DynamicUniforms, UniformBinding};
use crate::graph::{
    AccelId, Access, Bind, BufferId, FinalState, Graph, ImageDesc, ImageId, ImportedBuffer,
    ImportedImage, PassContext, PassKind, ResourceState, Sync,
};
use ash::vk;

/// The format of the running mean (rgb mean, a samples) and of each dispatch's samples.
pub const ACCUMULATION_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// The display-ready image: sRGB-encoded values in a UNORM image (the shader encodes).
pub const TONEMAPPED_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// Where the frame's imported resources stand when it begins.
#[derive(Clone, Debug)]
pub struct FrameInputs {
    pub width: u32,
    pub height: u32,
    /// Compute (ray query) or RayTracing (the pipeline backend): the trace passes' stages.
    pub trace_kind: PassKind,
    /// One entry per trace dispatch.
    pub dispatches: Vec<PathTraceParams>,
    /// Clear the accumulation first (after a reset).
    pub clear: bool,
    pub accumulation: ResourceState,
    pub scene: ResourceState,
    pub tlas: ResourceState,
}

#[derive(Clone, Copy, Debug)]
pub struct FrameIds {
    pub tlas: AccelId,
    /// All scene buffers and textures, tracked as one read-only resource.
    pub scene: BufferId,
    pub stats: BufferId,
    pub accumulation: ImageId,
    pub tonemapped: ImageId,
    pub linear: BufferId,
    pub png: BufferId,
}

/// What each pass records.
#[derive(Clone, Copy, Debug)]
pub enum Job {
    ClearCounters,
    ClearAccumulation,
    Trace {
        params: PathTraceParams,
        samples: ImageId,
    },
    Accumulate {
        samples: ImageId,
    },
    Tonemap,
    Readback,
}

pub struct FrameGraph {
    pub graph: Graph,
    pub ids: FrameIds,
    /// Indexed by pass id.
    pub jobs: Vec<Job>,
}

/// A host-read buffer of this frame slot: idle when the frame begins (its last frame's fence
/// was waited for and the host read it), made visible to the host when the frame ends.
fn host_buffer(size: u64) -> ImportedBuffer {
    ImportedBuffer {
        size,
        initial: ResourceState::idle(vk::ImageLayout::UNDEFINED),
        final_state: Some(FinalState {
            layout: vk::ImageLayout::UNDEFINED,
            sync: Sync::new(vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
        }),
    }
}

pub fn declare(input: &FrameInputs) -> FrameGraph {
    let (w, h) = (input.width, input.height);
    let pixels = w as u64 * h as u64;
    let mut g = Graph::new();
    let tlas = g.import_accel(
        "tlas",
        ImportedBuffer {
            size: 0,
            initial: input.tlas.clone(),
            final_state: None,
        },
    );
    let scene = g.import_buffer(
        "scene buffers",
        ImportedBuffer {
            size: 0,
            initial: input.scene.clone(),
            final_state: None,
        },
    );
    let stats = g.import_buffer("counters", host_buffer(12));
    let accumulation = g.import_image(
        "accumulation",
        ImportedImage {
            desc: ImageDesc::new_2d(w, h, ACCUMULATION_FORMAT),
            initial: input.accumulation.clone(),
            final_state: None,
        },
    );
    let tonemapped = g.transient_image("tonemapped", ImageDesc::new_2d(w, h, TONEMAPPED_FORMAT));
    let linear = g.import_buffer("linear readback", host_buffer(pixels * 16));
    let png = g.import_buffer("png readback", host_buffer(pixels * 4));

    let mut jobs = Vec::new();
    g.pass("clear counters", PassKind::Transfer)
        .buffer(stats, Access::TransferDst);
    jobs.push(Job::ClearCounters);
    if input.clear {
        g.pass("clear accumulation", PassKind::Transfer)
            .image(accumulation, Access::TransferDst);
        jobs.push(Job::ClearAccumulation);
    }
    for (k, params) in input.dispatches.iter().enumerate() {
        let samples = g.transient_image(
            &format!("samples {k}"),
            ImageDesc::new_2d(w, h, ACCUMULATION_FORMAT),
        );
        g.pass(&format!("trace {k}"), input.trace_kind)
            .accel(tlas, Access::AccelerationStructureRead)
            .buffer(scene, Access::StorageRead)
            .buffer(scene, Access::UniformRead)
            .buffer(stats, Access::StorageReadWrite)
            .image(samples, Access::StorageWrite);
        jobs.push(Job::Trace {
            params: *params,
            samples,
        });
        g.pass(&format!("accumulate {k}"), PassKind::Compute)
            .image(samples, Access::StorageRead)
            .image(accumulation, Access::StorageReadWrite);
        jobs.push(Job::Accumulate { samples });
    }
    g.pass("tonemap", PassKind::Compute)
        .image(accumulation, Access::StorageRead)
        .image(tonemapped, Access::StorageWrite);
    jobs.push(Job::Tonemap);
    g.pass("readback", PassKind::Transfer)
        .image(accumulation, Access::TransferSrc)
        .image(tonemapped, Access::TransferSrc)
        .buffer(linear, Access::TransferDst)
        .buffer(png, Access::TransferDst);
    jobs.push(Job::Readback);
    FrameGraph {
        graph: g,
        ids: FrameIds {
            tlas,
            scene,
            stats,
            accumulation,
            tonemapped,
            linear,
            png,
        },
        jobs,
    }
}

/// The pipeline that traces: the same integrator either way.
#[derive(Clone, Copy)]
pub enum TracePipeline<'a> {
    Query(&'a ComputePipeline),
    Pipeline(&'a RayTracingPipeline),
}

/// What the passes record with.
pub struct Recording<'a> {
    pub trace: TracePipeline<'a>,
    pub accumulate: &'a ComputePipeline,
    pub tonemap: &'a ComputePipeline,
    pub scene_set: BoundSet,
    pub camera: UniformBinding,
    pub uniforms: &'a mut DynamicUniforms,
    pub post: &'a Versioned<PostParams>,
    pub ids: FrameIds,
    pub width: u32,
    pub height: u32,
}

impl Recording<'_> {
    pub fn record(&mut self, job: Job, pc: &mut PassContext<'_>) -> GpuResult<()> {
        let ids = self.ids;
        let (w, h) = (self.width, self.height);
        match job {
            Job::ClearCounters => pc.fill_buffer(ids.stats, 0)?,
            Job::ClearAccumulation => pc.clear_color(ids.accumulation, [0.0; 4])?,
            Job::Trace { params, samples } => {
                let named = [
                    ("camera", Bind::Uniform(self.camera)),
                    ("samples", Bind::Image(samples)),
                    ("stats", Bind::Buffer(ids.stats)),
                ];
                match self.trace {
                    TracePipeline::Query(p) => {
                        pc.bind_compute(p, &[self.scene_set], &named)?;
                        pc.push_constants(p, &params);
                        let (gx, gy) = p.groups_for(w, h);
                        pc.dispatch(gx, gy, 1);
                    }
                    TracePipeline::Pipeline(p) => {
                        pc.bind_ray_tracing(p, &[self.scene_set], &named)?;
                        pc.push_constants_to(&p.layout, &params);
                        pc.trace_rays(p, w, h);
                    }
                }
            }
            Job::Accumulate { samples } => {
                let post = self.uniforms.push(self.post)?;
                pc.bind_compute(
                    self.accumulate,
                    &[],
                    &[
                        ("post", Bind::Uniform(post)),
                        ("samples", Bind::Image(samples)),
                        ("accumulation", Bind::Image(ids.accumulation)),
                    ],
                )?;
                let (gx, gy) = self.accumulate.groups_for(w, h);
                pc.dispatch(gx, gy, 1);
            }
            Job::Tonemap => {
                let post = self.uniforms.push(self.post)?;
                pc.bind_compute(
                    self.tonemap,
                    &[],
                    &[
                        ("post", Bind::Uniform(post)),
                        ("accumulation", Bind::Image(ids.accumulation)),
                        ("tonemapped", Bind::Image(ids.tonemapped)),
                    ],
                )?;
                let (gx, gy) = self.tonemap.groups_for(w, h);
                pc.dispatch(gx, gy, 1);
            }
            Job::Readback => {
                pc.copy_image_to_buffer(ids.accumulation, ids.linear)?;
                pc.copy_image_to_buffer(ids.tonemapped, ids.png)?;
            }
        }
        Ok(())
    }
}
