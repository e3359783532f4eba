//! Rust mirrors of the structs shaders read. Uniform and push-constant blocks are checked against
//! the reflected SPIR-V layout in the tests below, so a shader edit cannot silently shift a field.

use bytemuck::{Pod, Zeroable};

/// `Vertex` in shaders_glsl/lib/scene.glsl. Positions come first: BLAS builds read them at stride 32.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuVertex {
    pub position_u: [f32; 4],
    pub normal_v: [f32; 4],
}

/// `InstanceData` in scene.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuInstance {
    pub first_index: u32,
    pub vertex_offset: u32,
    pub material: u32,
    pub light_offset: u32,
}

/// `MaterialData` in scene.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuMaterial {
    pub base_color: [f32; 4],
    pub emission: [f32; 4],
}

/// `LightTriangle` in scene.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuLight {
    pub p0_area: [f32; 4],
    pub p1_pmf: [f32; 4],
    pub p2_alias_prob: [f32; 4],
    pub emission_alias: [f32; 4],
}

/// `FrameConstants` (set 0, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct FrameConstants {
    pub light_count: u32,
    pub instance_count: u32,
    pub frame_pad0: u32,
    pub frame_pad1: u32,
}

/// `CameraConstants` (set 1, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct CameraConstants {
    pub world_from_camera: [f32; 16],
    pub tan_half_fov_y: f32,
    pub aspect: f32,
    pub width: u32,
    pub height: u32,
}

/// `PathTraceParams` push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PathTraceParams {
    pub sample_index: u32,
    pub samples_per_dispatch: u32,
    pub seed: u32,
    pub max_depth: u32,
    pub clamp_radiance: f32,
}

/// `PathTraceStats` (set 2, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PathTraceStats {
    pub rays_lo: u32,
    pub rays_hi: u32,
    pub invalid_samples: u32,
}

impl PathTraceStats {
    /// A fast GPU passes 2^32 rays within one submission: the count is two words with a carry.
    pub fn rays(&self) -> u64 {
        ((self.rays_hi as u64) << 32) | self.rays_lo as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders::PATHTRACE_TRACE_COMP;
    use shader_reflect::Block;
    use std::mem::{offset_of, size_of};

    fn assert_block(block: &Block, rust_size: usize, offsets: &[(&str, usize)]) {
        assert!(
            block.size as usize <= rust_size
                && rust_size <= (block.size as usize).next_multiple_of(16),
            "{}: reflected size {} vs Rust {rust_size}",
            block.name,
            block.size
        );
        assert_eq!(
            block.members.len(),
            offsets.len(),
            "{}: member count",
            block.name
        );
        for (name, offset) in offsets {
            let m = block
                .members
                .iter()
                .find(|m| m.name == *name)
                .unwrap_or_else(|| panic!("{}: no member {name}", block.name));
            assert_eq!(m.offset as usize, *offset, "{}.{name}", block.name);
        }
    }

    fn uniform(set: u32, binding: u32) -> &'static Block {
        &PATHTRACE_TRACE_COMP
            .layout
            .uniform_blocks
            .iter()
            .find(|b| b.set == set && b.binding == binding)
            .unwrap_or_else(|| panic!("no uniform block at set {set} binding {binding}"))
            .block
    }

    #[test]
    fn frame_constants_match_the_shader() {
        assert_block(
            uniform(0, 0),
            size_of::<FrameConstants>(),
            &[
                ("light_count", offset_of!(FrameConstants, light_count)),
                ("instance_count", offset_of!(FrameConstants, instance_count)),
                ("frame_pad0", offset_of!(FrameConstants, frame_pad0)),
                ("frame_pad1", offset_of!(FrameConstants, frame_pad1)),
            ],
        );
    }

    #[test]
    fn camera_constants_match_the_shader() {
        assert_block(
            uniform(1, 0),
            size_of::<CameraConstants>(),
            &[
                (
                    "world_from_camera",
                    offset_of!(CameraConstants, world_from_camera),
                ),
                (
                    "tan_half_fov_y",
                    offset_of!(CameraConstants, tan_half_fov_y),
                ),
                ("aspect", offset_of!(CameraConstants, aspect)),
                ("width", offset_of!(CameraConstants, width)),
                ("height", offset_of!(CameraConstants, height)),
            ],
        );
    }

    #[test]
    fn push_constants_match_the_shader() {
        let push = PATHTRACE_TRACE_COMP
            .layout
            .push_constants
            .as_ref()
            .expect("push constants");
        assert_eq!(push.size as usize, size_of::<PathTraceParams>());
        assert_block(
            &push.block,
            size_of::<PathTraceParams>(),
            &[
                ("sample_index", offset_of!(PathTraceParams, sample_index)),
                (
                    "samples_per_dispatch",
                    offset_of!(PathTraceParams, samples_per_dispatch),
                ),
                ("seed", offset_of!(PathTraceParams, seed)),
                ("max_depth", offset_of!(PathTraceParams, max_depth)),
                (
                    "clamp_radiance",
                    offset_of!(PathTraceParams, clamp_radiance),
                ),
            ],
        );
    }

    #[test]
    fn storage_structs_have_std430_sizes() {
        // vec4-only structs: std430 size is the sum of members, no padding.
        assert_eq!(size_of::<GpuVertex>(), 32);
        assert_eq!(size_of::<GpuInstance>(), 16);
        assert_eq!(size_of::<GpuMaterial>(), 32);
        assert_eq!(size_of::<GpuLight>(), 64);
        assert_eq!(size_of::<PathTraceStats>(), 12);
    }
}
