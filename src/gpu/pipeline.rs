//! Pipelines made from reflected layouts. Descriptor-set and pipeline layouts are never written by
//! hand: they come from `shader_reflect::Layout`, and identical ones are shared through a cache.

use super::context::Context;
use super::error::{GpuError, GpuResult, VkContext};
use super::specialization::Specialization;
use ash::vk;
use shader_reflect::{DescriptorKind, Layout};
use std::collections::HashMap;
use std::ffi::CStr;
use std::sync::{Arc, Mutex};

/// Upper bound of a runtime-sized (bindless) array; the actual count is given at allocation.
pub const BINDLESS_MAX: u32 = 4096;

pub fn descriptor_type(kind: DescriptorKind) -> vk::DescriptorType {
    match kind {
        DescriptorKind::UniformBuffer => vk::DescriptorType::UNIFORM_BUFFER,
        DescriptorKind::StorageBuffer => vk::DescriptorType::STORAGE_BUFFER,
        DescriptorKind::StorageImage => vk::DescriptorType::STORAGE_IMAGE,
        DescriptorKind::SampledImage => vk::DescriptorType::SAMPLED_IMAGE,
        DescriptorKind::CombinedImageSampler => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        DescriptorKind::Sampler => vk::DescriptorType::SAMPLER,
        DescriptorKind::AccelerationStructure => vk::DescriptorType::ACCELERATION_STRUCTURE_KHR,
        DescriptorKind::UniformTexelBuffer => vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
        DescriptorKind::StorageTexelBuffer => vk::DescriptorType::STORAGE_TEXEL_BUFFER,
        DescriptorKind::InputAttachment => vk::DescriptorType::INPUT_ATTACHMENT,
    }
}

/// One binding of a set layout, as the cache compares them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BindingKey {
    pub binding: u32,
    pub ty: vk::DescriptorType,
    /// 0 for runtime-sized arrays.
    pub count: u32,
    pub stages: vk::ShaderStageFlags,
}

/// The set layouts of every set 0..n of a reflected layout; sets a pipeline skips are empty.
pub fn set_keys(layout: &Layout) -> Vec<Vec<BindingKey>> {
    let mut sets = vec![Vec::new(); layout.set_count() as usize];
    for b in layout.bindings.iter() {
        sets[b.set as usize].push(BindingKey {
            binding: b.binding,
            ty: descriptor_type(b.kind),
            count: b.count,
            stages: vk::ShaderStageFlags::from_raw(b.stages),
        });
    }
    for s in &mut sets {
        s.sort_by_key(|k| k.binding);
    }
    sets
}

type PipelineLayoutKey = (
    Vec<vk::DescriptorSetLayout>,
    Option<(vk::ShaderStageFlags, u32)>,
);

/// Shares identical descriptor-set and pipeline layouts between pipelines.
#[derive(Default)]
pub struct LayoutCache {
    sets: Mutex<HashMap<Vec<BindingKey>, vk::DescriptorSetLayout>>,
    pipelines: Mutex<HashMap<PipelineLayoutKey, vk::PipelineLayout>>,
}

impl LayoutCache {
    pub fn set_layout(
        &self,
        ctx: &Context,
        keys: &[BindingKey],
    ) -> GpuResult<vk::DescriptorSetLayout> {
        let mut sets = self
            .sets
            .lock()
            .map_err(|_| GpuError::Invalid("layout cache poisoned".into()))?;
        if let Some(l) = sets.get(keys) {
            return Ok(*l);
        }
        let bindings: Vec<_> = keys
            .iter()
            .map(|k| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(k.binding)
                    .descriptor_type(k.ty)
                    .descriptor_count(if k.count == 0 { BINDLESS_MAX } else { k.count })
                    .stage_flags(k.stages)
            })
            .collect();
        let flags: Vec<_> = keys
            .iter()
            .map(|k| {
                if k.count == 0 {
                    vk::DescriptorBindingFlags::PARTIALLY_BOUND
                        | vk::DescriptorBindingFlags::VARIABLE_DESCRIPTOR_COUNT
                } else {
                    vk::DescriptorBindingFlags::empty()
                }
            })
            .collect();
        let mut flag_info =
            vk::DescriptorSetLayoutBindingFlagsCreateInfo::default().binding_flags(&flags);
        let info = vk::DescriptorSetLayoutCreateInfo::default()
            .bindings(&bindings)
            .push_next(&mut flag_info);
        // SAFETY: valid device and create info.
        let layout = unsafe { ctx.device.create_descriptor_set_layout(&info, None) }
            .vk("vkCreateDescriptorSetLayout")?;
        sets.insert(keys.to_vec(), layout);
        Ok(layout)
    }

    pub fn pipeline_layout(
        &self,
        ctx: &Context,
        sets: &[vk::DescriptorSetLayout],
        push: Option<(vk::ShaderStageFlags, u32)>,
    ) -> GpuResult<vk::PipelineLayout> {
        let key = (sets.to_vec(), push);
        let mut pipelines = self
            .pipelines
            .lock()
            .map_err(|_| GpuError::Invalid("layout cache poisoned".into()))?;
        if let Some(l) = pipelines.get(&key) {
            return Ok(*l);
        }
        let ranges: Vec<_> = push
            .iter()
            .map(|(stages, size)| vk::PushConstantRange {
                stage_flags: *stages,
                offset: 0,
                size: *size,
            })
            .collect();
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(sets)
            .push_constant_ranges(&ranges);
        // SAFETY: valid device and create info.
        let layout = unsafe { ctx.device.create_pipeline_layout(&info, None) }
            .vk("vkCreatePipelineLayout")?;
        pipelines.insert(key, layout);
        Ok(layout)
    }

    pub fn len(&self) -> (usize, usize) {
        (
            self.sets.lock().map(|s| s.len()).unwrap_or(0),
            self.pipelines.lock().map(|p| p.len()).unwrap_or(0),
        )
    }

    /// # Safety
    /// No pipeline or descriptor set made with these layouts may be used afterwards.
    pub unsafe fn destroy(&self, device: &ash::Device) {
        if let Ok(mut p) = self.pipelines.lock() {
            for (_, l) in p.drain() {
                device.destroy_pipeline_layout(l, None);
            }
        }
        if let Ok(mut s) = self.sets.lock() {
            for (_, l) in s.drain() {
                device.destroy_descriptor_set_layout(l, None);
            }
        }
    }
}

