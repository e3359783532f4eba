//! Transient resources: when each lives, which physical resource serves it, and where in
//! memory that physical resource sits.
//!
//! Two levels of sharing. A transient whose lifetime ended hands its physical resource (one
//! VkImage or VkBuffer) to a later transient with an equal description. Physical resources
//! whose lifetimes do not overlap then share memory: each memory group is one vk-mem
//! allocation, and members sit at byte offsets so that no two members alive in the same level
//! overlap. Images and buffers never share a group: mixing linear and optimal resources in one
//! allocation would need bufferImageGranularity padding between them, and keeping the classes
//! apart makes every offset valid as computed.

use super::error::GraphError;
use super::resource::{ResourceId, TransientDesc};
use super::schedule::{usage_of, Schedule, Usage};
use super::Graph;

/// Inclusive range of levels in which a resource is used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Lifetime {
    pub first: usize,
    pub last: usize,
}

impl Lifetime {
    pub fn overlaps(self, other: Lifetime) -> bool {
        self.first <= other.last && other.first <= self.last
    }
}

/// What the executor reports for a physical resource (vkGet*MemoryRequirements); tests make
/// them up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MemoryRequirement {
    pub size: u64,
    pub alignment: u64,
    pub memory_type_bits: u32,
}

/// A stand-in for Vulkan's answer, for tests and for DOT dumps made without a device: texel
/// size times texel count over all mips, 64 KiB alignment for images (a common optimal-tiling
/// page) and 256 bytes for buffers, any memory type.
pub fn estimate_requirement(desc: &TransientDesc, _usage: &Usage) -> MemoryRequirement {
    match desc {
        TransientDesc::Buffer(b) => MemoryRequirement {
            size: b.size.next_multiple_of(256),
            alignment: 256,
            memory_type_bits: !0,
        },
        TransientDesc::Image(i) => {
            let texel = texel_bytes(i.format);
            let size: u64 = (0..i.mip_levels.max(1))
                .map(|m| {
                    let w = (i.width >> m).max(1) as u64;
                    let h = (i.height >> m).max(1) as u64;
                    w * h * texel
                })
                .sum::<u64>()
                * i.array_layers.max(1) as u64;
            MemoryRequirement {
                size: size.next_multiple_of(65536),
                alignment: 65536,
                memory_type_bits: !0,
            }
        }
    }
}

fn texel_bytes(format: ash::vk::Format) -> u64 {
    use ash::vk::Format as F;
    match format {
        F::R8_UNORM | F::R8_UINT | F::S8_UINT => 1,
        F::R16_SFLOAT | F::R16_UNORM | F::R16_UINT | F::D16_UNORM | F::R8G8_UNORM => 2,
        F::R16G16B16A16_SFLOAT | F::R32G32_SFLOAT | F::R32G32_UINT | F::D32_SFLOAT_S8_UINT => 8,
        F::R32G32B32A32_SFLOAT | F::R32G32B32A32_UINT => 16,
        // The 32-bit formats (RGBA8, BGRA8, R32, RG16, R11G11B10, A2B10G10R10, D32, D24S8).
        _ => 4,
    }
}

/// One VkImage or VkBuffer serving one or more transients in turn.
#[derive(Clone, Debug, PartialEq)]
pub struct Physical {
    pub desc: TransientDesc,
    /// Union of every occupant's usage, and the views to create.
    pub usage: Usage,
    /// From the first occupant's first level to the last occupant's last.
    pub lifetime: Lifetime,
    /// In lifetime order.
    pub occupants: Vec<ResourceId>,
    pub requirement: MemoryRequirement,
    pub group: usize,
    pub offset: u64,
}

/// One memory allocation shared by physical resources whose lifetimes do not overlap.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MemoryGroup {
    pub size: u64,
    pub alignment: u64,
    pub memory_type_bits: u32,
    /// Physical resource indices.
    pub members: Vec<usize>,
}

/// Bytes the transients would take each on its own, after physical reuse, and after aliasing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemoryReport {
    pub unshared: u64,
    pub physical: u64,
    pub allocated: u64,
}

