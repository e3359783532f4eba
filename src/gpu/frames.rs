//! Frames in flight: each frame records into its slot's own command pool and signals its slot's
//! fence, so the CPU records frame F while the GPU still runs F-1. Beginning frame F waits only
//! for frame F - N (the last user of the slot), never for the device to go idle; whatever a
//! frame's commands may still read is handed to `defer` and dropped once that frame's fence
//! has signalled.

use super::alloc::Deferred;
use super::context::Context;
use super::error::{GpuError, GpuResult, VkContext};
use ash::vk;
use std::any::Any;
use std::sync::Arc;

pub const DEFAULT_FRAMES_IN_FLIGHT: usize = 2;

struct Slot {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    /// The frame last submitted from this slot whose fence has not been waited for.
    pending: Option<u64>,
}

/// The frame being recorded.
#[derive(Clone, Copy, Debug)]
pub struct FrameStart {
    pub frame: u64,
    /// Index of the frame's slot (per-frame resources are indexed by it).
    pub slot: usize,
    pub cmd: vk::CommandBuffer,
    /// The newest frame known complete.
    pub completed: Option<u64>,
}

pub struct Frames {
    ctx: Arc<Context>,
    slots: Vec<Slot>,
    next: u64,
    recording: Option<FrameStart>,
    completed: Option<u64>,
    deferred: Deferred<Box<dyn Any + Send>>,
}

impl Frames {
    pub fn new(ctx: &Arc<Context>, count: usize, name: &str) -> GpuResult<Frames> {
        let mut frames = Frames {
            ctx: ctx.clone(),
            slots: Vec::new(),
            next: 0,
            recording: None,
            completed: None,
            deferred: Deferred::default(),
        };
        for i in 0..count.max(1) {
            // Pushed one by one so that Drop cleans up the ones made before a failure.
            let slot = frames.make_slot(&format!("{name} frame slot {i}"))?;
            frames.slots.push(slot);
        }
        Ok(frames)
    }

    fn make_slot(&self, name: &str) -> GpuResult<Slot> {
        let (pool, cmd, fence) = super::commands::command_pool_with_buffer(
            &self.ctx,
            vk::CommandPoolCreateFlags::TRANSIENT,
            name,
        )?;
        Ok(Slot {
            pool,
            cmd,
            fence,
            pending: None,
        })
    }

    pub fn count(&self) -> usize {
        self.slots.len()
    }

    pub fn slot_of(&self, frame: u64) -> usize {
        (frame % self.slots.len() as u64) as usize
    }

    /// The newest frame whose fence has been seen signalled (all earlier ones are complete too).
    pub fn completed(&self) -> Option<u64> {
        self.completed
    }

    /// The number the next `begin` gives.
    pub fn next_frame(&self) -> u64 {
        self.next
    }

    /// The last frame submitted, if any.
    pub fn last_submitted(&self) -> Option<u64> {
        let last = self.next.checked_sub(1)?;
        (self.recording.map(|r| r.frame) != Some(last)).then_some(last)
    }

    /// Starts the next frame: waits for the previous user of its slot, resets the slot's pool
    /// and begins its command buffer.
    pub fn begin(&mut self) -> GpuResult<FrameStart> {
        if self.recording.is_some() {
            return Err(GpuError::Invalid(
                "a frame is already being recorded".into(),
            ));
        }
        let frame = self.next;
        let slot = self.slot_of(frame);
        if let Some(previous) = self.slots[slot].pending {
            self.wait(previous)?;
        }
        let s = &self.slots[slot];
        let info = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the slot's last submission completed (waited above), so its pool is idle.
        unsafe {
            self.ctx
                .device
                .reset_command_pool(s.pool, vk::CommandPoolResetFlags::empty())
                .vk("vkResetCommandPool")?;
            self.ctx
                .device
                .begin_command_buffer(s.cmd, &info)
                .vk("vkBeginCommandBuffer")?;
        }
        self.next += 1;
        let start = FrameStart {
            frame,
            slot,
            cmd: s.cmd,
            completed: self.completed,
        };
        self.recording = Some(start);
        Ok(start)
    }

