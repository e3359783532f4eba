//! A shader pass being declared on the frame graph (frame_graph.rs): each binding by reflected
//! name, checked against the pipeline's layout as it is given, with the graph access derived
//! from the reflected descriptor type and read/write use; the first mismatch is kept and
//! returned by the call that ends the pass (`dispatch`, `trace_rays`, `draw`), which then adds
//! nothing. The pass's one recorder binds the same list and records the work.

use super::access::Access;
use super::frame_graph::{FrameGraph, PassPipeline, Recorder, StaticSet};
use super::pass_context::{Bind, PassContext};
use super::resource::{AccelId, BufferId, ImageId, PassId, ResourceId};
use crate::gpu::descriptors::BoundSet;
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::uniforms::UniformBinding;
use ash::vk;
use shader_reflect::{Access as ShaderAccess, DescriptorKind};

/// A raster pass's draws: recorded inside its rendering, after its pipeline and sets are bound;
/// per-draw push constants go through the layout it is given.
pub type Draws<'a> = Box<dyn FnOnce(&mut PassContext<'_>, &PipelineLayout) -> GpuResult<()> + 'a>;

/// A colour attachment of a raster pass: cleared to `clear`, or loaded when `clear` is None.
#[derive(Clone, Copy, Debug)]
pub struct Attachment {
    pub image: ImageId,
    pub clear: Option<[f32; 4]>,
}

enum Work<'a> {
    Dispatch([u32; 3]),
    Trace(u32, u32),
    Draw {
        colors: Vec<Attachment>,
        depth: Option<(ImageId, Option<f32>)>,
        extent: vk::Extent2D,
        vertex_input: Option<(BufferId, BufferId)>,
        draw: Draws<'a>,
    },
}

/// A shader pass being declared. Bindings are checked against the pipeline's reflected layout
/// as they are given; the first error is kept and returned by the call that ends the pass
/// (`dispatch`, `trace_rays`, `draw`), which then adds nothing.
pub struct ShaderPass<'f, 'a> {
    frame: &'f mut FrameGraph<'a>,
    name: String,
    pipeline: PassPipeline<'a>,
    statics: Vec<BoundSet>,
    binds: Vec<(String, Bind)>,
    uses: Vec<(ResourceId, Access)>,
    push: Option<Vec<u8>>,
    attachments: Vec<(ResourceId, Access)>,
    colors: Vec<Attachment>,
    depth: Option<(ImageId, Option<f32>)>,
    vertex_input: Option<(BufferId, BufferId)>,
    error: Option<String>,
}

impl<'f, 'a> ShaderPass<'f, 'a> {
    pub(super) fn new(
        frame: &'f mut FrameGraph<'a>,
        name: &str,
        pipeline: PassPipeline<'a>,
    ) -> Self {
        ShaderPass {
            frame,
            name: name.into(),
            pipeline,
            statics: Vec::new(),
            binds: Vec::new(),
            uses: Vec::new(),
            push: None,
            attachments: Vec::new(),
            colors: Vec::new(),
            depth: None,
            vertex_input: None,
            error: None,
        }
    }

    fn what(&self) -> String {
        format!("pass '{}' ({})", self.name, self.pipeline.name())
    }

    fn fail(&mut self, message: String) {
        if self.error.is_none() {
            self.error = Some(format!("{}: {message}", self.what()));
        }
    }

    /// The reflected binding `name`, if the shader has it and it is not in a static set.
    fn binding(&mut self, name: &str) -> Option<(DescriptorKind, ShaderAccess)> {
        let layout = &self.pipeline.layout().reflected;
        let Some(b) = layout.binding_by_name(name) else {
            let known: Vec<&str> = layout.bindings.iter().map(|b| &*b.name).collect();
            let message = format!(
                "the shader has no binding named '{name}' (it has: {})",
                known.join(", ")
            );
            self.fail(message);
            return None;
        };
        let (set, kind, access) = (b.set, b.kind, b.access);
        if self.statics.iter().any(|s| s.set == set) {
            self.fail(format!(
                "binding '{name}' is in set {set}, which a static set already fills"
            ));
            return None;
        }
        if self.binds.iter().any(|(n, _)| n == name) {
            self.fail(format!("binding '{name}' is bound twice"));
            return None;
        }
        Some((kind, access))
    }

