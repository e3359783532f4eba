//! Shared by the GPU tests: a context with validation on whenever the layer is installed, the
//! skip-or-fail rule of `strict` (CI=true or VKRT_REQUIRE_GPU=1), and image statistics.
#![allow(dead_code)]

pub mod cli;
pub mod compute;
pub mod dot;
pub use vkrt::compare::stats;
#[path = "../support/strict.rs"]
pub mod strict;

use std::sync::Arc;
use vkrt::gpu::context::validation_layer_available;
use vkrt::gpu::{Context, ContextOptions, GpuError, RayTracingPath};
use vkrt::render::SceneGpu;
use vkrt::scene::Scene;
use vkrt::session::{Progressive, RenderSettings};

/// A ray-query context for a test, or `None` (a reported skip) when there is no such device.
/// Where the suite must run (`strict::must_run`: CI=true or VKRT_REQUIRE_GPU=1) a missing device
/// or a missing validation layer fails the test instead, so a broken driver install cannot pass
/// silently.
pub fn gpu(test: &str) -> Option<GpuTest> {
    let require = strict::must_run();
    let validation = validation_layer_available();
    if require && !validation {
        panic!(
            "{test}: CI=true or VKRT_REQUIRE_GPU=1, but VK_LAYER_KHRONOS_validation is not installed \
             (scripts/setup.sh installs it)"
        );
    }
    let options = ContextOptions {
        validation,
        device_index: None,
        require: Some(RayTracingPath::RayQuery),
        ..Default::default()
    };
    match Context::new(&options) {
        Ok(ctx) => Some(GpuTest { ctx }),
        Err(e @ (GpuError::NoSuitableDevice(_) | GpuError::Loading(_))) => {
            strict::skip_or_fail(test, &format!("no ray-tracing device: {e}"));
            None
        }
        Err(e) => panic!("{test}: cannot create a Vulkan context: {e}"),
    }
}

/// Fails the test if the validation layer said anything while it ran.
pub struct GpuTest {
    pub ctx: Arc<Context>,
}

impl GpuTest {
    pub fn assert_no_validation_messages(&self) {
        let messages = self.ctx.validation_messages();
        assert!(
            messages.is_empty(),
            "{} validation messages:\n{}",
            messages.len(),
            messages.join("\n")
        );
    }
}

impl Drop for GpuTest {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            self.assert_no_validation_messages();
        }
    }
}

pub fn settings(width: u32, height: u32, max_depth: u32, seed: u32) -> RenderSettings {
    RenderSettings {
        width,
        height,
        max_depth,
        seed,
        ..Default::default()
    }
}

/// Renders `spp` samples per pixel and returns linear RGBA.
pub fn render(ctx: &Arc<Context>, scene: &Scene, settings: RenderSettings, spp: u32) -> Vec<f32> {
    let scene_gpu = Arc::new(SceneGpu::upload(ctx, scene).expect("scene upload"));
    let mut tracer =
        Progressive::new(ctx, scene_gpu, &scene.camera, settings).expect("path tracer");
    let stats = tracer.render(spp, |_| {}).expect("render");
    assert_eq!(stats.invalid_samples, 0, "NaN/Inf samples");
    tracer.read_image().expect("readback")
}

/// Per-pixel luminance of `blocks` independent estimates of `spp` samples each. They come from
/// one path tracer (building a ray-tracing pipeline costs lavapipe seconds): the running mean
/// after block k and after block k-1 give block k's own mean, and blocks use disjoint sample
/// indices, so their random numbers are independent.
pub fn luminance_blocks(
    ctx: &Arc<vkrt::gpu::Context>,
    scene: &Scene,
    s: RenderSettings,
    blocks: u32,
    spp: u32,
) -> Vec<Vec<f64>> {
    let gpu_scene = Arc::new(SceneGpu::upload(ctx, scene).expect("upload"));
    let mut t = Progressive::new(ctx, gpu_scene, &scene.camera, s).expect("path tracer");
    let lum = |p: &[f32]| 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
    let mut previous: Option<Vec<f64>> = None;
    let mut out = Vec::new();
    for k in 1..=blocks {
        let stats = t.render(spp, |_| {}).expect("render");
        assert_eq!(stats.invalid_samples, 0, "NaN/Inf samples");
        let mean: Vec<f64> = t
            .read_image()
            .expect("readback")
            .chunks_exact(4)
            .map(lum)
            .collect();
        let (n, m) = (f64::from(k * spp), f64::from((k - 1) * spp));
        let block = match &previous {
            None => mean.clone(),
            Some(prev) => mean
                .iter()
                .zip(prev)
                .map(|(now, before)| (n * now - m * before) / f64::from(spp))
                .collect(),
        };
        out.push(block);
        previous = Some(mean);
    }
    out
}

