//! The render graph's executor and the per-frame managers on the device (lavapipe), each test
//! under the validation layer with synchronization validation: a hazard report fails it.
//! - transients with disjoint lifetimes alias one allocation and keep their contents apart;
//!   pooled across frames, a second frame allocates nothing;
//! - the path tracer's graph: the GPU tonemap matches the CPU one within 1/255, frames in
//!   flight change no bit, the DOT of its graph parses;
//! - uniform ring versions and growth, static uniforms' gathered upload, static descriptor
//!   groups with compaction into a new generation.

use crate::common;

use ash::vk;
use common::{gpu, settings};
use std::sync::Arc;
use vkrt::gpu::alloc::Versioned;
use vkrt::gpu::descriptors::{DynamicDescriptors, StaticDescriptors};
use vkrt::gpu::frames::Frames;
use vkrt::gpu::memory::{Buffer, Image, Location};
use vkrt::gpu::pipeline::ComputePipeline;
use vkrt::gpu::sampler::{Sampler, SamplerDesc};
use vkrt::gpu::uniforms::{DynamicUniforms, StaticUniforms};
use vkrt::graph::*;
use vkrt::render::compose::Compose;
use vkrt::render::runtime::{FrameRuntime, HostKey};
use vkrt::render::techniques::pathtrace::{PathTrace, TraceConfig};
use vkrt::render::{Backend, SceneGpu};
use vkrt::scene::builtin;
use vkrt::session::Progressive;