/// The layouts a pipeline was made with, from reflection.
#[derive(Clone)]
pub struct PipelineLayout {
    pub raw: vk::PipelineLayout,
    pub set_layouts: Vec<vk::DescriptorSetLayout>,
    pub sets: Vec<Vec<BindingKey>>,
    pub push_constant_size: u32,
    pub push_stages: vk::ShaderStageFlags,
    pub reflected: Layout,
}

impl PipelineLayout {
    pub fn from_reflection(ctx: &Context, layout: &Layout) -> GpuResult<PipelineLayout> {
        let sets = set_keys(layout);
        let set_layouts = sets
            .iter()
            .map(|k| ctx.layouts.set_layout(ctx, k))
            .collect::<GpuResult<Vec<_>>>()?;
        let push = layout
            .push_constants
            .as_ref()
            .map(|p| (vk::ShaderStageFlags::from_raw(p.stages), p.size));
        if let Some((_, size)) = push {
            if size > ctx.limits.max_push_constants {
                return Err(GpuError::Unsupported(format!(
                    "push constants of {size} bytes exceed the device limit of {}",
                    ctx.limits.max_push_constants
                )));
            }
        }
        let raw = ctx.layouts.pipeline_layout(ctx, &set_layouts, push)?;
        Ok(PipelineLayout {
            raw,
            set_layouts,
            sets,
            push_constant_size: push.map(|p| p.1).unwrap_or(0),
            push_stages: push.map(|p| p.0).unwrap_or_default(),
            reflected: layout.clone(),
        })
    }
}

pub struct ComputePipeline {
    ctx: Arc<Context>,
    pub raw: vk::Pipeline,
    /// The shader's path, for messages.
    pub name: String,
    pub layout: PipelineLayout,
    pub workgroup_size: [u32; 3],
}

impl ComputePipeline {
    pub fn new(
        ctx: &Arc<Context>,
        spirv: &[u32],
        layout: &Layout,
        name: &str,
    ) -> GpuResult<ComputePipeline> {
        Self::specialized(ctx, spirv, layout, name, &Specialization::default())
    }

    /// The pipeline with `spec`'s constants (each must be declared by the shader).
    pub fn specialized(
        ctx: &Arc<Context>,
        spirv: &[u32],
        layout: &Layout,
        name: &str,
        spec: &Specialization,
    ) -> GpuResult<ComputePipeline> {
        spec.check(&[layout], name)?;
        let stage_spec = spec.for_stage(layout);
        let spec_info = stage_spec.info();
        let pipeline_layout = PipelineLayout::from_reflection(ctx, layout)?;
        let module_info = vk::ShaderModuleCreateInfo::default().code(spirv);
        // SAFETY: SPIR-V produced and validated by build.rs.
        let module = unsafe { ctx.device.create_shader_module(&module_info, None) }
            .vk("vkCreateShaderModule")?;
        ctx.set_name(module, name);
        let entry: &CStr = c"main";
        let mut stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(entry);
        if let Some(info) = spec_info.as_ref() {
            stage = stage.specialization_info(info);
        }
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(pipeline_layout.raw)];
        // SAFETY: valid module and layout.
        let result = unsafe {
            ctx.device
                .create_compute_pipelines(vk::PipelineCache::null(), &info, None)
        };
        // SAFETY: the module is no longer needed once the pipeline exists (or failed).
        unsafe { ctx.device.destroy_shader_module(module, None) };
        let raw = result.map_err(|(_, e)| GpuError::Vulkan {
            what: "vkCreateComputePipelines",
            result: e,
        })?[0];
        ctx.set_name(raw, name);
        Ok(ComputePipeline {
            ctx: ctx.clone(),
            raw,
            name: name.into(),
            layout: pipeline_layout,
            workgroup_size: layout.workgroup_size,
        })
    }

    /// Workgroups needed to cover `width` x `height` invocations.
    pub fn groups_for(&self, width: u32, height: u32) -> (u32, u32) {
        (
            width.div_ceil(self.workgroup_size[0].max(1)),
            height.div_ceil(self.workgroup_size[1].max(1)),
        )
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU is done with the pipeline; layouts stay in the cache.
        unsafe { self.ctx.device.destroy_pipeline(self.raw, None) };
    }
}
