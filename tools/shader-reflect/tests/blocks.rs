//! The Rust structs `rust_blocks` generates for the golden fixtures (tests/generated/blocks.rs,
//! kept current by tests/golden.rs) compile — which runs their const assertions — and their
//! size_of and offset_of equal the reflected layout, member by member, nested structs included.

mod common;

#[allow(dead_code)]
mod generated {
    include!("generated/blocks.rs");
}

use std::mem::{offset_of, size_of};

use generated::*;
use shader_reflect::{merge, reflect_module, Block, Layout, Member};

fn reflect(name: &str) -> Layout {
    reflect_module(&common::compile_reflect_fixture(name), name).unwrap_or_else(|e| panic!("{e}"))
}

fn member<'a>(members: &'a [Member], name: &str) -> &'a Member {
    members
        .iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("no member {name}"))
}

/// Every reflected member of `members` is a field at the same offset, and nothing else is.
macro_rules! assert_fields {
    ($ty:ty, $members:expr, [$($field:ident),* $(,)?]) => {{
        let members: &[Member] = $members;
        let rust: Vec<(&str, usize)> = vec![$((stringify!($field), offset_of!($ty, $field))),*];
        let reflected: Vec<(&str, usize)> =
            members.iter().map(|m| (&*m.name, m.offset as usize)).collect();
        assert_eq!(rust, reflected, "{}", stringify!($ty));
    }};
}

fn params() -> Block {
    reflect("descriptors.comp").block(0, 0).unwrap().clone()
}

#[test]
fn std140_block_with_nested_structs_and_arrays() {
    let params = params();
    assert_eq!(size_of::<Params>(), params.size as usize);
    assert_fields!(
        Params,
        &params.members,
        [lights, weights, tilt, dims, count]
    );

    let lights = member(&params.members, "lights");
    assert_eq!(size_of::<Light>(), lights.array_stride as usize);
    assert_fields!(Light, &lights.members, [position, intensity, inner, basis]);

    let inner = member(&lights.members, "inner");
    assert_eq!(size_of::<Inner>(), inner.array_stride as usize);
    assert_fields!(Inner, &inner.members, [uv, weight]);

    // std140 strides a float array by 16: each element is padded.
    let weights = member(&params.members, "weights");
    assert_eq!(
        size_of::<ParamsWeightsElement>(),
        weights.array_stride as usize
    );
    // A mat3 is three vec4-padded columns.
    let basis = member(&lights.members, "basis");
    assert_eq!(size_of::<[[f32; 4]; 3]>(), basis.size as usize);
    assert_eq!(basis.matrix_stride, 16);
}

#[test]
fn std140_block_with_padding_between_members() {
    let layout = reflect("input_attachment.frag");
    let tonemap = layout.block(2, 1).unwrap();
    assert_eq!(size_of::<Tonemap>(), tonemap.size as usize);
    assert_fields!(Tonemap, &tonemap.members, [exposure, white]);
}

#[test]
fn push_constant_and_pipeline_blocks() {
    let compute = reflect("descriptors.comp");
    let push = &compute.push_constants.as_ref().unwrap().block;
    assert_eq!(size_of::<Push>(), push.size as usize);
    assert_fields!(Push, &push.members, [frame, exposure]);

    let files = ["rt.rgen", "rt.rmiss"];
    let layouts: Vec<Layout> = files.iter().map(|f| reflect(f)).collect();
    let modules: Vec<(&str, &Layout)> = files.iter().copied().zip(&layouts).collect();
    let rt = merge(&modules).unwrap();
    let camera = rt.block(0, 1).unwrap();
    assert_eq!(size_of::<Camera>(), camera.size as usize);
    assert_fields!(Camera, &camera.members, [world_from_camera, background]);
}

#[test]
fn structs_are_pod() {
    // Filling a struct and viewing its bytes is what host code does with them.
    let mut p = Params {
        count: 7,
        ..Default::default()
    };
    p.weights[1].value = 2.0;
    let bytes: &[u8] = bytemuck::bytes_of(&p);
    assert_eq!(&bytes[300..304], &7u32.to_le_bytes());
    assert_eq!(&bytes[208..212], &2.0f32.to_le_bytes());
}
