//! Render-graph compilation on hand-built graphs (CPU only): culling, levels, barriers with
//! their layouts and masks, lifetimes, transient reuse and memory aliasing, errors.

use ash::vk;
use vkrt::graph::*;

use vk::AccessFlags2 as A;
use vk::ImageLayout as L;
use vk::PipelineStageFlags2 as S;

fn rgba(w: u32) -> ImageDesc {
    ImageDesc::new_2d(w, w, vk::Format::R16G16B16A16_SFLOAT)
}

fn compile(g: &Graph) -> Plan {
    g.compile(CompileOptions::default(), estimate_requirement)
        .unwrap_or_else(|e| panic!("{e}"))
}

fn output(g: &mut Graph, name: &str) -> ImageId {
    g.import_image(
        name,
        ImportedImage {
            desc: rgba(64),
            initial: ResourceState::idle(L::UNDEFINED),
            final_state: None,
        },
    )
}

fn level_names(g: &Graph, plan: &Plan) -> Vec<Vec<String>> {
    plan.levels
        .iter()
        .map(|l| l.iter().map(|p| g.pass_decl(*p).name.clone()).collect())
        .collect()
}

const COMPUTE_WRITE: Sync = Sync::new(S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE);
const COMPUTE_SAMPLE: Sync = Sync::new(S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ);
const COMPUTE_LOAD: Sync = Sync::new(S::COMPUTE_SHADER, A::SHADER_STORAGE_READ);

/// a -> t1 -> b -> t2 -> c -> t3 -> d -> out, every image the same description.
fn chain() -> (Graph, [ImageId; 4]) {
    let mut g = Graph::new();
    let t1 = g.transient_image("t1", rgba(64));
    let t2 = g.transient_image("t2", rgba(64));
    let t3 = g.transient_image("t3", rgba(64));
    let out = output(&mut g, "out");
    // Declared out of order on purpose: the order comes from the data.
    g.pass("d", PassKind::Compute)
        .image(t3, Access::SampledRead)
        .image(out, Access::StorageWrite);
    g.pass("b", PassKind::Compute)
        .image(t1, Access::SampledRead)
        .image(t2, Access::StorageWrite);
    g.pass("a", PassKind::Compute)
        .image(t1, Access::StorageWrite);
    g.pass("c", PassKind::Compute)
        .image(t2, Access::SampledRead)
        .image(t3, Access::StorageWrite);
    (g, [t1, t2, t3, out])
}

#[test]
fn chain_levels_follow_the_data_not_the_declaration_order() {
    let (g, _) = chain();
    let plan = compile(&g);
    assert_eq!(level_names(&g, &plan), [["a"], ["b"], ["c"], ["d"]]);
}

#[test]
fn chain_barriers_between_levels() {
    let (g, [t1, t2, t3, out]) = chain();
    let plan = compile(&g);
    assert_eq!(plan.batches.len(), 5);
    // Level 0: t1 enters from UNDEFINED, nothing to wait for.
    let b0 = &plan.batches[0];
    assert_eq!(b0.images.len(), 1);
    let b = b0.image(t1.0).unwrap();
    assert_eq!((b.old_layout, b.new_layout), (L::UNDEFINED, L::GENERAL));
    assert_eq!((b.src, b.dst), (Sync::NONE, COMPUTE_WRITE));
    // Level 1: t1 from storage write to sampled (layout change + memory dependency), t2 enters.
    let b1 = &plan.batches[1];
    assert_eq!(b1.images.len(), 2);
    let b = b1.image(t1.0).unwrap();
    assert_eq!(
        (b.old_layout, b.new_layout),
        (L::GENERAL, L::SHADER_READ_ONLY_OPTIMAL)
    );
    assert_eq!((b.src, b.dst), (COMPUTE_WRITE, COMPUTE_SAMPLE));
    let b = b1.image(t2.0).unwrap();
    assert_eq!(
        (b.old_layout, b.new_layout, b.src),
        (L::UNDEFINED, L::GENERAL, Sync::NONE)
    );
    // Level 2: t3 takes over t1's image (t1 died at level 1): it enters UNDEFINED but waits
    // for t1's last read (an execution dependency: a read leaves nothing to make visible).
    let b = plan.batches[2].image(t3.0).unwrap();
    assert_eq!((b.old_layout, b.new_layout), (L::UNDEFINED, L::GENERAL));
    assert_eq!(b.src, Sync::new(S::COMPUTE_SHADER, A::NONE));
    assert_eq!(b.dst, COMPUTE_WRITE);
    assert!(plan.batches[2].image(t2.0).is_some());
    // Level 3: t3 to sampled, and the imported output from UNDEFINED to GENERAL.
    let b3 = &plan.batches[3];
    assert_eq!(b3.images.len(), 2);
    assert_eq!(b3.image(out.0).unwrap().old_layout, L::UNDEFINED);
    // No final state requested: nothing after the last level.
    assert!(plan.final_barriers().is_empty());
    assert!(plan.batches.iter().all(|b| b.buffers.is_empty()));
}