    fn bind(mut self, name: &str, bind: Bind, resource: Option<(ResourceId, Access)>) -> Self {
        self.binds.push((name.into(), bind));
        if let Some(u) = resource {
            self.uses.push(u);
        }
        self
    }

    fn wrong(mut self, name: &str, kind: DescriptorKind, given: &str) -> Self {
        self.fail(format!(
            "binding '{name}' is a {} in the shader, not {given}",
            kind.name().replace('_', " ")
        ));
        self
    }

    /// A storage image; the access follows the shader's `readonly`/`writeonly`.
    pub fn image(mut self, name: &str, id: ImageId) -> Self {
        match self.binding(name) {
            Some((DescriptorKind::StorageImage, access)) => {
                let access = storage_access(access);
                self.bind(name, Bind::Image(id), Some((id.0, access)))
            }
            Some((kind, _)) => self.wrong(name, kind, "a storage image"),
            None => self,
        }
    }

    /// A combined image sampler (or sampled image): a sampled read.
    pub fn sampled(mut self, name: &str, id: ImageId, sampler: vk::Sampler) -> Self {
        match self.binding(name) {
            Some((DescriptorKind::CombinedImageSampler, _)) => self.bind(
                name,
                Bind::Sampled(id, sampler),
                Some((id.0, Access::SampledRead)),
            ),
            Some((kind, _)) => self.wrong(name, kind, "a sampled image"),
            None => self,
        }
    }

    /// A storage buffer (access from the shader) or a uniform buffer that is a graph resource.
    pub fn buffer(mut self, name: &str, id: BufferId) -> Self {
        match self.binding(name) {
            Some((DescriptorKind::StorageBuffer, access)) => {
                let access = storage_access(access);
                self.bind(name, Bind::Buffer(id), Some((id.0, access)))
            }
            Some((DescriptorKind::UniformBuffer, _)) => {
                self.bind(name, Bind::Buffer(id), Some((id.0, Access::UniformRead)))
            }
            Some((kind, _)) => self.wrong(name, kind, "a buffer"),
            None => self,
        }
    }

    pub fn accel(mut self, name: &str, id: AccelId) -> Self {
        match self.binding(name) {
            Some((DescriptorKind::AccelerationStructure, _)) => self.bind(
                name,
                Bind::Accel(id),
                Some((id.0, Access::AccelerationStructureRead)),
            ),
            Some((kind, _)) => self.wrong(name, kind, "an acceleration structure"),
            None => self,
        }
    }

    /// Uniform data from a uniform ring or pool: memory the frame runtime keeps alive, not a
    /// graph resource.
    pub fn uniform(mut self, name: &str, binding: UniformBinding) -> Self {
        match self.binding(name) {
            Some((DescriptorKind::UniformBuffer, _)) => {
                self.bind(name, Bind::Uniform(binding), None)
            }
            Some((kind, _)) => self.wrong(name, kind, "a uniform buffer"),
            None => self,
        }
    }

    /// Binds a set written outside the frame whole, using the resources it stands for as the
    /// pipeline's reflected bindings in that set say.
    pub fn static_set(mut self, set: StaticSet) -> Self {
        let n = set.bound.set;
        if self.statics.iter().any(|s| s.set == n)
            || self.binds.iter().any(|(b, _)| {
                self.pipeline
                    .layout()
                    .reflected
                    .binding_by_name(b)
                    .is_some_and(|r| r.set == n)
            })
        {
            self.fail(format!("set {n} is bound twice"));
            return self;
        }
        let reflected: Vec<(String, DescriptorKind, ShaderAccess)> = self
            .pipeline
            .layout()
            .reflected
            .bindings
            .iter()
            .filter(|b| b.set == n)
            .map(|b| (b.name.to_string(), b.kind, b.access))
            .collect();
        if reflected.is_empty() {
            self.fail(format!(
                "the shader uses nothing of set {n}, so it binds no static set there"
            ));
            return self;
        }
        for (name, kind, access) in reflected {
            let used = match kind {
                DescriptorKind::AccelerationStructure => {
                    set.accel.map(|a| (a.0, Access::AccelerationStructureRead))
                }
                DescriptorKind::UniformBuffer => set.buffers.map(|b| (b.0, Access::UniformRead)),
                DescriptorKind::StorageBuffer => set.buffers.map(|b| (b.0, storage_access(access))),
                // Sampled images of a static set are uploaded and waited for before any frame.
                DescriptorKind::CombinedImageSampler | DescriptorKind::SampledImage => continue,
                _ => None,
            };
            match used {
                Some(u) => self.uses.push(u),
                None => {
                    self.fail(format!(
                        "binding '{name}' of static set {n} ({}) stands for no graph resource",
                        kind.name().replace('_', " ")
                    ));
                    return self;
                }
            }
        }
        self.statics.push(set.bound);
        self
    }

