//! The Vulkan side of transients: each memory group of a plan is one vk-mem allocation made with
//! the group's combined requirement, and every physical image or buffer of the group is created
//! and bound at its planned offset, so resources whose lifetimes do not overlap share bytes.
//! Image views are made from the declared uses, one per kind (sampled, storage, attachment),
//! each restricted to that use's usage flag.

use super::access::{Sync, ViewKind};
use super::plan::Plan;
use super::pool::{MemoryKey, PhysicalKey};
use super::resource::{aspect_of, ImageDesc, TransientDesc};
use super::schedule::Usage;
use super::transient::{estimate_requirement, MemoryRequirement};
use crate::gpu::error::{GpuError, GpuResult, VkContext};
use crate::gpu::Context;
use ash::vk;
use std::sync::Arc;
use vk_mem::Alloc;

/// What makes a memory group, with everything bound in it, reusable by a later frame: the
/// allocation's key and each member's key and offset.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct GroupKey {
    pub memory: MemoryKey,
    pub members: Vec<(PhysicalKey, u64)>,
}

impl GroupKey {
    pub fn of(plan: &Plan, group: usize) -> GroupKey {
        let g = &plan.groups[group];
        GroupKey {
            memory: MemoryKey::of(g),
            members: g
                .members
                .iter()
                .map(|&p| (PhysicalKey::of(&plan.physical[p]), plan.physical[p].offset))
                .collect(),
        }
    }
}

/// One physical image or buffer bound in a group.
pub struct VkPhysical {
    pub image: vk::Image,
    pub buffer: vk::Buffer,
    pub desc: TransientDesc,
    pub views: Vec<(ViewKind, vk::ImageView)>,
}

/// A memory group with its members, alive across frames through the transient pool.
pub struct VkGroup {
    ctx: Arc<Context>,
    allocation: Option<vk_mem::Allocation>,
    /// In the order of the plan group's `members`.
    pub members: Vec<VkPhysical>,
    /// What the last frame that used the group left to wait for: the next frame's first use of
    /// any member orders after it.
    pub exit: Sync,
}

// SAFETY: Vulkan handles and a vk-mem allocation, used from one thread at a time by the owner.
unsafe impl Send for VkGroup {}

fn image_info(desc: &ImageDesc, usage: vk::ImageUsageFlags) -> vk::ImageCreateInfo<'static> {
    vk::ImageCreateInfo::default()
        .image_type(vk::ImageType::TYPE_2D)
        .format(desc.format)
        .extent(vk::Extent3D {
            width: desc.width,
            height: desc.height,
            depth: 1,
        })
        .mip_levels(desc.mip_levels.max(1))
        .array_layers(desc.array_layers.max(1))
        .samples(vk::SampleCountFlags::TYPE_1)
        .tiling(vk::ImageTiling::OPTIMAL)
        .usage(usage)
        .sharing_mode(vk::SharingMode::EXCLUSIVE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
}

fn buffer_info(size: u64, usage: vk::BufferUsageFlags) -> vk::BufferCreateInfo<'static> {
    vk::BufferCreateInfo::default()
        .size(size.max(4))
        .usage(usage)
        .sharing_mode(vk::SharingMode::EXCLUSIVE)
}

/// The whole image, every aspect its format has.
pub fn full_range(desc: &ImageDesc) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default()
        .aspect_mask(aspect_of(desc.format))
        .base_mip_level(0)
        .level_count(desc.mip_levels.max(1))
        .base_array_layer(0)
        .layer_count(desc.array_layers.max(1))
}

/// Vulkan's memory requirement for a transient, asked of a short-lived resource made with the
/// same description and usage (works on any Vulkan version, unlike the maintenance4 queries).
pub fn query_requirement(
    ctx: &Context,
    desc: &TransientDesc,
    usage: &Usage,
) -> GpuResult<MemoryRequirement> {
    let device = &ctx.device;
    // SAFETY: the probe resources are never bound or used, and destroyed at once.
    let req = unsafe {
        match desc {
            TransientDesc::Image(i) => {
                let image = device
                    .create_image(&image_info(i, usage.image), None)
                    .vk("vkCreateImage (requirement probe)")?;
                let r = device.get_image_memory_requirements(image);
                device.destroy_image(image, None);
                r
            }
            TransientDesc::Buffer(b) => {
                let buffer = device
                    .create_buffer(&buffer_info(b.size, usage.buffer), None)
                    .vk("vkCreateBuffer (requirement probe)")?;
                let r = device.get_buffer_memory_requirements(buffer);
                device.destroy_buffer(buffer, None);
                r
            }
        }
    };
    Ok(MemoryRequirement {
        size: req.size,
        alignment: req.alignment.max(1),
        memory_type_bits: req.memory_type_bits,
    })
}

/// `query_requirement`, or the estimate when the query fails (the plan stays valid: real
/// creation re-checks sizes and fails loudly).
pub fn requirement_or_estimate(
    ctx: &Context,
    desc: &TransientDesc,
    usage: &Usage,
) -> MemoryRequirement {
    query_requirement(ctx, desc, usage).unwrap_or_else(|e| {
        log::warn!("transient requirement query failed ({e}); estimating");
        estimate_requirement(desc, usage)
    })
}

