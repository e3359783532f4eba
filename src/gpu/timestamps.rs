//! GPU timestamps per frame slot: one timestamp query pool per slot of `Frames`, reset at the
//! start of recording a frame (vkCmdResetQueryPool) and written with vkCmdWriteTimestamp2.
//! Results are read without waiting: only slots whose frame is known complete (its fence seen
//! signalled) are read, with availability, so reading never stalls and never touches a query
//! that the frame did not write. A queue family with `timestampValidBits == 0` has no clock:
//! `TimestampQueries::new` gives `None` and timing is simply unavailable.
//!
//! Lavapipe (Mesa's llvmpipe driver, measured with Mesa 25.0.7) takes a timestamp's value
//! only at its next flush once a render pass has bound a framebuffer, i.e. when the *next*
//! non-top-of-pipe timestamp or barrier is processed, so every stamp read the time of whatever
//! followed it: after the AO renderer's g-buffer pass each compute pass's work fell before its
//! own start stamp (passes added up to 3 ms of a 164 ms frame). There every timestamp is
//! followed at once by a second, never read, into a spare query, whose flush settles the first
//! (the same frame's passes then add up to 170 of 170 ms). Other drivers get no spares.

use super::context::Context;
use super::error::{GpuResult, VkContext};
use super::frames::Frames;
use ash::vk;
use std::sync::Arc;

/// The device clock of the queue: nanoseconds per tick and how many low bits of a timestamp
/// are meaningful.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimestampClock {
    pub period_ns: f64,
    /// 1..=64; 0 means the queue writes no timestamps (see `TimestampClock::of`).
    pub valid_bits: u32,
}

impl TimestampClock {
    /// The clock of `ctx`'s queue family, or `None` when it has no timestamps.
    pub fn of(ctx: &Context) -> Option<TimestampClock> {
        // SAFETY: plain query of the context's own physical device.
        let families = unsafe {
            ctx.instance
                .get_physical_device_queue_family_properties(ctx.physical)
        };
        let valid_bits = families
            .get(ctx.queue_family as usize)
            .map_or(0, |f| f.timestamp_valid_bits);
        TimestampClock::new(ctx.limits.timestamp_period_ns as f64, valid_bits)
    }

    /// `None` when `valid_bits` is 0 (no timestamps) or the period is not a positive number.
    pub fn new(period_ns: f64, valid_bits: u32) -> Option<TimestampClock> {
        (valid_bits > 0 && period_ns.is_finite() && period_ns > 0.0).then_some(TimestampClock {
            period_ns,
            valid_bits: valid_bits.min(64),
        })
    }

    /// The bits of a timestamp that hold the count.
    pub fn mask(&self) -> u64 {
        if self.valid_bits >= 64 {
            u64::MAX
        } else {
            (1u64 << self.valid_bits) - 1
        }
    }

    /// Ticks from `start` to `end`, both masked to the valid bits, counting one wrap of the
    /// counter (end below start) as the counter having rolled over.
    pub fn ticks(&self, start: u64, end: u64) -> u64 {
        let mask = self.mask();
        (end & mask).wrapping_sub(start & mask) & mask
    }

    /// Milliseconds from `start` to `end`.
    pub fn elapsed_ms(&self, start: u64, end: u64) -> f64 {
        self.ticks(start, end) as f64 * self.period_ns * 1e-6
    }
}

/// Raw timestamps of one completed frame.
#[derive(Clone, Debug, PartialEq)]
pub struct TimestampReading {
    pub frame: u64,
    pub slot: usize,
    /// Query `i` of the frame, as written (unmasked).
    pub ticks: Vec<u64>,
}

struct SlotPool {
    raw: vk::QueryPool,
    capacity: u32,
    /// The frame whose commands wrote queries `0..count`, until it is read.
    written: Option<(u64, u32)>,
    /// The frame being recorded into this slot (between `begin` and `finish`).
    recording: Option<(u64, u32)>,
}

/// A query pool replaced by a bigger one, destroyed once the frames that used it are done.
struct RetiredPool {
    ctx: Arc<Context>,
    raw: vk::QueryPool,
}

// SAFETY: a Vulkan handle, destroyed from whichever thread drops it, once.
unsafe impl Send for RetiredPool {}

impl Drop for RetiredPool {
    fn drop(&mut self) {
        // SAFETY: dropped by `Frames` after the fences of every frame that used the pool.
        unsafe { self.ctx.device.destroy_query_pool(self.raw, None) };
    }
}

