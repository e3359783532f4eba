//! Ray-tracing pipelines (`VK_KHR_ray_tracing_pipeline`) made from reflected layouts, and their
//! shader binding tables laid out with the device's handle size and alignments.

use super::context::Context;
use super::error::{GpuError, GpuResult, VkContext};
use super::memory::{Buffer, Location};
use super::pipeline::PipelineLayout;
use super::specialization::Specialization;
use ash::vk;
use shader_reflect::Layout;
use std::ffi::CStr;
use std::sync::Arc;

/// One shader of the pipeline.
pub struct RtStage<'a> {
    pub stage: vk::ShaderStageFlags,
    pub spirv: &'a [u32],
    pub name: &'a str,
    /// The stage's own reflection: which of the pipeline's specialization constants it declares.
    pub layout: &'a Layout,
}

/// A shader group, by indices into the stage list. Groups must come in SBT order: the raygen
/// group, then the miss groups, then the hit groups.
#[derive(Clone, Copy, Debug)]
pub enum RtGroup {
    Raygen(usize),
    Miss(usize),
    TrianglesHit {
        closest: Option<usize>,
        any: Option<usize>,
    },
}

/// Where each region of the shader binding table lies in its buffer, in bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SbtLayout {
    /// Bytes between records: the handle size rounded up to the handle alignment.
    pub stride: u64,
    pub raygen_offset: u64,
    pub miss_offset: u64,
    pub miss_count: u64,
    pub hit_offset: u64,
    pub hit_count: u64,
    pub size: u64,
}

fn align_up(x: u64, a: u64) -> u64 {
    x.div_ceil(a.max(1)) * a.max(1)
}

impl SbtLayout {
    /// Every region starts at a multiple of `base_alignment` (shaderGroupBaseAlignment); records
    /// within one are `stride` apart (shaderGroupHandleAlignment). The raygen region's size must
    /// equal its stride (the spec's rule for pRaygenShaderBindingTable).
    pub fn new(
        handle_size: u32,
        handle_alignment: u32,
        base_alignment: u32,
        miss_count: u32,
        hit_count: u32,
    ) -> SbtLayout {
        let stride = align_up(u64::from(handle_size), u64::from(handle_alignment));
        let base = u64::from(base_alignment);
        let raygen_offset = 0;
        let miss_offset = align_up(raygen_offset + stride, base);
        let hit_offset = align_up(miss_offset + stride * u64::from(miss_count), base);
        let size = hit_offset + stride * u64::from(hit_count);
        SbtLayout {
            stride,
            raygen_offset,
            miss_offset,
            miss_count: miss_count.into(),
            hit_offset,
            hit_count: hit_count.into(),
            size,
        }
    }
}

pub struct RayTracingPipeline {
    ctx: Arc<Context>,
    pub raw: vk::Pipeline,
    pub name: String,
    pub layout: PipelineLayout,
    _sbt: Buffer,
    pub sbt_layout: SbtLayout,
    raygen: vk::StridedDeviceAddressRegionKHR,
    miss: vk::StridedDeviceAddressRegionKHR,
    hit: vk::StridedDeviceAddressRegionKHR,
}

// SAFETY: handles only.
unsafe impl Send for RayTracingPipeline {}
unsafe impl Sync for RayTracingPipeline {}

