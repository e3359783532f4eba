//! `vkrt view`: the desktop viewer. A window (winit) or, with no display, a headless surface;
//! the path tracer and the real-time AO pipeline with its debug views; an orbit/fly camera;
//! egui panels; scripted input for tests.

mod app;
pub mod camera_control;
mod driver;
mod headless;
mod presenter;
pub mod script;
mod settings;
mod ui;
mod window;

pub use crate::gpu::swapchain::PresentMode;

use crate::gpu::{Context, ContextOptions};
use script::{Scheduler, Script, View};
use std::ffi::CStr;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct ViewerOptions {
    /// A glTF file or a built-in scene name.
    pub scene: String,
    pub width: u32,
    pub height: u32,
    /// Run this many frames, then exit (after the `--screenshot`).
    pub frames: Option<u64>,
    /// `--seconds`: exit once this much wall-clock time has passed since the first frame,
    /// whatever the script still holds (soaks run a long script for a set time).
    pub seconds: Option<f64>,
    pub screenshot: Option<PathBuf>,
    pub script: Option<PathBuf>,
    pub present: PresentMode,
    /// Headless even when a display is there.
    pub headless: bool,
    pub validation: bool,
    pub device_index: Option<usize>,
    pub view: View,
    /// `--memory-limit`: device memory vkrt may use per device-local heap.
    pub memory_limit: Option<u64>,
    /// `--allow-outside-paths`: glTF URIs may leave the file's folder.
    pub allow_outside_paths: bool,
}

/// Runs the viewer until the window closes or the frames are done.
pub fn run(options: ViewerOptions) -> anyhow::Result<()> {
    let display = std::env::var_os("DISPLAY").is_some_and(|d| !d.is_empty())
        || std::env::var_os("WAYLAND_DISPLAY").is_some_and(|d| !d.is_empty());
    if options.headless || !display {
        if !options.headless {
            log::info!("no display: running headless");
        }
        headless::run(options)
    } else {
        window::run(options)
    }
}

fn script_scheduler(options: &ViewerOptions) -> anyhow::Result<Option<Scheduler>> {
    Ok(match &options.script {
        Some(path) => Some(Script::load(path)?.scheduler(script::HEADLESS_FRAME_DT)),
        None => None,
    })
}

fn context(
    options: &ViewerOptions,
    instance_extensions: Vec<&'static CStr>,
) -> anyhow::Result<Arc<Context>> {
    Ok(Context::new(&ContextOptions {
        validation: options.validation,
        device_index: options.device_index,
        require: None,
        instance_extensions,
        swapchain: true,
        memory_limit: options.memory_limit,
    })?)
}

fn make_app(ctx: &Arc<Context>, options: &ViewerOptions) -> anyhow::Result<app::App> {
    let aspect = options.width as f32 / options.height as f32;
    let scene = app::load_scene(&options.scene, aspect, options.allow_outside_paths)?;
    let mut app = app::App::new(ctx, scene, &options.scene, (options.width, options.height))?;
    app.settings.view = options.view;
    app.allow_outside_paths = options.allow_outside_paths;
    Ok(app)
}
