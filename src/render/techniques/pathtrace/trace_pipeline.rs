//! The pass that traces: a compute pipeline with ray queries or a ray-tracing pipeline
//! (`Backend`), for each of the three ray programs: the path tracer itself, its ray-logging twin
//! and the bare replay of logged rays (`vkrt bench --raw-rays`, raw_rays.rs).

use crate::gpu::pipeline::{ComputePipeline, PipelineLayout};
use crate::gpu::rt_pipeline::{RayTracingPipeline, RtGroup, RtStage};
use crate::gpu::specialization::Specialization;
use crate::gpu::{Context, GpuError, GpuResult};
use crate::graph::{PassId, PassPipeline, ShaderPass};
use crate::render::scene_gpu::layout::impose;
use crate::render::scene_gpu::SceneFeatures;
use crate::render::techniques::pathtrace::TraceConfig;
use crate::render::Backend;
use crate::shaders::{self, Shader};
use ash::vk;
use std::sync::Arc;

/// A trace pass's pipeline, of either kind.
pub enum TracePipeline {
    Query(ComputePipeline),
    Pipeline(RayTracingPipeline),
}

/// The stages of one ray-tracing pipeline: raygen, the miss shaders in SBT order, one triangle
/// hit group.
struct RtProgram<'s> {
    raygen: &'s Shader,
    misses: &'s [&'s Shader],
    closest: &'s Shader,
    any: Option<&'s Shader>,
}

impl TracePipeline {
    /// The path tracer as `config` asks: the AOVs written beside the samples (the same paths),
    /// adaptive sampling's skipping and half sums, specialized to the features (a scene's, or
    /// `SceneFeatures::ALL` for any scene), the test's raygen in place of the pipeline backend's.
    pub fn path_trace(ctx: &Arc<Context>, config: &TraceConfig) -> GpuResult<TracePipeline> {
        let spec = config.features.specialization();
        let raygen = config.raygen;
        let (rgen, comp) = match (config.aov, config.adaptive.is_some()) {
            (false, false) => (
                &shaders::PATHTRACE_TRACE_RGEN,
                &shaders::PATHTRACE_TRACE_COMP,
            ),
            (true, false) => (
                &shaders::PATHTRACE_TRACE_AOV_RGEN,
                &shaders::PATHTRACE_TRACE_AOV_COMP,
            ),
            (false, true) => (
                &shaders::PATHTRACE_TRACE_ADAPTIVE_RGEN,
                &shaders::PATHTRACE_TRACE_ADAPTIVE_COMP,
            ),
            (true, true) => (
                &shaders::PATHTRACE_TRACE_AOV_ADAPTIVE_RGEN,
                &shaders::PATHTRACE_TRACE_AOV_ADAPTIVE_COMP,
            ),
        };
        match config.backend {
            Backend::Pipeline => TracePipeline::pipeline(
                ctx,
                &RtProgram {
                    raygen: raygen.unwrap_or(rgen),
                    ..PATH_TRACE_STAGES
                },
                &spec,
            ),
            _ => TracePipeline::query(ctx, comp, &spec),
        }
    }

    /// The path tracer with the ray log on: the same paths, every ray written down.
    pub fn record(
        ctx: &Arc<Context>,
        backend: Backend,
        features: &SceneFeatures,
    ) -> GpuResult<TracePipeline> {
        let spec = features.specialization();
        match backend {
            Backend::Pipeline => TracePipeline::pipeline(
                ctx,
                &RtProgram {
                    raygen: &shaders::PATHTRACE_RECORD_RGEN,
                    ..PATH_TRACE_STAGES
                },
                &spec,
            ),
            _ => TracePipeline::query(ctx, &shaders::PATHTRACE_RECORD_COMP, &spec),
        }
    }

    /// The logged rays traced again with nothing around them.
    pub fn raw_rays(ctx: &Arc<Context>, backend: Backend) -> GpuResult<TracePipeline> {
        match backend {
            Backend::Pipeline => TracePipeline::pipeline(
                ctx,
                &RtProgram {
                    raygen: &shaders::PATHTRACE_RAW_RAYS_RGEN,
                    misses: &[&shaders::PATHTRACE_RAW_RAYS_RMISS],
                    closest: &shaders::PATHTRACE_RAW_RAYS_RCHIT,
                    any: None,
                },
                &Specialization::default(),
            ),
            _ => TracePipeline::query(
                ctx,
                &shaders::PATHTRACE_RAW_RAYS_COMP,
                &Specialization::default(),
            ),
        }
    }