    /// Push constants: `value` must have the reflected block's size.
    pub fn push<T: bytemuck::Pod>(mut self, value: &T) -> Self {
        let want = self.pipeline.layout().push_constant_size as usize;
        let size = std::mem::size_of::<T>();
        if want == 0 {
            self.fail("the shader has no push constants".into());
        } else if size != want {
            self.fail(format!(
                "push constants of {size} bytes; the shader's block has {want}"
            ));
        } else {
            self.push = Some(bytemuck::bytes_of(value).to_vec());
        }
        self
    }

    /// Checks that every binding outside the static sets is bound and push constants are given.
    fn complete(&mut self) {
        let layout = &self.pipeline.layout().reflected;
        let missing: Vec<String> = layout
            .bindings
            .iter()
            .filter(|b| !self.statics.iter().any(|s| s.set == b.set))
            .filter(|b| !self.binds.iter().any(|(n, _)| n == &*b.name))
            .map(|b| format!("'{}' (set {}, binding {})", b.name, b.set, b.binding))
            .collect();
        if !missing.is_empty() {
            self.fail(format!("left unbound: {}", missing.join(", ")));
        }
        // A raster pass may set push constants per draw instead (its draw function gets the
        // layout); compute and ray-tracing passes give theirs once.
        let per_draw = matches!(self.pipeline, PassPipeline::Graphics(_));
        if self.pipeline.layout().push_constant_size > 0 && self.push.is_none() && !per_draw {
            self.fail("the shader's push constants are not given".into());
        }
    }

