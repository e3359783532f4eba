//! Command buffers, submission and fences.

use super::context::Context;
use super::error::{GpuResult, VkContext};
use ash::vk;
use std::sync::Arc;

/// A primary command buffer with its own fence, reused across submissions.
pub struct Recorder {
    ctx: Arc<Context>,
    pub cmd: vk::CommandBuffer,
    fence: vk::Fence,
}

impl Recorder {
    pub fn new(ctx: &Arc<Context>, name: &str) -> GpuResult<Recorder> {
        let pool = *ctx.command_pool.lock().expect("command pool lock");
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: valid pool; access serialised by the lock.
        let cmd = unsafe { ctx.device.allocate_command_buffers(&info) }
            .vk("vkAllocateCommandBuffers")?[0];
        // SAFETY: valid device.
        let fence = unsafe {
            ctx.device
                .create_fence(&vk::FenceCreateInfo::default(), None)
        }
        .vk("vkCreateFence")?;
        ctx.set_name(cmd, name);
        ctx.set_name(fence, &format!("{name} fence"));
        Ok(Recorder {
            ctx: ctx.clone(),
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
        // SAFETY: recording began in `begin`; the fence is unsignalled.
        unsafe {
            device
                .end_command_buffer(self.cmd)
                .vk("vkEndCommandBuffer")?;
            let cmds = [self.cmd];
            let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
            device
                .queue_submit(self.ctx.queue, &submit, self.fence)
                .vk("vkQueueSubmit")?;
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
            if let Ok(pool) = self.ctx.command_pool.lock() {
                self.ctx.device.free_command_buffers(*pool, &[self.cmd]);
            }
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

/// A full memory barrier between two stages, for the few places where precision buys nothing.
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
