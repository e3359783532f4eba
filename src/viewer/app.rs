//! The viewer's state, free of the window: the scene and its GPU copy, one frame runtime for
//! it, the techniques, the camera, the settings (each with a script name), the stats. A frame
//! advances the camera, lets the shown technique add its passes (one path-traced sample, through
//! SVGF when it is on, or one AO frame) to the runtime's frame, and hands the frame with the
//! technique's display image to the presenter, which adds its passes and submits: the picture
//! stays on the GPU.

use super::camera_control::CameraControl;
use super::presenter::{Overlay, Presenter};
use super::script::{Key, Value, View};
pub use super::settings::{SceneInfo, Settings, Stats};
use crate::gpu::frames::DEFAULT_FRAMES_IN_FLIGHT;
use crate::gpu::{Context, GpuResult};
use crate::graph::ImageId;
use crate::render::ao::{Ao, AoOutput};
use crate::render::aov::{Aov, AovImages, AovState};
use crate::render::gpu_types::{PathTraceParams, PathTraceStats};
use crate::render::pathtrace::{PathTrace, AOV_IMAGES, COUNTERS};
use crate::render::runtime::{Frame, FrameRuntime};
use crate::render::svgf::{Svgf, SvgfInput, SvgfOutput, SvgfSettings};
use crate::render::{Backend, SamplerKind, SceneGpu, Vndf};
use crate::scene::load::{self, SceneOptions};
use crate::scene::{Environment, Scene};
use glam::Vec3;
use std::collections::VecDeque;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Loads a built-in scene or a glTF file, lit the way `vkrt render` lights it (through the
/// library's one scene loader).
pub fn load_scene(source: &str, aspect: f32) -> anyhow::Result<Scene> {
    let loaded = load::load(&SceneOptions::new(Some(source), aspect))?;
    // The same warning as vkrt render's: the picture is lit by a sky the file did not ask for.
    if let Some(reason) = loaded.default_environment {
        log::warn!(
            "scene '{}' has no {reason}: lighting it with a uniform environment of radiance 1",
            loaded.scene.name
        );
    }
    // Sorted once here, so the upload (and every re-upload) need not copy the scene to sort it.
    let mut scene = loaded.scene;
    scene.sort_triangles_morton();
    Ok(scene)
}

/// The host buffer a screenshot frame copies the linear image into.
const LINEAR: &str = "linear readback";

pub struct App {
    ctx: Arc<Context>,
    scene: Scene,
    base_environment: Environment,
    scene_gpu: Arc<SceneGpu>,
    pub info: SceneInfo,
    pub settings: Settings,
    applied: Settings,
    /// When the environment settings last changed: the scene is uploaded again once they
    /// have been still for a moment (a slider drag does not re-upload every frame).
    environment_changed: Option<Instant>,
    size: (u32, u32),
    pub camera: CameraControl,
    keys: [bool; 7],
    /// Frames in flight, rings, the scene set and the techniques' long-lived images: one per
    /// scene, shared by both techniques and the presentation.
    runtime: FrameRuntime,
    backend: Backend,
    pt: Option<PathTrace>,
    /// Samples per pixel the path tracer has submitted since its last restart.
    pt_samples: u32,
    /// When the accumulation's first sample was dispatched (the time target's start).
    pt_started: Instant,
    /// The path tracer's restarts: each takes a new seed, so SVGF's frames in motion do not
    /// draw the same random numbers in a pixel every frame.
    restarts: u32,
    /// The path-traced view's real-time denoiser, made when first shown.
    svgf: Option<Svgf>,
    /// SVGF filtered the last path-traced frame (else its history is stale).
    svgf_current: bool,
    ao: Option<Ao>,
    /// Path-traced frames whose ray counters the stats read once they have completed.
    counted: VecDeque<u64>,
    /// The sample count of the linear image the last screenshot frame read back.
    linear_spp: Option<u32>,
    pub stats: Stats,
    last_frame: Option<Instant>,
    pub messages: VecDeque<String>,
    pub error: Option<String>,
    pub open_path: String,
    pub screenshot_path: String,
}

impl App {
    pub fn new(
        ctx: &Arc<Context>,
        scene: Scene,
        source: &str,
        size: (u32, u32),
    ) -> anyhow::Result<App> {
        let scene_gpu = Arc::new(SceneGpu::upload(ctx, &scene)?);
        let runtime =
            FrameRuntime::new(ctx, scene_gpu.clone(), DEFAULT_FRAMES_IN_FLIGHT, "viewer")?;
        let backend = Backend::Auto.resolve(ctx)?;
        let mut camera = CameraControl::from_camera(&scene.camera, scene.bounds());
        camera.set_viewport(size.0, size.1);
        let info = scene_info(&scene, source);
        let mut app = App {
            ctx: ctx.clone(),
            base_environment: scene.environment.clone(),
            scene,
            scene_gpu,
            info,
            settings: Settings::default(),
            applied: Settings::default(),
            environment_changed: None,
            size,
            camera,
            keys: [false; 7],
            runtime,
            backend,
            pt: None,
            pt_samples: 0,
            pt_started: Instant::now(),
            restarts: 0,
            svgf: None,
            svgf_current: false,
            ao: None,
            counted: VecDeque::new(),
            linear_spp: None,
            stats: Stats::default(),
            last_frame: None,
            messages: VecDeque::new(),
            error: None,
            open_path: String::new(),
            screenshot_path: "vkrt-view.png".into(),
        };
        app.say(format!("opened {source}"));
        Ok(app)
    }

    pub fn say(&mut self, message: String) {
        log::info!("{message}");
        self.messages.push_back(message);
        while self.messages.len() > 8 {
            self.messages.pop_front();
        }
    }

    pub fn render_size(&self) -> (u32, u32) {
        self.size
    }

    /// The render resolution (the part of the window the panels leave).
    pub fn resize(&mut self, width: u32, height: u32) {
        let size = (width.max(1), height.max(1));
        if size != self.size {
            self.size = size;
            self.camera.set_viewport(size.0, size.1);
            // Made again at the new size when next needed.
            self.retire_techniques();
            self.stats.resets += 1;
        }
    }

    /// Opens a scene; on any error the current scene stays and the error is shown.
    pub fn open(&mut self, source: &str) {
        let aspect = self.size.0 as f32 / self.size.1 as f32;
        let (strength, rotation) = (self.settings.env_strength, self.settings.env_rotation_deg);
        // The environment settings carry over: applied before the one upload.
        match load_scene(source, aspect).and_then(|mut scene| {
            let base = scene.environment.clone();
            scene.environment = adjusted_environment(&base, strength, rotation);
            let gpu = Arc::new(SceneGpu::upload(&self.ctx, &scene)?);
            let runtime =
                FrameRuntime::new(&self.ctx, gpu.clone(), DEFAULT_FRAMES_IN_FLIGHT, "viewer")?;
            Ok((scene, base, gpu, runtime))
        }) {
            Ok((scene, base, gpu, runtime)) => {
                // The old runtime waits for its frames when it goes, after the techniques.
                self.retire_techniques();
                self.counted.clear();
                self.linear_spp = None;
                self.runtime = runtime;
                self.camera = CameraControl::from_camera(&scene.camera, scene.bounds());
                self.camera.set_viewport(self.size.0, self.size.1);
                self.info = scene_info(&scene, source);
                self.base_environment = base;
                self.scene = scene;
                self.scene_gpu = gpu;
                self.applied.env_strength = strength;
                self.applied.env_rotation_deg = rotation;
                self.environment_changed = None;
                self.error = None;
                self.say(format!("opened {source}"));
            }
            Err(e) => {
                let message = format!("cannot open {source}: {e:#}");
                log::error!("{message}");
                self.error = Some(message);
            }
        }
    }

    /// A script's or the UI's named setting.
    pub fn set(&mut self, name: &str, value: &Value) -> Result<(), String> {
        self.settings.set(name, value)?;
        log::info!("setting {name} = {value:?}");
        Ok(())
    }

    pub fn toggle(&mut self, name: &str) -> Result<(), String> {
        self.settings.toggle(name)?;
        let now = match name {
            "ao.half_res" => self.settings.ao_half_res,
            "pt.svgf" => self.settings.svgf,
            "screenshot.denoise" => self.settings.screenshot_denoise,
            _ => self.settings.ao_interleave,
        };
        log::info!("setting {name} = {now}");
        Ok(())
    }

    pub fn key(&mut self, key: Key, down: bool) {
        let i = match key {
            Key::W => 0,
            Key::A => 1,
            Key::S => 2,
            Key::D => 3,
            Key::Q => 4,
            Key::E => 5,
            Key::Shift => 6,
            Key::F => {
                if down {
                    self.camera.frame();
                }
                return;
            }
            Key::R => {
                if down {
                    self.camera.reset();
                }
                return;
            }
        };
        self.keys[i] = down;
    }

    /// One frame: advances the camera, lets the shown technique add its passes, and presents
    /// through `presenter` with `overlay` (the UI) over the picture. Returns whether a picture
    /// was presented. An error of the technique still presents the frame (without a picture)
    /// and is returned after.
    pub fn frame(
        &mut self,
        dt: f32,
        presenter: &mut Presenter,
        overlay: Overlay<'_>,
    ) -> anyhow::Result<bool> {
        let began = Instant::now();
        if let Some(last) = self.last_frame {
            let ms = began.duration_since(last).as_secs_f64() * 1e3;
            self.stats.frame_ms = smooth(self.stats.frame_ms, ms);
        }
        self.last_frame = Some(began);
        self.stats.frame += 1;

        let k = |i: usize| self.keys[i] as i32 as f32;
        let movement = Vec3::new(k(3) - k(1), k(5) - k(4), k(0) - k(2));
        self.camera.set_movement(movement, self.keys[6]);
        self.camera.update(dt);
        let moved = self.camera.take_moved();
        self.apply_environment()?;
        let view = self.settings.view;
        let prepared = self.prepare(view, moved);
        let screenshot = overlay.screenshot;
        let show_svgf = self.settings.svgf_shown();
        let svgf_current = self.svgf_current;
        let read_aovs = screenshot && view.path_traced() && self.settings.screenshot_denoise;
        let (w, h) = self.size;

        let pt_samples = self.pt_samples;
        let mut frame = self.runtime.begin()?;
        // Beginning waited for this slot's last frame: its counters are there to read.
        let rays = completed_rays(&mut frame, &mut self.counted);
        let mut traced = false;
        // (display image, linear image, samples per pixel after this frame)
        let declared = prepared.and_then(|dispatch| -> anyhow::Result<(ImageId, ImageId, u32)> {
            Ok(match view {
                v if v.path_traced() => {
                    let pt = self.pt.as_mut().expect("prepared above");
                    let out = pt.add_passes(&mut frame, dispatch.as_slice())?;
                    traced = dispatch.is_some();
                    if traced {
                        self.counted.push_back(frame.index());
                    }
                    let input = out
                        .last_dispatch
                        .as_ref()
                        .and_then(SvgfInput::from_dispatch);
                    let picture = match (self.svgf.as_mut().filter(|_| show_svgf), input) {
                        (Some(svgf), Some(input)) => svgf.add_passes(&mut frame, input)?.display,
                        // The target is reached: the last filtered picture stays.
                        (Some(svgf), None) if svgf_current => svgf.kept_display(&mut frame)?,
                        // SVGF was turned on at the target: it has nothing to filter, and the
                        // accumulation is what it would converge to.
                        _ => out.tonemapped,
                    };
                    if let (true, Some(aovs)) = (read_aovs, out.aovs) {
                        let images: Vec<(&str, ImageId)> =
                            AOV_IMAGES.iter().map(|a| a.0).zip(aovs).collect();
                        frame.read_back("aov readback", &images)?;
                    }
                    (picture, out.accumulation, pt_samples + traced as u32)
                }
                _ => {
                    let ao = self.ao.as_mut().expect("prepared above");
                    // Each frame adds one to the count (add_passes advances it).
                    let done = ao.frames_done() + 1;
                    let out = ao.add_passes(&mut frame)?;
                    (out.display, out.image, done)
                }
            })
        });
        // The linear image goes into the screenshot's EXR: the screenshot pass reads it back.
        let (picture, also_read, spp, failed) = match declared {
            Ok((picture, linear, spp)) => (Some(picture), Some((LINEAR, linear)), spp, None),
            Err(e) => (None, None, 0, Some(e)),
        };
        let present_start = Instant::now();
        let also_read = also_read.filter(|_| screenshot);
        let shown = presenter.present(frame, picture, overlay, also_read)?;
        self.stats.present_ms = present_start.elapsed().as_secs_f64() * 1e3;
        if let Some(e) = failed {
            return Err(e);
        }
        if view.path_traced() {
            self.pt_samples = spp;
            self.svgf_current = show_svgf && (traced || self.svgf_current);
        }
        if also_read.is_some() {
            self.linear_spp = Some(spp);
        }
        self.stats.spp = spp;
        // Rates over the interval between frames (none before the second frame).
        let secs = self.stats.frame_ms / 1e3;
        if secs <= 0.0 {
        } else if view.path_traced() {
            self.stats.samples_per_second = if traced {
                smooth(self.stats.samples_per_second, (w * h) as f64 / secs)
            } else {
                0.0
            };
            if let Some(rays) = rays? {
                self.stats.rays_per_second = smooth(self.stats.rays_per_second, rays as f64 / secs);
            }
        } else if let Some(ao) = &self.ao {
            let (aw, ah) = ao.settings().ao_size();
            let traced = (aw * ah) as f64 / if ao.settings().interleave { 4.0 } else { 1.0 };
            self.stats.rays_per_second = smooth(
                self.stats.rays_per_second,
                traced * ao.settings().rays as f64 / secs,
            );
            self.stats.samples_per_second = 0.0;
        }
        let times = self.runtime.pass_times().cloned();
        self.note_pass_times(times);
        self.applied = Settings {
            env_strength: self.applied.env_strength,
            env_rotation_deg: self.applied.env_rotation_deg,
            ..self.settings.clone()
        };
        self.stats.render_ms = smooth(self.stats.render_ms, began.elapsed().as_secs_f64() * 1e3);
        self.stats.gpu_memory_mib = gpu_memory_mib(&self.ctx);
        log::debug!(
            "frame {}: view {}, {} spp, {}x{}, frame {:.1} ms, render {:.1} ms",
            self.stats.frame - 1,
            view.name(),
            self.stats.spp,
            w,
            h,
            self.stats.frame_ms,
            self.stats.render_ms
        );
        Ok(shown)
    }

    /// Makes or updates the shown technique for this frame's camera and settings; for the path
    /// tracer, returns this frame's dispatch (none once the target is reached).
    fn prepare(&mut self, view: View, moved: bool) -> anyhow::Result<Option<PathTraceParams>> {
        let camera = self.camera.to_camera();
        let (w, h) = self.size;
        if view.path_traced() {
            match self.pt.as_mut() {
                Some(pt) => {
                    if moved {
                        pt.set_camera(&camera);
                        self.pt_samples = 0;
                        self.restarts += 1;
                        self.stats.resets += 1;
                    }
                    if self.settings.path_traced_differs(&self.applied) {
                        pt.restart();
                        self.pt_samples = 0;
                        self.restarts += 1;
                        self.stats.resets += 1;
                        self.svgf_current = false;
                    }
                }
                None => {
                    // AOVs on: SVGF filters with them, and screenshots denoise with them.
                    let mut pt =
                        PathTrace::new(&self.ctx, self.backend, None, true, &camera, w, h)?;
                    pt.keep_display(true);
                    self.pt = Some(pt);
                    self.pt_samples = 0;
                    self.svgf_current = false;
                }
            }
            if self.settings.svgf_shown() {
                let svgf = match self.svgf.as_mut() {
                    Some(svgf) => {
                        if moved {
                            svgf.set_camera(&camera);
                        }
                        svgf
                    }
                    None => self.svgf.insert(Svgf::new(
                        &self.ctx,
                        &camera,
                        SvgfSettings {
                            width: w,
                            height: h,
                            ..SvgfSettings::default()
                        },
                        None,
                    )?),
                };
                // A history SVGF did not keep up (another view, SVGF off, new settings) is
                // stale: it starts again from this frame's sample.
                if !self.svgf_current {
                    svgf.set_camera(&camera);
                    svgf.reset();
                }
                svgf.set_output(match view {
                    View::SvgfVariance => SvgfOutput::Variance,
                    View::SvgfHistory => SvgfOutput::History,
                    _ => SvgfOutput::Image,
                });
            } else {
                self.svgf_current = false;
            }
            self.applied.max_depth = self.settings.max_depth;
            self.applied.clamp = self.settings.clamp;
            // The time target counts from the accumulation's first sample.
            if self.pt_samples == 0 {
                self.pt_started = Instant::now();
            }
            let out_of_time = (self.settings.target_seconds).is_some_and(|t| {
                self.pt_samples > 0 && self.pt_started.elapsed().as_secs_f32() >= t
            });
            if self.pt_samples >= self.settings.target_spp || out_of_time {
                return Ok(None);
            }
            return Ok(Some(PathTraceParams {
                sample_index: self.pt_samples,
                samples_per_dispatch: 1,
                seed: self.seed(),
                max_depth: self.settings.max_depth,
                clamp_radiance: self.settings.clamp.unwrap_or(0.0),
                vndf_variant: Vndf::default().shader_value(),
                sampler_kind: SamplerKind::default().shader_value(),
            }));
        }
        let output = match view {
            View::Ao => AoOutput::Ao,
            View::Normal => AoOutput::Normal,
            View::Depth => AoOutput::Depth,
            View::Velocity => AoOutput::Velocity,
            View::AoRaw => AoOutput::Raw,
            View::AoTemporal => AoOutput::Temporal,
            View::AoSpatial => AoOutput::Spatial,
            View::Albedo => AoOutput::Albedo,
            View::PathTraced | View::SvgfVariance | View::SvgfHistory => {
                unreachable!("handled above")
            }
        };
        let wanted = self.settings.ao(w, h);
        match self.ao.as_mut() {
            Some(ao) => {
                if self.settings.ao_differs(&self.applied) {
                    ao.set_settings(wanted)?;
                }
                if moved {
                    ao.set_camera(&camera)?;
                }
            }
            None => {
                self.ao = Some(Ao::new(&self.ctx, self.scene_gpu.clone(), &camera, wanted)?);
            }
        }
        if let Some(ao) = self.ao.as_mut() {
            ao.set_output(output);
        }
        Ok(None)
    }

    /// The path tracer's seed since its last restart (0 until the first).
    fn seed(&self) -> u32 {
        self.restarts.wrapping_mul(0x9e37_79b9)
    }

    /// Drops the techniques once the frames that use their pipelines have completed.
    fn retire_techniques(&mut self) {
        if let Some(pt) = self.pt.take() {
            self.runtime.retire(pt);
        }
        if let Some(svgf) = self.svgf.take() {
            self.runtime.retire(svgf);
        }
        self.svgf_current = false;
        if let Some(ao) = self.ao.take() {
            self.runtime.retire(ao);
        }
    }

    /// Waits for every frame in flight (before the swapchain or egui's textures change).
    pub fn wait_all(&mut self) -> GpuResult<()> {
        self.runtime.wait_all()
    }

    /// The runtime, for reading what a frame copied back (screenshots).
    pub fn runtime(&mut self) -> &mut FrameRuntime {
        &mut self.runtime
    }

    fn note_pass_times(&mut self, times: Option<crate::graph::PassTimes>) {
        if let Some(t) = times {
            self.stats.pass_times = t.passes;
            self.stats.gpu_frame_ms = t.total_ms;
        }
    }

    /// A new environment strength or rotation is a new scene on the GPU (the light table's
    /// powers depend on it): uploaded once the settings have been still for 0.3 s.
    fn apply_environment(&mut self) -> GpuResult<()> {
        if self.settings.environment_differs(&self.applied) && self.environment_changed.is_none() {
            self.environment_changed = Some(Instant::now());
        }
        let Some(since) = self.environment_changed else {
            return Ok(());
        };
        if since.elapsed() < Duration::from_millis(300) {
            return Ok(());
        }
        self.environment_changed = None;
        if !self.settings.environment_differs(&self.applied) {
            return Ok(());
        }
        self.scene.environment = adjusted_environment(
            &self.base_environment,
            self.settings.env_strength,
            self.settings.env_rotation_deg,
        );
        self.retire_techniques();
        self.counted.clear();
        self.linear_spp = None;
        self.scene_gpu = Arc::new(SceneGpu::upload(&self.ctx, &self.scene)?);
        self.runtime = FrameRuntime::new(
            &self.ctx,
            self.scene_gpu.clone(),
            DEFAULT_FRAMES_IN_FLIGHT,
            "viewer",
        )?;
        self.applied.env_strength = self.settings.env_strength;
        self.applied.env_rotation_deg = self.settings.env_rotation_deg;
        self.stats.resets += 1;
        Ok(())
    }

    /// EXR of the linear image the last screenshot frame read back (the path tracer's
    /// accumulation, or the AO's resolved image). With `screenshot.denoise` on, the path tracer's
    /// is denoised with Open Image Denoise, as `vkrt render --denoise` does: the noisy image, the
    /// albedo and the normal it was guided by are layers beside it.
    pub fn save_linear(&mut self, path: &Path) -> anyhow::Result<()> {
        let (w, h) = self.size;
        let Some(spp) = self.linear_spp else {
            anyhow::bail!("nothing has been rendered yet");
        };
        let mut rgba: Vec<f32> = self.runtime.read_latest(LINEAR, (w * h * 4) as usize)?;
        let path_traced = self.settings.view.path_traced();
        let mut layers = Vec::new();
        let mut denoiser = String::new();
        if path_traced && self.settings.screenshot_denoise {
            let n = rgba.len();
            let mut state = Vec::with_capacity(AOV_IMAGES.len());
            for (key, _, _) in AOV_IMAGES {
                state.push(self.runtime.read_latest::<f32>(key, n)?);
            }
            let images = AovImages::from_state(&AovState {
                accumulation: &rgba,
                albedo_depth: &state[0],
                normal_hits: &state[1],
                position: &state[2],
                moments: &state[3],
            });
            let clean = crate::denoise::denoise(w, h, &rgba, &images)?;
            layers.push(crate::denoise::noisy_layer(&rgba));
            layers.push(images.layer(Aov::Albedo));
            layers.push(images.layer(Aov::Normal));
            rgba = clean;
            denoiser = crate::denoise::DENOISER.into();
        }
        // The path tracer's alpha is its sample count, the AO's the support: the output is
        // opaque.
        for p in rgba.chunks_exact_mut(4) {
            p[3] = 1.0;
        }
        let meta = crate::output::ImageMeta {
            sampler: match path_traced {
                true => SamplerKind::default().name().into(),
                false => String::new(),
            },
            spp,
            seed: if path_traced { self.seed() } else { 0 },
            scene: self.info.name.clone(),
            max_depth: self.settings.max_depth,
            denoiser,
            attributes: Vec::new(),
        };
        crate::output::write_exr_layers(path, w, h, &rgba, &layers, &meta)?;
        Ok(())
    }

    pub fn backend_name(&self) -> &'static str {
        self.backend.name()
    }

    /// Uses the scene's camera `index` (the glTF file's cameras).
    pub fn use_camera(&mut self, index: usize) {
        if let Some(c) = self.scene.cameras.get(index) {
            self.camera = CameraControl::from_camera(&c.camera, self.scene.bounds());
            self.camera.set_viewport(self.size.0, self.size.1);
            self.say(format!("camera {}", c.name));
        }
    }
}

