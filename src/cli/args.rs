//! The command line's argument types (clap derive). Enumerated options are the library's own
//! enums (`Backend`, `Vndf`, `SamplerKind`, `AoFilter`, `PresentMode`); only `--mode` is the command line's.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use vkrt::output::aov::Aov;
use vkrt::render::techniques::ao::AoFilter;
use vkrt::render::{Backend, InstanceOrder, LightSampler, SamplerKind, Vndf};
use vkrt::scene::triangle_order::TriangleOrder;

#[derive(Parser)]
#[command(
    name = "vkrt",
    version,
    about = "A Vulkan hardware ray-tracing renderer"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Render a scene headless to EXR and/or PNG.
    Render(Box<RenderArgs>),
    /// List Vulkan devices and which ray-tracing paths each supports.
    Info,
    /// Render the embedded Cornell box and print samples/s and rays/s.
    Bench(BenchArgs),
    /// Open the desktop viewer (a window; headless with no display or with --headless).
    View(ViewArgs),
    /// Combine renders of sample ranges of one scene (`render --samples A..B`) into one image,
    /// by their sample counts, AOV layers included.
    Merge(MergeArgs),
    /// List a scene's glTF cameras, one `INDEX<TAB>NAME` line each (for `render --camera`).
    Cameras(CamerasArgs),
    /// What a scene holds: its cameras, material variants (`--variant`), animations, glTF
    /// extensions (read or ignored) and lights; a `section: count` line, then `INDEX<TAB>NAME`
    /// lines.
    SceneInfo(CamerasArgs),
    /// Whether two renders estimate the same image: a statistical test over blocks of pixels
    /// at a family-wise false-positive rate, with relMSE, FLIP, the luminance ratio and the
    /// smallest bias the test would catch. Exit 0 same, 1 different, 2 for a usage error or an
    /// unreadable or mismatched file.
    Compare(CompareArgs),
    /// Render the cases of a TOML manifest and compare each with its reference, as `compare`
    /// does; writes a report folder (Markdown summary, PNG strips, JUnit XML). Exit 0 when all
    /// are the same, 1 when one differs, 2 when one cannot be run. docs/render-tests.md.
    Test(TestArgs),
    /// Write a scene for another renderer: world-space OBJ files and scene.json (camera,
    /// environment, materials), for the Mitsuba 3 comparison (scripts/mitsuba/).
    Export(ExportArgs),
}

#[derive(Args)]
pub struct TestArgs {
    /// The manifest: `[[case]]` tables, each a scene, its render settings and a reference EXR.
    #[arg(value_name = "MANIFEST.toml")]
    pub manifest: PathBuf,
    /// Render every case's reference (with its own variance and samples) and write it, instead
    /// of testing. Nothing is rewritten without it.
    #[arg(long)]
    pub update: bool,
    /// Where the report goes (made if missing).
    #[arg(long, value_name = "DIR", default_value = "vkrt-test-report")]
    pub report: PathBuf,
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    #[command(flatten)]
    pub device: DeviceArgs,
}

#[derive(Args)]
pub struct CompareArgs {
    /// The render under test: an EXR, with a variance layer (`vkrt render --aov variance`).
    #[arg(value_name = "TEST.exr")]
    pub test: PathBuf,
    /// What it should match: an EXR from vkrt (its variance layer, or else its recorded samples,
    /// give its noise) or from another renderer (exact, unless --reference-spp says otherwise).
    #[arg(value_name = "REF.exr")]
    pub reference: PathBuf,
    /// The family-wise probability of calling two renders of the same image different.
    #[arg(long, default_value_t = 0.01)]
    pub alpha: f64,
    /// The side of the square blocks of pixels tested, besides the whole image.
    #[arg(long, default_value_t = 8)]
    pub block: u32,
    /// The samples per pixel of a reference without a variance layer (a Mitsuba or Cycles
    /// EXR): its noise is taken as the test's per-sample variance over this many samples.
    /// Without it such a reference counts as exact.
    #[arg(long, value_name = "SPP")]
    pub reference_spp: Option<f64>,
    /// Write a picture of where the images differ (PNG).
    #[arg(long, value_name = "OUT.png")]
    pub heatmap: Option<PathBuf>,
    /// The heatmap: each block's z on a scale saturating at the verdict's limit (white 0, red
    /// brighter, blue darker), or FLIP per pixel.
    #[arg(long, value_enum, default_value = "z")]
    pub heatmap_kind: vkrt::compare::heatmap::HeatmapKind,
    /// Print the report as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct ExportArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// The image size the camera is framed for (its aspect), recorded in scene.json.
    #[arg(long, default_value_t = 256)]
    pub width: u32,
    #[arg(long, default_value_t = 256)]
    pub height: u32,
    /// The folder to write (made if missing).
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
}

