//! A frame's graph with every pass declared once: its pipeline, each binding by reflected name
//! with the resource bound to it, and its dispatch, trace or draw.
//!
//! ```text
//! graph.compute("display", &pipeline)          reflected layout of the pipeline
//!     .image("linear_image", linear)             name -> (set, binding, descriptor type, access):
//!                                                  storage image, readonly  -> StorageRead
//!     .image("display", picture)                   storage image, writeonly -> StorageWrite
//!     .push(&params)                             checked against the push-constant block's size
//!     .dispatch_2d(w, h)?                      -> one graph pass (its accesses) + one recorder
//! ```
//!
//! The graph access of a binding follows from its reflected descriptor type and its reflected
//! read/write use (GLSL `readonly`/`writeonly`), so the access and the binding cannot disagree.
//! A binding the shader lacks, a resource of the wrong kind, a binding bound twice or left
//! unbound, or push constants of the wrong size are errors when the pass is declared, naming the
//! pass, the shader and the binding; a pass with an error is not added. A static set (the
//! scene's) stands for graph resources too: the pass uses them as the pipeline's reflected
//! bindings in that set say.
//!
//! The shader-pass builder is shader_pass.rs. Transfers (fills, clears, copies, blits) are
//! declared once the same way, here. `custom` is the
//! one escape: a pass that records with something the graph does not know (egui's renderer)
//! declares its accesses by hand.

use super::access::{Access, PassKind};
use super::builder::Graph;
use super::pass_context::PassContext;
use super::resource::{AccelId, BufferId, ImageId, PassId, ResourceId};
use super::shader_pass::ShaderPass;
use crate::gpu::descriptors::BoundSet;
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::graphics_pipeline::GraphicsPipeline;
use crate::gpu::pipeline::{ComputePipeline, PipelineLayout};
use crate::gpu::rt_pipeline::RayTracingPipeline;

/// What a pass records, once the executor reaches it.
pub type Recorder<'a> = Box<dyn FnOnce(&mut PassContext<'_>) -> GpuResult<()> + 'a>;

/// The pipeline a shader pass runs.
#[derive(Clone, Copy)]
pub enum PassPipeline<'a> {
    Compute(&'a ComputePipeline),
    RayTracing(&'a RayTracingPipeline),
    Graphics(&'a GraphicsPipeline),
}

impl PassPipeline<'_> {
    pub fn layout(&self) -> &PipelineLayout {
        match self {
            PassPipeline::Compute(p) => &p.layout,
            PassPipeline::RayTracing(p) => &p.layout,
            PassPipeline::Graphics(p) => &p.layout,
        }
    }

    pub fn name(&self) -> &str {
        match self {
            PassPipeline::Compute(p) => &p.name,
            PassPipeline::RayTracing(p) => &p.name,
            PassPipeline::Graphics(p) => &p.name,
        }
    }

    pub(super) fn kind(&self) -> PassKind {
        match self {
            PassPipeline::Compute(_) => PassKind::Compute,
            PassPipeline::RayTracing(_) => PassKind::RayTracing,
            PassPipeline::Graphics(_) => PassKind::Graphics,
        }
    }
}

/// A descriptor set written outside the frame (the scene's set 0), and the graph resources its
/// bindings stand for: a pass that binds it reads the acceleration structure through its
/// acceleration-structure bindings and the buffers through its uniform and storage bindings.
#[derive(Clone, Copy, Debug)]
pub struct StaticSet {
    pub bound: BoundSet,
    pub accel: Option<AccelId>,
    pub buffers: Option<BufferId>,
}

/// A frame's graph and one recorder per pass, indexed by pass id.
#[derive(Default)]
pub struct FrameGraph<'a> {
    graph: Graph,
    recorders: Vec<Option<Recorder<'a>>>,
}

