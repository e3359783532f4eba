//! Rust mirrors of the structs shaders read. Uniform and push-constant blocks are generated from
//! reflection (`crate::shaders::blocks`); the storage-buffer element structs are written by hand
//! and checked member by member against the reflected storage blocks in the tests below, so a
//! shader edit cannot silently shift a field.

use bytemuck::{Pod, Zeroable};

/// `Vertex` in shaders_glsl/lib/scene.glsl. Positions come first: BLAS builds read them at stride 64.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuVertex {
    pub position_u: [f32; 4],
    pub normal_v: [f32; 4],
    pub tangent: [f32; 4],
    /// Texture set 1 in xy; COLOR_0 in zw as two packUnorm2x16 words (u32 bits).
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
    /// x: KHR_materials_transmission's factor; yzw: the volume's absorption per metre.
    pub transmission_sigma_a: [f32; 4],
    /// KHR_materials_clearcoat: x factor, y roughness, z normal-map scale; w unused.
    pub clearcoat: [f32; 4],
    /// KHR_materials_sheen: rgb colour (linear), w roughness.
    pub sheen: [f32; 4],
    /// KHR_materials_anisotropy: x strength, y cos and z sin of the rotation; w unused.
    pub anisotropy: [f32; 4],
    /// KHR_materials_iridescence: x factor, y the film's IOR, z and w the thickness's minimum
    /// and maximum (nm).
    pub iridescence: [f32; 4],
    /// KHR_materials_diffuse_transmission: rgb colour (linear), w factor.
    pub diffuse_transmission: [f32; 4],
    /// KHR_materials_dispersion: x 20 / the Abbe number (0: none); yzw unused.
    pub dispersion: [f32; 4],
    /// x: alpha mode (0 opaque, 1 mask, 2 blend); y: 1 when the mesh encloses a volume
    /// (KHR_materials_volume), 0 thin-walled; z, w unused.
    pub flags: [u32; 4],
    pub base_color_tex: GpuTextureSlot,
    pub metallic_roughness_tex: GpuTextureSlot,
    pub normal_tex: GpuTextureSlot,
    pub emissive_tex: GpuTextureSlot,
    pub specular_tex: GpuTextureSlot,
    pub specular_color_tex: GpuTextureSlot,
    pub transmission_tex: GpuTextureSlot,
    pub clearcoat_tex: GpuTextureSlot,
    pub clearcoat_roughness_tex: GpuTextureSlot,
    pub clearcoat_normal_tex: GpuTextureSlot,
    pub sheen_color_tex: GpuTextureSlot,
    pub sheen_roughness_tex: GpuTextureSlot,
    pub anisotropy_tex: GpuTextureSlot,
    pub iridescence_tex: GpuTextureSlot,
    pub iridescence_thickness_tex: GpuTextureSlot,
    pub diffuse_transmission_tex: GpuTextureSlot,
    pub diffuse_transmission_color_tex: GpuTextureSlot,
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
    /// xy: the light's trail in the light BVH (`LightBvh::trails`), low word first.
    pub tree: [u32; 4],
}

/// `LightNode` in scene_types.glsl: a node of the light BVH (`scene::lights::bvh::LightNode`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuLightNode {
    pub centre_phi: [f32; 4],
    pub half_cos_o: [f32; 4],
    pub w_cos_e: [f32; 4],
    /// x: the first child, or `bvh::LEAF | light`; y: sin of the spread; z: the half-diagonal
    /// (f32 bits); w: 1 where the children are chosen by power (`LightNode::by_power`).
    pub child: [u32; 4],
}