#[derive(Args)]
pub struct MergeArgs {
    /// Parts to combine: EXR files written by `vkrt render` (path tracer) of one scene, size,
    /// seed, sampler, depth, clamp and VNDF sampler, holding disjoint sample ranges.
    #[arg(required = true, value_name = "PART.exr")]
    pub parts: Vec<PathBuf>,
    /// Output file (.exr: the merged image with its state, so it merges or resumes again;
    /// .png: tonemapped sRGB). May be given twice.
    #[arg(short = 'o', long = "output", required = true)]
    pub outputs: Vec<PathBuf>,
    /// Denoise the merged image with Open Image Denoise (the parts must have AOV state:
    /// rendered with --aov or --denoise).
    #[arg(long)]
    pub denoise: bool,
}

#[derive(Args)]
pub struct CamerasArgs {
    /// A glTF 2.0 file (.gltf or .glb) or a built-in scene name.
    pub scene: String,
    /// Let the glTF file's buffer and image URIs name files outside its folder: absolute
    /// paths, `file:` URIs, `..` that climbs out and symbolic links that point out. Without it
    /// they are refused, so a scene from elsewhere cannot render any file vkrt can read.
    #[arg(long)]
    pub allow_outside_paths: bool,
}

#[derive(Args)]
pub struct ViewArgs {
    /// A glTF 2.0 file (.gltf or .glb) or a built-in scene name; the Cornell box when omitted.
    pub scene: Option<String>,
    /// The window's (or the headless surface's) size in pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Run this many frames, then exit (after the screenshot).
    #[arg(long)]
    pub frames: Option<u64>,
    /// Exit after this many seconds of wall-clock time from the first frame, even if the
    /// script goes on (with --frames, whichever comes first): for soaks and timed sessions.
    #[arg(long, value_name = "SECONDS")]
    pub seconds: Option<f64>,
    /// Save the last frame as a PNG of what is shown (and an EXR of the linear image beside it).
    #[arg(long, value_name = "OUT.png")]
    pub screenshot: Option<PathBuf>,
    /// Timed input events (camera moves, settings, clicks): see src/viewer/script/mod.rs.
    #[arg(long, value_name = "FILE")]
    pub script: Option<PathBuf>,
    /// Presentation mode.
    #[arg(long, value_enum, default_value = "fifo")]
    pub present: vkrt::viewer::PresentMode,
    /// Use VK_EXT_headless_surface even when a display is there.
    #[arg(long)]
    pub headless: bool,
    /// The view to start in: pt, pt-variance, pt-history, pt-noise, ao, normal, depth, velocity,
    /// albedo, ao-raw, ao-temporal, ao-spatial.
    #[arg(long, default_value = "pt")]
    pub view: String,
    /// Let the glTF file's buffer and image URIs name files outside its folder: absolute
    /// paths, `file:` URIs, `..` that climbs out and symbolic links that point out. Without it
    /// they are refused, so a scene from elsewhere cannot render any file vkrt can read.
    #[arg(long)]
    pub allow_outside_paths: bool,
    #[command(flatten)]
    pub device: DeviceArgs,
}

#[derive(Args, Clone)]
pub struct DeviceArgs {
    /// Use this device (index from `vkrt info`) instead of the best one.
    #[arg(long)]
    pub device: Option<usize>,
    /// Enable the Khronos validation layer (also VKRT_VALIDATION=1).
    #[arg(long)]
    pub validation: bool,
    /// The most device memory vkrt may allocate, per device-local heap: bytes, or with a
    /// K, M or G suffix (powers of 1024), e.g. `4G` on a shared GPU. Beyond it, an allocation
    /// fails with a message saying what was being allocated and what is in use.
    #[arg(long, value_name = "SIZE")]
    pub memory_limit: Option<String>,
}

