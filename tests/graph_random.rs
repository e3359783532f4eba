//! Property-style checks of graph compilation: many random acyclic graphs, each plan checked
//! by an independent replay (layouts through the barrier batches, a barrier between every
//! hazard, lifetimes, physical reuse and memory placement, culling).

use ash::vk;
use std::collections::HashMap;
use vkrt::graph::*;

/// xorshift64*: small, deterministic, good enough to pick graph shapes.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Stage {
    Unwritten,
    /// Written; may still be modified (no reader yet).
    Open,
    /// Read: modifying it now would reorder against the readers.
    Frozen,
}

struct Random {
    graph: Graph,
    images: Vec<ImageId>,
    buffers: Vec<BufferId>,
}

fn random_graph(rng: &mut Rng) -> Random {
    let mut g = Graph::new();
    let descs = [
        ImageDesc::new_2d(64, 64, vk::Format::R16G16B16A16_SFLOAT),
        ImageDesc::new_2d(64, 64, vk::Format::R8G8B8A8_UNORM),
        ImageDesc::new_2d(128, 32, vk::Format::R32_SFLOAT),
        ImageDesc::new_2d(32, 32, vk::Format::D32_SFLOAT),
    ];
    let mut images = Vec::new();
    for i in 0..3 + rng.below(10) {
        let d = descs[rng.below(3)];
        images.push(g.transient_image(&format!("img{i}"), d));
    }
    let depth = g.transient_image("depth", descs[3]);
    let mut buffers = Vec::new();
    for i in 0..rng.below(4) {
        buffers.push(g.transient_buffer(&format!("buf{i}"), 256 << rng.below(4)));
    }
    let outs: Vec<ImageId> = (0..1 + rng.below(2))
        .map(|i| {
            g.import_image(
                &format!("out{i}"),
                ImportedImage {
                    desc: descs[0],
                    initial: ResourceState::idle(vk::ImageLayout::UNDEFINED),
                    final_state: rng.chance(50).then_some(FinalState {
                        layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                        sync: Sync::new(
                            vk::PipelineStageFlags2::FRAGMENT_SHADER,
                            vk::AccessFlags2::SHADER_SAMPLED_READ,
                        ),
                    }),
                },
            )
        })
        .collect();
    let mut stage: HashMap<ResourceId, Stage> = HashMap::new();
    let kinds = [
        PassKind::Compute,
        PassKind::Graphics,
        PassKind::RayTracing,
        PassKind::Transfer,
    ];
    for p in 0..3 + rng.below(14) {
        let kind = kinds[rng.below(4)];
        let mut pass = g.pass(&format!("p{p}"), kind);
        let mut used: Vec<ResourceId> = Vec::new();
        let mut all: Vec<(ResourceId, bool)> = images.iter().map(|i| (i.0, true)).collect();
        all.push((depth.0, true));
        all.extend(buffers.iter().map(|b| (b.0, false)));
        all.extend(outs.iter().map(|o| (o.0, true)));
        for _ in 0..1 + rng.below(4) {
            // Mostly use what already exists, so graphs grow deep rather than wide.
            let written: Vec<(ResourceId, bool)> = all
                .iter()
                .copied()
                .filter(|(r, _)| stage.get(r).is_some_and(|s| *s != Stage::Unwritten))
                .collect();
            let (r, is_image) = if !written.is_empty() && rng.chance(65) {
                written[rng.below(written.len())]
            } else {
                all[rng.below(all.len())]
            };
            if used.contains(&r) {
                continue;
            }
            let st = *stage.get(&r).unwrap_or(&Stage::Unwritten);
            let is_depth = r == depth.0;
            let is_out = outs.iter().any(|o| o.0 == r);
            let reads: &[Access] = match (is_image, is_depth, kind) {
                (_, _, PassKind::Transfer) => &[Access::TransferSrc],
                (true, true, PassKind::Graphics) => {
                    &[Access::DepthAttachmentRead, Access::SampledRead]
                }
                (true, _, _) => &[Access::SampledRead, Access::StorageRead],
                (false, _, _) => &[Access::StorageRead, Access::UniformRead],
            };
            let writes: &[Access] = match (is_image, is_depth, kind) {
                (_, _, PassKind::Transfer) => &[Access::TransferDst],
                (true, true, PassKind::Graphics) => &[Access::DepthAttachmentWrite],
                (true, false, PassKind::Graphics) => {
                    &[Access::ColorAttachment, Access::StorageWrite]
                }
                _ => &[Access::StorageWrite],
            };
            let modifies = |a: Access| a.reads();
            let access = match st {
                Stage::Unwritten if !is_out => {
                    let w: Vec<Access> = writes.iter().copied().filter(|a| !modifies(*a)).collect();
                    if w.is_empty() {
                        continue;
                    }
                    stage.insert(r, Stage::Open);
                    w[rng.below(w.len())]
                }
                Stage::Unwritten | Stage::Open if rng.chance(40) || is_out => {
                    // Modify (outputs are imported: modifying them is always allowed).
                    let m: Vec<Access> = writes
                        .iter()
                        .copied()
                        .filter(|a| modifies(*a))
                        .chain(
                            (!is_depth && kind != PassKind::Transfer)
                                .then_some(Access::StorageReadWrite),
                        )
                        .collect();
                    if m.is_empty() || st == Stage::Frozen {
                        continue;
                    }
                    stage.insert(r, Stage::Open);
                    m[rng.below(m.len())]
                }
                Stage::Unwritten => continue,
                _ => {
                    if is_out {
                        continue;
                    }
                    stage.insert(r, Stage::Frozen);
                    reads[rng.below(reads.len())]
                }
            };
            used.push(r);
            pass = match is_image {
                true => pass.image(ImageId(r), access),
                false => pass.buffer(BufferId(r), access),
            };
        }
        if rng.chance(10) {
            pass = pass.root();
        }
        pass.id();
    }
    // A final pass gathers a few results into the first output, as a frame's last pass would.
    let written: Vec<ResourceId> = stage
        .iter()
        .filter(|(r, s)| **s != Stage::Unwritten && !outs.iter().any(|o| o.0 == **r))
        .map(|(r, _)| *r)
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let mut gather = g
        .pass("gather", PassKind::Compute)
        .image(outs[0], Access::StorageReadWrite);
    for _ in 0..written.len().min(3) {
        let r = written[rng.below(written.len())];
        gather = match buffers.iter().any(|b| b.0 == r) {
            true => gather.buffer(BufferId(r), Access::StorageRead),
            false => gather.image(ImageId(r), Access::SampledRead),
        };
    }
    gather.id();
    Random {
        graph: g,
        images,
        buffers,
    }
}

