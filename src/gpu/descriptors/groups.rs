//! Static descriptor groups over `alloc::GroupStack`: one descriptor set whose runtime-sized
//! array (the bindless textures) holds groups pushed at scene load, next to fixed bindings (the
//! scene buffers) written once.
//!
//! A set a pending command buffer uses may not be written (there is no update-after-bind
//! here), so every change is made in a copy: removing a group only leaves a hole; a compaction,
//! or a push while the current copy is in flight, makes a new generation with the fixed
//! bindings and the live groups copied in (vkUpdateDescriptorSets copies, packed down), and
//! the old generation is released when the last frame that bound it completes.

use super::bind::{write_named, Descriptor};
use super::DescriptorSet;
use crate::gpu::alloc::{Generation, GroupId, GroupStack};
use crate::gpu::context::Context;
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::pipeline::{PipelineLayout, BINDLESS_MAX};
use ash::vk;
use std::ops::Range;
use std::sync::Arc;

/// A static descriptor set a pass binds whole, at its set index.
#[derive(Clone, Copy, Debug)]
pub struct BoundSet {
    pub set: u32,
    pub raw: vk::DescriptorSet,
}

pub struct StaticDescriptors {
    ctx: Arc<Context>,
    layout: PipelineLayout,
    set: u32,
    name: String,
    /// The runtime-sized array binding, if the set has one.
    array: Option<u32>,
    stack: GroupStack,
    current: DescriptorSet,
    old: Vec<(Generation, DescriptorSet)>,
    /// The last frame that bound the current generation.
    bound: Option<u64>,
    fixed_written: bool,
}

impl StaticDescriptors {
    pub fn new(
        ctx: &Arc<Context>,
        layout: &PipelineLayout,
        set: u32,
        name: &str,
    ) -> GpuResult<StaticDescriptors> {
        let current = DescriptorSet::new(ctx, layout, set, &format!("{name} (generation 0)"))?;
        let array = layout
            .sets
            .get(set as usize)
            .and_then(|keys| keys.iter().find(|k| k.count == 0))
            .map(|k| k.binding);
        Ok(StaticDescriptors {
            ctx: ctx.clone(),
            layout: layout.clone(),
            set,
            name: name.into(),
            array,
            stack: GroupStack::new(if array.is_some() { BINDLESS_MAX } else { 0 }),
            current,
            old: Vec::new(),
            bound: None,
            fixed_written: false,
        })
    }

    pub fn set_index(&self) -> u32 {
        self.set
    }

    /// The descriptor set layout the generations are allocated with.
    pub fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.layout.set_layouts[self.set as usize]
    }

    pub fn generation(&self) -> Generation {
        self.stack.generation()
    }

    fn in_flight(&self, completed: Option<u64>) -> bool {
        self.bound.is_some_and(|b| completed.is_none_or(|c| c < b))
    }

    /// Writes the fixed (non-array) bindings by name; all of them at once, before the set is
    /// first bound.
    pub fn write(&mut self, named: &[(&str, Descriptor)]) -> GpuResult<()> {
        if self.bound.is_some() {
            return Err(GpuError::Invalid(format!(
                "{}: fixed bindings are written once, before the first frame",
                self.name
            )));
        }
        write_named(
            &self.ctx,
            &self.layout,
            self.set,
            self.current.raw,
            &self.name,
            named,
        )?;
        self.fixed_written = true;
        Ok(())
    }

    /// Pushes a group of combined image samplers (SHADER_READ_ONLY_OPTIMAL) into the array;
    /// `completed` is the newest completed frame. If a frame in flight bound the current copy,
    /// a new generation is made first.
    pub fn push_group(
        &mut self,
        images: &[(vk::ImageView, vk::Sampler)],
        completed: Option<u64>,
    ) -> GpuResult<GroupId> {
        let binding = self.array.ok_or_else(|| {
            GpuError::Invalid(format!("{}: the set has no bindless array", self.name))
        })?;
        if self.in_flight(completed) {
            self.compact()?;
        }
        let id = self
            .stack
            .push(images.len() as u32)
            .map_err(|e| GpuError::Invalid(format!("{}: {e}", self.name)))?;
        let start = self.stack.range(id).map_or(0, |r| r.start);
        self.current.write_sampled_images(binding, start, images)?;
        Ok(id)
    }

    /// Removes a group; its elements stay a hole until `compact`.
    pub fn remove_group(&mut self, id: GroupId) -> GpuResult<()> {
        self.stack
            .remove(id)
            .map_err(|e| GpuError::Invalid(format!("{}: {e}", self.name)))
    }

    /// The array elements of a group in the current generation.
    pub fn range(&self, id: GroupId) -> Option<Range<u32>> {
        self.stack.range(id)
    }

    /// Elements lost to holes in the current generation.
    pub fn holes(&self) -> u32 {
        self.stack.holes()
    }

    /// Packs the live groups into a new generation; the old one is released by `retire` once
    /// the frames that bound it completed.
    pub fn compact(&mut self) -> GpuResult<()> {
        let next = self.stack.generation().0 + 1;
        let fresh = DescriptorSet::new(
            &self.ctx,
            &self.layout,
            self.set,
            &format!("{} (generation {next})", self.name),
        )?;
        let compaction = self.stack.compact();
        let mut copies = Vec::new();
        if self.fixed_written {
            for k in &self.layout.sets[self.set as usize] {
                if k.count > 0 {
                    copies.push(
                        vk::CopyDescriptorSet::default()
                            .src_set(self.current.raw)
                            .src_binding(k.binding)
                            .dst_set(fresh.raw)
                            .dst_binding(k.binding)
                            .descriptor_count(k.count),
                    );
                }
            }
        }
        if let Some(binding) = self.array {
            for m in compaction.moves.iter().filter(|m| m.len > 0) {
                copies.push(
                    vk::CopyDescriptorSet::default()
                        .src_set(self.current.raw)
                        .src_binding(binding)
                        .src_array_element(m.from)
                        .dst_set(fresh.raw)
                        .dst_binding(binding)
                        .dst_array_element(m.to)
                        .descriptor_count(m.len),
                );
            }
        }
        // SAFETY: the source elements were written; the fresh set is bound by nothing yet.
        unsafe { self.ctx.device.update_descriptor_sets(&[], &copies) };
        let old = std::mem::replace(&mut self.current, fresh);
        self.old.push((compaction.old, old));
        self.bound = None;
        Ok(())
    }

    /// The set frame `frame` binds (the current generation).
    pub fn bind(&mut self, frame: u64) -> BoundSet {
        self.stack.bind(frame);
        self.bound = Some(frame);
        BoundSet {
            set: self.set,
            raw: self.current.raw,
        }
    }

    /// Frames up to `completed` are done: releases the generations nothing uses any more.
    pub fn retire(&mut self, completed: u64) {
        let freed = self.stack.retire(completed);
        self.old.retain(|(g, _)| !freed.contains(g));
    }

    /// Generations alive, the current one included.
    pub fn live_generations(&self) -> usize {
        self.old.len() + 1
    }
}