#[derive(Args, Clone)]
pub struct SceneArgs {
    /// A glTF 2.0 file (.gltf or .glb) or a built-in scene name (cornell, furnace, lit_plane,
    /// instances); the Cornell box when omitted.
    pub scene: Option<String>,
    /// The glTF camera to render through, by name or index; the file's first camera by default
    /// (with none, the scene is framed automatically). `vkrt render --camera all` renders every
    /// camera in turn, each to its own numbered files (`out.exr` -> `out.0000.exr`, ...).
    #[arg(long, value_name = "NAME|INDEX")]
    pub camera: Option<String>,
    /// Environment light: uniform radiance `R,G,B` (or one number) or an equirectangular
    /// `.exr`/`.hdr` map. Without it, a glTF file lit by a punctual light or by an emitter
    /// brighter than 1 in some channel (emissiveFactor x emissive strength x the emissive
    /// texture's brightest texel; Blender writes its Emission shaders so) is lit by those alone,
    /// and one with neither (at most a glow, such as a visor) or any scene with no light at all
    /// gets a uniform environment of 1 and a warning. `--env 0` for none.
    #[arg(long, value_name = "R,G,B|FILE", allow_hyphen_values = true)]
    pub env: Option<String>,
    /// Rotate the environment map about +Y (right-hand rule), in degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub env_rotate: f32,
    /// A KHR_materials_variants variant, by name: the primitives that map it take its materials
    /// (`vkrt scene-info` lists the file's variants). Without it, the default materials.
    #[arg(long, value_name = "NAME")]
    pub variant: Option<String>,
    /// Sample the glTF file's animations at this time, in seconds (node transforms, morph
    /// weights and the skins they move; each animation clamped to its keys). Without it, the
    /// rest pose.
    #[arg(long, value_name = "SECONDS", value_parser = finite_seconds)]
    pub time: Option<f32>,
    /// Let the glTF file's buffer and image URIs name files outside its folder: absolute
    /// paths, `file:` URIs, `..` that climbs out and symbolic links that point out. Without it
    /// they are refused, so a scene from elsewhere cannot render any file vkrt can read.
    #[arg(long)]
    pub allow_outside_paths: bool,
}

