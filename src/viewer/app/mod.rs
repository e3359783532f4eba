//! The viewer's state, free of the window: the scene and its GPU copy, one frame runtime for
//! it, the techniques, the camera, the settings (each with a script name), the stats. A frame
//! advances the camera, lets the shown technique add its passes (one path-traced sample, through
//! SVGF when it is on, or one AO frame) to the runtime's frame, and hands the frame with the
//! technique's display image to the presenter, which adds its passes and submits: the picture
//! stays on the GPU.

mod scene;
mod screenshot;
mod stats;
mod views;

pub use scene::load_scene;
pub(in crate::viewer) use stats::smooth;

use scene::{adjusted_environment, scene_info};
use screenshot::{LinearRead, LINEAR};
use stats::{completed_rays, gpu_memory_mib};

use super::camera_control::CameraControl;
use super::presenter::{Overlay, Presenter, Shown};
use super::script::{Key, Value, View};
pub use super::settings::{SceneInfo, Settings, Stats};
use crate::gpu::frames::DEFAULT_FRAMES_IN_FLIGHT;
use crate::gpu::{Context, GpuResult};
use crate::render::compose::Compose;
use crate::render::gpu_types::PathTraceStats;
use crate::render::runtime::{FrameRuntime, HostKey, Readback};
use crate::render::techniques::ao::Ao;
use crate::render::techniques::pathtrace::{PathTrace, AOV_IMAGES};
use crate::render::techniques::svgf::Svgf;
use crate::render::{Backend, SceneGpu};
use crate::scene::{Environment, Scene};
use glam::Vec3;
use std::collections::VecDeque;
use std::sync::Arc;
use std::time::Instant;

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
    ao: Option<Ao>,
    /// The chains, and their display pass.
    compose: Compose,
    /// Path-traced frames' ray counters, read once their frames have completed.
    counted: VecDeque<Readback<PathTraceStats>>,
    /// What the last screenshot frame read back of the technique.
    linear: Option<LinearRead>,
    pub stats: Stats,
    last_frame: Option<Instant>,
    pub messages: VecDeque<String>,
    pub error: Option<String>,
    pub open_path: String,
    pub screenshot_path: String,
    /// `--allow-outside-paths`, for the files the scene panel opens too.
    pub allow_outside_paths: bool,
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
            ao: None,
            compose: Compose::new(ctx)?,
            counted: VecDeque::new(),
            linear: None,
            stats: Stats::default(),
            last_frame: None,
            messages: VecDeque::new(),
            error: None,
            open_path: String::new(),
            screenshot_path: "vkrt-view.png".into(),
            allow_outside_paths: false,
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
        match load_scene(source, aspect, self.allow_outside_paths).and_then(|mut scene| {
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
                self.linear = None;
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
        let read_aovs = screenshot && view.path_traced() && self.settings.screenshot_denoise;
        let (w, h) = self.size;

        let pt_samples = self.pt_samples;
        let mut traced = false;
        let mut rays = Ok(None);
        let (pt, svgf, ao, compose, counted) = (
            &mut self.pt,
            &mut self.svgf,
            &mut self.ao,
            &mut self.compose,
            &mut self.counted,
        );
        let presented = presenter.frame(&mut self.runtime, overlay, |frame| {
            // Beginning waited for this slot's last frame: its counters are there to read.
            rays = completed_rays(frame, counted);
            let dispatch = prepared?;
            let (out, spp) = match view {
                v if v.path_traced() => {
                    let pt = pt.as_mut().expect("prepared above");
                    traced = dispatch.is_some();
                    let out = match svgf.as_mut().filter(|_| show_svgf) {
                        _ if view == View::Noise => {
                            compose.path_traced_noise(frame, pt, dispatch.as_slice())?
                        }
                        Some(svgf) => compose.path_traced_svgf(frame, pt, svgf, dispatch)?,
                        None => compose.path_traced(frame, pt, dispatch.as_slice(), true)?,
                    };
                    if let (true, Some(path)) = (traced, out.path) {
                        counted.push_back(path.counters_readback);
                    }
                    (out, pt_samples + traced as u32)
                }
                _ => {
                    let ao = ao.as_mut().expect("prepared above");
                    // Each frame adds one to the count (add_passes advances it).
                    let done = ao.frames_done() + 1;
                    (compose.ao(frame, ao)?, done)
                }
            };
            // The linear image (and the AOVs' state to denoise it) go into the screenshot's EXR:
            // the presenter's screenshot pass copies them.
            let mut also_read = Vec::new();
            if screenshot {
                also_read.push((LINEAR, out.linear));
                if let (true, Some(ids)) = (read_aovs, out.path.and_then(|p| p.aovs)) {
                    for (id, (key, _, _)) in ids.iter().zip(AOV_IMAGES) {
                        also_read.push((HostKey::new(key), *id));
                    }
                }
            }
            let shown = Shown {
                picture: out.picture,
                also_read,
            };
            Ok((shown, spp))
        })?;
        self.stats.present_ms = presented.present_ms;
        let spp = presented.chain?;
        let shown = presented.shown;
        if let Some((&linear, aovs)) = presented.also_read.split_first() {
            self.linear = Some(LinearRead {
                linear,
                aovs: aovs.try_into().ok(),
                spp,
            });
        }
        if view.path_traced() {
            self.pt_samples = spp;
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

    /// Waits for every frame in flight (before the swapchain or egui's textures change).
    pub fn wait_all(&mut self) -> GpuResult<()> {
        self.runtime.wait_all()
    }

    /// The runtime, for reading what a frame copied back (screenshots).
    pub fn runtime(&mut self) -> &mut FrameRuntime {
        &mut self.runtime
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