/// The rays of the path-traced frames in `counted` that have completed, read without waiting
/// (12 bytes from each one's frame slot); frames whose slot was written over are dropped.
fn completed_rays(
    frame: &mut Frame<'_, '_>,
    counted: &mut VecDeque<u64>,
) -> GpuResult<Option<u64>> {
    let mut rays = None;
    while let Some(&f) = counted.front() {
        if frame.completed().is_none_or(|c| c < f) {
            break;
        }
        counted.pop_front();
        if let Some(c) = frame.read_completed::<PathTraceStats>(COUNTERS, f, 1)? {
            *rays.get_or_insert(0) += c[0].rays();
        }
    }
    Ok(rays)
}

/// The scene's own environment scaled by `strength` and (a map) turned by `rotation_deg` more.
fn adjusted_environment(base: &Environment, strength: f32, rotation_deg: f32) -> Environment {
    match base {
        Environment::None => Environment::None,
        Environment::Uniform(c) => Environment::Uniform(*c * strength),
        Environment::Map(m) => {
            let mut m = m.clone();
            for t in &mut m.texels {
                *t *= strength;
            }
            m.rotation += rotation_deg.to_radians();
            Environment::Map(m)
        }
    }
}

/// An exponential average over about ten frames (the stats panel's times and rates).
pub(super) fn smooth(old: f64, new: f64) -> f64 {
    if old == 0.0 {
        new
    } else {
        old + (new - old) * 0.1
    }
}

