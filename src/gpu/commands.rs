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

impl Recorder {
    pub fn new(ctx: &Arc<Context>, name: &str) -> GpuResult<Recorder> {
        let device = &ctx.device;
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid device.
        let pool =
            unsafe { device.create_command_pool(&pool_info, None) }.vk("vkCreateCommandPool")?;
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

/// A global memory barrier between two stages, for the places where per-resource barriers buy nothing.
pub fn memory_barrier(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    src_stage: vk::PipelineStageFlags,
    src_access: vk::AccessFlags,
    dst_stage: vk::PipelineStageFlags,
    dst_access: vk::AccessFlags,
) {
    let barrier = [vk::MemoryBarrier::default()
        .src_access_mask(src_access)
        .dst_access_mask(dst_access)];
    // SAFETY: recording command buffer.
    unsafe {
        ctx.device.cmd_pipeline_barrier(
            cmd,
            src_stage,
            dst_stage,
            vk::DependencyFlags::empty(),
            &barrier,
            &[],
            &[],
        )
    };
}

/// Transitions a whole colour image between layouts.
#[allow(clippy::too_many_arguments)]
pub fn image_barrier(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    old: vk::ImageLayout,
    new: vk::ImageLayout,
    src_stage: vk::PipelineStageFlags,
    src_access: vk::AccessFlags,
    dst_stage: vk::PipelineStageFlags,
    dst_access: vk::AccessFlags,
) {
    let barrier = [vk::ImageMemoryBarrier::default()
        .old_layout(old)
        .new_layout(new)
        .src_access_mask(src_access)
        .dst_access_mask(dst_access)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(super::memory::color_range())];
    // SAFETY: recording command buffer.
    unsafe {
        ctx.device.cmd_pipeline_barrier(
            cmd,
            src_stage,
            dst_stage,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &barrier,
        )
    };
}
