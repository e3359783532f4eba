//! The frame runtime: what every frame needs and no technique owns. One per device and scene,
//! made and held by the front end (`vkrt render`/`bench`, the viewer, tests):
//!
//! ```text
//! FrameRuntime   frames in flight, the executor (timestamps, transient pool), the descriptor
//!                and uniform rings, the persistent and history images, the per-slot host
//!                buffers; the scene's set 0 is the scene's own (SceneGpu::set0)
//!   begin()  -> Frame: a FrameGraph with the scene imported, uniforms pushed into the ring
//!   (techniques add their passes to the frame and return their outputs' ids)
//!   submit(frame) -> compile, record through the executor, submit; every persistent and history
//!                    image keeps the state the plan left it in, and history pairs swap
//!   read(readback) / try_read -> what a frame copied into a host buffer (a typed handle)
//! ```
//!
//! Techniques ask for long-lived images by name (`persistent_image`, `history`): the runtime
//! makes them on first use, remakes them when their description changes, imports them into
//! each frame's graph in the state the last frame left them in, and swaps history pairs, so no
//! technique tracks states, ping-pong parity or whether a history holds anything by hand.

mod frame;
mod host;

pub use frame::{Frame, History, ReadBacks, SceneIds};
pub use host::{HostKey, Readback};

use super::scene_gpu::SceneGpu;
use crate::gpu::descriptors::DynamicDescriptors;
use crate::gpu::frames::Frames;
use crate::gpu::memory::Image;
use crate::gpu::uniforms::DynamicUniforms;
use crate::gpu::{Context, GpuError, GpuResult};
use crate::graph::{
    Executor, FrameGraph, FrameReport, ImageDesc, ImportedBuffer, Imports, PassTimes, Plan,
    ResourceId, ResourceState,
};
use ash::vk;
use frame::FrameParts;
use host::HostBuffers;
use std::collections::HashMap;
use std::sync::Arc;

/// An image that lives across frames under one name.
struct PersistentImage {
    desc: ImageDesc,
    usage: vk::ImageUsageFlags,
    image: Image,
    state: ResourceState,
}

/// Two images that swap roles every frame: `images[current]` is written this frame.
struct HistoryPair {
    desc: ImageDesc,
    usage: vk::ImageUsageFlags,
    images: [Image; 2],
    states: [ResourceState; 2],
    current: usize,
    /// Frames submitted that wrote the pair since it was made.
    frames: u64,
}

/// The frame runtime (see the module docs).
pub struct FrameRuntime {
    ctx: Arc<Context>,
    scene: Arc<SceneGpu>,
    frames: Frames,
    executor: Executor,
    descriptors: DynamicDescriptors,
    uniforms: DynamicUniforms,
    scene_state: ResourceState,
    tlas_state: ResourceState,
    persistent: HashMap<String, PersistentImage>,
    histories: HashMap<String, HistoryPair>,
    host: HashMap<&'static str, HostBuffers>,
    last_plan: Option<Plan>,
    last_report: FrameReport,
}

/// What a submitted frame was.
#[derive(Clone, Copy, Debug)]
pub struct Submitted {
    pub frame: u64,
    pub slot: usize,
    pub report: FrameReport,
    /// Bytes the frame copied into host-visible buffers (its read-backs and counters).
    pub host_bytes: u64,
}