fn scene_info(scene: &Scene, source: &str) -> SceneInfo {
    let triangles = scene
        .instances
        .iter()
        .map(|i| {
            scene.meshes[i.mesh as usize]
                .primitives
                .iter()
                .map(|p| p.indices.len() / 3)
                .sum::<usize>()
        })
        .sum();
    SceneInfo {
        name: scene.name.clone(),
        source: source.to_string(),
        meshes: scene.meshes.len(),
        instances: scene.instances.len(),
        triangles,
        materials: scene.materials.len(),
        textures: scene.textures.len(),
        lights: scene.lights.len(),
        cameras: scene.cameras.iter().map(|c| c.name.clone()).collect(),
        extensions: scene
            .extensions_used
            .iter()
            .map(|e| {
                let read = crate::scene::gltf::SUPPORTED_EXTENSIONS.contains(&e.as_str());
                (e.clone(), read)
            })
            .collect(),
    }
}

fn gpu_memory_mib(ctx: &Context) -> f64 {
    // vk-mem's budget: what this process has allocated from every heap.
    match ctx.allocator().get_heap_budgets() {
        Ok(budgets) => {
            budgets
                .iter()
                .map(|b| b.statistics.allocationBytes as f64)
                .sum::<f64>()
                / (1024.0 * 1024.0)
        }
        Err(_) => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scene_panel_lists_the_files_extensions_and_which_are_read() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/glass/glass.gltf");
        let mut scene = crate::scene::gltf::load(&path, &Default::default()).expect("glass.gltf");
        scene.extensions_used.push("EXT_not_a_real_one".into());
        let info = scene_info(&scene, "file");
        for e in [
            "KHR_materials_transmission",
            "KHR_materials_volume",
            "KHR_materials_ior",
        ] {
            assert!(
                info.extensions.contains(&(e.to_string(), true)),
                "{e}: {:?}",
                info.extensions
            );
        }
        assert!(info
            .extensions
            .contains(&("EXT_not_a_real_one".to_string(), false)));
        assert!(
            scene_info(&crate::scene::builtin::cornell_box(), "built-in")
                .extensions
                .is_empty()
        );
    }
}
