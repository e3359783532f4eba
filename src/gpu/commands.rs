//! Command buffers, submission and fences.

use super::context::Context;
use super::error::{GpuError, GpuResult, VkContext};
use ash::vk;
use std::sync::Arc;

/// A primary command buffer with its own pool and fence, reused across submissions. Owning the
/// pool makes a recorder independent of every other: Vulkan requires pools to be externally
/// synchronised, and no two recorders share one.
pub struct Recorder {
    ctx: Arc<Context>,
    pool: vk::CommandPool,
    pub cmd: vk::CommandBuffer,
    fence: vk::Fence,
}

/// A command pool that is destroyed when dropped (its owner waits for what it recorded first).
pub struct CommandPool {
    ctx: Arc<Context>,
    pub raw: vk::CommandPool,
}

impl CommandPool {
    pub fn new(
        ctx: &Arc<Context>,
        flags: vk::CommandPoolCreateFlags,
        name: &str,
    ) -> GpuResult<CommandPool> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family)
            .flags(flags);
        // SAFETY: plain object creation.
        let raw =
            unsafe { ctx.device.create_command_pool(&info, None) }.vk("vkCreateCommandPool")?;
        ctx.set_name(raw, name);
        Ok(CommandPool {
            ctx: ctx.clone(),
            raw,
        })
    }
}

impl Drop for CommandPool {
    fn drop(&mut self) {
        // SAFETY: the owner waited for every command buffer of the pool to complete.
        unsafe { self.ctx.device.destroy_command_pool(self.raw, None) };
    }
}

/// A command pool with one primary command buffer and an unsignalled fence, all named after
/// `name`. On failure nothing is left behind.
pub fn command_pool_with_buffer(
    ctx: &Context,
    flags: vk::CommandPoolCreateFlags,
    name: &str,
) -> GpuResult<(vk::CommandPool, vk::CommandBuffer, vk::Fence)> {
    let device = &ctx.device;
    let pool_info = vk::CommandPoolCreateInfo::default()
        .queue_family_index(ctx.queue_family)
        .flags(flags);
    // SAFETY: valid device.
    let pool = unsafe { device.create_command_pool(&pool_info, None) }.vk("vkCreateCommandPool")?;
    let info = vk::CommandBufferAllocateInfo::default()
        .command_pool(pool)
        .level(vk::CommandBufferLevel::PRIMARY)
        .command_buffer_count(1);
    // SAFETY: valid pool and device; on failure the pool (and its buffers) is destroyed.
    let made = unsafe {
        device
            .allocate_command_buffers(&info)
            .vk("vkAllocateCommandBuffers")
            .and_then(|cmds| {
                let fence = device
                    .create_fence(&vk::FenceCreateInfo::default(), None)
                    .vk("vkCreateFence")?;
                Ok((cmds[0], fence))
            })
    };
    let (cmd, fence) = match made {
        Ok(v) => v,
        Err(e) => {
            // SAFETY: nothing from the pool was submitted.
            unsafe { device.destroy_command_pool(pool, None) };
            return Err(e);
        }
    };
    ctx.set_name(pool, &format!("{name} pool"));
    ctx.set_name(cmd, name);
    ctx.set_name(fence, &format!("{name} fence"));
    Ok((pool, cmd, fence))
}

impl Recorder {
    pub fn new(ctx: &Arc<Context>, name: &str) -> GpuResult<Recorder> {
        let (pool, cmd, fence) =
            command_pool_with_buffer(ctx, vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER, name)?;
        Ok(Recorder {
            ctx: ctx.clone(),
            pool,
            cmd,
            fence,
        })
    }

    pub fn begin(&self) -> GpuResult<vk::CommandBuffer> {
        let info = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the buffer is not in flight (submit_and_wait returned before any new begin).
        unsafe {
            self.ctx
                .device
                .reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty())
                .vk("vkResetCommandBuffer")?;
            self.ctx
                .device
                .begin_command_buffer(self.cmd, &info)
                .vk("vkBeginCommandBuffer")?;
        }
        Ok(self.cmd)
    }

    /// Ends, submits and waits for the GPU to finish.
    pub fn submit_and_wait(&self) -> GpuResult<()> {
        let device = &self.ctx.device;
        // SAFETY: recording began in `begin`; the fence is unsignalled; the queue lock serialises
        // vkQueueSubmit, which requires external synchronisation of the queue.
        unsafe {
            device
                .end_command_buffer(self.cmd)
                .vk("vkEndCommandBuffer")?;
            let cmds = [self.cmd];
            let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
            {
                let queue = self
                    .ctx
                    .queue
                    .lock()
                    .map_err(|_| GpuError::Invalid("queue lock poisoned".into()))?;
                device
                    .queue_submit(*queue, &submit, self.fence)
                    .vk("vkQueueSubmit")?;
            }
            device
                .wait_for_fences(&[self.fence], true, u64::MAX)
                .vk("vkWaitForFences")?;
            device.reset_fences(&[self.fence]).vk("vkResetFences")?;
        }
        Ok(())
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        // SAFETY: submit_and_wait leaves nothing in flight.
        unsafe {
            self.ctx.device.destroy_fence(self.fence, None);
            self.ctx.device.destroy_command_pool(self.pool, None);
        }
    }
}

