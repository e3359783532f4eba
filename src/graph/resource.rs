//! Resource declarations: transient images and buffers (the graph creates them from a
//! description), imported ones (made elsewhere, with the state they arrive in and must leave in)
//! and history pairs (an image written this frame and read the next).

use super::access::{ResourceType, Sync};
use ash::vk;

/// Index of a declared resource in its graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ResourceId(pub u32);

/// Index of a declared pass in its graph (declaration order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PassId(pub u32);

/// Typed handles, so a pass cannot declare an image access on a buffer by mistake.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ImageId(pub ResourceId);
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BufferId(pub ResourceId);
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct AccelId(pub ResourceId);

/// A 2D image. Usage flags are not part of it: the graph derives them from the declared uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub mip_levels: u32,
    pub array_layers: u32,
}

impl ImageDesc {
    pub fn new_2d(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc {
            width,
            height,
            format,
            mip_levels: 1,
            array_layers: 1,
        }
    }

    pub fn aspect(&self) -> vk::ImageAspectFlags {
        aspect_of(self.format)
    }
}

/// The aspects a view or barrier of an image of `format` covers.
pub fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    use vk::Format as F;
    match format {
        F::D16_UNORM | F::D32_SFLOAT | F::X8_D24_UNORM_PACK32 => vk::ImageAspectFlags::DEPTH,
        F::D16_UNORM_S8_UINT | F::D24_UNORM_S8_UINT | F::D32_SFLOAT_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        F::S8_UINT => vk::ImageAspectFlags::STENCIL,
        _ => vk::ImageAspectFlags::COLOR,
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BufferDesc {
    pub size: u64,
}

/// What a transient is made from; two transients with equal descriptions can share one
/// physical resource.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TransientDesc {
    Image(ImageDesc),
    Buffer(BufferDesc),
}

/// Where a resource stands between commands: its layout, the last write (or layout transition)
/// that later accesses must wait for, and the uses that write was already made visible to.
/// Passed in for imported resources and handed back by the plan for the next frame.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ResourceState {
    pub layout: vk::ImageLayout,
    /// The write or transition still to wait for; empty when everything earlier is complete and
    /// visible (after a fence wait, or a fresh resource).
    pub pending: Sync,
    /// Destinations of barriers that already made `pending` visible: a read covered by one of
    /// them needs no barrier.
    pub visible: Vec<Sync>,
    /// Stages that read since `pending`; a later write or layout change waits for them.
    pub readers: vk::PipelineStageFlags2,
}

impl ResourceState {
    /// Nothing in flight, in `layout`: uploaded and waited for, or just created (UNDEFINED).
    pub fn idle(layout: vk::ImageLayout) -> ResourceState {
        ResourceState {
            layout,
            ..Default::default()
        }
    }

    /// An image whose earlier contents do not matter, released by a semaphore wait at `stage`
    /// (a swapchain image after acquire): its first barrier must chain to that stage.
    pub fn acquired(stage: vk::PipelineStageFlags2) -> ResourceState {
        ResourceState {
            layout: vk::ImageLayout::UNDEFINED,
            pending: Sync::new(stage, vk::AccessFlags2::NONE),
            ..Default::default()
        }
    }

    /// Last written by `sync` in `layout`, with no barrier since.
    pub fn written(layout: vk::ImageLayout, sync: Sync) -> ResourceState {
        ResourceState {
            layout,
            pending: sync.writes(),
            ..Default::default()
        }
    }

    /// Written before a renderer's first frame (an upload, an acceleration-structure build)
    /// by work already waited for: the first frame still orders itself after any device write.
    pub fn uploaded(layout: vk::ImageLayout) -> ResourceState {
        ResourceState::written(
            layout,
            Sync::new(
                vk::PipelineStageFlags2::ALL_COMMANDS,
                vk::AccessFlags2::MEMORY_WRITE,
            ),
        )
    }
}

/// The state an imported resource must be left in: its next user's layout and access.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FinalState {
    pub layout: vk::ImageLayout,
    pub sync: Sync,
}

/// An image made outside the graph (swapchain image, accumulation target, texture).
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedImage {
    pub desc: ImageDesc,
    pub initial: ResourceState,
    /// None: left as the last pass used it (the plan reports that state).
    pub final_state: Option<FinalState>,
}