#[derive(Args, Clone)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// GGX visible-normal sampler (both draw the same distribution).
    #[arg(long, value_enum, default_value = "caps")]
    pub vndf: Vndf,
    /// Where each path's random numbers come from: Owen-scrambled Sobol points or independent
    /// (PCG) numbers; recorded in the EXR as vkrt.sampler.
    #[arg(long, value_enum, default_value = "sobol")]
    pub sampler: SamplerKind,
    /// How next-event estimation picks a light: the light BVH (by importance at the shading
    /// point), by power, or uniformly; recorded in the EXR as vkrt.lightSampler.
    #[arg(long, value_enum, default_value = "bvh")]
    pub light_sampler: LightSampler,
    /// Samples per pixel [default: 256, or with --resume the resumed file's]: the sample
    /// indices 0..SPP.
    #[arg(long, conflicts_with = "samples")]
    pub spp: Option<u32>,
    /// Render the sample indices A..B (A included, B not) of the one sample sequence: a part of
    /// a render split across machines, combined by `vkrt merge`.
    #[arg(long, value_name = "A..B")]
    pub samples: Option<String>,
    /// Stop before the next batch of samples would end more than SECONDS after vkrt started
    /// (loading included), and write what is done (exit 0; the EXR records samples done and
    /// asked, and `--resume` goes on from it).
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// Go on with a render that stopped early (a signal, a time limit) from its EXR, up to the
    /// samples it was asked for (or --spp/--samples, which must start where it started). The
    /// scene and settings must be the ones it was made with (exit 2 naming the field that
    /// differs); the result equals the render that was never stopped, bit for bit. The output
    /// may be the same file: it is replaced only once the new image is written.
    #[arg(long, value_name = "FILE.exr")]
    pub resume: Option<PathBuf>,
    /// Also write the outputs every SECONDS while rendering (atomically), so a run that is
    /// killed, or whose machine fails, resumes from the last one. Without it the state is still
    /// copied to memory every 10 s, and a lost device saves that.
    #[arg(long, value_name = "SECONDS")]
    pub checkpoint: Option<f64>,
    /// AOVs to write as layers of the EXR, any of albedo,normal,depth,position,variance
    /// (comma-separated): channels albedo.RGB, normal.XYZ, Z, position.XYZ, variance.RGB.
    #[arg(long, value_enum, value_delimiter = ',', value_name = "AOV,...")]
    pub aov: Vec<Aov>,
    /// Denoise the final image with Open Image Denoise (guided by the albedo and normal AOVs):
    /// RGB becomes the denoised image, the noisy one is kept as the EXR layer `noisy`.
    #[arg(long)]
    pub denoise: bool,
    #[arg(long, default_value_t = 512)]
    pub width: u32,
    #[arg(long, default_value_t = 512)]
    pub height: u32,
    /// Maximum bounces (Russian roulette ends most paths long before).
    #[arg(long, default_value_t = 32)]
    pub max_depth: u32,
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// Output file (.exr: linear float32 RGBA; .png: tonemapped sRGB). May be given twice.
    #[arg(short = 'o', long = "output")]
    pub outputs: Vec<PathBuf>,
    /// Render the animation's frames A..B (A included, B not), frame N at --time N / FPS, each
    /// to the outputs numbered as --camera all numbers them (`-o out/walk.exr` writes
    /// out/walk.0010.exr for frame 10).
    #[arg(long, value_name = "A..B", requires = "fps", conflicts_with_all = ["resume"])]
    pub frames: Option<String>,
    /// Frames per second of --frames.
    #[arg(long, value_name = "F", requires = "frames")]
    pub fps: Option<f32>,
    /// Clamp each sample's largest component to L (removes fireflies, adds bias). Off by default.
    #[arg(long, value_name = "L", allow_negative_numbers = true)]
    pub clamp: Option<f32>,
    /// Samples per pixel in each dispatch.
    #[arg(long, default_value_t = 1)]
    pub samples_per_dispatch: u32,
    /// Adaptive sampling (Cycles' name): a pixel takes no more samples once its relative
    /// standard error, sqrt(var / n) / sqrt(mean^2 + 0.01) in luminance, is under T in both
    /// halves of its samples (each half's picture is cut where the other half converged, which
    /// keeps the estimate unbiased). --spp is then the most a pixel takes. Recorded in the EXR.
    #[arg(long, value_name = "T")]
    pub noise_threshold: Option<f32>,
    /// With --noise-threshold: the samples every pixel takes before it may stop.
    #[arg(long, value_name = "N", default_value_t = vkrt::render::Adaptive::DEFAULT_MIN_SPP, requires = "noise_threshold")]
    pub min_spp: u32,
    /// Write the last frame's compiled render graph (passes by level, resources with
    /// lifetimes, barriers) as Graphviz DOT.
    #[arg(long, value_name = "FILE.dot")]
    pub dump_graph: Option<PathBuf>,
    /// How rays are traced.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// What to render: the path tracer, or ambient occlusion (R=G=B; --spp is the number of
    /// accumulated frames of the still camera).
    #[arg(long, value_enum, default_value = "pt")]
    pub mode: ModeArg,
    /// AO ray length in metres, or `inf` (a miss is unoccluded).
    #[arg(
        long,
        value_name = "R|inf",
        default_value = "inf",
        allow_negative_numbers = true
    )]
    pub ao_radius: String,
    /// AO rays per traced pixel per frame.
    #[arg(long, default_value_t = 1)]
    pub ao_rays: u32,
    /// Trace and filter AO at half resolution (each axis), then upsample to the image.
    #[arg(long)]
    pub ao_half_res: bool,
    /// Trace one AO pixel of each 2x2 block per frame, rotating (a quarter of the rays).
    #[arg(long)]
    pub ao_interleave: bool,
    /// AO reuse after the rays: `off` (the unbiased running mean of a still camera),
    /// `temporal` (reprojected history) or `full` (temporal, 5x5 spatial reuse, A-Trous).
    #[arg(long, value_enum, default_value = "off")]
    pub ao_filter: AoFilter,
    /// White-noise AO ray directions instead of blue noise (to compare).
    #[arg(long)]
    pub ao_white_noise: bool,
    #[command(flatten)]
    pub device: DeviceArgs,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// Path tracing.
    Pt,
    /// Ray-traced ambient occlusion.
    Ao,
}

