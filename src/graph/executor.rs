//! The executor: turns a compiled `Plan` into commands. Per frame it takes the plan's memory
//! groups from the transient pool (or allocates them), records before every level one
//! vkCmdPipelineBarrier2 with all of that level's image barriers and one global memory
//! barrier for its buffer dependencies, wraps every pass in a debug-utils label and hands it
//! a `PassContext` that resolves resource ids to handles and views and binds descriptor sets by
//! binding name. At the end of the frame the groups go back to the pool, to be taken by the
//! next frame with the same plan; what is not taken for a few frames is destroyed after the
//! GPU is done with it.
//!
//! With `enable_timestamps`, every pass is bracketed by two timestamps (vkCmdWriteTimestamp2,
//! ALL_COMMANDS) into its frame slot's query pool, and the frame by two more (before the first
//! barrier batch and after the last). A slot's results are read, without waiting, once its
//! frame is known complete: at the next `execute` (any slot whose frame `Frames` has seen
//! finish, and always the slot about to be reused, before its queries are reset) or from
//! `poll_pass_times`.

use super::access::{Access, Sync, ViewKind};
use super::memory::{full_range, requirement_or_estimate, GroupKey, VkGroup};
use super::plan::Plan;
use super::pool::TransientPool;
use super::resource::{AccelId, BufferId, ImageId, PassId, ResourceId, TransientDesc};
use super::schedule::Usage;
use super::transient::{CompileOptions, MemoryReport, MemoryRequirement};
use super::{Graph, GraphError};
use crate::gpu::accel::AccelerationStructure;
use crate::gpu::descriptors::bind::resolve;
use crate::gpu::descriptors::{write_named, BoundSet, Descriptor, DynamicDescriptors};
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::frames::Frames;
use crate::gpu::graphics_pipeline::GraphicsPipeline;
use crate::gpu::memory::{Buffer, Image};
use crate::gpu::pipeline::{ComputePipeline, PipelineLayout};
use crate::gpu::rt_pipeline::RayTracingPipeline;
use crate::gpu::timestamps::{TimestampQueries, TimestampReading};
use crate::gpu::uniforms::UniformBinding;
use crate::gpu::Context;
use ash::vk;
use std::collections::HashMap;
use std::sync::Arc;

/// A resource's Vulkan handles this frame.
#[derive(Clone, Debug)]
pub enum Handle {
    Image {
        raw: vk::Image,
        views: Vec<(ViewKind, vk::ImageView)>,
    },
    Buffer {
        raw: vk::Buffer,
        size: u64,
    },
    Accel {
        raw: vk::AccelerationStructureKHR,
    },
}

/// Handles of the imported resources of a frame.
#[derive(Default)]
pub struct Imports {
    handles: HashMap<ResourceId, Handle>,
}

impl Imports {
    /// An image made outside the graph; its one view serves every kind of use.
    pub fn image(&mut self, id: ImageId, image: &Image) -> &mut Self {
        let views = [
            ViewKind::Sampled,
            ViewKind::Storage,
            ViewKind::ColorAttachment,
            ViewKind::DepthAttachment,
        ]
        .map(|k| (k, image.view))
        .to_vec();
        self.handles.insert(
            id.0,
            Handle::Image {
                raw: image.raw,
                views,
            },
        );
        self
    }

    pub fn buffer(&mut self, id: BufferId, buffer: &Buffer) -> &mut Self {
        self.handles.insert(
            id.0,
            Handle::Buffer {
                raw: buffer.raw,
                size: buffer.size,
            },
        );
        self
    }

    pub fn accel(&mut self, id: AccelId, accel: &AccelerationStructure) -> &mut Self {
        self.handles.insert(id.0, Handle::Accel { raw: accel.raw });
        self
    }

    /// A resource with no handle of its own (a stand-in for several scene buffers whose
    /// dependencies the graph tracks as one; its barriers are global memory barriers anyway).
    pub fn logical(&mut self, id: ResourceId) -> &mut Self {
        self.handles.insert(
            id,
            Handle::Buffer {
                raw: vk::Buffer::null(),
                size: 0,
            },
        );
        self
    }
}

