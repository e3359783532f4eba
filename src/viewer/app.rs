//! The viewer's state, free of the window: the scene and its GPU copy, the two renderers, the
//! camera, the settings (each with a script name), the stats. A frame advances the camera,
//! renders a little (one path-traced sample, or one AO frame) and gives the picture to show.

use super::camera_control::CameraControl;
use super::script::{Key, Value, View};
use crate::gpu::{Context, GpuResult};
use crate::render::ao::{AoFilter, AoOutput, AoRenderer, AoSettings};
use crate::render::{PathTracer, PathTracerSettings, SceneGpu};
use crate::scene::load::{self, SceneOptions};
use crate::scene::{Environment, Scene};
use glam::Vec3;
use std::collections::VecDeque;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Settings that change the image. Each has a name (`view`, `pt.max_depth`, `ao.half_res`...)
/// that scripts, the log and the UI share.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub view: View,
    pub target_spp: u32,
    pub max_depth: u32,
    pub clamp: Option<f32>,
    pub env_strength: f32,
    pub env_rotation_deg: f32,
    pub ao_radius: Option<f32>,
    pub ao_rays: u32,
    pub ao_half_res: bool,
    pub ao_interleave: bool,
    pub ao_filter: AoFilter,
    pub ao_atrous_iterations: u32,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            view: View::PathTraced,
            target_spp: 256,
            max_depth: 8,
            clamp: None,
            env_strength: 1.0,
            env_rotation_deg: 0.0,
            ao_radius: None,
            ao_rays: 1,
            ao_half_res: false,
            ao_interleave: false,
            ao_filter: AoFilter::Full,
            ao_atrous_iterations: 4,
        }
    }
}

/// Names of the checkbox settings `click` toggles.
pub const TOGGLES: [&str; 2] = ["ao.half_res", "ao.interleave"];

impl Settings {
    /// Sets `name` from a script's or the UI's value.
    pub fn set(&mut self, name: &str, value: &Value) -> Result<(), String> {
        let number = || match value {
            Value::Number(n) => Ok(*n),
            other => Err(format!("{name} takes a number, not {other:?}")),
        };
        let flag = || match value {
            Value::Bool(b) => Ok(*b),
            other => Err(format!("{name} takes true or false, not {other:?}")),
        };
        let count = |lo: f64, hi: f64| -> Result<u32, String> {
            let n = number()?;
            if n.fract() != 0.0 || !(lo..=hi).contains(&n) {
                return Err(format!(
                    "{name} takes a whole number in {lo}..={hi}, not {n}"
                ));
            }
            Ok(n as u32)
        };
        match name {
            "view" => match value {
                Value::Word(w) => {
                    self.view = View::from_name(w).ok_or_else(|| format!("no view {w}"))?
                }
                other => return Err(format!("view takes a name, not {other:?}")),
            },
            "pt.target_spp" => self.target_spp = count(1.0, 1e6)?,
            "pt.max_depth" => self.max_depth = count(1.0, 64.0)?,
            "pt.clamp" => {
                self.clamp = match value {
                    Value::Word(w) if w == "off" => None,
                    _ => {
                        let c = number()?;
                        if !(c.is_finite() && c > 0.0) {
                            return Err(format!(
                                "pt.clamp takes a positive number or off, not {c}"
                            ));
                        }
                        Some(c as f32)
                    }
                }
            }
            "pt.env_strength" => {
                let s = number()?;
                if !(s.is_finite() && s >= 0.0) {
                    return Err(format!("pt.env_strength takes a number >= 0, not {s}"));
                }
                self.env_strength = s as f32;
            }
            "pt.env_rotation" => {
                let r = number()?;
                if !r.is_finite() {
                    return Err("pt.env_rotation takes degrees".into());
                }
                self.env_rotation_deg = r as f32;
            }
            "ao.radius" => {
                let r = number()?;
                self.ao_radius = if r.is_infinite() && r > 0.0 {
                    None
                } else if r > 0.0 {
                    Some(r as f32)
                } else {
                    return Err(format!("ao.radius takes a positive length or inf, not {r}"));
                }
            }
            "ao.rays" => self.ao_rays = count(1.0, 64.0)?,
            "ao.half_res" => self.ao_half_res = flag()?,
            "ao.interleave" => self.ao_interleave = flag()?,
            "ao.filter" => match value {
                Value::Word(w) => self.ao_filter = w.parse()?,
                other => {
                    return Err(format!(
                        "ao.filter takes off, temporal or full, not {other:?}"
                    ))
                }
            },
            "ao.atrous_iterations" => self.ao_atrous_iterations = count(0.0, 6.0)?,
            other => return Err(format!("no setting {other}")),
        }
        Ok(())
    }

