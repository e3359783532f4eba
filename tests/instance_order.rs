//! The TLAS build takes its instances along a Morton curve (render/scene_gpu/instance_order.rs): lavapipe
//! builds in input order, so a scattered scene in its own order traces many times slower. The
//! sort must change nothing but speed: each instance keeps its custom index, the row of its
//! geometry, material and lights.
//!
//! A cloud of 3000 scattered instances of four meshes (each its own colour and shape) renders
//! bit for bit the same image with the sorted TLAS as with the unsorted one. The sort really
//! reorders them (it is far from the identity), and the comparison sees an instance that found
//! another's row: the same cloud with the meshes turned by one renders differently.

use crate::common;

use common::{gpu, settings};
use std::sync::Arc;
use vkrt::render::scene_gpu::tlas_order;
use vkrt::render::{InstanceOrder, SamplerKind, SceneGpu, UploadOptions};
use vkrt::scene::builtin::scattered_instances;
use vkrt::scene::Scene;
use vkrt::session::Progressive;

const COUNT: u32 = 3000;
const WIDTH: u32 = 48;
const HEIGHT: u32 = 40;
const SPP: u32 = 4;

fn render(ctx: &Arc<vkrt::gpu::Context>, scene: &Scene, order: InstanceOrder) -> (Vec<f32>, u64) {
    let options = UploadOptions {
        instance_order: order,
        ..Default::default()
    };
    let scene_gpu = Arc::new(SceneGpu::upload_with(ctx, scene, &options).expect("scene upload"));
    let mut s = settings(WIDTH, HEIGHT, 2, 11);
    // The goldens' sampler: bit-exact arithmetic is the point here.
    s.sampler = SamplerKind::Independent;
    let mut tracer = Progressive::new(ctx, scene_gpu, &scene.camera, s).expect("path tracer");
    let stats = tracer.render(SPP, |_| {}).expect("render");
    (tracer.read_image().expect("readback"), stats.rays)
}

#[test]
fn sorting_the_instances_changes_nothing_but_their_build_order() {
    let scene = scattered_instances(COUNT, 3);
    let order = tlas_order(&scene, InstanceOrder::Morton);
    let mut seen = order.clone();
    seen.sort_unstable();
    assert_eq!(
        seen,
        (0..COUNT as usize).collect::<Vec<_>>(),
        "a permutation"
    );
    let in_place = order.iter().enumerate().filter(|&(k, &i)| k == i).count();
    assert!(
        in_place < COUNT as usize / 50,
        "{in_place} of {COUNT} instances kept their place: the scene should start unsorted"
    );
    assert_eq!(
        tlas_order(&scene, InstanceOrder::Input),
        (0..COUNT as usize).collect::<Vec<_>>()
    );

    let Some(t) = gpu("sorting_the_instances_changes_nothing_but_their_build_order") else {
        return;
    };
    let (sorted, sorted_rays) = render(&t.ctx, &scene, InstanceOrder::Morton);
    let (unsorted, unsorted_rays) = render(&t.ctx, &scene, InstanceOrder::Input);
    // The cloud fills much of the picture (the sky alone is exactly 1).
    let covered = sorted
        .chunks_exact(4)
        .filter(|p| p[..3].iter().any(|&c| c < 0.999))
        .count();
    println!("{covered} of {} pixels see an instance", WIDTH * HEIGHT);
    assert!(
        covered > (WIDTH * HEIGHT / 4) as usize,
        "{covered} pixels see an instance"
    );
    let differ = |a: &[f32], b: &[f32]| {
        a.chunks_exact(4)
            .zip(b.chunks_exact(4))
            .filter(|(x, y)| x.iter().zip(*y).any(|(p, q)| p.to_bits() != q.to_bits()))
            .count()
    };
    assert_eq!(sorted_rays, unsorted_rays, "the same paths");
    assert_eq!(
        differ(&sorted, &unsorted),
        0,
        "the sorted TLAS renders another image than the unsorted one"
    );

    // The control: every instance showing the next mesh (another row's colour and shape), as an
    // instance whose custom index moved with the sort would.
    let mut turned = scene.clone();
    for inst in &mut turned.instances {
        inst.mesh = (inst.mesh + 1) % turned.meshes.len() as u32;
    }
    let (wrong, _) = render(&t.ctx, &turned, InstanceOrder::Morton);
    let wrong_pixels = differ(&sorted, &wrong);
    println!("the turned meshes change {wrong_pixels} pixels");
    assert!(wrong_pixels > covered / 2, "{wrong_pixels} pixels changed");
}