impl VkGroup {
    /// Allocates plan group `group` and creates and binds its members. `name` names a physical
    /// resource for debug labels.
    pub fn create(
        ctx: &Arc<Context>,
        plan: &Plan,
        group: usize,
        name: impl Fn(usize) -> String,
    ) -> GpuResult<VkGroup> {
        let g = &plan.groups[group];
        let requirements = vk::MemoryRequirements {
            size: g.size,
            alignment: g.alignment,
            memory_type_bits: g.memory_type_bits,
        };
        let info = vk_mem::AllocationCreateInfo {
            usage: vk_mem::MemoryUsage::Unknown,
            preferred_flags: vk::MemoryPropertyFlags::DEVICE_LOCAL,
            ..Default::default()
        };
        // SAFETY: a plain allocation; members are bound to it below.
        let allocation = unsafe { ctx.allocator().allocate_memory(&requirements, &info) }
            .vk("vmaAllocateMemory (transient group)")?;
        let mut out = VkGroup {
            ctx: ctx.clone(),
            allocation: Some(allocation),
            members: Vec::new(),
            exit: Sync::NONE,
        };
        // Members are pushed as they are made, so Drop destroys a partial group on error.
        for &p in &g.members {
            let member = out.create_member(plan, p, &name(p))?;
            out.members.push(member);
        }
        Ok(out)
    }

    fn create_member(&mut self, plan: &Plan, p: usize, name: &str) -> GpuResult<VkPhysical> {
        let phys = &plan.physical[p];
        let ctx = self.ctx.clone();
        let device = &ctx.device;
        let allocation = self
            .allocation
            .as_ref()
            .ok_or_else(|| GpuError::Invalid("transient group without memory".into()))?;
        let mut member = VkPhysical {
            image: vk::Image::null(),
            buffer: vk::Buffer::null(),
            desc: phys.desc,
            views: Vec::new(),
        };
        match &phys.desc {
            TransientDesc::Image(desc) => {
                // SAFETY: valid create info; bound once, at an offset the plan aligned.
                unsafe {
                    member.image = device
                        .create_image(&image_info(desc, phys.usage.image), None)
                        .vk("vkCreateImage (transient)")?;
                    ctx.set_name(member.image, name);
                    let result = self
                        .ctx
                        .allocator()
                        .bind_image_memory2(allocation, phys.offset, member.image, std::ptr::null())
                        .vk("vmaBindImageMemory2 (transient)");
                    if let Err(e) = result {
                        device.destroy_image(member.image, None);
                        return Err(e);
                    }
                }
                for &kind in &phys.usage.views {
                    match make_view(&ctx, member.image, desc, kind, name) {
                        Ok(v) => member.views.push((kind, v)),
                        Err(e) => {
                            destroy_member(&ctx, &member);
                            return Err(e);
                        }
                    }
                }
            }
            TransientDesc::Buffer(b) => {
                // SAFETY: as above.
                unsafe {
                    member.buffer = device
                        .create_buffer(&buffer_info(b.size, phys.usage.buffer), None)
                        .vk("vkCreateBuffer (transient)")?;
                    ctx.set_name(member.buffer, name);
                    let result = self
                        .ctx
                        .allocator()
                        .bind_buffer_memory2(
                            allocation,
                            phys.offset,
                            member.buffer,
                            std::ptr::null(),
                        )
                        .vk("vmaBindBufferMemory2 (transient)");
                    if let Err(e) = result {
                        device.destroy_buffer(member.buffer, None);
                        return Err(e);
                    }
                }
            }
        }
        Ok(member)
    }
}

/// A view for one kind of use, restricted to that use's usage flag.
fn make_view(
    ctx: &Context,
    image: vk::Image,
    desc: &ImageDesc,
    kind: ViewKind,
    name: &str,
) -> GpuResult<vk::ImageView> {
    let usage = match kind {
        ViewKind::Sampled => vk::ImageUsageFlags::SAMPLED,
        ViewKind::Storage => vk::ImageUsageFlags::STORAGE,
        ViewKind::ColorAttachment => vk::ImageUsageFlags::COLOR_ATTACHMENT,
        ViewKind::DepthAttachment => vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
    };
    let mut usage_info = vk::ImageViewUsageCreateInfo::default().usage(usage);
    let view_type = if desc.array_layers > 1 {
        vk::ImageViewType::TYPE_2D_ARRAY
    } else {
        vk::ImageViewType::TYPE_2D
    };
    let info = vk::ImageViewCreateInfo::default()
        .image(image)
        .view_type(view_type)
        .format(desc.format)
        .subresource_range(full_range(desc))
        .push_next(&mut usage_info);
    // SAFETY: the image is valid and bound.
    let view = unsafe { ctx.device.create_image_view(&info, None) }.vk("vkCreateImageView")?;
    ctx.set_name(view, &format!("{name} {kind:?} view"));
    Ok(view)
}

fn destroy_member(ctx: &Context, m: &VkPhysical) {
    // SAFETY: the owner guarantees no frame in flight uses the member.
    unsafe {
        for &(_, v) in &m.views {
            ctx.device.destroy_image_view(v, None);
        }
        if m.image != vk::Image::null() {
            ctx.device.destroy_image(m.image, None);
        }
        if m.buffer != vk::Buffer::null() {
            ctx.device.destroy_buffer(m.buffer, None);
        }
    }
}

impl Drop for VkGroup {
    fn drop(&mut self) {
        for m in &self.members {
            destroy_member(&self.ctx, m);
        }
        if let Some(mut a) = self.allocation.take() {
            // SAFETY: every resource bound to the memory was destroyed above.
            unsafe { self.ctx.allocator().free_memory(&mut a) };
        }
    }
}
