//! Render graph: passes declare what they read and write; `Graph::compile` turns that into a
//! `Plan` (culled passes, dependency levels, barrier batches between levels, transient
//! lifetimes, physical resources and memory aliasing) without touching Vulkan, so all of it is
//! tested on the CPU. The executor (executor.rs, memory.rs; pass_context.rs is what a pass records
//! through, pass_timing.rs its timestamps) creates what the plan names on the
//! device (memory groups with aliased transients, views from the declared uses) and records it.

mod access;
mod barriers;
mod builder;
mod dot;
mod error;
mod executor;
mod frame_graph;
mod memory;
mod pass_context;
mod pass_timing;
mod plan;
mod pool;
mod resource;
mod schedule;
mod shader_pass;
mod transient;

pub use crate::gpu::descriptors::BoundSet;
pub use access::{
    shared_read_layout, write_accesses, Access, PassKind, ResourceType, Sync, ViewKind,
};
pub use barriers::{BarrierBatch, BufferBarrier, ImageBarrier};
pub use builder::{Graph, PassBuilder, PassDecl, Use};
pub use error::GraphError;
pub use executor::{Executor, FrameReport, Handle, Imports};
pub use frame_graph::{FrameGraph, PassPipeline, Recorder, Recorders, StaticSet};
pub use memory::{query_requirement, GroupKey};
pub use pass_context::{Bind, PassContext};
pub use pass_timing::PassTimes;
pub use plan::{Plan, PlannedPass, PlannedResource};
pub use pool::{MemoryKey, PhysicalKey, TransientPool};
pub use resource::{
    aspect_of, AccelId, BufferDesc, BufferId, FinalState, History, HistoryState, ImageDesc,
    ImageId, ImportedBuffer, ImportedImage, PassId, ResourceDecl, ResourceId, ResourceKind,
    ResourceState, TransientDesc,
};
pub use schedule::{Edge, PassUse, Usage};
pub use shader_pass::{Attachment, Draws, ShaderPass};
pub use transient::{
    estimate_requirement, CompileOptions, Lifetime, MemoryGroup, MemoryReport, MemoryRequirement,
    Physical,
};

impl Graph {
    /// Compiles the graph. `requirement` gives each physical transient's memory requirement
    /// from its description and derived usage (the executor asks Vulkan; tests make them up,
    /// or use `estimate_requirement`).
    pub fn compile(
        &self,
        options: CompileOptions,
        mut requirement: impl FnMut(&TransientDesc, &Usage) -> MemoryRequirement,
    ) -> Result<Plan, GraphError> {
        let schedule = schedule::schedule(self)?;
        let level_uses = schedule::level_uses(&schedule);
        let transients = transient::plan_transients(self, &schedule, options, &mut requirement)?;
        let barriers = barriers::plan_barriers(self, &level_uses, &transients);

        let passes = self
            .passes
            .iter()
            .enumerate()
            .map(|(p, decl)| PlannedPass {
                name: decl.name.clone(),
                kind: decl.kind,
                root: decl.root,
                level: schedule.level[p],
                uses: schedule.uses[p].clone(),
            })
            .collect();
        let resources = self
            .resources
            .iter()
            .enumerate()
            .map(|(r, decl)| PlannedResource {
                name: decl.name.clone(),
                origin: decl.kind_name(),
                ty: decl.ty(),
                transient: decl.transient(),
                image: decl.image_desc(),
                lifetime: transients.lifetimes[r],
                physical: transients.physical_of[r],
                usage: schedule::usage_of(&schedule, ResourceId(r as u32), decl.ty()),
            })
            .collect();
        let edges = schedule
            .edges
            .iter()
            .filter(|e| schedule.live[e.from] && schedule.live[e.to])
            .copied()
            .collect();
        Ok(Plan {
            passes,
            resources,
            levels: schedule.levels,
            batches: barriers.batches,
            physical: transients.physical,
            groups: transients.groups,
            memory: transients.report,
            edges,
            level_uses,
            exit: barriers.exit,
            physical_exit: barriers.physical_exit,
        })
    }
}