pub fn mean_var(samples: &[f64]) -> (f64, f64) {
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let var = samples.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var)
}

/// Pixels whose means over the blocks of `a` and `b` differ (Welch's t-test, Sidak-corrected
/// to family-wise level `alpha` over all pixels), and the pixel count.
pub fn pixels_that_differ(a: &[Vec<f64>], b: &[Vec<f64>], alpha: f64) -> (usize, usize) {
    let pixels = a[0].len();
    let level = stats::sidak(alpha, pixels);
    let mut rejected = 0;
    for p in 0..pixels {
        let xa: Vec<f64> = a.iter().map(|r| r[p]).collect();
        let xb: Vec<f64> = b.iter().map(|r| r[p]).collect();
        let (ma, va) = mean_var(&xa);
        let (mb, vb) = mean_var(&xb);
        if stats::welch_p(ma, va, xa.len() as f64, mb, vb, xb.len() as f64) < level {
            rejected += 1;
        }
    }
    (rejected, pixels)
}

/// Mean of one channel over all pixels and the standard error of that mean, from the spread of
/// the per-pixel estimates (pixels are independent estimates of the same value).
pub fn mean_and_standard_error(rgba: &[f32], channel: usize) -> (f64, f64) {
    let values: Vec<f64> = rgba.chunks_exact(4).map(|p| p[channel] as f64).collect();
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Whether the image estimates `expected` in channel `c`: |mean - expected| within `z` standard
/// errors (measured), plus a relative 1e-5 for float32 accumulation error. Err says by how much
/// it misses.
pub fn converges_in_channel(rgba: &[f32], c: usize, want: f64, z: f64) -> Result<String, String> {
    let (mean, se) = mean_and_standard_error(rgba, c);
    let tolerance = z * se + 1e-5 * want.abs() + 1e-7;
    let report =
        format!("mean {mean:.6} expected {want:.6} (se {se:.2e}, tolerance {tolerance:.2e})");
    if (mean - want).abs() <= tolerance {
        Ok(report)
    } else {
        Err(format!(
            "mean {mean} differs from expected {want} by {:.3e} > {tolerance:.3e} ({:.1} standard errors)",
            (mean - want).abs(),
            (mean - want).abs() / se.max(1e-30)
        ))
    }
}

/// The bias the convergence helper must always be able to see: a closed form off by 2%.
pub const PLANTED_BIAS: f64 = 0.02;

/// Asserts that the image estimates `expected` in every colour channel (see
/// `converges_in_channel`), and that the same pixels reject an expectation 2% too high and 2%
/// too low in every channel where it is not zero: a check that would also pass a renderer off
/// by 2% has too few samples, and fails here instead of passing silently.
pub fn assert_converges_to(rgba: &[f32], expected: [f64; 3], z: f64, what: &str) {
    for (c, &want) in expected.iter().enumerate() {
        match converges_in_channel(rgba, c, want, z) {
            Ok(report) => println!("{what} channel {c}: {report}"),
            Err(e) => panic!("{what} channel {c}: {e}"),
        }
        if want == 0.0 {
            continue;
        }
        for planted in [want * (1.0 + PLANTED_BIAS), want * (1.0 - PLANTED_BIAS)] {
            assert!(
                converges_in_channel(rgba, c, planted, z).is_err(),
                "{what} channel {c}: the check also accepts {planted:.6}, {}% off the closed form {want:.6}: too few samples to see a 2% bias",
                PLANTED_BIAS * 100.0
            );
        }
    }
}

/// The largest per-byte difference between two 8-bit images of the same size (GPU encodings
/// against their CPU references).
pub fn worst_byte_difference(a: &[u8], b: &[u8]) -> u8 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0)
}

/// A uniform number in [0, 1) from a 64-bit LCG (Knuth's MMIX constants): the tests' scenes
/// and points are made from fixed seeds.
pub fn lcg(state: &mut u64) -> f32 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 40) as f32 / (1u64 << 24) as f32
}

/// What `tracer` has rendered, as `vkrt compare` reads a render's EXR (`RenderSettings::aov`).
pub fn estimate(tracer: &mut Progressive, name: &str) -> vkrt::compare::Estimate {
    tracer.read_estimate(name).expect("estimate")
}