/// Per-slot timestamp query pools. One frame per slot is timed at a time; the owner calls
/// `collect` before `begin` on a slot, so a completed frame's results are read before the
/// slot's queries are reset for the next one.
pub struct TimestampQueries {
    ctx: Arc<Context>,
    clock: TimestampClock,
    name: String,
    slots: Vec<SlotPool>,
    /// Follow every timestamp with a spare one (the driver resolves a timestamp at its next
    /// flush; see the module notes).
    settle: bool,
}

/// Whether `ctx`'s driver is llvmpipe (lavapipe), whose timestamps need settling.
fn is_llvmpipe(ctx: &Context) -> bool {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut props = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
    // SAFETY: plain query of the context's own physical device (Vulkan 1.2 core).
    unsafe {
        ctx.instance
            .get_physical_device_properties2(ctx.physical, &mut props)
    };
    driver.driver_id == vk::DriverId::MESA_LLVMPIPE
}

impl TimestampQueries {
    /// Pools for `slots` frame slots (created on first use, sized by it), or `None` when the
    /// queue has no timestamps.
    pub fn new(ctx: &Arc<Context>, slots: usize, name: &str) -> Option<TimestampQueries> {
        let clock = TimestampClock::of(ctx)?;
        let mut t = TimestampQueries {
            ctx: ctx.clone(),
            clock,
            name: name.to_string(),
            slots: Vec::new(),
            settle: is_llvmpipe(ctx),
        };
        t.ensure_slots(slots.max(1));
        Some(t)
    }

    pub fn clock(&self) -> TimestampClock {
        self.clock
    }

    fn ensure_slots(&mut self, count: usize) {
        while self.slots.len() < count {
            self.slots.push(SlotPool {
                raw: vk::QueryPool::null(),
                capacity: 0,
                written: None,
                recording: None,
            });
        }
    }

    /// Reads every slot whose written frame is at or before `completed` (the newest frame whose
    /// fence was seen signalled) and returns the newest of those readings. Never waits: a
    /// result not yet available (it should be, once the fence signalled) is left for a later
    /// call.
    pub fn collect(&mut self, completed: Option<u64>) -> GpuResult<Option<TimestampReading>> {
        let Some(completed) = completed else {
            return Ok(None);
        };
        let mut newest: Option<TimestampReading> = None;
        for (slot, s) in self.slots.iter_mut().enumerate() {
            let Some((frame, count)) = s.written else {
                continue;
            };
            if frame > completed || count == 0 {
                continue;
            }
            // (value, availability) per query.
            let mut data = vec![[0u64; 2]; count as usize];
            // SAFETY: queries 0..count were reset and then written by `frame`, which completed;
            // no WAIT, so this never blocks.
            let result = unsafe {
                self.ctx.device.get_query_pool_results(
                    s.raw,
                    0,
                    &mut data,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WITH_AVAILABILITY,
                )
            };
            match result {
                Ok(()) | Err(vk::Result::NOT_READY) => {}
                Err(e) => return Err(e).vk("vkGetQueryPoolResults"),
            }
            if data.iter().any(|d| d[1] == 0) {
                continue;
            }
            s.written = None;
            if newest.as_ref().is_none_or(|n| n.frame < frame) {
                newest = Some(TimestampReading {
                    frame,
                    slot,
                    ticks: data.iter().map(|d| d[0]).collect(),
                });
            }
        }
        Ok(newest)
    }

    /// Starts timing `frame` in `slot` with `count` queries: grows the slot's pool if needed
    /// and records the reset of queries `0..count` into `cmd`. Whatever the slot held and
    /// `collect` did not read is dropped. The slot's previous frame must have completed (as
    /// `Frames::begin` ensures for the frame being recorded).
    pub fn begin(
        &mut self,
        cmd: vk::CommandBuffer,
        slot: usize,
        frame: u64,
        count: u32,
        frames: &mut Frames,
    ) -> GpuResult<()> {
        self.ensure_slots(slot + 1);
        let s = &mut self.slots[slot];
        s.written = None;
        s.recording = None;
        if count == 0 {
            return Ok(());
        }
        // With settling, query `count + i` is the spare after query `i`.
        let total = if self.settle { 2 * count } else { count };
        if s.capacity < total {
            let capacity = total.next_power_of_two().max(16);
            let info = vk::QueryPoolCreateInfo::default()
                .query_type(vk::QueryType::TIMESTAMP)
                .query_count(capacity);
            // SAFETY: valid device and create info.
            let raw = unsafe { self.ctx.device.create_query_pool(&info, None) }
                .vk("vkCreateQueryPool")?;
            self.ctx.set_name(
                raw,
                &format!("{} timestamps (frame slot {slot})", self.name),
            );
            let old = std::mem::replace(&mut s.raw, raw);
            s.capacity = capacity;
            if old != vk::QueryPool::null() {
                frames.defer(RetiredPool {
                    ctx: self.ctx.clone(),
                    raw: old,
                });
            }
        }
        // SAFETY: recording command buffer, outside any render pass; the slot's previous frame
        // (the pool's last user) has completed.
        unsafe { self.ctx.device.cmd_reset_query_pool(cmd, s.raw, 0, total) };
        s.recording = Some((frame, count));
        Ok(())
    }