/// What a pass binds to a shader binding, by resource id or directly.
#[derive(Clone, Copy, Debug)]
pub enum Bind {
    /// A storage image (GENERAL), or a sampled one if the binding is a combined image sampler
    /// (then `Sampled` gives the sampler).
    Image(ImageId),
    Sampled(ImageId, vk::Sampler),
    /// Storage or uniform buffer, whole.
    Buffer(BufferId),
    Accel(AccelId),
    Uniform(UniformBinding),
}

/// Counts of one executed frame, for `vkrt bench` and the closing notes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameReport {
    pub passes: usize,
    pub levels: usize,
    /// vkCmdPipelineBarrier2 calls (at most one per level, plus the final batch).
    pub barrier_calls: u32,
    pub image_barriers: u32,
    pub memory_barriers: u32,
    pub memory: MemoryReport,
    pub groups: usize,
    /// Groups allocated this frame (not found in the pool).
    pub groups_created: usize,
    pub descriptor_sets: u32,
}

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

struct PassTiming {
    queries: TimestampQueries,
    /// Per slot: the frame whose queries it holds and its pass names, in query order.
    names: Vec<Option<(u64, Vec<String>)>>,
    latest: Option<PassTimes>,
}

impl PassTiming {
    /// Reads what completed and keeps the newest frame's times.
    fn collect(&mut self, completed: Option<u64>) -> GpuResult<()> {
        let Some(TimestampReading { frame, slot, ticks }) = self.queries.collect(completed)? else {
            return Ok(());
        };
        if self.latest.as_ref().is_some_and(|l| l.frame >= frame) {
            return Ok(());
        }
        let Some(Some((named, names))) = self.names.get(slot) else {
            return Ok(());
        };
        let n = names.len();
        if *named != frame || ticks.len() != 2 * n + 2 {
            return Ok(());
        }
        let clock = self.queries.clock();
        self.latest = Some(PassTimes {
            frame,
            passes: names
                .iter()
                .enumerate()
                .map(|(i, name)| {
                    (
                        name.clone(),
                        clock.elapsed_ms(ticks[2 * i], ticks[2 * i + 1]),
                    )
                })
                .collect(),
            total_ms: clock.elapsed_ms(ticks[2 * n], ticks[2 * n + 1]),
        });
        Ok(())
    }
}

pub struct Executor {
    ctx: Arc<Context>,
    pool: TransientPool<GroupKey, VkGroup>,
    requirements: HashMap<(TransientDesc, Usage), MemoryRequirement>,
    timing: Option<PassTiming>,
    /// Frames a pooled group may go unused before it is destroyed.
    pub keep_frames: u64,
    pub options: CompileOptions,
}

impl Executor {
    pub fn new(ctx: &Arc<Context>) -> Executor {
        Executor {
            ctx: ctx.clone(),
            pool: TransientPool::default(),
            requirements: HashMap::new(),
            timing: None,
            keep_frames: 4,
            options: CompileOptions::default(),
        }
    }

    /// Compiles `graph` with this device's memory requirements (cached per description and
    /// usage, so a graph compiled every frame queries nothing after the first).
    pub fn compile(&mut self, graph: &Graph) -> Result<Plan, GraphError> {
        let ctx = &self.ctx;
        let cache = &mut self.requirements;
        graph.compile(self.options, |desc, usage| {
            *cache
                .entry((*desc, usage.clone()))
                .or_insert_with(|| requirement_or_estimate(ctx, desc, usage))
        })
    }

    /// Times every pass of every frame executed from now on with GPU timestamps, in query
    /// pools for `slots` frame slots (the `Frames` count; more are added if a frame's slot
    /// needs them). Returns false, and times nothing, when the queue writes no timestamps
    /// (`timestampValidBits` 0).
    pub fn enable_timestamps(&mut self, slots: usize) -> bool {
        if self.timing.is_none() {
            self.timing =
                TimestampQueries::new(&self.ctx, slots, "render graph").map(|queries| PassTiming {
                    queries,
                    names: Vec::new(),
                    latest: None,
                });
        }
        self.timing.is_some()
    }

