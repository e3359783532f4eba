//! One frame being declared (see the runtime's docs in mod.rs): its frame graph with the scene
//! imported, and what techniques ask the runtime for while they add passes: uniforms in the
//! ring, the scene set, persistent and history images, host buffers and read-backs. `submit`
//! hands it back to the runtime, which compiles, records and submits it.

use super::host::{HostBuffers, HostKey, Readback};
use super::{FrameRuntime, HistoryPair, PersistentImage, Submitted};
use crate::gpu::alloc::Versioned;
use crate::gpu::frames::FrameStart;
use crate::gpu::memory::{Buffer, Image, Location};
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::uniforms::UniformBinding;
use crate::gpu::{Context, GpuError, GpuResult};
use crate::graph::{
    AccelId, BufferId, FinalState, FrameGraph, HistoryState, ImageDesc, ImageId, ImportedBuffer,
    ImportedImage, Imports, ResourceState, StaticSet, Sync,
};
use ash::vk;
use std::sync::Arc;

/// The scene's resources in a frame's graph.
#[derive(Clone, Copy, Debug)]
pub struct SceneIds {
    pub tlas: AccelId,
    /// Every scene buffer and texture, tracked as one read-only resource.
    pub buffers: BufferId,
    pub vertices: BufferId,
    pub indices: BufferId,
}

/// A history pair in this frame: `current` is written now and becomes `previous` next frame.
#[derive(Clone, Copy, Debug)]
pub struct History {
    /// What the last frame that wrote the pair left in `current`.
    pub previous: ImageId,
    pub current: ImageId,
    /// `previous` holds a frame's output: the pair was written since it was made (or remade
    /// for a new size or usage).
    pub valid: bool,
}

/// One frame being declared: its graph, and the runtime's rings and long-lived images.
pub struct Frame<'r, 'a> {
    pub(super) runtime: &'r mut FrameRuntime,
    pub(super) parts: FrameParts<'a>,
    /// The scene's resources in this frame's graph.
    pub scene: SceneIds,
}

pub(super) struct FrameParts<'a> {
    pub(super) graph: FrameGraph<'a>,
    pub(super) start: FrameStart,
    pub(super) imports: Imports,
    pub(super) scene: SceneIds,
    pub(super) persistent: Vec<(String, ImageId)>,
    pub(super) histories: Vec<(String, crate::graph::History)>,
    pub(super) host: Vec<&'static str>,
}

