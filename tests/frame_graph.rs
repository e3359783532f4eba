//! A pass declared once on the frame graph (graph/frame_graph.rs): the graph access of each
//! binding follows from the shader's reflected descriptor type and read/write use, and a
//! declaration that does not match the shader's layout is an error when it is declared, naming
//! the pass, the shader and the binding, with nothing added to the graph. Pipelines need a
//! device; nothing here is recorded or submitted.

use crate::common;

use vkrt::gpu::pipeline::ComputePipeline;
use vkrt::gpu::uniforms::UniformBinding;
use vkrt::graph::{Access, FrameGraph, ImageDesc, ImageId, PassId, ResourceId};
use vkrt::render::scene_gpu::layout::impose;
use vkrt::shaders;

fn pipeline(ctx: &std::sync::Arc<vkrt::gpu::Context>, s: &shaders::Shader) -> ComputePipeline {
    let layout = impose(&s.layout, s.path).expect("scene layout");
    ComputePipeline::new(ctx, s.spirv, &layout, s.path).expect("pipeline")
}

fn uses(g: &FrameGraph<'_>, pass: PassId) -> Vec<(ResourceId, Access)> {
    g.declared()
        .pass_decl(pass)
        .uses
        .iter()
        .map(|u| (u.resource, u.access))
        .collect()
}

fn image(g: &mut FrameGraph<'_>, name: &str) -> ImageId {
    g.graph().transient_image(
        name,
        ImageDesc::new_2d(8, 8, ash::vk::Format::R32G32B32A32_SFLOAT),
    )
}

/// A uniform binding that is never bound to a device (declaration only).
const UNIFORM: UniformBinding = UniformBinding {
    buffer: ash::vk::Buffer::null(),
    offset: 0,
    range: 16,
};

#[test]
fn the_access_of_each_binding_follows_the_shaders_read_and_write_use() {
    let Some(gpu) =
        common::gpu("the_access_of_each_binding_follows_the_shaders_read_and_write_use")
    else {
        return;
    };
    let display = pipeline(&gpu.ctx, &shaders::POST_DISPLAY_COMP);
    let accumulate = pipeline(&gpu.ctx, &shaders::POST_ACCUMULATE_COMP);
    let mut g = FrameGraph::new();
    let (samples, acc, out) = (
        image(&mut g, "samples"),
        image(&mut g, "acc"),
        image(&mut g, "out"),
    );
    // accumulate.comp: `readonly image2D samples`, `image2D accumulation` (loads and stores).
    let a = g
        .compute("accumulate", &accumulate)
        .uniform("post", UNIFORM)
        .image("samples", samples)
        .image("accumulation", acc)
        .dispatch_2d(8, 8)
        .expect("declared");
    // display.comp: `readonly image2D linear_image`, `writeonly image2D display`.
    let t = g
        .compute("display", &display)
        .image("linear_image", acc)
        .image("display", out)
        .push(&[0u32; 2])
        .dispatch_2d(8, 8)
        .expect("declared");
    assert_eq!(
        uses(&g, a),
        [
            (samples.0, Access::StorageRead),
            (acc.0, Access::StorageReadWrite)
        ]
    );
    assert_eq!(
        uses(&g, t),
        [(acc.0, Access::StorageRead), (out.0, Access::StorageWrite)]
    );
    gpu.assert_no_validation_messages();
}

#[test]
fn a_scene_pass_reads_what_its_set_0_bindings_stand_for() {
    let Some(gpu) = common::gpu("a_scene_pass_reads_what_its_set_0_bindings_stand_for") else {
        return;
    };
    let trace = pipeline(&gpu.ctx, &shaders::AO_TRACE_COMP);
    let mut g = FrameGraph::new();
    let tlas = g.graph().import_accel(
        "tlas",
        vkrt::graph::ImportedBuffer {
            size: 0,
            initial: Default::default(),
            final_state: None,
        },
    );
    let buffers = g.graph().import_buffer(
        "scene buffers",
        vkrt::graph::ImportedBuffer {
            size: 0,
            initial: Default::default(),
            final_state: None,
        },
    );
    let set = vkrt::graph::StaticSet {
        bound: vkrt::graph::BoundSet {
            set: 0,
            raw: ash::vk::DescriptorSet::null(),
        },
        accel: Some(tlas),
        buffers: Some(buffers),
    };
    let (geometry, noise, raw) = (
        image(&mut g, "geo"),
        image(&mut g, "noise"),
        image(&mut g, "raw"),
    );
    let sampler = ash::vk::Sampler::null();
    let p = g
        .compute("ao trace", &trace)
        .static_set(set)
        .uniform("camera", UNIFORM)
        .uniform("ao_view", UNIFORM)
        .sampled("ao_geometry", geometry, sampler)
        .sampled("blue_noise", noise, sampler)
        .image("raw", raw)
        .dispatch_2d(8, 8)
        .expect("declared");
    let u = uses(&g, p);
    assert!(
        u.contains(&(tlas.0, Access::AccelerationStructureRead)),
        "{u:?}"
    );
    assert!(u.contains(&(buffers.0, Access::StorageRead)), "{u:?}");
    assert!(u.contains(&(buffers.0, Access::UniformRead)), "{u:?}");
    assert!(u.contains(&(geometry.0, Access::SampledRead)), "{u:?}");
    assert!(u.contains(&(raw.0, Access::StorageWrite)), "{u:?}");
    // The same set with no TLAS behind it cannot stand for the shader's acceleration structure.
    let broken = vkrt::graph::StaticSet { accel: None, ..set };
    let e = g
        .compute("ao trace again", &trace)
        .static_set(broken)
        .uniform("camera", UNIFORM)
        .uniform("ao_view", UNIFORM)
        .sampled("ao_geometry", geometry, sampler)
        .sampled("blue_noise", noise, sampler)
        .image("raw", raw)
        .dispatch_2d(8, 8)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("'ao trace again'") && e.contains("'tlas'"),
        "{e}"
    );
    gpu.assert_no_validation_messages();
}