    pub fn toggle(&mut self, name: &str) -> Result<(), String> {
        match name {
            "ao.half_res" => self.ao_half_res = !self.ao_half_res,
            "ao.interleave" => self.ao_interleave = !self.ao_interleave,
            other => return Err(format!("{other} is not a checkbox (those are {TOGGLES:?})")),
        }
        Ok(())
    }

    fn ao(&self, width: u32, height: u32) -> AoSettings {
        AoSettings {
            width,
            height,
            radius: self.ao_radius,
            rays: self.ao_rays,
            half_res: self.ao_half_res,
            interleave: self.ao_interleave,
            filter: self.ao_filter,
            atrous_iterations: self.ao_atrous_iterations,
            ..AoSettings::default()
        }
    }

    /// Whether the path tracer's image depends on a difference between `self` and `other`.
    fn path_traced_differs(&self, other: &Settings) -> bool {
        (self.max_depth, self.clamp) != (other.max_depth, other.clamp)
    }

    fn environment_differs(&self, other: &Settings) -> bool {
        (self.env_strength, self.env_rotation_deg) != (other.env_strength, other.env_rotation_deg)
    }

    fn ao_differs(&self, other: &Settings) -> bool {
        self.ao(1, 1) != other.ao(1, 1)
    }
}

/// What the stats panel shows; times are smoothed over about half a second.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub frame: u64,
    pub frame_ms: f64,
    /// CPU time of the last frame's render calls and readback.
    pub render_ms: f64,
    /// CPU time of the UI (layout and tessellation), measured by the front end.
    pub ui_ms: f64,
    pub spp: u32,
    pub samples_per_second: f64,
    pub rays_per_second: f64,
    pub gpu_memory_mib: f64,
    pub resets: u64,
    /// GPU time per graph pass of the shown renderer's newest measured frame, and its total.
    pub pass_times: Vec<(String, f64)>,
    pub gpu_frame_ms: f64,
}

