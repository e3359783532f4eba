//! The upload's bounds (issue 19). Its transients: geometry streams through a staging buffer of
//! a fixed size, and BLASes build in batches under a scratch budget; neither may change what
//! arrives on the device (the streamed bytes read back whole, and a scene whose BLASes are built
//! one batch each renders bit for bit like one built in a single batch). And the device's
//! limits: an environment map larger than the device's images is an error naming it, before
//! Vulkan sees the extent.

use crate::common;

use ash::vk;
use common::gpu;
use std::sync::Arc;
use vkrt::gpu::accel::Compaction;
use vkrt::gpu::memory::{upload_buffer_in_chunks, Buffer, Location};
use vkrt::render::{SamplerKind, SceneGpu, UploadOptions};
use vkrt::scene::builtin::cornell_box;
use vkrt::scene::environment::{Environment, EnvironmentMap};
use vkrt::session::Progressive;

#[test]
fn streamed_uploads_through_a_small_staging_buffer_arrive_whole() {
    let Some(t) = gpu("streamed_uploads_through_a_small_staging_buffer_arrive_whole") else {
        return;
    };
    let ctx = &t.ctx;
    let count = 10_007usize;
    let data: Vec<u32> = (0..count as u32)
        .map(|i| i.wrapping_mul(2_654_435_761))
        .collect();
    // 1000-byte chunks (250 values) against pieces of 1 to 97 values: pieces straddle chunks.
    let buffer = upload_buffer_in_chunks(
        ctx,
        count,
        vk::BufferUsageFlags::TRANSFER_SRC,
        "streamed",
        1000,
        |emit| {
            let mut at = 0;
            let mut len = 1;
            while at < count {
                let end = (at + len).min(count);
                emit(&data[at..end])?;
                at = end;
                len = len % 97 + 1;
            }
            Ok(())
        },
    )
    .expect("streamed upload");
    let bytes = (count * 4) as u64;
    let readback = Buffer::new(
        ctx,
        bytes,
        vk::BufferUsageFlags::TRANSFER_DST,
        Location::Readback,
        "readback",
    )
    .expect("readback buffer");
    vkrt::gpu::commands::one_shot(ctx, |cmd| {
        let region = [vk::BufferCopy {
            src_offset: 0,
            dst_offset: 0,
            size: bytes,
        }];
        // SAFETY: both buffers are valid and `bytes` long.
        unsafe {
            ctx.device
                .cmd_copy_buffer(cmd, buffer.raw, readback.raw, &region)
        };
    })
    .expect("copy back");
    let back: Vec<u32> = readback.read(0, count).expect("read back");
    let wrong = back.iter().zip(&data).filter(|(a, b)| a != b).count();
    assert_eq!(wrong, 0, "{wrong} of {count} values differ");

    // One value too many, or too few, is an error naming the buffer.
    for extra in [1usize, 0] {
        let n = count - 1 + extra * 2;
        let result = upload_buffer_in_chunks(
            ctx,
            count,
            vk::BufferUsageFlags::TRANSFER_SRC,
            "short or long",
            1000,
            |emit| emit(&vec![7u32; n]),
        );
        let e = result.err().expect("a wrong element count must fail");
        assert!(e.to_string().contains("short or long"), "{e}");
    }
    t.assert_no_validation_messages();
}

fn render(ctx: &Arc<vkrt::gpu::Context>, budget: u64, compaction: Compaction) -> Vec<f32> {
    let mut scene = cornell_box();
    scene.sort_triangles(vkrt::scene::triangle_order::TriangleOrder::default());
    let options = UploadOptions {
        blas_scratch_budget: budget,
        blas_compaction: compaction,
        ..Default::default()
    };
    let scene_gpu = Arc::new(SceneGpu::upload_with(ctx, &scene, &options).expect("upload"));
    let mut s = common::settings(40, 40, 2, 5);
    s.sampler = SamplerKind::Independent;
    let mut tracer = Progressive::new(ctx, scene_gpu, &scene.camera, s).expect("path tracer");
    tracer.render(4, |_| {}).expect("render");
    tracer.read_image().expect("readback")
}

#[test]
fn blases_built_one_batch_each_render_like_one_batch() {
    let Some(t) = gpu("blases_built_one_batch_each_render_like_one_batch") else {
        return;
    };
    let meshes = cornell_box().meshes.len();
    assert!(meshes >= 3, "the Cornell box has {meshes} meshes");
    // A budget of 0 puts every BLAS in a batch of its own, reusing one scratch buffer. Lavapipe
    // reports no saving from compaction, so by default nothing is copied there: `Always` makes
    // the copies, which must change nothing either.
    let alone = render(&t.ctx, 0, Compaction::WhereItSaves);
    let cases = [
        (
            "one batch",
            render(&t.ctx, u64::MAX, Compaction::WhereItSaves),
        ),
        (
            "compacted, one batch each",
            render(&t.ctx, 0, Compaction::Always),
        ),
        (
            "compacted, one batch",
            render(&t.ctx, u64::MAX, Compaction::Always),
        ),
    ];
    for (name, image) in &cases {
        let differ = alone
            .iter()
            .zip(image)
            .filter(|(a, b)| a.to_bits() != b.to_bits())
            .count();
        assert_eq!(
            differ, 0,
            "{differ} channels differ: {name} against one batch each"
        );
    }
    let lit = alone.chunks_exact(4).filter(|p| p[0] > 0.01).count();
    assert!(lit > 40 * 40 / 2, "only {lit} pixels lit");
    t.assert_no_validation_messages();
}

#[test]
fn an_environment_map_beyond_the_device_limit_is_an_error_naming_it() {
    let Some(t) = gpu("an_environment_map_beyond_the_device_limit_is_an_error_naming_it") else {
        return;
    };
    let max = t.ctx.limits.max_image_dimension_2d;
    let mut scene = cornell_box();
    scene.sort_triangles(vkrt::scene::triangle_order::TriangleOrder::default());
    for (width, height, texels) in [(max + 1, 1, max as usize + 1), (4, 2, 7)] {
        scene.environment = Environment::Map(EnvironmentMap {
            name: "made in code".into(),
            width,
            height,
            texels: vec![glam::Vec3::ONE; texels],
            rotation: 0.0,
        });
        let e = SceneGpu::upload(&t.ctx, &scene)
            .err()
            .expect("an oversized or short environment map must fail");
        let message = e.to_string();
        assert!(message.contains("environment map"), "{message}");
        println!("{message}");
    }
    t.assert_no_validation_messages();
}
