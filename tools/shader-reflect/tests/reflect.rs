//! reflect_module on single GLSL fixtures.

mod common;

use common::{compile, compile_at};
use shader_reflect::{reflect_module, stage, Access, DescriptorKind, Layout, ReflectError};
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
    let uniforms: Vec<_> = layout.uniform_blocks().collect();
    let [ub] = uniforms.as_slice() else {
        panic!("expected one uniform block: {uniforms:?}")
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
    let ub = layout.uniform_blocks().next().expect("a uniform block");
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

// ---- std140 / std430 checks on patched SPIR-V (glslang never writes a bad layout) ----

const OP_NAME: u32 = 5;
const OP_DECORATE: u32 = 71;
const OP_MEMBER_DECORATE: u32 = 72;
const DECORATION_ARRAY_STRIDE: u32 = 6;
const DECORATION_MATRIX_STRIDE: u32 = 7;
const DECORATION_OFFSET: u32 = 35;

/// The id `OpName` gives `name` and that has explicit member offsets (glslang also names the
/// undecorated copy of a block's struct that function-local variables use).
fn id_named(words: &[u32], name: &str) -> u32 {
    let mut encoded: Vec<u32> = name
        .as_bytes()
        .chunks(4)
        .map(|c| {
            let mut b = [0u8; 4];
            b[..c.len()].copy_from_slice(c);
            u32::from_le_bytes(b)
        })
        .collect();
    if name.len().is_multiple_of(4) {
        encoded.push(0);
    }
    let named: Vec<u32> = instructions(words)
        .filter(|&(op, at)| {
            op == OP_NAME && words.get(at + 2..at + 2 + encoded.len()) == Some(&encoded[..])
        })
        .map(|(_, at)| words[at + 1])
        .collect();
    named
        .into_iter()
        .find(|&id| {
            instructions(words).any(|(op, at)| {
                op == OP_MEMBER_DECORATE
                    && words[at + 1] == id
                    && words[at + 3] == DECORATION_OFFSET
            })
        })
        .unwrap_or_else(|| panic!("no OpName {name} with member offsets"))
}

/// Sets member `member`'s `decoration` of struct `id` to `value`.
fn patch_member(words: &mut [u32], id: u32, member: u32, decoration: u32, value: u32) {
    let (_, at) = instructions(words)
        .find(|&(op, at)| {
            op == OP_MEMBER_DECORATE
                && words[at + 1] == id
                && words[at + 2] == member
                && words[at + 3] == decoration
        })
        .expect("OpMemberDecorate");
    words[at + 4] = value;
}

fn layout_error(words: &[u32]) -> String {
    reflect_module(words, "patched.comp")
        .expect_err("the patched layout breaks its rules")
        .to_string()
}

#[test]
fn std140_offset_not_aligned() {
    let mut words = compile("trace.comp");
    let camera = id_named(&words, "Camera");
    patch_member(&mut words, camera, 2, DECORATION_OFFSET, 20);
    assert_eq!(
        layout_error(&words),
        "patched.comp: set 0, binding 1 (`camera`): member `view_inverse` of block `Camera` is at \
         offset 20, not a multiple of its alignment 16 (std140 rules)"
    );
}

#[test]
fn std140_member_inside_the_previous_one() {
    let mut words = compile("trace.comp");
    let camera = id_named(&words, "Camera");
    patch_member(&mut words, camera, 1, DECORATION_OFFSET, 8);
    assert_eq!(
        layout_error(&words),
        "patched.comp: set 0, binding 1 (`camera`): member `exposure` of block `Camera` is at \
         offset 8, inside `origin`, which ends at 12 (std140 rules)"
    );
}

#[test]
fn std140_matrix_stride() {
    let mut words = compile("trace.comp");
    let camera = id_named(&words, "Camera");
    patch_member(&mut words, camera, 2, DECORATION_MATRIX_STRIDE, 12);
    assert_eq!(
        layout_error(&words),
        "patched.comp: set 0, binding 1 (`camera`): member `view_inverse` of block `Camera` has \
         matrix stride 12; the rules give 16 (std140 rules)"
    );
}

#[test]
fn std140_array_stride() {
    // textured.frag's `Light lights[4]`: std140 strides it by 16, the struct's rounded size.
    let mut words = compile("textured.frag");
    let (_, at) = instructions(&words)
        .find(|&(op, at)| {
            op == OP_DECORATE && words[at + 2] == DECORATION_ARRAY_STRIDE && words[at + 3] == 16
        })
        .expect("OpDecorate ArrayStride 16");
    words[at + 3] = 20;
    assert_eq!(
        reflect_module(&words, "patched.frag")
            .unwrap_err()
            .to_string(),
        "patched.frag: set 0, binding 1 (`lighting`): member `lights` of block `Lights` has \
         array stride 20; the rules give 16 (std140 rules)"
    );
}

#[test]
fn std430_nested_member_not_aligned() {
    // hit.rchit's `Vertex vertices[]`, member `normal` (vec3, std430 alignment 16) moved to 20.
    let mut words = compile("hit.rchit");
    let vertex = id_named(&words, "Vertex");
    patch_member(&mut words, vertex, 2, DECORATION_OFFSET, 20);
    assert_eq!(
        reflect_module(&words, "patched.rchit")
            .unwrap_err()
            .to_string(),
        "patched.rchit: set 2, binding 0 (`Vertices`): member `vertices.normal` of block \
         `Vertices` is at offset 20, not a multiple of its alignment 16 (std430 rules)"
    );
}

#[test]
fn std430_push_constant_not_aligned() {
    let mut words = compile("trace.comp");
    let push = id_named(&words, "Push");
    patch_member(&mut words, push, 1, DECORATION_OFFSET, 6);
    assert_eq!(
        layout_error(&words),
        "patched.comp: push constants: member `t_max` of block `Push` is at offset 6, not a \
         multiple of its alignment 4 (std430 rules)"
    );
}

// ---- what else reflection reports ----

#[test]
fn storage_access_and_formats() {
    let layout = reflect("trace.comp");
    let out = layout.binding(1, 0).unwrap();
    assert_eq!((out.access, &*out.format), (Access::WriteOnly, "rgba32f"));
    let counters = layout.binding(0, 2).unwrap();
    assert_eq!(
        (counters.access, &*counters.format),
        (Access::ReadWrite, "")
    );
    let camera = layout.binding(0, 1).unwrap();
    assert_eq!(camera.access, Access::None);
}

#[test]
fn workgroup_size_spec_ids() {
    let layout = reflect("spec_size.comp");
    assert_eq!(layout.workgroup_spec_ids, [Some(0), Some(1), None]);
    let ids: Vec<_> = layout
        .spec_constants
        .iter()
        .map(|s| (s.id, &*s.ty))
        .collect();
    assert_eq!(ids, [(0, "uint"), (1, "uint")]);
    assert_eq!(reflect("trace.comp").workgroup_spec_ids, [None; 3]);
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