/// clear t1 -> copy t1 to b1 -> (after b1) clear t2 -> copy t2 to b2, where t1 (RGBA32F) and t2
/// (RGBA8) have disjoint lifetimes and so share memory.
fn aliasing_graph(b1_size: u64, b2_size: u64) -> (Graph, [ResourceId; 4]) {
    let mut g = Graph::new();
    let t1 = g.transient_image(
        "t1",
        ImageDesc::new_2d(16, 16, vk::Format::R32G32B32A32_SFLOAT),
    );
    let t2 = g.transient_image("t2", ImageDesc::new_2d(16, 16, vk::Format::R8G8B8A8_UNORM));
    let host = |size| ImportedBuffer {
        size,
        initial: ResourceState::idle(vk::ImageLayout::UNDEFINED),
        final_state: Some(FinalState {
            layout: vk::ImageLayout::UNDEFINED,
            sync: Sync::new(vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
        }),
    };
    let b1 = g.import_buffer("b1", host(b1_size));
    let b2 = g.import_buffer("b2", host(b2_size));
    g.pass("clear t1", PassKind::Transfer)
        .image(t1, Access::TransferDst);
    g.pass("copy t1", PassKind::Transfer)
        .image(t1, Access::TransferSrc)
        .buffer(b1, Access::TransferDst);
    // Reading b1 orders this pass after the copy, so t1 is dead when t2 is born.
    g.pass("clear t2", PassKind::Transfer)
        .buffer(b1, Access::TransferSrc)
        .image(t2, Access::TransferDst);
    g.pass("copy t2", PassKind::Transfer)
        .image(t2, Access::TransferSrc)
        .buffer(b2, Access::TransferDst);
    (g, [t1.0, t2.0, b1.0, b2.0])
}

#[test]
fn aliased_transients_share_memory_keep_their_contents_and_are_pooled() {
    let Some(gpu) = gpu("aliased_transients_share_memory_keep_their_contents_and_are_pooled")
    else {
        return;
    };
    let ctx = &gpu.ctx;
    let b1 = Buffer::new(
        ctx,
        16 * 16 * 16,
        vk::BufferUsageFlags::TRANSFER_DST | vk::BufferUsageFlags::TRANSFER_SRC,
        Location::Readback,
        "b1",
    )
    .unwrap();
    let b2 = Buffer::new(
        ctx,
        16 * 16 * 4,
        vk::BufferUsageFlags::TRANSFER_DST,
        Location::Readback,
        "b2",
    )
    .unwrap();
    let (g, [t1, t2, rb1, rb2]) = aliasing_graph(b1.size, b2.size);
    let mut executor = Executor::new(ctx);
    let plan = executor.compile(&g).unwrap();
    assert_eq!(plan.groups.len(), 1, "t1 and t2 alias one allocation");
    assert!(plan.memory.allocated < plan.memory.physical);
    let mut frames = Frames::new(ctx, 2, "alias test").unwrap();
    let mut descriptors = DynamicDescriptors::new(ctx, 2, 16);
    let mut imports = Imports::default();
    imports
        .buffer(BufferId(rb1), &b1)
        .buffer(BufferId(rb2), &b2);
    let mut reports = Vec::new();
    for round in 0..3u32 {
        let start = frames.begin().unwrap();
        descriptors
            .begin_frame(start.frame, start.completed)
            .unwrap();
        let value = 0.2 * (round + 1) as f32;
        let report = executor
            .execute(
                &plan,
                start.cmd,
                start.frame,
                &imports,
                &mut descriptors,
                &mut frames,
                |pass, pc| {
                    let name = pc.name().to_string();
                    match name.as_str() {
                        "clear t1" => pc.clear_color(ImageId(t1), [value, 2.0, 3.0, 4.0])?,
                        "clear t2" => pc.clear_color(ImageId(t2), [0.0, value, 1.0, 1.0])?,
                        "copy t1" => pc.copy_image_to_buffer(ImageId(t1), BufferId(rb1))?,
                        _ => pc.copy_image_to_buffer(ImageId(t2), BufferId(rb2))?,
                    }
                    let _ = pass;
                    Ok(())
                },
            )
            .unwrap();
        let frame = frames.submit().unwrap();
        frames.wait(frame).unwrap();
        let a: Vec<f32> = b1.read(0, 16 * 16 * 4).unwrap();
        assert!(
            a.chunks_exact(4).all(|p| p == [value, 2.0, 3.0, 4.0]),
            "round {round}: t1 {:?}",
            &a[..4]
        );
        let b: Vec<u8> = b2.read(0, 16 * 16 * 4).unwrap();
        let v8 = (value * 255.0).round() as u8;
        assert!(
            b.chunks_exact(4).all(|p| p == [0, v8, 255, 255]),
            "round {round}: t2 {:?}",
            &b[..4]
        );
        reports.push(report);
    }
    assert_eq!(reports[0].groups_created, 1);
    assert_eq!(
        reports[1].groups_created, 0,
        "the second frame takes the pooled group"
    );
    assert_eq!(reports[0].passes, 4);
    assert_eq!(
        reports[0].barrier_calls as usize,
        plan.batches.iter().filter(|b| !b.is_empty()).count()
    );
}

fn cornell_tracer(
    ctx: &Arc<vkrt::gpu::Context>,
    size: u32,
    frames_in_flight: usize,
) -> Progressive {
    let scene = builtin::cornell_box();
    let scene_gpu = Arc::new(SceneGpu::upload(ctx, &scene).expect("upload"));
    let mut s = settings(size, size, 8, 3);
    s.frames_in_flight = frames_in_flight;
    // One dispatch per submission: many frames, so several are really in flight.
    s.target_submission = std::time::Duration::ZERO;
    Progressive::new(ctx, scene_gpu, &scene.camera, s).expect("tracer")
}

#[test]
fn gpu_tonemap_matches_the_cpu_one_within_one_step() {
    let Some(gpu) = gpu("gpu_tonemap_matches_the_cpu_one_within_one_step") else {
        return;
    };
    let mut tracer = cornell_tracer(&gpu.ctx, 32, 2);
    tracer.render(4, |_| {}).unwrap();
    let rgba = tracer.read_image().unwrap();
    let gpu_bytes = tracer.read_tonemapped().unwrap();
    let cpu_bytes = vkrt::output::tonemap_to_rgba8(&rgba);
    assert_eq!(gpu_bytes.len(), cpu_bytes.len());
    let worst = |reference: &[u8]| common::worst_byte_difference(&gpu_bytes, reference);
    // Both round to the nearest of 255 steps from pow() results a few ulps apart.
    let real = worst(&cpu_bytes);
    assert!(real <= 1, "GPU and CPU tonemaps differ by {real}/255");
    // The Cornell box's light is brighter than 1: the highlight compression ran.
    assert!(rgba.chunks_exact(4).any(|p| p[0] > 1.0));
    // Negative controls on the same bytes: the sRGB encoding without the tonemap, and the
    // tonemap with red and blue swapped, are both far outside one step.
    let no_tonemap = vkrt::output::srgb_rgba8(&rgba);
    let swapped: Vec<u8> = cpu_bytes
        .chunks_exact(4)
        .flat_map(|p| [p[2], p[1], p[0], p[3]])
        .collect();
    let (a, b) = (worst(&no_tonemap), worst(&swapped));
    println!(
        "GPU vs CPU tonemap: {real}/255; vs no tonemap {a}/255; vs red and blue swapped {b}/255"
    );
    assert!(
        a > 8 && b > 8,
        "the comparison cannot tell a missing tonemap ({a}) or swapped channels ({b})"
    );
}

#[test]
fn frames_in_flight_change_no_bit_and_count_every_ray() {
    let Some(gpu) = gpu("frames_in_flight_change_no_bit_and_count_every_ray") else {
        return;
    };
    let mut results = Vec::new();
    for n in [1, 2, 3] {
        let mut t = cornell_tracer(&gpu.ctx, 24, n);
        let mut calls = Vec::new();
        let stats = t.render(7, |done| calls.push(done)).unwrap();
        assert_eq!(stats.samples_per_pixel, 7);
        assert_eq!(stats.submissions, 7, "one dispatch per submission");
        assert_eq!(
            calls,
            (1..=7).collect::<Vec<_>>(),
            "progress after each frame"
        );
        let bits: Vec<u32> = t
            .read_image()
            .unwrap()
            .iter()
            .map(|v| v.to_bits())
            .collect();
        results.push((bits, stats.rays));
    }
    for (bits, rays) in &results[1..] {
        assert!(*bits == results[0].0, "frames in flight changed the image");
        assert_eq!(*rays, results[0].1, "ray counts differ");
    }
    assert!(results[0].1 > 24 * 24 * 7);
}

/// The path-traced chain (`Compose::path_traced`) of one frame of three dispatches: with its
/// picture read back, the picture aliases the sample images' memory (dispatches two apart share
/// one image); without, the display pass is culled and the frame copies only its counters.
#[test]
fn the_path_tracer_graph_dumps_as_dot_and_aliases_its_transients() {
    let Some(gpu) = gpu("the_path_tracer_graph_dumps_as_dot_and_aliases_its_transients") else {
        return;
    };
    let ctx = &gpu.ctx;
    let scene = builtin::cornell_box();
    let scene_gpu = Arc::new(SceneGpu::upload(ctx, &scene).expect("upload"));
    let features = scene_gpu.features;
    let mut runtime = FrameRuntime::new(ctx, scene_gpu, 2, "graph test").expect("runtime");
    let backend = Backend::Auto.resolve(ctx).expect("backend");
    let config = TraceConfig {
        backend,
        features,
        aov: false,
        adaptive: None,
        raygen: None,
        adaptive_fold: None,
    };
    let mut pt = PathTrace::new(ctx, &config, &scene.camera, 16, 16).expect("pt");
    let mut compose = Compose::new(ctx).expect("compose");
    let s = settings(16, 16, 8, 3);
    let dispatches: Vec<_> = (0..3).map(|k| s.params(k, 1)).collect();
    const PICTURE: HostKey<u8> = HostKey::new("picture");
    for read_picture in [true, false] {
        let mut frame = runtime.begin().unwrap();
        let declared = compose
            .path_traced(&mut frame, &mut pt, &dispatches, false)
            .and_then(|out| match read_picture {
                true => frame.read_back("readback", PICTURE, out.picture).map(Some),
                false => Ok(None),
            });
        let submitted = frame.submit().unwrap();
        declared.unwrap();
        let report = submitted.report;
        let dot = runtime.graph_dot().unwrap();
        let parsed = common::dot::parse(&dot);
        let has = |pass: &str| {
            (parsed.nodes.values())
                .filter(|(_, c)| c.as_deref().is_some_and(|c| c.starts_with("cluster_level")))
                .any(|(a, _)| a.get("label").is_some_and(|l| l.starts_with(pass)))
        };
        for pass in [
            "clear counters",
            "trace 0",
            "accumulate 0",
            "trace 2",
            "accumulate 2",
        ] {
            assert!(has(pass), "no node for pass {pass}");
        }
        assert!(report.barrier_calls as usize <= report.levels + 1);
        if read_picture {
            // The first frame: clear counters and the accumulation, three traces and
            // accumulates, display, readback.
            assert_eq!(report.passes, 10, "{report:?}");
            assert!(has("display") && has("readback"));
            assert!(
                report.memory.allocated < report.memory.physical,
                "the picture and the samples do not share memory: {report:?}"
            );
            assert_eq!(
                submitted.host_bytes,
                std::mem::size_of::<vkrt::render::gpu_types::PathTraceStats>() as u64 + 16 * 16 * 4
            );
        } else {
            assert_eq!(
                report.passes, 7,
                "the display pass is not culled: {report:?}"
            );
            assert!(!has("display"));
            assert_eq!(
                submitted.host_bytes,
                std::mem::size_of::<vkrt::render::gpu_types::PathTraceStats>() as u64,
                "only the counters leave the GPU"
            );
        }
    }
    // The techniques' pipelines go before the runtime: its frames must be done.
    runtime.wait_all().unwrap();
    gpu.assert_no_validation_messages();
}

#[test]
fn uniform_ring_uploads_a_value_once_per_frame_and_grows_over_frames_in_flight() {
    let Some(gpu) =
        gpu("uniform_ring_uploads_a_value_once_per_frame_and_grows_over_frames_in_flight")
    else {
        return;
    };
    let align = gpu.ctx.limits.min_uniform_buffer_offset_alignment;
    let mut ring = DynamicUniforms::new(&gpu.ctx, align * 4);
    let mut v = Versioned::new(1, [1.0f32; 4]);
    ring.begin_frame(0, None);
    let a = ring.push(&v).unwrap();
    let b = ring.push(&v).unwrap();
    assert_eq!(a, b, "an unchanged value is bound where it was uploaded");
    assert_eq!(ring.stats(), (1, 1));
    v.set([2.0; 4]);
    let c = ring.push(&v).unwrap();
    assert_ne!(c.offset, a.offset);
    assert_eq!(c.offset % align, 0);
    // Nothing completes: the ring must grow rather than overwrite frames in flight.
    let before = ring.capacity();
    for frame in 1..6 {
        ring.begin_frame(frame, None);
        v.set([frame as f32; 4]);
        ring.push(&v).unwrap();
    }
    assert!(ring.capacity() > before);
    ring.begin_frame(6, Some(5));
    assert!(ring.capacity() <= before * 8);
}

#[test]
fn static_uniforms_upload_with_one_staging_copy() {
    let Some(gpu) = gpu("static_uniforms_upload_with_one_staging_copy") else {
        return;
    };
    let ctx = &gpu.ctx;
    let mut statics = StaticUniforms::new(ctx, 4096);
    let a = statics.allocate(&[1u32, 2, 3, 4], "a").unwrap();
    let b = statics.allocate(&[5u32, 6, 7, 8], "b").unwrap();
    let (ba, bb) = (statics.binding(a).unwrap(), statics.binding(b).unwrap());
    assert_eq!(ba.buffer, bb.buffer, "one block");
    let out = Buffer::new(
        ctx,
        32,
        vk::BufferUsageFlags::TRANSFER_DST,
        Location::Readback,
        "out",
    )
    .unwrap();
    let mut frames = Frames::new(ctx, 2, "static uniform test").unwrap();
    let start = frames.begin().unwrap();
    assert!(statics.flush(start.cmd, &mut frames).unwrap());
    assert_eq!(
        frames.deferred_len(),
        1,
        "the staging buffer waits for the frame"
    );
    // SAFETY: test recording; the barrier orders the upload before the copy out.
    unsafe {
        let barrier = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::COPY)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)];
        ctx.device.cmd_pipeline_barrier2(
            start.cmd,
            &vk::DependencyInfo::default().memory_barriers(&barrier),
        );
        for (i, u) in [ba, bb].iter().enumerate() {
            ctx.device.cmd_copy_buffer(
                start.cmd,
                u.buffer,
                out.raw,
                &[vk::BufferCopy {
                    src_offset: u.offset,
                    dst_offset: 16 * i as u64,
                    size: 16,
                }],
            );
        }
        let barrier = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)];
        ctx.device.cmd_pipeline_barrier2(
            start.cmd,
            &vk::DependencyInfo::default().memory_barriers(&barrier),
        );
    }
    let frame = frames.submit().unwrap();
    frames.wait(frame).unwrap();
    assert_eq!(frames.deferred_len(), 0);
    assert_eq!(out.read::<u32>(0, 8).unwrap(), [1, 2, 3, 4, 5, 6, 7, 8]);
    assert!(
        !statics.flush(start.cmd, &mut frames).unwrap(),
        "nothing left to upload"
    );
}