/// Records `f` into a fresh command buffer, submits it and waits.
pub fn one_shot(ctx: &Arc<Context>, f: impl FnOnce(vk::CommandBuffer)) -> GpuResult<()> {
    let rec = Recorder::new(ctx, "one-shot")?;
    let cmd = rec.begin()?;
    f(cmd);
    rec.submit_and_wait()
}

/// One side of a barrier: pipeline stages and the memory accesses made there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Access {
    pub stage: vk::PipelineStageFlags,
    pub access: vk::AccessFlags,
}

impl Access {
    pub const fn new(stage: vk::PipelineStageFlags, access: vk::AccessFlags) -> Access {
        Access { stage, access }
    }

    /// Both sides together (for example "after any compute write or transfer write").
    pub const fn and(self, other: Access) -> Access {
        Access {
            stage: vk::PipelineStageFlags::from_raw(self.stage.as_raw() | other.stage.as_raw()),
            access: vk::AccessFlags::from_raw(self.access.as_raw() | other.access.as_raw()),
        }
    }

    /// Every write by any earlier command, including earlier submissions on the queue.
    pub const ANY_WRITE: Access = Access::new(
        vk::PipelineStageFlags::ALL_COMMANDS,
        vk::AccessFlags::MEMORY_WRITE,
    );
    pub const HOST_READ: Access =
        Access::new(vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ);
    pub const TRANSFER_READ: Access = Access::new(
        vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::TRANSFER_READ,
    );
    pub const TRANSFER_WRITE: Access = Access::new(
        vk::PipelineStageFlags::TRANSFER,
        vk::AccessFlags::TRANSFER_WRITE,
    );
    pub const COMPUTE_WRITE: Access = Access::new(
        vk::PipelineStageFlags::COMPUTE_SHADER,
        vk::AccessFlags::SHADER_WRITE,
    );
    pub const COMPUTE_READ_WRITE: Access = Access::new(
        vk::PipelineStageFlags::COMPUTE_SHADER,
        vk::AccessFlags::from_raw(
            vk::AccessFlags::SHADER_READ.as_raw() | vk::AccessFlags::SHADER_WRITE.as_raw(),
        ),
    );
    /// Ray queries read acceleration structures through their own access type.
    pub const COMPUTE_RAY_QUERY: Access = Access::new(
        vk::PipelineStageFlags::COMPUTE_SHADER,
        vk::AccessFlags::ACCELERATION_STRUCTURE_READ_KHR,
    );
    pub const AS_BUILD_WRITE: Access = Access::new(
        vk::PipelineStageFlags::ACCELERATION_STRUCTURE_BUILD_KHR,
        vk::AccessFlags::ACCELERATION_STRUCTURE_WRITE_KHR,
    );
    pub const AS_BUILD_READ: Access = Access::new(
        vk::PipelineStageFlags::ACCELERATION_STRUCTURE_BUILD_KHR,
        vk::AccessFlags::ACCELERATION_STRUCTURE_READ_KHR,
    );
    /// A build reading its vertex, index or instance buffers.
    pub const AS_BUILD_INPUT: Access = Access::new(
        vk::PipelineStageFlags::ACCELERATION_STRUCTURE_BUILD_KHR,
        vk::AccessFlags::SHADER_READ,
    );
}

/// A global memory barrier: everything in `src` happens and is visible before anything in `dst`.
pub fn memory_barrier(ctx: &Context, cmd: vk::CommandBuffer, src: Access, dst: Access) {
    let barrier = [vk::MemoryBarrier::default()
        .src_access_mask(src.access)
        .dst_access_mask(dst.access)];
    // SAFETY: recording command buffer.
    unsafe {
        ctx.device.cmd_pipeline_barrier(
            cmd,
            src.stage,
            dst.stage,
            vk::DependencyFlags::empty(),
            &barrier,
            &[],
            &[],
        )
    };
}

/// A whole colour image's layout transition, ordered between `src` and `dst`.
pub fn image_barrier(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    old: vk::ImageLayout,
    new: vk::ImageLayout,
    src: Access,
    dst: Access,
) {
    let barrier = [vk::ImageMemoryBarrier::default()
        .old_layout(old)
        .new_layout(new)
        .src_access_mask(src.access)
        .dst_access_mask(dst.access)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(super::memory::color_range())];
    // SAFETY: recording command buffer.
    unsafe {
        ctx.device.cmd_pipeline_barrier(
            cmd,
            src.stage,
            dst.stage,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &barrier,
        )
    };
}
