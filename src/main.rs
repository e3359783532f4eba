//! The vkrt command line: render | info | bench.

use anyhow::Context as _;
use clap::{Args, Parser, Subcommand};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;
use vkrt::gpu::{Context, ContextOptions, GpuError, RayTracingPath};
use vkrt::output::{self, ImageMeta, OutputFormat};
use vkrt::render::{Backend, PathTracer, PathTracerSettings, SceneGpu, Vndf};
use vkrt::scene::environment::EnvironmentMap;
use vkrt::scene::{builtin, gltf, Environment, Scene};

/// Exit codes scripts can rely on.
const EXIT_USAGE: u8 = 2;
const EXIT_NO_DEVICE: u8 = 3;

#[derive(Parser)]
#[command(
    name = "vkrt",
    version,
    about = "A Vulkan hardware ray-tracing renderer"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene headless to EXR and/or PNG.
    Render(RenderArgs),
    /// List Vulkan devices and which ray-tracing paths each supports.
    Info,
    /// Render the embedded Cornell box and print samples/s and rays/s.
    Bench(BenchArgs),
    /// Open the desktop viewer (a window; headless with no display or with --headless).
    View(ViewArgs),
}

#[derive(Args)]
struct ViewArgs {
    /// A glTF 2.0 file (.gltf or .glb) or a built-in scene name; the Cornell box when omitted.
    scene: Option<String>,
    /// The window's (or the headless surface's) size in pixels.
    #[arg(long, default_value_t = 1280)]
    width: u32,
    #[arg(long, default_value_t = 720)]
    height: u32,
    /// Run this many frames, then exit (after the screenshot).
    #[arg(long)]
    frames: Option<u64>,
    /// Save the last frame as a PNG of what is shown (and an EXR of the linear image beside it).
    #[arg(long, value_name = "OUT.png")]
    screenshot: Option<PathBuf>,
    /// Timed input events (camera moves, settings, clicks): see src/viewer/script.rs.
    #[arg(long, value_name = "FILE")]
    script: Option<PathBuf>,
    /// Presentation mode.
    #[arg(long, value_enum, default_value = "fifo")]
    present: vkrt::viewer::PresentMode,
    /// Use VK_EXT_headless_surface even when a display is there.
    #[arg(long)]
    headless: bool,
    /// The view to start in: pt, ao, normal, depth, velocity, ao-raw, ao-temporal, ao-spatial.
    #[arg(long, default_value = "pt")]
    view: String,
    #[command(flatten)]
    device: DeviceArgs,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum BackendArg {
    /// Ray queries where the device has them, else the ray-tracing pipeline.
    Auto,
    /// VK_KHR_ray_query in a compute shader.
    Query,
    /// VK_KHR_ray_tracing_pipeline (raygen, miss, closest-hit, any-hit).
    Pipeline,
}

impl BackendArg {
    fn backend(self) -> Backend {
        match self {
            BackendArg::Auto => Backend::Auto,
            BackendArg::Query => Backend::Query,
            BackendArg::Pipeline => Backend::Pipeline,
        }
    }
}

/// The backend `arg` means on `ctx`; one the device lacks is a usage error (exit 2).
fn resolve_backend(ctx: &Context, arg: BackendArg) -> anyhow::Result<Backend> {
    arg.backend()
        .resolve(ctx)
        .map_err(|e| usage(format!("--backend: {e}")))
}

#[derive(Args)]
struct DeviceArgs {
    /// Use this device (index from `vkrt info`) instead of the best one.
    #[arg(long)]
    device: Option<usize>,
    /// Enable the Khronos validation layer (also VKRT_VALIDATION=1).
    #[arg(long)]
    validation: bool,
}

#[derive(Args)]
struct SceneArgs {
    /// A glTF 2.0 file (.gltf or .glb) or a built-in scene name (cornell, furnace, lit_plane);
    /// the Cornell box when omitted.
    scene: Option<String>,
    /// The glTF camera to render through, by name or index; the file's first camera by default
    /// (with none, the scene is framed automatically).
    #[arg(long, value_name = "NAME|INDEX")]
    camera: Option<String>,
    /// Environment light: uniform radiance `R,G,B` (or one number) or an equirectangular
    /// `.exr`/`.hdr` map. Without it, a glTF file lit by a punctual light or by an emitter
    /// brighter than 1 in some channel (emissiveFactor x emissive strength x the emissive
    /// texture's brightest texel; Blender writes its Emission shaders so) is lit by those alone,
    /// and one with neither (at most a glow, such as a visor) or any scene with no light at all
    /// gets a uniform environment of 1 and a warning. `--env 0` for none.
    #[arg(long, value_name = "R,G,B|FILE", allow_hyphen_values = true)]
    env: Option<String>,
    /// Rotate the environment map about +Y (right-hand rule), in degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    env_rotate: f32,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum VndfArg {
    /// Heitz 2018, "Sampling the GGX Distribution of Visible Normals".
    Heitz,
    /// Dupuy and Benyoub 2023, "Sampling Visible GGX Normals with Spherical Caps".
    Caps,
}

#[derive(Args)]
struct RenderArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// GGX visible-normal sampler (both draw the same distribution).
    #[arg(long, value_enum, default_value = "caps")]
    vndf: VndfArg,
    /// Samples per pixel.
    #[arg(long, default_value_t = 256)]
    spp: u32,
    #[arg(long, default_value_t = 512)]
    width: u32,
    #[arg(long, default_value_t = 512)]
    height: u32,
    /// Maximum bounces (Russian roulette ends most paths long before).
    #[arg(long, default_value_t = 32)]
    max_depth: u32,
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Output file (.exr: linear float32 RGBA; .png: tonemapped sRGB). May be given twice.
    #[arg(short = 'o', long = "output")]
    outputs: Vec<PathBuf>,
    /// Clamp each sample's largest component to L (removes fireflies, adds bias). Off by default.
    #[arg(long, value_name = "L", allow_negative_numbers = true)]
    clamp: Option<f32>,
    /// Samples per pixel in each dispatch.
    #[arg(long, default_value_t = 1)]
    samples_per_dispatch: u32,
    /// Write the last frame's compiled render graph (passes by level, resources with
    /// lifetimes, barriers) as Graphviz DOT.
    #[arg(long, value_name = "FILE.dot")]
    dump_graph: Option<PathBuf>,
    /// How rays are traced.
    #[arg(long, value_enum, default_value = "auto")]
    backend: BackendArg,
    /// What to render: the path tracer, or ambient occlusion (R=G=B; --spp is the number of
    /// accumulated frames of the still camera).
    #[arg(long, value_enum, default_value = "pt")]
    mode: ModeArg,
    /// AO ray length in metres, or `inf` (a miss is unoccluded).
    #[arg(
        long,
        value_name = "R|inf",
        default_value = "inf",
        allow_negative_numbers = true
    )]
    ao_radius: String,
    /// AO rays per traced pixel per frame.
    #[arg(long, default_value_t = 1)]
    ao_rays: u32,
    /// Trace and filter AO at half resolution (each axis), then upsample to the image.
    #[arg(long)]
    ao_half_res: bool,
    /// Trace one AO pixel of each 2x2 block per frame, rotating (a quarter of the rays).
    #[arg(long)]
    ao_interleave: bool,
    /// AO reuse after the rays: `off` (the unbiased running mean of a still camera),
    /// `temporal` (reprojected history) or `full` (temporal, 5x5 spatial reuse, A-Trous).
    #[arg(long, value_enum, default_value = "off")]
    ao_filter: AoFilterArg,
    /// White-noise AO ray directions instead of blue noise (to compare).
    #[arg(long)]
    ao_white_noise: bool,
    #[command(flatten)]
    device: DeviceArgs,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum AoFilterArg {
    Off,
    Temporal,
    Full,
}

