//! What a progressive render reports: its statistics, its checkpoints, its progress as it
//! goes, what may stop it early and how it ended.

use crate::output::saved::state::RenderState;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

#[derive(Clone, Copy, Debug, Default)]
pub struct RenderStats {
    pub samples_per_pixel: u32,
    pub rays: u64,
    pub invalid_samples: u64,
    pub gpu_time: Duration,
    pub submissions: u32,
    /// Bytes the submissions copied into host-visible memory.
    pub host_bytes: u64,
}

impl RenderStats {
    pub fn rays_per_second(&self) -> f64 {
        self.rays as f64 / self.gpu_time.as_secs_f64().max(1e-9)
    }
}

/// The estimator's state as of a completed frame, in host memory.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    pub state: RenderState,
    /// The sample index the state goes on from (samples before it are in it).
    pub next_sample: u32,
    pub taken: Instant,
}

/// What `render_limited` reports as it goes.
pub enum Progress<'a> {
    /// Samples per pixel done so far in this call.
    Samples(u32),
    /// A checkpoint was taken (`RenderSettings::checkpoint_every`).
    Checkpoint(&'a Checkpoint),
}

/// When `Progressive::render_limited` stops before the samples asked for.
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderLimits<'a> {
    /// Submit nothing that would finish after this (as far as the last frame's time per
    /// dispatch tells); what is in flight then completes.
    pub deadline: Option<Instant>,
    /// Set from elsewhere (a signal): submit nothing more; what is in flight completes.
    pub interrupt: Option<&'a AtomicBool>,
}

/// How `render_limited` ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RenderEnd {
    /// Every sample asked for is in the image.
    Complete,
    /// `RenderLimits::interrupt` was set.
    Interrupted,
    /// The next dispatch would have passed `RenderLimits::deadline`.
    TimeLimit,
}
