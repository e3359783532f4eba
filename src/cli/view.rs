//! `vkrt view`: checks the viewer's arguments and opens it (src/viewer), which loads its scene
//! through the library like `render` does.

use super::args::ViewArgs;
use super::usage;
use vkrt::viewer::script::View;

pub fn run(args: ViewArgs) -> anyhow::Result<()> {
    if args.width == 0 || args.height == 0 {
        return Err(usage("--width and --height must be at least 1"));
    }
    if let Some(s) = args.seconds {
        if !(s.is_finite() && s > 0.0) {
            return Err(usage(format!(
                "--seconds {s}: expected a positive number of seconds"
            )));
        }
    }
    if let Some(path) = &args.screenshot {
        if path.extension().and_then(|e| e.to_str()) != Some("png") {
            return Err(usage(format!(
                "--screenshot {}: the screenshot is a .png",
                path.display()
            )));
        }
    }
    let view = View::from_name(&args.view).ok_or_else(|| {
        usage(format!(
            "--view {}: expected one of {}",
            args.view,
            View::ALL.map(View::name).join(", ")
        ))
    })?;
    let scene = args.scene.unwrap_or_else(|| "cornell".into());
    vkrt::viewer::run(vkrt::viewer::ViewerOptions {
        scene,
        width: args.width,
        height: args.height,
        frames: args.frames,
        seconds: args.seconds,
        screenshot: args.screenshot,
        script: args.script,
        present: args.present,
        headless: args.headless,
        validation: args.device.validation || vkrt::gpu::context::env_flag("VKRT_VALIDATION"),
        device_index: args.device.device,
        view,
        memory_limit: super::memory_limit(&args.device)?,
        allow_outside_paths: args.allow_outside_paths,
    })
}
