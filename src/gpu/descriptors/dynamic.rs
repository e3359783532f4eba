//! The per-frame descriptor ring over `alloc::DescriptorRing`: one slot of descriptor pools per
//! frame in flight. Sets for bindings that change every frame (a pass's transient images, this
//! frame's uniform offsets) are allocated from the frame's slot and never freed one by one:
//! when the slot comes round again its frame has completed (the ring checks), and its pools
//! are reset whole.

use crate::gpu::alloc::DescriptorRing;
use crate::gpu::context::Context;
use crate::gpu::error::{GpuError, GpuResult, VkContext};
use ash::vk;
use std::sync::Arc;

/// Every descriptor type a ring set may hold; each pool has `pool_size` of each.
const TYPES: [vk::DescriptorType; 6] = [
    vk::DescriptorType::UNIFORM_BUFFER,
    vk::DescriptorType::STORAGE_BUFFER,
    vk::DescriptorType::STORAGE_IMAGE,
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
    vk::DescriptorType::SAMPLED_IMAGE,
    vk::DescriptorType::ACCELERATION_STRUCTURE_KHR,
];

pub struct DynamicDescriptors {
    ctx: Arc<Context>,
    ring: DescriptorRing,
    /// Per slot, its pools in the order the ring numbers them.
    pools: Vec<Vec<vk::DescriptorPool>>,
    slot: usize,
    allocated: u64,
}

impl DynamicDescriptors {
    /// `pool_size`: descriptors (and sets) per pool.
    pub fn new(ctx: &Arc<Context>, frames_in_flight: usize, pool_size: u32) -> DynamicDescriptors {
        DynamicDescriptors {
            ctx: ctx.clone(),
            ring: DescriptorRing::new(frames_in_flight, pool_size),
            pools: vec![Vec::new(); frames_in_flight.max(1)],
            slot: 0,
            allocated: 0,
        }
    }

    /// Starts `frame`; `completed` is the newest completed frame. The slot's pools are reset.
    pub fn begin_frame(&mut self, frame: u64, completed: Option<u64>) -> GpuResult<()> {
        let slot = self
            .ring
            .begin_frame(frame, completed)
            .map_err(|e| GpuError::Invalid(e.to_string()))?;
        for &pool in &self.pools[slot] {
            // SAFETY: the ring checked that the frame that last used these pools completed.
            unsafe {
                self.ctx
                    .device
                    .reset_descriptor_pool(pool, vk::DescriptorPoolResetFlags::empty())
            }
            .vk("vkResetDescriptorPool")?;
        }
        self.slot = slot;
        Ok(())
    }

    /// A set of `layout` (holding `descriptors` descriptors) for the current frame.
    pub fn allocate(
        &mut self,
        layout: vk::DescriptorSetLayout,
        descriptors: u32,
        name: &str,
    ) -> GpuResult<vk::DescriptorSet> {
        let at = self.ring.allocate(descriptors.max(1));
        if at.new_pool {
            let pool = self.make_pool(at.capacity, at.slot, at.pool)?;
            self.pools[at.slot].push(pool);
        }
        let layouts = [layout];
        let info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.pools[at.slot][at.pool])
            .set_layouts(&layouts);
        // SAFETY: the ring keeps the pool's descriptor count within its size.
        let set = unsafe { self.ctx.device.allocate_descriptor_sets(&info) }
            .vk("vkAllocateDescriptorSets (frame ring)")?[0];
        self.ctx.set_name(set, name);
        self.allocated += 1;
        Ok(set)
    }

    fn make_pool(&self, size: u32, slot: usize, index: usize) -> GpuResult<vk::DescriptorPool> {
        let sizes: Vec<vk::DescriptorPoolSize> = TYPES
            .iter()
            .filter(|&&ty| {
                ty != vk::DescriptorType::ACCELERATION_STRUCTURE_KHR
                    || self.ctx.caps.acceleration_structure
            })
            .map(|&ty| vk::DescriptorPoolSize {
                ty,
                descriptor_count: size,
            })
            .collect();
        // Every set holds at least one descriptor, so `size` sets always suffice.
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(size)
            .pool_sizes(&sizes);
        // SAFETY: valid device and create info.
        let pool = unsafe { self.ctx.device.create_descriptor_pool(&info, None) }
            .vk("vkCreateDescriptorPool (frame ring)")?;
        self.ctx.set_name(
            pool,
            &format!("frame descriptor ring slot {slot} pool {index}"),
        );
        Ok(pool)
    }

    /// Sets allocated since creation.
    pub fn allocated(&self) -> u64 {
        self.allocated
    }

    pub fn pools(&self) -> usize {
        self.pools.iter().map(Vec::len).sum()
    }
}

impl Drop for DynamicDescriptors {
    fn drop(&mut self) {
        for pools in &self.pools {
            for &p in pools {
                // SAFETY: the owner drops the ring after the frames using it completed.
                unsafe { self.ctx.device.destroy_descriptor_pool(p, None) };
            }
        }
    }
}