#[test]
fn chain_lifetimes_and_reuse() {
    let (g, [t1, t2, t3, out]) = chain();
    let plan = compile(&g);
    let life = |r: ImageId| plan.lifetime(r.0).map(|l| (l.first, l.last));
    assert_eq!(life(t1), Some((0, 1)));
    assert_eq!(life(t2), Some((1, 2)));
    assert_eq!(life(t3), Some((2, 3)));
    assert_eq!(life(out), Some((3, 3)));
    // t1 and t3 do not overlap: one physical image serves both; t2 overlaps both.
    assert_eq!(plan.physical_of(t1.0), plan.physical_of(t3.0));
    assert_ne!(plan.physical_of(t1.0), plan.physical_of(t2.0));
    assert_eq!(plan.physical_of(out.0), None);
    assert_eq!(plan.physical.len(), 2);
    let p = &plan.physical[plan.physical_of(t1.0).unwrap()];
    assert_eq!(p.occupants, vec![t1.0, t3.0]);
    assert_eq!((p.lifetime.first, p.lifetime.last), (0, 3));
    assert_eq!(
        p.usage.image,
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED
    );
    assert_eq!(p.usage.views, vec![ViewKind::Sampled, ViewKind::Storage]);
    // 64x64 RGBA16F rounds up to one 64 KiB page each.
    assert_eq!(plan.memory.unshared, 3 * 65536);
    assert_eq!(plan.memory.physical, 2 * 65536);
    assert_eq!(plan.memory.saved_by_reuse(), 65536);
}

#[test]
fn reuse_can_be_turned_off() {
    let (g, [t1, _, t3, _]) = chain();
    let options = CompileOptions {
        reuse: false,
        alias_memory: false,
    };
    let plan = g.compile(options, estimate_requirement).unwrap();
    assert_ne!(plan.physical_of(t1.0), plan.physical_of(t3.0));
    assert_eq!(plan.groups.len(), 3);
    assert_eq!(plan.memory.saved(), 0);
    // Without reuse t3 is fresh memory: nothing to wait for.
    assert_eq!(plan.batches[2].image(t3.0).unwrap().src, Sync::NONE);
}

/// a writes x; b and c read x; d reads both results.
fn diamond(c_access: Access) -> (Graph, ImageId) {
    let mut g = Graph::new();
    let x = g.transient_image("x", rgba(64));
    let y = g.transient_image("y", rgba(64));
    let z = g.transient_image("z", rgba(64));
    let out = output(&mut g, "out");
    g.pass("a", PassKind::Compute)
        .image(x, Access::StorageWrite);
    g.pass("b", PassKind::Compute)
        .image(x, Access::SampledRead)
        .image(y, Access::StorageWrite);
    g.pass("c", PassKind::Compute)
        .image(x, c_access)
        .image(z, Access::StorageWrite);
    g.pass("d", PassKind::Compute)
        .image(y, Access::StorageRead)
        .image(z, Access::StorageRead)
        .image(out, Access::StorageWrite);
    (g, x)
}

#[test]
fn diamond_levels_and_one_batched_barrier_for_both_readers() {
    let (g, x) = diamond(Access::SampledRead);
    let plan = compile(&g);
    assert_eq!(
        level_names(&g, &plan),
        vec![vec!["a"], vec!["b", "c"], vec!["d"]]
    );
    let b1 = &plan.batches[1];
    let xs: Vec<_> = b1.images.iter().filter(|b| b.resource == x.0).collect();
    assert_eq!(xs.len(), 1, "one barrier for x, covering both readers");
    assert_eq!(xs[0].dst, COMPUTE_SAMPLE);
    assert_eq!(xs[0].new_layout, L::SHADER_READ_ONLY_OPTIMAL);
    // y and z enter at level 1; at level 2 each goes from storage write to storage read.
    assert_eq!(b1.images.len(), 3);
    let b2 = &plan.batches[2];
    assert_eq!(b2.images.len(), 3);
    let y = plan.resource_id("y").unwrap();
    let by = b2.image(y).unwrap();
    assert_eq!((by.old_layout, by.new_layout), (L::GENERAL, L::GENERAL));
    assert_eq!((by.src, by.dst), (COMPUTE_WRITE, COMPUTE_LOAD));
}

