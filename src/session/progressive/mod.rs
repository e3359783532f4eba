//! The progressive session: a frame runtime of its own running the path-traced chain
//! (render/compose.rs). Each submission is one frame that traces a batch of dispatches and folds
//! each into the running mean. Frames are sized by measured time and kept in flight two at a
//! time: per-frame command pools, descriptor ring slots, uniform ring memory and host buffers are
//! recycled when the frame's fence signals, never by waiting for the device to go idle.
//!
//! In the steady state a frame copies only its 12-byte counters to the host. The accumulation
//! (and the AOVs' state) is copied in a checkpoint's frame, and the accumulation or the picture
//! when asked for (`read_state`, `read_image`, `read_tonemapped`: one frame with no samples that
//! reads them back). The types it reports with are in progress.rs.

mod read;

use super::progress::{Checkpoint, Progress, RenderEnd, RenderLimits, RenderStats};
use super::settings::RenderSettings;
use crate::gpu::{Context, GpuError, GpuResult};
use crate::graph::{FrameReport, PassTimes, Plan};
use crate::output::saved::state::RenderState;
use crate::render::compose::Compose;
use crate::render::gpu_types::PathTraceStats;
use crate::render::runtime::{FrameRuntime, HostKey, Readback};
use crate::render::scene_gpu::SceneGpu;
use crate::render::techniques::pathtrace::{PathTrace, TraceConfig, ADAPTIVE_IMAGES, AOV_IMAGES};
use crate::render::Backend;
use crate::scene::Camera;
use std::collections::VecDeque;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

const ACCUMULATION: HostKey<f32> = HostKey::new("accumulation");
const PICTURE: HostKey<u8> = HostKey::new("picture");

/// What a frame copies to the host besides its counters.
#[derive(Clone, Copy, Debug, Default)]
struct Reads {
    accumulation: bool,
    /// The AOVs' state, when traced (with the accumulation).
    aovs: bool,
    picture: bool,
}

impl Reads {
    const STATE: Reads = Reads {
        accumulation: true,
        aovs: true,
        picture: false,
    };
}

/// A submitted frame's samples and read-backs.
struct Submission {
    added: u32,
    state: Option<StateReadback>,
    picture: Option<Readback<u8>>,
}

/// A frame's copies of the estimator's state.
#[derive(Clone, Copy, Debug)]
struct StateReadback {
    accumulation: Readback<f32>,
    aovs: Option<[Readback<f32>; 4]>,
    adaptive: Option<[Readback<f32>; 5]>,
}

/// A submitted frame not yet seen complete.
struct InFlight {
    frame: u64,
    samples: u32,
    dispatches: u32,
    host_bytes: u64,
    submitted: Instant,
    counters: Readback<PathTraceStats>,
    /// The state it copies, to become a checkpoint once it completes.
    checkpoint: Option<StateReadback>,
    /// The sample index after its dispatches.
    next_sample: u32,
}

/// The headless progressive renderer (see the module docs). `vkrt render`, `bench` and the tests
/// render through it; the viewer runs the same chain in its own runtime.
pub struct Progressive {
    runtime: FrameRuntime,
    compose: Compose,
    technique: PathTrace,
    backend: Backend,
    in_flight: VecDeque<InFlight>,
    last_completion: Option<Instant>,
    /// The plan and counts of the last frame with trace dispatches (or of the reset frame).
    last_plan: Option<Plan>,
    last_report: FrameReport,
    settings: RenderSettings,
    /// Samples per pixel submitted since the last reset or restore.
    samples_done: u32,
    /// The sample index of the first of them (a sample range's start, or where a resumed
    /// render goes on).
    first_sample: u32,
    /// Wall time per dispatch of the last completed frame (`RenderLimits::deadline`).
    dispatch_time: Option<Duration>,
    /// The longest a frame with samples took, since the tracer was made.
    longest: Duration,
    checkpoint: Option<Checkpoint>,
    last_checkpoint: Instant,
    /// When the first frame with samples was seen complete.
    first_frame_done: Option<Instant>,
    /// Adaptive sampling: a frame with samples found every pixel converged.
    converged: bool,
    batch: u32,
    totals: RenderStats,
}