fn check(g: &Graph, plan: &Plan) {
    let n_levels = plan.levels.len();
    assert_eq!(plan.batches.len(), n_levels + 1);
    // Levels: every live pass sits above everything it depends on.
    for e in &plan.edges {
        let (a, b) = (
            plan.passes[e.from].level.unwrap(),
            plan.passes[e.to].level.unwrap(),
        );
        assert!(a < b, "edge {e:?} goes from level {a} to {b}");
    }
    // Writers of one resource never share a level; a writer is alone with its resource.
    for passes in &plan.levels {
        let mut seen: HashMap<ResourceId, bool> = HashMap::new();
        for p in passes {
            for u in &plan.passes[p.0 as usize].uses {
                if let Some(w) = seen.insert(u.resource, u.writes) {
                    assert!(
                        !w && !u.writes,
                        "two uses of {:?} in one level with a writer",
                        u.resource
                    );
                }
            }
        }
    }
    // Culling: a live pass is a root, writes an import, or feeds a live pass.
    for (p, pass) in plan.passes.iter().enumerate() {
        let writes_import = pass
            .uses
            .iter()
            .any(|u| u.writes && plan.resources[u.resource.0 as usize].transient.is_none());
        let feeds = plan.edges.iter().any(|e| e.from == p);
        let host = pass
            .uses
            .iter()
            .any(|u| u.accesses.contains(&Access::HostRead));
        if pass.level.is_some() {
            assert!(
                pass.root || writes_import || feeds || host,
                "{} should be culled",
                pass.name
            );
        } else {
            assert!(!pass.root && !writes_import, "{} should be live", pass.name);
        }
    }
    // Lifetimes are the span of live uses.
    for (r, res) in plan.resources.iter().enumerate() {
        let levels: Vec<usize> = plan
            .passes
            .iter()
            .filter(|p| p.uses.iter().any(|u| u.resource.0 as usize == r))
            .filter_map(|p| p.level)
            .collect();
        let expect = levels
            .iter()
            .min()
            .map(|&f| (f, *levels.iter().max().unwrap()));
        assert_eq!(
            res.lifetime.map(|l| (l.first, l.last)),
            expect,
            "{}",
            res.name
        );
        assert_eq!(
            res.physical.is_some(),
            res.transient.is_some() && expect.is_some()
        );
    }
    // Physical reuse: occupants have equal descriptions and disjoint lifetimes, in order.
    for p in &plan.physical {
        for w in p.occupants.windows(2) {
            let (a, b) = (plan.lifetime(w[0]).unwrap(), plan.lifetime(w[1]).unwrap());
            assert!(a.last < b.first);
        }
        for o in &p.occupants {
            assert_eq!(plan.resources[o.0 as usize].transient, Some(p.desc));
        }
    }
    // Memory: members alive together never overlap; offsets aligned; inside the group.
    for (gi, group) in plan.groups.iter().enumerate() {
        for &a in &group.members {
            let pa = &plan.physical[a];
            assert_eq!(pa.group, gi);
            assert_eq!(pa.offset % pa.requirement.alignment, 0);
            assert!(pa.offset + pa.requirement.size <= group.size);
            for &b in &group.members {
                let pb = &plan.physical[b];
                if a != b && pa.lifetime.overlaps(pb.lifetime) {
                    let disjoint = pa.offset + pa.requirement.size <= pb.offset
                        || pb.offset + pb.requirement.size <= pa.offset;
                    assert!(disjoint, "physical {a} and {b} overlap in group {gi}");
                }
            }
        }
    }
    let report = plan.memory;
    assert!(report.allocated <= report.physical && report.physical <= report.unshared);

    // Replay: layouts through the batches, and a barrier for every hazard. Transients are
    // followed per physical resource, like the GPU sees them.
    let track = |r: ResourceId| match plan.physical_of(r) {
        Some(p) => 1_000_000 + p,
        None => r.0 as usize,
    };
    let mut layout: HashMap<usize, vk::ImageLayout> = HashMap::new();
    // Per track: level of the last write, of the last use.
    let mut last_write: HashMap<usize, usize> = HashMap::new();
    let mut last_use: HashMap<usize, usize> = HashMap::new();
    let barriers_on = |t: usize, levels: std::ops::RangeInclusive<usize>| {
        levels
            .flat_map(|l| {
                let b = &plan.batches[l];
                b.images
                    .iter()
                    .filter(move |x| track(x.resource) == t)
                    .map(|x| x.dst)
                    .chain(
                        b.buffers
                            .iter()
                            .filter(move |x| track(x.resource) == t)
                            .map(|x| x.dst),
                    )
            })
            .collect::<Vec<Sync>>()
    };
    for (l, passes) in plan.levels.iter().enumerate() {
        for b in &plan.batches[l].images {
            let t = track(b.resource);
            let first_use = plan.lifetime(b.resource).unwrap().first == l;
            let current = layout
                .get(&t)
                .copied()
                .unwrap_or_else(|| g.resource(b.resource).initial().layout);
            if !(first_use && b.old_layout == vk::ImageLayout::UNDEFINED) {
                assert_eq!(b.old_layout, current, "{:?} at level {l}", b.resource);
            }
            assert!(
                b.old_layout != b.new_layout || !b.src.stage.is_empty(),
                "a barrier that changes nothing"
            );
            layout.insert(t, b.new_layout);
        }
        for b in &plan.batches[l].buffers {
            assert!(
                !b.src.stage.is_empty(),
                "a buffer barrier that waits for nothing"
            );
        }
        for p in passes {
            for u in &plan.passes[p.0 as usize].uses {
                let t = track(u.resource);
                let res = &plan.resources[u.resource.0 as usize];
                if res.ty == ResourceType::Image {
                    let now = layout
                        .get(&t)
                        .copied()
                        .unwrap_or(g.resource(u.resource).initial().layout);
                    assert_eq!(Some(now), plan.image_layout(*p, ImageId(u.resource)));
                    assert_eq!(
                        shared_read_layout(now, u.layout),
                        now,
                        "{} sees {:?}",
                        res.name,
                        now
                    );
                }
                if u.writes {
                    if let Some(&prev) = last_use.get(&t) {
                        assert!(
                            !barriers_on(t, prev + 1..=l).is_empty(),
                            "unsynchronised write of {}",
                            res.name
                        );
                    }
                } else if let Some(&w) = last_write.get(&t) {
                    let dsts = barriers_on(t, w + 1..=l);
                    assert!(
                        dsts.iter().any(|d| d.covers(u.sync)),
                        "read of {} at level {l} not made visible since the write at {w}",
                        res.name
                    );
                }
            }
        }
        for p in passes {
            for u in &plan.passes[p.0 as usize].uses {
                let t = track(u.resource);
                last_use.insert(t, l);
                if u.writes {
                    last_write.insert(t, l);
                }
            }
        }
    }
    // Final layouts of imports.
    for b in &plan.final_barriers().images {
        let t = track(b.resource);
        layout.insert(t, b.new_layout);
    }
    for (r, decl) in g.resources().iter().enumerate() {
        if let (Some(f), Some(exit)) = (decl.final_state(), plan.exit_state(ResourceId(r as u32))) {
            assert_eq!(exit.layout, f.layout, "{}", decl.name);
        }
    }
}