#[test]
fn diamond_readers_wanting_different_layouts_share_general() {
    let (g, x) = diamond(Access::StorageRead);
    let plan = compile(&g);
    let b = plan.batches[1].image(x.0).unwrap();
    assert_eq!(b.new_layout, L::GENERAL);
    assert_eq!(
        b.dst,
        Sync::new(
            S::COMPUTE_SHADER,
            A::SHADER_SAMPLED_READ | A::SHADER_STORAGE_READ
        )
    );
    for pass in ["b", "c"] {
        let p = plan.pass_id(pass).unwrap();
        assert_eq!(plan.image_layout(p, x), Some(L::GENERAL));
    }
}

#[test]
fn dead_branch_is_culled_unless_it_is_a_root() {
    let mut g = Graph::new();
    let x = g.transient_image("x", rgba(64));
    let dead = g.transient_image("dead", rgba(64));
    let dead2 = g.transient_image("dead2", rgba(64));
    let debug = g.transient_image("debug", rgba(64));
    let out = output(&mut g, "out");
    g.pass("a", PassKind::Compute)
        .image(x, Access::StorageWrite);
    g.pass("b", PassKind::Compute)
        .image(x, Access::SampledRead)
        .image(out, Access::StorageWrite);
    g.pass("c", PassKind::Compute)
        .image(x, Access::SampledRead)
        .image(dead, Access::StorageWrite);
    g.pass("e", PassKind::Compute)
        .image(dead, Access::SampledRead)
        .image(dead2, Access::StorageWrite);
    g.pass("f", PassKind::Compute)
        .image(x, Access::StorageRead)
        .image(debug, Access::StorageWrite)
        .root();
    let plan = compile(&g);
    let culled: Vec<&str> = plan
        .passes
        .iter()
        .filter(|p| p.level.is_none())
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(culled, ["c", "e"]);
    assert_eq!(level_names(&g, &plan), vec![vec!["a"], vec!["b", "f"]]);
    assert_eq!(plan.lifetime(dead.0), None);
    assert_eq!(plan.physical_of(dead2.0), None);
    assert_eq!(
        plan.lifetime(debug.0).map(|l| (l.first, l.last)),
        Some((1, 1))
    );
    // Culled passes leave no trace in the barriers: x is read at level 1 by b (sampled) and f
    // (storage), so it is in GENERAL for both.
    let bx = plan.batches[1].image(x.0).unwrap();
    assert_eq!(bx.new_layout, L::GENERAL);
    assert!(plan.edges.iter().all(|e| {
        let (from, to) = (&plan.passes[e.from].name, &plan.passes[e.to].name);
        from != "c" && to != "c" && from != "e" && to != "e"
    }));
}

#[test]
fn an_empty_or_fully_culled_graph_compiles_to_nothing() {
    let mut g = Graph::new();
    let x = g.transient_image("x", rgba(8));
    g.pass("unused", PassKind::Compute)
        .image(x, Access::StorageWrite);
    let plan = compile(&g);
    assert!(plan.levels.is_empty());
    assert_eq!(plan.batches.len(), 1);
    assert!(plan.physical.is_empty());
    assert!(plan.is_culled(PassId(0)));
}

/// trace -> noisy; temporal reads noisy and the previous history, writes the current one;
/// display reads the current history onto the swapchain.
fn history_frame(state: &HistoryState) -> (Graph, History, ImageId) {
    let mut g = Graph::new();
    let noisy = g.transient_image("noisy", rgba(64));
    let hist = g.history("accum", rgba(64), state);
    let swap = g.import_image(
        "swapchain",
        ImportedImage {
            desc: ImageDesc::new_2d(64, 64, vk::Format::B8G8R8A8_UNORM),
            initial: ResourceState::acquired(S::COLOR_ATTACHMENT_OUTPUT),
            final_state: Some(FinalState {
                layout: L::PRESENT_SRC_KHR,
                sync: Sync::NONE,
            }),
        },
    );
    g.pass("trace", PassKind::RayTracing)
        .image(noisy, Access::StorageWrite);
    g.pass("temporal", PassKind::Compute)
        .image(noisy, Access::SampledRead)
        .image(hist.previous, Access::SampledRead)
        .image(hist.current, Access::StorageWrite);
    g.pass("display", PassKind::Graphics)
        .image(hist.current, Access::SampledRead)
        .image(swap, Access::ColorAttachment);
    (g, hist, swap)
}