impl From<&crate::scene::lights::bvh::LightNode> for GpuLightNode {
    fn from(n: &crate::scene::lights::bvh::LightNode) -> GpuLightNode {
        let b = &n.bounds;
        let (c, h) = (0.5 * (b.lo + b.hi), 0.5 * (b.hi - b.lo));
        let sin_o = (1.0 - b.cos_o * b.cos_o).max(0.0).sqrt();
        GpuLightNode {
            centre_phi: [c.x, c.y, c.z, b.phi],
            half_cos_o: [h.x, h.y, h.z, b.cos_o],
            w_cos_e: [b.w.x, b.w.y, b.w.z, b.cos_e],
            child: [
                n.child,
                sin_o.to_bits(),
                h.length().to_bits(),
                u32::from(n.by_power),
            ],
        }
    }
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

// Uniform and push-constant blocks are generated from the reflected SPIR-V by build.rs, with
// const assertions of every offset: FrameConstants (set 0, binding 0), CameraConstants (set 1,
// binding 0), the PathTraceParams push constants and PostParams (set 1, binding 0 of the post
// passes).
pub use crate::shaders::blocks::{
    AdaptiveParams, CameraConstants, FrameConstants, PathTraceParams, PostParams,
};

/// `PathTraceStats` (set 2, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PathTraceStats {
    pub rays_lo: u32,
    pub rays_hi: u32,
    pub invalid_samples: u32,
    /// Pixels that traced, with adaptive sampling (0 once every pixel has converged).
    pub active_pixels: u32,
}

impl PathTraceStats {
    /// A fast GPU passes 2^32 rays within one submission: the count is two words with a carry.
    pub fn rays(&self) -> u64 {
        ((self.rays_hi as u64) << 32) | self.rays_lo as u64
    }
}

/// `RawRayStats` (set 2, binding 0 of pathtrace/raw_rays.*): the bare replay's counters.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct RawRayStats {
    pub rays_lo: u32,
    pub rays_hi: u32,
    pub hits: u32,
}

impl RawRayStats {
    pub fn rays(&self) -> u64 {
        ((self.rays_hi as u64) << 32) | self.rays_lo as u64
    }
}