#[derive(Args)]
pub struct BenchArgs {
    /// The scene to time (a glTF file or a built-in scene; the Cornell box by default).
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Backends to time, one after the other on the same scene; all of them by default, with
    /// the ratio between them.
    #[arg(long, value_enum)]
    pub backend: Option<Backend>,
    #[arg(long, default_value_t = 256)]
    pub width: u32,
    #[arg(long, default_value_t = 256)]
    pub height: u32,
    /// Measured samples per pixel (after 2 warm-up samples); with `--mode ao`, measured frames.
    #[arg(long, default_value_t = 64)]
    pub spp: u32,
    /// Samples per pixel in each dispatch, for the path tracer and `--raw-rays` (whose ray log
    /// then holds that many paths per pixel, and whose bare replay traces them all in one loop).
    #[arg(long, default_value_t = 1)]
    pub samples_per_dispatch: u32,
    /// What to time: the path tracer's backends, or the AO pipeline's frame time at full
    /// resolution, half resolution, interleaved, and both (with the ratio to full resolution).
    #[arg(long, value_enum, default_value = "pt")]
    pub mode: ModeArg,
    /// The AO filter to time with `--mode ao`.
    #[arg(long, value_enum, default_value = "full")]
    pub ao_filter: AoFilter,
    /// Also trace the path tracer's own rays again with a bare shader (no hit fetch, shading
    /// or sampling), one sample per frame, and give the path tracer's ray rate as a share of
    /// that traversal ceiling.
    #[arg(long)]
    pub raw_rays: bool,
    /// Compare the samplers instead: relMSE at 16, 64 and 256 spp of each against a reference
    /// of `--reference-spp` samples (two independent halves, whose own noise is taken away),
    /// and the efficiency ratio sobol / independent.
    #[arg(long)]
    pub samplers: bool,
    /// Measure Open Image Denoise instead: relMSE of the noisy image at 4, 16, 64 and 256 spp
    /// and of the denoised one at 4, 16 and 64, against the same reference, the time the
    /// denoise takes, and the spp at which the noisy image matches the denoised one at 16.
    #[arg(long, conflicts_with = "samplers")]
    pub denoise: bool,
    /// Compare the light samplers (bvh, power, uniform): per-pixel relMSE and FLIP at `--spp`
    /// samples and at the time power took for them, against a reference of `--reference-spp`
    /// samples (two independent halves, whose own noise is taken away).
    #[arg(long, conflicts_with_all = ["samplers", "denoise"])]
    pub light_samplers: bool,
    /// Bounces of the comparisons' renders (`--samplers`, `--denoise`, `--light-samplers`).
    #[arg(long, default_value_t = 32)]
    pub max_depth: u32,
    /// The light sampler the path tracer is timed with (and `--samplers` and `--denoise` use).
    #[arg(long, value_enum, default_value = "bvh")]
    pub light_sampler: LightSampler,
    #[arg(long, default_value_t = 4096)]
    pub reference_spp: u32,
    /// The order of the TLAS build's instances: along a Morton curve (what every front end
    /// builds), or as the scene lists them (to measure what the sort gains).
    #[arg(long, value_enum, default_value = "morton")]
    pub instance_order: InstanceOrder,
    /// The order of each primitive's triangles for the BLAS build, applied at load before the
    /// upload: a median split whose axes the halves' areas choose (what every front end
    /// builds), along a Morton curve, a recursive median split along the longest axis, or the
    /// leaf order of a binned-SAH BVH.
    #[arg(long, value_enum, default_value = "median-sah")]
    pub triangle_order: TriangleOrder,
    #[command(flatten)]
    pub device: DeviceArgs,
}

impl RenderArgs {
    /// `--noise-threshold` and `--min-spp` as the path tracer takes them.
    pub fn adaptive(&self) -> Option<vkrt::render::Adaptive> {
        self.noise_threshold
            .map(|threshold| vkrt::render::Adaptive {
                threshold,
                min_spp: self.min_spp,
            })
    }
}

/// `--time`: a finite number of seconds.
fn finite_seconds(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(t) if t.is_finite() => Ok(t),
        _ => Err(format!("'{s}' is not a finite number of seconds")),
    }
}
