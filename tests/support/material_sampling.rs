//! The push constants and modes of shaders_glsl/tests/material_sampling_body.glsl (the glass and
//! clearcoat, sheen and anisotropy tests' shader).
#![allow(dead_code)]

pub const MODE_SAMPLE: u32 = 0;
pub const MODE_PAIRS: u32 = 1;
pub const MODE_FURNACE: u32 = 2;
pub const MODE_LOBES: u32 = 3;
pub const MODE_SHEEN: u32 = 4;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Params {
    pub wo_roughness: [f32; 4],
    pub base_metallic: [f32; 4],
    pub ior_eta_transmission_specular: [f32; 4],
    /// Clearcoat factor, its roughness, the coat normal's tilt (radians about y).
    pub coat: [f32; 4],
    /// Sheen colour and roughness.
    pub sheen: [f32; 4],
    /// Anisotropy strength (along local x); yzw unused.
    pub anisotropy: [f32; 4],
    pub mode: u32,
    /// VNDF_HEITZ (0) or VNDF_CAPS (1).
    pub variant: u32,
    pub thin: u32,
    pub seed: u32,
}
