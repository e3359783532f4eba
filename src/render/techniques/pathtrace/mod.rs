//! The path tracer as a technique: its persistent state (pipelines, camera, the pending clear)
//! and one function that adds one frame's passes to the frame graph:
//!
//! ```text
//! clear counters -> [clear accumulation] -> trace 0 -> accumulate 0 -> ... -> trace k -> accumulate k
//!                   (trace k+1 runs beside accumulate k: they share only the counters' chain)
//! ```
//!
//! Each trace writes its dispatch's sample sum and count into a transient image that only the
//! following accumulate reads, so the sample images of dispatches two apart share one physical
//! image, and a transient picture made from the accumulation (render/compose.rs adds the display
//! pass) aliases their memory. The accumulation is the runtime's persistent image: it lives
//! across frames in the state the last frame left it. The counters are this frame slot's host
//! buffer, the one thing every frame copies to the host; what else is read back, and when, is
//! the session's choice.
//!
//! `options.rs` holds the backend and sampler choices, `trace_pipeline.rs` the trace pass's
//! pipeline for either backend, `aov.rs` what the AOVs' running sums become.
//!
//! With AOVs on, the trace and accumulate passes are their AOV twins (pathtrace/trace_aov.*,
//! post/accumulate_aov.comp): each dispatch also writes four transient AOV sums, and each
//! accumulate folds them into four more persistent images (`AOV_IMAGES`); the beauty's arithmetic
//! is the same.

pub mod options;
pub mod raw_rays;
pub mod trace_pipeline;

use crate::gpu::alloc::Versioned;
use crate::gpu::memory::upload_image_to;
use crate::gpu::pipeline::ComputePipeline;
use crate::gpu::{Context, GpuError, GpuResult};
use crate::graph::{BufferId, ImageDesc, ImageId, ResourceState};
use crate::output::saved::state::RenderState;
use crate::render::gpu_types::{
    AdaptiveParams, CameraConstants, PathTraceParams, PathTraceStats, PostParams,
};
use crate::render::runtime::{Frame, HostKey, Readback};
use crate::render::scene_gpu::SceneFeatures;
use crate::render::{camera::camera_constants, Adaptive, Backend};
use crate::scene::Camera;
use crate::shaders;
use ash::vk;
use std::sync::Arc;
use trace_pipeline::TracePipeline;

/// The format of the running mean (rgb mean, a samples) and of each dispatch's samples.
pub const ACCUMULATION_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// The per-slot ray and invalid-sample counters.
const COUNTERS: HostKey<PathTraceStats> = HostKey::new("counters");

/// The AOVs' running state (post/accumulate_aov.comp), as the runtime's persistent images: for
/// each, its name there, its binding in the trace shader (that dispatch's sums) and its binding
/// in the accumulate shader (the running state).
pub const AOV_IMAGES: [(&str, &str, &str); 4] = [
    ("aov albedo depth", "aov_albedo_depth", "albedo_depth_mean"),
    ("aov normal hits", "aov_normal_hits", "normal_mean_hits"),
    ("aov position", "aov_position", "position_mean"),
    ("aov moments", "aov_moments", "moments"),
];

/// The ids of what one frame's passes made.
#[derive(Clone, Copy, Debug)]
pub struct PathTraceOutputs {
    /// The running mean (rgb) and per-pixel accepted samples (a), after this frame.
    pub accumulation: ImageId,
    /// The accumulation's version after this frame: a new one, unique in the process, each
    /// time a frame clears, restores or adds samples.
    pub version: u64,
    /// This frame's ray and invalid-sample counters, in the graph and as the host reads them.
    pub counters: BufferId,
    pub counters_readback: Readback<PathTraceStats>,
    /// The AOVs' running state in `AOV_IMAGES` order, when the technique makes them.
    pub aovs: Option<[ImageId; 4]>,
    /// Adaptive sampling's state in `ADAPTIVE_IMAGES` order, when it samples adaptively.
    pub adaptive: Option<[ImageId; 5]>,
    /// The last dispatch's own samples, when the frame traced any (the viewer's SVGF reads
    /// them): transients alive as long as a later pass reads them.
    pub last_dispatch: Option<DispatchImages>,
}

