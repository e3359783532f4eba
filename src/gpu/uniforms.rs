//! Uniform buffers over the CPU cores in `alloc/`.
//!
//! - `DynamicUniforms`: values that may change every frame, written by the CPU into a ring of
//!   host-visible blocks aligned to minUniformBufferOffsetAlignment. A value whose version has
//!   not changed is written once per frame however many passes bind it. When the ring would
//!   wrap onto bytes a frame in flight still reads it grows into a new block; the old block is
//!   freed when its last frame completes.
//! - `StaticUniforms`: long-lived values in device-local memory, sub-allocated from free lists.
//!   Their initial contents are gathered during the frame and uploaded by `flush` with one
//!   staging copy per block and one barrier for all of them.

use super::alloc::{BlockId, StaticAlloc, StaticPool, UniformRing, UploadBatch, Versioned};
use super::context::Context;
use super::error::GpuResult;
use super::frames::Frames;
use super::memory::{Buffer, Location};
use ash::vk;
use bytemuck::Pod;
use std::collections::HashMap;
use std::sync::Arc;

/// A uniform-buffer range to bind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UniformBinding {
    pub buffer: vk::Buffer,
    pub offset: u64,
    pub range: u64,
}

impl UniformBinding {
    pub fn descriptor(&self) -> vk::DescriptorBufferInfo {
        vk::DescriptorBufferInfo::default()
            .buffer(self.buffer)
            .offset(self.offset)
            .range(self.range)
    }
}

pub struct DynamicUniforms {
    ctx: Arc<Context>,
    ring: UniformRing,
    blocks: HashMap<BlockId, Buffer>,
}

impl DynamicUniforms {
    pub fn new(ctx: &Arc<Context>, block_size: u64) -> DynamicUniforms {
        DynamicUniforms {
            ctx: ctx.clone(),
            ring: UniformRing::new(block_size, ctx.limits.min_uniform_buffer_offset_alignment),
            blocks: HashMap::new(),
        }
    }

    /// Starts `frame`; `completed` is the newest completed frame. Outgrown blocks no frame in
    /// flight uses are freed now.
    pub fn begin_frame(&mut self, frame: u64, completed: Option<u64>) {
        for id in self.ring.begin_frame(frame, completed) {
            self.blocks.remove(&id);
        }
    }

    /// Where `value` lives this frame, writing it there only the first time it is asked for.
    pub fn push<T: Pod + PartialEq>(&mut self, value: &Versioned<T>) -> GpuResult<UniformBinding> {
        let size = std::mem::size_of::<T>() as u64;
        let slot = self.ring.slot(value.key(), size);
        let block = slot.alloc.block;
        if !self.blocks.contains_key(&block) {
            let (_, block_size) = self.ring.ring().current_block();
            let buffer = Buffer::with_alignment(
                &self.ctx,
                block_size,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                Location::Upload,
                self.ring.ring().alignment(),
                &format!("uniform ring block {}", block.0),
            )?;
            self.blocks.insert(block, buffer);
        }
        let buffer = self
            .blocks
            .get_mut(&block)
            .expect("the block's buffer was made above");
        if slot.upload {
            buffer.write(slot.alloc.offset, std::slice::from_ref(value.get()))?;
        }
        Ok(UniformBinding {
            buffer: buffer.raw,
            offset: slot.alloc.offset,
            range: size,
        })
    }

    /// (uploads, bindings served from an upload made earlier in the same frame).
    pub fn stats(&self) -> (u64, u64) {
        self.ring.stats()
    }

    /// Host-visible bytes held by ring blocks.
    pub fn capacity(&self) -> u64 {
        self.ring.ring().blocks().iter().map(|b| b.1).sum()
    }
}

/// A static uniform value: where it lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StaticUniform {
    alloc: StaticAlloc,
    size: u64,
}

pub struct StaticUniforms {
    ctx: Arc<Context>,
    pool: StaticPool,
    blocks: HashMap<BlockId, Buffer>,
    batch: UploadBatch,
}

impl StaticUniforms {
    pub fn new(ctx: &Arc<Context>, block_size: u64) -> StaticUniforms {
        StaticUniforms {
            ctx: ctx.clone(),
            pool: StaticPool::new(block_size, ctx.limits.min_uniform_buffer_offset_alignment),
            blocks: HashMap::new(),
            batch: UploadBatch::default(),
        }
    }

    /// Allocates room for `value` and queues it as the initial contents (uploaded by the next
    /// `flush`). Static values are never rewritten in place: the bytes are fresh, or were freed
    /// after the last frame reading them completed, so the upload needs no barrier before it.
    /// To change a value, allocate a new one and `free` the old.
    pub fn allocate<T: Pod>(&mut self, value: &T, name: &str) -> GpuResult<StaticUniform> {
        let size = std::mem::size_of::<T>() as u64;
        let (alloc, new_block) = self.pool.allocate(size);
        if let Some((id, block_size)) = new_block {
            let buffer = Buffer::new(
                &self.ctx,
                block_size,
                // TRANSFER_SRC: tests and captures read the values back.
                vk::BufferUsageFlags::UNIFORM_BUFFER
                    | vk::BufferUsageFlags::TRANSFER_DST
                    | vk::BufferUsageFlags::TRANSFER_SRC,
                Location::Gpu,
                &format!("static uniforms block {} ({name}, ...)", id.0),
            )?;
            self.blocks.insert(id, buffer);
        }
        self.batch.push(alloc, bytemuck::bytes_of(value));
        Ok(StaticUniform { alloc, size })
    }

    pub fn binding(&self, uniform: StaticUniform) -> Option<UniformBinding> {
        let buffer = self.blocks.get(&uniform.alloc.block)?;
        Some(UniformBinding {
            buffer: buffer.raw,
            offset: uniform.alloc.offset,
            range: uniform.size,
        })
    }

    /// Frees `uniform` once `last_frame`, the last frame that may read it, completes.
    pub fn free(&mut self, uniform: StaticUniform, last_frame: u64) {
        self.pool.free_after(uniform.alloc, last_frame);
    }

    /// Frames up to `completed` are done.
    pub fn retire(&mut self, completed: u64) {
        self.pool.retire(completed);
    }

    /// Records the gathered uploads into the frame being recorded: one staging buffer (kept
    /// until the frame completes), one copy per destination block, one barrier making them
    /// visible to uniform reads in every shader stage. Returns whether anything was uploaded.
    pub fn flush(&mut self, cmd: vk::CommandBuffer, frames: &mut Frames) -> GpuResult<bool> {
        if self.batch.is_empty() {
            return Ok(false);
        }
        let (data, groups) = self.batch.take();
        let mut staging = Buffer::new(
            &self.ctx,
            data.len() as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            Location::Upload,
            "static uniforms staging",
        )?;
        staging.write(0, &data)?;
        for (block, uploads) in &groups {
            let Some(dst) = self.blocks.get(block) else {
                continue;
            };
            let regions: Vec<vk::BufferCopy> = uploads
                .iter()
                .map(|u| vk::BufferCopy {
                    src_offset: u.src_offset,
                    dst_offset: u.dst_offset,
                    size: u.size,
                })
                .collect();
            // SAFETY: both buffers hold the regions (the pool sized them).
            unsafe {
                self.ctx
                    .device
                    .cmd_copy_buffer(cmd, staging.raw, dst.raw, &regions)
            };
        }
        let barrier = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            .dst_access_mask(vk::AccessFlags2::UNIFORM_READ)];
        // SAFETY: recording command buffer.
        unsafe {
            self.ctx.device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().memory_barriers(&barrier),
            )
        };
        frames.defer(staging);
        Ok(true)
    }
}
