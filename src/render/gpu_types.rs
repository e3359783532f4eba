//! Rust mirrors of the structs shaders read. Uniform and push-constant blocks are checked against
//! the reflected SPIR-V layout in the tests below, so a shader edit cannot silently shift a field.

use bytemuck::{Pod, Zeroable};

/// `Vertex` in shaders_glsl/lib/scene.glsl. Positions come first: BLAS builds read them at stride 64.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuVertex {
    pub position_u: [f32; 4],
    pub normal_v: [f32; 4],
    pub tangent: [f32; 4],
    pub uv1: [f32; 4],
}

/// `GeometryData` in scene.glsl: one row per (instance, primitive).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuGeometry {
    pub first_index: u32,
    pub vertex_offset: u32,
    pub material: u32,
    pub light_offset: u32,
}

/// `TextureSlot` in scene.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuTextureSlot {
    /// Columns of the 2x2 part of KHR_texture_transform's matrix.
    pub transform: [f32; 4],
    /// xy: translation; z: bindless index (u32 bits, NO_TEXTURE = none); w: UV set (u32 bits).
    pub offset_index: [f32; 4],
}

pub const NO_TEXTURE: u32 = u32::MAX;

impl GpuTextureSlot {
    pub fn none() -> Self {
        Self {
            transform: [1.0, 0.0, 0.0, 1.0],
            offset_index: [0.0, 0.0, f32::from_bits(NO_TEXTURE), f32::from_bits(0)],
        }
    }
}

/// `MaterialData` in scene.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuMaterial {
    pub base_color: [f32; 4],
    pub emission_normal_scale: [f32; 4],
    pub metallic_roughness_specular_ior: [f32; 4],
    pub specular_color_alpha_cutoff: [f32; 4],
    /// x: alpha mode (0 opaque, 1 mask, 2 blend); y: double-sided.
    pub flags: [u32; 4],
    pub base_color_tex: GpuTextureSlot,
    pub metallic_roughness_tex: GpuTextureSlot,
    pub normal_tex: GpuTextureSlot,
    pub emissive_tex: GpuTextureSlot,
    pub specular_tex: GpuTextureSlot,
    pub specular_color_tex: GpuTextureSlot,
}

/// `LightData` in scene.glsl: an emissive triangle, a punctual light or the environment.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuLight {
    pub p0_area: [f32; 4],
    pub p1_pmf: [f32; 4],
    pub p2_alias_prob: [f32; 4],
    pub emission_alias: [f32; 4],
    /// x: LightKind; y: geometry row; z: primitive; w: range (f32 bits, 0 = infinite).
    pub info: [u32; 4],
}

/// `EnvTexel` in scene.glsl: the environment map's alias table, one entry per texel.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuEnvTexel {
    pub prob: f32,
    pub alias: u32,
    pub pmf: f32,
    pub pad: f32,
}

/// `FrameConstants` (set 0, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct FrameConstants {
    pub light_count: u32,
    pub geometry_count: u32,
    /// 0: none, 1: uniform, 2: equirectangular map.
    pub env_kind: u32,
    /// Index of the environment in the light table, or u32::MAX.
    pub env_light: u32,
    /// rgb: uniform radiance (or the map's scale); w: rotation about +Y in radians.
    pub env_radiance_rotation: [f32; 4],
    pub env_width: u32,
    pub env_height: u32,
    pub frame_pad0: u32,
    pub frame_pad1: u32,
}

/// `CameraConstants` (set 1, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct CameraConstants {
    pub world_from_camera: [f32; 16],
    /// Perspective: tan(yfov / 2); orthographic: ymag (half the view height in metres).
    pub tan_half_fov_y: f32,
    pub aspect: f32,
    pub width: u32,
    pub height: u32,
    /// 0: perspective, 1: orthographic.
    pub projection: u32,
    /// Ray-cone spread: the angle one pixel subtends (perspective) or 0 (orthographic).
    pub pixel_spread: f32,
    /// Ray-cone width at the camera: 0 (perspective) or one pixel's size (orthographic).
    pub pixel_width: f32,
    pub camera_pad: u32,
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
    /// VNDF_HEITZ (0) or VNDF_CAPS (1).
    pub vndf_variant: u32,
}

/// `PostParams` (set 1, binding 0 of post/accumulate.comp and post/tonemap.comp).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct PostParams {
    pub width: u32,
    pub height: u32,
    /// Linear scale before tonemapping (1 = none).
    pub exposure: f32,
    pub post_pad: u32,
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
                ("geometry_count", offset_of!(FrameConstants, geometry_count)),
                ("env_kind", offset_of!(FrameConstants, env_kind)),
                ("env_light", offset_of!(FrameConstants, env_light)),
                (
                    "env_radiance_rotation",
                    offset_of!(FrameConstants, env_radiance_rotation),
                ),
                ("env_width", offset_of!(FrameConstants, env_width)),
                ("env_height", offset_of!(FrameConstants, env_height)),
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
                ("projection", offset_of!(CameraConstants, projection)),
                ("pixel_spread", offset_of!(CameraConstants, pixel_spread)),
                ("pixel_width", offset_of!(CameraConstants, pixel_width)),
                ("camera_pad", offset_of!(CameraConstants, camera_pad)),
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
                ("vndf_variant", offset_of!(PathTraceParams, vndf_variant)),
            ],
        );
    }

    #[test]
    fn post_params_match_both_post_shaders() {
        use crate::shaders::{POST_ACCUMULATE_COMP, POST_TONEMAP_COMP};
        for shader in [&POST_ACCUMULATE_COMP, &POST_TONEMAP_COMP] {
            let block = &shader
                .layout
                .uniform_blocks
                .iter()
                .find(|b| b.set == 1 && b.binding == 0)
                .expect("PostParams at set 1 binding 0")
                .block;
            assert_block(
                block,
                size_of::<PostParams>(),
                &[
                    ("width", offset_of!(PostParams, width)),
                    ("height", offset_of!(PostParams, height)),
                    ("exposure", offset_of!(PostParams, exposure)),
                    ("post_pad", offset_of!(PostParams, post_pad)),
                ],
            );
        }
    }

    #[test]
    fn storage_structs_have_std430_sizes() {
        // vec4-only structs: std430 size is the sum of members, no padding.
        assert_eq!(size_of::<GpuVertex>(), 64);
        assert_eq!(size_of::<GpuGeometry>(), 16);
        assert_eq!(size_of::<GpuTextureSlot>(), 32);
        assert_eq!(size_of::<GpuMaterial>(), 80 + 6 * 32);
        assert_eq!(size_of::<GpuLight>(), 80);
        assert_eq!(size_of::<GpuEnvTexel>(), 16);
        assert_eq!(size_of::<PathTraceStats>(), 12);
    }
}
