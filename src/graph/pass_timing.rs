//! Pass timing: GPU timestamps around every pass of a frame, read back into `PassTimes` once
//! the frame has finished. The executor drives it while it records a frame (`begin_frame`,
//! then a `Stamp` around each pass and the whole frame, then `finish_frame`); nothing here
//! changes what the frame does, only what it measures.
//!
//! With `Executor::enable_timestamps`, every pass is bracketed by two timestamps
//! (vkCmdWriteTimestamp2, ALL_COMMANDS) into its frame slot's query pool, and the frame by two
//! more (before the first barrier batch and after the last). A slot's results are read,
//! without waiting, once its frame is known complete: at the next `execute` (any slot whose
//! frame `Frames` has seen finish, and always the slot about to be reused, before its queries
//! are reset) or from `Executor::poll_pass_times`.

use super::plan::Plan;
use crate::gpu::error::GpuResult;
use crate::gpu::frames::Frames;
use crate::gpu::timestamps::{TimestampQueries, TimestampReading};
use crate::gpu::Context;
use ash::vk;
use std::sync::Arc;

/// GPU time of each pass of one executed frame, from timestamp queries.
#[derive(Clone, Debug, PartialEq)]
pub struct PassTimes {
    /// The frame number given to `Executor::execute`.
    pub frame: u64,
    /// Every live pass of the frame's plan, in recording (level) order: (name as declared with
    /// `Graph::pass`, milliseconds). A pass's time runs from when all work recorded before it
    /// had finished to when its own work had, so passes never overlap and their sum is at most
    /// `total_ms`; barriers between levels count in no pass.
    pub passes: Vec<(String, f64)>,
    /// From before the frame's first barrier batch to after its last.
    pub total_ms: f64,
}

impl PassTimes {
    /// The time of the pass named `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.passes
            .iter()
            .find(|(n, _)| n == name)
            .map(|&(_, ms)| ms)
    }

    /// The sum over passes (the total less the barriers between levels).
    pub fn passes_ms(&self) -> f64 {
        self.passes.iter().map(|&(_, ms)| ms).sum()
    }
}

/// One timestamp of a frame. Each is written when all earlier commands have finished
/// (ALL_COMMANDS), so a pass's pair measures it alone and the frame's pair the whole frame.
#[derive(Clone, Copy, Debug)]
pub(super) enum Stamp {
    /// Before the first barrier batch.
    FrameStart,
    /// Before the `i`-th pass recorded (in level order).
    PassStart(u32),
    /// After the `i`-th pass recorded.
    PassEnd(u32),
    /// After the last barrier batch.
    FrameEnd,
}

impl Stamp {
    /// Queries 2i and 2i + 1 bracket the i-th pass recorded, 2n and 2n + 1 the frame of `n`
    /// passes.
    fn query(self, passes: u32) -> u32 {
        match self {
            Stamp::PassStart(i) => 2 * i,
            Stamp::PassEnd(i) => 2 * i + 1,
            Stamp::FrameStart => 2 * passes,
            Stamp::FrameEnd => 2 * passes + 1,
        }
    }

    /// The queries a frame of `passes` passes takes.
    fn count(passes: u32) -> u32 {
        2 * passes + 2
    }
}

pub(super) struct PassTiming {
    queries: TimestampQueries,
    /// Per slot: the frame whose queries it holds and its pass names, in query order.
    names: Vec<Option<(u64, Vec<String>)>>,
    latest: Option<PassTimes>,
}

impl PassTiming {
    /// Query pools for `slots` frame slots; `None` when the queue writes no timestamps.
    pub(super) fn new(ctx: &Arc<Context>, slots: usize) -> Option<PassTiming> {
        TimestampQueries::new(ctx, slots, "render graph").map(|queries| PassTiming {
            queries,
            names: Vec::new(),
            latest: None,
        })
    }

    /// The newest frame's times read so far.
    pub(super) fn latest(&self) -> Option<&PassTimes> {
        self.latest.as_ref()
    }

    /// Reads what completed and keeps the newest frame's times.
    pub(super) fn collect(&mut self, completed: Option<u64>) -> GpuResult<()> {
        let Some(TimestampReading { frame, slot, ticks }) = self.queries.collect(completed)? else {
            return Ok(());
        };
        if self.latest.as_ref().is_some_and(|l| l.frame >= frame) {
            return Ok(());
        }
        let Some(Some((named, names))) = self.names.get(slot) else {
            return Ok(());
        };
        let n = names.len() as u32;
        if *named != frame || ticks.len() != Stamp::count(n) as usize {
            return Ok(());
        }
        let clock = self.queries.clock();
        let elapsed = |start: Stamp, end: Stamp| {
            clock.elapsed_ms(ticks[start.query(n) as usize], ticks[end.query(n) as usize])
        };
        self.latest = Some(PassTimes {
            frame,
            passes: names
                .iter()
                .enumerate()
                .map(|(i, name)| {
                    let i = i as u32;
                    (
                        name.clone(),
                        elapsed(Stamp::PassStart(i), Stamp::PassEnd(i)),
                    )
                })
                .collect(),
            total_ms: elapsed(Stamp::FrameStart, Stamp::FrameEnd),
        });
        Ok(())
    }

    /// Starts timing `frame`, of `passes` passes, in `slot`: reads what completed (this slot's
    /// last frame among it: `Frames::begin` waited for it), then resets the slot's queries.
    pub(super) fn begin_frame(
        &mut self,
        cmd: vk::CommandBuffer,
        slot: usize,
        frame: u64,
        passes: u32,
        frames: &mut Frames,
    ) -> GpuResult<()> {
        self.collect(frames.completed())?;
        self.queries
            .begin(cmd, slot, frame, Stamp::count(passes), frames)
    }

    /// Records `stamp` of the frame of `passes` passes begun in `slot`.
    pub(super) fn stamp(&self, cmd: vk::CommandBuffer, slot: usize, passes: u32, stamp: Stamp) {
        self.queries.write(
            cmd,
            slot,
            stamp.query(passes),
            vk::PipelineStageFlags2::ALL_COMMANDS,
        );
    }

    /// Every stamp of `frame` is recorded: remembers its passes' names, in recording order, to
    /// label the times when they are read.
    pub(super) fn finish_frame(&mut self, slot: usize, frame: u64, plan: &Plan) {
        self.queries.finish(slot);
        let names = plan
            .levels
            .iter()
            .flatten()
            .map(|p| plan.passes[p.0 as usize].name.clone())
            .collect();
        if self.names.len() <= slot {
            self.names.resize(slot + 1, None);
        }
        self.names[slot] = Some((frame, names));
    }
}
