//! The same scene, seed and sample count give the same image bit for bit, however the samples
//! are split into submissions; another seed gives another image.

use crate::common;

use common::{gpu, settings};
use std::sync::Arc;
use std::time::Duration;
use vkrt::render::SceneGpu;
use vkrt::scene::builtin;
use vkrt::session::Progressive;

fn bits(rgba: &[f32]) -> Vec<u32> {
    rgba.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn same_seed_same_bits_other_seed_other_image() {
    let Some(gpu) = gpu("same_seed_same_bits_other_seed_other_image") else {
        return;
    };
    let scene = builtin::cornell_box();
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &scene).expect("upload"));
    let run = |seed: u32, chunks: &[u32], batch_time: Duration| {
        let mut s = settings(32, 32, 8, seed);
        s.target_submission = batch_time;
        let mut t =
            Progressive::new(&gpu.ctx, scene_gpu.clone(), &scene.camera, s).expect("tracer");
        for &c in chunks {
            t.render(c, |_| {}).expect("render");
        }
        bits(&t.read_image().expect("read"))
    };
    let a = run(1, &[8], Duration::from_millis(100));
    let b = run(1, &[8], Duration::from_millis(100));
    assert!(a == b, "two renders with the same seed differ");
    // Split into calls and into one-dispatch submissions: still the same bits.
    let c = run(1, &[3, 5], Duration::ZERO);
    assert!(a == c, "splitting the samples changed the image");
    let d = run(2, &[8], Duration::from_millis(100));
    let differing = a.iter().zip(&d).filter(|(x, y)| x != y).count();
    assert!(
        differing > a.len() / 2,
        "seed 2 changed only {differing} of {} values",
        a.len()
    );
}
