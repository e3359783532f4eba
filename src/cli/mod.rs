//! The `vkrt` subcommands, one module each, over the library: `args` holds the argument types;
//! this module holds what they share (usage errors, the device, the scene, validation).
//!
//! Errors here are `anyhow`; a mistake in the command line is a [`UsageError`], which `main`
//! turns into exit code 2.

pub mod args;
pub mod bench;
mod bench_denoise;
mod bench_lights;
mod bench_samplers;
pub mod cameras;
pub mod compare;
pub mod export;
pub mod info;
pub mod interrupt;
pub mod merge;
pub mod render;
mod render_frames;
mod render_pt;
mod report;
pub mod scene_info;
mod test_hold;
mod test_manifest;
mod test_report;
pub mod test_run;
pub mod view;

use anyhow::Context as _;
use args::{DeviceArgs, SceneArgs};
use std::sync::Arc;
use vkrt::gpu::{Context, ContextOptions};
use vkrt::render::{Backend, InstanceOrder, SceneGpu};
use vkrt::scene::load::{self, SceneOptions};
use vkrt::scene::triangle_order::TriangleOrder;
use vkrt::scene::Scene;

/// A mistake in the command line: exit code 2.
#[derive(Debug)]
pub struct UsageError(String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for UsageError {}

pub fn usage(msg: impl Into<String>) -> anyhow::Error {
    UsageError(msg.into()).into()
}

/// When the process started (the first call; `main` makes it first): `--time-limit` counts
/// the whole run, loading included, as a batch system's limit does.
pub fn process_start() -> std::time::Instant {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    *START.get_or_init(std::time::Instant::now)
}

/// The backend `backend` means on `ctx`; one the device lacks is a usage error (exit 2).
fn resolve_backend(ctx: &Context, backend: Backend) -> anyhow::Result<Backend> {
    backend
        .resolve(ctx)
        .map_err(|e| usage(format!("--backend: {e}")))
}

/// `--memory-limit SIZE` in bytes.
fn memory_limit(args: &DeviceArgs) -> anyhow::Result<Option<u64>> {
    let Some(text) = &args.memory_limit else {
        return Ok(None);
    };
    let t = text.trim();
    let (digits, scale) = match t.char_indices().last() {
        Some((i, c)) if c.eq_ignore_ascii_case(&'k') => (&t[..i], 1u64 << 10),
        Some((i, c)) if c.eq_ignore_ascii_case(&'m') => (&t[..i], 1 << 20),
        Some((i, c)) if c.eq_ignore_ascii_case(&'g') => (&t[..i], 1 << 30),
        _ => (t, 1),
    };
    match digits.trim().parse::<f64>() {
        Ok(v)
            if v.is_finite()
                && v * scale as f64 >= 1.0 * (1u64 << 20) as f64
                && v * (scale as f64) < u64::MAX as f64 =>
        {
            Ok(Some((v * scale as f64) as u64))
        }
        _ => Err(usage(format!(
            "--memory-limit {text}: expected a size of at least 1M, such as 512M or 4G"
        ))),
    }
}

fn context(args: &DeviceArgs) -> anyhow::Result<Arc<Context>> {
    let mut options = ContextOptions::from_env();
    options.validation |= args.validation;
    options.device_index = args.device;
    options.memory_limit = memory_limit(args)?;
    // Either path will do; the path tracer picks (or is told) which one to use.
    options.require = None;
    Ok(Context::new(&options)?)
}

/// `lit`: the render uses the scene's lights (AO does not: no default environment, no warning).
fn load_scene(args: &SceneArgs, aspect: f32, lit: bool) -> anyhow::Result<Scene> {
    let options = SceneOptions {
        scene: args.scene.as_deref(),
        camera: args.camera.as_deref(),
        env: args.env.as_deref(),
        env_rotate_deg: args.env_rotate,
        aspect,
        lit,
        allow_outside_paths: args.allow_outside_paths,
        variant: args.variant.as_deref(),
        time: args.time,
    };
    let loaded = match load::load(&options) {
        Ok(loaded) => loaded,
        Err(e) if e.is_usage() => return Err(usage(e.to_string())),
        Err(e) => return Err(e.into()),
    };
    if let Some(reason) = loaded.default_environment {
        log::warn!(
            "scene '{}' has no {reason}: lighting it with a uniform environment of radiance 1 (--env 0 for none)",
            loaded.scene.name,
        );
    }
    // Sorted once here (lavapipe's BVH follows the order it is given), so the upload need not
    // copy the scene to sort it; the content hash sees this order.
    let mut scene = loaded.scene;
    scene.sort_triangles(TriangleOrder::default());
    Ok(scene)
}

fn check_image(width: u32, height: u32, spp: u32) -> anyhow::Result<()> {
    const MAX: u32 = 16384;
    if width == 0 || height == 0 || width > MAX || height > MAX {
        return Err(usage(format!(
            "image size {width}x{height}: each side must be 1..={MAX}"
        )));
    }
    if spp == 0 {
        return Err(usage("--spp must be at least 1"));
    }
    Ok(())
}

fn upload(ctx: &Arc<Context>, scene: &Scene) -> anyhow::Result<Arc<SceneGpu>> {
    upload_with(ctx, scene, InstanceOrder::Morton, TriangleOrder::default())
}

fn upload_with(
    ctx: &Arc<Context>,
    scene: &Scene,
    order: InstanceOrder,
    triangle_order: TriangleOrder,
) -> anyhow::Result<Arc<SceneGpu>> {
    let options = vkrt::render::UploadOptions {
        instance_order: order,
        triangle_order,
        ..Default::default()
    };
    let scene_gpu = SceneGpu::upload_with(ctx, scene, &options)
        .with_context(|| format!("uploading scene '{}' ({})", scene.name, scene.totals()))?;
    Ok(Arc::new(scene_gpu))
}

fn check_validation(ctx: &Context) -> anyhow::Result<()> {
    let messages = ctx.validation_messages();
    if !messages.is_empty() {
        anyhow::bail!(
            "{} Vulkan validation messages (first: {})",
            messages.len(),
            messages[0]
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limit(text: &str) -> Option<u64> {
        let args = DeviceArgs {
            device: None,
            validation: false,
            memory_limit: Some(text.into()),
        };
        memory_limit(&args).ok().flatten()
    }

    #[test]
    fn memory_limits_read_with_their_units() {
        assert_eq!(limit("512M"), Some(512 << 20));
        assert_eq!(limit("4g"), Some(4 << 30));
        assert_eq!(limit("1.5G"), Some(3 << 29));
        assert_eq!(limit("2048k"), Some(2 << 20));
        assert_eq!(limit("16777216"), Some(16 << 20));
        for bad in ["", "lots", "-1G", "0", "100", "512K", "nanM", "infG"] {
            assert_eq!(limit(bad), None, "{bad:?} must be refused");
        }
    }
}
