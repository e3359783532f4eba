//! Graphics pipelines made from reflected layouts (a vertex and a fragment stage merged by
//! build.rs), for dynamic rendering (Vulkan 1.3 core): no render passes or framebuffers, the
//! attachment formats are part of the pipeline and the executor begins rendering into the
//! images a pass declared. Viewport and scissor are dynamic.

use super::context::Context;
use super::error::{GpuError, GpuResult, VkContext};
use super::pipeline::PipelineLayout;
use ash::vk;
use shader_reflect::Layout;
use std::ffi::CStr;
use std::sync::Arc;

/// One vertex attribute read from binding 0.
#[derive(Clone, Copy, Debug)]
pub struct VertexAttribute {
    pub location: u32,
    pub format: vk::Format,
    pub offset: u32,
}

/// Everything but the shaders and their layout.
#[derive(Clone, Debug)]
pub struct GraphicsDesc<'a> {
    /// Bytes between vertices of binding 0 (one binding, per vertex).
    pub vertex_stride: u32,
    pub attributes: &'a [VertexAttribute],
    pub color_formats: &'a [vk::Format],
    pub depth_format: Option<vk::Format>,
    /// GREATER for reversed depth.
    pub depth_compare: vk::CompareOp,
    pub cull: vk::CullModeFlags,
    /// Which winding is the front face (glTF: counter-clockwise in object space; with a
    /// projection that flips y into Vulkan's y-down framebuffer the screen winding flips too).
    pub front_face: vk::FrontFace,
}

pub struct GraphicsPipeline {
    ctx: Arc<Context>,
    pub raw: vk::Pipeline,
    /// The vertex shader's path, for messages.
    pub name: String,
    pub layout: PipelineLayout,
    pub color_formats: Vec<vk::Format>,
    pub depth_format: Option<vk::Format>,
}

/// Whether the device was given dynamic rendering (core in Vulkan 1.3; context.rs enables it
/// wherever it is reported).
pub fn dynamic_rendering_supported(ctx: &Context) -> bool {
    // SAFETY: valid instance and physical device.
    let props = unsafe { ctx.instance.get_physical_device_properties(ctx.physical) };
    if props.api_version < vk::API_VERSION_1_3 {
        return false;
    }
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
    // SAFETY: the chained struct is core at 1.3.
    unsafe {
        ctx.instance
            .get_physical_device_features2(ctx.physical, &mut f2)
    };
    f13.dynamic_rendering == vk::TRUE
}

impl GraphicsPipeline {
    pub fn new(
        ctx: &Arc<Context>,
        vertex: &[u32],
        fragment: &[u32],
        layout: &Layout,
        desc: &GraphicsDesc<'_>,
        name: &str,
    ) -> GpuResult<GraphicsPipeline> {
        if !dynamic_rendering_supported(ctx) {
            return Err(GpuError::Unsupported(format!(
                "{}: graphics passes need dynamic rendering (Vulkan 1.3)",
                ctx.report.name
            )));
        }
        let pipeline_layout = PipelineLayout::from_reflection(ctx, layout)?;
        let module = |code: &[u32], what: &str| -> GpuResult<vk::ShaderModule> {
            let info = vk::ShaderModuleCreateInfo::default().code(code);
            // SAFETY: SPIR-V produced and validated by build.rs.
            let m = unsafe { ctx.device.create_shader_module(&info, None) }
                .vk("vkCreateShaderModule")?;
            ctx.set_name(m, &format!("{name} ({what})"));
            Ok(m)
        };
        let vs = module(vertex, "vertex")?;
        let fs = match module(fragment, "fragment") {
            Ok(m) => m,
            Err(e) => {
                // SAFETY: not used by anything yet.
                unsafe { ctx.device.destroy_shader_module(vs, None) };
                return Err(e);
            }
        };
        let entry: &CStr = c"main";
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vs)
                .name(entry),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fs)
                .name(entry),
        ];
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: desc.vertex_stride,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attributes: Vec<_> = desc
            .attributes
            .iter()
            .map(|a| vk::VertexInputAttributeDescription {
                location: a.location,
                binding: 0,
                format: a.format,
                offset: a.offset,
            })
            .collect();
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(desc.cull)
            .front_face(desc.front_face)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(desc.depth_format.is_some())
            .depth_write_enable(desc.depth_format.is_some())
            .depth_compare_op(desc.depth_compare);
        let blend: Vec<_> = desc
            .color_formats
            .iter()
            .map(|_| {
                vk::PipelineColorBlendAttachmentState::default()
                    .color_write_mask(vk::ColorComponentFlags::RGBA)
            })
            .collect();
        let blend_state = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(desc.color_formats)
            .depth_attachment_format(desc.depth_format.unwrap_or(vk::Format::UNDEFINED));
        let info = [vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend_state)
            .dynamic_state(&dynamic)
            .layout(pipeline_layout.raw)
            .push_next(&mut rendering)];
        // SAFETY: valid modules, layout and create info.
        let result = unsafe {
            ctx.device
                .create_graphics_pipelines(vk::PipelineCache::null(), &info, None)
        };
        // SAFETY: the modules are no longer needed once the pipeline exists (or failed).
        unsafe {
            ctx.device.destroy_shader_module(vs, None);
            ctx.device.destroy_shader_module(fs, None);
        }
        let raw = result.map_err(|(_, e)| GpuError::Vulkan {
            what: "vkCreateGraphicsPipelines",
            result: e,
        })?[0];
        ctx.set_name(raw, name);
        Ok(GraphicsPipeline {
            ctx: ctx.clone(),
            raw,
            name: name.into(),
            layout: pipeline_layout,
            color_formats: desc.color_formats.to_vec(),
            depth_format: desc.depth_format,
        })
    }
}

impl Drop for GraphicsPipeline {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU is done with the pipeline; layouts stay in the cache.
        unsafe { self.ctx.device.destroy_pipeline(self.raw, None) };
    }
}