/// One dispatch's samples: colour sum and accepted samples (a), and with AOVs on, their sums in
/// `AOV_IMAGES` order (albedo and depth, normal and hits, position, moments).
#[derive(Clone, Copy, Debug)]
pub struct DispatchImages {
    pub samples: ImageId,
    pub aov_sums: Option<[ImageId; 4]>,
}

/// Adaptive sampling's persistent images (lib/adaptive_fold.glsl): for each, its name in the
/// runtime and its binding in the fold shader.
pub const ADAPTIVE_IMAGES: [(&str, &str); 5] = [
    ("adaptive half a", "half_a"),
    ("adaptive half b", "half_b"),
    ("adaptive output a", "output_a"),
    ("adaptive output b", "output_b"),
    ("adaptive moments", "adaptive_moments"),
];

/// What a path tracer is made to do, fixed for its life.
#[derive(Clone, Copy, Debug)]
pub struct TraceConfig {
    /// Resolved (not `Auto`).
    pub backend: Backend,
    /// The scene's (the trace pipeline is specialized to them).
    pub features: SceneFeatures,
    /// Trace and fold the AOVs beside the beauty (the beauty is the same either way).
    pub aov: bool,
    pub adaptive: Option<Adaptive>,
    /// Replaces the pipeline backend's raygen shader (tests plant bugs with it).
    pub raygen: Option<&'static shaders::Shader>,
    /// Replaces adaptive sampling's fold (tests plant a biased rule with it).
    pub adaptive_fold: Option<&'static shaders::Shader>,
}

/// The path tracer's persistent state.
pub struct PathTrace {
    trace: TracePipeline,
    /// Folds the beauty (and the AOVs): not run for the beauty alone with adaptive sampling,
    /// whose fold writes the accumulation itself.
    accumulate: ComputePipeline,
    /// Adaptive sampling's fold and its parameters.
    adaptive: Option<(ComputePipeline, AdaptiveParams)>,
    camera: Versioned<CameraConstants>,
    post: Versioned<PostParams>,
    width: u32,
    height: u32,
    /// The next frame clears the accumulation first.
    clear_pending: bool,
    /// Trace and fold the AOVs beside the beauty.
    aov: bool,
    /// The accumulation's version (`PathTraceOutputs::version`).
    version: u64,
    /// The state the next frame starts from instead of a clear (a resumed render).
    restore_pending: Option<RenderState>,
}

impl PathTrace {
    pub fn new(
        ctx: &Arc<Context>,
        config: &TraceConfig,
        camera: &Camera,
        width: u32,
        height: u32,
    ) -> GpuResult<PathTrace> {
        let pipeline = |shader: &shaders::Shader| {
            ComputePipeline::new(ctx, shader.spirv, &shader.layout, shader.path)
        };
        let aov = config.aov;
        let adaptive = match config.adaptive {
            None => None,
            Some(a) => {
                let fold = config.adaptive_fold.unwrap_or(&shaders::POST_ADAPTIVE_COMP);
                let params = AdaptiveParams {
                    threshold: a.threshold,
                    min_half: a.min_half(),
                };
                Some((pipeline(fold)?, params))
            }
        };
        Ok(PathTrace {
            trace: TracePipeline::path_trace(ctx, config)?,
            accumulate: pipeline(match (aov, config.adaptive.is_some()) {
                (false, _) => &shaders::POST_ACCUMULATE_COMP,
                (true, false) => &shaders::POST_ACCUMULATE_AOV_COMP,
                (true, true) => &shaders::POST_ACCUMULATE_AOV_ADAPTIVE_COMP,
            })?,
            adaptive,
            camera: Versioned::unique(camera_constants(camera, width, height)),
            post: Versioned::unique(PostParams {
                width,
                height,
                exposure: 1.0,
                post_pad: 0,
            }),
            width,
            height,
            clear_pending: true,
            version: next_version(),
            aov,
            restore_pending: None,
        })
    }

    /// Whether adaptive sampling decides which pixels take samples.
    pub fn adaptive(&self) -> bool {
        self.adaptive.is_some()
    }

    /// The image's width and height.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Looks through `camera` from the next frame on, and restarts the accumulation.
    pub fn set_camera(&mut self, camera: &Camera) {
        self.camera
            .set(camera_constants(camera, self.width, self.height));
        self.clear_pending = true;
    }

