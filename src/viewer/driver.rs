//! One viewer frame, the same with a window and without: script events, the UI, the render,
//! presentation, screenshots. The front ends (window.rs, headless.rs) only feed it input.

use super::app::{smooth, App, Settings};
use super::presenter::{Overlay, Presenter};
use super::script::{Action, Scheduler, View, HEADLESS_FRAME_DT};
use super::ui::{self, Layout};
use super::ViewerOptions;
use crate::gpu::Context;
use anyhow::Context as _;
use ash::vk;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

pub struct Driver {
    pub ctx: Arc<Context>,
    pub presenter: Presenter,
    pub egui: egui::Context,
    pub app: App,
    pub layout: Layout,
    logged_layout: Layout,
    scheduler: Option<Scheduler>,
    /// Pointer events a script's `click` injects into the next egui frame (headless).
    pub injected: Vec<egui::Event>,
    pub frame: u64,
    pub quit: bool,
    screenshot: Option<PathBuf>,
    pub options: ViewerOptions,
    /// The window's size changed to this at that time: the renderers follow once it is still.
    pub pending_size: Option<((u32, u32), Instant)>,
    /// Per frame after the first few: whole frame, render, UI (layout + tessellation), present
    /// (CPU ms), and the bytes the CPU read and wrote through mapped buffers. The latest
    /// [`TIMED_FRAMES`] only, so that a viewer left open for days does not grow.
    timings: VecDeque<[f64; 6]>,
    /// When the first frame began: `--seconds` counts from it.
    started: Option<Instant>,
}

/// Frames the closing timing medians cover (the latest ones).
const TIMED_FRAMES: usize = 10_000;
/// Frames left out of the timing medians: pipelines compile, renderers start.
const WARMUP_FRAMES: u64 = 5;

impl Driver {
    pub fn new(
        ctx: Arc<Context>,
        presenter: Presenter,
        app: App,
        options: ViewerOptions,
        scheduler: Option<Scheduler>,
    ) -> Driver {
        Driver {
            ctx,
            presenter,
            egui: egui::Context::default(),
            app,
            layout: Layout::new(),
            logged_layout: Layout::new(),
            scheduler,
            injected: Vec::new(),
            frame: 0,
            quit: false,
            screenshot: None,
            options,
            pending_size: None,
            timings: VecDeque::new(),
            started: None,
        }
    }

    /// The frames this run lasts: `--frames`, stretched to the script's last event. With
    /// `--seconds` alone, the time ends the run, not the script.
    pub fn frame_limit(&self) -> Option<u64> {
        let script_end = self
            .scheduler
            .as_ref()
            .and_then(|s| s.last_frame())
            .map(|f| f + 1);
        match (self.options.frames, script_end) {
            (Some(n), Some(s)) => Some(n.max(s)),
            (Some(n), None) => Some(n),
            (None, s) => s.filter(|_| self.presenter.headless() && self.options.seconds.is_none()),
        }
    }

    /// Whether the run is over: quit, the frames done, or `--seconds` passed. A headless run
    /// with neither frames, script nor seconds shows one frame.
    pub fn done(&self) -> bool {
        if self.quit {
            return true;
        }
        if let (Some(seconds), Some(started)) = (self.options.seconds, self.started) {
            if started.elapsed().as_secs_f64() >= seconds {
                return true;
            }
        }
        match self.frame_limit() {
            Some(n) => self.frame >= n,
            None => self.presenter.headless() && self.options.seconds.is_none() && self.frame >= 1,
        }
    }

