//! The reflected layout of a shader module or a whole pipeline. Every field is a `Cow` so that
//! build.rs can emit these same types as `static` data (`Cow::Borrowed`) while the tool builds
//! them at run time (`Cow::Owned`).

use std::borrow::Cow;

/// Shader stage bits, equal to Vulkan's `VkShaderStageFlagBits` so `gpu/` can cast them directly.
pub mod stage {
    pub const VERTEX: u32 = 0x1;
    pub const FRAGMENT: u32 = 0x10;
    pub const COMPUTE: u32 = 0x20;
    pub const RAYGEN: u32 = 0x100;
    pub const ANY_HIT: u32 = 0x200;
    pub const CLOSEST_HIT: u32 = 0x400;
    pub const MISS: u32 = 0x800;
    pub const INTERSECTION: u32 = 0x1000;
    pub const CALLABLE: u32 = 0x2000;
}

/// The descriptor sets of the binding convention (shaders_glsl/lib/bindings.glsl).
pub mod set {
    pub const FRAME: u32 = 0;
    pub const VIEW: u32 = 1;
    pub const PASS: u32 = 2;
    pub const COUNT: u32 = 3;
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DescriptorKind {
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
}

#[derive(Clone, Debug, PartialEq)]
pub struct Binding {
    pub set: u32,
    pub binding: u32,
    /// The GLSL variable name (or block instance name, or block type name when unnamed).
    pub name: Cow<'static, str>,
    pub kind: DescriptorKind,
    /// Array length; 1 for a plain binding, 0 for a runtime-sized (bindless) array.
    pub count: u32,
    /// Union of `stage` bits of every stage that uses the binding.
    pub stages: u32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Member {
    pub name: Cow<'static, str>,
    pub offset: u32,
    /// Size in bytes as laid out (for arrays: stride x length; 0 for runtime arrays).
    pub size: u32,
    /// A GLSL-like type name: "float", "uint", "vec3", "mat4", "vec4[8]", "struct Foo", ...
    pub ty: Cow<'static, str>,
}

/// A uniform block, storage block or push-constant block as laid out in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    /// The block's type name in GLSL.
    pub name: Cow<'static, str>,
    pub size: u32,
    pub members: Cow<'static, [Member]>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct PushConstants {
    pub stages: u32,
    pub size: u32,
    pub block: Block,
}

/// A block bound at (set, binding): a uniform buffer's layout, for generated Rust structs and checks.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundBlock {
    pub set: u32,
    pub binding: u32,
    pub block: Block,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Union of the stages of every module merged in.
    pub stages: u32,
    /// Sorted by (set, binding).
    pub bindings: Cow<'static, [Binding]>,
    pub push_constants: Option<PushConstants>,
    /// Uniform blocks only (storage blocks are not listed), sorted by (set, binding).
    pub uniform_blocks: Cow<'static, [BoundBlock]>,
    /// Compute workgroup size; [0, 0, 0] for other stages.
    pub workgroup_size: [u32; 3],
}

impl Layout {
    pub fn binding(&self, set: u32, binding: u32) -> Option<&Binding> {
        self.bindings
            .iter()
            .find(|b| b.set == set && b.binding == binding)
    }

    pub fn binding_by_name(&self, name: &str) -> Option<&Binding> {
        self.bindings.iter().find(|b| b.name == name)
    }

    /// Highest set number used, plus one (0 when there are no bindings).
    pub fn set_count(&self) -> u32 {
        self.bindings.iter().map(|b| b.set + 1).max().unwrap_or(0)
    }
}
