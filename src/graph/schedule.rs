//! From declarations to an order: validate each use, derive dependencies from what passes read
//! and write, reject cycles, cull dead passes and assign dependency levels.
//!
//! A resource holds one value per frame. The pass that writes it without reading (a pure
//! write) defines that value; passes that read and write it (accumulation, drawing onto an
//! attachment) modify it, in declaration order; every pass that only reads it sees the final
//! value. So writers of one resource always form a chain and never share a level, and two
//! pure writers are an error: nothing says which value the readers would see. Readers of an
//! image share a level, in one layout, except a copy and another kind of read: those run in
//! declaration order.

use super::access::{shared_read_layout, Access, ResourceType, Sync, ViewKind};
use super::builder::Graph;
use super::error::GraphError;
use super::resource::{PassId, ResourceId, ResourceKind};
use ash::vk;

/// Everything one pass does to one resource (several declared uses merged).
#[derive(Clone, Debug, PartialEq)]
pub struct PassUse {
    pub resource: ResourceId,
    pub accesses: Vec<Access>,
    pub sync: Sync,
    /// The layout the pass declared (UNDEFINED for buffers); a level may widen it.
    pub layout: vk::ImageLayout,
    pub writes: bool,
    /// Depends on earlier contents.
    pub reads: bool,
}

impl PassUse {
    pub fn views(&self) -> impl Iterator<Item = ViewKind> + '_ {
        self.accesses.iter().filter_map(|a| a.view())
    }
}

/// A dependency: `to` must run after `from` because of `resource`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    pub from: usize,
    pub to: usize,
    pub resource: ResourceId,
}

pub struct Schedule {
    /// Per pass, its merged uses.
    pub uses: Vec<Vec<PassUse>>,
    pub edges: Vec<Edge>,
    pub live: Vec<bool>,
    pub level: Vec<Option<usize>>,
    pub levels: Vec<Vec<PassId>>,
}

pub fn schedule(graph: &Graph) -> Result<Schedule, GraphError> {
    let uses = merged_uses(graph)?;
    let (mut edges, order) = dependencies(graph, &uses)?;
    let n = graph.passes.len();
    // What each pass needs (the cull follows these) and what it runs after (these and the
    // order-only edges: a pass does not need what it merely runs after).
    let mut needs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for e in &edges {
        if !needs[e.to].contains(&e.from) {
            needs[e.to].push(e.from);
        }
    }
    edges.extend(order);
    let mut preds: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut succs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for e in &edges {
        if !preds[e.to].contains(&e.from) {
            preds[e.to].push(e.from);
            succs[e.from].push(e.to);
        }
    }
    let order = topological_order(graph, &edges, &preds, &succs)?;

    // Cull: keep roots and passes writing what outlives the frame, then everything they need.
    let mut live = vec![false; n];
    let mut stack: Vec<usize> = (0..n)
        .filter(|&p| {
            let decl = &graph.passes[p];
            decl.root
                || decl.uses.iter().any(|u| u.access == Access::HostRead)
                || uses[p]
                    .iter()
                    .any(|u| u.writes && graph.resource(u.resource).observed_outside())
        })
        .collect();
    while let Some(p) = stack.pop() {
        if !live[p] {
            live[p] = true;
            stack.extend(needs[p].iter().copied());
        }
    }

    // A pass's level is one more than the deepest pass it depends on.
    let mut level = vec![None; n];
    let mut levels: Vec<Vec<PassId>> = Vec::new();
    for &p in &order {
        if !live[p] {
            continue;
        }
        let l = preds[p]
            .iter()
            .map(|&q| level[q].map_or(0, |lq: usize| lq + 1))
            .max()
            .unwrap_or(0);
        level[p] = Some(l);
        if levels.len() <= l {
            levels.resize(l + 1, Vec::new());
        }
        levels[l].push(PassId(p as u32));
    }
    for l in &mut levels {
        l.sort();
    }
    Ok(Schedule {
        uses,
        edges,
        live,
        level,
        levels,
    })
}