#[test]
fn history_pair_reads_last_frame_and_writes_this_one_without_a_cycle() {
    let (g, hist, swap) = history_frame(&HistoryState::default());
    let plan = compile(&g);
    assert_eq!(
        level_names(&g, &plan),
        vec![vec!["trace"], vec!["temporal"], vec!["display"]]
    );
    // Histories outlive the frame: no lifetime-based reuse, no physical transient.
    assert_eq!(plan.physical_of(hist.current.0), None);
    let b1 = &plan.batches[1];
    let prev = b1.image(hist.previous.0).unwrap();
    assert_eq!(
        (prev.old_layout, prev.new_layout),
        (L::UNDEFINED, L::SHADER_READ_ONLY_OPTIMAL)
    );
    let cur = b1.image(hist.current.0).unwrap();
    assert_eq!((cur.old_layout, cur.new_layout), (L::UNDEFINED, L::GENERAL));
    // The swapchain image's first barrier chains to the acquire semaphore's wait stage.
    let sw = plan.batches[2].image(swap.0).unwrap();
    assert_eq!(sw.src, Sync::new(S::COLOR_ATTACHMENT_OUTPUT, A::NONE));
    assert_eq!(
        sw.dst,
        Sync::new(
            S::COLOR_ATTACHMENT_OUTPUT,
            A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE
        )
    );
    assert_eq!(
        (sw.old_layout, sw.new_layout),
        (L::UNDEFINED, L::COLOR_ATTACHMENT_OPTIMAL)
    );
    let c = plan.batches[2].image(hist.current.0).unwrap();
    assert_eq!(
        c.dst,
        Sync::new(
            S::VERTEX_SHADER | S::FRAGMENT_SHADER,
            A::SHADER_SAMPLED_READ
        )
    );
    // After the last level: the swapchain goes to PRESENT_SRC after the attachment writes.
    let fin = plan.final_barriers();
    assert_eq!(fin.images.len(), 1);
    let p = fin.image(swap.0).unwrap();
    assert_eq!(
        (p.old_layout, p.new_layout),
        (L::COLOR_ATTACHMENT_OPTIMAL, L::PRESENT_SRC_KHR)
    );
    assert_eq!(
        p.src,
        Sync::new(S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE)
    );
}

#[test]
fn history_states_swap_into_the_next_frame() {
    let (g, hist, _) = history_frame(&HistoryState::default());
    let plan = compile(&g);
    // The runtime's swap (src/render/runtime): each image starts where this frame left it.
    let next = HistoryState {
        previous: plan.exit_state(hist.current.0).cloned().unwrap(),
        current: plan.exit_state(hist.previous.0).cloned().unwrap(),
    };
    // Next frame's previous image is this frame's current one, last sampled by display.
    assert_eq!(next.previous.layout, L::SHADER_READ_ONLY_OPTIMAL);
    assert_eq!(next.current.layout, L::SHADER_READ_ONLY_OPTIMAL);

    let (g2, hist2, _) = history_frame(&next);
    let plan2 = compile(&g2);
    let b1 = &plan2.batches[1];
    // Sampled last frame in the fragment stage after a transition: compute sampling needs the
    // transition done (chained through the fragment stage), no layout change.
    let prev = b1.image(hist2.previous.0).unwrap();
    assert_eq!(
        (prev.old_layout, prev.new_layout),
        (L::SHADER_READ_ONLY_OPTIMAL, L::SHADER_READ_ONLY_OPTIMAL)
    );
    assert_eq!(
        prev.src,
        Sync::new(S::VERTEX_SHADER | S::FRAGMENT_SHADER, A::NONE)
    );
    assert_eq!(prev.dst, COMPUTE_SAMPLE);
    // Last frame's previous image, sampled by compute, is overwritten: wait for that read.
    let cur = b1.image(hist2.current.0).unwrap();
    assert_eq!(
        (cur.old_layout, cur.new_layout),
        (L::SHADER_READ_ONLY_OPTIMAL, L::GENERAL)
    );
    assert_eq!(cur.src, Sync::new(S::COMPUTE_SHADER, A::NONE));
    assert_eq!(cur.dst, COMPUTE_WRITE);
}

#[test]
fn writing_the_previous_history_is_rejected() {
    let mut g = Graph::new();
    let h = g.history("h", rgba(8), &HistoryState::default());
    g.pass("bad", PassKind::Compute)
        .image(h.previous, Access::StorageWrite);
    let err = g
        .compile(CompileOptions::default(), estimate_requirement)
        .unwrap_err();
    assert!(matches!(err, GraphError::HistoryWrite { .. }));
    assert!(err.to_string().contains("'bad'") && err.to_string().contains("h (previous)"));
}