    /// The next frame clears the accumulation before it adds samples.
    pub fn restart(&mut self) {
        self.clear_pending = true;
        self.restore_pending = None;
    }

    /// The next frame starts from `state` (read back from an earlier render of this size, with
    /// AOV state exactly when this technique traces AOVs) instead of a clear: the persistent
    /// images are made anew holding its exact values.
    pub fn restore(&mut self, state: RenderState) -> GpuResult<()> {
        if (state.width, state.height) != (self.width, self.height)
            || state.aovs.is_some() != self.aov
            || state.adaptive.is_some() != self.adaptive.is_some()
            || (state.adaptive.iter().flatten()).any(|a| a.len() != 4 * state.pixels())
            || state.accumulation.len() != 4 * state.pixels()
            || state
                .aovs
                .iter()
                .flatten()
                .any(|a| a.len() != 4 * state.pixels())
        {
            return Err(GpuError::Invalid(format!(
                "a {}x{} state {} AOVs cannot restore a {}x{} path tracer {} AOVs (or they differ in adaptive sampling)",
                state.width,
                state.height,
                if state.aovs.is_some() {
                    "with"
                } else {
                    "without"
                },
                self.width,
                self.height,
                if self.aov { "with" } else { "without" },
            )));
        }
        self.clear_pending = false;
        self.restore_pending = Some(state);
        Ok(())
    }

