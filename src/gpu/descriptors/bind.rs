//! Writing a descriptor set by binding name. Names, sets, binding numbers and descriptor types
//! all come from the reflected layout, so a pass says `("camera", uniform)` and never a set or
//! binding index; a name the shader does not have, a descriptor of the wrong type, or a binding
//! left unwritten is an error naming the pipeline and the binding.

use crate::gpu::context::Context;
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::uniforms::UniformBinding;
use ash::vk;

/// A resolved descriptor: what one binding points at.
#[derive(Clone, Copy, Debug)]
pub enum Descriptor {
    Uniform(UniformBinding),
    StorageBuffer(vk::DescriptorBufferInfo),
    /// A storage image view, in GENERAL layout.
    StorageImage(vk::ImageView),
    /// A combined image sampler, in the given layout.
    Sampled(vk::ImageView, vk::Sampler, vk::ImageLayout),
    Accel(vk::AccelerationStructureKHR),
}

impl Descriptor {
    pub fn ty(&self) -> vk::DescriptorType {
        match self {
            Descriptor::Uniform(_) => vk::DescriptorType::UNIFORM_BUFFER,
            Descriptor::StorageBuffer(_) => vk::DescriptorType::STORAGE_BUFFER,
            Descriptor::StorageImage(_) => vk::DescriptorType::STORAGE_IMAGE,
            Descriptor::Sampled(..) => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            Descriptor::Accel(_) => vk::DescriptorType::ACCELERATION_STRUCTURE_KHR,
        }
    }
}

/// The (set, binding, type) of `name` in `layout`.
pub fn resolve(
    layout: &PipelineLayout,
    what: &str,
    name: &str,
) -> GpuResult<(u32, u32, vk::DescriptorType)> {
    let b = layout.reflected.binding_by_name(name).ok_or_else(|| {
        let known: Vec<&str> = layout.reflected.bindings.iter().map(|b| &*b.name).collect();
        GpuError::Invalid(format!(
            "{what}: the shader has no binding named '{name}' (it has: {})",
            known.join(", ")
        ))
    })?;
    Ok((
        b.set,
        b.binding,
        crate::gpu::pipeline::descriptor_type(b.kind),
    ))
}

/// Writes every binding of set `set` of `layout` into `raw` from `(name, descriptor)` pairs
/// (pairs naming other sets are ignored). Runtime-sized arrays are left to their owner.
pub fn write_named(
    ctx: &Context,
    layout: &PipelineLayout,
    set: u32,
    raw: vk::DescriptorSet,
    what: &str,
    named: &[(&str, Descriptor)],
) -> GpuResult<()> {
    let keys = layout
        .sets
        .get(set as usize)
        .ok_or_else(|| GpuError::Invalid(format!("{what}: the pipeline has no set {set}")))?;
    let mut chosen: Vec<(u32, Descriptor)> = Vec::new();
    for &(name, d) in named {
        let (s, binding, ty) = resolve(layout, what, name)?;
        if s != set {
            continue;
        }
        if ty != d.ty() {
            return Err(GpuError::Invalid(format!(
                "{what}: '{name}' (set {set} binding {binding}) is {ty:?} in the shader, bound as {:?}",
                d.ty()
            )));
        }
        if chosen.iter().any(|(b, _)| *b == binding) {
            return Err(GpuError::Invalid(format!("{what}: '{name}' bound twice")));
        }
        chosen.push((binding, d));
    }
    for k in keys.iter().filter(|k| k.count > 0) {
        if !chosen.iter().any(|(b, _)| *b == k.binding) {
            let name = layout
                .reflected
                .binding(set, k.binding)
                .map(|b| b.name.to_string())
                .unwrap_or_default();
            return Err(GpuError::Invalid(format!(
                "{what}: set {set} binding {} '{name}' is not bound",
                k.binding
            )));
        }
    }
    // Infos first: the writes point into them.
    let mut buffers = Vec::new();
    let mut images = Vec::new();
    let mut accels = Vec::new();
    for (_, d) in &chosen {
        match *d {
            Descriptor::Uniform(u) => buffers.push([u.descriptor()]),
            Descriptor::StorageBuffer(b) => buffers.push([b]),
            Descriptor::StorageImage(view) => images.push([vk::DescriptorImageInfo::default()
                .image_view(view)
                .image_layout(vk::ImageLayout::GENERAL)]),
            Descriptor::Sampled(view, sampler, layout) => {
                images.push([vk::DescriptorImageInfo::default()
                    .image_view(view)
                    .sampler(sampler)
                    .image_layout(layout)])
            }
            Descriptor::Accel(a) => accels.push([a]),
        }
    }
    let mut accel_infos: Vec<_> = accels
        .iter()
        .map(|a| {
            vk::WriteDescriptorSetAccelerationStructureKHR::default().acceleration_structures(a)
        })
        .collect();
    let (mut bi, mut ii) = (0, 0);
    let mut accel_iter = accel_infos.iter_mut();
    let mut writes = Vec::with_capacity(chosen.len());
    for (binding, d) in &chosen {
        let w = vk::WriteDescriptorSet::default()
            .dst_set(raw)
            .dst_binding(*binding)
            .descriptor_type(d.ty());
        let w = match d {
            Descriptor::Uniform(_) | Descriptor::StorageBuffer(_) => {
                bi += 1;
                w.buffer_info(&buffers[bi - 1])
            }
            Descriptor::StorageImage(_) | Descriptor::Sampled(..) => {
                ii += 1;
                w.image_info(&images[ii - 1])
            }
            Descriptor::Accel(_) => {
                let info = accel_iter
                    .next()
                    .expect("one acceleration-structure info per Accel descriptor");
                let mut w = w.push_next(info);
                w.descriptor_count = 1;
                w
            }
        };
        writes.push(w);
    }
    // SAFETY: every write's type matches the reflected layout the set was allocated with.
    unsafe { ctx.device.update_descriptor_sets(&writes, &[]) };
    Ok(())
}