impl<'a> Frame<'_, 'a> {
    /// Compiles, records and submits the frame; returns what was submitted. On an error while
    /// recording, the frame is still submitted as far as it got, so the slots stay in step.
    pub fn submit(self) -> GpuResult<Submitted> {
        self.submit_with(&[], &[])
    }

    /// `submit`, waiting for `waits` (semaphore, stages) and signalling `signals` (a frame that
    /// renders into an acquired swapchain image).
    pub fn submit_with(
        self,
        waits: &[(vk::Semaphore, vk::PipelineStageFlags)],
        signals: &[vk::Semaphore],
    ) -> GpuResult<Submitted> {
        let Frame { runtime, parts, .. } = self;
        runtime.finish(parts, waits, signals)
    }

    /// The frame slot this frame records in (per-slot resources outside the runtime, such as
    /// the swapchain's acquire semaphores, are indexed by it).
    pub fn slot(&self) -> usize {
        self.parts.start.slot
    }

    /// An image the runtime does not own (an acquired swapchain image), in `initial` when the
    /// frame begins and left in `final_state`.
    pub fn import_external_image(
        &mut self,
        name: &str,
        raw: vk::Image,
        view: vk::ImageView,
        desc: ImageDesc,
        initial: ResourceState,
        final_state: FinalState,
    ) -> ImageId {
        let id = self.parts.graph.graph().import_image(
            name,
            ImportedImage {
                desc,
                initial,
                final_state: Some(final_state),
            },
        );
        self.parts.imports.external_image(id, raw, view);
        id
    }

    /// The newest frame known complete (beginning this one waited for its slot's last frame).
    pub fn completed(&self) -> Option<u64> {
        self.runtime.frames.completed()
    }

    /// `FrameRuntime::try_read` while this frame is being declared: what an earlier,
    /// completed frame copied, read without waiting.
    pub fn try_read<T: bytemuck::Pod>(
        &mut self,
        readback: &Readback<T>,
    ) -> GpuResult<Option<Vec<T>>> {
        self.runtime.try_read(readback)
    }

    /// The runtime's frames in flight.
    pub fn frames_in_flight(&self) -> usize {
        self.runtime.frames.count()
    }
    /// The frame's graph: passes are declared on it.
    pub fn graph(&mut self) -> &mut FrameGraph<'a> {
        &mut self.parts.graph
    }

    pub fn index(&self) -> u64 {
        self.parts.start.frame
    }

    pub fn ctx(&self) -> &Arc<Context> {
        &self.runtime.ctx
    }

    /// `value` in this frame's uniform ring (written once per version).
    pub fn uniform<T: bytemuck::Pod + PartialEq>(
        &mut self,
        value: &Versioned<T>,
    ) -> GpuResult<UniformBinding> {
        self.runtime.uniforms.push(value)
    }

    /// The scene's set 0 for pipelines of `layout` (made with `scene_gpu::layout::impose`), standing
    /// for the TLAS and the scene buffers.
    pub fn scene_set(&mut self, layout: &PipelineLayout) -> GpuResult<StaticSet> {
        Ok(StaticSet {
            bound: self.runtime.scene.set0.bind(layout)?,
            accel: Some(self.scene.tlas),
            buffers: Some(self.scene.buffers),
        })
    }

    /// The image named `key` that lives across frames, imported in the state the last frame
    /// left it in (UNDEFINED when new: made on first use and remade when `desc` or `usage`
    /// changes).
    pub fn persistent_image(
        &mut self,
        key: &str,
        desc: ImageDesc,
        usage: vk::ImageUsageFlags,
    ) -> GpuResult<ImageId> {
        self.persistent_image_init(key, desc, usage, |_, _| {
            Ok(ResourceState::idle(vk::ImageLayout::UNDEFINED))
        })
    }

    /// Whether the image named `key` exists with this description and usage (so
    /// `persistent_image` returns it as the last frame left it, rather than a new one).
    pub fn has_persistent_image(
        &self,
        key: &str,
        desc: ImageDesc,
        usage: vk::ImageUsageFlags,
    ) -> bool {
        (self.runtime.persistent.get(key)).is_some_and(|p| p.desc == desc && p.usage == usage)
    }

    /// `persistent_image` whose contents `init` writes when the image is made (an upload that
    /// waits for itself); `init` returns the state it left the image in.
    pub fn persistent_image_init(
        &mut self,
        key: &str,
        desc: ImageDesc,
        usage: vk::ImageUsageFlags,
        init: impl FnOnce(&Arc<Context>, &Image) -> GpuResult<ResourceState>,
    ) -> GpuResult<ImageId> {
        let rt = &mut *self.runtime;
        let stale = rt
            .persistent
            .get(key)
            .is_some_and(|p| p.desc != desc || p.usage != usage);
        if stale {
            if let Some(old) = rt.persistent.remove(key) {
                rt.frames.defer(old.image);
            }
        }
        if !rt.persistent.contains_key(key) {
            let image = make_image(&rt.ctx, desc, usage, key)?;
            let state = init(&rt.ctx, &image)?;
            rt.persistent.insert(
                key.into(),
                PersistentImage {
                    desc,
                    usage,
                    image,
                    state,
                },
            );
        }
        let p = &rt.persistent[key];
        let id = self.parts.graph.graph().import_image(
            key,
            ImportedImage {
                desc,
                initial: p.state.clone(),
                final_state: None,
            },
        );
        self.parts.imports.image(id, &p.image);
        self.parts.persistent.push((key.into(), id));
        Ok(id)
    }

    /// `persistent_image_init` that makes the image anew even when it exists, with contents
    /// `init` writes (a resumed render's state); the old image is dropped once frames that may
    /// use it are done.
    pub fn replace_persistent_image(
        &mut self,
        key: &str,
        desc: ImageDesc,
        usage: vk::ImageUsageFlags,
        init: impl FnOnce(&Arc<Context>, &Image) -> GpuResult<ResourceState>,
    ) -> GpuResult<ImageId> {
        let rt = &mut *self.runtime;
        if let Some(old) = rt.persistent.remove(key) {
            rt.frames.defer(old.image);
        }
        self.persistent_image_init(key, desc, usage, init)
    }

    /// The history pair named `key`: `previous` holds what the last frame that wrote the pair
    /// wrote to `current`. Both are made on first use (and remade when `desc` or `usage`
    /// changes); until a frame has written the pair, `previous` holds nothing (`valid` false).
    pub fn history(
        &mut self,
        key: &str,
        desc: ImageDesc,
        usage: vk::ImageUsageFlags,
    ) -> GpuResult<History> {
        let rt = &mut *self.runtime;
        let stale = rt
            .histories
            .get(key)
            .is_some_and(|h| h.desc != desc || h.usage != usage);
        if stale {
            if let Some(old) = rt.histories.remove(key) {
                let [a, b] = old.images;
                rt.frames.defer(a);
                rt.frames.defer(b);
            }
        }
        if !rt.histories.contains_key(key) {
            let images = [
                make_image(&rt.ctx, desc, usage, &format!("{key} 0"))?,
                make_image(&rt.ctx, desc, usage, &format!("{key} 1"))?,
            ];
            rt.histories.insert(
                key.into(),
                HistoryPair {
                    desc,
                    usage,
                    images,
                    states: Default::default(),
                    current: 0,
                    frames: 0,
                },
            );
        }
        let h = &rt.histories[key];
        let valid = h.frames > 0;
        let (cur, prev) = (h.current, 1 - h.current);
        let pair = self.parts.graph.graph().history(
            key,
            desc,
            &HistoryState {
                previous: h.states[prev].clone(),
                current: h.states[cur].clone(),
            },
        );
        self.parts.imports.image(pair.previous, &h.images[prev]);
        self.parts.imports.image(pair.current, &h.images[cur]);
        self.parts.histories.push((key.into(), pair));
        Ok(History {
            previous: pair.previous,
            current: pair.current,
            valid,
        })
    }

    /// This frame slot's host buffer of `key`, `count` elements of `T`, made visible to the
    /// host at the end of the frame; the handle reads it after the frame (`FrameRuntime::read`).
    /// A pass of the frame must write it.
    pub fn host_buffer<T: bytemuck::Pod>(
        &mut self,
        key: HostKey<T>,
        count: usize,
        usage: vk::BufferUsageFlags,
    ) -> GpuResult<(BufferId, Readback<T>)> {
        let size = (count * std::mem::size_of::<T>()) as u64;
        let rt = &mut *self.runtime;
        let slots = rt.frames.count();
        let name = key.name;
        if rt.host.get(name).is_some_and(|b| b.size != size) {
            if let Some(old) = rt.host.remove(name) {
                for b in old.per_slot {
                    rt.frames.defer(b);
                }
            }
        }
        if !rt.host.contains_key(name) {
            let mut per_slot = Vec::with_capacity(slots);
            for i in 0..slots {
                per_slot.push(Buffer::new(
                    &rt.ctx,
                    size,
                    usage | vk::BufferUsageFlags::TRANSFER_DST,
                    Location::Readback,
                    &format!("{name} (frame slot {i})"),
                )?);
            }
            rt.host.insert(
                name,
                HostBuffers {
                    size,
                    per_slot,
                    written: vec![None; slots],
                },
            );
        }
        // Idle when the frame begins: its slot's last frame was waited for (and read).
        let id = self.parts.graph.graph().import_buffer(
            name,
            ImportedBuffer {
                size,
                initial: ResourceState::idle(vk::ImageLayout::UNDEFINED),
                final_state: Some(FinalState {
                    layout: vk::ImageLayout::UNDEFINED,
                    sync: Sync::new(vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
                }),
            },
        );
        self.parts
            .imports
            .buffer(id, &rt.host[name].per_slot[self.parts.start.slot]);
        if !self.parts.host.contains(&name) {
            self.parts.host.push(name);
        }
        Ok((id, Readback::new(name, self.parts.start.frame, count)))
    }

    /// Copies `image` into this slot's host buffer of `key`, in a pass named `name`; `T` is
    /// one texel's channel (f32 for float images, u8 for 8-bit ones).
    pub fn read_back<T: bytemuck::Pod>(
        &mut self,
        name: &str,
        key: HostKey<T>,
        image: ImageId,
    ) -> GpuResult<Readback<T>> {
        self.read_back_all(name, |copies| copies.add(key, image))
    }

    /// Several copies in one pass named `name`, each added by `add` (`ReadBacks::add`).
    pub fn read_back_all<R>(
        &mut self,
        name: &str,
        add: impl FnOnce(&mut ReadBacks<'_, '_, 'a>) -> GpuResult<R>,
    ) -> GpuResult<R> {
        let mut copies = ReadBacks {
            frame: &mut *self,
            copies: Vec::new(),
        };
        let handles = add(&mut copies)?;
        let copies = copies.copies;
        if !copies.is_empty() {
            self.parts.graph.copy_images_to_buffers(name, &copies);
        }
        Ok(handles)
    }
}

/// The copies of one read-back pass being declared.
pub struct ReadBacks<'f, 'r, 'a> {
    frame: &'f mut Frame<'r, 'a>,
    copies: Vec<(ImageId, BufferId)>,
}