/// Counts for the scene panel.
#[derive(Clone, Debug, Default)]
pub struct SceneInfo {
    pub name: String,
    pub source: String,
    pub meshes: usize,
    pub instances: usize,
    pub triangles: usize,
    pub materials: usize,
    pub textures: usize,
    pub lights: usize,
    pub cameras: Vec<String>,
}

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
    Ok(loaded.scene)
}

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
    tracer: Option<PathTracer>,
    ao: Option<AoRenderer>,
    picture: Vec<u8>,
    picture_size: (u32, u32),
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
            tracer: None,
            ao: None,
            picture: Vec::new(),
            picture_size: (0, 0),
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
            self.tracer = None;
            self.ao = None;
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
            let gpu = SceneGpu::upload(&self.ctx, &scene)?;
            Ok((scene, base, gpu))
        }) {
            Ok((scene, base, gpu)) => {
                self.tracer = None;
                self.ao = None;
                self.camera = CameraControl::from_camera(&scene.camera, scene.bounds());
                self.camera.set_viewport(self.size.0, self.size.1);
                self.info = scene_info(&scene, source);
                self.base_environment = base;
                self.scene = scene;
                self.scene_gpu = Arc::new(gpu);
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

    /// Renders one frame's worth; `last_picture` is then what to show.
    pub fn frame(&mut self, dt: f32) -> anyhow::Result<()> {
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
        let camera = self.camera.to_camera();
        let (w, h) = self.size;

        let view = self.settings.view;
        if view == View::PathTraced {
            let tracer = match self.tracer.take() {
                Some(mut t) => {
                    if moved {
                        t.set_camera(&camera)?;
                        self.stats.resets += 1;
                    }
                    if self.settings.path_traced_differs(&self.applied) {
                        t.set_quality(self.settings.max_depth, self.settings.clamp)?;
                        self.stats.resets += 1;
                    }
                    t
                }
                None => PathTracer::new(
                    &self.ctx,
                    self.scene_gpu.clone(),
                    &camera,
                    PathTracerSettings {
                        width: w,
                        height: h,
                        max_depth: self.settings.max_depth,
                        clamp: self.settings.clamp,
                        ..PathTracerSettings::default()
                    },
                )?,
            };
            self.applied.max_depth = self.settings.max_depth;
            self.applied.clamp = self.settings.clamp;
            let tracer = self.tracer.insert(tracer);
            if tracer.samples_done() < self.settings.target_spp || self.picture_size != (w, h) {
                let t0 = Instant::now();
                if tracer.samples_done() < self.settings.target_spp {
                    let stats = tracer.render(1, |_| {})?;
                    let secs = t0.elapsed().as_secs_f64().max(1e-9);
                    self.stats.samples_per_second =
                        smooth(self.stats.samples_per_second, (w * h) as f64 / secs);
                    self.stats.rays_per_second =
                        smooth(self.stats.rays_per_second, stats.rays as f64 / secs);
                }
                self.picture = tracer.read_tonemapped()?;
                self.picture_size = (w, h);
            }
            self.stats.spp = tracer.samples_done();
            let times = tracer.pass_times().cloned();
            self.note_pass_times(times);
        } else {
            let output = match view {
                View::Ao => AoOutput::Ao,
                View::Normal => AoOutput::Normal,
                View::Depth => AoOutput::Depth,
                View::Velocity => AoOutput::Velocity,
                View::AoRaw => AoOutput::Raw,
                View::AoTemporal => AoOutput::Temporal,
                View::AoSpatial => AoOutput::Spatial,
                View::Albedo => AoOutput::Albedo,
                View::PathTraced => unreachable!("handled above"),
            };
            let wanted = self.settings.ao(w, h);
            let ao = match self.ao.take() {
                Some(mut ao) => {
                    if self.settings.ao_differs(&self.applied) {
                        ao.set_settings(wanted)?;
                    }
                    if moved {
                        ao.set_camera(&camera)?;
                    }
                    ao
                }
                None => AoRenderer::new(&self.ctx, self.scene_gpu.clone(), &camera, wanted)?,
            };
            let ao = self.ao.insert(ao);
            ao.set_output(output);
            let t0 = Instant::now();
            ao.render(1, |_| {})?;
            let rgba = ao.read_rgba()?;
            let secs = t0.elapsed().as_secs_f64().max(1e-9);
            let (aw, ah) = ao.settings().ao_size();
            let traced = (aw * ah) as f64 / if ao.settings().interleave { 4.0 } else { 1.0 };
            self.stats.rays_per_second = smooth(
                self.stats.rays_per_second,
                traced * ao.settings().rays as f64 / secs,
            );
            self.stats.samples_per_second = 0.0;
            self.stats.spp = ao.frames_done();
            let times = ao.pass_times().cloned();
            self.note_pass_times(times);
            self.picture = encode_srgb(&rgba);
            self.picture_size = (w, h);
        }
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
        Ok(())
    }

    /// The last picture rendered (a grey one before the first): width, height, sRGB RGBA8.
    pub fn last_picture(&mut self) -> (u32, u32, &[u8]) {
        if self.picture.is_empty() {
            let (w, h) = self.size;
            self.picture = vec![40; (w * h * 4) as usize];
            self.picture_size = (w, h);
        }
        (self.picture_size.0, self.picture_size.1, &self.picture)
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
        self.tracer = None;
        self.ao = None;
        self.scene_gpu = Arc::new(SceneGpu::upload(&self.ctx, &self.scene)?);
        self.applied.env_strength = self.settings.env_strength;
        self.applied.env_rotation_deg = self.settings.env_rotation_deg;
        self.stats.resets += 1;
        Ok(())
    }

    /// EXR of the linear image (the path tracer's accumulation, or the AO).
    pub fn save_linear(&mut self, path: &Path) -> anyhow::Result<()> {
        let (w, h) = self.size;
        let (rgba, spp) = match (self.settings.view, &mut self.tracer, &mut self.ao) {
            (View::PathTraced, Some(t), _) => (t.read_image()?, t.samples_done()),
            (_, _, Some(ao)) => (ao.read_rgba()?, ao.frames_done()),
            _ => anyhow::bail!("nothing has been rendered yet"),
        };
        let meta = crate::output::ImageMeta {
            spp,
            seed: 0,
            scene: self.info.name.clone(),
            max_depth: self.settings.max_depth,
        };
        crate::output::write_exr(path, w, h, &rgba, &meta)?;
        Ok(())
    }

    pub fn backend_name(&self) -> &'static str {
        self.tracer.as_ref().map_or("-", |t| t.backend().name())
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
    }
}

/// `output::srgb_rgba8` through a 4096-entry table: the exact curve per channel was a large
/// part of a 1280x720 AO frame. Within one code value of the exact encoding.
pub fn encode_srgb(rgba: &[f32]) -> Vec<u8> {
    static TABLE: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        (0..4096)
            .map(|i| (crate::output::linear_to_srgb((i as f32 + 0.5) / 4096.0) * 255.0 + 0.5) as u8)
            .collect()
    });
    let e = |v: f32| table[((v.clamp(0.0, 1.0) * 4096.0) as usize).min(4095)];
    rgba.chunks_exact(4)
        .flat_map(|p| [e(p[0]), e(p[1]), e(p[2]), 255])
        .collect()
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
