//! Shared by the GPU tests: a context with validation on whenever the layer is installed, the
//! skip-or-fail rule of VKRT_REQUIRE_GPU, and image statistics.
#![allow(dead_code)]

pub mod dot;

use std::sync::Arc;
use vkrt::gpu::context::{env_flag, validation_layer_available};
use vkrt::gpu::{Context, ContextOptions, GpuError, RayTracingPath};
use vkrt::render::{PathTracer, PathTracerSettings, SceneGpu};
use vkrt::scene::Scene;

/// A ray-query context for a test, or `None` (a reported skip) when there is no such device and
/// VKRT_REQUIRE_GPU is not set. With VKRT_REQUIRE_GPU=1 a missing device or a missing validation
/// layer fails the test, so a broken driver install cannot pass silently.
pub fn gpu(test: &str) -> Option<GpuTest> {
    let require = env_flag("VKRT_REQUIRE_GPU");
    let validation = validation_layer_available();
    if require && !validation {
        panic!("{test}: VKRT_REQUIRE_GPU=1 but VK_LAYER_KHRONOS_validation is not installed");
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
            if require {
                panic!("{test}: VKRT_REQUIRE_GPU=1 but no ray-tracing device: {e}");
            }
            println!("SKIP {test}: no ray-tracing device: {e}");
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

pub fn settings(width: u32, height: u32, max_depth: u32, seed: u32) -> PathTracerSettings {
    PathTracerSettings {
        width,
        height,
        max_depth,
        seed,
        ..Default::default()
    }
}

/// Renders `spp` samples per pixel and returns linear RGBA.
pub fn render(
    ctx: &Arc<Context>,
    scene: &Scene,
    settings: PathTracerSettings,
    spp: u32,
) -> Vec<f32> {
    let scene_gpu = Arc::new(SceneGpu::upload(ctx, scene).expect("scene upload"));
    let mut tracer = PathTracer::new(ctx, scene_gpu, &scene.camera, settings).expect("path tracer");
    let stats = tracer.render(spp, |_| {}).expect("render");
    assert_eq!(stats.invalid_samples, 0, "NaN/Inf samples");
    tracer.read_image().expect("readback")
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

/// Asserts that the image estimates `expected` in every colour channel: |mean - expected| must be
/// within `z` standard errors (measured), plus a relative 1e-5 for float32 accumulation error.
pub fn assert_converges_to(rgba: &[f32], expected: [f64; 3], z: f64, what: &str) {
    for (c, &want) in expected.iter().enumerate() {
        let (mean, se) = mean_and_standard_error(rgba, c);
        let tolerance = z * se + 1e-5 * want.abs() + 1e-7;
        println!("{what} channel {c}: mean {mean:.6} expected {want:.6} (se {se:.2e}, tolerance {tolerance:.2e})");
        assert!(
            (mean - want).abs() <= tolerance,
            "{what} channel {c}: mean {mean} differs from expected {want} by {:.3e} > {tolerance:.3e} ({:.1} standard errors)",
            (mean - want).abs(),
            (mean - want).abs() / se.max(1e-30)
        );
    }
}