    /// Adds one frame of passes: one trace and one accumulate per entry of `dispatches` (none
    /// is fine: the frame then only clears, if a clear is pending).
    pub fn add_passes<'a>(
        &'a mut self,
        frame: &mut Frame<'_, 'a>,
        dispatches: &[PathTraceParams],
    ) -> GpuResult<PathTraceOutputs> {
        let clear = std::mem::take(&mut self.clear_pending);
        let restore = self.restore_pending.take();
        if clear || restore.is_some() || !dispatches.is_empty() {
            self.version = next_version();
        }
        let version = self.version;
        let this: &'a PathTrace = self;
        let (w, h) = (this.width, this.height);
        let desc = ImageDesc::new_2d(w, h, ACCUMULATION_FORMAT);
        let camera = frame.uniform(&this.camera)?;
        let post = frame.uniform(&this.post)?;
        let scene = frame.scene_set(this.trace.layout())?;
        let (counters, counters_readback) =
            frame.host_buffer(COUNTERS, 1, vk::BufferUsageFlags::STORAGE_BUFFER)?;
        let usage = vk::ImageUsageFlags::STORAGE
            | vk::ImageUsageFlags::TRANSFER_SRC
            | vk::ImageUsageFlags::TRANSFER_DST;
        let state_image = |frame: &mut Frame<'_, 'a>, key: &str, data: Option<&Vec<f32>>| match data
        {
            None => frame.persistent_image(key, desc, usage),
            Some(texels) => frame.replace_persistent_image(key, desc, usage, |ctx, image| {
                upload_image_to(
                    ctx,
                    image,
                    &[bytemuck::cast_slice(texels)],
                    vk::ImageLayout::GENERAL,
                    vk::PipelineStageFlags2::ALL_COMMANDS,
                    vk::AccessFlags2::MEMORY_READ | vk::AccessFlags2::MEMORY_WRITE,
                )?;
                Ok(ResourceState::uploaded(vk::ImageLayout::GENERAL))
            }),
        };
        let accumulation = state_image(
            frame,
            "accumulation",
            restore.as_ref().map(|s| &s.accumulation),
        )?;
        let aovs = match this.aov {
            false => None,
            true => {
                let mut ids = Vec::with_capacity(AOV_IMAGES.len());
                for (k, (name, _, _)) in AOV_IMAGES.iter().enumerate() {
                    let data = restore
                        .as_ref()
                        .and_then(|s| s.aovs.as_ref())
                        .map(|a| &a[k]);
                    ids.push(state_image(frame, name, data)?);
                }
                Some([ids[0], ids[1], ids[2], ids[3]])
            }
        };
        let adaptive = match &this.adaptive {
            None => None,
            Some(_) => {
                let mut ids = Vec::with_capacity(ADAPTIVE_IMAGES.len());
                for (k, (name, _)) in ADAPTIVE_IMAGES.iter().enumerate() {
                    let data = (restore.as_ref())
                        .and_then(|s| s.adaptive.as_ref())
                        .map(|a| &a[k]);
                    ids.push(state_image(frame, name, data)?);
                }
                Some(ids)
            }
        };
        let g = frame.graph();
        g.fill_buffer("clear counters", counters, 0);
        if clear {
            g.clear_image("clear accumulation", accumulation, [0.0; 4]);
            for (id, (name, _, _)) in aovs.iter().flatten().zip(AOV_IMAGES) {
                g.clear_image(&format!("clear {name}"), *id, [0.0; 4]);
            }
            for (id, (name, _)) in adaptive.iter().flatten().zip(ADAPTIVE_IMAGES) {
                g.clear_image(&format!("clear {name}"), *id, [0.0; 4]);
            }
        }
        let mut last_dispatch = None;
        for (k, params) in dispatches.iter().enumerate() {
            let samples = g.graph().transient_image(&format!("samples {k}"), desc);
            let sums = aovs.map(|_| {
                AOV_IMAGES.map(|(_, sum, _)| g.graph().transient_image(&format!("{sum} {k}"), desc))
            });
            last_dispatch = Some(DispatchImages {
                samples,
                aov_sums: sums,
            });
            // Adaptive sampling's half-B sums and squared luminances, and the converged flags.
            let halves = adaptive.as_ref().map(|state| {
                let b = g.graph().transient_image(&format!("samples b {k}"), desc);
                let sq = g.graph().transient_image(&format!("samples sq {k}"), desc);
                (b, sq, state[4])
            });
            let mut trace = g
                .shader(&format!("trace {k}"), this.trace.pass())
                .static_set(scene)
                .uniform("camera", camera)
                .image("samples", samples)
                .buffer("stats", counters)
                .push(params);
            for (id, (_, sum, _)) in sums.iter().flatten().zip(AOV_IMAGES) {
                trace = trace.image(sum, *id);
            }
            if let Some((b, sq, moments)) = halves {
                trace = trace
                    .image("adaptive_moments", moments)
                    .image("samples_b", b)
                    .image("samples_sq", sq);
            }
            this.trace.launch(trace, w, h)?;
            // With adaptive sampling the beauty is the fold's; the AOVs are still folded here.
            if this.adaptive.is_none() || aovs.is_some() {
                let mut accumulate = g
                    .compute(&format!("accumulate {k}"), &this.accumulate)
                    .uniform("post", post)
                    .image("samples", samples)
                    .image("accumulation", accumulation);
                if let (Some(sums), Some(state)) = (sums, aovs) {
                    for ((sum, state), (_, sum_name, state_name)) in
                        sums.iter().zip(state).zip(AOV_IMAGES)
                    {
                        accumulate = accumulate.image(sum_name, *sum).image(state_name, state);
                    }
                }
                // The variance's running mean is the halves' (the accumulation holds the picture).
                if let Some(state) = &adaptive {
                    accumulate = accumulate
                        .image("half_a", state[0])
                        .image("half_b", state[1]);
                }
                accumulate.dispatch_2d(w, h)?;
            }
            if let (Some((fold, params)), Some(state), Some((b, sq, _))) =
                (&this.adaptive, &adaptive, halves)
            {
                let mut pass = g
                    .compute(&format!("adaptive {k}"), fold)
                    .uniform("post", post)
                    .image("samples", samples)
                    .image("samples_b", b)
                    .image("samples_sq", sq)
                    .image("accumulation", accumulation)
                    .push(params);
                for (id, (_, binding)) in state.iter().zip(ADAPTIVE_IMAGES) {
                    pass = pass.image(binding, *id);
                }
                pass.dispatch_2d(w, h)?;
            }
        }
        Ok(PathTraceOutputs {
            accumulation,
            version,
            counters,
            counters_readback,
            aovs,
            adaptive: adaptive.and_then(|ids| ids.try_into().ok()),
            last_dispatch,
        })
    }
}

/// A version no accumulation of this process has had: the kept picture of one technique is never
/// taken for another's.
fn next_version() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}