#[test]
fn a_cycle_is_rejected_naming_its_passes() {
    let mut g = Graph::new();
    let x = g.transient_image("x", rgba(8));
    let y = g.transient_image("y", rgba(8));
    let z = g.transient_image("z", rgba(8));
    let out = output(&mut g, "out");
    g.pass("source", PassKind::Compute)
        .image(out, Access::StorageReadWrite);
    g.pass("alpha", PassKind::Compute)
        .image(z, Access::SampledRead)
        .image(x, Access::StorageWrite);
    g.pass("beta", PassKind::Compute)
        .image(x, Access::SampledRead)
        .image(y, Access::StorageWrite);
    g.pass("gamma", PassKind::Compute)
        .image(y, Access::SampledRead)
        .image(z, Access::StorageWrite)
        .image(out, Access::StorageReadWrite);
    let err = g
        .compile(CompileOptions::default(), estimate_requirement)
        .unwrap_err();
    let GraphError::Cycle { passes, path } = &err else {
        panic!("expected a cycle, got {err}");
    };
    let mut sorted = passes.clone();
    sorted.sort();
    assert_eq!(sorted, ["alpha", "beta", "gamma"]);
    let msg = err.to_string();
    for name in ["'alpha'", "'beta'", "'gamma'", "(x)", "(y)", "(z)"] {
        assert!(msg.contains(name), "{msg}");
    }
    assert!(!path.contains("source"));
    assert_eq!(
        msg,
        "the render graph has a cycle: 'alpha' -(x)-> 'beta' -(y)-> 'gamma' -(z)-> 'alpha'"
    );
}

#[test]
fn two_pure_writers_are_ambiguous() {
    let mut g = Graph::new();
    let x = g.transient_image("x", rgba(8));
    let out = output(&mut g, "out");
    g.pass("one", PassKind::Compute)
        .image(x, Access::StorageWrite);
    g.pass("two", PassKind::Transfer)
        .image(x, Access::TransferDst);
    g.pass("read", PassKind::Compute)
        .image(x, Access::SampledRead)
        .image(out, Access::StorageWrite);
    let err = g
        .compile(CompileOptions::default(), estimate_requirement)
        .unwrap_err();
    assert_eq!(
        err,
        GraphError::WriteWriteAmbiguity {
            resource: "x".into(),
            first: "one".into(),
            second: "two".into()
        }
    );
}

#[test]
fn modifying_writers_are_serialised_never_in_one_level() {
    let mut g = Graph::new();
    let acc = g.transient_buffer("histogram", 4096);
    let out = g.import_buffer(
        "readback",
        ImportedBuffer {
            size: 4096,
            initial: ResourceState::default(),
            final_state: None,
        },
    );
    g.pass("clear", PassKind::Transfer)
        .buffer(acc, Access::TransferDst);
    g.pass("add1", PassKind::Compute)
        .buffer(acc, Access::StorageReadWrite);
    g.pass("add2", PassKind::Compute)
        .buffer(acc, Access::StorageReadWrite);
    g.pass("copy", PassKind::Transfer)
        .buffer(acc, Access::TransferSrc)
        .buffer(out, Access::TransferDst);
    g.pass("host", PassKind::Transfer)
        .buffer(out, Access::HostRead);
    let plan = compile(&g);
    assert_eq!(
        level_names(&g, &plan),
        [["clear"], ["add1"], ["add2"], ["copy"], ["host"]]
    );
    let rw = Sync::new(
        S::COMPUTE_SHADER,
        A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE,
    );
    // Buffer barriers only: a transient buffer's first use needs none.
    assert!(plan.batches[0].is_empty());
    let b = plan.batches[1].buffer(acc.0).unwrap();
    assert_eq!(
        (b.src, b.dst),
        (Sync::new(S::ALL_TRANSFER, A::TRANSFER_WRITE), rw)
    );
    let b = plan.batches[2].buffer(acc.0).unwrap();
    assert_eq!(
        (b.src, b.dst),
        (Sync::new(S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE), rw)
    );
    let b = plan.batches[3].buffer(acc.0).unwrap();
    assert_eq!(b.dst, Sync::new(S::ALL_TRANSFER, A::TRANSFER_READ));
    let b = plan.batches[4].buffer(out.0).unwrap();
    assert_eq!(
        (b.src, b.dst),
        (
            Sync::new(S::ALL_TRANSFER, A::TRANSFER_WRITE),
            Sync::new(S::HOST, A::HOST_READ)
        )
    );
    assert_eq!(plan.batches[4].global(), Some((b.src, b.dst)));
    assert_eq!(
        plan.physical[0].usage.buffer,
        vk::BufferUsageFlags::TRANSFER_DST
            | vk::BufferUsageFlags::STORAGE_BUFFER
            | vk::BufferUsageFlags::TRANSFER_SRC
    );
}

