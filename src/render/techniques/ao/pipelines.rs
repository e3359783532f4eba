//! The AO technique's pipelines, one per pass, made from their reflected layouts.

use crate::gpu::graphics_pipeline::{GraphicsDesc, GraphicsPipeline, VertexAttribute};
use crate::gpu::pipeline::ComputePipeline;
use crate::gpu::{Context, GpuResult};
use crate::render::scene_gpu::layout::impose;
use crate::shaders;
use ash::vk;
use std::sync::Arc;

use super::formats::{ALBEDO_FORMAT, DEPTH_FORMAT, NORMAL_FORMAT, VELOCITY_FORMAT};

pub struct AoPipelines {
    pub gbuffer: GraphicsPipeline,
    pub prepare: ComputePipeline,
    pub trace: ComputePipeline,
    pub accumulate: ComputePipeline,
    pub temporal: ComputePipeline,
    pub spatial: ComputePipeline,
    pub atrous: ComputePipeline,
    pub resolve: ComputePipeline,
}

impl AoPipelines {
    pub fn new(ctx: &Arc<Context>) -> GpuResult<AoPipelines> {
        let attributes = [
            VertexAttribute {
                location: 0,
                format: vk::Format::R32G32B32A32_SFLOAT,
                offset: 0,
            },
            VertexAttribute {
                location: 1,
                format: vk::Format::R32G32B32A32_SFLOAT,
                offset: 16,
            },
            // GpuVertex::uv1 (set 0's u and v ride in the w of the first two).
            VertexAttribute {
                location: 2,
                format: vk::Format::R32G32B32A32_SFLOAT,
                offset: 48,
            },
        ];
        let gbuffer = GraphicsPipeline::new(
            ctx,
            shaders::AO_GBUFFER_VERT.spirv,
            shaders::AO_GBUFFER_FRAG.spirv,
            &impose(&shaders::AO_GBUFFER_PIPELINE, "ao/gbuffer")?,
            &GraphicsDesc {
                vertex_stride: std::mem::size_of::<crate::render::gpu_types::GpuVertex>() as u32,
                attributes: &attributes,
                color_formats: &[NORMAL_FORMAT, VELOCITY_FORMAT, ALBEDO_FORMAT],
                depth_format: Some(DEPTH_FORMAT),
                depth_compare: vk::CompareOp::GREATER,
                // Both sides are surfaces to AO (the normal is turned to face the camera).
                cull: vk::CullModeFlags::NONE,
                front_face: vk::FrontFace::COUNTER_CLOCKWISE,
            },
            "ao/gbuffer",
        )?;
        let compute = |s: &shaders::Shader| {
            ComputePipeline::new(ctx, s.spirv, &impose(&s.layout, s.path)?, s.path)
        };
        Ok(AoPipelines {
            gbuffer,
            prepare: compute(&shaders::AO_PREPARE_COMP)?,
            trace: compute(&shaders::AO_TRACE_COMP)?,
            accumulate: compute(&shaders::AO_ACCUMULATE_COMP)?,
            temporal: compute(&shaders::AO_TEMPORAL_COMP)?,
            spatial: compute(&shaders::AO_SPATIAL_COMP)?,
            atrous: compute(&shaders::AO_ATROUS_COMP)?,
            resolve: compute(&shaders::AO_RESOLVE_COMP)?,
        })
    }
}