fn merged_uses(graph: &Graph) -> Result<Vec<Vec<PassUse>>, GraphError> {
    let mut all = Vec::with_capacity(graph.passes.len());
    for pass in &graph.passes {
        let mut merged: Vec<PassUse> = Vec::new();
        for u in &pass.uses {
            let res = graph.resource(u.resource);
            let err_names = || (pass.name.clone(), res.name.clone());
            let ty = res.ty();
            if !u.access.applies_to(ty) {
                let (pass, resource) = err_names();
                return Err(GraphError::WrongResourceType {
                    pass,
                    resource,
                    access: u.access,
                    ty,
                });
            }
            if !u.access.allowed_in(pass.kind) {
                return Err(GraphError::AccessNotAllowed {
                    pass: pass.name.clone(),
                    kind: pass.kind,
                    access: u.access,
                });
            }
            if u.access.writes() && matches!(res.kind, ResourceKind::HistoryPrevious { .. }) {
                let (pass, resource) = err_names();
                return Err(GraphError::HistoryWrite { pass, resource });
            }
            if u.access == Access::HostRead && matches!(res.kind, ResourceKind::Transient(_)) {
                let (pass, resource) = err_names();
                return Err(GraphError::HostReadTransient { pass, resource });
            }
            let sync = u.access.sync(pass.kind);
            let layout = match ty {
                ResourceType::Image => u.access.layout(),
                _ => vk::ImageLayout::UNDEFINED,
            };
            match merged.iter_mut().find(|m| m.resource == u.resource) {
                Some(m) => {
                    if m.layout != layout {
                        let (pass, resource) = err_names();
                        return Err(GraphError::ConflictingUses {
                            pass,
                            resource,
                            first: m.accesses[0],
                            second: u.access,
                        });
                    }
                    m.accesses.push(u.access);
                    m.sync = m.sync.union(sync);
                    m.writes |= u.access.writes();
                    m.reads |= u.access.reads();
                }
                None => merged.push(PassUse {
                    resource: u.resource,
                    accesses: vec![u.access],
                    sync,
                    layout,
                    writes: u.access.writes(),
                    reads: u.access.reads(),
                }),
            }
        }
        all.push(merged);
    }
    Ok(all)
}

/// The value chain of every resource: pure writer -> modifiers (declaration order) -> readers.
/// The data dependencies, and the order-only edges between reads that must not share a level.
fn dependencies(
    graph: &Graph,
    uses: &[Vec<PassUse>],
) -> Result<(Vec<Edge>, Vec<Edge>), GraphError> {
    let (mut edges, mut order) = (Vec::new(), Vec::new());
    for (r, res) in graph.resources.iter().enumerate() {
        let resource = ResourceId(r as u32);
        let (mut writers, mut modifiers, mut readers) = (Vec::new(), Vec::new(), Vec::new());
        // Per reader, whether it copies the resource (a transfer read of an image).
        let mut copies = Vec::new();
        for (p, pass_uses) in uses.iter().enumerate() {
            if let Some(u) = pass_uses.iter().find(|u| u.resource == resource) {
                match (u.writes, u.reads) {
                    (true, false) => writers.push(p),
                    (true, true) => modifiers.push(p),
                    _ => {
                        readers.push(p);
                        copies.push(u.layout == vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
                    }
                }
            }
        }
        if writers.len() > 1 {
            return Err(GraphError::WriteWriteAmbiguity {
                resource: res.name.clone(),
                first: graph.passes[writers[0]].name.clone(),
                second: graph.passes[writers[1]].name.clone(),
            });
        }
        let transient = matches!(res.kind, ResourceKind::Transient(_));
        if transient && writers.is_empty() {
            if let Some(&p) = modifiers.first().or(readers.first()) {
                return Err(GraphError::ReadBeforeWrite {
                    pass: graph.passes[p].name.clone(),
                    resource: res.name.clone(),
                });
            }
        }
        let chain: Vec<usize> = writers.iter().chain(&modifiers).copied().collect();
        for w in chain.windows(2) {
            edges.push(Edge {
                from: w[0],
                to: w[1],
                resource,
            });
        }
        if let Some(&last) = chain.last() {
            edges.extend(readers.iter().map(|&to| Edge {
                from: last,
                to,
                resource,
            }));
        }
        // A copy never shares a level with another kind of read of the same image: the level
        // would hold the image in GENERAL, where copies are slow (and the validation layer says
        // so). The one declared first runs first.
        // Buffers have no layout: only images' copies are set apart.
        for (i, &a) in readers.iter().enumerate() {
            for (j, &b) in readers.iter().enumerate().skip(i + 1) {
                if copies[i] != copies[j] {
                    order.push(Edge {
                        from: a,
                        to: b,
                        resource,
                    });
                }
            }
        }
    }
    Ok((edges, order))
}

/// Kahn's algorithm; on a cycle, names the passes on one cycle and what links them.
fn topological_order(
    graph: &Graph,
    edges: &[Edge],
    preds: &[Vec<usize>],
    succs: &[Vec<usize>],
) -> Result<Vec<usize>, GraphError> {
    let n = preds.len();
    let mut indegree: Vec<usize> = preds.iter().map(Vec::len).collect();
    let mut ready: Vec<usize> = (0..n).rev().filter(|&p| indegree[p] == 0).collect();
    let mut order = Vec::with_capacity(n);
    while let Some(p) = ready.pop() {
        order.push(p);
        for &s in &succs[p] {
            indegree[s] -= 1;
            if indegree[s] == 0 {
                ready.push(s);
            }
        }
    }
    if order.len() == n {
        return Ok(order);
    }
    // Every pass left has a predecessor that is also left: walk predecessors until one repeats.
    let left: Vec<bool> = indegree.iter().map(|&d| d > 0).collect();
    let mut walk = vec![left.iter().position(|&l| l).unwrap_or(0)];
    loop {
        let v = *walk.last().unwrap_or(&0);
        let u = preds[v].iter().copied().find(|&u| left[u]).unwrap_or(v);
        if let Some(start) = walk.iter().position(|&w| w == u) {
            let mut cycle: Vec<usize> = walk[start..].to_vec();
            cycle.reverse();
            // Start at the first declared pass, so the message does not depend on the walk.
            let first = (0..cycle.len()).min_by_key(|&i| cycle[i]).unwrap_or(0);
            cycle.rotate_left(first);
            let name = |p: usize| format!("'{}'", graph.passes[p].name);
            let mut path = name(cycle[0]);
            for i in 0..cycle.len() {
                let (from, to) = (cycle[i], cycle[(i + 1) % cycle.len()]);
                let via = edges
                    .iter()
                    .find(|e| e.from == from && e.to == to)
                    .map(|e| graph.resource(e.resource).name.as_str())
                    .unwrap_or("?");
                path.push_str(&format!(" -({via})-> {}", name(to)));
            }
            return Err(GraphError::Cycle {
                passes: cycle
                    .iter()
                    .map(|&p| graph.passes[p].name.clone())
                    .collect(),
                path,
            });
        }
        walk.push(u);
    }
}

/// What a level does to one resource: the union of its passes' uses. A writer is alone with a
/// resource in its level (see the module comment); readers share one layout.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelUse {
    pub resource: ResourceId,
    pub sync: Sync,
    pub layout: vk::ImageLayout,
    pub writes: bool,
}

