//! How a pass uses a resource, and what that means to Vulkan: pipeline stages, access masks,
//! image layout and usage flags. Everything here is plain data (synchronization2 flag types), so
//! the compile step that reasons about it needs no device.

use ash::vk;

/// What kind of work a pass records. It decides which shader stages a shader access happens in;
/// it does not pick a queue (the graph runs on one queue).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PassKind {
    Compute,
    Graphics,
    RayTracing,
    /// Copies, clears, blits and acceleration-structure builds: no shader runs.
    Transfer,
}

impl PassKind {
    /// The shader stages a shader access of this kind of pass happens in; empty for transfer.
    pub fn shader_stages(self) -> vk::PipelineStageFlags2 {
        match self {
            PassKind::Compute => vk::PipelineStageFlags2::COMPUTE_SHADER,
            PassKind::Graphics => {
                vk::PipelineStageFlags2::VERTEX_SHADER | vk::PipelineStageFlags2::FRAGMENT_SHADER
            }
            PassKind::RayTracing => vk::PipelineStageFlags2::RAY_TRACING_SHADER_KHR,
            PassKind::Transfer => vk::PipelineStageFlags2::NONE,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            PassKind::Compute => "compute",
            PassKind::Graphics => "graphics",
            PassKind::RayTracing => "ray tracing",
            PassKind::Transfer => "transfer",
        }
    }
}

/// One use of a resource by a pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Access {
    /// Sampled image (texture fetch through a sampler).
    SampledRead,
    /// Storage image or storage buffer, read only.
    StorageRead,
    /// Storage image or buffer, written without reading what was there.
    StorageWrite,
    /// Storage image or buffer, read and written (accumulation, in-place filters).
    StorageReadWrite,
    /// Colour attachment. Counts as read and write: the load op or blending may read it.
    ColorAttachment,
    /// Colour attachment cleared by the load op: writes without reading what was there.
    ColorAttachmentClear,
    /// Depth attachment with depth writes (the depth test reads it too).
    DepthAttachmentWrite,
    /// Depth attachment cleared by the load op, then tested and written: defines the contents.
    DepthAttachmentClear,
    /// Depth attachment with depth writes off (test only).
    DepthAttachmentRead,
    TransferSrc,
    TransferDst,
    /// Uniform buffer.
    UniformRead,
    /// Indirect draw or dispatch arguments.
    IndirectRead,
    /// Vertex and index buffers read by a draw's input assembly.
    VertexInput,
    /// A ray query or trace reading an acceleration structure.
    AccelerationStructureRead,
    /// An acceleration-structure build writing its destination.
    AccelerationStructureBuild,
    /// An acceleration-structure build reading its inputs: vertex/index/instance buffers, or the
    /// BLASes a TLAS build references.
    AccelerationStructureBuildInput,
    /// The CPU reads a buffer after the frame (readback).
    HostRead,
}

/// What kind of resource an access applies to; checked when the graph is compiled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ResourceType {
    Image,
    Buffer,
    AccelerationStructure,
}

/// Stages and accesses on one side of a dependency.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Sync {
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
}

impl Sync {
    pub const NONE: Sync = Sync::new(vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE);

    pub const fn new(stage: vk::PipelineStageFlags2, access: vk::AccessFlags2) -> Sync {
        Sync { stage, access }
    }

    pub fn is_empty(self) -> bool {
        self.stage.is_empty() && self.access.is_empty()
    }

    pub fn union(self, other: Sync) -> Sync {
        Sync::new(self.stage | other.stage, self.access | other.access)
    }

    /// Whether every stage and access of `other` is in `self`.
    pub fn covers(self, other: Sync) -> bool {
        self.stage.contains(other.stage) && self.access.contains(other.access)
    }

    /// Only the write accesses.
    pub fn writes(self) -> Sync {
        Sync::new(self.stage, self.access & write_accesses())
    }
}

/// Every access flag that writes memory (the ones a later access must wait to see).
pub fn write_accesses() -> vk::AccessFlags2 {
    vk::AccessFlags2::SHADER_STORAGE_WRITE
        | vk::AccessFlags2::SHADER_WRITE
        | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
        | vk::AccessFlags2::TRANSFER_WRITE
        | vk::AccessFlags2::ACCELERATION_STRUCTURE_WRITE_KHR
        | vk::AccessFlags2::HOST_WRITE
        | vk::AccessFlags2::MEMORY_WRITE
}

impl Access {
    /// Whether the access writes. Writers of one resource are always ordered (never share a
    /// level), and a later access always waits for them.
    pub fn writes(self) -> bool {
        matches!(
            self,
            Access::StorageWrite
                | Access::StorageReadWrite
                | Access::ColorAttachment
                | Access::ColorAttachmentClear
                | Access::DepthAttachmentWrite
                | Access::DepthAttachmentClear
                | Access::TransferDst
                | Access::AccelerationStructureBuild
        )
    }