/// One logged ray (lib/ray_log.glsl's `LoggedRay`): origin and t_max, direction and kind.
pub const LOGGED_RAY_SIZE: u64 = 32;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders::PATHTRACE_TRACE_COMP;
    use shader_reflect::{Block, Member};
    use std::mem::{offset_of, size_of};

    fn block(set: u32, binding: u32) -> &'static Block {
        PATHTRACE_TRACE_COMP
            .layout
            .block(set, binding)
            .unwrap_or_else(|| panic!("no block at set {set} binding {binding}"))
    }

    /// The members of the element struct of a storage block's runtime array (`Vertex vertices[]`).
    fn element(set: u32, binding: u32) -> (&'static Member, &'static [Member]) {
        let b = block(set, binding);
        let [array] = &*b.members else {
            panic!("{}: expected one runtime-array member", b.name)
        };
        (array, &array.members)
    }

    /// Every reflected member exists in Rust at the same offset, and the Rust struct is exactly
    /// as big as the shader's element (its array stride), so no member can move unnoticed.
    fn assert_struct(members: &[Member], stride: usize, rust_size: usize, rust: &[(&str, usize)]) {
        assert_eq!(rust_size, stride, "size vs array stride");
        let reflected: Vec<(&str, usize)> = members
            .iter()
            .map(|m| (&*m.name, m.offset as usize))
            .collect();
        assert_eq!(reflected, rust);
    }

    #[test]
    fn generated_blocks_match_the_reflected_sizes() {
        assert_eq!(size_of::<FrameConstants>(), block(0, 0).size as usize);
        assert_eq!(size_of::<CameraConstants>(), block(1, 0).size as usize);
        let push = PATHTRACE_TRACE_COMP.layout.push_constants.as_ref().unwrap();
        assert_eq!(size_of::<PathTraceParams>(), push.size as usize);
        assert_eq!(offset_of!(CameraConstants, tan_half_fov_y), 64);
    }

    #[test]
    fn vertex_matches_the_shader() {
        let (array, members) = element(0, 2);
        assert_struct(
            members,
            array.array_stride as usize,
            size_of::<GpuVertex>(),
            &[
                ("position_u", offset_of!(GpuVertex, position_u)),
                ("normal_v", offset_of!(GpuVertex, normal_v)),
                ("tangent", offset_of!(GpuVertex, tangent)),
                ("uv1", offset_of!(GpuVertex, uv1)),
            ],
        );
    }

    #[test]
    fn geometry_matches_the_shader() {
        let (array, members) = element(0, 4);
        assert_struct(
            members,
            array.array_stride as usize,
            size_of::<GpuGeometry>(),
            &[
                ("first_index", offset_of!(GpuGeometry, first_index)),
                ("vertex_offset", offset_of!(GpuGeometry, vertex_offset)),
                ("material", offset_of!(GpuGeometry, material)),
                ("light_offset", offset_of!(GpuGeometry, light_offset)),
            ],
        );
    }

    #[test]
    fn material_matches_the_shader() {
        let (array, members) = element(0, 5);
        assert_struct(
            members,
            array.array_stride as usize,
            size_of::<GpuMaterial>(),
            &[
                ("base_color", offset_of!(GpuMaterial, base_color)),
                (
                    "emission_normal_scale",
                    offset_of!(GpuMaterial, emission_normal_scale),
                ),
                (
                    "metallic_roughness_specular_ior",
                    offset_of!(GpuMaterial, metallic_roughness_specular_ior),
                ),
                (
                    "specular_color_alpha_cutoff",
                    offset_of!(GpuMaterial, specular_color_alpha_cutoff),
                ),
                (
                    "transmission_sigma_a",
                    offset_of!(GpuMaterial, transmission_sigma_a),
                ),
                ("clearcoat", offset_of!(GpuMaterial, clearcoat)),
                ("sheen", offset_of!(GpuMaterial, sheen)),
                ("anisotropy", offset_of!(GpuMaterial, anisotropy)),
                ("iridescence", offset_of!(GpuMaterial, iridescence)),
                (
                    "diffuse_transmission",
                    offset_of!(GpuMaterial, diffuse_transmission),
                ),
                ("dispersion", offset_of!(GpuMaterial, dispersion)),
                ("flags", offset_of!(GpuMaterial, flags)),
                ("base_color_tex", offset_of!(GpuMaterial, base_color_tex)),
                (
                    "metallic_roughness_tex",
                    offset_of!(GpuMaterial, metallic_roughness_tex),
                ),
                ("normal_tex", offset_of!(GpuMaterial, normal_tex)),
                ("emissive_tex", offset_of!(GpuMaterial, emissive_tex)),
                ("specular_tex", offset_of!(GpuMaterial, specular_tex)),
                (
                    "specular_color_tex",
                    offset_of!(GpuMaterial, specular_color_tex),
                ),
                (
                    "transmission_tex",
                    offset_of!(GpuMaterial, transmission_tex),
                ),
                ("clearcoat_tex", offset_of!(GpuMaterial, clearcoat_tex)),
                (
                    "clearcoat_roughness_tex",
                    offset_of!(GpuMaterial, clearcoat_roughness_tex),
                ),
                (
                    "clearcoat_normal_tex",
                    offset_of!(GpuMaterial, clearcoat_normal_tex),
                ),
                ("sheen_color_tex", offset_of!(GpuMaterial, sheen_color_tex)),
                (
                    "sheen_roughness_tex",
                    offset_of!(GpuMaterial, sheen_roughness_tex),
                ),
                ("anisotropy_tex", offset_of!(GpuMaterial, anisotropy_tex)),
                ("iridescence_tex", offset_of!(GpuMaterial, iridescence_tex)),
                (
                    "iridescence_thickness_tex",
                    offset_of!(GpuMaterial, iridescence_thickness_tex),
                ),
                (
                    "diffuse_transmission_tex",
                    offset_of!(GpuMaterial, diffuse_transmission_tex),
                ),
                (
                    "diffuse_transmission_color_tex",
                    offset_of!(GpuMaterial, diffuse_transmission_color_tex),
                ),
            ],
        );
        let slot = &members[12];
        assert_eq!(slot.ty, "struct TextureSlot");
        let slot_members: Vec<_> = slot.members.iter().map(|m| (&*m.name, m.offset)).collect();
        assert_eq!(
            slot_members,
            [
                ("transform", offset_of!(GpuTextureSlot, transform) as u32),
                (
                    "offset_index",
                    offset_of!(GpuTextureSlot, offset_index) as u32
                ),
            ]
        );
        assert_eq!(slot.size as usize, size_of::<GpuTextureSlot>());
    }

    #[test]
    fn light_matches_the_shader() {
        let (array, members) = element(0, 6);
        assert_struct(
            members,
            array.array_stride as usize,
            size_of::<GpuLight>(),
            &[
                ("p0_area", offset_of!(GpuLight, p0_area)),
                ("p1_pmf", offset_of!(GpuLight, p1_pmf)),
                ("p2_alias_prob", offset_of!(GpuLight, p2_alias_prob)),
                ("emission_alias", offset_of!(GpuLight, emission_alias)),
                ("info", offset_of!(GpuLight, info)),
                ("tree", offset_of!(GpuLight, tree)),
            ],
        );
    }

    #[test]
    fn light_node_matches_the_shader() {
        let (array, members) = element(0, 9);
        assert_struct(
            members,
            array.array_stride as usize,
            size_of::<GpuLightNode>(),
            &[
                ("centre_phi", offset_of!(GpuLightNode, centre_phi)),
                ("half_cos_o", offset_of!(GpuLightNode, half_cos_o)),
                ("w_cos_e", offset_of!(GpuLightNode, w_cos_e)),
                ("child", offset_of!(GpuLightNode, child)),
            ],
        );
    }

    #[test]
    fn env_texel_matches_the_shader() {
        let (array, members) = element(0, 8);
        assert_struct(
            members,
            array.array_stride as usize,
            size_of::<GpuEnvTexel>(),
            &[
                ("prob", offset_of!(GpuEnvTexel, prob)),
                ("alias", offset_of!(GpuEnvTexel, alias)),
                ("pmf", offset_of!(GpuEnvTexel, pmf)),
                ("pad", offset_of!(GpuEnvTexel, pad)),
            ],
        );
    }

    #[test]
    fn path_trace_stats_match_the_shader() {
        let b = block(2, 0);
        let reflected: Vec<_> = b
            .members
            .iter()
            .map(|m| (&*m.name, m.offset as usize))
            .collect();
        assert_eq!(
            reflected,
            [
                ("rays_lo", offset_of!(PathTraceStats, rays_lo)),
                ("rays_hi", offset_of!(PathTraceStats, rays_hi)),
                (
                    "invalid_samples",
                    offset_of!(PathTraceStats, invalid_samples)
                ),
                ("active_pixels", offset_of!(PathTraceStats, active_pixels)),
            ]
        );
        assert_eq!(b.size as usize, size_of::<PathTraceStats>());
    }

    #[test]
    fn raw_ray_stats_and_the_ray_log_match_the_shader() {
        let layout = &crate::shaders::PATHTRACE_RAW_RAYS_COMP.layout;
        let b = layout.block(2, 0).expect("set 2 binding 0");
        let reflected: Vec<_> = b
            .members
            .iter()
            .map(|m| (&*m.name, m.offset as usize))
            .collect();
        assert_eq!(
            reflected,
            [
                ("rays_lo", offset_of!(RawRayStats, rays_lo)),
                ("rays_hi", offset_of!(RawRayStats, rays_hi)),
                ("hits", offset_of!(RawRayStats, hits)),
            ]
        );
        let rays = &layout.block(2, 1).expect("set 2 binding 1").members[0];
        assert_eq!(rays.array_stride as u64, LOGGED_RAY_SIZE, "{rays:?}");
    }

    #[test]
    fn storage_structs_have_std430_sizes() {
        // vec4-only structs: std430 size is the sum of members, no padding.
        assert_eq!(size_of::<GpuVertex>(), 64);
        assert_eq!(size_of::<GpuGeometry>(), 16);
        assert_eq!(size_of::<GpuTextureSlot>(), 32);
        assert_eq!(size_of::<GpuMaterial>(), 192 + 17 * 32);
        assert_eq!(size_of::<GpuLight>(), 96);
        assert_eq!(size_of::<GpuLightNode>(), 64);
        assert_eq!(size_of::<GpuEnvTexel>(), 16);
        assert_eq!(size_of::<PathTraceStats>(), 16);
    }
}
