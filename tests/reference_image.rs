//! The path tracer gives the same image, bit for bit, as the code before the render graph
//! (issue 5): tests/data/*.exr were rendered by the pre-graph path tracer (main at dacf937, one
//! in-place running-mean dispatch per sample) on lavapipe, and every later version must match
//! them exactly. Lavapipe is deterministic on one machine (same LLVM, same CPU features); on
//! another device or driver the references would have to be regenerated, which
//! `VKRT_WRITE_REFERENCE=1` does (only ever do that with code known to be right): that run writes
//! the files and fails ("golden rewritten; rerun without VKRT_WRITE_REFERENCE"); any value but
//! exactly `1` is an error (tests/support/golden.rs).

mod common;
#[path = "support/golden.rs"]
mod golden;

use common::{gpu, settings};
use std::path::PathBuf;
use std::sync::Arc;
use vkrt::output::{read_exr, write_exr, ImageMeta};
use vkrt::render::{PathTracer, SceneGpu};
use vkrt::scene::{builtin, Scene};

const SIZE: u32 = 32;
const SPP: u32 = 8;
const DEPTH: u32 = 8;
const SEED: u32 = 7;

const WRITE: &str = "VKRT_WRITE_REFERENCE";

fn reference(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(format!("{name}_{SIZE}x{SIZE}_{SPP}spp_seed{SEED}.exr"))
}

fn check(test: &str, scene: Scene, samples_per_dispatch: u32) {
    let mode = golden::mode(WRITE);
    let Some(gpu) = gpu(test) else {
        return;
    };
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &scene).expect("upload"));
    let mut s = settings(SIZE, SIZE, DEPTH, SEED);
    s.samples_per_dispatch = samples_per_dispatch;
    // The references were rendered with independent numbers; that sampler stays bit-exact.
    s.sampler = vkrt::render::SamplerKind::Independent;
    let mut tracer = PathTracer::new(&gpu.ctx, scene_gpu, &scene.camera, s).expect("tracer");
    tracer.render(SPP, |_| {}).expect("render");
    let rgba = tracer.read_image().expect("read");
    let counts = tracer.read_sample_counts().expect("counts");
    assert!(
        counts.iter().all(|&c| c == SPP as f32),
        "every pixel accepted {SPP} samples"
    );
    let path = reference(&scene.name);
    if mode == golden::Mode::Rewrite {
        let meta = ImageMeta {
            sampler: "independent".into(),
            spp: SPP,
            seed: SEED,
            scene: scene.name.clone(),
            max_depth: DEPTH,
            denoiser: String::new(),
            attributes: Vec::new(),
        };
        // The EXR header's attribute order varies from run to run (the exr crate keeps them in
        // a HashMap), so the file is only rewritten when its pixels would change: an identical
        // regeneration leaves no diff behind.
        let same = read_exr(&path).is_ok_and(|(w, h, old, _)| {
            (w, h) == (SIZE, SIZE)
                && old.len() == rgba.len()
                && old
                    .iter()
                    .zip(&rgba)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
        });
        if same {
            golden::rewritten(WRITE, &path, "pixels unchanged, file left as it was");
        }
        write_exr(&path, SIZE, SIZE, &rgba, &meta).expect("write reference");
        golden::rewritten(WRITE, &path, "pixels changed, review them");
    }
    let (w, h, want, _) = read_exr(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((w, h), (SIZE, SIZE));
    let differing: Vec<usize> = (0..want.len())
        .filter(|&i| want[i].to_bits() != rgba[i].to_bits())
        .collect();
    assert!(
        differing.is_empty(),
        "{test}: {} of {} values differ from {} (first at float {}: {} vs {})",
        differing.len(),
        want.len(),
        path.display(),
        differing[0],
        rgba[differing[0]],
        want[differing[0]]
    );
}

#[test]
fn cornell_box_matches_the_pre_graph_reference() {
    check(
        "cornell_box_matches_the_pre_graph_reference",
        builtin::cornell_box(),
        1,
    );
}

/// The analytic white furnace (a closed emitting sphere), glTF-free.
#[test]
fn furnace_matches_the_pre_graph_reference() {
    check(
        "furnace_matches_the_pre_graph_reference",
        builtin::by_name("furnace").expect("built-in furnace"),
        1,
    );
}

/// Several samples per dispatch fold into the running mean together: the accumulate pass must
/// do that arithmetic exactly as the old in-place shader did.
#[test]
fn cornell_box_with_three_samples_per_dispatch_matches_its_reference() {
    let mut scene = builtin::cornell_box();
    scene.name = "cornell_spd3".into();
    check(
        "cornell_box_with_three_samples_per_dispatch_matches_its_reference",
        scene,
        3,
    );
}