    /// Whether the access depends on earlier contents. A write that does not read (a pure
    /// write) defines the resource's value for the frame; a reading write modifies it.
    pub fn reads(self) -> bool {
        !matches!(
            self,
            Access::StorageWrite
                | Access::ColorAttachmentClear
                | Access::DepthAttachmentClear
                | Access::TransferDst
                | Access::AccelerationStructureBuild
        )
    }

    pub fn applies_to(self, ty: ResourceType) -> bool {
        use ResourceType::*;
        match self {
            Access::SampledRead
            | Access::ColorAttachment
            | Access::ColorAttachmentClear
            | Access::DepthAttachmentWrite
            | Access::DepthAttachmentClear
            | Access::DepthAttachmentRead => ty == Image,
            Access::StorageRead
            | Access::StorageWrite
            | Access::StorageReadWrite
            | Access::TransferSrc
            | Access::TransferDst => ty == Image || ty == Buffer,
            Access::UniformRead | Access::IndirectRead | Access::VertexInput | Access::HostRead => {
                ty == Buffer
            }
            Access::AccelerationStructureRead | Access::AccelerationStructureBuild => {
                ty == AccelerationStructure
            }
            Access::AccelerationStructureBuildInput => ty == Buffer || ty == AccelerationStructure,
        }
    }

    /// Whether the access runs in a shader (and so takes its stages from the pass kind).
    fn in_shader(self) -> bool {
        matches!(
            self,
            Access::SampledRead
                | Access::StorageRead
                | Access::StorageWrite
                | Access::StorageReadWrite
                | Access::UniformRead
                | Access::AccelerationStructureRead
        )
    }

    /// Whether a pass of `kind` can make this access.
    pub fn allowed_in(self, kind: PassKind) -> bool {
        match self {
            Access::ColorAttachment
            | Access::ColorAttachmentClear
            | Access::DepthAttachmentWrite
            | Access::DepthAttachmentClear
            | Access::DepthAttachmentRead
            | Access::VertexInput => kind == PassKind::Graphics,
            a if a.in_shader() => kind != PassKind::Transfer,
            _ => true,
        }
    }

    /// The exact stages and accesses of this use in a pass of `kind`.
    pub fn sync(self, kind: PassKind) -> Sync {
        use vk::AccessFlags2 as A;
        use vk::PipelineStageFlags2 as S;
        let shader = kind.shader_stages();
        let fragment_tests = S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS;
        match self {
            Access::SampledRead => Sync::new(shader, A::SHADER_SAMPLED_READ),
            Access::StorageRead => Sync::new(shader, A::SHADER_STORAGE_READ),
            Access::StorageWrite => Sync::new(shader, A::SHADER_STORAGE_WRITE),
            Access::StorageReadWrite => {
                Sync::new(shader, A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE)
            }
            Access::ColorAttachment => Sync::new(
                S::COLOR_ATTACHMENT_OUTPUT,
                A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE,
            ),
            Access::ColorAttachmentClear => {
                Sync::new(S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE)
            }
            Access::DepthAttachmentWrite | Access::DepthAttachmentClear => Sync::new(
                fragment_tests,
                A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
            Access::DepthAttachmentRead => {
                Sync::new(fragment_tests, A::DEPTH_STENCIL_ATTACHMENT_READ)
            }
            Access::TransferSrc => Sync::new(S::ALL_TRANSFER, A::TRANSFER_READ),
            Access::TransferDst => Sync::new(S::ALL_TRANSFER, A::TRANSFER_WRITE),
            Access::UniformRead => Sync::new(shader, A::UNIFORM_READ),
            Access::IndirectRead => Sync::new(S::DRAW_INDIRECT, A::INDIRECT_COMMAND_READ),
            Access::VertexInput => Sync::new(
                S::VERTEX_ATTRIBUTE_INPUT | S::INDEX_INPUT,
                A::VERTEX_ATTRIBUTE_READ | A::INDEX_READ,
            ),
            Access::AccelerationStructureRead => {
                Sync::new(shader, A::ACCELERATION_STRUCTURE_READ_KHR)
            }
            Access::AccelerationStructureBuild => Sync::new(
                S::ACCELERATION_STRUCTURE_BUILD_KHR,
                A::ACCELERATION_STRUCTURE_WRITE_KHR,
            ),
            // Build inputs in buffers are read as shader reads; a referenced BLAS is read through
            // the acceleration-structure access type. One mask serves both.
            Access::AccelerationStructureBuildInput => Sync::new(
                S::ACCELERATION_STRUCTURE_BUILD_KHR,
                A::SHADER_READ | A::ACCELERATION_STRUCTURE_READ_KHR,
            ),
            Access::HostRead => Sync::new(S::HOST, A::HOST_READ),
        }
    }

    /// The layout an image must be in for this use (UNDEFINED for non-image accesses).
    pub fn layout(self) -> vk::ImageLayout {
        match self {
            Access::SampledRead => vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            Access::StorageRead | Access::StorageWrite | Access::StorageReadWrite => {
                vk::ImageLayout::GENERAL
            }
            Access::ColorAttachment | Access::ColorAttachmentClear => {
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL
            }
            Access::DepthAttachmentWrite | Access::DepthAttachmentClear => {
                vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL
            }
            Access::DepthAttachmentRead => vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL,
            Access::TransferSrc => vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            Access::TransferDst => vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            _ => vk::ImageLayout::UNDEFINED,
        }
    }

    pub fn image_usage(self) -> vk::ImageUsageFlags {
        use vk::ImageUsageFlags as U;
        match self {
            Access::SampledRead => U::SAMPLED,
            Access::StorageRead | Access::StorageWrite | Access::StorageReadWrite => U::STORAGE,
            Access::ColorAttachment | Access::ColorAttachmentClear => U::COLOR_ATTACHMENT,
            Access::DepthAttachmentWrite
            | Access::DepthAttachmentClear
            | Access::DepthAttachmentRead => U::DEPTH_STENCIL_ATTACHMENT,
            Access::TransferSrc => U::TRANSFER_SRC,
            Access::TransferDst => U::TRANSFER_DST,
            _ => U::empty(),
        }
    }

    pub fn buffer_usage(self) -> vk::BufferUsageFlags {
        use vk::BufferUsageFlags as U;
        match self {
            Access::StorageRead | Access::StorageWrite | Access::StorageReadWrite => {
                U::STORAGE_BUFFER
            }
            Access::TransferSrc => U::TRANSFER_SRC,
            Access::TransferDst => U::TRANSFER_DST,
            Access::UniformRead => U::UNIFORM_BUFFER,
            Access::IndirectRead => U::INDIRECT_BUFFER,
            Access::VertexInput => U::VERTEX_BUFFER | U::INDEX_BUFFER,
            Access::AccelerationStructureBuildInput => {
                U::ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_KHR | U::SHADER_DEVICE_ADDRESS
            }
            _ => U::empty(),
        }
    }

    /// The kind of image view this use binds, if it binds one.
    pub fn view(self) -> Option<ViewKind> {
        match self {
            Access::SampledRead => Some(ViewKind::Sampled),
            Access::StorageRead | Access::StorageWrite | Access::StorageReadWrite => {
                Some(ViewKind::Storage)
            }
            Access::ColorAttachment | Access::ColorAttachmentClear => {
                Some(ViewKind::ColorAttachment)
            }
            Access::DepthAttachmentWrite
            | Access::DepthAttachmentClear
            | Access::DepthAttachmentRead => Some(ViewKind::DepthAttachment),
            _ => None,
        }
    }
}

/// The image views the graph creates for an image, one per kind of use it was declared with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ViewKind {
    Sampled,
    Storage,
    ColorAttachment,
    DepthAttachment,
}