pub fn level_uses(schedule: &Schedule) -> Vec<Vec<LevelUse>> {
    schedule
        .levels
        .iter()
        .map(|passes| {
            let mut out: Vec<LevelUse> = Vec::new();
            for p in passes {
                for u in &schedule.uses[p.0 as usize] {
                    match out.iter_mut().find(|l| l.resource == u.resource) {
                        Some(l) => {
                            debug_assert!(!l.writes && !u.writes, "a writer shares a level");
                            l.sync = l.sync.union(u.sync);
                            l.layout = shared_read_layout(l.layout, u.layout);
                        }
                        None => out.push(LevelUse {
                            resource: u.resource,
                            sync: u.sync,
                            layout: u.layout,
                            writes: u.writes,
                        }),
                    }
                }
            }
            out.sort_by_key(|l| l.resource);
            out
        })
        .collect()
}

/// The usage flags a resource needs for every way it is used.
pub fn usage_of(schedule: &Schedule, resource: ResourceId, ty: ResourceType) -> Usage {
    let mut usage = Usage::default();
    for (p, pass_uses) in schedule.uses.iter().enumerate() {
        if !schedule.live[p] {
            continue;
        }
        for u in pass_uses.iter().filter(|u| u.resource == resource) {
            for a in &u.accesses {
                match ty {
                    ResourceType::Image => usage.image |= a.image_usage(),
                    _ => usage.buffer |= a.buffer_usage(),
                }
                if let Some(v) = a.view() {
                    if !usage.views.contains(&v) {
                        usage.views.push(v);
                    }
                }
            }
        }
    }
    usage.views.sort();
    usage
}

/// Usage flags and the views to create, derived from declared uses.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct Usage {
    pub image: vk::ImageUsageFlags,
    pub buffer: vk::BufferUsageFlags,
    pub views: Vec<ViewKind>,
}

impl Usage {
    pub fn union(&mut self, other: &Usage) {
        self.image |= other.image;
        self.buffer |= other.buffer;
        for v in &other.views {
            if !self.views.contains(v) {
                self.views.push(*v);
            }
        }
        self.views.sort();
    }
}