#[test]
fn read_after_read_needs_no_barrier_but_a_new_stage_or_layout_does() {
    let mut g = Graph::new();
    let x = g.transient_image("x", rgba(64));
    let s1 = g.transient_image("s1", rgba(64));
    let s2 = g.transient_image("s2", rgba(64));
    let out = output(&mut g, "out");
    let out2 = output(&mut g, "out2");
    let out3 = output(&mut g, "out3");
    g.pass("write", PassKind::Compute)
        .image(x, Access::StorageWrite);
    g.pass("sample1", PassKind::Compute)
        .image(x, Access::SampledRead)
        .image(s1, Access::StorageWrite);
    // Level 2: the same stage and access again (covered), and the fragment stage (new).
    g.pass("sample2", PassKind::Compute)
        .image(s1, Access::SampledRead)
        .image(x, Access::SampledRead)
        .image(s2, Access::StorageWrite);
    g.pass("draw", PassKind::Graphics)
        .image(s1, Access::SampledRead)
        .image(x, Access::SampledRead)
        .image(out, Access::ColorAttachment);
    // Level 3: a storage read needs GENERAL: a transition between two read layouts.
    g.pass("load", PassKind::Compute)
        .image(s2, Access::StorageRead)
        .image(x, Access::StorageRead)
        .image(out2, Access::StorageWrite);
    // Level 4: the same storage read again, in the same layout: nothing.
    g.pass("load_again", PassKind::Compute)
        .image(out2, Access::StorageRead)
        .image(x, Access::StorageRead)
        .image(out3, Access::StorageWrite);
    let plan = compile(&g);
    assert_eq!(plan.levels.len(), 5);
    let b = plan.batches[2]
        .image(x.0)
        .expect("fragment stage needs the write made visible");
    assert_eq!(
        (b.old_layout, b.new_layout),
        (L::SHADER_READ_ONLY_OPTIMAL, L::SHADER_READ_ONLY_OPTIMAL)
    );
    // The level-1 transition made the write available; this barrier chains to it through the
    // compute stage and makes it visible to the fragment stage.
    assert_eq!(b.src, Sync::new(S::COMPUTE_SHADER, A::NONE));
    assert_eq!(
        b.dst,
        Sync::new(
            S::COMPUTE_SHADER | S::VERTEX_SHADER | S::FRAGMENT_SHADER,
            A::SHADER_SAMPLED_READ
        )
    );
    let b = plan.batches[3]
        .image(x.0)
        .expect("read-to-read layout change");
    assert_eq!(
        (b.old_layout, b.new_layout),
        (L::SHADER_READ_ONLY_OPTIMAL, L::GENERAL)
    );
    assert_eq!(
        b.src,
        Sync::new(
            S::COMPUTE_SHADER | S::VERTEX_SHADER | S::FRAGMENT_SHADER,
            A::NONE
        )
    );
    assert_eq!(b.dst, COMPUTE_LOAD);
    assert!(plan.batches[4].image(x.0).is_none(), "read after read");
}

#[test]
fn an_idle_import_read_everywhere_needs_no_barrier() {
    let mut g = Graph::new();
    let params = g.import_buffer(
        "params",
        ImportedBuffer {
            size: 256,
            initial: ResourceState::default(),
            final_state: None,
        },
    );
    let tlas = g.import_accel(
        "tlas",
        ImportedBuffer {
            size: 0,
            initial: ResourceState::default(),
            final_state: None,
        },
    );
    let a = g.transient_image("a", rgba(8));
    let out = output(&mut g, "out");
    g.pass("trace", PassKind::RayTracing)
        .buffer(params, Access::UniformRead)
        .accel(tlas, Access::AccelerationStructureRead)
        .image(a, Access::StorageWrite);
    g.pass("shade", PassKind::Compute)
        .buffer(params, Access::UniformRead)
        .accel(tlas, Access::AccelerationStructureRead)
        .image(a, Access::StorageRead)
        .image(out, Access::StorageWrite);
    let plan = compile(&g);
    for batch in &plan.batches {
        assert!(batch.buffers.is_empty(), "{batch:?}");
    }
}

