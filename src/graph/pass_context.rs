//! The pass context: what a pass's record function gets while the executor records its frame.
//! The executor makes one per live pass, inside the pass's debug label and after the barriers
//! of its level, so every resource is already in the state the pass declared. Through it the
//! pass resolves its declared resources to handles, views and layouts (refusing what it did
//! not declare), binds a pipeline and its descriptor sets by reflected binding name (sets
//! other than the static ones written from this frame's descriptor ring), sets push
//! constants, begins dynamic rendering with the load ops its declared accesses imply, and
//! dispatches, traces or draws, and records the transfers techniques need (buffer fills, colour
//! clears, image-to-buffer copies), so no technique records raw Vulkan.

use super::access::{Access, ViewKind};
use super::executor::Handle;
use super::plan::Plan;
use super::resource::{AccelId, BufferId, ImageId, PassId, ResourceId};
use crate::gpu::descriptors::bind::resolve;
use crate::gpu::descriptors::{write_named, BoundSet, Descriptor, DynamicDescriptors};
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::graphics_pipeline::GraphicsPipeline;
use crate::gpu::memory::color_range;
use crate::gpu::pipeline::{ComputePipeline, PipelineLayout};
use crate::gpu::rt_pipeline::RayTracingPipeline;
use crate::gpu::uniforms::UniformBinding;
use crate::gpu::Context;
use ash::vk;

/// What a pass binds to a shader binding, by resource id or directly.
#[derive(Clone, Copy, Debug)]
pub enum Bind {
    /// A storage image (GENERAL), or a sampled one if the binding is a combined image sampler
    /// (then `Sampled` gives the sampler).
    Image(ImageId),
    Sampled(ImageId, vk::Sampler),
    /// Storage or uniform buffer, whole.
    Buffer(BufferId),
    Accel(AccelId),
    Uniform(UniformBinding),
}

/// What a pass's record closure works with.
pub struct PassContext<'a> {
    pub cmd: vk::CommandBuffer,
    pub pass: PassId,
    ctx: &'a Context,
    plan: &'a Plan,
    handles: &'a [Option<Handle>],
    descriptors: &'a mut DynamicDescriptors,
    name: &'a str,
    sets: u32,
}

impl<'a> PassContext<'a> {
    /// The context for `pass` of `plan`, recording into `cmd` with this frame's `handles`
    /// (indexed by resource) and descriptor ring.
    pub(super) fn new(
        cmd: vk::CommandBuffer,
        pass: PassId,
        ctx: &'a Context,
        plan: &'a Plan,
        handles: &'a [Option<Handle>],
        descriptors: &'a mut DynamicDescriptors,
    ) -> PassContext<'a> {
        PassContext {
            cmd,
            pass,
            ctx,
            plan,
            handles,
            descriptors,
            name: &plan.passes[pass.0 as usize].name,
            sets: 0,
        }
    }

    /// Descriptor sets this pass allocated from the ring (for `FrameReport`).
    pub(super) fn descriptor_sets(&self) -> u32 {
        self.sets
    }
}