impl RayTracingPipeline {
    /// `layout` is the merged reflection of every stage (shader_reflect::merge); `spec` gives
    /// each stage the constants it declares.
    pub fn new(
        ctx: &Arc<Context>,
        stages: &[RtStage],
        groups: &[RtGroup],
        layout: &Layout,
        name: &str,
        spec: &Specialization,
    ) -> GpuResult<RayTracingPipeline> {
        let rt = ctx.rt_pipeline.as_ref().ok_or_else(|| {
            GpuError::Unsupported(format!(
                "{} has no ray-tracing pipeline ({})",
                ctx.report.name,
                ctx.caps.describe()
            ))
        })?;
        if ctx.limits.max_ray_recursion_depth < 1 {
            return Err(GpuError::Unsupported(format!(
                "{}: maxRayRecursionDepth is 0",
                ctx.report.name
            )));
        }
        let stage_layouts: Vec<&Layout> = stages.iter().map(|s| s.layout).collect();
        spec.check(&stage_layouts, name)?;
        let stage_specs: Vec<_> = stages.iter().map(|s| spec.for_stage(s.layout)).collect();
        let spec_infos: Vec<_> = stage_specs.iter().map(|s| s.info()).collect();
        let pipeline_layout = PipelineLayout::from_reflection(ctx, layout)?;
        let mut modules = Vec::with_capacity(stages.len());
        let destroy = |modules: &[vk::ShaderModule]| {
            for &m in modules {
                // SAFETY: modules are not needed once the pipeline exists (or failed).
                unsafe { ctx.device.destroy_shader_module(m, None) };
            }
        };
        for s in stages {
            let info = vk::ShaderModuleCreateInfo::default().code(s.spirv);
            // SAFETY: SPIR-V produced and validated by build.rs.
            match unsafe { ctx.device.create_shader_module(&info, None) } {
                Ok(m) => {
                    ctx.set_name(m, s.name);
                    modules.push(m);
                }
                Err(e) => {
                    destroy(&modules);
                    return Err(GpuError::Vulkan {
                        what: "vkCreateShaderModule",
                        result: e,
                    });
                }
            }
        }
        let entry: &CStr = c"main";
        let stage_infos: Vec<_> = stages
            .iter()
            .zip(&modules)
            .zip(&spec_infos)
            .map(|((s, &m), spec)| {
                let info = vk::PipelineShaderStageCreateInfo::default()
                    .stage(s.stage)
                    .module(m)
                    .name(entry);
                match spec {
                    Some(spec) => info.specialization_info(spec),
                    None => info,
                }
            })
            .collect();
        let unused = vk::SHADER_UNUSED_KHR;
        let idx = |i: Option<usize>| i.map(|i| i as u32).unwrap_or(unused);
        let group_infos: Vec<_> = groups
            .iter()
            .map(|g| match *g {
                RtGroup::Raygen(i) | RtGroup::Miss(i) => {
                    vk::RayTracingShaderGroupCreateInfoKHR::default()
                        .ty(vk::RayTracingShaderGroupTypeKHR::GENERAL)
                        .general_shader(i as u32)
                        .closest_hit_shader(unused)
                        .any_hit_shader(unused)
                        .intersection_shader(unused)
                }
                RtGroup::TrianglesHit { closest, any } => {
                    vk::RayTracingShaderGroupCreateInfoKHR::default()
                        .ty(vk::RayTracingShaderGroupTypeKHR::TRIANGLES_HIT_GROUP)
                        .general_shader(unused)
                        .closest_hit_shader(idx(closest))
                        .any_hit_shader(idx(any))
                        .intersection_shader(unused)
                }
            })
            .collect();
        let info = [vk::RayTracingPipelineCreateInfoKHR::default()
            .stages(&stage_infos)
            .groups(&group_infos)
            // The bounce loop lives in the raygen shader: hit shaders never trace.
            .max_pipeline_ray_recursion_depth(1)
            .layout(pipeline_layout.raw)];
        // SAFETY: valid modules, groups and layout.
        let result = unsafe {
            rt.create_ray_tracing_pipelines(
                vk::DeferredOperationKHR::null(),
                vk::PipelineCache::null(),
                &info,
                None,
            )
        };
        destroy(&modules);
        let raw = result.map_err(|(_, e)| GpuError::Vulkan {
            what: "vkCreateRayTracingPipelinesKHR",
            result: e,
        })?[0];
        ctx.set_name(raw, name);

        match Self::binding_table(ctx, rt, raw, groups, name) {
            Ok((sbt, sbt_layout)) => {
                let region = |offset: u64, count: u64, size: u64| {
                    vk::StridedDeviceAddressRegionKHR::default()
                        .device_address(sbt.address + offset)
                        .stride(sbt_layout.stride)
                        .size(if count == 0 { 0 } else { size })
                };
                let raygen = region(sbt_layout.raygen_offset, 1, sbt_layout.stride);
                let miss = region(
                    sbt_layout.miss_offset,
                    sbt_layout.miss_count,
                    sbt_layout.stride * sbt_layout.miss_count,
                );
                let hit = region(
                    sbt_layout.hit_offset,
                    sbt_layout.hit_count,
                    sbt_layout.stride * sbt_layout.hit_count,
                );
                Ok(RayTracingPipeline {
                    ctx: ctx.clone(),
                    raw,
                    name: name.to_string(),
                    layout: pipeline_layout,
                    _sbt: sbt,
                    sbt_layout,
                    raygen,
                    miss,
                    hit,
                })
            }
            Err(e) => {
                // SAFETY: never used.
                unsafe { ctx.device.destroy_pipeline(raw, None) };
                Err(e)
            }
        }
    }

