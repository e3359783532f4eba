//! Golden outputs for the fixtures in shaders_glsl/tests/reflect/, which between them use every
//! descriptor type, nested structs and arrays in std140 and std430 blocks, a bindless runtime
//! array, specialization constants, and a ray-tracing pipeline (raygen + miss + closest-hit +
//! any-hit) sharing bindings with push-constant ranges that differ per stage.
//!
//! The golden files are reviewed by hand. After an intended change, rewrite them with
//! `UPDATE_GOLDEN=1 cargo test -p shader-reflect --test golden`: that run writes the files and
//! fails ("golden rewritten; rerun without UPDATE_GOLDEN"); review the diff, then run it again
//! without the variable. Any value but exactly `1` is an error (vkrt's tests/support/golden.rs).

mod common;
// vkrt's rule for rewritable reference files, shared with its own tests so there is one rule.
#[path = "../../../tests/support/golden.rs"]
mod golden;

use std::path::PathBuf;

use shader_reflect::{merge, reflect_module, rust_blocks, to_json, to_text, Block, Layout};

fn reflect(name: &str) -> Layout {
    reflect_module(&common::compile_reflect_fixture(name), name).unwrap_or_else(|e| panic!("{e}"))
}

pub fn rt_pipeline() -> Layout {
    let files = ["rt.rgen", "rt.rmiss", "rt.rchit", "rt.rahit"];
    let layouts: Vec<Layout> = files.iter().map(|f| reflect(f)).collect();
    let modules: Vec<(&str, &Layout)> = files.iter().copied().zip(&layouts).collect();
    merge(&modules).unwrap_or_else(|e| panic!("{e}"))
}

const UPDATE: &str = "UPDATE_GOLDEN";

fn check(file: &str, actual: &str) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(file);
    if golden::mode(UPDATE) == golden::Mode::Rewrite {
        let changed = std::fs::read_to_string(&path).ok().as_deref() != Some(actual);
        std::fs::write(&path, actual).expect("writing golden file");
        let note = if changed {
            "content changed, review the diff"
        } else {
            "content unchanged"
        };
        golden::rewritten(UPDATE, &path, note);
    }
    let expected = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} ({UPDATE}=1 writes it)", path.display()));
    if expected != actual {
        let line = expected
            .lines()
            .zip(actual.lines())
            .position(|(a, b)| a != b)
            .map_or_else(|| "the end".to_owned(), |n| format!("line {}", n + 1));
        panic!("{file} differs from the output at {line}; see this file's header\n{actual}");
    }
}

#[test]
fn descriptors_comp_json() {
    check(
        "descriptors_comp.json",
        &to_json(&reflect("descriptors.comp")),
    );
}

#[test]
fn descriptors_comp_text() {
    check(
        "descriptors_comp.txt",
        &to_text(&reflect("descriptors.comp"), "descriptors.comp"),
    );
}

#[test]
fn input_attachment_frag_json() {
    check(
        "input_attachment_frag.json",
        &to_json(&reflect("input_attachment.frag")),
    );
}

#[test]
fn rt_pipeline_json() {
    check("rt_pipeline.json", &to_json(&rt_pipeline()));
}

#[test]
fn rt_pipeline_text() {
    check("rt_pipeline.txt", &to_text(&rt_pipeline(), "rt pipeline"));
}

/// The fixtures' uniform and push-constant blocks as Rust, as included by tests/blocks.rs.
pub fn fixture_blocks() -> String {
    let compute = reflect("descriptors.comp");
    let frag = reflect("input_attachment.frag");
    let rt = rt_pipeline();
    let mut blocks: Vec<&Block> = Vec::new();
    for layout in [&compute, &frag, &rt] {
        blocks.extend(layout.uniform_blocks().map(|b| &b.block));
    }
    // The push blocks are both called `Push`: keep the compute one, the RT one's layout differs.
    blocks.extend(compute.push_constants.as_ref().map(|p| &p.block));
    rust_blocks(&blocks).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn fixture_blocks_rust() {
    check("../generated/blocks.rs", &fixture_blocks());
}

#[test]
fn every_descriptor_type_is_covered() {
    use shader_reflect::DescriptorKind::*;
    let mut kinds: Vec<_> = [
        reflect("descriptors.comp"),
        reflect("input_attachment.frag"),
        rt_pipeline(),
    ]
    .iter()
    .flat_map(|l| l.bindings.iter().map(|b| b.kind.name()).collect::<Vec<_>>())
    .collect();
    kinds.sort();
    kinds.dedup();
    let mut all: Vec<_> = [
        UniformBuffer,
        StorageBuffer,
        StorageImage,
        SampledImage,
        CombinedImageSampler,
        Sampler,
        AccelerationStructure,
        UniformTexelBuffer,
        StorageTexelBuffer,
        InputAttachment,
    ]
    .iter()
    .map(|k| k.name())
    .collect();
    all.sort();
    assert_eq!(kinds, all);
}