impl ReadBacks<'_, '_, '_> {
    /// Copies `image` into this slot's host buffer of `key`.
    pub fn add<T: bytemuck::Pod>(
        &mut self,
        key: HostKey<T>,
        image: ImageId,
    ) -> GpuResult<Readback<T>> {
        let frame = &mut *self.frame;
        let desc = frame
            .parts
            .graph
            .declared()
            .resource(image.0)
            .image_desc()
            .ok_or_else(|| GpuError::Invalid(format!("'{}' is not an image", key.name)))?;
        let bytes = desc.width as u64 * desc.height as u64 * texel_bytes(desc.format)?;
        let element = std::mem::size_of::<T>() as u64;
        if !bytes.is_multiple_of(element) {
            return Err(GpuError::Invalid(format!(
                "'{}': a {:?} image is not a whole number of {element}-byte elements",
                key.name, desc.format
            )));
        }
        let (buffer, readback) = frame.host_buffer(
            key,
            (bytes / element) as usize,
            vk::BufferUsageFlags::empty(),
        )?;
        self.copies.push((image, buffer));
        Ok(readback)
    }
}

fn make_image(
    ctx: &Arc<Context>,
    desc: ImageDesc,
    usage: vk::ImageUsageFlags,
    name: &str,
) -> GpuResult<Image> {
    Image::new_2d(ctx, desc.width, desc.height, desc.format, usage, name)
}

/// Bytes per texel of the colour formats frames read back.
fn texel_bytes(format: vk::Format) -> GpuResult<u64> {
    Ok(match format {
        vk::Format::R32G32B32A32_SFLOAT => 16,
        vk::Format::R16G16B16A16_SFLOAT | vk::Format::R32G32_SFLOAT => 8,
        vk::Format::R8G8B8A8_UNORM
        | vk::Format::R8G8B8A8_SRGB
        | vk::Format::B8G8R8A8_UNORM
        | vk::Format::B8G8R8A8_SRGB
        | vk::Format::R32_SFLOAT
        | vk::Format::R16G16_UNORM
        | vk::Format::R16G16_SFLOAT => 4,
        other => {
            return Err(GpuError::Invalid(format!(
                "reading back {other:?} images is not supported"
            )))
        }
    })
}
