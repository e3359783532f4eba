//! `Plan::to_dot` output parses as DOT and has the structure of the plan: one cluster per
//! level holding its passes (and the barrier batch before it), culled passes apart, every
//! resource a node, every edge between declared nodes. A small parser for the DOT grammar
//! (tests/common/dot.rs) keeps that structural test free of graphviz; a second test has graphviz
//! render the file, and fails without it under VKRT_REQUIRE_GPU=1 or CI=true.

use crate::common;
use crate::common::strict;

use ash::vk;
use common::dot::parse;
use std::collections::BTreeSet;
use vkrt::graph::*;

/// The frame of the path tracer with a denoiser, plus a dead debug pass, as a technique would
/// declare it.
fn frame() -> (Graph, Plan) {
    let mut g = Graph::new();
    let desc = ImageDesc::new_2d(1280, 720, vk::Format::R16G16B16A16_SFLOAT);
    let noisy = g.transient_image("noisy", desc);
    let albedo = g.transient_image("albedo \"base\" colour", desc);
    let filtered = g.transient_image("filtered", desc);
    let debug = g.transient_image("debug", desc);
    let hist = g.history("accum", desc, &HistoryState::default());
    let tlas = g.import_accel(
        "tlas",
        ImportedBuffer {
            size: 0,
            initial: ResourceState::default(),
            final_state: None,
        },
    );
    let swap = g.import_image(
        "swapchain",
        ImportedImage {
            desc: ImageDesc::new_2d(1280, 720, vk::Format::B8G8R8A8_UNORM),
            initial: ResourceState::acquired(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT),
            final_state: Some(FinalState {
                layout: vk::ImageLayout::PRESENT_SRC_KHR,
                sync: Sync::NONE,
            }),
        },
    );
    g.pass("trace", PassKind::RayTracing)
        .accel(tlas, Access::AccelerationStructureRead)
        .image(noisy, Access::StorageWrite)
        .image(albedo, Access::StorageWrite);
    g.pass("temporal", PassKind::Compute)
        .image(noisy, Access::SampledRead)
        .image(hist.previous, Access::SampledRead)
        .image(hist.current, Access::StorageWrite);
    g.pass("atrous", PassKind::Compute)
        .image(hist.current, Access::SampledRead)
        .image(albedo, Access::SampledRead)
        .image(filtered, Access::StorageWrite);
    g.pass("debug view", PassKind::Compute)
        .image(noisy, Access::StorageRead)
        .image(debug, Access::StorageWrite);
    g.pass("tonemap", PassKind::Graphics)
        .image(filtered, Access::SampledRead)
        .image(swap, Access::ColorAttachment);
    let plan = g
        .compile(CompileOptions::default(), estimate_requirement)
        .unwrap();
    (g, plan)
}

#[test]
fn dot_output_parses_and_mirrors_the_plan() {
    let (_, plan) = frame();
    let text = plan.to_dot();
    let dot = parse(&text);
    // One cluster per level, with exactly that level's passes in it.
    for (l, passes) in plan.levels.iter().enumerate() {
        let cluster = format!("cluster_level_{l}");
        assert_eq!(dot.clusters[&cluster]["label"], format!("level {l}"));
        let inside: BTreeSet<String> = dot
            .nodes
            .iter()
            .filter(|(n, (_, c))| n.starts_with("pass_") && c.as_deref() == Some(cluster.as_str()))
            .map(|(n, _)| n.clone())
            .collect();
        let expect: BTreeSet<String> = passes.iter().map(|p| format!("pass_{}", p.0)).collect();
        assert_eq!(inside, expect);
        let batch = format!("barriers_{l}");
        assert_eq!(
            dot.nodes.get(&batch).map(|(_, c)| c.clone()),
            (!plan.batches[l].is_empty()).then_some(Some(cluster.clone()))
        );
    }
    // The culled pass sits in its own cluster.
    let debug = plan.pass_id("debug view").unwrap();
    assert!(plan.is_culled(debug));
    assert_eq!(
        dot.nodes[&format!("pass_{}", debug.0)].1.as_deref(),
        Some("cluster_culled")
    );
    // The final batch (swapchain to PRESENT_SRC) outside any level.
    let last = format!("barriers_{}", plan.levels.len());
    assert!(dot.nodes[&last].0["label"].contains("PRESENT_SRC_KHR"));
    // Every resource is a node with its lifetime; names are escaped.
    for (r, res) in plan.resources.iter().enumerate() {
        let label = &dot.nodes[&format!("res_{r}")].0["label"];
        match res.lifetime {
            Some(l) => assert!(label.contains(&format!("levels [{}, {}]", l.first, l.last))),
            None => assert!(label.contains("unused")),
        }
    }
    assert!(text.contains("albedo \\\"base\\\" colour"));
    // Edges join declared nodes: writes pass -> resource, reads resource -> pass.
    let mut uses = 0;
    for (from, to, attrs) in &dot.edges {
        assert!(
            dot.nodes.contains_key(from) && dot.nodes.contains_key(to),
            "{from} -> {to}"
        );
        assert!(attrs.contains_key("label"));
        assert!(
            (from.starts_with("pass_") && to.starts_with("res_"))
                || (from.starts_with("res_") && to.starts_with("pass_"))
        );
        uses += 1;
    }
    assert_eq!(
        uses,
        plan.passes.iter().map(|p| p.uses.len()).sum::<usize>()
    );
    assert!(dot.nodes.contains_key("memory"));
    // A level barrier lists the transition and the masks.
    let b1 = &dot.nodes["barriers_1"].0["label"];
    assert!(
        b1.contains("noisy: GENERAL -> SHADER_READ_ONLY_OPTIMAL"),
        "{b1}"
    );
    assert!(
        b1.contains(
            "RAY_TRACING_SHADER_KHR / SHADER_STORAGE_WRITE -> COMPUTE_SHADER / SHADER_SAMPLED_READ"
        ),
        "{b1}"
    );
}

/// Writes the example to a file and has graphviz render it to a PNG for a person to look at:
/// graphviz is the real judge of the syntax the small parser above only approximates. Without
/// `dot` the render is skipped, except under VKRT_REQUIRE_GPU=1 or CI=true, where it fails
/// (scripts/setup.sh installs graphviz).
#[test]
fn dot_file_renders_with_graphviz() {
    const TEST: &str = "dot_file_renders_with_graphviz";
    let (_, plan) = frame();
    let dir = std::env::temp_dir().join(format!("vkrt-graph-dot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("frame.dot");
    plan.write_dot(&path).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), plan.to_dot());
    if !strict::have("dot") {
        strict::skip_or_fail(TEST, "graphviz's `dot` is not installed");
        return;
    }
    let png = dir.join("frame.png");
    let out = std::process::Command::new("dot")
        .arg("-Tpng")
        .arg(&path)
        .arg("-o")
        .arg(&png)
        .output()
        .unwrap_or_else(|e| panic!("{TEST}: running dot: {e}"));
    assert!(
        out.status.success(),
        "dot rejected the file: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A PNG signature and more than a header: dot wrote a picture, not an empty file.
    let bytes = std::fs::read(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
    assert!(
        bytes.len() > 1000 && bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{}: not a PNG ({} bytes)",
        png.display(),
        bytes.len()
    );
    println!("{TEST}: rendered {} ({} bytes)", png.display(), bytes.len());
    let _ = std::fs::remove_dir_all(&dir);
}
