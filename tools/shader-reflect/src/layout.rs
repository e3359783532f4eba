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

    /// Every stage with its lower-case name, in pipeline order.
    pub const NAMES: [(u32, &str); 9] = [
        (VERTEX, "vertex"),
        (FRAGMENT, "fragment"),
        (COMPUTE, "compute"),
        (RAYGEN, "raygen"),
        (ANY_HIT, "any_hit"),
        (CLOSEST_HIT, "closest_hit"),
        (MISS, "miss"),
        (INTERSECTION, "intersection"),
        (CALLABLE, "callable"),
    ];

    /// The names of the stages in `bits`, in pipeline order; unknown bits are left out.
    pub fn names(bits: u32) -> Vec<&'static str> {
        NAMES
            .iter()
            .filter(|(bit, _)| bits & bit != 0)
            .map(|&(_, name)| name)
            .collect()
    }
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

impl DescriptorKind {
    /// The snake-case name used in JSON and text output.
    pub fn name(self) -> &'static str {
        match self {
            DescriptorKind::UniformBuffer => "uniform_buffer",
            DescriptorKind::StorageBuffer => "storage_buffer",
            DescriptorKind::StorageImage => "storage_image",
            DescriptorKind::SampledImage => "sampled_image",
            DescriptorKind::CombinedImageSampler => "combined_image_sampler",
            DescriptorKind::Sampler => "sampler",
            DescriptorKind::AccelerationStructure => "acceleration_structure",
            DescriptorKind::UniformTexelBuffer => "uniform_texel_buffer",
            DescriptorKind::StorageTexelBuffer => "storage_texel_buffer",
            DescriptorKind::InputAttachment => "input_attachment",
        }
    }

    /// Whether shaders can write through it, so that access (readonly/writeonly) is meaningful.
    pub fn is_storage(self) -> bool {
        matches!(
            self,
            DescriptorKind::StorageBuffer
                | DescriptorKind::StorageImage
                | DescriptorKind::StorageTexelBuffer
        )
    }
}

/// How the shaders may touch a storage resource (GLSL `readonly`/`writeonly`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Access {
    /// Not a storage resource.
    None,
    ReadOnly,
    WriteOnly,
    ReadWrite,
}

impl Access {
    pub fn name(self) -> &'static str {
        match self {
            Access::None => "none",
            Access::ReadOnly => "read_only",
            Access::WriteOnly => "write_only",
            Access::ReadWrite => "read_write",
        }
    }

    /// Two stages sharing a binding: the set layout must allow what either does.
    pub fn union(self, other: Access) -> Access {
        match (self, other) {
            (Access::None, a) | (a, Access::None) => a,
            (a, b) if a == b => a,
            _ => Access::ReadWrite,
        }
    }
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
    /// Union over the stages; `Access::None` for kinds that cannot be written.
    pub access: Access,
    /// Storage images and storage texel buffers: the GLSL format qualifier ("rgba32f", "r32ui"),
    /// or "unknown" when the shader declares none. Empty for every other kind.
    pub format: Cow<'static, str>,
}

/// The packing rules a block's layout follows. SPIR-V does not record the GLSL qualifier, but
/// Vulkan fixes it by storage class: uniform blocks use std140 (the "extended" alignment), storage
/// blocks and push constants std430.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Packing {
    Std140,
    Std430,
}

impl Packing {
    pub fn name(self) -> &'static str {
        match self {
            Packing::Std140 => "std140",
            Packing::Std430 => "std430",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Member {
    pub name: Cow<'static, str>,
    pub offset: u32,
    /// Size in bytes as laid out (for arrays: stride x length; 0 for runtime arrays).
    pub size: u32,
    /// A GLSL-like type name: "float", "uint", "vec3", "mat4", "vec4[8]", "struct Foo", ...
    pub ty: Cow<'static, str>,
    /// Bytes between elements of the outermost array dimension; 0 when not an array.
    pub array_stride: u32,
    /// Bytes between columns (rows when `row_major`) of a matrix or matrix array; 0 otherwise.
    pub matrix_stride: u32,
    pub row_major: bool,
    /// For a struct or array of structs: the struct's members, offsets relative to the struct.
    pub members: Cow<'static, [Member]>,
}

/// A uniform block, storage block or push-constant block as laid out in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    /// The block's type name in GLSL.
    pub name: Cow<'static, str>,
    /// The bytes the members cover: the end of the last member (a runtime array counts 0).
    pub size: u32,
    pub packing: Packing,
    pub members: Cow<'static, [Member]>,
}

/// The push-constant range of one stage: the bytes of the members its block declares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PushRange {
    pub stages: u32,
    pub offset: u32,
    pub size: u32,
}

