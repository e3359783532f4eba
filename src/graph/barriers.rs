//! Barriers between levels. Each resource's state is followed level by level; one batch before
//! every level holds each layout transition and memory dependency that level needs, with the
//! exact stages and accesses of the uses on both sides:
//! - a write waits for the last write (memory dependency) and for every read since (execution
//!   dependency only: a read leaves nothing to make visible);
//! - a read waits for the last write, unless an earlier barrier already made that write visible
//!   to this stage and access: read after read needs nothing;
//! - a layout change always needs a barrier, even between two read layouts, and waits for
//!   everything before it.
//!
//! Transients are followed per physical resource, so the next occupant of an image (entering
//! in UNDEFINED: its contents are garbage anyway) waits for the previous one's last use, and the
//! first user of aliased memory waits for the last uses of the resources that held those bytes.

use super::access::{write_accesses, ResourceType, Sync};
use super::resource::{ResourceId, ResourceState};
use super::schedule::LevelUse;
use super::transient::Transients;
use super::Graph;
use ash::vk;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageBarrier {
    pub resource: ResourceId,
    /// The physical resource of a transient.
    pub physical: Option<usize>,
    pub old_layout: vk::ImageLayout,
    pub new_layout: vk::ImageLayout,
    pub src: Sync,
    pub dst: Sync,
}

/// A memory dependency on a buffer or acceleration structure. The executor may record these as
/// buffer barriers or fold a batch into one global memory barrier (`BarrierBatch::global`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BufferBarrier {
    pub resource: ResourceId,
    pub physical: Option<usize>,
    pub src: Sync,
    pub dst: Sync,
}

/// Everything one vkCmdPipelineBarrier2 records.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BarrierBatch {
    pub images: Vec<ImageBarrier>,
    pub buffers: Vec<BufferBarrier>,
}

impl BarrierBatch {
    pub fn is_empty(&self) -> bool {
        self.images.is_empty() && self.buffers.is_empty()
    }

    pub fn image(&self, resource: ResourceId) -> Option<&ImageBarrier> {
        self.images.iter().find(|b| b.resource == resource)
    }

    pub fn buffer(&self, resource: ResourceId) -> Option<&BufferBarrier> {
        self.buffers.iter().find(|b| b.resource == resource)
    }

    /// The buffer dependencies as one global memory barrier (source, destination).
    pub fn global(&self) -> Option<(Sync, Sync)> {
        self.buffers
            .iter()
            .map(|b| (b.src, b.dst))
            .reduce(|(s, d), (s2, d2)| (s.union(s2), d.union(d2)))
    }
}

/// The barrier (old layout, new layout, source, destination) one use needs, updating `state`.
pub fn step(
    state: &mut ResourceState,
    sync: Sync,
    layout: vk::ImageLayout,
    writes: bool,
) -> Option<(vk::ImageLayout, vk::ImageLayout, Sync)> {
    let old = state.layout;
    let transition = old != layout;
    let everything_before = Sync::new(state.pending.stage | state.readers, state.pending.access);
    if writes {
        *state = ResourceState {
            layout,
            pending: Sync::new(sync.stage, sync.access & write_accesses()),
            visible: Vec::new(),
            readers: vk::PipelineStageFlags2::NONE,
        };
        (transition || !everything_before.stage.is_empty()).then_some((
            old,
            layout,
            everything_before,
        ))
    } else if transition {
        // The transition is itself a write: later uses chain to it through this use's stages.
        *state = ResourceState {
            layout,
            pending: Sync::new(sync.stage, vk::AccessFlags2::NONE),
            visible: vec![sync],
            readers: sync.stage,
        };
        Some((old, layout, everything_before))
    } else if state.pending.is_empty() || state.visible.iter().any(|v| v.covers(sync)) {
        state.readers |= sync.stage;
        None
    } else {
        let src = state.pending;
        state.visible.push(sync);
        state.readers |= sync.stage;
        Some((layout, layout, src))
    }
}

pub struct Barriers {
    /// `batches[l]` runs before level `l`; the last one after the last level.
    pub batches: Vec<BarrierBatch>,
    /// Per resource, the state it leaves the frame in (imports and history).
    pub exit: Vec<Option<ResourceState>>,
    /// Per physical transient, what a later user of its memory must wait for.
    pub physical_exit: Vec<Sync>,
}

