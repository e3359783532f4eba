//! The compiled plan: pure data the executor walks level by level, recording one barrier batch
//! before each level and then every pass of the level in any order.

use super::access::{PassKind, ResourceType, Sync};
use super::barriers::BarrierBatch;
use super::resource::{ImageId, PassId, ResourceId, ResourceState, TransientDesc};
use super::schedule::{Edge, LevelUse, PassUse, Usage};
use super::transient::{Lifetime, MemoryGroup, MemoryReport, Physical};
use ash::vk;

#[derive(Clone, Debug, PartialEq)]
pub struct PlannedPass {
    pub name: String,
    pub kind: PassKind,
    pub root: bool,
    /// None when culled.
    pub level: Option<usize>,
    pub uses: Vec<PassUse>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct PlannedResource {
    pub name: String,
    /// "transient", "imported", "history (previous)", "history (current)".
    pub origin: &'static str,
    pub ty: ResourceType,
    pub transient: Option<TransientDesc>,
    pub image: Option<super::resource::ImageDesc>,
    /// The levels live passes use it in; None when no live pass does.
    pub lifetime: Option<Lifetime>,
    pub physical: Option<usize>,
    /// Usage flags and views every live use needs (for imports: what they must have been
    /// created with).
    pub usage: Usage,
}

#[derive(Clone, Debug)]
pub struct Plan {
    pub passes: Vec<PlannedPass>,
    pub resources: Vec<PlannedResource>,
    /// Live passes per level, in declaration order (any order is valid within a level).
    pub levels: Vec<Vec<PassId>>,
    /// `batches[l]` runs before level `l`; `batches[levels.len()]` after the last level (final
    /// layouts of imported resources).
    pub batches: Vec<BarrierBatch>,
    pub physical: Vec<Physical>,
    pub groups: Vec<MemoryGroup>,
    pub memory: MemoryReport,
    /// Dependencies between live passes.
    pub edges: Vec<Edge>,
    pub(crate) level_uses: Vec<Vec<LevelUse>>,
    pub(crate) exit: Vec<Option<ResourceState>>,
    pub(crate) physical_exit: Vec<Sync>,
}

impl Plan {
    pub fn level_of(&self, pass: PassId) -> Option<usize> {
        self.passes[pass.0 as usize].level
    }

    pub fn is_culled(&self, pass: PassId) -> bool {
        self.level_of(pass).is_none()
    }

    pub fn barriers_before(&self, level: usize) -> &BarrierBatch {
        &self.batches[level]
    }

    pub fn final_barriers(&self) -> &BarrierBatch {
        &self.batches[self.levels.len()]
    }

    pub fn lifetime(&self, resource: ResourceId) -> Option<Lifetime> {
        self.resources[resource.0 as usize].lifetime
    }

    pub fn physical_of(&self, resource: ResourceId) -> Option<usize> {
        self.resources[resource.0 as usize].physical
    }

    /// The state an imported or history resource leaves the frame in.
    pub fn exit_state(&self, resource: ResourceId) -> Option<&ResourceState> {
        self.exit[resource.0 as usize].as_ref()
    }

    /// The layout `pass` sees `image` in: what it declared, or a layout shared with the other
    /// reads of its level.
    pub fn image_layout(&self, pass: PassId, image: ImageId) -> Option<vk::ImageLayout> {
        let level = self.level_of(pass)?;
        self.level_uses[level]
            .iter()
            .find(|u| u.resource == image.0)
            .map(|u| u.layout)
    }

    pub fn pass_id(&self, name: &str) -> Option<PassId> {
        self.passes
            .iter()
            .position(|p| p.name == name)
            .map(|i| PassId(i as u32))
    }

    pub fn resource_id(&self, name: &str) -> Option<ResourceId> {
        self.resources
            .iter()
            .position(|r| r.name == name)
            .map(|i| ResourceId(i as u32))
    }

    /// Pooled transient memory is reused by the next frame, possibly while this one still runs
    /// on the queue. The executor records one memory barrier at the start of a frame from the
    /// previous plan's `transient_exit` to this plan's `transient_entry`.
    pub fn transient_exit(&self) -> Sync {
        self.physical_exit
            .iter()
            .fold(Sync::NONE, |acc, s| acc.union(*s))
    }

    /// The first use of every physical transient (see `transient_exit`).
    pub fn transient_entry(&self) -> Sync {
        let mut entry = Sync::NONE;
        for p in &self.physical {
            let first = p.occupants[0];
            if let Some(u) = self.level_uses[p.lifetime.first]
                .iter()
                .find(|u| u.resource == first)
            {
                entry = entry.union(u.sync);
            }
        }
        entry
    }
}
