//! Declaring a frame: resources first, then passes with what they read and write.

use super::access::{Access, PassKind};
use super::resource::{
    AccelId, BufferDesc, BufferId, History, HistoryState, ImageDesc, ImageId, ImportedBuffer,
    ImportedImage, PassId, ResourceDecl, ResourceId, ResourceKind, TransientDesc,
};

/// One declared use of a resource by a pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Use {
    pub resource: ResourceId,
    pub access: Access,
}

#[derive(Clone, Debug, PartialEq)]
pub struct PassDecl {
    pub name: String,
    pub kind: PassKind,
    /// Kept even when nothing reads what it writes (a readback, a debug capture).
    pub root: bool,
    pub uses: Vec<Use>,
}

/// A frame's passes and resources, as declared. Order of declaration does not matter to the
/// result: dependencies come from what passes read and write.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    pub(crate) passes: Vec<PassDecl>,
    pub(crate) resources: Vec<ResourceDecl>,
}

impl Graph {
    pub fn new() -> Graph {
        Graph::default()
    }

    fn add(&mut self, name: &str, kind: ResourceKind) -> ResourceId {
        let id = ResourceId(self.resources.len() as u32);
        self.resources.push(ResourceDecl {
            name: name.into(),
            kind,
        });
        id
    }

    pub fn transient_image(&mut self, name: &str, desc: ImageDesc) -> ImageId {
        ImageId(self.add(name, ResourceKind::Transient(TransientDesc::Image(desc))))
    }

    pub fn transient_buffer(&mut self, name: &str, size: u64) -> BufferId {
        let desc = TransientDesc::Buffer(BufferDesc { size });
        BufferId(self.add(name, ResourceKind::Transient(desc)))
    }

    pub fn import_image(&mut self, name: &str, image: ImportedImage) -> ImageId {
        ImageId(self.add(name, ResourceKind::ImportedImage(image)))
    }

    pub fn import_buffer(&mut self, name: &str, buffer: ImportedBuffer) -> BufferId {
        BufferId(self.add(name, ResourceKind::ImportedBuffer(buffer)))
    }

    pub fn import_accel(&mut self, name: &str, accel: ImportedBuffer) -> AccelId {
        AccelId(self.add(name, ResourceKind::ImportedAccel(accel)))
    }

    /// A history pair: `name (previous)` holds last frame's value and is read-only,
    /// `name (current)` is written now. `state` says where each image was left (the frame
    /// runtime carries each image's exit state from the last frame's plan over, roles swapped).
    pub fn history(&mut self, name: &str, desc: ImageDesc, state: &HistoryState) -> History {
        let image = |initial| ImportedImage {
            desc,
            initial,
            final_state: None,
        };
        let previous = ResourceId(self.resources.len() as u32);
        let current = ResourceId(previous.0 + 1);
        self.add(
            &format!("{name} (previous)"),
            ResourceKind::HistoryPrevious {
                image: image(state.previous.clone()),
                pair: current,
            },
        );
        self.add(
            &format!("{name} (current)"),
            ResourceKind::HistoryCurrent {
                image: image(state.current.clone()),
                pair: previous,
            },
        );
        History {
            previous: ImageId(previous),
            current: ImageId(current),
        }
    }

    /// Starts declaring a pass; chain its uses on the returned builder.
    pub fn pass(&mut self, name: &str, kind: PassKind) -> PassBuilder<'_> {
        let id = PassId(self.passes.len() as u32);
        self.passes.push(PassDecl {
            name: name.into(),
            kind,
            root: false,
            uses: Vec::new(),
        });
        PassBuilder { graph: self, id }
    }

    pub fn passes(&self) -> &[PassDecl] {
        &self.passes
    }

    pub fn resources(&self) -> &[ResourceDecl] {
        &self.resources
    }

    pub fn resource(&self, id: ResourceId) -> &ResourceDecl {
        &self.resources[id.0 as usize]
    }

    /// Keeps `pass` even if nothing reads what it writes.
    pub fn set_root(&mut self, pass: PassId) {
        self.passes[pass.0 as usize].root = true;
    }

    pub fn pass_decl(&self, id: PassId) -> &PassDecl {
        &self.passes[id.0 as usize]
    }
}

pub struct PassBuilder<'g> {
    graph: &'g mut Graph,
    id: PassId,
}

impl PassBuilder<'_> {
    fn add(self, resource: ResourceId, access: Access) -> Self {
        self.graph.passes[self.id.0 as usize]
            .uses
            .push(Use { resource, access });
        self
    }

    /// A use of any kind of resource (the frame graph derives `access` from reflection).
    pub fn resource(self, resource: ResourceId, access: Access) -> Self {
        self.add(resource, access)
    }

    pub fn image(self, image: ImageId, access: Access) -> Self {
        self.add(image.0, access)
    }

    pub fn buffer(self, buffer: BufferId, access: Access) -> Self {
        self.add(buffer.0, access)
    }

    pub fn accel(self, accel: AccelId, access: Access) -> Self {
        self.add(accel.0, access)
    }

    /// Keep this pass even if nothing reads its outputs.
    pub fn root(self) -> Self {
        self.graph.passes[self.id.0 as usize].root = true;
        self
    }

    pub fn id(self) -> PassId {
        self.id
    }
}