#[test]
fn a_tlas_build_orders_the_ray_queries_after_it() {
    let mut g = Graph::new();
    let instances = g.import_buffer(
        "instances",
        ImportedBuffer {
            size: 64,
            initial: ResourceState::written(L::UNDEFINED, Sync::new(S::HOST, A::HOST_WRITE)),
            final_state: None,
        },
    );
    let tlas = g.import_accel(
        "tlas",
        ImportedBuffer {
            size: 0,
            initial: ResourceState::default(),
            final_state: None,
        },
    );
    let out = output(&mut g, "out");
    g.pass("build", PassKind::Transfer)
        .buffer(instances, Access::AccelerationStructureBuildInput)
        .accel(tlas, Access::AccelerationStructureBuild);
    g.pass("trace", PassKind::Compute)
        .accel(tlas, Access::AccelerationStructureRead)
        .image(out, Access::StorageWrite);
    let plan = compile(&g);
    let b = plan.batches[0].buffer(instances.0).unwrap();
    assert_eq!(b.src, Sync::new(S::HOST, A::HOST_WRITE));
    assert_eq!(b.dst.stage, S::ACCELERATION_STRUCTURE_BUILD_KHR);
    let b = plan.batches[1].buffer(tlas.0).unwrap();
    assert_eq!(
        (b.src, b.dst),
        (
            Sync::new(
                S::ACCELERATION_STRUCTURE_BUILD_KHR,
                A::ACCELERATION_STRUCTURE_WRITE_KHR
            ),
            Sync::new(S::COMPUTE_SHADER, A::ACCELERATION_STRUCTURE_READ_KHR)
        )
    );
}

#[test]
fn invalid_uses_are_rejected_with_names() {
    let mut g = Graph::new();
    let buf = g.transient_buffer("buf", 64);
    g.pass("p", PassKind::Compute)
        .buffer(buf, Access::SampledRead);
    let err = g
        .compile(CompileOptions::default(), estimate_requirement)
        .unwrap_err();
    assert!(matches!(err, GraphError::WrongResourceType { .. }), "{err}");

    let mut g = Graph::new();
    let img = g.transient_image("img", rgba(8));
    g.pass("p", PassKind::Compute)
        .image(img, Access::ColorAttachment);
    let err = g
        .compile(CompileOptions::default(), estimate_requirement)
        .unwrap_err();
    assert!(matches!(err, GraphError::AccessNotAllowed { .. }), "{err}");

    let mut g = Graph::new();
    let img = g.transient_image("img", rgba(8));
    let out = output(&mut g, "out");
    g.pass("w", PassKind::Compute)
        .image(img, Access::StorageWrite);
    g.pass("p", PassKind::Compute)
        .image(img, Access::SampledRead)
        .image(img, Access::StorageRead)
        .image(out, Access::StorageWrite);
    let err = g
        .compile(CompileOptions::default(), estimate_requirement)
        .unwrap_err();
    assert!(matches!(err, GraphError::ConflictingUses { .. }), "{err}");

    let mut g = Graph::new();
    let img = g.transient_image("img", rgba(8));
    let out = output(&mut g, "out");
    g.pass("p", PassKind::Compute)
        .image(img, Access::SampledRead)
        .image(out, Access::StorageWrite);
    let err = g
        .compile(CompileOptions::default(), estimate_requirement)
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "pass 'p' reads transient 'img', which no pass writes before"
    );

    let mut g = Graph::new();
    let buf = g.transient_buffer("buf", 64);
    g.pass("w", PassKind::Compute)
        .buffer(buf, Access::StorageWrite);
    g.pass("h", PassKind::Transfer)
        .buffer(buf, Access::HostRead);
    let err = g
        .compile(CompileOptions::default(), estimate_requirement)
        .unwrap_err();
    assert!(matches!(err, GraphError::HostReadTransient { .. }), "{err}");
}

#[test]
fn compatible_uses_in_one_pass_merge() {
    let mut g = Graph::new();
    let img = g.transient_image("img", rgba(8));
    let out = output(&mut g, "out");
    g.pass("w", PassKind::Compute)
        .image(img, Access::StorageRead)
        .image(img, Access::StorageWrite);
    g.pass("r", PassKind::Compute)
        .image(img, Access::StorageRead)
        .image(out, Access::StorageWrite);
    // StorageRead + StorageWrite in one pass is a modification: with no pure writer first,
    // a transient would be read before written.
    let err = g
        .compile(CompileOptions::default(), estimate_requirement)
        .unwrap_err();
    assert!(matches!(err, GraphError::ReadBeforeWrite { .. }), "{err}");
}