#[test]
fn random_graphs_compile_to_consistent_plans() {
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    let mut compiled = 0;
    let mut culled = 0;
    let mut reused = 0;
    let (mut levels, mut barriers, mut aliased) = (0, 0, 0);
    for case in 0..3000 {
        let r = random_graph(&mut rng);
        let plan = match r
            .graph
            .compile(CompileOptions::default(), estimate_requirement)
        {
            Ok(p) => p,
            Err(e) => panic!("case {case}: a generated graph is acyclic and valid: {e}"),
        };
        check(&r.graph, &plan);
        compiled += 1;
        culled += plan.passes.iter().filter(|p| p.level.is_none()).count();
        reused += plan
            .physical
            .iter()
            .filter(|p| p.occupants.len() > 1)
            .count();
        levels += plan.levels.len();
        barriers += plan
            .batches
            .iter()
            .map(|b| b.images.len() + b.buffers.len())
            .sum::<usize>();
        aliased += plan.groups.iter().filter(|g| g.members.len() > 1).count();
        let _ = (&r.images, &r.buffers);
    }
    eprintln!(
        "levels {levels} barriers {barriers} culled {culled} reused {reused} aliased {aliased}"
    );
    // The generator must exercise what is being checked.
    assert_eq!(compiled, 3000);
    assert!(culled > 100, "culled {culled}");
    assert!(reused > 100, "reused {reused}");
    assert!(aliased > 100, "aliased {aliased}");
    assert!(levels > 3 * 3000, "levels {levels}");
}

/// The replay is only worth something if it catches a missing barrier.
#[test]
fn the_replay_catches_a_dropped_barrier() {
    let mut rng = Rng(0x0bad_cafe_0000_0002);
    let mut caught = 0;
    for _ in 0..200 {
        let r = random_graph(&mut rng);
        let mut plan = r
            .graph
            .compile(CompileOptions::default(), estimate_requirement)
            .unwrap();
        let Some(level) = (1..plan.levels.len()).find(|&l| !plan.batches[l].images.is_empty())
        else {
            continue;
        };
        plan.batches[level].images.remove(0);
        let g = &r.graph;
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check(g, &plan)));
        assert!(result.is_err(), "a dropped barrier went unnoticed");
        caught += 1;
    }
    assert!(caught > 50);
}