impl<'a> FrameGraph<'a> {
    pub fn new() -> FrameGraph<'a> {
        FrameGraph {
            graph: Graph::new(),
            recorders: Vec::new(),
        }
    }

    /// The graph being declared: resources are declared on it directly.
    pub fn graph(&mut self) -> &mut Graph {
        &mut self.graph
    }

    pub fn declared(&self) -> &Graph {
        &self.graph
    }

    /// The graph, for compiling, and the recorders, for executing its plan.
    pub fn into_parts(self) -> (Graph, Recorders<'a>) {
        (self.graph, Recorders(self.recorders))
    }

    pub(super) fn add(
        &mut self,
        name: &str,
        kind: PassKind,
        uses: &[(ResourceId, Access)],
        root: bool,
        record: Recorder<'a>,
    ) -> PassId {
        let mut pass = self.graph.pass(name, kind);
        for &(r, access) in uses {
            pass = pass.resource(r, access);
        }
        if root {
            pass = pass.root();
        }
        let id = pass.id();
        debug_assert_eq!(id.0 as usize, self.recorders.len());
        self.recorders.push(Some(record));
        id
    }

    pub fn compute(&mut self, name: &str, pipeline: &'a ComputePipeline) -> ShaderPass<'_, 'a> {
        ShaderPass::new(self, name, PassPipeline::Compute(pipeline))
    }

    pub fn ray_tracing(
        &mut self,
        name: &str,
        pipeline: &'a RayTracingPipeline,
    ) -> ShaderPass<'_, 'a> {
        ShaderPass::new(self, name, PassPipeline::RayTracing(pipeline))
    }

    pub fn raster(&mut self, name: &str, pipeline: &'a GraphicsPipeline) -> ShaderPass<'_, 'a> {
        ShaderPass::new(self, name, PassPipeline::Graphics(pipeline))
    }

    /// A shader pass of whichever kind `pipeline` is.
    pub fn shader(&mut self, name: &str, pipeline: PassPipeline<'a>) -> ShaderPass<'_, 'a> {
        ShaderPass::new(self, name, pipeline)
    }

    /// Fills buffer `id` with the 32-bit word `value`.
    pub fn fill_buffer(&mut self, name: &str, id: BufferId, value: u32) -> PassId {
        let record: Recorder<'a> = Box::new(move |pc| pc.fill_buffer(id, value));
        self.add(
            name,
            PassKind::Transfer,
            &[(id.0, Access::TransferDst)],
            false,
            record,
        )
    }

    /// Clears colour image `id` to `value`.
    pub fn clear_image(&mut self, name: &str, id: ImageId, value: [f32; 4]) -> PassId {
        let record: Recorder<'a> = Box::new(move |pc| pc.clear_color(id, value));
        self.add(
            name,
            PassKind::Transfer,
            &[(id.0, Access::TransferDst)],
            false,
            record,
        )
    }

    /// Copies each image into its buffer (tightly packed), in one pass.
    pub fn copy_images_to_buffers(&mut self, name: &str, copies: &[(ImageId, BufferId)]) -> PassId {
        let mut uses = Vec::with_capacity(copies.len() * 2);
        for &(image, buffer) in copies {
            uses.push((image.0, Access::TransferSrc));
            uses.push((buffer.0, Access::TransferDst));
        }
        let copies = copies.to_vec();
        let record: Recorder<'a> = Box::new(move |pc| {
            for (image, buffer) in copies {
                pc.copy_image_to_buffer(image, buffer)?;
            }
            Ok(())
        });
        self.add(name, PassKind::Transfer, &uses, false, record)
    }

    /// Clears `dst` to `background` and blits all of `src` into its rectangle `[x0, y0, x1, y1]`
    /// (the picture into the swapchain image).
    pub fn blit_into(
        &mut self,
        name: &str,
        src: ImageId,
        dst: ImageId,
        rect: [u32; 4],
        background: [f32; 4],
    ) -> PassId {
        let record: Recorder<'a> = Box::new(move |pc| pc.blit_into(src, dst, rect, background));
        let uses = [(src.0, Access::TransferSrc), (dst.0, Access::TransferDst)];
        self.add(name, PassKind::Transfer, &uses, false, record)
    }

    /// A pass that records with something the graph does not know (a UI renderer): its
    /// accesses are given by hand, and `record` may use only those resources.
    pub fn custom(
        &mut self,
        name: &str,
        kind: PassKind,
        uses: &[(ResourceId, Access)],
        record: impl FnOnce(&mut PassContext<'_>) -> GpuResult<()> + 'a,
    ) -> PassId {
        self.add(name, kind, uses, false, Box::new(record))
    }

    /// Keeps `pass` even if nothing reads what it writes.
    pub fn keep(&mut self, pass: PassId) {
        self.graph.set_root(pass);
    }
}

/// The recorders of a compiled frame graph, taken one by one as the executor reaches each live
/// pass (culled passes are never recorded).
pub struct Recorders<'a>(Vec<Option<Recorder<'a>>>);

impl Recorders<'_> {
    pub fn record(&mut self, pass: PassId, pc: &mut PassContext<'_>) -> GpuResult<()> {
        let record = self
            .0
            .get_mut(pass.0 as usize)
            .and_then(Option::take)
            .ok_or_else(|| {
                GpuError::Invalid(format!(
                    "pass '{}' has no recorder (or ran twice)",
                    pc.name()
                ))
            })?;
        record(pc)
    }
}
