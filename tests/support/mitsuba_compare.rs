//! vkrt against Mitsuba 3 on the same glTF (tests/glass_mitsuba.rs, tests/anisotropy_mitsuba.rs):
//! the scene loaded from tests/data/<folder>/, both renderers' images as means of two
//! independent halves, so each pixel's variance is estimated by (a - b)^2 / 4 for both. Blocks
//! of 8 x 8 pixels are compared per channel by z = (vkrt - Mitsuba) / sqrt(var_vkrt +
//! var_mitsuba), at a family-wise 1% over the blocks (Sidak), and their sum of z^2 against
//! chi-square.
#![allow(dead_code)]

use crate::common::stats::{gamma_q, sidak};
use std::path::PathBuf;
use std::sync::Arc;
use vkrt::output::read_exr;
use vkrt::render::{Backend, SceneGpu};
use vkrt::scene::gltf::{load, LoadOptions};
use vkrt::scene::{Environment, Scene};
use vkrt::session::{Progressive, RenderSettings};
use vkrt::shaders::Shader;

pub const WIDTH: u32 = 64;
pub const HEIGHT: u32 = 48;
const BLOCK: u32 = 8;

fn data(folder: &str, name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(folder)
        .join(name)
}

/// tests/data/<folder>/<file>, lit by its emitters alone, as `vkrt render` does for a file with
/// an emitter brighter than 1.
pub fn scene(folder: &str, file: &str) -> Scene {
    let mut scene = load(
        &data(folder, file),
        &LoadOptions {
            camera: None,
            aspect: WIDTH as f32 / HEIGHT as f32,
            ..LoadOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    scene.environment = Environment::None;
    scene
}

/// Two independent halves of `spp` samples each, RGB per pixel.
pub fn vkrt_halves(
    ctx: &Arc<vkrt::gpu::Context>,
    scene: &Scene,
    raygen: &'static Shader,
    depth: u32,
    spp: u32,
) -> [Vec<f64>; 2] {
    let settings = RenderSettings {
        backend: Backend::Pipeline,
        raygen_override: Some(raygen),
        width: WIDTH,
        height: HEIGHT,
        max_depth: depth,
        seed: 77,
        ..Default::default()
    };
    let gpu_scene = Arc::new(SceneGpu::upload(ctx, scene).expect("upload"));
    let mut t = Progressive::new(ctx, gpu_scene, &scene.camera, settings).expect("path tracer");
    let read = |t: &mut Progressive| -> Vec<f64> {
        let stats = t.render(spp, |_| {}).expect("render");
        assert_eq!(stats.invalid_samples, 0, "NaN/Inf samples");
        let rgba = t.read_image().expect("readback");
        rgba.chunks_exact(4)
            .flat_map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect()
    };
    let first = read(&mut t);
    // The running mean after 2 spp-blocks; the second block is 2 mean - first (disjoint
    // sample indices: independent numbers).
    let both = read(&mut t);
    let second = both.iter().zip(&first).map(|(m, a)| 2.0 * m - a).collect();
    [first, second]
}

pub fn mitsuba_halves(folder: &str) -> [Vec<f64>; 2] {
    ["mitsuba_half_a.exr", "mitsuba_half_b.exr"].map(|f| {
        let (w, h, rgba, _) = read_exr(&data(folder, f)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((w, h), (WIDTH, HEIGHT), "{f}");
        rgba.chunks_exact(4)
            .flat_map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect()
    })
}

pub struct Comparison {
    pub worst_z: f64,
    pub chi2_p: f64,
    pub blocks_rejected: usize,
    pub blocks: usize,
    pub mean_vkrt: [f64; 3],
    pub mean_mitsuba: [f64; 3],
    pub rel_mse: f64,
}

pub fn compare(v: &[Vec<f64>; 2], m: &[Vec<f64>; 2]) -> Comparison {
    let (bw, bh) = (WIDTH / BLOCK, HEIGHT / BLOCK);
    let blocks = (bw * bh * 3) as usize;
    let z_limit = {
        // Two-sided normal quantile of the Sidak-corrected level, by bisection on erfc.
        let alpha = sidak(0.01, blocks);
        let (mut lo, mut hi) = (0.0f64, 10.0f64);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if gamma_q(0.5, mid * mid / 2.0) > alpha {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let (mut worst_z, mut chi2, mut rejected) = (0.0f64, 0.0f64, 0usize);
    for by in 0..bh {
        for bx in 0..bw {
            for c in 0..3 {
                let (mut dv, mut dm, mut var) = (0.0, 0.0, 0.0);
                for y in by * BLOCK..(by + 1) * BLOCK {
                    for x in bx * BLOCK..(bx + 1) * BLOCK {
                        let i = 3 * (y * WIDTH + x) as usize + c;
                        dv += 0.5 * (v[0][i] + v[1][i]);
                        dm += 0.5 * (m[0][i] + m[1][i]);
                        var +=
                            (v[0][i] - v[1][i]).powi(2) / 4.0 + (m[0][i] - m[1][i]).powi(2) / 4.0;
                    }
                }
                let z = (dv - dm) / var.max(1e-30).sqrt();
                worst_z = worst_z.max(z.abs());
                chi2 += z * z;
                rejected += (z.abs() > z_limit) as usize;
            }
        }
    }
    let n = (WIDTH * HEIGHT) as usize;
    let mean = |img: &[Vec<f64>; 2]| {
        let mut s = [0.0; 3];
        for i in 0..n {
            for c in 0..3 {
                s[c] += 0.5 * (img[0][3 * i + c] + img[1][3 * i + c]) / n as f64;
            }
        }
        s
    };
    let rel_mse = (0..3 * n)
        .map(|i| {
            let (a, b) = (0.5 * (v[0][i] + v[1][i]), 0.5 * (m[0][i] + m[1][i]));
            (a - b).powi(2) / (b * b + 1e-2)
        })
        .sum::<f64>()
        / (3 * n) as f64;
    Comparison {
        worst_z,
        chi2_p: gamma_q(blocks as f64 / 2.0, chi2 / 2.0),
        blocks_rejected: rejected,
        blocks,
        mean_vkrt: mean(v),
        mean_mitsuba: mean(m),
        rel_mse,
    }
}

pub fn report(what: &str, c: &Comparison) {
    println!(
        "{what}: mean vkrt {:.4?} Mitsuba {:.4?}, relMSE {:.2e}, worst |z| {:.2}, {} of {} blocks rejected, chi-square p {:.2e}",
        c.mean_vkrt, c.mean_mitsuba, c.rel_mse, c.worst_z, c.blocks_rejected, c.blocks, c.chi2_p
    );
}

/// tests/data/<folder>/<file> rendered by vkrt through `raygen` (2 x 1024 spp, so vkrt's noise
/// dominates Mitsuba's 2 x 16384) agrees with Mitsuba's halves there, block by block and in
/// chi-square, and through `planted` (2 x 128 spp: a planted defect needs far fewer samples to
/// be seen) does not.
pub fn assert_agrees_and_planted_does_not(
    gpu: &crate::common::GpuTest,
    folder: &str,
    file: &str,
    depth: u32,
    raygen: &'static Shader,
    planted: (&'static Shader, &str),
) {
    let scene = scene(folder, file);
    let mitsuba = mitsuba_halves(folder);
    let vkrt = vkrt_halves(&gpu.ctx, &scene, raygen, depth, 1024);
    let c = compare(&vkrt, &mitsuba);
    report("vkrt (separable G) vs Mitsuba", &c);
    let wrong = vkrt_halves(&gpu.ctx, &scene, planted.0, depth, 128);
    let p = compare(&wrong, &mitsuba);
    report(&format!("planted ({}) vs Mitsuba", planted.1), &p);
    gpu.assert_no_validation_messages();
    assert!(
        c.blocks_rejected == 0 && c.chi2_p > 1e-3,
        "vkrt and Mitsuba disagree: {} blocks beyond the limit, chi-square p {}",
        c.blocks_rejected,
        c.chi2_p
    );
    assert!(
        p.blocks_rejected > 0,
        "the comparison passed the planted defect ({})",
        planted.1
    );
}