    /// The pass times of the newest frame whose timestamps have been read; `None` before the
    /// first is, or when timing is off or unavailable. Results are read when `execute` reuses a
    /// frame slot, so this trails the newest frame by up to the frames in flight; see
    /// `poll_pass_times`.
    pub fn pass_times(&self) -> Option<&PassTimes> {
        self.timing.as_ref()?.latest.as_ref()
    }

    /// Reads, without waiting, the timestamps of every frame up to `completed` (the newest frame
    /// whose fence was seen signalled, `Frames::completed`) not read yet, then gives
    /// `pass_times`. A failure to read is logged and leaves the times as they were.
    pub fn poll_pass_times(&mut self, completed: Option<u64>) -> Option<&PassTimes> {
        let timing = self.timing.as_mut()?;
        if let Err(e) = timing.collect(completed) {
            log::warn!("reading render-graph timestamps: {e}");
        }
        timing.latest.as_ref()
    }

    /// Pooled groups waiting for a frame to take them.
    pub fn pooled(&self) -> usize {
        self.pool.len()
    }

    /// Records `plan` into `cmd` for frame `frame`. `record` is called once per live pass, in
    /// level order, inside the pass's debug label.
    #[allow(clippy::too_many_arguments)]
    pub fn execute(
        &mut self,
        plan: &Plan,
        cmd: vk::CommandBuffer,
        frame: u64,
        imports: &Imports,
        descriptors: &mut DynamicDescriptors,
        frames: &mut Frames,
        mut record: impl FnMut(PassId, &mut PassContext<'_>) -> GpuResult<()>,
    ) -> GpuResult<FrameReport> {
        let mut report = FrameReport {
            passes: plan.levels.iter().map(Vec::len).sum(),
            levels: plan.levels.len(),
            memory: plan.memory,
            groups: plan.groups.len(),
            ..Default::default()
        };
        // Memory groups, from the pool where the plan matches an earlier frame's.
        let mut groups: Vec<(GroupKey, VkGroup)> = Vec::with_capacity(plan.groups.len());
        for g in 0..plan.groups.len() {
            let key = GroupKey::of(plan, g);
            let group = match self.pool.take(&key) {
                Some(group) => group,
                None => {
                    report.groups_created += 1;
                    VkGroup::create(&self.ctx, plan, g, |p| physical_name(plan, p))?
                }
            };
            groups.push((key, group));
        }
        let handles = self.handles(plan, &groups, imports)?;
        let (image_entry, buffer_entry) = frame_boundary(plan, &groups);

        // Timestamps: read what completed (this slot's last frame among it: `Frames::begin`
        // waited for it), then reset this slot's queries for this frame.
        let slot = frames.slot_of(frame);
        let pass_count = report.passes as u32;
        if let Some(t) = self.timing.as_mut() {
            t.collect(frames.completed())?;
            t.queries
                .begin(cmd, slot, frame, 2 * pass_count + 2, frames)?;
        }
        // Queries 2i and 2i + 1 bracket the i-th pass recorded, 2n and 2n + 1 the frame. Each
        // is written when all earlier commands have finished (ALL_COMMANDS).
        let stamp = |query: u32| {
            if let Some(t) = self.timing.as_ref() {
                t.queries
                    .write(cmd, slot, query, vk::PipelineStageFlags2::ALL_COMMANDS);
            }
        };
        stamp(2 * pass_count);
        let mut timed = 0u32;

        for (level, passes) in plan.levels.iter().enumerate() {
            self.barriers(
                plan,
                cmd,
                level,
                &handles,
                &image_entry,
                &buffer_entry,
                &mut report,
            )?;
            for &pass in passes {
                let name = &plan.passes[pass.0 as usize].name;
                self.ctx.begin_label(cmd, name);
                stamp(2 * timed);
                let mut pc = PassContext {
                    cmd,
                    pass,
                    ctx: &self.ctx,
                    plan,
                    handles: &handles,
                    descriptors,
                    name,
                    sets: 0,
                };
                let result = record(pass, &mut pc);
                report.descriptor_sets += pc.sets;
                stamp(2 * timed + 1);
                timed += 1;
                self.ctx.end_label(cmd);
                result?;
            }
        }
        self.barriers(
            plan,
            cmd,
            plan.levels.len(),
            &handles,
            &image_entry,
            &buffer_entry,
            &mut report,
        )?;
        stamp(2 * pass_count + 1);
        if let Some(t) = self.timing.as_mut() {
            t.queries.finish(slot);
            let names = plan
                .levels
                .iter()
                .flatten()
                .map(|p| plan.passes[p.0 as usize].name.clone())
                .collect();
            if t.names.len() <= slot {
                t.names.resize(slot + 1, None);
            }
            t.names[slot] = Some((frame, names));
        }

        // Back to the pool, remembering what the next user must wait for.
        for (g, (key, mut group)) in groups.into_iter().enumerate() {
            group.exit = plan.groups[g]
                .members
                .iter()
                .fold(Sync::NONE, |acc, &p| acc.union(plan.physical_exit[p]));
            self.pool.give(key, group, frame);
        }
        for stale in self.pool.evict(frame, self.keep_frames) {
            frames.defer(stale);
        }
        Ok(report)
    }

    fn handles(
        &self,
        plan: &Plan,
        groups: &[(GroupKey, VkGroup)],
        imports: &Imports,
    ) -> GpuResult<Vec<Option<Handle>>> {
        let mut member_of = vec![(0, 0); plan.physical.len()];
        for (g, group) in plan.groups.iter().enumerate() {
            for (i, &p) in group.members.iter().enumerate() {
                member_of[p] = (g, i);
            }
        }
        let mut handles = vec![None; plan.resources.len()];
        for (r, res) in plan.resources.iter().enumerate() {
            if res.lifetime.is_none() {
                continue;
            }
            handles[r] = match res.physical {
                Some(p) => {
                    let (g, i) = member_of[p];
                    let m = &groups[g].1.members[i];
                    Some(match m.desc {
                        TransientDesc::Image(_) => Handle::Image {
                            raw: m.image,
                            views: m.views.clone(),
                        },
                        TransientDesc::Buffer(b) => Handle::Buffer {
                            raw: m.buffer,
                            size: b.size,
                        },
                    })
                }
                None => Some(
                    imports
                        .handles
                        .get(&ResourceId(r as u32))
                        .cloned()
                        .ok_or_else(|| {
                            GpuError::Invalid(format!(
                                "render graph: imported resource '{}' has no handle",
                                res.name
                            ))
                        })?,
                ),
            };
        }
        Ok(handles)
    }

    /// Records batch `level` (the final batch when `level` is the level count) as one
    /// vkCmdPipelineBarrier2.
    #[allow(clippy::too_many_arguments)]
    fn barriers(
        &self,
        plan: &Plan,
        cmd: vk::CommandBuffer,
        level: usize,
        handles: &[Option<Handle>],
        image_entry: &HashMap<(usize, ResourceId), Sync>,
        buffer_entry: &HashMap<usize, (Sync, Sync)>,
        report: &mut FrameReport,
    ) -> GpuResult<()> {
        let batch = &plan.batches[level];
        let mut images = Vec::with_capacity(batch.images.len());
        for b in &batch.images {
            let res = &plan.resources[b.resource.0 as usize];
            let (Some(Handle::Image { raw, .. }), Some(desc)) =
                (&handles[b.resource.0 as usize], res.image)
            else {
                return Err(GpuError::Invalid(format!(
                    "render graph: barrier on '{}', which has no image",
                    res.name
                )));
            };
            let src = match image_entry.get(&(level, b.resource)) {
                Some(extra) => b.src.union(*extra),
                None => b.src,
            };
            // A final state of UNDEFINED means "whatever": keep the layout.
            let new_layout = if b.new_layout == vk::ImageLayout::UNDEFINED {
                b.old_layout
            } else {
                b.new_layout
            };
            images.push(
                vk::ImageMemoryBarrier2::default()
                    .src_stage_mask(src.stage)
                    .src_access_mask(src.access)
                    .dst_stage_mask(b.dst.stage)
                    .dst_access_mask(b.dst.access)
                    .old_layout(b.old_layout)
                    .new_layout(new_layout)
                    .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .image(*raw)
                    .subresource_range(full_range(&desc)),
            );
        }
        let mut global = batch.global();
        if let Some(&(src, dst)) = buffer_entry.get(&level) {
            global = Some(match global {
                Some((s, d)) => (s.union(src), d.union(dst)),
                None => (src, dst),
            });
        }
        let memory: Vec<vk::MemoryBarrier2> = global
            .filter(|(s, d)| !(s.is_empty() && d.is_empty()))
            .map(|(src, dst)| {
                vk::MemoryBarrier2::default()
                    .src_stage_mask(src.stage)
                    .src_access_mask(src.access)
                    .dst_stage_mask(dst.stage)
                    .dst_access_mask(dst.access)
            })
            .into_iter()
            .collect();
        if images.is_empty() && memory.is_empty() {
            return Ok(());
        }
        let info = vk::DependencyInfo::default()
            .image_memory_barriers(&images)
            .memory_barriers(&memory);
        // SAFETY: recording command buffer; every image handle is alive this frame.
        unsafe { self.ctx.device.cmd_pipeline_barrier2(cmd, &info) };
        report.barrier_calls += 1;
        report.image_barriers += images.len() as u32;
        report.memory_barriers += memory.len() as u32;
        Ok(())
    }
}

fn physical_name(plan: &Plan, p: usize) -> String {
    let names: Vec<&str> = plan.physical[p]
        .occupants
        .iter()
        .map(|r| plan.resources[r.0 as usize].name.as_str())
        .collect();
    format!("transient {p}: {}", names.join(" / "))
}

/// The frame boundary Part A leaves to the executor: a pooled group's memory was last used by
/// an earlier frame, possibly still running. The first use of each member this frame waits for
/// what that frame left (`VkGroup::exit`): an image through its entry barrier (from UNDEFINED,
/// whose layout transition must itself wait), a buffer through the level's global barrier.
#[allow(clippy::type_complexity)]
fn frame_boundary(
    plan: &Plan,
    groups: &[(GroupKey, VkGroup)],
) -> (
    HashMap<(usize, ResourceId), Sync>,
    HashMap<usize, (Sync, Sync)>,
) {
    let mut images = HashMap::new();
    let mut buffers: HashMap<usize, (Sync, Sync)> = HashMap::new();
    for (g, (_, group)) in groups.iter().enumerate() {
        if group.exit.is_empty() {
            continue;
        }
        for &p in &plan.groups[g].members {
            let phys = &plan.physical[p];
            let level = phys.lifetime.first;
            let first = phys.occupants[0];
            match phys.desc {
                TransientDesc::Image(_) => {
                    images.insert((level, first), group.exit);
                }
                TransientDesc::Buffer(_) => {
                    let dst = plan.level_uses[level]
                        .iter()
                        .find(|u| u.resource == first)
                        .map_or(Sync::NONE, |u| u.sync);
                    let e = buffers.entry(level).or_insert((Sync::NONE, Sync::NONE));
                    *e = (e.0.union(group.exit), e.1.union(dst));
                }
            }
        }
    }
    (images, buffers)
}

/// What a pass's record closure works with.
pub struct PassContext<'a> {
    pub cmd: vk::CommandBuffer,
    pub pass: PassId,
    ctx: &'a Context,
    plan: &'a Plan,
    handles: &'a [Option<Handle>],
    descriptors: &'a mut DynamicDescriptors,
    name: &'a str,
    sets: u32,
}