impl MemoryReport {
    pub fn saved_by_reuse(&self) -> u64 {
        self.unshared - self.physical
    }
    pub fn saved_by_aliasing(&self) -> u64 {
        self.physical - self.allocated
    }
    pub fn saved(&self) -> u64 {
        self.unshared - self.allocated
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CompileOptions {
    /// Hand a finished transient's physical resource to a later one with an equal description.
    pub reuse: bool,
    /// Let physical resources with disjoint lifetimes share memory.
    pub alias_memory: bool,
}

impl Default for CompileOptions {
    fn default() -> Self {
        CompileOptions {
            reuse: true,
            alias_memory: true,
        }
    }
}

pub struct Transients {
    /// Per resource: its lifetime, if live passes use it (every kind of resource).
    pub lifetimes: Vec<Option<Lifetime>>,
    /// Per resource: the physical resource serving it (transients only).
    pub physical_of: Vec<Option<usize>>,
    pub physical: Vec<Physical>,
    pub groups: Vec<MemoryGroup>,
    pub report: MemoryReport,
}

pub fn plan_transients(
    graph: &Graph,
    schedule: &Schedule,
    options: CompileOptions,
    requirement: &mut dyn FnMut(&TransientDesc, &Usage) -> MemoryRequirement,
) -> Result<Transients, GraphError> {
    let lifetimes = lifetimes(graph, schedule);
    let mut order: Vec<(Lifetime, ResourceId, TransientDesc)> = graph
        .resources
        .iter()
        .enumerate()
        .filter_map(|(r, res)| Some((lifetimes[r]?, ResourceId(r as u32), res.transient()?)))
        .collect();
    order.sort_by_key(|&(life, id, _)| (life.first, id));

    let mut physical: Vec<Physical> = Vec::new();
    let mut physical_of = vec![None; graph.resources.len()];
    for (life, id, desc) in order {
        let usage = usage_of(schedule, id, graph.resource(id).ty());
        let free = physical
            .iter()
            .position(|p| options.reuse && p.desc == desc && p.lifetime.last < life.first);
        let index = match free {
            Some(i) => {
                let p = &mut physical[i];
                p.lifetime.last = life.last;
                p.occupants.push(id);
                p.usage.union(&usage);
                i
            }
            None => {
                physical.push(Physical {
                    desc,
                    usage,
                    lifetime: life,
                    occupants: vec![id],
                    requirement: MemoryRequirement {
                        size: 0,
                        alignment: 1,
                        memory_type_bits: 0,
                    },
                    group: 0,
                    offset: 0,
                });
                physical.len() - 1
            }
        };
        physical_of[id.0 as usize] = Some(index);
    }

    let mut report = MemoryReport::default();
    for p in &mut physical {
        let req = requirement(&p.desc, &p.usage);
        if !req.alignment.is_power_of_two() {
            return Err(GraphError::BadAlignment {
                resource: graph.resource(p.occupants[0]).name.clone(),
                alignment: req.alignment,
            });
        }
        p.requirement = req;
        report.unshared += req.size * p.occupants.len() as u64;
        report.physical += req.size;
    }
    let groups = alias(&mut physical, options.alias_memory);
    report.allocated = groups.iter().map(|g| g.size).sum();
    Ok(Transients {
        lifetimes,
        physical_of,
        physical,
        groups,
        report,
    })
}

fn lifetimes(graph: &Graph, schedule: &Schedule) -> Vec<Option<Lifetime>> {
    let mut out: Vec<Option<Lifetime>> = vec![None; graph.resources.len()];
    for (p, uses) in schedule.uses.iter().enumerate() {
        let Some(level) = schedule.level[p] else {
            continue;
        };
        for u in uses {
            let slot = &mut out[u.resource.0 as usize];
            *slot = Some(match *slot {
                None => Lifetime {
                    first: level,
                    last: level,
                },
                Some(l) => Lifetime {
                    first: l.first.min(level),
                    last: l.last.max(level),
                },
            });
        }
    }
    out
}

fn is_image(desc: &TransientDesc) -> bool {
    matches!(desc, TransientDesc::Image(_))
}

/// Greedy placement, largest first: each physical resource goes at the lowest offset of the
/// first compatible group where it fits beside every member alive at the same time, without
/// growing the group; otherwise it opens a group of its own.
fn alias(physical: &mut [Physical], enabled: bool) -> Vec<MemoryGroup> {
    let mut order: Vec<usize> = (0..physical.len()).collect();
    order.sort_by_key(|&i| (std::cmp::Reverse(physical[i].requirement.size), i));
    let mut groups: Vec<MemoryGroup> = Vec::new();
    for i in order {
        let req = physical[i].requirement;
        let placed = groups.iter().enumerate().find_map(|(g, group)| {
            let compatible = enabled
                && is_image(&physical[group.members[0]].desc) == is_image(&physical[i].desc)
                && group.memory_type_bits & req.memory_type_bits != 0;
            if !compatible {
                return None;
            }
            let busy: Vec<(u64, u64)> = group
                .members
                .iter()
                .map(|&m| &physical[m])
                .filter(|m| m.lifetime.overlaps(physical[i].lifetime))
                .map(|m| (m.offset, m.offset + m.requirement.size))
                .collect();
            std::iter::once(0)
                .chain(busy.iter().map(|&(_, end)| end))
                .map(|o| o.next_multiple_of(req.alignment))
                .filter(|&o| o + req.size <= group.size)
                .filter(|&o| busy.iter().all(|&(s, e)| o + req.size <= s || e <= o))
                .min()
                .map(|offset| (g, offset))
        });
        let (g, offset) = placed.unwrap_or_else(|| {
            groups.push(MemoryGroup {
                size: req.size,
                alignment: req.alignment,
                memory_type_bits: req.memory_type_bits,
                members: Vec::new(),
            });
            (groups.len() - 1, 0)
        });
        let group = &mut groups[g];
        group.members.push(i);
        group.alignment = group.alignment.max(req.alignment);
        group.memory_type_bits &= req.memory_type_bits;
        physical[i].group = g;
        physical[i].offset = offset;
    }
    for g in &mut groups {
        g.members.sort();
    }
    groups
}