/// The layout serving several reads of one image in one level. Reads in one level run
/// unordered, so they must share a layout: the same one if they agree, the depth read-only
/// layout for depth-test plus sampling (it allows both), and GENERAL (which allows every use)
/// otherwise.
pub fn shared_read_layout(a: vk::ImageLayout, b: vk::ImageLayout) -> vk::ImageLayout {
    use vk::ImageLayout as L;
    if a == b {
        return a;
    }
    match (a, b) {
        (L::DEPTH_STENCIL_READ_ONLY_OPTIMAL, L::SHADER_READ_ONLY_OPTIMAL)
        | (L::SHADER_READ_ONLY_OPTIMAL, L::DEPTH_STENCIL_READ_ONLY_OPTIMAL) => {
            L::DEPTH_STENCIL_READ_ONLY_OPTIMAL
        }
        _ => L::GENERAL,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pure_writes_do_not_read() {
        assert!(Access::StorageWrite.writes() && !Access::StorageWrite.reads());
        assert!(Access::StorageReadWrite.writes() && Access::StorageReadWrite.reads());
        assert!(!Access::SampledRead.writes() && Access::SampledRead.reads());
        assert!(Access::ColorAttachment.writes() && Access::ColorAttachment.reads());
    }

    #[test]
    fn shader_stages_follow_the_pass_kind() {
        assert_eq!(
            Access::SampledRead.sync(PassKind::RayTracing).stage,
            vk::PipelineStageFlags2::RAY_TRACING_SHADER_KHR
        );
        assert_eq!(
            Access::TransferDst.sync(PassKind::Compute).stage,
            vk::PipelineStageFlags2::ALL_TRANSFER
        );
        assert!(!Access::StorageRead.allowed_in(PassKind::Transfer));
        assert!(!Access::ColorAttachment.allowed_in(PassKind::Compute));
    }

    #[test]
    fn read_layouts_merge() {
        use vk::ImageLayout as L;
        assert_eq!(
            shared_read_layout(L::SHADER_READ_ONLY_OPTIMAL, L::GENERAL),
            L::GENERAL
        );
        assert_eq!(
            shared_read_layout(
                L::SHADER_READ_ONLY_OPTIMAL,
                L::DEPTH_STENCIL_READ_ONLY_OPTIMAL
            ),
            L::DEPTH_STENCIL_READ_ONLY_OPTIMAL
        );
    }
}