/// A buffer or acceleration structure made outside the graph (scene buffers, TLAS, readback).
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedBuffer {
    pub size: u64,
    pub initial: ResourceState,
    pub final_state: Option<FinalState>,
}

/// The two images of a history pair, as this frame sees them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct History {
    /// Written last frame; read-only now.
    pub previous: ImageId,
    /// Written this frame; becomes `previous` next frame.
    pub current: ImageId,
}

/// The states a history pair's images start the frame in. The two physical images swap roles
/// every frame and each starts where it was left under its old role (the frame runtime does that
/// swap from the compiled plan's exit states); `default()` is the first frame, both images fresh.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct HistoryState {
    pub previous: ResourceState,
    pub current: ResourceState,
}

/// How a resource came to be, which decides who owns its memory and whether it outlives the
/// frame.
#[derive(Clone, Debug, PartialEq)]
pub enum ResourceKind {
    Transient(TransientDesc),
    ImportedImage(ImportedImage),
    ImportedBuffer(ImportedBuffer),
    ImportedAccel(ImportedBuffer),
    /// Read-only this frame; `pair` is the `HistoryCurrent` resource it alternates with.
    HistoryPrevious {
        image: ImportedImage,
        pair: ResourceId,
    },
    HistoryCurrent {
        image: ImportedImage,
        pair: ResourceId,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct ResourceDecl {
    pub name: String,
    pub kind: ResourceKind,
}

impl ResourceDecl {
    pub fn ty(&self) -> ResourceType {
        match &self.kind {
            ResourceKind::Transient(TransientDesc::Image(_))
            | ResourceKind::ImportedImage(_)
            | ResourceKind::HistoryPrevious { .. }
            | ResourceKind::HistoryCurrent { .. } => ResourceType::Image,
            ResourceKind::Transient(TransientDesc::Buffer(_)) | ResourceKind::ImportedBuffer(_) => {
                ResourceType::Buffer
            }
            ResourceKind::ImportedAccel(_) => ResourceType::AccelerationStructure,
        }
    }

    pub fn transient(&self) -> Option<TransientDesc> {
        match &self.kind {
            ResourceKind::Transient(d) => Some(*d),
            _ => None,
        }
    }

    pub fn image_desc(&self) -> Option<ImageDesc> {
        match &self.kind {
            ResourceKind::Transient(TransientDesc::Image(d)) => Some(*d),
            ResourceKind::ImportedImage(i)
            | ResourceKind::HistoryPrevious { image: i, .. }
            | ResourceKind::HistoryCurrent { image: i, .. } => Some(i.desc),
            _ => None,
        }
    }

    /// The state it enters the frame in (transients enter fresh; the plan adds aliasing).
    pub fn initial(&self) -> ResourceState {
        match &self.kind {
            ResourceKind::Transient(_) => ResourceState::idle(vk::ImageLayout::UNDEFINED),
            ResourceKind::ImportedImage(i)
            | ResourceKind::HistoryPrevious { image: i, .. }
            | ResourceKind::HistoryCurrent { image: i, .. } => i.initial.clone(),
            ResourceKind::ImportedBuffer(b) | ResourceKind::ImportedAccel(b) => b.initial.clone(),
        }
    }

    pub fn final_state(&self) -> Option<FinalState> {
        match &self.kind {
            ResourceKind::Transient(_) => None,
            ResourceKind::ImportedImage(i)
            | ResourceKind::HistoryPrevious { image: i, .. }
            | ResourceKind::HistoryCurrent { image: i, .. } => i.final_state,
            ResourceKind::ImportedBuffer(b) | ResourceKind::ImportedAccel(b) => b.final_state,
        }
    }

    /// Whether something outside this frame's graph sees what the graph writes into it (so a
    /// pass writing it is never culled).
    pub fn observed_outside(&self) -> bool {
        !matches!(self.kind, ResourceKind::Transient(_))
    }

    pub fn kind_name(&self) -> &'static str {
        match &self.kind {
            ResourceKind::Transient(_) => "transient",
            ResourceKind::ImportedImage(_)
            | ResourceKind::ImportedBuffer(_)
            | ResourceKind::ImportedAccel(_) => "imported",
            ResourceKind::HistoryPrevious { .. } => "history (previous)",
            ResourceKind::HistoryCurrent { .. } => "history (current)",
        }
    }
}