    /// Applies the script's events due before this frame.
    fn run_script(&mut self) -> anyhow::Result<()> {
        let Some(scheduler) = self.scheduler.as_mut() else {
            return Ok(());
        };
        for event in scheduler.due(self.frame) {
            let line = event.line;
            let result: Result<(), String> = match event.action {
                Action::Orbit { dx, dy } => {
                    self.app.camera.orbit(dx as f32, dy as f32);
                    Ok(())
                }
                Action::Pan { dx, dy } => {
                    self.app.camera.pan(dx as f32, dy as f32);
                    Ok(())
                }
                Action::Dolly { steps } => {
                    self.app.camera.dolly(steps as f32);
                    Ok(())
                }
                Action::Look { dx, dy } => {
                    self.app.camera.look(dx as f32, dy as f32);
                    Ok(())
                }
                Action::KeyDown(k) => {
                    self.app.key(k, true);
                    Ok(())
                }
                Action::KeyUp(k) => {
                    self.app.key(k, false);
                    Ok(())
                }
                Action::Press(k) => {
                    self.app.key(k, true);
                    self.app.key(k, false);
                    Ok(())
                }
                Action::View(v) => {
                    self.app.settings.view = v;
                    log::info!("setting view = {}", v.name());
                    Ok(())
                }
                Action::Click(name) => self.click(&name),
                Action::Set { name, value } => self.app.set(&name, &value),
                Action::Resize { width, height } => {
                    self.resize(width, height)?;
                    Ok(())
                }
                Action::Open(path) => {
                    self.app.open(&path.to_string_lossy());
                    Ok(())
                }
                Action::Screenshot(path) => {
                    self.screenshot = Some(path);
                    Ok(())
                }
                Action::Log(text) => {
                    log::info!("script: {text}");
                    Ok(())
                }
                Action::Quit => {
                    self.quit = true;
                    Ok(())
                }
            };
            if let Err(e) = result {
                anyhow::bail!("line {line} of the script: {e}");
            }
        }
        Ok(())
    }

    /// A script's click on a named checkbox: a real pointer click at the widget when the UI
    /// has drawn it (so the test goes through egui), else the setting itself.
    fn click(&mut self, name: &str) -> Result<(), String> {
        match self.layout.get(name) {
            Some(&[x, y, w, h]) => {
                let ppp = self.egui.pixels_per_point();
                let pos = egui::pos2((x + w * 0.5) / ppp, (y + h * 0.5) / ppp);
                self.injected.push(egui::Event::PointerMoved(pos));
                for pressed in [true, false] {
                    self.injected.push(egui::Event::PointerButton {
                        pos,
                        button: egui::PointerButton::Primary,
                        pressed,
                        modifiers: egui::Modifiers::default(),
                    });
                }
                Ok(())
            }
            None => self.app.toggle(name),
        }
    }

    /// A script's resize: the headless surface takes the new size at once.
    pub fn resize(&mut self, width: u32, height: u32) -> anyhow::Result<()> {
        self.app.wait_all()?;
        self.presenter.resize(vk::Extent2D { width, height })?;
        Ok(())
    }

