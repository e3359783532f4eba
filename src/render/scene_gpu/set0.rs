//! The scene's set 0: every binding of lib/scene.glsl by name, and the bindless textures as one
//! group that starts at element 0 (materials index the array directly). It is written once, when
//! the scene is uploaded, and never again, so every frame runtime of the scene binds the same
//! set: the viewer's, a session's and a test's runtimes share one copy.

use super::textures::TextureSet;
use super::SceneGpu;
use crate::gpu::accel::AccelerationStructure;
use crate::gpu::descriptors::{BoundSet, Descriptor, StaticDescriptors};
use crate::gpu::memory::{Buffer, Image};
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::sampler::Sampler;
use crate::gpu::uniforms::UniformBinding;
use crate::gpu::{Context, GpuError, GpuResult};
use ash::vk;
use std::sync::Arc;

/// What set 0 names, borrowed while the scene is being put together.
pub struct SceneSetParts<'s> {
    pub frame: &'s Buffer,
    pub tlas: &'s AccelerationStructure,
    pub vertices: &'s Buffer,
    pub indices: &'s Buffer,
    pub geometries: &'s Buffer,
    pub materials: &'s Buffer,
    pub lights: &'s Buffer,
    pub light_nodes: &'s Buffer,
    pub environment_map: &'s Image,
    pub environment_sampler: &'s Sampler,
    pub environment_distribution: &'s Buffer,
    pub textures: &'s TextureSet,
}

impl SceneSetParts<'_> {
    /// Set 0's scene bindings by their names in lib/scene.glsl (all but the bindless
    /// `textures`, which go in as a descriptor group).
    fn descriptors(&self) -> Vec<(&'static str, Descriptor)> {
        let buffer = |b: &Buffer| Descriptor::StorageBuffer(b.descriptor());
        vec![
            (
                "frame",
                Descriptor::Uniform(UniformBinding {
                    buffer: self.frame.raw,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }),
            ),
            ("tlas", Descriptor::Accel(self.tlas.raw)),
            ("Vertices", buffer(self.vertices)),
            ("Indices", buffer(self.indices)),
            ("Geometries", buffer(self.geometries)),
            ("Materials", buffer(self.materials)),
            ("Lights", buffer(self.lights)),
            (
                "environment_map",
                Descriptor::Sampled(
                    self.environment_map.view,
                    self.environment_sampler.raw,
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                ),
            ),
            ("EnvDistribution", buffer(self.environment_distribution)),
            ("LightNodes", buffer(self.light_nodes)),
        ]
    }
}

/// The scene's set 0, written once.
pub struct SceneSet {
    /// Kept for its descriptor pool and set; never written after `new`.
    _set: StaticDescriptors,
    /// What it was written with (but the bindless textures).
    descriptors: Vec<(&'static str, Descriptor)>,
    bound: BoundSet,
    layout: vk::DescriptorSetLayout,
}

impl SceneSet {
    pub fn new(ctx: &Arc<Context>, parts: &SceneSetParts<'_>) -> GpuResult<SceneSet> {
        let layout = PipelineLayout::from_reflection(ctx, &super::layout::scene_only())?;
        let mut set = StaticDescriptors::new(ctx, &layout, 0, "scene set")?;
        let descriptors = parts.descriptors();
        set.write(&descriptors)?;
        if !parts.textures.descriptors.is_empty() {
            let group = set.push_group(&parts.textures.descriptors, None)?;
            if set.range(group).map(|r| r.start) != Some(0) {
                return Err(GpuError::Invalid(
                    "the scene's textures must be the first bindless group".into(),
                ));
            }
        }
        // One generation for the set's whole life: frames of any runtime bind it as it is.
        let bound = set.bind(0);
        Ok(SceneSet {
            _set: set,
            descriptors,
            bound,
            layout: layout.set_layouts[0],
        })
    }

    /// Set 0 for pipelines of `layout`, which must be the scene's (`layout::impose`).
    pub fn bind(&self, layout: &PipelineLayout) -> GpuResult<BoundSet> {
        if layout.set_layouts.first() != Some(&self.layout) {
            return Err(GpuError::Invalid(format!(
                "a pipeline whose set 0 is not the scene's layout binds the scene set (its \
                 set 0 has {} bindings; make its layout with render::scene_gpu::layout::impose)",
                layout.sets.first().map_or(0, Vec::len)
            )));
        }
        Ok(self.bound)
    }
}

impl SceneGpu {
    /// Set 0's scene bindings by name, as the scene set holds them (a test writes them into a
    /// set of its own).
    pub fn set0_descriptors(&self) -> Vec<(&'static str, Descriptor)> {
        self.set0.descriptors.clone()
    }
}
