//! One compute dispatch of a test shader that writes `vec4`s into a storage buffer (set 2,
//! binding 0) under push constants `params`, waited for and read back: how the sampling tests
//! draw numbers with the renderer's own GLSL.

use ash::vk;
use std::sync::Arc;
use vkrt::gpu::commands::{memory_barrier, one_shot, Access};
use vkrt::gpu::descriptors::DescriptorSet;
use vkrt::gpu::memory::{Buffer, Location};
use vkrt::gpu::pipeline::ComputePipeline;
use vkrt::gpu::Context;
use vkrt::shaders::Shader;

/// A test shader's pipeline, made once (pipeline creation dominates a small dispatch on
/// lavapipe) and dispatched many times.
pub struct Program {
    ctx: Arc<Context>,
    pipeline: ComputePipeline,
}

impl Program {
    pub fn new(ctx: &Arc<Context>, shader: &Shader) -> Program {
        let pipeline =
            ComputePipeline::new(ctx, shader.spirv, &shader.layout, shader.path).expect("pipeline");
        Program {
            ctx: ctx.clone(),
            pipeline,
        }
    }

    /// `count` invocations (workgroups of the shader's reflected size in x).
    pub fn draw<P: bytemuck::Pod>(&self, params: &P, count: u32) -> Vec<[f32; 4]> {
        let (ctx, pipeline) = (&self.ctx, &self.pipeline);
        let buffer = Buffer::new(
            ctx,
            count as u64 * 16,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Location::Readback,
            "test points",
        )
        .expect("buffer");
        let set = DescriptorSet::new(ctx, &pipeline.layout, 2, "test points set").expect("set");
        set.write_buffer(0, &buffer).expect("write");
        let groups = count.div_ceil(pipeline.workgroup_size[0].max(1));
        one_shot(ctx, |cmd| unsafe {
            ctx.device
                .cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
            ctx.device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                pipeline.layout.raw,
                2,
                &[set.raw],
                &[],
            );
            ctx.device.cmd_push_constants(
                cmd,
                pipeline.layout.raw,
                pipeline.layout.push_stages,
                0,
                bytemuck::bytes_of(params),
            );
            ctx.device.cmd_dispatch(cmd, groups, 1, 1);
            memory_barrier(ctx, cmd, Access::COMPUTE_WRITE, Access::HOST_READ);
        })
        .expect("dispatch");
        buffer.read(0, count as usize).expect("read")
    }
}

/// One dispatch of `shader`: `count` invocations under `params`.
pub fn draw_vec4s<P: bytemuck::Pod>(
    ctx: &Arc<Context>,
    shader: &Shader,
    params: &P,
    count: u32,
) -> Vec<[f32; 4]> {
    Program::new(ctx, shader).draw(params, count)
}

/// One dispatch of `groups` workgroups of `pipeline` with `sets` bound (each at its own set
/// number) under push constants `params`, waited for, its writes visible to the host: how the
/// sampling tests that read the scene's own set 0 run their shaders.
pub fn dispatch_with_sets(
    ctx: &Arc<Context>,
    pipeline: &ComputePipeline,
    sets: &[&DescriptorSet],
    params: &[u8],
    groups: u32,
) {
    one_shot(ctx, |cmd| unsafe {
        let layout = pipeline.layout.raw;
        ctx.device
            .cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
        for set in sets {
            ctx.device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                layout,
                set.set,
                &[set.raw],
                &[],
            );
        }
        ctx.device
            .cmd_push_constants(cmd, layout, pipeline.layout.push_stages, 0, params);
        ctx.device.cmd_dispatch(cmd, groups, 1, 1);
        memory_barrier(ctx, cmd, Access::COMPUTE_WRITE, Access::HOST_READ);
    })
    .expect("dispatch");
}
