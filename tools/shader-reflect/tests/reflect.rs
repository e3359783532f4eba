//! reflect_module on single GLSL fixtures.

mod common;

use common::{compile, compile_at};
use shader_reflect::{reflect_module, stage, DescriptorKind, Layout, ReflectError};
use shaderc::SpirvVersion;

fn reflect(name: &str) -> Layout {
    reflect_module(&compile(name), name).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn compute_bindings() {
    let layout = reflect("trace.comp");
    assert_eq!(layout.stages, stage::COMPUTE);
    let summary: Vec<_> = layout
        .bindings
        .iter()
        .map(|b| (b.set, b.binding, &*b.name, b.kind, b.count, b.stages))
        .collect();
    use DescriptorKind::*;
    let c = stage::COMPUTE;
    assert_eq!(
        summary,
        [
            (0, 0, "tlas", AccelerationStructure, 1, c),
            (0, 1, "camera", UniformBuffer, 1, c),
            (0, 2, "counters", StorageBuffer, 1, c),
            (1, 0, "out_image", StorageImage, 1, c),
        ],
        "set 2's `never_used` is declared but unused, so it must not appear"
    );
    assert_eq!(layout.workgroup_size, [8, 8, 1]);
    assert_eq!(layout.set_count(), 2);
}

#[test]
fn std140_uniform_block_offsets() {
    let layout = reflect("trace.comp");
    let [ub] = &*layout.uniform_blocks else {
        panic!("expected one uniform block: {:?}", layout.uniform_blocks)
    };
    assert_eq!((ub.set, ub.binding, &*ub.block.name), (0, 1, "Camera"));
    let members: Vec<_> = ub
        .block
        .members
        .iter()
        .map(|m| (&*m.name, m.offset, m.size, &*m.ty))
        .collect();
    assert_eq!(
        members,
        [
            ("origin", 0, 12, "vec3"),
            ("exposure", 12, 4, "float"),
            ("view_inverse", 16, 64, "mat4"),
            ("jitter", 80, 8, "vec2"),
            ("frame", 88, 4, "uint"),
        ]
    );
    assert_eq!(ub.block.size, 92);
}

#[test]
fn std140_arrays_structs_and_mat3() {
    let layout = reflect("textured.frag");
    assert_eq!(layout.stages, stage::FRAGMENT);
    assert_eq!(layout.workgroup_size, [0, 0, 0]);
    let ub = &layout.uniform_blocks[0];
    let members: Vec<_> = ub
        .block
        .members
        .iter()
        .map(|m| (&*m.name, m.offset, m.size, &*m.ty))
        .collect();
    // std140: struct Light is 16 bytes, mat3 columns are padded to vec4.
    assert_eq!(
        members,
        [
            ("lights", 0, 64, "struct Light[4]"),
            ("basis", 64, 48, "mat3"),
            ("count", 112, 4, "uint"),
        ]
    );
    let albedo = layout.binding_by_name("albedo").expect("albedo");
    assert_eq!((albedo.set, albedo.binding), (1, 0));
    assert_eq!(albedo.kind, DescriptorKind::SampledImage);
    let linear = layout.binding(1, 1).expect("linear");
    assert_eq!(linear.kind, DescriptorKind::Sampler);
}

#[test]
fn push_constant_block() {
    let layout = reflect("trace.comp");
    let pc = layout.push_constants.expect("push constants");
    assert_eq!(pc.stages, stage::COMPUTE);
    assert_eq!(pc.size, 8);
    assert_eq!(pc.block.name, "Push");
    let members: Vec<_> = pc
        .block
        .members
        .iter()
        .map(|m| (&*m.name, m.offset))
        .collect();
    assert_eq!(members, [("sample_index", 0), ("t_max", 4)]);
}

#[test]
fn storage_buffers_at_every_spirv_version() {
    // 1.3 and older use Uniform + BufferBlock; 1.4 uses the StorageBuffer storage class and is the
    // first version whose entry point lists its resources.
    for version in [SpirvVersion::V1_0, SpirvVersion::V1_3, SpirvVersion::V1_4] {
        let layout = reflect_module(&compile_at("trace.comp", version), "trace.comp").unwrap();
        let counters = layout.binding(0, 2).expect("counters");
        assert_eq!(counters.kind, DescriptorKind::StorageBuffer, "{version:?}");
        assert_eq!(
            layout.bindings.len(),
            4,
            "{version:?}: {:?}",
            layout.bindings
        );
    }
}

#[test]
fn uses_spirq_alone_misses_are_found() {
    // spirq alone reports only `result` here (see src/uses.rs).
    let layout = reflect("indirect_use.comp");
    let found: Vec<_> = layout
        .bindings
        .iter()
        .map(|b| (b.binding, &*b.name, b.kind))
        .collect();
    assert_eq!(
        found,
        [
            (0, "histogram", DescriptorKind::StorageImage),
            (1, "Items", DescriptorKind::StorageBuffer),
            (2, "result", DescriptorKind::StorageBuffer),
            (0, "lut", DescriptorKind::CombinedImageSampler),
        ],
        "an unnamed block instance goes by its block name"
    );
}

#[test]
fn workgroup_size_from_specialization_defaults() {
    assert_eq!(reflect("spec_size.comp").workgroup_size, [16, 4, 1]);

    // glslang also writes the defaults into the LocalSize literals, so patch the default of
    // SpecId 0 to prove the WorkgroupSize built-in is what is read.
    let mut words = compile("spec_size.comp");
    let spec_id_0 = instructions(&words)
        .find(|&(op, at)| op == 71 && words[at + 2] == 1 && words[at + 3] == 0)
        .map(|(_, at)| words[at + 1])
        .expect("OpDecorate SpecId 0");
    let (_, at) = instructions(&words)
        .find(|&(op, at)| op == 50 && words[at + 2] == spec_id_0)
        .expect("OpSpecConstant for SpecId 0");
    words[at + 3] = 32;
    let layout = reflect_module(&words, "patched.comp").unwrap();
    assert_eq!(layout.workgroup_size, [32, 4, 1]);
}

/// (opcode, word index) of every instruction.
fn instructions(words: &[u32]) -> impl Iterator<Item = (u32, usize)> + '_ {
    let mut at = 5;
    std::iter::from_fn(move || {
        let word = *words.get(at)?;
        let here = at;
        at += (word >> 16).max(1) as usize;
        Some((word & 0xffff, here))
    })
}

#[test]
fn runtime_array_has_count_zero() {
    let layout = reflect("hit.rchit");
    let textures = layout.binding_by_name("textures").expect("textures");
    assert_eq!(textures.kind, DescriptorKind::CombinedImageSampler);
    assert_eq!(textures.count, 0);
    assert_eq!(
        layout.binding(0, 0),
        None,
        "the TLAS is declared but unused"
    );
}

#[test]
fn garbage_is_an_error_naming_the_file() {
    let err = reflect_module(&[1, 2, 3, 4, 5, 6], "junk.spv").unwrap_err();
    assert!(matches!(err, ReflectError::Malformed { .. }));
    assert!(err.to_string().starts_with("junk.spv: "), "{err}");
}

#[test]
fn no_entry_point_is_an_error() {
    let header_only = [0x0723_0203, 0x0001_0500, 0, 1, 0];
    let err = reflect_module(&header_only, "empty.spv").unwrap_err();
    assert!(
        matches!(err, ReflectError::EntryPointCount { count: 0, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("empty.spv"));
}