impl PassContext<'_> {
    pub fn device(&self) -> &ash::Device {
        &self.ctx.device
    }

    pub fn name(&self) -> &str {
        self.name
    }

    fn declared(&self, r: ResourceId) -> GpuResult<&Handle> {
        let pass = &self.plan.passes[self.pass.0 as usize];
        if !pass.uses.iter().any(|u| u.resource == r) {
            return Err(GpuError::Invalid(format!(
                "pass '{}' uses '{}', which it did not declare",
                pass.name, self.plan.resources[r.0 as usize].name
            )));
        }
        self.handles[r.0 as usize].as_ref().ok_or_else(|| {
            GpuError::Invalid(format!(
                "pass '{}': '{}' has no handle",
                pass.name, self.plan.resources[r.0 as usize].name
            ))
        })
    }

    pub fn image(&self, id: ImageId) -> GpuResult<vk::Image> {
        match self.declared(id.0)? {
            Handle::Image { raw, .. } => Ok(*raw),
            _ => Err(self.wrong_type(id.0, "an image")),
        }
    }

    pub fn view(&self, id: ImageId, kind: ViewKind) -> GpuResult<vk::ImageView> {
        match self.declared(id.0)? {
            Handle::Image { views, .. } => views
                .iter()
                .find(|(k, _)| *k == kind)
                .map(|(_, v)| *v)
                .ok_or_else(|| {
                    GpuError::Invalid(format!(
                        "pass '{}': '{}' has no {kind:?} view (no pass declared such a use)",
                        self.name, self.plan.resources[id.0 .0 as usize].name
                    ))
                }),
            _ => Err(self.wrong_type(id.0, "an image")),
        }
    }

    /// The layout this pass sees `id` in.
    pub fn layout(&self, id: ImageId) -> GpuResult<vk::ImageLayout> {
        self.declared(id.0)?;
        self.plan
            .image_layout(self.pass, id)
            .ok_or_else(|| self.wrong_type(id.0, "an image used in this level"))
    }

    pub fn buffer(&self, id: BufferId) -> GpuResult<vk::Buffer> {
        match self.declared(id.0)? {
            Handle::Buffer { raw, .. } => Ok(*raw),
            _ => Err(self.wrong_type(id.0, "a buffer")),
        }
    }

    fn wrong_type(&self, r: ResourceId, what: &str) -> GpuError {
        GpuError::Invalid(format!(
            "pass '{}': '{}' is not {what}",
            self.name, self.plan.resources[r.0 as usize].name
        ))
    }

    fn descriptor(&self, bind: Bind, ty: vk::DescriptorType, name: &str) -> GpuResult<Descriptor> {
        Ok(match bind {
            Bind::Image(id) if ty == vk::DescriptorType::STORAGE_IMAGE => {
                let layout = self.layout(id)?;
                if layout != vk::ImageLayout::GENERAL {
                    return Err(GpuError::Invalid(format!(
                        "pass '{}': '{name}' is a storage image but the pass sees it in {layout:?}",
                        self.name
                    )));
                }
                Descriptor::StorageImage(self.view(id, ViewKind::Storage)?)
            }
            Bind::Image(id) => {
                return Err(GpuError::Invalid(format!(
                    "pass '{}': '{name}' ({ty:?}) needs a sampler: bind '{}' with Bind::Sampled",
                    self.name, self.plan.resources[id.0 .0 as usize].name
                )))
            }
            Bind::Sampled(id, sampler) => {
                Descriptor::Sampled(self.view(id, ViewKind::Sampled)?, sampler, self.layout(id)?)
            }
            Bind::Buffer(id) => {
                let info = vk::DescriptorBufferInfo::default()
                    .buffer(self.buffer(id)?)
                    .offset(0)
                    .range(vk::WHOLE_SIZE);
                if ty == vk::DescriptorType::UNIFORM_BUFFER {
                    Descriptor::Uniform(UniformBinding {
                        buffer: info.buffer,
                        offset: 0,
                        range: vk::WHOLE_SIZE,
                    })
                } else {
                    Descriptor::StorageBuffer(info)
                }
            }
            Bind::Accel(id) => match self.declared(id.0)? {
                Handle::Accel { raw } => Descriptor::Accel(*raw),
                _ => return Err(self.wrong_type(id.0, "an acceleration structure")),
            },
            Bind::Uniform(u) => Descriptor::Uniform(u),
        })
    }

    /// Binds `pipeline` and its descriptor sets: the static sets given whole, every other set
    /// allocated from this frame's ring and written from `named` by binding name.
    pub fn bind_compute(
        &mut self,
        pipeline: &ComputePipeline,
        statics: &[BoundSet],
        named: &[(&str, Bind)],
    ) -> GpuResult<()> {
        self.bind(
            vk::PipelineBindPoint::COMPUTE,
            pipeline.raw,
            &pipeline.layout,
            &pipeline.name,
            statics,
            named,
        )
    }

    /// `bind_compute` for a ray-tracing pipeline.
    pub fn bind_ray_tracing(
        &mut self,
        pipeline: &RayTracingPipeline,
        statics: &[BoundSet],
        named: &[(&str, Bind)],
    ) -> GpuResult<()> {
        self.bind(
            vk::PipelineBindPoint::RAY_TRACING_KHR,
            pipeline.raw,
            &pipeline.layout,
            &pipeline.name,
            statics,
            named,
        )
    }

    fn bind(
        &mut self,
        point: vk::PipelineBindPoint,
        pipeline: vk::Pipeline,
        layout: &PipelineLayout,
        pipeline_name: &str,
        statics: &[BoundSet],
        named: &[(&str, Bind)],
    ) -> GpuResult<()> {
        let what = format!("pass '{}' ({pipeline_name})", self.name);
        let mut resolved: Vec<(u32, &str, Descriptor)> = Vec::with_capacity(named.len());
        for &(name, bind) in named {
            let (set, _, ty) = resolve(layout, &what, name)?;
            resolved.push((set, name, self.descriptor(bind, ty, name)?));
        }
        let device = &self.ctx.device;
        // SAFETY: recording command buffer; the pipeline outlives the frame (owner's duty).
        unsafe { device.cmd_bind_pipeline(self.cmd, point, pipeline) };
        for (set, keys) in layout.sets.iter().enumerate() {
            let set = set as u32;
            let raw = if let Some(s) = statics.iter().find(|s| s.set == set) {
                s.raw
            } else if keys.is_empty() {
                continue;
            } else {
                let here: Vec<(&str, Descriptor)> = resolved
                    .iter()
                    .filter(|(s, _, _)| *s == set)
                    .map(|&(_, n, d)| (n, d))
                    .collect();
                let count: u32 = keys.iter().map(|k| k.count.max(1)).sum();
                let raw = self.descriptors.allocate(
                    layout.set_layouts[set as usize],
                    count,
                    &format!("{what} set {set}"),
                )?;
                write_named(self.ctx, layout, set, raw, &what, &here)?;
                self.sets += 1;
                raw
            };
            // SAFETY: the set was allocated with this pipeline layout's set layout.
            unsafe {
                device.cmd_bind_descriptor_sets(self.cmd, point, layout.raw, set, &[raw], &[])
            };
        }
        Ok(())
    }

    pub fn push_constants<T: bytemuck::Pod>(&self, pipeline: &ComputePipeline, value: &T) {
        self.push_constants_to(&pipeline.layout, value);
    }

    /// Push constants for whatever pipeline `layout` belongs to (compute or ray tracing).
    pub fn push_constants_to<T: bytemuck::Pod>(&self, layout: &PipelineLayout, value: &T) {
        // SAFETY: the pipeline layout declares push constants of this size (reflected).
        unsafe {
            self.ctx.device.cmd_push_constants(
                self.cmd,
                layout.raw,
                layout.push_stages,
                0,
                bytemuck::bytes_of(value),
            )
        };
    }

    /// `bind_compute` for a graphics pipeline (call inside `begin_rendering`).
    pub fn bind_graphics(
        &mut self,
        pipeline: &GraphicsPipeline,
        statics: &[BoundSet],
        named: &[(&str, Bind)],
    ) -> GpuResult<()> {
        self.bind(
            vk::PipelineBindPoint::GRAPHICS,
            pipeline.raw,
            &pipeline.layout,
            &pipeline.name,
            statics,
            named,
        )
    }

    /// Whether this pass declared `access` on `r`.
    fn declares(&self, r: ResourceId, access: Access) -> bool {
        self.plan.passes[self.pass.0 as usize]
            .uses
            .iter()
            .any(|u| u.resource == r && u.accesses.contains(&access))
    }

    /// Begins dynamic rendering into this pass's declared attachments, over `extent`, with a
    /// viewport and scissor covering it: `colors` and `depth` are cleared to the values given
    /// where the pass declared `ColorAttachmentClear` / `DepthAttachmentClear`, and loaded
    /// where it declared `ColorAttachment` / `DepthAttachmentWrite` / `DepthAttachmentRead`.
    pub fn begin_rendering(
        &self,
        colors: &[(ImageId, [f32; 4])],
        depth: Option<(ImageId, f32)>,
        extent: vk::Extent2D,
    ) -> GpuResult<()> {
        let mut color_infos = Vec::with_capacity(colors.len());
        for &(id, clear) in colors {
            let layout = self.layout(id)?;
            if layout != vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL {
                return Err(GpuError::Invalid(format!(
                    "pass '{}': '{}' is rendered to but the pass sees it in {layout:?}",
                    self.name, self.plan.resources[id.0 .0 as usize].name
                )));
            }
            color_infos.push(
                vk::RenderingAttachmentInfo::default()
                    .image_view(self.view(id, ViewKind::ColorAttachment)?)
                    .image_layout(layout)
                    .load_op(if self.declares(id.0, Access::ColorAttachmentClear) {
                        vk::AttachmentLoadOp::CLEAR
                    } else {
                        vk::AttachmentLoadOp::LOAD
                    })
                    .store_op(vk::AttachmentStoreOp::STORE)
                    .clear_value(vk::ClearValue {
                        color: vk::ClearColorValue { float32: clear },
                    }),
            );
        }
        let depth_info = match depth {
            Some((id, clear)) => {
                let layout = self.layout(id)?;
                let load = match layout {
                    vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL
                        if self.declares(id.0, Access::DepthAttachmentClear) =>
                    {
                        vk::AttachmentLoadOp::CLEAR
                    }
                    vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL
                    | vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL => {
                        vk::AttachmentLoadOp::LOAD
                    }
                    other => {
                        return Err(GpuError::Invalid(format!(
                            "pass '{}': depth '{}' is in {other:?}, not a depth attachment",
                            self.name, self.plan.resources[id.0 .0 as usize].name
                        )))
                    }
                };
                Some(
                    vk::RenderingAttachmentInfo::default()
                        .image_view(self.view(id, ViewKind::DepthAttachment)?)
                        .image_layout(layout)
                        .load_op(load)
                        .store_op(vk::AttachmentStoreOp::STORE)
                        .clear_value(vk::ClearValue {
                            depth_stencil: vk::ClearDepthStencilValue {
                                depth: clear,
                                stencil: 0,
                            },
                        }),
                )
            }
            None => None,
        };
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent,
        };
        let mut info = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&color_infos);
        if let Some(d) = depth_info.as_ref() {
            info = info.depth_attachment(d);
        }
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let device = &self.ctx.device;
        // SAFETY: recording command buffer; the views belong to images the graph put in the
        // attachment layouts above for this pass.
        unsafe {
            device.cmd_begin_rendering(self.cmd, &info);
            device.cmd_set_viewport(self.cmd, 0, &[viewport]);
            device.cmd_set_scissor(self.cmd, 0, &[area]);
        }
        Ok(())
    }

    pub fn end_rendering(&self) {
        // SAFETY: paired with begin_rendering in the same pass.
        unsafe { self.ctx.device.cmd_end_rendering(self.cmd) };
    }

    /// Binds `vertices` (binding 0) and 32-bit `indices`, both declared `Access::VertexInput`.
    pub fn bind_vertex_index(&self, vertices: BufferId, indices: BufferId) -> GpuResult<()> {
        let (v, i) = (self.buffer(vertices)?, self.buffer(indices)?);
        // SAFETY: recording command buffer; buffers made with vertex/index usage.
        unsafe {
            self.ctx
                .device
                .cmd_bind_vertex_buffers(self.cmd, 0, &[v], &[0]);
            self.ctx
                .device
                .cmd_bind_index_buffer(self.cmd, i, 0, vk::IndexType::UINT32);
        }
        Ok(())
    }

    pub fn draw_indexed(&self, index_count: u32, first_index: u32, vertex_offset: i32) {
        // SAFETY: a graphics pipeline, its sets and vertex/index buffers are bound.
        unsafe {
            self.ctx.device.cmd_draw_indexed(
                self.cmd,
                index_count,
                1,
                first_index,
                vertex_offset,
                0,
            )
        };
    }

    /// Traces `width` x `height` rays through a pipeline bound by `bind_ray_tracing`.
    pub fn trace_rays(&self, pipeline: &RayTracingPipeline, width: u32, height: u32) {
        pipeline.cmd_trace(self.cmd, width, height);
    }

    pub fn dispatch(&self, x: u32, y: u32, z: u32) {
        // SAFETY: a compute pipeline and its sets were bound by bind_compute.
        unsafe { self.ctx.device.cmd_dispatch(self.cmd, x, y, z) };
    }
}
