//! Descriptor sets checked against reflection: writing a buffer where the shader declared an
//! image is an error here, not undefined behaviour on the GPU.

use super::accel::AccelerationStructure;
use super::context::Context;
use super::error::{GpuError, GpuResult, VkContext};
use super::memory::{Buffer, Image};
use super::pipeline::{BindingKey, PipelineLayout};
use ash::vk;
use std::sync::Arc;

/// A descriptor set with its own pool, for bindings that change rarely (a static group).
pub struct DescriptorSet {
    ctx: Arc<Context>,
    pool: vk::DescriptorPool,
    pub raw: vk::DescriptorSet,
    pub set: u32,
    keys: Vec<BindingKey>,
    name: String,
}

impl DescriptorSet {
    pub fn new(
        ctx: &Arc<Context>,
        layout: &PipelineLayout,
        set: u32,
        name: &str,
    ) -> GpuResult<DescriptorSet> {
        let keys = layout.sets.get(set as usize).cloned().ok_or_else(|| {
            GpuError::Invalid(format!(
                "descriptor set '{name}': the pipeline has no set {set}"
            ))
        })?;
        let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
        for k in &keys {
            let n = if k.count == 0 {
                super::pipeline::BINDLESS_MAX
            } else {
                k.count
            };
            match sizes.iter_mut().find(|s| s.ty == k.ty) {
                Some(s) => s.descriptor_count += n,
                None => sizes.push(vk::DescriptorPoolSize {
                    ty: k.ty,
                    descriptor_count: n,
                }),
            }
        }
        if sizes.is_empty() {
            sizes.push(vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER,
                descriptor_count: 1,
            });
        }
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: valid device.
        let pool = unsafe { ctx.device.create_descriptor_pool(&info, None) }
            .vk("vkCreateDescriptorPool")?;
        let layouts = [layout.set_layouts[set as usize]];
        // A runtime-sized array (always the set's last binding: shader-reflect checks that) gets
        // its full capacity; it is partially bound, so unused slots need no descriptor.
        let variable = [super::pipeline::BINDLESS_MAX];
        let mut variable_info = vk::DescriptorSetVariableDescriptorCountAllocateInfo::default()
            .descriptor_counts(&variable);
        let mut alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        if keys.iter().any(|k| k.count == 0) {
            alloc = alloc.push_next(&mut variable_info);
        }
        // SAFETY: the pool was sized for this layout.
        let raw = match unsafe { ctx.device.allocate_descriptor_sets(&alloc) } {
            Ok(s) => s[0],
            Err(e) => {
                // SAFETY: nothing was allocated.
                unsafe { ctx.device.destroy_descriptor_pool(pool, None) };
                return Err(GpuError::Vulkan {
                    what: "vkAllocateDescriptorSets",
                    result: e,
                });
            }
        };
        ctx.set_name(pool, &format!("{name} pool"));
        ctx.set_name(raw, name);
        Ok(DescriptorSet {
            ctx: ctx.clone(),
            pool,
            raw,
            set,
            keys,
            name: name.into(),
        })
    }

    fn expect(&self, binding: u32, ty: vk::DescriptorType) -> GpuResult<()> {
        match self.keys.iter().find(|k| k.binding == binding) {
            Some(k) if k.ty == ty => Ok(()),
            Some(k) => Err(GpuError::Invalid(format!(
                "{}: set {} binding {binding} is {:?} in the shader, written as {ty:?}",
                self.name, self.set, k.ty
            ))),
            None => Err(GpuError::Invalid(format!(
                "{}: the shader has no set {} binding {binding}",
                self.name, self.set
            ))),
        }
    }

    pub fn has_binding(&self, binding: u32) -> bool {
        self.keys.iter().any(|k| k.binding == binding)
    }

    pub fn write_buffer(&self, binding: u32, buffer: &Buffer) -> GpuResult<()> {
        let ty = self
            .keys
            .iter()
            .find(|k| k.binding == binding)
            .map(|k| k.ty)
            .unwrap_or(vk::DescriptorType::STORAGE_BUFFER);
        if ty != vk::DescriptorType::UNIFORM_BUFFER {
            self.expect(binding, vk::DescriptorType::STORAGE_BUFFER)?;
        }
        let info = [buffer.descriptor()];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.raw)
            .dst_binding(binding)
            .descriptor_type(ty)
            .buffer_info(&info);
        // SAFETY: the binding's type was checked against the layout.
        unsafe { self.ctx.device.update_descriptor_sets(&[write], &[]) };
        Ok(())
    }

    pub fn write_storage_image(&self, binding: u32, image: &Image) -> GpuResult<()> {
        self.expect(binding, vk::DescriptorType::STORAGE_IMAGE)?;
        let info = [vk::DescriptorImageInfo::default()
            .image_view(image.view)
            .image_layout(vk::ImageLayout::GENERAL)];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.raw)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            .image_info(&info);
        // SAFETY: checked against the layout.
        unsafe { self.ctx.device.update_descriptor_sets(&[write], &[]) };
        Ok(())
    }

    /// Writes combined image samplers (images in SHADER_READ_ONLY_OPTIMAL) into array elements
    /// `first..first + images.len()` of `binding`.
    pub fn write_sampled_images(
        &self,
        binding: u32,
        first: u32,
        images: &[(vk::ImageView, vk::Sampler)],
    ) -> GpuResult<()> {
        self.expect(binding, vk::DescriptorType::COMBINED_IMAGE_SAMPLER)?;
        if images.is_empty() {
            return Ok(());
        }
        let capacity = self
            .keys
            .iter()
            .find(|k| k.binding == binding)
            .map(|k| {
                if k.count == 0 {
                    super::pipeline::BINDLESS_MAX
                } else {
                    k.count
                }
            })
            .unwrap_or(0);
        if first as usize + images.len() > capacity as usize {
            return Err(GpuError::Invalid(format!(
                "{}: {} images at element {first} overflow set {} binding {binding} ({capacity} elements)",
                self.name,
                images.len(),
                self.set
            )));
        }
        let info: Vec<vk::DescriptorImageInfo> = images
            .iter()
            .map(|&(view, sampler)| {
                vk::DescriptorImageInfo::default()
                    .image_view(view)
                    .sampler(sampler)
                    .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
            })
            .collect();
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.raw)
            .dst_binding(binding)
            .dst_array_element(first)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&info);
        // SAFETY: checked against the layout and its capacity.
        unsafe { self.ctx.device.update_descriptor_sets(&[write], &[]) };
        Ok(())
    }

    pub fn write_acceleration_structure(
        &self,
        binding: u32,
        tlas: &AccelerationStructure,
    ) -> GpuResult<()> {
        self.expect(binding, vk::DescriptorType::ACCELERATION_STRUCTURE_KHR)?;
        let handles = [tlas.raw];
        let mut as_info = vk::WriteDescriptorSetAccelerationStructureKHR::default()
            .acceleration_structures(&handles);
        let mut write = vk::WriteDescriptorSet::default()
            .dst_set(self.raw)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::ACCELERATION_STRUCTURE_KHR)
            .push_next(&mut as_info);
        write.descriptor_count = 1;
        // SAFETY: checked against the layout.
        unsafe { self.ctx.device.update_descriptor_sets(&[write], &[]) };
        Ok(())
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no submission using the set is in flight.
        unsafe { self.ctx.device.destroy_descriptor_pool(self.pool, None) };
    }
}

// Descriptors written by binding name (bind), the per-frame ring (dynamic) and the static
// groups with a bindless array (groups).
pub mod bind;
pub mod dynamic;
pub mod groups;

pub use bind::{write_named, Descriptor};
pub use dynamic::DynamicDescriptors;
pub use groups::{BoundSet, StaticDescriptors};