    /// One frame: `input` is egui's input so far (the window's events, or nothing headless).
    pub fn step(
        &mut self,
        mut input: egui::RawInput,
        dt: f32,
    ) -> anyhow::Result<egui::PlatformOutput> {
        let step_start = Instant::now();
        self.started.get_or_insert(step_start);
        let (read0, written0) = crate::gpu::traffic::host_bytes();
        self.run_script()?;
        if let Some((size, since)) = self.pending_size {
            if since.elapsed().as_millis() >= 250 {
                self.app.resize(size.0, size.1);
                self.pending_size = None;
            }
        }
        let extent = self.presenter.extent();
        let ppp = self.egui.pixels_per_point();
        if input.screen_rect.is_none() {
            input.screen_rect = Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(extent.width as f32 / ppp, extent.height as f32 / ppp),
            ));
        }
        input.events.append(&mut self.injected);
        let before: Settings = self.app.settings.clone();
        let ui_start = Instant::now();
        let mut requests = ui::UiRequests::default();
        let (app, layout) = (&mut self.app, &mut self.layout);
        let mut central = egui::Rect::NOTHING;
        let output = self.egui.run_ui(input, |ui| {
            requests = ui::draw(ui, app, layout);
            central = ui.available_rect_before_wrap();
        });
        // The picture fills what the panels leave; the renderers follow that size.
        let target = [
            (central.min.x * ppp).round().max(0.0) as u32,
            (central.min.y * ppp).round().max(0.0) as u32,
            (central.width() * ppp).round().max(1.0) as u32,
            (central.height() * ppp).round().max(1.0) as u32,
        ];
        let wanted = (target[2], target[3]);
        if wanted != self.app.render_size() {
            match self.pending_size {
                _ if self.frame == 0 => self.app.resize(wanted.0, wanted.1),
                Some((size, _)) if size == wanted => {}
                _ => self.pending_size = Some((wanted, Instant::now())),
            }
        }
        log_changes(&before, &self.app.settings);
        if self.layout != self.logged_layout {
            for (name, [x, y, w, h]) in &self.layout {
                log::info!("ui: {name} at {x:.0},{y:.0} size {w:.0}x{h:.0}");
            }
            self.logged_layout = self.layout.clone();
        }
        let platform = output.platform_output;
        let mut delta = output.textures_delta;
        // A texture is freed only once no frame in flight draws with it.
        let applied = match delta.free.is_empty() {
            true => Ok(()),
            false => self.app.wait_all(),
        }
        .and_then(|()| self.presenter.update_textures(&delta));
        // egui asserts that every delta was handled; a failed upload is reported below.
        delta.clear();
        applied?;
        let primitives = self.egui.tessellate(output.shapes, output.pixels_per_point);
        let ui_ms = ui_start.elapsed().as_secs_f64() * 1e3;
        self.app.stats.ui_ms = smooth(self.app.stats.ui_ms, ui_ms);
        if let Some(path) = requests.open {
            self.app.open(&path);
        }
        if let Some(k) = requests.camera {
            self.app.use_camera(k);
        }
        if let Some(path) = requests.screenshot {
            self.screenshot = Some(PathBuf::from(path));
        }

        let render_start = Instant::now();
        let screenshot = self.screenshot.take();
        let overlay = Overlay {
            target,
            primitives: &primitives,
            pixels_per_point: output.pixels_per_point,
            screenshot: screenshot.is_some(),
        };
        let rendered = self.app.frame(dt, &mut self.presenter, overlay);
        let render_ms = render_start.elapsed().as_secs_f64() * 1e3;
        let shown = match rendered {
            Ok(shown) => shown,
            Err(e) => {
                // A view the device cannot show (AO without ray queries, albedo) is reported
                // and left; anything failing in the path tracer is the end.
                if self.app.settings.view == View::PathTraced {
                    return Err(e.context("rendering the path-traced view"));
                }
                let message = format!("{e:#}");
                log::error!("{message}");
                self.app.error = Some(message);
                self.app.settings.view = View::PathTraced;
                false
            }
        };
        let present_start = Instant::now();
        if self.presenter.needs_recreate() {
            let e = self.presenter.extent();
            self.resize(e.width, e.height)?;
        }
        if let Some(path) = screenshot {
            if shown {
                self.save_screenshot(&path)?;
            } else {
                self.screenshot = Some(path);
            }
        }
        // Presenting is part of the app's frame now; its share is the app's measurement of it.
        let presented = self.app.stats.present_ms;
        let present_ms = presented + present_start.elapsed().as_secs_f64() * 1e3;
        let step_ms = step_start.elapsed().as_secs_f64() * 1e3;
        // Soaks and leak tests read this line: memory after the frame, and its CPU time.
        log::debug!(
            "frame {}: rss {:.1} MiB, device {:.1} MiB, step {:.2} ms",
            self.frame,
            resident_mib(),
            self.app.stats.gpu_memory_mib,
            step_ms
        );
        if self.frame >= WARMUP_FRAMES {
            if self.timings.len() == TIMED_FRAMES {
                self.timings.pop_front();
            }
            self.timings.push_back([
                step_ms,
                render_ms - presented,
                ui_ms,
                present_ms,
                (crate::gpu::traffic::host_bytes().0 - read0) as f64,
                (crate::gpu::traffic::host_bytes().1 - written0) as f64,
            ]);
        }
        self.frame += 1;
        Ok(platform)
    }

    /// PNG of what was shown; next to it an EXR of the linear image.
    fn save_screenshot(&mut self, path: &Path) -> anyhow::Result<()> {
        let Some((w, h, rgba)) = self.presenter.read_screenshot(self.app.runtime())? else {
            anyhow::bail!("no screenshot was taken");
        };
        crate::output::write_png_rgba8(path, w, h, &rgba)
            .with_context(|| format!("writing {}", path.display()))?;
        let exr = path.with_extension("exr");
        if let Err(e) = self.app.save_linear(&exr) {
            log::warn!("no linear image for {}: {e:#}", exr.display());
        }
        self.app
            .say(format!("saved {} and {}", path.display(), exr.display()));
        Ok(())
    }

    /// Saves `--screenshot` from one more frame, then checks validation.
    pub fn finish(&mut self) -> anyhow::Result<()> {
        self.log_timings();
        if let Some(path) = self.options.screenshot.clone() {
            self.screenshot = Some(path);
            self.step(egui::RawInput::default(), HEADLESS_FRAME_DT as f32)?;
        }
        self.app.wait_all()?;
        let messages = self.ctx.validation_messages();
        if !messages.is_empty() {
            anyhow::bail!(
                "{} validation messages:\n{}",
                messages.len(),
                messages.join("\n")
            );
        }
        Ok(())
    }
}

