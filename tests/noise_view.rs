//! The viewer's false-colour noise view (post/noise_view.comp, a display pass composed by
//! `Compose::path_traced_noise`) against its CPU twin `noise_view::colour`: a few samples of the
//! Cornell box, then the picture and the state it was made from read back in one frame. Negative
//! controls: the same comparison with the absolute rather than the relative error, and with the
//! sample variance over n instead of n - 1, is far off.

use crate::common;
use std::sync::Arc;
use vkrt::render::compose::Compose;
use vkrt::render::gpu_types::PathTraceParams;
use vkrt::render::runtime::{FrameRuntime, HostKey};
use vkrt::render::techniques::noise_view::{colour, relative_error};
use vkrt::render::techniques::pathtrace::{PathTrace, TraceConfig, AOV_IMAGES};
use vkrt::render::{Backend, SceneGpu};

const SIZE: u32 = 24;
const PICTURE: HostKey<u8> = HostKey::new("picture");
const ACCUMULATION: HostKey<f32> = HostKey::new("accumulation");
const MOMENTS: HostKey<f32> = HostKey::new("moments");

/// Pixels whose 8-bit colour differs from `expected` by more than 1/255 in some channel.
fn mismatches(picture: &[u8], expected: &[[f32; 3]]) -> usize {
    (picture.chunks_exact(4).zip(expected))
        .filter(|(p, e)| (0..3).any(|c| (p[c] as f32 - e[c] * 255.0).abs() > 1.0))
        .count()
}

#[test]
fn the_noise_view_shows_each_pixels_relative_error_as_its_cpu_twin_does() {
    let Some(gpu) =
        common::gpu("the_noise_view_shows_each_pixels_relative_error_as_its_cpu_twin_does")
    else {
        return;
    };
    let ctx = &gpu.ctx;
    let mut scene = vkrt::scene::builtin::cornell_box();
    scene.sort_triangles(vkrt::scene::triangle_order::TriangleOrder::default());
    let scene_gpu = Arc::new(SceneGpu::upload(ctx, &scene).expect("upload"));
    let features = scene_gpu.features;
    let mut runtime = FrameRuntime::new(ctx, scene_gpu, 2, "noise view").expect("runtime");
    let backend = Backend::Auto.resolve(ctx).expect("backend");
    let config = TraceConfig {
        backend,
        features,
        aov: true,
        adaptive: None,
        raygen: None,
        adaptive_fold: None,
    };
    let mut pt = PathTrace::new(ctx, &config, &scene.camera, SIZE, SIZE).expect("path tracer");
    let mut compose = Compose::new(ctx).expect("compose");
    let params = |sample_index| PathTraceParams {
        sample_index,
        samples_per_dispatch: 2,
        seed: 7,
        max_depth: 4,
        clamp_radiance: 0.0,
        vndf_variant: 1,
        sampler_kind: 0,
        light_sampler: 0,
    };
    let dispatches: Vec<PathTraceParams> = (0..3).map(|k| params(2 * k)).collect();
    let mut frame = runtime.begin().expect("begin");
    let reads = compose
        .path_traced_noise(&mut frame, &mut pt, &dispatches)
        .and_then(|out| {
            let moments = out.path.and_then(|p| p.aovs).expect("AOVs")[3];
            frame.read_back_all("readback", |r| {
                Ok((
                    r.add(PICTURE, out.picture)?,
                    r.add(ACCUMULATION, out.linear)?,
                    r.add(MOMENTS, moments)?,
                ))
            })
        });
    frame.submit().expect("submit");
    let (picture, accumulation, moments) = reads.expect("declared");
    let picture = runtime.read(&picture).expect("picture");
    let accumulation = runtime.read(&accumulation).expect("accumulation");
    let moments = runtime.read(&moments).expect("moments");
    assert_eq!(
        AOV_IMAGES[3].0, "aov moments",
        "the fourth AOV is the moments"
    );

    let texels = |v: &[f32]| -> Vec<[f32; 4]> {
        v.chunks_exact(4)
            .map(|t| [t[0], t[1], t[2], t[3]])
            .collect()
    };
    let (acc, m2) = (texels(&accumulation), texels(&moments));
    let rgb = |m: &[f32; 4]| [m[0], m[1], m[2]];
    let expected: Vec<[f32; 3]> = (acc.iter().zip(&m2))
        .map(|(a, m)| colour(relative_error(*a, rgb(m))))
        .collect();
    let bad = mismatches(&picture, &expected);
    // Controls: the absolute error, and the variance over n (not n - 1).
    let absolute: Vec<[f32; 3]> = (acc.iter().zip(&m2))
        .map(|(a, m)| {
            let mean = (a[0] + a[1] + a[2]) as f64 / 3.0;
            colour(relative_error(*a, rgb(m)).map(|r| r * mean))
        })
        .collect();
    let over_n: Vec<[f32; 3]> = (acc.iter().zip(&m2))
        .map(|(a, m)| {
            let n = a[3] as f64;
            colour(relative_error(*a, rgb(m)).map(|r| r * ((n - 1.0) / n).sqrt()))
        })
        .collect();
    let (bad_absolute, bad_over_n) = (
        mismatches(&picture, &absolute),
        mismatches(&picture, &over_n),
    );
    let pixels = (SIZE * SIZE) as usize;
    println!(
        "noise view vs CPU twin: {bad} of {pixels} pixels off by > 1/255; absolute error {bad_absolute}, variance over n {bad_over_n}"
    );
    assert_eq!(bad, 0, "the GPU's noise view differs from its CPU twin");
    assert!(
        bad_absolute > pixels / 4,
        "the absolute-error control passes: {bad_absolute}"
    );
    assert!(
        bad_over_n > pixels / 4,
        "the n-variance control passes: {bad_over_n}"
    );
    runtime.wait_all().expect("wait");
    gpu.assert_no_validation_messages();
}