    fn binding_table(
        ctx: &Arc<Context>,
        rt: &ash::khr::ray_tracing_pipeline::Device,
        pipeline: vk::Pipeline,
        groups: &[RtGroup],
        name: &str,
    ) -> GpuResult<(Buffer, SbtLayout)> {
        let miss_count = groups
            .iter()
            .filter(|g| matches!(g, RtGroup::Miss(_)))
            .count() as u32;
        let hit_count = groups
            .iter()
            .filter(|g| matches!(g, RtGroup::TrianglesHit { .. }))
            .count() as u32;
        let in_order = matches!(groups.first(), Some(RtGroup::Raygen(_)))
            && groups[1..1 + miss_count as usize]
                .iter()
                .all(|g| matches!(g, RtGroup::Miss(_)));
        if !in_order {
            return Err(GpuError::Invalid(format!(
                "{name}: shader groups must be raygen, then misses, then hit groups"
            )));
        }
        let l = &ctx.limits;
        let handle = l.shader_group_handle_size as usize;
        let layout = SbtLayout::new(
            l.shader_group_handle_size,
            l.shader_group_handle_alignment,
            l.shader_group_base_alignment,
            miss_count,
            hit_count,
        );
        // SAFETY: the pipeline has exactly groups.len() groups.
        let handles = unsafe {
            rt.get_ray_tracing_shader_group_handles(
                pipeline,
                0,
                groups.len() as u32,
                groups.len() * handle,
            )
        }
        .vk("vkGetRayTracingShaderGroupHandlesKHR")?;
        let mut bytes = vec![0u8; layout.size as usize];
        let mut place = |group: usize, offset: u64| {
            let o = offset as usize;
            bytes[o..o + handle].copy_from_slice(&handles[group * handle..(group + 1) * handle]);
        };
        place(0, layout.raygen_offset);
        for m in 0..miss_count as usize {
            place(1 + m, layout.miss_offset + m as u64 * layout.stride);
        }
        for h in 0..hit_count as usize {
            place(
                1 + miss_count as usize + h,
                layout.hit_offset + h as u64 * layout.stride,
            );
        }
        let align = u64::from(l.shader_group_base_alignment.max(1));
        let mut staging = Buffer::new(
            ctx,
            layout.size,
            vk::BufferUsageFlags::TRANSFER_SRC,
            Location::Upload,
            &format!("{name} sbt staging"),
        )?;
        staging.write(0, &bytes)?;
        let sbt = Buffer::with_alignment(
            ctx,
            layout.size,
            vk::BufferUsageFlags::SHADER_BINDING_TABLE_KHR
                | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS,
            Location::Gpu,
            align,
            &format!("{name} sbt"),
        )?;
        super::commands::one_shot(ctx, |cmd| {
            let region = [vk::BufferCopy {
                src_offset: 0,
                dst_offset: 0,
                size: layout.size,
            }];
            // SAFETY: both buffers hold layout.size bytes.
            unsafe {
                ctx.device
                    .cmd_copy_buffer(cmd, staging.raw, sbt.raw, &region)
            };
        })?;
        Ok((sbt, layout))
    }

    /// Records a trace of `width` x `height` rays (the pipeline and its sets must be bound).
    pub fn cmd_trace(&self, cmd: vk::CommandBuffer, width: u32, height: u32) {
        let Some(rt) = self.ctx.rt_pipeline.as_ref() else {
            return;
        };
        let callable = vk::StridedDeviceAddressRegionKHR::default();
        // SAFETY: the SBT regions point into this pipeline's own table.
        unsafe {
            rt.cmd_trace_rays(
                cmd,
                &self.raygen,
                &self.miss,
                &self.hit,
                &callable,
                width,
                height,
                1,
            )
        };
    }
}

impl Drop for RayTracingPipeline {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU is done with the pipeline.
        unsafe { self.ctx.device.destroy_pipeline(self.raw, None) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sbt_regions_respect_base_and_handle_alignment() {
        // NVIDIA's numbers: 32-byte handles, 32-byte handle alignment, 64-byte base alignment.
        let l = SbtLayout::new(32, 32, 64, 2, 1);
        assert_eq!(l.stride, 32);
        assert_eq!((l.raygen_offset, l.miss_offset, l.hit_offset), (0, 64, 128));
        assert_eq!(l.size, 160);
        // A handle smaller than its alignment is padded; regions still start on the base.
        let l = SbtLayout::new(20, 32, 128, 3, 2);
        assert_eq!(l.stride, 32);
        assert_eq!(l.miss_offset, 128);
        assert_eq!(l.hit_offset, 256);
        assert_eq!(l.size, 256 + 64);
        for l in [
            SbtLayout::new(16, 8, 64, 1, 1),
            SbtLayout::new(32, 64, 256, 5, 7),
        ] {
            assert_eq!(l.miss_offset % 64, 0);
            assert_eq!(l.hit_offset % 64, 0);
            assert!(
                l.miss_offset >= l.stride
                    && l.hit_offset >= l.miss_offset + l.miss_count * l.stride
            );
        }
    }
}