    /// Records a timestamp into query `query` of `slot`, written when every earlier command
    /// has finished `stage` (on llvmpipe followed by its spare, see the module notes).
    pub fn write(
        &self,
        cmd: vk::CommandBuffer,
        slot: usize,
        query: u32,
        stage: vk::PipelineStageFlags2,
    ) {
        let s = &self.slots[slot];
        let Some((_, count)) = s.recording.filter(|&(_, n)| query < n) else {
            debug_assert!(false, "timestamp {query} outside the frame's queries");
            return;
        };
        // SAFETY: the queries were reset earlier in this command buffer (`begin`); each is
        // written once per frame.
        unsafe {
            let device = &self.ctx.device;
            device.cmd_write_timestamp2(cmd, stage, s.raw, query);
            if self.settle {
                device.cmd_write_timestamp2(
                    cmd,
                    vk::PipelineStageFlags2::ALL_COMMANDS,
                    s.raw,
                    count + query,
                );
            }
        }
    }

    /// Every query of the frame begun on `slot` has been recorded: once the frame completes,
    /// `collect` reads them. Not called (recording failed part way), the slot reads nothing.
    pub fn finish(&mut self, slot: usize) {
        if let Some(s) = self.slots.get_mut(slot) {
            s.written = s.recording.take();
        }
    }
}

impl Drop for TimestampQueries {
    fn drop(&mut self) {
        for s in &self.slots {
            if s.raw != vk::QueryPool::null() {
                // SAFETY: the owner drops this after its frames completed (renderers wait for
                // their frames before their fields drop).
                unsafe { self.ctx.device.destroy_query_pool(s.raw, None) };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_valid_bits_means_no_clock() {
        assert_eq!(TimestampClock::new(1.0, 0), None);
        assert_eq!(TimestampClock::new(0.0, 64), None);
        assert_eq!(TimestampClock::new(f64::NAN, 64), None);
        assert!(TimestampClock::new(1.0, 64).is_some());
    }

    #[test]
    fn ticks_convert_to_milliseconds() {
        let c = TimestampClock::new(1.0, 64).unwrap();
        assert_eq!(c.mask(), u64::MAX);
        assert_eq!(c.elapsed_ms(1_000, 3_501_000), 3.5);
        // 83.33 ns per tick (a 12 MHz clock).
        let c = TimestampClock::new(83.333, 64).unwrap();
        assert!((c.elapsed_ms(0, 12_000) - 0.999996).abs() < 1e-9);
        let c = TimestampClock::new(1.0, 64).unwrap();
        assert_eq!(c.elapsed_ms(7, 7), 0.0);
    }

    #[test]
    fn invalid_bits_are_masked_and_a_wrap_counts_once() {
        let c = TimestampClock::new(1.0, 36).unwrap();
        assert_eq!(c.mask(), (1 << 36) - 1);
        // Garbage above the valid bits is ignored.
        let junk = 0xABCD_u64 << 40;
        assert_eq!(c.ticks(junk | 100, (junk << 1) | 350), 250);
        // The counter wrapped between the two reads.
        let top = (1u64 << 36) - 10;
        assert_eq!(c.ticks(top, 5), 15);
        assert_eq!(c.elapsed_ms(top, 1_000_000 - 10), 1.0);
        // 64 valid bits wrap too.
        let c = TimestampClock::new(2.0, 64).unwrap();
        assert_eq!(c.ticks(u64::MAX - 1, 3), 5);
        assert_eq!(c.elapsed_ms(u64::MAX, 499_999), 1.0);
    }
}