/// The merged push-constant block of a pipeline (the union of every stage's members).
#[derive(Clone, Debug, PartialEq)]
pub struct PushConstants {
    pub stages: u32,
    /// End of the last member: a range `0..size` covers every stage, which is how vkrt pushes.
    pub size: u32,
    pub block: Block,
}

/// A uniform or storage block bound at (set, binding).
#[derive(Clone, Debug, PartialEq)]
pub struct BoundBlock {
    pub set: u32,
    pub binding: u32,
    /// The binding's variable name, as in `Binding::name`.
    pub variable: Cow<'static, str>,
    /// `UniformBuffer` or `StorageBuffer`.
    pub kind: DescriptorKind,
    pub block: Block,
}

/// The default value of a specialization constant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpecValue {
    Bool(bool),
    Int(i64),
    Uint(u64),
    Float(f64),
}

#[derive(Clone, Debug, PartialEq)]
pub struct SpecConstant {
    /// The `constant_id`.
    pub id: u32,
    pub name: Cow<'static, str>,
    /// "bool", "int", "uint", "float", "double", "int64_t", ...
    pub ty: Cow<'static, str>,
    pub default: SpecValue,
}

/// A binding a module declares, used or not: the convention's numbering rules are about what a
/// shader declares, while a pipeline layout only holds what it uses.
#[derive(Clone, Debug, PartialEq)]
pub struct Declared {
    pub set: u32,
    pub binding: u32,
    pub name: Cow<'static, str>,
    /// The file that declared it, for error messages.
    pub file: Cow<'static, str>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Union of the stages of every module merged in.
    pub stages: u32,
    /// Sorted by (set, binding).
    pub bindings: Cow<'static, [Binding]>,
    /// The merged block; `None` when no stage uses push constants.
    pub push_constants: Option<PushConstants>,
    /// One range per stage that uses push constants, in pipeline order of the stages.
    pub push_constant_ranges: Cow<'static, [PushRange]>,
    /// Every uniform and storage block of a used binding, sorted by (set, binding).
    pub blocks: Cow<'static, [BoundBlock]>,
    /// Sorted by id.
    pub spec_constants: Cow<'static, [SpecConstant]>,
    /// Compute workgroup size (the defaults, when specialisable); [0, 0, 0] for other stages.
    pub workgroup_size: [u32; 3],
    /// The specialization constant id that sets each workgroup dimension, if any.
    pub workgroup_spec_ids: [Option<u32>; 3],
    /// Every binding the modules declare, used or not, sorted by (set, binding).
    pub declared: Cow<'static, [Declared]>,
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

    /// The block bound at (set, binding), if it is a uniform or storage buffer.
    pub fn block(&self, set: u32, binding: u32) -> Option<&Block> {
        self.blocks
            .iter()
            .find(|b| b.set == set && b.binding == binding)
            .map(|b| &b.block)
    }

    /// The uniform blocks (not storage blocks), in (set, binding) order.
    pub fn uniform_blocks(&self) -> impl Iterator<Item = &BoundBlock> {
        self.blocks
            .iter()
            .filter(|b| b.kind == DescriptorKind::UniformBuffer)
    }

    /// Highest set number used, plus one (0 when there are no bindings).
    pub fn set_count(&self) -> u32 {
        self.bindings.iter().map(|b| b.set + 1).max().unwrap_or(0)
    }
}

impl Block {
    pub fn member(&self, name: &str) -> Option<&Member> {
        self.members.iter().find(|m| m.name == name)
    }
}