#[test]
fn a_declaration_that_does_not_match_the_shader_is_an_error_naming_pass_shader_and_binding() {
    let Some(gpu) = common::gpu(
        "a_declaration_that_does_not_match_the_shader_is_an_error_naming_pass_shader_and_binding",
    ) else {
        return;
    };
    let accumulate = pipeline(&gpu.ctx, &shaders::POST_ACCUMULATE_COMP);
    let atrous = pipeline(&gpu.ctx, &shaders::AO_ATROUS_COMP);
    let mut g = FrameGraph::new();
    let (a, b) = (image(&mut g, "a"), image(&mut g, "b"));
    let before = g.declared().passes().len();
    let cases: Vec<(&str, String)> = vec![
        (
            "no binding named 'acumulation'",
            g.compute("accumulate", &accumulate)
                .uniform("post", UNIFORM)
                .image("accumulation", a)
                .image("acumulation", b)
                .dispatch_2d(8, 8)
                .unwrap_err()
                .to_string(),
        ),
        (
            "'post' is a uniform buffer in the shader, not a storage image",
            g.compute("accumulate", &accumulate)
                .image("post", a)
                .image("samples", a)
                .image("accumulation", b)
                .dispatch_2d(8, 8)
                .unwrap_err()
                .to_string(),
        ),
        (
            "'samples' is a storage image in the shader, not a sampled image",
            g.compute("accumulate", &accumulate)
                .uniform("post", UNIFORM)
                .sampled("samples", a, ash::vk::Sampler::null())
                .image("accumulation", b)
                .dispatch_2d(8, 8)
                .unwrap_err()
                .to_string(),
        ),
        (
            "'samples' is bound twice",
            g.compute("accumulate", &accumulate)
                .uniform("post", UNIFORM)
                .image("samples", a)
                .image("samples", a)
                .image("accumulation", b)
                .dispatch_2d(8, 8)
                .unwrap_err()
                .to_string(),
        ),
        (
            "left unbound: 'accumulation' (set 2, binding 1)",
            g.compute("accumulate", &accumulate)
                .uniform("post", UNIFORM)
                .image("samples", a)
                .dispatch_2d(8, 8)
                .unwrap_err()
                .to_string(),
        ),
        (
            "push constants of 8 bytes; the shader's block has 4",
            g.compute("accumulate", &atrous)
                .push(&[0u32; 2])
                .dispatch_2d(8, 8)
                .unwrap_err()
                .to_string(),
        ),
        (
            "the shader has no push constants",
            g.compute("accumulate", &accumulate)
                .uniform("post", UNIFORM)
                .image("samples", a)
                .image("accumulation", b)
                .push(&1u32)
                .dispatch_2d(8, 8)
                .unwrap_err()
                .to_string(),
        ),
        (
            "push constants are not given",
            g.compute("accumulate", &atrous)
                .uniform("camera", UNIFORM)
                .uniform("ao_view", UNIFORM)
                .sampled("source", a, ash::vk::Sampler::null())
                .sampled("history", a, ash::vk::Sampler::null())
                .sampled("ao_geometry", a, ash::vk::Sampler::null())
                .image("filtered", b)
                .dispatch_2d(8, 8)
                .unwrap_err()
                .to_string(),
        ),
    ];
    for (want, got) in &cases {
        assert!(got.contains("pass 'accumulate'"), "names the pass: {got}");
        assert!(
            got.contains("post/accumulate.comp") || got.contains("ao/atrous.comp"),
            "names the shader: {got}"
        );
        assert!(got.contains(want), "wanted `{want}` in: {got}");
    }
    assert_eq!(
        g.declared().passes().len(),
        before,
        "a pass with an error is not added"
    );
    gpu.assert_no_validation_messages();
}