impl Driver {
    /// Medians over the run's latest frames, after its first few.
    fn log_timings(&self) {
        let steady = &self.timings;
        if steady.is_empty() {
            return;
        }
        let median = |k: usize| {
            let mut v: Vec<f64> = steady.iter().map(|t| t[k]).collect();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        log::info!(
            "timing over {} frames (median ms): frame {:.1}, render {:.1}, UI {:.2}, present {:.2}",
            steady.len(),
            median(0),
            median(1),
            median(2),
            median(3)
        );
        log::info!(
            "host traffic per frame (median bytes): read {:.0}, written {:.0}",
            median(4),
            median(5)
        );
    }
}

/// Logs each setting the UI changed, by its script name (tests read these lines).
fn log_changes(before: &Settings, after: &Settings) {
    let pairs: [(&str, String, String); 15] = [
        ("view", before.view.name().into(), after.view.name().into()),
        (
            "pt.target_spp",
            before.target_spp.to_string(),
            after.target_spp.to_string(),
        ),
        (
            "pt.target_time",
            format!("{:?}", before.target_seconds),
            format!("{:?}", after.target_seconds),
        ),
        (
            "pt.max_depth",
            before.max_depth.to_string(),
            after.max_depth.to_string(),
        ),
        (
            "pt.clamp",
            format!("{:?}", before.clamp),
            format!("{:?}", after.clamp),
        ),
        (
            "pt.noise_threshold",
            format!("{:?}", before.noise_threshold),
            format!("{:?}", after.noise_threshold),
        ),
        (
            "pt.light_sampler",
            before.light_sampler.name().to_string(),
            after.light_sampler.name().to_string(),
        ),
        (
            "pt.env_strength",
            before.env_strength.to_string(),
            after.env_strength.to_string(),
        ),
        (
            "pt.env_rotation",
            before.env_rotation_deg.to_string(),
            after.env_rotation_deg.to_string(),
        ),
        (
            "ao.radius",
            format!("{:?}", before.ao_radius),
            format!("{:?}", after.ao_radius),
        ),
        (
            "ao.rays",
            before.ao_rays.to_string(),
            after.ao_rays.to_string(),
        ),
        (
            "ao.half_res",
            before.ao_half_res.to_string(),
            after.ao_half_res.to_string(),
        ),
        (
            "ao.interleave",
            before.ao_interleave.to_string(),
            after.ao_interleave.to_string(),
        ),
        (
            "ao.filter",
            before.ao_filter.to_string(),
            after.ao_filter.to_string(),
        ),
        (
            "ao.atrous_iterations",
            before.ao_atrous_iterations.to_string(),
            after.ao_atrous_iterations.to_string(),
        ),
    ];
    for (name, old, new) in pairs {
        if old != new {
            log::info!("setting {name} = {new} (was {old})");
        }
    }
}

/// This process's resident memory (Linux /proc; 0 elsewhere), for the stats and the leak test.
pub fn resident_mib() -> f64 {
    crate::process_memory::mib(crate::process_memory::ProcessMemory::now().resident)
}