    /// Ends and submits the frame being recorded; returns its number.
    pub fn submit(&mut self) -> GpuResult<u64> {
        self.submit_with(&[], &[])
    }

    /// Like `submit`, waiting for `waits` (semaphore, at the stages that use what it guards)
    /// and signalling `signals`: the viewer's frames wait for the swapchain image and signal
    /// presentation.
    pub fn submit_with(
        &mut self,
        waits: &[(vk::Semaphore, vk::PipelineStageFlags)],
        signals: &[vk::Semaphore],
    ) -> GpuResult<u64> {
        let start = self
            .recording
            .take()
            .ok_or_else(|| GpuError::Invalid("submit without a frame begun".into()))?;
        let s = &mut self.slots[start.slot];
        let device = &self.ctx.device;
        // SAFETY: recording began in `begin`; the fence was reset when it was last waited for
        // (or never used); the queue lock serialises vkQueueSubmit.
        unsafe {
            device.end_command_buffer(s.cmd).vk("vkEndCommandBuffer")?;
            let cmds = [s.cmd];
            let (wait_semaphores, wait_stages): (Vec<_>, Vec<_>) = waits.iter().copied().unzip();
            let submit = [vk::SubmitInfo::default()
                .command_buffers(&cmds)
                .wait_semaphores(&wait_semaphores)
                .wait_dst_stage_mask(&wait_stages)
                .signal_semaphores(signals)];
            let queue = self
                .ctx
                .queue
                .lock()
                .map_err(|_| GpuError::Invalid("queue lock poisoned".into()))?;
            device
                .queue_submit(*queue, &submit, s.fence)
                .vk("vkQueueSubmit")?;
        }
        s.pending = Some(start.frame);
        Ok(start.frame)
    }

    /// Waits until `frame` (and every frame before it) has completed, then drops what they
    /// deferred.
    pub fn wait(&mut self, frame: u64) -> GpuResult<()> {
        // Oldest first, so `completed` only ever moves over frames that really finished.
        let mut order: Vec<usize> = (0..self.slots.len())
            .filter(|&i| self.slots[i].pending.is_some_and(|f| f <= frame))
            .collect();
        order.sort_by_key(|&i| self.slots[i].pending);
        for i in order {
            let s = &mut self.slots[i];
            // SAFETY: the fence belongs to a submitted batch.
            unsafe {
                self.ctx
                    .device
                    .wait_for_fences(&[s.fence], true, u64::MAX)
                    .vk("vkWaitForFences")?;
                self.ctx
                    .device
                    .reset_fences(&[s.fence])
                    .vk("vkResetFences")?;
            }
            let done = s.pending.take();
            self.completed = self.completed.max(done);
        }
        if let Some(c) = self.completed {
            drop(self.deferred.drain(c));
        }
        Ok(())
    }

    /// Waits for every submitted frame (the end of a render, before reading results).
    pub fn wait_all(&mut self) -> GpuResult<()> {
        match self.last_submitted() {
            Some(last) => self.wait(last),
            None => Ok(()),
        }
    }

    /// Keeps `item` alive until the frame being recorded (or, between frames, the last one
    /// submitted) has completed.
    pub fn defer(&mut self, item: impl Any + Send) {
        let frame = self
            .recording
            .map(|r| r.frame)
            .or_else(|| self.last_submitted())
            .unwrap_or(0);
        self.deferred.push(frame, Box::new(item));
    }

    pub fn deferred_len(&self) -> usize {
        self.deferred.len()
    }
}

impl Drop for Frames {
    fn drop(&mut self) {
        let _ = self.wait_all();
        // A frame begun and never submitted holds nothing the GPU sees.
        drop(std::mem::take(&mut self.deferred));
        for s in &self.slots {
            // SAFETY: every submission was waited for above.
            unsafe {
                self.ctx.device.destroy_fence(s.fence, None);
                self.ctx.device.destroy_command_pool(s.pool, None);
            }
        }
    }
}