impl PassContext<'_> {
    pub fn name(&self) -> &str {
        self.name
    }

    fn declared(&self, r: ResourceId) -> GpuResult<&Handle> {
        let pass = &self.plan.passes[self.pass.0 as usize];
        if !pass.uses.iter().any(|u| u.resource == r) {
            return Err(GpuError::Invalid(format!(
                "pass '{}' uses '{}', which it did not declare",
                pass.name, self.plan.resources[r.0 as usize].name
            )));
        }
        self.handles[r.0 as usize].as_ref().ok_or_else(|| {
            GpuError::Invalid(format!(
                "pass '{}': '{}' has no handle",
                pass.name, self.plan.resources[r.0 as usize].name
            ))
        })
    }

    pub fn image(&self, id: ImageId) -> GpuResult<vk::Image> {
        match self.declared(id.0)? {
            Handle::Image { raw, .. } => Ok(*raw),
            _ => Err(self.wrong_type(id.0, "an image")),
        }
    }

    pub fn view(&self, id: ImageId, kind: ViewKind) -> GpuResult<vk::ImageView> {
        match self.declared(id.0)? {
            Handle::Image { views, .. } => views
                .iter()
                .find(|(k, _)| *k == kind)
                .map(|(_, v)| *v)
                .ok_or_else(|| {
                    GpuError::Invalid(format!(
                        "pass '{}': '{}' has no {kind:?} view (no pass declared such a use)",
                        self.name, self.plan.resources[id.0 .0 as usize].name
                    ))
                }),
            _ => Err(self.wrong_type(id.0, "an image")),
        }
    }

    /// The layout this pass sees `id` in.
    pub fn layout(&self, id: ImageId) -> GpuResult<vk::ImageLayout> {
        self.declared(id.0)?;
        self.plan
            .image_layout(self.pass, id)
            .ok_or_else(|| self.wrong_type(id.0, "an image used in this level"))
    }

    pub fn buffer(&self, id: BufferId) -> GpuResult<vk::Buffer> {
        match self.declared(id.0)? {
            Handle::Buffer { raw, .. } => Ok(*raw),
            _ => Err(self.wrong_type(id.0, "a buffer")),
        }
    }

    fn wrong_type(&self, r: ResourceId, what: &str) -> GpuError {
        GpuError::Invalid(format!(
            "pass '{}': '{}' is not {what}",
            self.name, self.plan.resources[r.0 as usize].name
        ))
    }

    fn descriptor(&self, bind: Bind, ty: vk::DescriptorType, name: &str) -> GpuResult<Descriptor> {
        Ok(match bind {
            Bind::Image(id) if ty == vk::DescriptorType::STORAGE_IMAGE => {
                let layout = self.layout(id)?;
                if layout != vk::ImageLayout::GENERAL {
                    return Err(GpuError::Invalid(format!(
                        "pass '{}': '{name}' is a storage image but the pass sees it in {layout:?}",
                        self.name
                    )));
                }
                Descriptor::StorageImage(self.view(id, ViewKind::Storage)?)
            }
            Bind::Image(id) => {
                return Err(GpuError::Invalid(format!(
                    "pass '{}': '{name}' ({ty:?}) needs a sampler: bind '{}' with Bind::Sampled",
                    self.name, self.plan.resources[id.0 .0 as usize].name
                )))
            }
            Bind::Sampled(id, sampler) => {
                Descriptor::Sampled(self.view(id, ViewKind::Sampled)?, sampler, self.layout(id)?)
            }
            Bind::Buffer(id) => {
                let info = vk::DescriptorBufferInfo::default()
                    .buffer(self.buffer(id)?)
                    .offset(0)
                    .range(vk::WHOLE_SIZE);
                if ty == vk::DescriptorType::UNIFORM_BUFFER {
                    Descriptor::Uniform(UniformBinding {
                        buffer: info.buffer,
                        offset: 0,
                        range: vk::WHOLE_SIZE,
                    })
                } else {
                    Descriptor::StorageBuffer(info)
                }
            }
            Bind::Accel(id) => match self.declared(id.0)? {
                Handle::Accel { raw } => Descriptor::Accel(*raw),
                _ => return Err(self.wrong_type(id.0, "an acceleration structure")),
            },
            Bind::Uniform(u) => Descriptor::Uniform(u),
        })
    }

    /// Binds `pipeline` and its descriptor sets: the static sets given whole, every other set
    /// allocated from this frame's ring and written from `named` by binding name.
    pub fn bind_compute(
        &mut self,
        pipeline: &ComputePipeline,
        statics: &[BoundSet],
        named: &[(&str, Bind)],
    ) -> GpuResult<()> {
        self.bind(
            vk::PipelineBindPoint::COMPUTE,
            pipeline.raw,
            &pipeline.layout,
            &pipeline.name,
            statics,
            named,
        )
    }

    /// `bind_compute` for a ray-tracing pipeline.
    pub fn bind_ray_tracing(
        &mut self,
        pipeline: &RayTracingPipeline,
        statics: &[BoundSet],
        named: &[(&str, Bind)],
    ) -> GpuResult<()> {
        self.bind(
            vk::PipelineBindPoint::RAY_TRACING_KHR,
            pipeline.raw,
            &pipeline.layout,
            &pipeline.name,
            statics,
            named,
        )
    }

    fn bind(
        &mut self,
        point: vk::PipelineBindPoint,
        pipeline: vk::Pipeline,
        layout: &PipelineLayout,
        pipeline_name: &str,
        statics: &[BoundSet],
        named: &[(&str, Bind)],
    ) -> GpuResult<()> {
        let what = format!("pass '{}' ({pipeline_name})", self.name);
        let mut resolved: Vec<(u32, &str, Descriptor)> = Vec::with_capacity(named.len());
        for &(name, bind) in named {
            let (set, _, ty) = resolve(layout, &what, name)?;
            resolved.push((set, name, self.descriptor(bind, ty, name)?));
        }
        let device = &self.ctx.device;
        // SAFETY: recording command buffer; the pipeline outlives the frame (owner's duty).
        unsafe { device.cmd_bind_pipeline(self.cmd, point, pipeline) };
        for (set, keys) in layout.sets.iter().enumerate() {
            let set = set as u32;
            let raw = if let Some(s) = statics.iter().find(|s| s.set == set) {
                s.raw
            } else if keys.is_empty() {
                continue;
            } else {
                let here: Vec<(&str, Descriptor)> = resolved
                    .iter()
                    .filter(|(s, _, _)| *s == set)
                    .map(|&(_, n, d)| (n, d))
                    .collect();
                let count: u32 = keys.iter().map(|k| k.count.max(1)).sum();
                let raw = self.descriptors.allocate(
                    layout.set_layouts[set as usize],
                    count,
                    &format!("{what} set {set}"),
                )?;
                write_named(self.ctx, layout, set, raw, &what, &here)?;
                self.sets += 1;
                raw
            };
            // SAFETY: the set was allocated with this pipeline layout's set layout.
            unsafe {
                device.cmd_bind_descriptor_sets(self.cmd, point, layout.raw, set, &[raw], &[])
            };
        }
        Ok(())
    }

    pub fn push_constants<T: bytemuck::Pod>(&self, pipeline: &ComputePipeline, value: &T) {
        self.push_constants_to(&pipeline.layout, value);
    }

    /// Push constants for whatever pipeline `layout` belongs to (compute or ray tracing).
    pub fn push_constants_to<T: bytemuck::Pod>(&self, layout: &PipelineLayout, value: &T) {
        // SAFETY: the pipeline layout declares push constants of this size (reflected).
        unsafe {
            self.ctx.device.cmd_push_constants(
                self.cmd,
                layout.raw,
                layout.push_stages,
                0,
                bytemuck::bytes_of(value),
            )
        };
    }

    /// Push constants as bytes (the frame graph keeps them so), checked against the layout's
    /// reflected size when the pass was declared.
    pub fn push_bytes(&self, layout: &PipelineLayout, bytes: &[u8]) {
        // SAFETY: the pipeline layout declares push constants of this size (reflected).
        unsafe {
            self.ctx
                .device
                .cmd_push_constants(self.cmd, layout.raw, layout.push_stages, 0, bytes)
        };
    }

    /// `bind_compute` for a graphics pipeline (call inside `begin_rendering`).
    pub fn bind_graphics(
        &mut self,
        pipeline: &GraphicsPipeline,
        statics: &[BoundSet],
        named: &[(&str, Bind)],
    ) -> GpuResult<()> {
        self.bind(
            vk::PipelineBindPoint::GRAPHICS,
            pipeline.raw,
            &pipeline.layout,
            &pipeline.name,
            statics,
            named,
        )
    }

    /// Whether this pass declared `access` on `r`.
    fn declares(&self, r: ResourceId, access: Access) -> bool {
        self.plan.passes[self.pass.0 as usize]
            .uses
            .iter()
            .any(|u| u.resource == r && u.accesses.contains(&access))
    }

    /// Begins dynamic rendering into this pass's declared attachments, over `extent`, with a
    /// viewport and scissor covering it: `colors` and `depth` are cleared to the values given
    /// where the pass declared `ColorAttachmentClear` / `DepthAttachmentClear`, and loaded
    /// where it declared `ColorAttachment` / `DepthAttachmentWrite` / `DepthAttachmentRead`.
    pub fn begin_rendering(
        &self,
        colors: &[(ImageId, [f32; 4])],
        depth: Option<(ImageId, f32)>,
        extent: vk::Extent2D,
    ) -> GpuResult<()> {
        let mut color_infos = Vec::with_capacity(colors.len());
        for &(id, clear) in colors {
            let layout = self.layout(id)?;
            if layout != vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL {
                return Err(GpuError::Invalid(format!(
                    "pass '{}': '{}' is rendered to but the pass sees it in {layout:?}",
                    self.name, self.plan.resources[id.0 .0 as usize].name
                )));
            }
            color_infos.push(
                vk::RenderingAttachmentInfo::default()
                    .image_view(self.view(id, ViewKind::ColorAttachment)?)
                    .image_layout(layout)
                    .load_op(if self.declares(id.0, Access::ColorAttachmentClear) {
                        vk::AttachmentLoadOp::CLEAR
                    } else {
                        vk::AttachmentLoadOp::LOAD
                    })
                    .store_op(vk::AttachmentStoreOp::STORE)
                    .clear_value(vk::ClearValue {
                        color: vk::ClearColorValue { float32: clear },
                    }),
            );
        }
        let depth_info = match depth {
            Some((id, clear)) => {
                let layout = self.layout(id)?;
                let load = match layout {
                    vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL
                        if self.declares(id.0, Access::DepthAttachmentClear) =>
                    {
                        vk::AttachmentLoadOp::CLEAR
                    }
                    vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL
                    | vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL => {
                        vk::AttachmentLoadOp::LOAD
                    }
                    other => {
                        return Err(GpuError::Invalid(format!(
                            "pass '{}': depth '{}' is in {other:?}, not a depth attachment",
                            self.name, self.plan.resources[id.0 .0 as usize].name
                        )))
                    }
                };
                Some(
                    vk::RenderingAttachmentInfo::default()
                        .image_view(self.view(id, ViewKind::DepthAttachment)?)
                        .image_layout(layout)
                        .load_op(load)
                        .store_op(vk::AttachmentStoreOp::STORE)
                        .clear_value(vk::ClearValue {
                            depth_stencil: vk::ClearDepthStencilValue {
                                depth: clear,
                                stencil: 0,
                            },
                        }),
                )
            }
            None => None,
        };
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent,
        };
        let mut info = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&color_infos);
        if let Some(d) = depth_info.as_ref() {
            info = info.depth_attachment(d);
        }
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let device = &self.ctx.device;
        // SAFETY: recording command buffer; the views belong to images the graph put in the
        // attachment layouts above for this pass.
        unsafe {
            device.cmd_begin_rendering(self.cmd, &info);
            device.cmd_set_viewport(self.cmd, 0, &[viewport]);
            device.cmd_set_scissor(self.cmd, 0, &[area]);
        }
        Ok(())
    }

    pub fn end_rendering(&self) {
        // SAFETY: paired with begin_rendering in the same pass.
        unsafe { self.ctx.device.cmd_end_rendering(self.cmd) };
    }

    /// Binds `vertices` (binding 0) and 32-bit `indices`, both declared `Access::VertexInput`.
    pub fn bind_vertex_index(&self, vertices: BufferId, indices: BufferId) -> GpuResult<()> {
        let (v, i) = (self.buffer(vertices)?, self.buffer(indices)?);
        // SAFETY: recording command buffer; buffers made with vertex/index usage.
        unsafe {
            self.ctx
                .device
                .cmd_bind_vertex_buffers(self.cmd, 0, &[v], &[0]);
            self.ctx
                .device
                .cmd_bind_index_buffer(self.cmd, i, 0, vk::IndexType::UINT32);
        }
        Ok(())
    }

    pub fn draw_indexed(&self, index_count: u32, first_index: u32, vertex_offset: i32) {
        // SAFETY: a graphics pipeline, its sets and vertex/index buffers are bound.
        unsafe {
            self.ctx.device.cmd_draw_indexed(
                self.cmd,
                index_count,
                1,
                first_index,
                vertex_offset,
                0,
            )
        };
    }

    /// Traces `width` x `height` rays through a pipeline bound by `bind_ray_tracing`.
    pub fn trace_rays(&self, pipeline: &RayTracingPipeline, width: u32, height: u32) {
        pipeline.cmd_trace(self.cmd, width, height);
    }

    pub fn dispatch(&self, x: u32, y: u32, z: u32) {
        // SAFETY: a compute pipeline and its sets were bound by bind_compute.
        unsafe { self.ctx.device.cmd_dispatch(self.cmd, x, y, z) };
    }

    /// Fills all of buffer `id` with the 32-bit word `value`; the pass declares a transfer write.
    pub fn fill_buffer(&self, id: BufferId, value: u32) -> GpuResult<()> {
        let buffer = self.buffer(id)?;
        // SAFETY: the graph put the buffer in the transfer-write state the pass declared.
        unsafe {
            self.ctx
                .device
                .cmd_fill_buffer(self.cmd, buffer, 0, vk::WHOLE_SIZE, value)
        };
        Ok(())
    }

    /// Clears every mip and layer of colour image `id` to `value` (float formats); the pass
    /// declares a transfer write.
    pub fn clear_color(&self, id: ImageId, value: [f32; 4]) -> GpuResult<()> {
        let (image, layout) = (self.image(id)?, self.layout(id)?);
        let clear = vk::ClearColorValue { float32: value };
        // SAFETY: the graph transitioned the image to `layout` for the declared transfer write.
        unsafe {
            self.ctx
                .device
                .cmd_clear_color_image(self.cmd, image, layout, &clear, &[color_range()])
        };
        Ok(())
    }

    /// Clears colour image `dst` to `background`, then blits all of `src` into the rectangle
    /// `[x0, y0, x1, y1]` of it with linear filtering (scaling as needed); the pass declares a
    /// transfer read of `src` and a transfer write of `dst`.
    pub fn blit_into(
        &self,
        src: ImageId,
        dst: ImageId,
        rect: [u32; 4],
        background: [f32; 4],
    ) -> GpuResult<()> {
        let (src_raw, src_layout) = (self.image(src)?, self.layout(src)?);
        let (dst_raw, dst_layout) = (self.image(dst)?, self.layout(dst)?);
        let src_desc = self.plan.resources[src.0 .0 as usize]
            .image
            .ok_or_else(|| self.wrong_type(src.0, "an image of known size"))?;
        let layers = vk::ImageSubresourceLayers::default()
            .aspect_mask(vk::ImageAspectFlags::COLOR)
            .layer_count(1);
        let corner = |x: u32, y: u32| vk::Offset3D {
            x: x as i32,
            y: y as i32,
            z: 1,
        };
        let blit = vk::ImageBlit::default()
            .src_subresource(layers)
            .src_offsets([
                vk::Offset3D::default(),
                corner(src_desc.width, src_desc.height),
            ])
            .dst_subresource(layers)
            .dst_offsets([
                vk::Offset3D {
                    x: rect[0] as i32,
                    y: rect[1] as i32,
                    z: 0,
                },
                corner(rect[2], rect[3]),
            ]);
        let clear = vk::ClearColorValue {
            float32: background,
        };
        // The clear and the blit both write `dst`: within the pass, the blit waits for the clear.
        let between = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::CLEAR)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::BLIT)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)];
        let device = &self.ctx.device;
        // SAFETY: the graph put `src` in TRANSFER_SRC and `dst` in TRANSFER_DST for this pass.
        unsafe {
            device.cmd_clear_color_image(self.cmd, dst_raw, dst_layout, &clear, &[color_range()]);
            device.cmd_pipeline_barrier2(
                self.cmd,
                &vk::DependencyInfo::default().memory_barriers(&between),
            );
            device.cmd_blit_image(
                self.cmd,
                src_raw,
                src_layout,
                dst_raw,
                dst_layout,
                &[blit],
                vk::Filter::LINEAR,
            );
        }
        Ok(())
    }

    /// Copies mip 0, layer 0 of colour image `image` to the start of `buffer`, tightly packed;
    /// the pass declares a transfer read of the image and a transfer write of the buffer.
    pub fn copy_image_to_buffer(&self, image: ImageId, buffer: BufferId) -> GpuResult<()> {
        let (raw, layout, dst) = (
            self.image(image)?,
            self.layout(image)?,
            self.buffer(buffer)?,
        );
        let desc = self.plan.resources[image.0 .0 as usize]
            .image
            .ok_or_else(|| self.wrong_type(image.0, "an image of known size"))?;
        let region = [vk::BufferImageCopy::default()
            .image_subresource(
                vk::ImageSubresourceLayers::default()
                    .aspect_mask(vk::ImageAspectFlags::COLOR)
                    .mip_level(0)
                    .base_array_layer(0)
                    .layer_count(1),
            )
            .image_extent(vk::Extent3D {
                width: desc.width,
                height: desc.height,
                depth: 1,
            })];
        // SAFETY: the image is in `layout` (TRANSFER_SRC) and the buffer was declared to hold it.
        unsafe {
            self.ctx
                .device
                .cmd_copy_image_to_buffer(self.cmd, raw, layout, dst, &region)
        };
        Ok(())
    }
}