#[test]
fn static_descriptor_groups_compact_into_a_new_generation_after_frames_finish() {
    let Some(gpu) =
        gpu("static_descriptor_groups_compact_into_a_new_generation_after_frames_finish")
    else {
        return;
    };
    let ctx = &gpu.ctx;
    let shader = &vkrt::shaders::PATHTRACE_TRACE_COMP;
    let pipeline = ComputePipeline::new(ctx, shader.spirv, &shader.layout, shader.path).unwrap();
    let sampler = Sampler::new(
        ctx,
        &SamplerDesc {
            mag_filter: vk::Filter::LINEAR,
            min_filter: vk::Filter::LINEAR,
            mipmap_mode: vk::SamplerMipmapMode::LINEAR,
            use_mips: false,
            address_u: vk::SamplerAddressMode::REPEAT,
            address_v: vk::SamplerAddressMode::REPEAT,
        },
        "test sampler",
    )
    .unwrap();
    let images: Vec<Image> = (0..5)
        .map(|i| {
            Image::new_2d(
                ctx,
                4,
                4,
                vk::Format::R8G8B8A8_UNORM,
                vk::ImageUsageFlags::SAMPLED,
                &format!("texture {i}"),
            )
            .unwrap()
        })
        .collect();
    let pairs: Vec<(vk::ImageView, vk::Sampler)> =
        images.iter().map(|i| (i.view, sampler.raw)).collect();
    let mut set = StaticDescriptors::new(ctx, &pipeline.layout, 0, "scene set").unwrap();
    let first = set.push_group(&pairs[..2], None).unwrap();
    let second = set.push_group(&pairs[2..], None).unwrap();
    assert_eq!(set.range(second), Some(2..5));
    // A frame binds generation 0 and is in flight.
    let mut frames = Frames::new(ctx, 2, "group test").unwrap();
    let start = frames.begin().unwrap();
    set.bind(start.frame);
    let frame = frames.submit().unwrap();
    set.remove_group(first).unwrap();
    assert_eq!(set.holes(), 2);
    set.compact().unwrap();
    assert_eq!(set.range(second), Some(0..3), "packed down");
    assert_eq!(
        set.live_generations(),
        2,
        "the old copy waits for its frame"
    );
    // A push while nothing binds the new copy writes it in place.
    let third = set.push_group(&pairs[..1], Some(frame)).unwrap();
    assert_eq!(set.range(third), Some(3..4));
    assert_eq!(set.generation().0, 1);
    frames.wait(frame).unwrap();
    set.retire(frame);
    assert_eq!(set.live_generations(), 1);
    // Bound by a frame in flight, the next push copies first instead of writing a pending set.
    let start = frames.begin().unwrap();
    set.bind(start.frame);
    let pending = frames.submit().unwrap();
    set.push_group(&pairs[1..2], Some(frame)).unwrap();
    assert_eq!(set.generation().0, 2);
    frames.wait(pending).unwrap();
    set.retire(pending);
    assert_eq!(set.live_generations(), 1);
}
