//! merge and check_conventions over GLSL fixtures.

mod common;

use common::compile;
use shader_reflect::{check_conventions, merge, reflect_module, stage, Layout, ReflectError};

fn reflect(name: &str) -> Layout {
    reflect_module(&compile(name), name).unwrap_or_else(|e| panic!("{e}"))
}

fn ray_tracing_pipeline() -> Layout {
    let files = ["raygen.rgen", "miss.rmiss", "hit.rchit"];
    let layouts: Vec<Layout> = files.iter().map(|f| reflect(f)).collect();
    let modules: Vec<(&str, &Layout)> = files.iter().copied().zip(&layouts).collect();
    merge(&modules).unwrap_or_else(|e| panic!("{e}"))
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
    assert_eq!(layout.uniform_blocks.len(), 1);
    assert_eq!(layout.workgroup_size, [0, 0, 0]);
    check_conventions(&layout, "rt pipeline").expect("follows the convention");
}

#[test]
fn merge_is_idempotent_and_keeps_workgroup_size() {
    let layout = reflect("trace.comp");
    let merged = merge(&[("trace.comp", &layout), ("again.comp", &layout)]).unwrap();
    assert_eq!(merged, layout);
}

#[test]
fn conflicting_binding_names_both_files() {
    let a = reflect("conflict_a.comp");
    let b = reflect("conflict_b.comp");
    let err = merge(&[("conflict_a.comp", &a), ("conflict_b.comp", &b)]).unwrap_err();
    assert!(
        matches!(
            err,
            ReflectError::BindingConflict {
                set: 0,
                binding: 3,
                ..
            }
        ),
        "{err:?}"
    );
    let message = err.to_string();
    for needle in [
        "conflict_a.comp",
        "conflict_b.comp",
        "set 0, binding 3",
        "`settings`",
        "`histogram`",
        "UniformBuffer",
        "StorageBuffer",
    ] {
        assert!(
            message.contains(needle),
            "{needle:?} missing from: {message}"
        );
    }
}

#[test]
fn conflicting_push_constant_offsets_are_an_error() {
    let raygen = reflect("raygen.rgen");
    let mut other = raygen.clone();
    let pc = other.push_constants.as_mut().unwrap();
    pc.block.members.to_mut()[0].offset = 4;
    let err = merge(&[("raygen.rgen", &raygen), ("other.rmiss", &other)]).unwrap_err();
    let message = err.to_string();
    assert!(
        matches!(err, ReflectError::MemberConflict { .. }),
        "{err:?}"
    );
    assert!(
        message.contains("raygen.rgen") && message.contains("other.rmiss"),
        "{message}"
    );
    assert!(message.contains("`frame`"), "{message}");
}

#[test]
fn set_3_breaks_the_convention() {
    let layout = reflect("set3.comp");
    let err = check_conventions(&layout, "set3.comp").unwrap_err();
    assert!(
        matches!(
            err,
            ReflectError::SetOutOfRange {
                set: 3,
                binding: 1,
                ..
            }
        ),
        "{err:?}"
    );
    let message = err.to_string();
    for needle in ["set3.comp", "set 3", "binding 1", "`scratch`"] {
        assert!(
            message.contains(needle),
            "{needle:?} missing from: {message}"
        );
    }
}

#[test]
fn push_constants_over_128_bytes() {
    let layout = reflect("big_push.comp");
    assert_eq!(layout.push_constants.as_ref().unwrap().size, 144);
    let err = check_conventions(&layout, "big_push.comp").unwrap_err();
    assert!(
        matches!(
            err,
            ReflectError::PushConstantsTooLarge {
                size: 144,
                limit: 128,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("big_push.comp"), "{err}");
}

#[test]
fn runtime_array_must_be_last_binding() {
    let layout = reflect("bindless_not_last.comp");
    let err = check_conventions(&layout, "bindless_not_last.comp").unwrap_err();
    assert!(
        matches!(
            err,
            ReflectError::RuntimeArrayNotLast {
                set: 2,
                binding: 0,
                last: 2,
                ..
            }
        ),
        "{err:?}"
    );
    let message = err.to_string();
    assert!(message.contains("bindless_not_last.comp") && message.contains("`textures`"));
}