impl Progressive {
    /// The backend this tracer traces with (never `Auto`).
    pub fn backend(&self) -> Backend {
        self.backend
    }

    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        camera: &Camera,
        settings: RenderSettings,
    ) -> GpuResult<Progressive> {
        let backend = settings.backend.resolve(ctx)?;
        let (w, h) = (settings.width, settings.height);
        if w == 0 || h == 0 || settings.samples_per_dispatch == 0 || settings.frames_in_flight == 0
        {
            return Err(GpuError::Invalid(format!(
                "render size {w}x{h} with {} samples per dispatch and {} frames in flight",
                settings.samples_per_dispatch, settings.frames_in_flight
            )));
        }
        let config = TraceConfig {
            backend,
            features: scene.features,
            aov: settings.aov,
            adaptive: settings.adaptive,
            raygen: settings.raygen_override(),
            adaptive_fold: settings.adaptive_fold_override(),
        };
        let technique = PathTrace::new(ctx, &config, camera, w, h)?;
        let runtime = FrameRuntime::new(ctx, scene, settings.frames_in_flight, "path tracer")?;
        let mut pt = Progressive {
            runtime,
            compose: Compose::new(ctx)?,
            technique,
            backend,
            in_flight: VecDeque::new(),
            last_completion: None,
            last_plan: None,
            last_report: FrameReport::default(),
            settings,
            samples_done: 0,
            first_sample: 0,
            dispatch_time: None,
            longest: Duration::ZERO,
            checkpoint: None,
            last_checkpoint: Instant::now(),
            first_frame_done: None,
            converged: false,
            batch: 1,
            totals: RenderStats::default(),
        };
        pt.reset()?;
        Ok(pt)
    }

    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// Samples per pixel submitted since the last reset or restore.
    pub fn samples_done(&self) -> u32 {
        self.samples_done
    }

    /// The longest a submission with samples took (from when the GPU could start it to when it
    /// was seen done): what a deadline can be overrun by, and what a GPU watchdog sees.
    pub fn longest_submission(&self) -> Duration {
        self.longest
    }

    /// When the first frame with samples completed (the time to the first pixel).
    pub fn first_frame_done(&self) -> Option<Instant> {
        self.first_frame_done
    }

    /// The newest checkpoint since the last reset or restore (`checkpoint_every`).
    pub fn checkpoint(&self) -> Option<&Checkpoint> {
        self.checkpoint.as_ref()
    }

    /// The sample index the next dispatch starts at.
    pub fn next_sample(&self) -> u32 {
        self.first_sample + self.samples_done
    }

    pub fn totals(&self) -> RenderStats {
        self.totals
    }

    /// The counts of the last frame with trace dispatches (or of the reset frame before any).
    pub fn last_frame_report(&self) -> FrameReport {
        self.last_report
    }

    /// The last frame's compiled graph as Graphviz DOT.
    pub fn graph_dot(&self) -> Option<String> {
        self.last_plan.as_ref().map(Plan::to_dot)
    }

    /// Looks through `camera` from now on and restarts the accumulation (the viewer moves it).
    pub fn set_camera(&mut self, camera: &Camera) -> GpuResult<()> {
        self.technique.set_camera(camera);
        self.reset()
    }

    /// Changes the path depth and firefly clamp (per-dispatch parameters) and restarts.
    pub fn set_quality(&mut self, max_depth: u32, clamp: Option<f32>) -> GpuResult<()> {
        if max_depth == 0 || clamp.is_some_and(|c| !(c.is_finite() && c > 0.0)) {
            return Err(GpuError::Invalid(format!(
                "max depth {max_depth}, clamp {clamp:?}"
            )));
        }
        self.settings.max_depth = max_depth;
        self.settings.clamp = clamp;
        self.reset()
    }

    /// GPU time per graph pass of the newest completed frame whose timestamps could be read
    /// without waiting (None where the queue has no timestamps).
    pub fn pass_times(&mut self) -> Option<&PassTimes> {
        self.runtime.pass_times()
    }

    /// Clears the accumulation: the next sample is sample 0 again. The clear is a pass of a
    /// frame submitted now (with no dispatches), so the image reads as black at once.
    pub fn reset(&mut self) -> GpuResult<()> {
        self.drain(&mut RenderStats::default(), &mut |_| {})?;
        self.technique.restart();
        self.samples_done = 0;
        self.converged = false;
        self.first_sample = 0;
        self.checkpoint = None;
        self.last_checkpoint = Instant::now();
        self.totals = RenderStats::default();
        self.submit(0, 0, Reads::default())?;
        Ok(())
    }

    /// Clears the accumulation, and the next sample is sample `first` of the sequence: a render
    /// of the sample range `first..`, whose image merges with other ranges' (`RenderState::merge`).
    pub fn start_at(&mut self, first: u32) -> GpuResult<()> {
        self.reset()?;
        self.first_sample = first;
        Ok(())
    }

    /// Goes on from `state` (read back by `read_state`, from a render with these settings) with
    /// sample `next` of the sequence: the samples then fold into the same f32 state as they
    /// would have in the render that stopped, so the result is the same bit for bit.
    pub fn restore(&mut self, state: RenderState, next: u32) -> GpuResult<()> {
        self.drain(&mut RenderStats::default(), &mut |_| {})?;
        self.technique.restore(state)?;
        self.samples_done = 0;
        self.converged = false;
        self.first_sample = next;
        self.checkpoint = None;
        self.last_checkpoint = Instant::now();
        self.totals = RenderStats::default();
        self.submit(0, 0, Reads::default())?;
        Ok(())
    }

    /// Adds `samples` samples per pixel. `progress` is called as each submission completes,
    /// with the samples done so far in this call.
    pub fn render(
        &mut self,
        samples: u32,
        mut progress: impl FnMut(u32),
    ) -> GpuResult<RenderStats> {
        let (stats, _) = self.render_limited(samples, &RenderLimits::default(), |p| {
            if let Progress::Samples(n) = p {
                progress(n)
            }
        })?;
        Ok(stats)
    }

    /// `render` that stops early, at a whole dispatch, when `limits` say so; the stats and the
    /// image are of the samples done (`RenderStats::samples_per_pixel`).
    pub fn render_limited(
        &mut self,
        samples: u32,
        limits: &RenderLimits<'_>,
        mut progress: impl FnMut(Progress<'_>),
    ) -> GpuResult<(RenderStats, RenderEnd)> {
        let mut call = RenderStats::default();
        let mut submitted = 0;
        let mut end = RenderEnd::Complete;
        while submitted < samples {
            if self.converged {
                // Every pixel has converged: the samples left would all be skipped, so they
                // count as taken (the render is complete, and resumes nothing).
                self.samples_done += samples - submitted;
                call.samples_per_pixel += samples - submitted;
                break;
            }
            if limits.interrupt.is_some_and(|i| i.load(Ordering::Relaxed)) {
                end = RenderEnd::Interrupted;
                break;
            }
            if self.in_flight.len() >= self.runtime.frames_in_flight() {
                self.complete_oldest(&mut call, &mut progress)?;
                continue;
            }
            let mut dispatches = self
                .batch
                .min((samples - submitted).div_ceil(self.settings.samples_per_dispatch));
            if let Some(deadline) = limits.deadline {
                let left = deadline.saturating_duration_since(Instant::now());
                let fit = match self.dispatch_time {
                    _ if left.is_zero() => 0,
                    // Nothing measured yet: one dispatch, alone, measures it.
                    None if self.in_flight.is_empty() => 1,
                    None => 0,
                    Some(t) => {
                        let queued: u32 = self.in_flight.iter().map(|f| f.dispatches).sum();
                        let fit = (left.as_secs_f64() / t.as_secs_f64().max(1e-9)).floor();
                        (fit.min(u32::MAX as f64) as u32).saturating_sub(queued)
                    }
                };
                if fit == 0 {
                    // Frames in flight finish first, and their times may show room after all.
                    if self.in_flight.is_empty() || left.is_zero() {
                        end = RenderEnd::TimeLimit;
                        break;
                    }
                    self.complete_oldest(&mut call, &mut progress)?;
                    continue;
                }
                dispatches = dispatches.min(fit);
            }
            // One checkpoint in flight at a time, each at least `checkpoint_every` apart.
            let checkpoint = self
                .settings
                .checkpoint_every
                .is_some_and(|every| self.last_checkpoint.elapsed() >= every)
                && !self.in_flight.iter().any(|f| f.checkpoint.is_some());
            let reads = match checkpoint {
                true => Reads::STATE,
                false => Reads::default(),
            };
            let submission = self.submit(dispatches, samples - submitted, reads)?;
            if let (Some(f), Some(state)) = (self.in_flight.back_mut(), submission.state) {
                f.checkpoint = Some(state);
                self.last_checkpoint = Instant::now();
            }
            let added = submission.added;
            submitted += added;
        }
        self.drain(&mut call, &mut progress)?;
        self.totals.samples_per_pixel += call.samples_per_pixel;
        self.totals.rays += call.rays;
        self.totals.invalid_samples += call.invalid_samples;
        self.totals.gpu_time += call.gpu_time;
        self.totals.submissions += call.submissions;
        self.totals.host_bytes += call.host_bytes;
        if call.invalid_samples > 0 {
            log::warn!("{} NaN/Inf samples were discarded", call.invalid_samples);
        }
        Ok((call, end))
    }

    /// Waits for every frame in flight, accounting for them in `call`.
    fn drain(
        &mut self,
        call: &mut RenderStats,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> GpuResult<()> {
        while !self.in_flight.is_empty() {
            self.complete_oldest(call, progress)?;
        }
        Ok(())
    }

    /// Waits for the oldest frame in flight and reads its counters.
    fn complete_oldest(
        &mut self,
        call: &mut RenderStats,
        progress: &mut dyn FnMut(Progress<'_>),
    ) -> GpuResult<()> {
        let Some(f) = self.in_flight.pop_front() else {
            return Ok(());
        };
        #[cfg(feature = "test-support")]
        if self.settings.fail_at_frame.is_some_and(|n| f.frame >= n) {
            return Err(GpuError::Vulkan {
                what: "vkWaitForFences (a device loss injected for a test)",
                result: ash::vk::Result::ERROR_DEVICE_LOST,
            });
        }
        self.runtime.wait(f.frame)?;
        let now = Instant::now();
        // Busy time: from when the GPU could start it (submitted, and the frame before it
        // done) to when it was seen done.
        let began = self
            .last_completion
            .map_or(f.submitted, |c| c.max(f.submitted));
        let elapsed = now.saturating_duration_since(began);
        self.last_completion = Some(now);
        if f.samples == 0 {
            return Ok(());
        }
        self.dispatch_time = Some(elapsed / f.dispatches.max(1));
        self.first_frame_done.get_or_insert(now);
        self.longest = self.longest.max(elapsed);
        let s = self.runtime.read(&f.counters)?;
        if self.technique.adaptive() && s[0].active_pixels == 0 {
            self.converged = true;
        }
        call.rays += s[0].rays();
        call.invalid_samples += s[0].invalid_samples as u64;
        call.gpu_time += elapsed;
        call.submissions += 1;
        call.host_bytes += f.host_bytes;
        call.samples_per_pixel += f.samples;
        // Grow batches while submissions are short; shrink them if one ran long.
        let target = self.settings.target_submission;
        if elapsed * 2 < target && self.batch < 4096 {
            self.batch *= 2;
        } else if elapsed > target * 2 && self.batch > 1 {
            self.batch /= 2;
        }
        progress(Progress::Samples(call.samples_per_pixel));
        if let Some(read) = f.checkpoint {
            let state = self.read_state_back(&read)?;
            let checkpoint = self.checkpoint.insert(Checkpoint {
                state,
                next_sample: f.next_sample,
                taken: Instant::now(),
            });
            progress(Progress::Checkpoint(checkpoint));
        }
        Ok(())
    }

    /// Records and submits one frame of `dispatches` dispatches (at most `limit` samples) that
    /// copies its counters and `reads` to the host; returns the samples per pixel it adds and
    /// the read-backs.
    fn submit(&mut self, dispatches: u32, limit: u32, reads: Reads) -> GpuResult<Submission> {
        let mut params = Vec::with_capacity(dispatches as usize);
        let mut added = 0;
        for _ in 0..dispatches {
            let n = self.settings.samples_per_dispatch.min(limit - added);
            if n == 0 {
                break;
            }
            params.push(self.settings.params(self.next_sample() + added, n));
            added += n;
        }
        let mut frame = self.runtime.begin()?;
        let declared = self
            .compose
            .path_traced(&mut frame, &mut self.technique, &params, false)
            .and_then(|out| {
                let path = out
                    .path
                    .ok_or_else(|| GpuError::Invalid("no paths".into()))?;
                let (state, picture) = frame.read_back_all("readback", |r| {
                    let state = match reads.accumulation {
                        false => None,
                        true => Some(StateReadback {
                            accumulation: r.add(ACCUMULATION, out.linear)?,
                            aovs: match path.aovs.filter(|_| reads.aovs) {
                                None => None,
                                Some(ids) => {
                                    let mut read = Vec::with_capacity(ids.len());
                                    for (id, (key, _, _)) in ids.iter().zip(AOV_IMAGES) {
                                        read.push(r.add(HostKey::new(key), *id)?);
                                    }
                                    read.try_into().ok()
                                }
                            },
                            // The adaptive state goes with the accumulation: without it a
                            // resumed render could not go on deciding.
                            adaptive: match path.adaptive {
                                None => None,
                                Some(ids) => {
                                    let mut read = Vec::with_capacity(ids.len());
                                    for (id, (key, _)) in ids.iter().zip(ADAPTIVE_IMAGES) {
                                        read.push(r.add(HostKey::new(key), *id)?);
                                    }
                                    read.try_into().ok()
                                }
                            },
                        }),
                    };
                    let picture = match reads.picture {
                        false => None,
                        true => Some(r.add(PICTURE, out.picture)?),
                    };
                    Ok((state, picture))
                })?;
                Ok((path.counters_readback, state, picture))
            });
        // A frame begun is always submitted, so the frame slots stay in step.
        let submitted = frame.submit()?;
        let (counters, state, picture) = declared?;
        self.samples_done += added;
        if added > 0 || self.last_plan.is_none() {
            self.last_report = submitted.report;
            self.last_plan = self.runtime.last_plan().cloned();
        }
        self.in_flight.push_back(InFlight {
            frame: submitted.frame,
            samples: added,
            dispatches: params.len() as u32,
            host_bytes: submitted.host_bytes,
            submitted: Instant::now(),
            counters,
            checkpoint: None,
            next_sample: self.next_sample(),
        });
        Ok(Submission {
            added,
            state,
            picture,
        })
    }
}