    fn finish(mut self, work: Work<'a>) -> GpuResult<PassId> {
        self.complete();
        if let Some(e) = self.error {
            return Err(GpuError::Invalid(e));
        }
        let ShaderPass {
            frame,
            name,
            pipeline,
            statics,
            binds,
            mut uses,
            push,
            attachments,
            ..
        } = self;
        uses.extend(attachments);
        let kind = pipeline.kind();
        let record: Recorder<'a> = Box::new(move |pc: &mut PassContext<'_>| {
            let named: Vec<(&str, Bind)> = binds.iter().map(|(n, b)| (n.as_str(), *b)).collect();
            let layout = pipeline.layout();
            let push = |pc: &PassContext<'_>| {
                if let Some(bytes) = &push {
                    pc.push_bytes(layout, bytes);
                }
            };
            match (pipeline, work) {
                (PassPipeline::Compute(p), Work::Dispatch([x, y, z])) => {
                    pc.bind_compute(p, &statics, &named)?;
                    push(pc);
                    pc.dispatch(x, y, z);
                }
                (PassPipeline::RayTracing(p), Work::Trace(w, h)) => {
                    pc.bind_ray_tracing(p, &statics, &named)?;
                    push(pc);
                    pc.trace_rays(p, w, h);
                }
                (
                    PassPipeline::Graphics(p),
                    Work::Draw {
                        colors,
                        depth,
                        extent,
                        vertex_input,
                        draw,
                    },
                ) => {
                    let colors: Vec<(ImageId, [f32; 4])> = colors
                        .iter()
                        .map(|a| (a.image, a.clear.unwrap_or([0.0; 4])))
                        .collect();
                    pc.begin_rendering(&colors, depth.map(|(d, c)| (d, c.unwrap_or(0.0))), extent)?;
                    let drawn = (|| {
                        pc.bind_graphics(p, &statics, &named)?;
                        push(pc);
                        if let Some((v, i)) = vertex_input {
                            pc.bind_vertex_index(v, i)?;
                        }
                        draw(pc, layout)
                    })();
                    pc.end_rendering();
                    drawn?;
                }
                _ => {
                    return Err(GpuError::Invalid(format!(
                        "pass '{}': the work does not fit the pipeline ({})",
                        pc.name(),
                        pipeline.name()
                    )))
                }
            }
            Ok(())
        });
        Ok(frame.add(&name, kind, &uses, false, record))
    }

    /// Dispatches `groups` workgroups (a compute pipeline).
    pub fn dispatch(mut self, groups: [u32; 3]) -> GpuResult<PassId> {
        if !matches!(self.pipeline, PassPipeline::Compute(_)) {
            self.fail("dispatch needs a compute pipeline".into());
        }
        self.finish(Work::Dispatch(groups))
    }

    /// Dispatches enough workgroups of the reflected size to cover `width` x `height`.
    pub fn dispatch_2d(self, width: u32, height: u32) -> GpuResult<PassId> {
        let groups = match self.pipeline {
            PassPipeline::Compute(p) => p.groups_for(width, height),
            _ => (0, 0),
        };
        self.dispatch([groups.0, groups.1, 1])
    }

    /// Traces `width` x `height` rays (a ray-tracing pipeline).
    pub fn trace_rays(mut self, width: u32, height: u32) -> GpuResult<PassId> {
        if !matches!(self.pipeline, PassPipeline::RayTracing(_)) {
            self.fail("trace_rays needs a ray-tracing pipeline".into());
        }
        self.finish(Work::Trace(width, height))
    }

    /// A colour attachment (a raster pass), cleared to `clear` or loaded when it is None.
    pub fn color(mut self, image: ImageId, clear: Option<[f32; 4]>) -> Self {
        let access = if clear.is_some() {
            Access::ColorAttachmentClear
        } else {
            Access::ColorAttachment
        };
        self.attachments.push((image.0, access));
        self.colors.push(Attachment { image, clear });
        self
    }

    /// The depth attachment (a raster pass), cleared to `clear` or loaded when it is None;
    /// depth writes on.
    pub fn depth(mut self, image: ImageId, clear: Option<f32>) -> Self {
        let access = if clear.is_some() {
            Access::DepthAttachmentClear
        } else {
            Access::DepthAttachmentWrite
        };
        self.attachments.push((image.0, access));
        self.depth = Some((image, clear));
        self
    }

    /// Vertex (binding 0) and 32-bit index buffers, bound before the draws.
    pub fn vertex_input(mut self, vertices: BufferId, indices: BufferId) -> Self {
        self.attachments.push((vertices.0, Access::VertexInput));
        self.attachments.push((indices.0, Access::VertexInput));
        self.vertex_input = Some((vertices, indices));
        self
    }

    /// Renders over `extent` into the attachments: `draw` issues the draws (and per-draw push
    /// constants through the layout it is given) after the pipeline and sets are bound.
    pub fn draw(
        mut self,
        extent: vk::Extent2D,
        draw: impl FnOnce(&mut PassContext<'_>, &PipelineLayout) -> GpuResult<()> + 'a,
    ) -> GpuResult<PassId> {
        if !matches!(self.pipeline, PassPipeline::Graphics(_)) {
            self.fail("draw needs a graphics pipeline".into());
        }
        if let PassPipeline::Graphics(p) = self.pipeline {
            if p.color_formats.len() != self.colors.len()
                || p.depth_format.is_some() != self.depth.is_some()
            {
                let message = format!(
                    "the pipeline renders to {} colour attachments{}; the pass gives {}{}",
                    p.color_formats.len(),
                    if p.depth_format.is_some() {
                        " and depth"
                    } else {
                        ""
                    },
                    self.colors.len(),
                    if self.depth.is_some() {
                        " and depth"
                    } else {
                        ""
                    },
                );
                self.fail(message);
            }
        }
        let work = Work::Draw {
            colors: std::mem::take(&mut self.colors),
            depth: self.depth.take(),
            extent,
            vertex_input: self.vertex_input.take(),
            draw: Box::new(draw),
        };
        self.finish(work)
    }
}

fn storage_access(access: ShaderAccess) -> Access {
    match access {
        ShaderAccess::ReadOnly => Access::StorageRead,
        ShaderAccess::WriteOnly => Access::StorageWrite,
        ShaderAccess::ReadWrite | ShaderAccess::None => Access::StorageReadWrite,
    }
}