    fn query(ctx: &Arc<Context>, s: &Shader, spec: &Specialization) -> GpuResult<TracePipeline> {
        let layout = impose(&s.layout, s.path)?;
        Ok(TracePipeline::Query(ComputePipeline::specialized(
            ctx, s.spirv, &layout, s.path, spec,
        )?))
    }

    fn pipeline(
        ctx: &Arc<Context>,
        program: &RtProgram<'_>,
        spec: &Specialization,
    ) -> GpuResult<TracePipeline> {
        let mut shaders: Vec<(&Shader, vk::ShaderStageFlags)> =
            vec![(program.raygen, vk::ShaderStageFlags::RAYGEN_KHR)];
        shaders.extend(
            program
                .misses
                .iter()
                .map(|&m| (m, vk::ShaderStageFlags::MISS_KHR)),
        );
        let closest = shaders.len();
        shaders.push((program.closest, vk::ShaderStageFlags::CLOSEST_HIT_KHR));
        let any = program.any.map(|a| {
            shaders.push((a, vk::ShaderStageFlags::ANY_HIT_KHR));
            shaders.len() - 1
        });
        let stages: Vec<RtStage> = shaders
            .iter()
            .map(|&(s, stage)| RtStage {
                stage,
                spirv: s.spirv,
                name: s.path,
                layout: &s.layout,
            })
            .collect();
        let mut groups = vec![RtGroup::Raygen(0)];
        groups.extend((1..closest).map(RtGroup::Miss));
        groups.push(RtGroup::TrianglesHit {
            closest: Some(closest),
            any,
        });
        // The stages' layouts merged, as build.rs merges a folder's stages: a raygen swapped in
        // (a test's, the ray log's) brings its own bindings.
        let modules: Vec<(&str, &shader_reflect::Layout)> =
            shaders.iter().map(|(s, _)| (s.path, &s.layout)).collect();
        let merged = shader_reflect::merge(&modules)
            .map_err(|e| GpuError::Invalid(format!("{}: {e}", program.raygen.path)))?;
        let layout = impose(&merged, program.raygen.path)?;
        Ok(TracePipeline::Pipeline(RayTracingPipeline::new(
            ctx,
            &stages,
            &groups,
            &layout,
            program.raygen.path,
            spec,
        )?))
    }

    pub fn layout(&self) -> &PipelineLayout {
        match self {
            TracePipeline::Query(p) => &p.layout,
            TracePipeline::Pipeline(p) => &p.layout,
        }
    }

    pub fn pass(&self) -> PassPipeline<'_> {
        match self {
            TracePipeline::Query(p) => PassPipeline::Compute(p),
            TracePipeline::Pipeline(p) => PassPipeline::RayTracing(p),
        }
    }

    /// Launches `pass` (declared with `self.pass()`) over a `width` x `height` image: an 8x8
    /// workgroup dispatch or a ray launch.
    pub fn launch(&self, pass: ShaderPass<'_, '_>, width: u32, height: u32) -> GpuResult<PassId> {
        match self {
            TracePipeline::Query(_) => pass.dispatch_2d(width, height),
            TracePipeline::Pipeline(_) => pass.trace_rays(width, height),
        }
    }
}

/// The path tracer's miss shaders (camera/bounce, then shadow) and hit group; SBT order:
/// raygen, miss, miss, one triangle hit group.
const PATH_TRACE_STAGES: RtProgram<'static> = RtProgram {
    raygen: &shaders::PATHTRACE_TRACE_RGEN,
    misses: &[
        &shaders::PATHTRACE_TRACE_RMISS,
        &shaders::PATHTRACE_SHADOW_RMISS,
    ],
    closest: &shaders::PATHTRACE_TRACE_RCHIT,
    any: Some(&shaders::PATHTRACE_TRACE_RAHIT),
};
