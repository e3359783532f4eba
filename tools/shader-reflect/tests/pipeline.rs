//! merge and check_conventions over GLSL fixtures. Every merge conflict and convention violation
//! has its exact message asserted here: these messages are what a shader author reads when the
//! build fails, so a change to one is a change to review.

// The library's errors are large on purpose (flat named fields); see its lib.rs.
#![allow(clippy::result_large_err)]

mod common;

use common::compile;
use shader_reflect::{check_conventions, merge, reflect_module, stage, Layout, ReflectError};

fn reflect(name: &str) -> Layout {
    reflect_module(&compile(name), name).unwrap_or_else(|e| panic!("{e}"))
}

fn merge_files(files: &[&str]) -> Result<Layout, ReflectError> {
    let layouts: Vec<Layout> = files.iter().map(|f| reflect(f)).collect();
    let modules: Vec<(&str, &Layout)> = files.iter().copied().zip(&layouts).collect();
    merge(&modules)
}

fn ray_tracing_pipeline() -> Layout {
    merge_files(&["raygen.rgen", "miss.rmiss", "hit.rchit"]).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn ray_tracing_stage_visibility() {
    let layout = ray_tracing_pipeline();
    assert_eq!(
        layout.stages,
        stage::RAYGEN | stage::MISS | stage::CLOSEST_HIT
    );
    let visibility: Vec<_> = layout
        .bindings
        .iter()
        .map(|b| (b.set, b.binding, &*b.name, b.count, b.stages))
        .collect();
    assert_eq!(
        visibility,
        [
            // Declared by all three files, used only by raygen.
            (0, 0, "tlas", 1, stage::RAYGEN),
            (0, 1, "camera", 1, stage::RAYGEN),
            (1, 0, "accum", 1, stage::RAYGEN),
            (2, 0, "Vertices", 1, stage::CLOSEST_HIT),
            (2, 1, "Indices", 1, stage::CLOSEST_HIT),
            (2, 2, "textures", 0, stage::CLOSEST_HIT),
        ]
    );
    let pc = layout.push_constants.as_ref().expect("push constants");
    assert_eq!(pc.stages, stage::RAYGEN | stage::CLOSEST_HIT);
    // raygen declares only `frame`, closest-hit also `texture_index`.
    assert_eq!(pc.size, 8);
    let members: Vec<_> = pc
        .block
        .members
        .iter()
        .map(|m| (&*m.name, m.offset))
        .collect();
    assert_eq!(members, [("frame", 0), ("texture_index", 4)]);
    let ranges: Vec<_> = layout
        .push_constant_ranges
        .iter()
        .map(|r| (r.stages, r.offset, r.size))
        .collect();
    assert_eq!(
        ranges,
        [(stage::RAYGEN, 0, 4), (stage::CLOSEST_HIT, 0, 8)],
        "each stage's own range, in pipeline order"
    );
    assert_eq!(layout.uniform_blocks().count(), 1);
    assert_eq!(layout.workgroup_size, [0, 0, 0]);
    check_conventions(&layout, "rt pipeline").expect("follows the convention");
}

#[test]
fn merge_is_idempotent_and_keeps_workgroup_size() {
    let layout = reflect("trace.comp");
    let merged = merge(&[("trace.comp", &layout), ("again.comp", &layout)]).unwrap();
    assert_eq!(merged, layout);
}

// ---- merge conflicts ----

fn conflict(files: &[&str]) -> String {
    match merge_files(files) {
        Ok(_) => panic!("{files:?} merged"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn conflict_descriptor_type() {
    assert_eq!(
        conflict(&["conflict_a.comp", "conflict_b.comp"]),
        "set 0, binding 3 is `settings` (uniform_buffer) in conflict_a.comp (compute) but \
         `histogram` (storage_buffer) in conflict_b.comp (compute)"
    );
}

#[test]
fn conflict_array_size() {
    assert_eq!(
        conflict(&["array_4.frag", "array_8.frag"]),
        "set 1, binding 0 is `shadow_maps` (array of 4 combined_image_sampler) in array_4.frag \
         (fragment) but `cascades` (array of 8 combined_image_sampler) in array_8.frag (fragment)"
    );
}

#[test]
fn conflict_storage_image_format() {
    assert_eq!(
        conflict(&["format_rgba8.comp", "format_rgba32f.comp"]),
        "set 1, binding 0 is `target` (storage_image rgba8) in format_rgba8.comp (compute) but \
         `hdr_target` (storage_image rgba32f) in format_rgba32f.comp (compute)"
    );
}

#[test]
fn conflict_specialization_constant_type() {
    assert_eq!(
        conflict(&["spec_uint.rgen", "spec_float.rmiss"]),
        "specialization constant 0 is `MAX_BOUNCES` (uint = 4) in spec_uint.rgen but \
         `SKY_SCALE` (float = 1.5) in spec_float.rmiss"
    );
}

#[test]
fn conflict_workgroup_size() {
    assert_eq!(
        conflict(&["trace.comp", "wg64.comp"]),
        "workgroup size is [8, 8, 1] in trace.comp but [64, 1, 1] in wg64.comp"
    );
}

#[test]
fn conflict_storage_blocks_with_different_members() {
    // Both declare set 0, binding 0 as a runtime array, under different member names.
    assert_eq!(
        conflict(&["spec_size.comp", "gap.comp"]),
        "block at set 0, binding 0: `values` (bytes 0..+0) in spec_size.comp overlaps `a` \
         (bytes 0..+0) in gap.comp"
    );
}

#[test]
fn conflict_push_constant_offset() {
    let raygen = reflect("raygen.rgen");
    let mut other = raygen.clone();
    let pc = other.push_constants.as_mut().unwrap();
    pc.block.members.to_mut()[0].offset = 4;
    let err = merge(&[("raygen.rgen", &raygen), ("other.rmiss", &other)]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "push constants: member `frame` is at offset 0 as uint in raygen.rgen but at offset 4 \
         as uint in other.rmiss"
    );
}

#[test]
fn conflict_push_constant_members_overlap() {
    let raygen = reflect("raygen.rgen");
    let mut other = raygen.clone();
    let pc = other.push_constants.as_mut().unwrap();
    pc.block.members.to_mut()[0].name = "seed".into();
    let err = merge(&[("raygen.rgen", &raygen), ("other.rmiss", &other)]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "push constants: `frame` (bytes 0..+4) in raygen.rgen overlaps `seed` (bytes 0..+4) in \
         other.rmiss"
    );
}

#[test]
fn conflict_uniform_block_member() {
    let trace = reflect("trace.comp");
    let mut other = trace.clone();
    let camera = &mut other.blocks.to_mut()[0];
    assert_eq!(camera.block.name, "Camera");
    camera.block.members.to_mut()[1].ty = "int".into();
    let err = merge(&[("trace.comp", &trace), ("other.comp", &other)]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "block at set 0, binding 1: member `exposure` is at offset 12 as float in trace.comp but \
         at offset 12 as int in other.comp"
    );
}

// ---- convention violations ----

fn violation(name: &str) -> String {
    match check_conventions(&reflect(name), name) {
        Ok(()) => panic!("{name} follows the convention"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn convention_set_3() {
    assert_eq!(
        violation("set3.comp"),
        "set3.comp: `scratch` is bound at set 3, binding 1, but the binding convention only has \
         sets 0 (per frame), 1 (per view) and 2 (per pass)"
    );
}

#[test]
fn convention_binding_gap() {
    assert_eq!(
        violation("gap.comp"),
        "gap.comp: `histogram` is declared at set 0, binding 2, but binding 1 of set 0 is not \
         declared: the convention numbers each set's bindings 0, 1, 2, ... without gaps"
    );
}

#[test]
fn convention_push_constants_over_128_bytes() {
    assert_eq!(reflect("big_push.comp").push_constants.unwrap().size, 144);
    assert_eq!(
        violation("big_push.comp"),
        "big_push.comp: the push-constant block is 144 bytes, over the 128 bytes every Vulkan \
         device guarantees"
    );
}

#[test]
fn convention_runtime_array_must_be_last_binding() {
    assert_eq!(
        violation("bindless_not_last.comp"),
        "bindless_not_last.comp: runtime-sized array `textures` at set 2, binding 0 must be the \
         last binding of its set (binding 2 is higher) for a variable descriptor count"
    );
}

#[test]
fn convention_violation_in_a_pipeline_names_the_declaring_file() {
    let layout = merge_files(&["trace.comp", "gap.comp"]);
    // Different workgroup sizes: merge gap.comp with itself under another name instead.
    assert!(layout.is_err());
    let gap = reflect("gap.comp");
    let merged = merge(&[("gap.comp", &gap), ("copy.comp", &gap)]).unwrap();
    let err = check_conventions(&merged, "the pipeline").unwrap_err();
    assert!(
        err.to_string().starts_with("gap.comp: `histogram`"),
        "{err}"
    );
}