/// Different descriptions never share an image, but with disjoint lifetimes they share memory.
#[test]
fn memory_aliasing_shares_bytes_between_disjoint_lifetimes() {
    let mut g = Graph::new();
    let big = g.transient_image(
        "big",
        ImageDesc::new_2d(256, 256, vk::Format::R32G32B32A32_SFLOAT),
    );
    let mid = g.transient_image(
        "mid",
        ImageDesc::new_2d(256, 256, vk::Format::R8G8B8A8_UNORM),
    );
    let late = g.transient_image(
        "late",
        ImageDesc::new_2d(128, 128, vk::Format::R16G16B16A16_SFLOAT),
    );
    let buf = g.transient_buffer("buf", 1 << 20);
    let out = output(&mut g, "out");
    g.pass("a", PassKind::Compute)
        .image(big, Access::StorageWrite);
    g.pass("b", PassKind::Compute)
        .image(big, Access::SampledRead)
        .image(mid, Access::StorageWrite)
        .buffer(buf, Access::StorageWrite);
    g.pass("c", PassKind::Compute)
        .image(mid, Access::SampledRead)
        .image(late, Access::StorageWrite)
        .buffer(buf, Access::StorageRead);
    g.pass("d", PassKind::Compute)
        .image(late, Access::SampledRead)
        .image(out, Access::StorageWrite);
    // Hand-made requirements: exact sizes, 4 KiB alignment, all memory types.
    let req = |d: &TransientDesc, _: &Usage| match d {
        TransientDesc::Image(i) => MemoryRequirement {
            size: i.width as u64
                * i.height as u64
                * match i.format {
                    vk::Format::R32G32B32A32_SFLOAT => 16,
                    vk::Format::R16G16B16A16_SFLOAT => 8,
                    _ => 4,
                },
            alignment: 4096,
            memory_type_bits: 0b11,
        },
        TransientDesc::Buffer(b) => MemoryRequirement {
            size: b.size,
            alignment: 256,
            memory_type_bits: 0b01,
        },
    };
    let plan = g.compile(CompileOptions::default(), req).unwrap();
    assert_eq!(plan.physical.len(), 4);
    let phys = |r: ResourceId| &plan.physical[plan.physical_of(r).unwrap()];
    // big [0,1], mid [1,2], late [2,3]: big and late share bytes. mid overlaps big in time
    // and does not fit beside it without growing its group, so it gets its own.
    assert_eq!(phys(big.0).group, phys(late.0).group);
    assert_eq!(phys(big.0).offset, 0);
    assert_eq!(phys(late.0).offset, 0);
    assert_ne!(phys(mid.0).group, phys(big.0).group);
    // The buffer never shares with images.
    assert_ne!(phys(buf.0).group, phys(big.0).group);
    assert_eq!(plan.groups.len(), 3);
    assert_eq!(plan.groups[phys(big.0).group].size, 1 << 20);
    assert_eq!(plan.groups[phys(big.0).group].memory_type_bits, 0b11);
    assert_eq!(
        plan.memory.physical,
        (1 << 20) + (1 << 18) + (1 << 17) + (1 << 20)
    );
    assert_eq!(plan.memory.allocated, (1 << 20) + (1 << 18) + (1 << 20));
    assert_eq!(plan.memory.saved_by_aliasing(), 1 << 17);
    // late's first use waits for big's last read, through the shared memory.
    let b = plan.batches[2].image(late.0).unwrap();
    assert_eq!(b.old_layout, L::UNDEFINED);
    assert_eq!(b.src, Sync::new(S::COMPUTE_SHADER, A::NONE));
}

#[test]
fn bad_alignment_is_reported() {
    let (g, _) = chain();
    let err = g
        .compile(CompileOptions::default(), |_, _| MemoryRequirement {
            size: 100,
            alignment: 3,
            memory_type_bits: 1,
        })
        .unwrap_err();
    assert!(matches!(err, GraphError::BadAlignment { alignment: 3, .. }));
}

#[test]
fn pooled_transients_give_a_frame_boundary_dependency() {
    let (g, _) = chain();
    let plan = compile(&g);
    // Last uses: t2 and t3 sampled by compute; first uses: storage writes by compute.
    assert_eq!(plan.transient_exit(), Sync::new(S::COMPUTE_SHADER, A::NONE));
    assert_eq!(plan.transient_entry(), COMPUTE_WRITE);
}

#[test]
fn an_unchanged_graph_takes_all_its_transients_from_the_pool_next_frame() {
    let (g, _) = chain();
    let mut pool: TransientPool<PhysicalKey, usize> = TransientPool::default();
    let mut created = 0;
    for frame in 0..3u64 {
        let plan = compile(&g);
        let handles: Vec<usize> = plan
            .physical
            .iter()
            .map(|p| {
                pool.take(&PhysicalKey::of(p)).unwrap_or_else(|| {
                    created += 1;
                    created
                })
            })
            .collect();
        for (p, h) in plan.physical.iter().zip(handles) {
            pool.give(PhysicalKey::of(p), h, frame);
        }
    }
    assert_eq!(created, 2);
}