impl FrameRuntime {
    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        frames_in_flight: usize,
        name: &str,
    ) -> GpuResult<FrameRuntime> {
        if frames_in_flight == 0 {
            return Err(GpuError::Invalid("0 frames in flight".into()));
        }
        let mut executor = Executor::new(ctx);
        executor.enable_timestamps(frames_in_flight);
        // Uploads and acceleration-structure builds finished before this (each waited for its
        // fence); the first frame still orders itself after any device write, as a frame
        // reading data made elsewhere must.
        let uploaded = ResourceState::uploaded(vk::ImageLayout::UNDEFINED);
        Ok(FrameRuntime {
            ctx: ctx.clone(),
            scene,
            frames: Frames::new(ctx, frames_in_flight, name)?,
            executor,
            descriptors: DynamicDescriptors::new(ctx, frames_in_flight, 256),
            uniforms: DynamicUniforms::new(ctx, 4096),
            scene_state: uploaded.clone(),
            tlas_state: uploaded,
            persistent: HashMap::new(),
            histories: HashMap::new(),
            host: HashMap::new(),
            last_plan: None,
            last_report: FrameReport::default(),
        })
    }

    pub fn ctx(&self) -> &Arc<Context> {
        &self.ctx
    }

    pub fn scene(&self) -> &Arc<SceneGpu> {
        &self.scene
    }

    pub fn frames_in_flight(&self) -> usize {
        self.frames.count()
    }

    /// The newest frame known complete.
    pub fn completed(&self) -> Option<u64> {
        self.frames.completed()
    }

    /// The newest frame submitted.
    pub fn last_submitted(&self) -> Option<u64> {
        self.frames.last_submitted()
    }

    /// Waits for `frame`'s fence (and every frame before it).
    pub fn wait(&mut self, frame: u64) -> GpuResult<()> {
        self.frames.wait(frame)
    }

    pub fn wait_all(&mut self) -> GpuResult<()> {
        self.frames.wait_all()
    }

    /// Keeps `item` (a technique being replaced, with its pipelines) alive until every frame
    /// submitted so far has completed, then drops it: techniques own no frames, so whoever
    /// drops one while its frames may be in flight hands it here.
    pub fn retire(&mut self, item: impl std::any::Any + Send) {
        self.frames.defer(item);
    }

    /// GPU time per pass of the newest completed frame whose timestamps can be read without
    /// waiting.
    pub fn pass_times(&mut self) -> Option<&PassTimes> {
        self.executor.poll_pass_times(self.frames.completed())
    }

    /// The last submitted frame's compiled graph as Graphviz DOT.
    pub fn graph_dot(&self) -> Option<String> {
        self.last_plan.as_ref().map(Plan::to_dot)
    }

    pub fn last_plan(&self) -> Option<&Plan> {
        self.last_plan.as_ref()
    }

    pub fn last_report(&self) -> FrameReport {
        self.last_report
    }

    /// Starts a frame: waits for the frame that last used this slot and begins its command
    /// buffer; the scene is imported into the frame's graph.
    pub fn begin<'a>(&mut self) -> GpuResult<Frame<'_, 'a>> {
        let start = self.frames.begin()?;
        if let Err(e) = self.descriptors.begin_frame(start.frame, start.completed) {
            // A frame begun is always submitted, so the slots stay in step.
            self.frames.submit()?;
            return Err(e);
        }
        self.uniforms.begin_frame(start.frame, start.completed);
        let mut graph = FrameGraph::new();
        let imported = |state: &ResourceState| ImportedBuffer {
            size: 0,
            initial: state.clone(),
            final_state: None,
        };
        let g = graph.graph();
        let tlas = g.import_accel("tlas", imported(&self.tlas_state));
        let buffers = g.import_buffer("scene buffers", imported(&self.scene_state));
        let vertices = g.import_buffer("scene vertices", imported(&self.scene_state));
        let indices = g.import_buffer("scene indices", imported(&self.scene_state));
        let mut imports = Imports::default();
        imports
            .accel(tlas, &self.scene.tlas)
            .logical(buffers.0)
            .buffer(vertices, &self.scene.vertices)
            .buffer(indices, &self.scene.indices);
        let scene = SceneIds {
            tlas,
            buffers,
            vertices,
            indices,
        };
        Ok(Frame {
            runtime: self,
            parts: FrameParts {
                graph,
                start,
                imports,
                scene,
                persistent: Vec::new(),
                histories: Vec::new(),
                host: Vec::new(),
            },
            scene,
        })
    }

    fn finish(
        &mut self,
        frame: FrameParts<'_>,
        waits: &[(vk::Semaphore, vk::PipelineStageFlags)],
        signals: &[vk::Semaphore],
    ) -> GpuResult<Submitted> {
        let FrameParts {
            graph,
            start,
            imports,
            scene,
            persistent,
            histories,
            host,
        } = frame;
        let (graph, mut recorders) = graph.into_parts();
        let plan = match self.executor.compile(&graph) {
            Ok(plan) => plan,
            Err(e) => {
                self.frames.submit_with(waits, signals)?;
                return Err(GpuError::Invalid(format!("frame graph: {e}")));
            }
        };
        let recorded = self.executor.execute(
            &plan,
            start.cmd,
            start.frame,
            &imports,
            &mut self.descriptors,
            &mut self.frames,
            |pass, pc| recorders.record(pass, pc),
        );
        let submitted = self.frames.submit_with(waits, signals)?;
        let report = recorded?;
        let exit = |r: ResourceId| plan.exit_state(r).cloned();
        if let Some(s) = exit(scene.buffers.0) {
            self.scene_state = s;
        }
        if let Some(s) = exit(scene.tlas.0) {
            self.tlas_state = s;
        }
        for (key, id) in persistent {
            if let (Some(p), Some(s)) = (self.persistent.get_mut(&key), exit(id.0)) {
                p.state = s;
            }
        }
        for (key, pair) in histories {
            if let Some(h) = self.histories.get_mut(&key) {
                // The image written now is read as the previous one next frame; an image no
                // pass used keeps the state it had.
                let cur = h.current;
                if let Some(s) = exit(pair.current.0) {
                    h.states[cur] = s;
                }
                if let Some(s) = exit(pair.previous.0) {
                    h.states[1 - cur] = s;
                }
                h.current = 1 - cur;
                h.frames += 1;
            }
        }
        let mut host_bytes = 0;
        for key in host {
            if let Some(b) = self.host.get_mut(&key) {
                host_bytes += b.size;
                b.written[start.slot] = Some(submitted);
            }
        }
        self.last_report = report;
        self.last_plan = Some(plan);
        Ok(Submitted {
            frame: submitted,
            slot: start.slot,
            report,
            host_bytes,
        })
    }

    /// What `readback`'s frame copied, after waiting for that frame's fence; an error if a
    /// later frame of its slot has written over it.
    pub fn read<T: bytemuck::Pod>(&mut self, readback: &Readback<T>) -> GpuResult<Vec<T>> {
        self.frames.wait(readback.frame)?;
        self.try_read(readback)?.ok_or_else(|| {
            GpuError::Invalid(format!(
                "{readback:?} was written over by a later frame of its slot"
            ))
        })
    }

    /// What `readback`'s frame copied if that frame has completed, without waiting; None while
    /// it runs, or once a later frame of its slot has written over it.
    pub fn try_read<T: bytemuck::Pod>(
        &mut self,
        readback: &Readback<T>,
    ) -> GpuResult<Option<Vec<T>>> {
        let frame = readback.frame;
        if self.frames.completed().is_none_or(|c| c < frame) {
            return Ok(None);
        }
        let slot = self.frames.slot_of(frame);
        match self.host.get(readback.key) {
            Some(b) if b.written[slot] == Some(frame) => {
                Ok(Some(b.per_slot[slot].read(0, readback.count)?))
            }
            _ => Ok(None),
        }
    }

    /// Frames submitted that wrote history pair `key` (0 before its first frame, or if it was
    /// remade since).
    pub fn history_frames(&self, key: &str) -> u64 {
        self.histories.get(key).map_or(0, |h| h.frames)
    }
}

impl Drop for FrameRuntime {
    fn drop(&mut self) {
        // Everything the frames use is released only after their fences (Frames waits for
        // them when it is dropped, but the fields before it drop first).
        if let Err(e) = self.frames.wait_all() {
            log::error!("waiting for the frames in flight: {e}");
        }
    }
}