pub fn plan_barriers(graph: &Graph, levels: &[Vec<LevelUse>], t: &Transients) -> Barriers {
    let n = graph.resources.len();
    // Transients are tracked per physical resource (indices n..), everything else per resource.
    let track_of = |r: ResourceId| t.physical_of[r.0 as usize].map_or(r.0 as usize, |p| n + p);
    let mut states: Vec<ResourceState> = graph.resources.iter().map(|r| r.initial()).collect();
    states.extend(t.physical.iter().map(|_| ResourceState::default()));
    let is_image = |r: ResourceId| graph.resource(r).ty() == ResourceType::Image;
    for (r, state) in states.iter_mut().enumerate().take(n) {
        if !is_image(ResourceId(r as u32)) {
            state.layout = vk::ImageLayout::UNDEFINED;
        }
    }

    let mut batches = Vec::with_capacity(levels.len() + 1);
    for (level, uses) in levels.iter().enumerate() {
        for (p, phys) in t.physical.iter().enumerate() {
            if phys.lifetime.first == level {
                states[n + p] = entry_state(t, p, &states[n..]);
            }
        }
        let mut batch = BarrierBatch::default();
        for u in uses {
            let physical = t.physical_of[u.resource.0 as usize];
            let state = &mut states[track_of(u.resource)];
            if let Some(p) = physical {
                if t.lifetimes[u.resource.0 as usize].map(|l| l.first) == Some(level) {
                    // A new occupant: whatever the previous one left is garbage to it.
                    state.layout = vk::ImageLayout::UNDEFINED;
                    debug_assert!(t.physical[p].occupants.contains(&u.resource));
                }
            }
            let Some((old, new, src)) = step(state, u.sync, u.layout, u.writes) else {
                continue;
            };
            push(
                &mut batch,
                is_image(u.resource),
                u.resource,
                physical,
                old,
                new,
                src,
                u.sync,
            );
        }
        batches.push(batch);
    }

    let mut last = BarrierBatch::default();
    let mut exit = vec![None; n];
    for (r, res) in graph.resources.iter().enumerate() {
        if res.transient().is_some() {
            continue;
        }
        let id = ResourceId(r as u32);
        let state = &mut states[r];
        if let Some(f) = res.final_state() {
            let layout = if is_image(id) {
                f.layout
            } else {
                vk::ImageLayout::UNDEFINED
            };
            let writes = f.sync.access.intersects(write_accesses());
            if let Some((old, new, src)) = step(state, f.sync, layout, writes) {
                push(&mut last, is_image(id), id, None, old, new, src, f.sync);
            }
        }
        exit[r] = Some(state.clone());
    }
    batches.push(last);
    let physical_exit = states[n..]
        .iter()
        .map(|st| Sync::new(st.pending.stage | st.readers, st.pending.access))
        .collect();
    Barriers {
        batches,
        exit,
        physical_exit,
    }
}

/// Where a physical resource starts: UNDEFINED, after the last uses of every earlier member of
/// its memory group whose bytes it overlaps.
fn entry_state(t: &Transients, p: usize, physical_states: &[ResourceState]) -> ResourceState {
    let me = &t.physical[p];
    let (start, end) = (me.offset, me.offset + me.requirement.size);
    let mut pending = Sync::NONE;
    for &q in &t.groups[me.group].members {
        let other = &t.physical[q];
        let (s, e) = (other.offset, other.offset + other.requirement.size);
        if q != p && other.lifetime.last < me.lifetime.first && s < end && start < e {
            let st = &physical_states[q];
            pending = pending.union(Sync::new(st.pending.stage | st.readers, st.pending.access));
        }
    }
    ResourceState {
        layout: vk::ImageLayout::UNDEFINED,
        pending,
        visible: Vec::new(),
        readers: vk::PipelineStageFlags2::NONE,
    }
}

#[allow(clippy::too_many_arguments)]
fn push(
    batch: &mut BarrierBatch,
    image: bool,
    resource: ResourceId,
    physical: Option<usize>,
    old_layout: vk::ImageLayout,
    new_layout: vk::ImageLayout,
    src: Sync,
    dst: Sync,
) {
    if image {
        batch.images.push(ImageBarrier {
            resource,
            physical,
            old_layout,
            new_layout,
            src,
            dst,
        });
    } else {
        batch.buffers.push(BufferBarrier {
            resource,
            physical,
            src,
            dst,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vk::AccessFlags2 as A;
    use vk::ImageLayout as L;
    use vk::PipelineStageFlags2 as S;

    const WRITE: Sync = Sync::new(S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE);
    const SAMPLE: Sync = Sync::new(S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ);

    #[test]
    fn write_then_reads() {
        let mut s = ResourceState::default();
        assert_eq!(
            step(&mut s, WRITE, L::GENERAL, true),
            Some((L::UNDEFINED, L::GENERAL, Sync::NONE))
        );
        // Read in the same layout: a memory dependency on the write.
        assert_eq!(
            step(&mut s, SAMPLE, L::GENERAL, false),
            Some((L::GENERAL, L::GENERAL, WRITE))
        );
        // The same read again: read after read, nothing.
        assert_eq!(step(&mut s, SAMPLE, L::GENERAL, false), None);
        // A write after the reads waits for them (execution only) and for the write (memory).
        let src = step(&mut s, WRITE, L::GENERAL, true).unwrap().2;
        assert_eq!(
            src,
            Sync::new(
                S::COMPUTE_SHADER | S::FRAGMENT_SHADER,
                A::SHADER_STORAGE_WRITE
            )
        );
    }

    #[test]
    fn idle_resources_need_nothing_for_reads() {
        let mut s = ResourceState::idle(L::SHADER_READ_ONLY_OPTIMAL);
        assert_eq!(
            step(&mut s, SAMPLE, L::SHADER_READ_ONLY_OPTIMAL, false),
            None
        );
        // ...but a layout change always does, after the reads.
        let b = step(&mut s, WRITE, L::GENERAL, true).unwrap();
        assert_eq!(
            b,
            (
                L::SHADER_READ_ONLY_OPTIMAL,
                L::GENERAL,
                Sync::new(S::FRAGMENT_SHADER, A::NONE)
            )
        );
    }
}