impl From<AoFilterArg> for vkrt::render::ao::AoFilter {
    fn from(f: AoFilterArg) -> Self {
        use vkrt::render::ao::AoFilter;
        match f {
            AoFilterArg::Off => AoFilter::Off,
            AoFilterArg::Temporal => AoFilter::Temporal,
            AoFilterArg::Full => AoFilter::Full,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ModeArg {
    /// Path tracing.
    Pt,
    /// Ray-traced ambient occlusion.
    Ao,
}

/// `--ao-radius`: a positive length or `inf`.
fn parse_ao_radius(text: &str) -> anyhow::Result<Option<f32>> {
    if text.eq_ignore_ascii_case("inf") {
        return Ok(None);
    }
    match text.parse::<f32>() {
        Ok(r) if r.is_infinite() && r > 0.0 => Ok(None),
        Ok(r) if r.is_finite() && r > 0.0 => Ok(Some(r)),
        _ => Err(usage(format!(
            "--ao-radius {text}: must be a positive number or inf"
        ))),
    }
}

#[derive(Args)]
struct BenchArgs {
    /// The scene to time (a glTF file or a built-in scene; the Cornell box by default).
    #[command(flatten)]
    scene: SceneArgs,
    /// Backends to time, one after the other on the same scene; all of them by default, with
    /// the ratio between them.
    #[arg(long, value_enum)]
    backend: Option<BackendArg>,
    #[arg(long, default_value_t = 256)]
    width: u32,
    #[arg(long, default_value_t = 256)]
    height: u32,
    /// Measured samples per pixel (after 2 warm-up samples); with `--mode ao`, measured frames.
    #[arg(long, default_value_t = 64)]
    spp: u32,
    /// What to time: the path tracer's backends, or the AO pipeline's frame time at full
    /// resolution, half resolution, interleaved, and both (with the ratio to full resolution).
    #[arg(long, value_enum, default_value = "pt")]
    mode: ModeArg,
    /// The AO filter to time with `--mode ao`.
    #[arg(long, value_enum, default_value = "full")]
    ao_filter: AoFilterArg,
    #[command(flatten)]
    device: DeviceArgs,
}

/// A mistake in the command line: exit code 2.
#[derive(Debug)]
struct UsageError(String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for UsageError {}

fn usage(msg: impl Into<String>) -> anyhow::Error {
    UsageError(msg.into()).into()
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render(args),
        Command::Info => info(),
        Command::Bench(args) => bench(args),
        Command::View(args) => view(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vkrt: {e:#}");
            if e.downcast_ref::<UsageError>().is_some() {
                ExitCode::from(EXIT_USAGE)
            } else if matches!(
                e.downcast_ref::<GpuError>(),
                Some(GpuError::NoSuitableDevice(_))
            ) {
                ExitCode::from(EXIT_NO_DEVICE)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

fn view(args: ViewArgs) -> anyhow::Result<()> {
    use vkrt::viewer::script::View;
    if args.width == 0 || args.height == 0 {
        return Err(usage("--width and --height must be at least 1"));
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
        screenshot: args.screenshot,
        script: args.script,
        present: args.present,
        headless: args.headless,
        validation: args.device.validation || vkrt::gpu::context::env_flag("VKRT_VALIDATION"),
        device_index: args.device.device,
        view,
    })
}

fn context(args: &DeviceArgs) -> anyhow::Result<Arc<Context>> {
    let mut options = ContextOptions::from_env();
    options.validation |= args.validation;
    options.device_index = args.device;
    // Either path will do; the path tracer picks (or is told) which one to use.
    options.require = None;
    Ok(Context::new(&options)?)
}

/// `--env R,G,B` (or a single number) as a uniform radiance, anything else as a map file.
fn parse_env(value: &str, rotate_deg: f32) -> anyhow::Result<Environment> {
    let numbers: Result<Vec<f32>, _> = value.split(',').map(|v| v.trim().parse::<f32>()).collect();
    if let Ok(n) = numbers {
        let rgb = match n[..] {
            [v] => Vec3::splat(v),
            [r, g, b] => Vec3::new(r, g, b),
            _ => {
                return Err(usage(format!(
                    "--env {value}: give R,G,B or a single number"
                )))
            }
        };
        if !rgb.is_finite() || rgb.min_element() < 0.0 {
            return Err(usage(format!(
                "--env {value}: radiance must be finite and not negative"
            )));
        }
        return Ok(Environment::Uniform(rgb));
    }
    let path = Path::new(value);
    if !path.exists() {
        return Err(usage(format!(
            "--env {value}: no such file (and not R,G,B)"
        )));
    }
    let mut map = EnvironmentMap::load(path)?;
    map.rotation = rotate_deg.to_radians();
    Ok(Environment::Map(map))
}

/// `lit`: the render uses the scene's lights (AO does not: no default environment, no warning).
fn load_scene(args: &SceneArgs, aspect: f32, lit: bool) -> anyhow::Result<Scene> {
    if !args.env_rotate.is_finite() {
        return Err(usage("--env-rotate must be a finite number of degrees"));
    }
    let mut from_file = false;
    let mut scene = match args.scene.as_deref() {
        None => builtin::cornell_box(),
        Some(name) => match builtin::by_name(name) {
            Some(scene) => scene,
            None if Path::new(name).exists() => {
                let camera = args.camera.as_ref().map(|c| match c.parse::<usize>() {
                    Ok(i) => gltf::CameraChoice::Index(i),
                    Err(_) => gltf::CameraChoice::Name(c.clone()),
                });
                from_file = true;
                gltf::load(Path::new(name), &gltf::LoadOptions { camera, aspect })?
            }
            None => {
                return Err(usage(format!(
                    "{name}: no such file or built-in scene (built-in: {})",
                    builtin::NAMES.join(", ")
                )))
            }
        },
    };
    if args.camera.is_some() && !from_file {
        return Err(usage(
            "--camera chooses among a glTF file's cameras; built-in scenes have one",
        ));
    }
    if let Some(env) = &args.env {
        scene.environment = parse_env(env, args.env_rotate)?;
    } else if args.env_rotate != 0.0 {
        return Err(usage("--env-rotate needs --env FILE"));
    }
    if let Some(reason) = scene.default_environment_reason(from_file && args.env.is_none()) {
        if lit {
            log::warn!(
                "scene '{}' has no {reason}: lighting it with a uniform environment of radiance 1 (--env 0 for none)",
                scene.name,
            );
            scene.environment = Environment::Uniform(Vec3::ONE);
        }
    }
    Ok(scene)
}

/// Checks every output before any rendering, so a typo costs nothing and no half-written file is left.
fn check_outputs(outputs: &[PathBuf]) -> anyhow::Result<Vec<(PathBuf, OutputFormat)>> {
    if outputs.len() > 2 {
        return Err(usage(
            "-o may be given at most twice (one .exr and one .png)",
        ));
    }
    let mut checked = Vec::new();
    for path in outputs {
        let format = OutputFormat::from_path(path).map_err(|e| usage(e.to_string()))?;
        if checked.iter().any(|(_, f)| *f == format) {
            return Err(usage(format!(
                "{}: a second output of the same format",
                path.display()
            )));
        }
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&dir).map_err(|e| {
            usage(format!(
                "{}: cannot create directory {}: {e}",
                path.display(),
                dir.display()
            ))
        })?;
        let probe = dir.join(format!(".vkrt-write-test-{}", std::process::id()));
        std::fs::write(&probe, b"").map_err(|e| {
            usage(format!(
                "{}: directory {} is not writable: {e}",
                path.display(),
                dir.display()
            ))
        })?;
        let _ = std::fs::remove_file(&probe);
        if path.is_dir() {
            return Err(usage(format!("{}: is a directory", path.display())));
        }
        checked.push((path.clone(), format));
    }
    Ok(checked)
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

/// `vkrt render --mode ao`: accumulates `--spp` frames of AO and writes R=G=B (PNG: the AO
/// sRGB-encoded, no tonemapping).
fn render_ao(
    args: &RenderArgs,
    ctx: &std::sync::Arc<vkrt::gpu::Context>,
    scene: &vkrt::scene::Scene,
    scene_gpu: std::sync::Arc<vkrt::render::SceneGpu>,
    radius: Option<f32>,
    outputs: &[(PathBuf, OutputFormat)],
) -> anyhow::Result<()> {
    use vkrt::render::ao::{AoRenderer, AoSettings};
    let settings = AoSettings {
        width: args.width,
        height: args.height,
        radius,
        rays: args.ao_rays,
        seed: args.seed,
        half_res: args.ao_half_res,
        interleave: args.ao_interleave,
        filter: args.ao_filter.into(),
        blue_noise: !args.ao_white_noise,
        ..AoSettings::default()
    };
    let mut ao = AoRenderer::new(ctx, scene_gpu, &scene.camera, settings)?;
    let start = Instant::now();
    ao.render(args.spp, |_| {})?;
    let rgba = ao.read_image()?;
    let secs = start.elapsed().as_secs_f64();
    if let Some(times) = ao.pass_times() {
        println!(
            "vkrt: GPU time of the last AO frame: {}",
            pass_summary(times)
        );
    }
    if let Some(path) = &args.dump_graph {
        let dot = ao.graph_dot().context("no frame was rendered")?;
        std::fs::write(path, dot).with_context(|| format!("writing {}", path.display()))?;
    }
    let meta = ImageMeta {
        spp: args.spp,
        seed: args.seed,
        scene: scene.name.clone(),
        max_depth: 0,
    };
    for (path, format) in outputs {
        match format {
            OutputFormat::Exr => output::write_exr(path, args.width, args.height, &rgba, &meta)?,
            OutputFormat::Png => {
                output::write_png_rgba8(path, args.width, args.height, &output::srgb_rgba8(&rgba))?
            }
        }
    }
    check_validation(ctx)?;
    println!(
        "vkrt: {} AO {}x{} {} frames x {} rays, radius {}, filter {}{}{} in {:.2} s; wrote {}",
        scene.name,
        args.width,
        args.height,
        args.spp,
        args.ao_rays,
        radius.map_or("inf".to_string(), |r| format!("{r}")),
        vkrt::render::ao::AoFilter::from(args.ao_filter),
        if args.ao_half_res {
            ", half resolution"
        } else {
            ""
        },
        if args.ao_interleave {
            ", interleaved"
        } else {
            ""
        },
        secs,
        outputs
            .iter()
            .map(|(p, _)| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

fn render(args: RenderArgs) -> anyhow::Result<()> {
    check_image(args.width, args.height, args.spp)?;
    if args.samples_per_dispatch == 0 {
        return Err(usage("--samples-per-dispatch must be at least 1"));
    }
    if let Some(c) = args.clamp {
        if !(c.is_finite() && c > 0.0) {
            return Err(usage(format!("--clamp {c}: must be a positive number")));
        }
    }
    let outputs = if args.outputs.is_empty() {
        vec![
            PathBuf::from("out/render.exr"),
            PathBuf::from("out/render.png"),
        ]
    } else {
        args.outputs.clone()
    };
    let outputs = check_outputs(&outputs)?;
    if let Some(dot) = &args.dump_graph {
        check_dump_path(dot)?;
    }
    let scene = load_scene(
        &args.scene,
        args.width as f32 / args.height as f32,
        args.mode == ModeArg::Pt,
    )?;

    let ao_radius = parse_ao_radius(&args.ao_radius)?;
    if args.ao_rays == 0 {
        return Err(usage("--ao-rays must be at least 1"));
    }

    let ctx = context(&args.device)?;
    if args.mode == ModeArg::Ao {
        let scene_gpu = upload(&ctx, &scene)?;
        return render_ao(&args, &ctx, &scene, scene_gpu, ao_radius, &outputs);
    }
    let backend = resolve_backend(&ctx, args.backend)?;
    let scene_gpu = upload(&ctx, &scene)?;
    let settings = PathTracerSettings {
        backend,
        width: args.width,
        height: args.height,
        max_depth: args.max_depth,
        seed: args.seed,
        clamp: args.clamp,
        samples_per_dispatch: args.samples_per_dispatch,
        vndf: match args.vndf {
            VndfArg::Heitz => Vndf::Heitz,
            VndfArg::Caps => Vndf::SphericalCaps,
        },
        ..Default::default()
    };
    let mut tracer = PathTracer::new(&ctx, scene_gpu, &scene.camera, settings)?;

    let bar = indicatif::ProgressBar::new(args.spp as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{bar:40}] {pos}/{len} spp  {msg}  eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let pixels = args.width as f64 * args.height as f64;
    let start = Instant::now();
    let stats = tracer.render(args.spp, |done| {
        let secs = start.elapsed().as_secs_f64().max(1e-9);
        bar.set_message(format!(
            "{:.2} Msamples/s",
            mega_rate(done as f64 * pixels, secs)
        ));
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    let elapsed = start.elapsed();
    let rgba = tracer.read_image()?;
    let tonemapped = tracer.read_tonemapped()?;

    let meta = ImageMeta {
        spp: args.spp,
        seed: args.seed,
        scene: scene.name.clone(),
        max_depth: args.max_depth,
    };
    for (path, format) in &outputs {
        match format {
            OutputFormat::Exr => output::write_exr(path, args.width, args.height, &rgba, &meta)?,
            OutputFormat::Png => {
                output::write_png_rgba8(path, args.width, args.height, &tonemapped)?
            }
        }
    }
    if let Some(path) = &args.dump_graph {
        let dot = tracer.graph_dot().context("no frame was rendered")?;
        std::fs::write(path, dot).with_context(|| format!("writing {}", path.display()))?;
    }
    check_validation(&ctx)?;
    let secs = elapsed.as_secs_f64();
    println!(
        "vkrt: {} {}x{} {} spp in {:.2} s: {:.2} Msamples/s, {:.2} Mrays/s{}; wrote {}",
        scene.name,
        args.width,
        args.height,
        args.spp,
        secs,
        mega_rate(pixels * args.spp as f64, secs),
        mega_rate(stats.rays as f64, secs),
        if stats.invalid_samples > 0 {
            format!(", {} NaN/Inf samples discarded", stats.invalid_samples)
        } else {
            String::new()
        },
        outputs
            .iter()
            .map(|(p, _)| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "vkrt: {} submissions; last frame: {}",
        stats.submissions,
        frame_summary(&tracer.last_frame_report())
    );
    if let Some(times) = tracer.pass_times() {
        println!("vkrt: GPU time of the last frame: {}", pass_summary(times));
    }
    Ok(())
}

/// `name ms, ...` of a frame's passes and its total (timestamp queries).
fn pass_summary(times: &vkrt::graph::PassTimes) -> String {
    let passes: Vec<String> = times
        .passes
        .iter()
        .map(|(name, ms)| format!("{name} {ms:.2} ms"))
        .collect();
    format!("{:.2} ms ({})", times.total_ms, passes.join(", "))
}

/// A `--dump-graph` path must be writable before the render starts.
fn check_dump_path(path: &Path) -> anyhow::Result<()> {
    if path.is_dir() {
        return Err(usage(format!(
            "--dump-graph {}: is a directory",
            path.display()
        )));
    }
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| {
            usage(format!(
                "--dump-graph {}: cannot create directory {}: {e}",
                path.display(),
                dir.display()
            ))
        })?;
    }
    Ok(())
}

/// One executed frame in words: passes, levels, barriers, transient memory.
/// `vkrt bench --mode ao`: the real-time AO frame (G-buffer, rays, filters, resolve; no
/// readback) timed over `--spp` frames after 4 warm-up frames, in four tracing configurations.
fn bench_ao(
    args: &BenchArgs,
    ctx: &std::sync::Arc<vkrt::gpu::Context>,
    scene: &vkrt::scene::Scene,
) -> anyhow::Result<()> {
    use vkrt::render::ao::{AoRenderer, AoSettings};
    let scene_gpu = upload(ctx, scene)?;
    let filter: vkrt::render::ao::AoFilter = args.ao_filter.into();
    println!("device: {} ({})", ctx.report.name, ctx.report.driver);
    println!(
        "| scene | size | filter | tracing | rays/frame | frames | ms/frame | Mrays/s | vs full res |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut full_ms = None;
    for (half_res, interleave) in [(false, false), (true, false), (false, true), (true, true)] {
        let settings = AoSettings {
            width: args.width,
            height: args.height,
            filter,
            half_res,
            interleave,
            ..AoSettings::default()
        };
        let (aw, ah) = settings.ao_size();
        let rays = aw as f64 * ah as f64 / if interleave { 4.0 } else { 1.0 };
        let mut ao = AoRenderer::new(ctx, scene_gpu.clone(), &scene.camera, settings)?;
        ao.render(4, |_| {})?;
        let start = Instant::now();
        ao.render(args.spp, |_| {})?;
        let secs = start.elapsed().as_secs_f64();
        let ms = secs * 1e3 / args.spp as f64;
        let base = *full_ms.get_or_insert(ms);
        println!(
            "| {} | {}x{} | {} | {} | {:.0} | {} | {:.1} | {:.3} | {:.3} |",
            scene.name,
            args.width,
            args.height,
            filter,
            match (half_res, interleave) {
                (false, false) => "full resolution",
                (true, false) => "half resolution",
                (false, true) => "interleaved",
                (true, true) => "half resolution + interleaved",
            },
            rays,
            args.spp,
            ms,
            mega_rate(rays * args.spp as f64, secs),
            ms / base
        );
    }
    check_validation(ctx)
}

fn frame_summary(r: &vkrt::graph::FrameReport) -> String {
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    format!(
        "{} passes in {} levels, {} barrier calls ({} image + {} memory barriers), {} descriptor sets; \
         transient memory {:.2} MiB with aliasing, {:.2} MiB without ({:.2} MiB with neither reuse nor aliasing)",
        r.passes,
        r.levels,
        r.barrier_calls,
        r.image_barriers,
        r.memory_barriers,
        r.descriptor_sets,
        mib(r.memory.allocated),
        mib(r.memory.physical),
        mib(r.memory.unshared),
    )
}

fn upload(ctx: &Arc<Context>, scene: &Scene) -> anyhow::Result<Arc<SceneGpu>> {
    let scene_gpu = SceneGpu::upload(ctx, scene)
        .with_context(|| format!("uploading scene '{}'", scene.name))?;
    Ok(Arc::new(scene_gpu))
}

/// Millions of `count` per second.
fn mega_rate(count: f64, secs: f64) -> f64 {
    count / secs.max(1e-9) / 1e6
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

fn info() -> anyhow::Result<()> {
    let devices = vkrt::gpu::context::list_devices()?;
    if devices.is_empty() {
        println!("no Vulkan devices found");
    }
    for d in &devices {
        println!(
            "[{}] {} ({}, Vulkan {})",
            d.index, d.name, d.device_type, d.api_version
        );
        println!("    driver: {}", d.driver);
        println!(
            "    ray query: {}",
            if d.caps.supports(RayTracingPath::RayQuery) {
                "yes"
            } else {
                "no"
            }
        );
        println!(
            "    ray-tracing pipeline: {}",
            if d.caps.supports(RayTracingPath::Pipeline) {
                "yes"
            } else {
                "no"
            }
        );
        if !d.missing.is_empty() {
            println!("    missing: {}", d.missing.join(", "));
        }
        let auto = if d.caps.supports(RayTracingPath::RayQuery) {
            "ray query"
        } else if d.caps.supports(RayTracingPath::Pipeline) {
            "ray-tracing pipeline"
        } else {
            "none (no hardware ray tracing)"
        };
        println!("    --backend auto: {auto}");
    }
    println!(
        "validation layer: {}",
        if vkrt::gpu::context::validation_layer_available() {
            "installed"
        } else {
            "not installed"
        }
    );
    Ok(())
}

fn bench(args: BenchArgs) -> anyhow::Result<()> {
    check_image(args.width, args.height, args.spp)?;
    let scene = load_scene(
        &args.scene,
        args.width as f32 / args.height as f32,
        args.mode == ModeArg::Pt,
    )?;
    let ctx = context(&args.device)?;
    if args.mode == ModeArg::Ao {
        return bench_ao(&args, &ctx, &scene);
    }
    let backends = match args.backend {
        Some(b) => vec![resolve_backend(&ctx, b)?],
        None => [Backend::Query, Backend::Pipeline]
            .into_iter()
            .filter(|b| b.resolve(&ctx).is_ok())
            .collect(),
    };
    let scene_gpu = upload(&ctx, &scene)?;
    let pixels = args.width as f64 * args.height as f64;
    println!("device: {} ({})", ctx.report.name, ctx.report.driver);
    println!("| scene | backend | size | spp | time (s) | Msamples/s | Mrays/s | rays/sample |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut times = Vec::new();
    let mut last_report = None;
    for backend in backends {
        let settings = PathTracerSettings {
            backend,
            width: args.width,
            height: args.height,
            ..Default::default()
        };
        let mut tracer = PathTracer::new(&ctx, scene_gpu.clone(), &scene.camera, settings)?;
        tracer.render(2, |_| {})?;
        let start = Instant::now();
        let stats = tracer.render(args.spp, |_| {})?;
        let secs = start.elapsed().as_secs_f64();
        println!(
            "| {} | {} | {}x{} | {} | {:.2} | {:.3} | {:.3} | {:.2} |",
            scene.name,
            backend.name(),
            args.width,
            args.height,
            args.spp,
            secs,
            mega_rate(pixels * args.spp as f64, secs),
            mega_rate(stats.rays as f64, secs),
            stats.rays as f64 / (pixels * args.spp as f64)
        );
        times.push((backend, secs));
        last_report = Some((stats, tracer.last_frame_report()));
    }
    if let [(a, ta), (b, tb)] = times[..] {
        println!(
            "{} / {} time ratio: {:.3} ({} is {:.2}x as fast)",
            b.name(),
            a.name(),
            tb / ta,
            b.name(),
            ta / tb
        );
    }
    if let Some((stats, report)) = last_report {
        println!(
            "per frame ({} submissions, {:.1} spp each): {}",
            stats.submissions,
            args.spp as f64 / stats.submissions.max(1) as f64,
            frame_summary(&report)
        );
    }
    check_validation(&ctx)
}
