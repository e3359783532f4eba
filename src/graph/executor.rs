//! The executor: turns a compiled `Plan` into commands, one frame at a time, inside the frame
//! runtime's command buffer. Per frame it takes the plan's memory groups from the transient
//! pool (or allocates them), records before every level one vkCmdPipelineBarrier2 with all of
//! that level's image barriers and one global memory barrier for its buffer dependencies,
//! wraps every pass in a debug-utils label and hands it a `PassContext` (pass_context.rs) that
//! resolves resource ids to handles and views and binds descriptor sets by binding name. At the
//! end of the frame the groups go back to the pool, to be taken by the next frame with the same
//! plan; what is not taken for a few frames is destroyed after the GPU is done with it.
//!
//! With `enable_timestamps`, the frame and each pass are timed with GPU timestamps
//! (pass_timing.rs), read back as `PassTimes`.

use super::access::{Sync, ViewKind};
use super::memory::{full_range, requirement_or_estimate, GroupKey, VkGroup};
use super::pass_context::PassContext;
use super::pass_timing::{PassTimes, PassTiming, Stamp};
use super::plan::Plan;
use super::pool::TransientPool;
use super::resource::{AccelId, BufferId, ImageId, PassId, ResourceId, TransientDesc};
use super::schedule::Usage;
use super::transient::{CompileOptions, MemoryReport, MemoryRequirement};
use super::{Graph, GraphError};
use crate::gpu::accel::AccelerationStructure;
use crate::gpu::descriptors::DynamicDescriptors;
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::frames::Frames;
use crate::gpu::memory::{Buffer, Image};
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

    /// An image the graph does not own (a swapchain image) with its one view.
    pub fn external_image(
        &mut self,
        id: ImageId,
        raw: vk::Image,
        view: vk::ImageView,
    ) -> &mut Self {
        let views = [
            ViewKind::Sampled,
            ViewKind::Storage,
            ViewKind::ColorAttachment,
            ViewKind::DepthAttachment,
        ]
        .map(|k| (k, view))
        .to_vec();
        self.handles.insert(id.0, Handle::Image { raw, views });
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
            self.timing = PassTiming::new(&self.ctx, slots);
        }
        self.timing.is_some()
    }

    /// The pass times of the newest frame whose timestamps have been read; `None` before the
    /// first is, or when timing is off or unavailable. Results are read when `execute` reuses a
    /// frame slot, so this trails the newest frame by up to the frames in flight; see
    /// `poll_pass_times`.
    pub fn pass_times(&self) -> Option<&PassTimes> {
        self.timing.as_ref()?.latest()
    }

    /// Reads, without waiting, the timestamps of every frame up to `completed` (the newest frame
    /// whose fence was seen signalled, `Frames::completed`) not read yet, then gives
    /// `pass_times`. A failure to read is logged and leaves the times as they were.
    pub fn poll_pass_times(&mut self, completed: Option<u64>) -> Option<&PassTimes> {
        let timing = self.timing.as_mut()?;
        if let Err(e) = timing.collect(completed) {
            log::warn!("reading render-graph timestamps: {e}");
        }
        timing.latest()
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

        let slot = frames.slot_of(frame);
        let pass_count = report.passes as u32;
        if let Some(t) = self.timing.as_mut() {
            t.begin_frame(cmd, slot, frame, pass_count, frames)?;
        }
        let stamp = |stamp: Stamp| {
            if let Some(t) = self.timing.as_ref() {
                t.stamp(cmd, slot, pass_count, stamp);
            }
        };
        stamp(Stamp::FrameStart);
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
                stamp(Stamp::PassStart(timed));
                let mut pc = PassContext::new(cmd, pass, &self.ctx, plan, &handles, descriptors);
                let result = record(pass, &mut pc);
                report.descriptor_sets += pc.descriptor_sets();
                stamp(Stamp::PassEnd(timed));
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
        stamp(Stamp::FrameEnd);
        if let Some(t) = self.timing.as_mut() {
            t.finish_frame(slot, frame, plan);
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
