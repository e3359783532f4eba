//! The viewer's stats: ray counts of completed frames (read without waiting), smoothed rates
//! and times, the GPU's memory and pass times.

use super::App;
use crate::gpu::{Context, GpuResult};
use crate::render::gpu_types::PathTraceStats;
use crate::render::runtime::{Frame, Readback};
use std::collections::VecDeque;

impl App {
    pub(super) fn note_pass_times(&mut self, times: Option<crate::graph::PassTimes>) {
        if let Some(t) = times {
            self.stats.pass_times = t.passes;
            self.stats.gpu_frame_ms = t.total_ms;
        }
    }
}

/// The rays of the path-traced frames in `counted` that have completed, read without waiting
/// (16 bytes from each one's frame slot); frames whose slot was written over are dropped.
pub(super) fn completed_rays(
    frame: &mut Frame<'_, '_>,
    counted: &mut VecDeque<Readback<PathTraceStats>>,
) -> GpuResult<Option<u64>> {
    let mut rays = None;
    while let Some(&f) = counted.front() {
        if frame.completed().is_none_or(|c| c < f.frame()) {
            break;
        }
        counted.pop_front();
        if let Some(c) = frame.try_read(&f)? {
            *rays.get_or_insert(0) += c[0].rays();
            log::debug!(
                "path-traced frame {}: {} rays, {} pixels traced adaptively",
                f.frame(),
                c[0].rays(),
                c[0].active_pixels
            );
        }
    }
    Ok(rays)
}

/// An exponential average over about ten frames (the stats panel's times and rates).
pub(in crate::viewer) fn smooth(old: f64, new: f64) -> f64 {
    if old == 0.0 {
        new
    } else {
        old + (new - old) * 0.1
    }
}

pub(super) fn gpu_memory_mib(ctx: &Context) -> f64 {
    // vk-mem's budget: what this process has allocated from every heap.
    match ctx.allocator().get_heap_budgets() {
        Ok(budgets) => {
            budgets
                .iter()
                .map(|b| b.statistics.allocationBytes as f64)
                .sum::<f64>()
                / (1024.0 * 1024.0)
        }
        Err(_) => 0.0,
    }
}
