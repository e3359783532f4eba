//! `vkrt view` in a window: winit's event loop feeds egui and the camera; a zero-size window
//! renders nothing until it has a size again; a resize recreates the swapchain at once and the
//! renderers once the size has been still for a moment.

use super::driver::Driver;
use super::presenter::Presenter;
use super::script::Key;
use super::{context, make_app, script_scheduler, ViewerOptions};
use crate::gpu::surface::{self, Surface, SurfaceTarget};
use anyhow::Context as _;
use ash::vk;
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, ModifiersState, PhysicalKey};
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::{Window, WindowId};

pub fn run(options: ViewerOptions) -> anyhow::Result<()> {
    let event_loop = EventLoop::new().context("opening the display")?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut handler = Handler {
        options: Some(options),
        running: None,
        error: None,
    };
    event_loop.run_app(&mut handler)?;
    match handler.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct Handler {
    options: Option<ViewerOptions>,
    running: Option<Running>,
    error: Option<anyhow::Error>,
}

/// Which button a camera drag holds (a press that egui did not take).
#[derive(Default)]
struct Mouse {
    position: Option<(f64, f64)>,
    orbit: bool,
    pan: bool,
    look: bool,
}

struct Running {
    // Dropped in this order: the driver (and its surface) before the window.
    driver: Driver,
    egui_state: egui_winit::State,
    window: Arc<Window>,
    mouse: Mouse,
    modifiers: ModifiersState,
    last: Instant,
    minimized: bool,
}

impl Handler {
    fn start(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<Running> {
        let options = self.options.take().context("the viewer started twice")?;
        let scheduler = script_scheduler(&options)?;
        let attributes = Window::default_attributes()
            .with_title(format!("vkrt - {}", options.scene))
            .with_inner_size(PhysicalSize::new(options.width, options.height));
        let window = Arc::new(event_loop.create_window(attributes)?);
        let display = window.display_handle()?.as_raw();
        let ctx = context(&options, surface::instance_extensions(Some(display))?)?;
        let surface = Surface::new(
            &ctx,
            SurfaceTarget::Window {
                display,
                window: window.window_handle()?.as_raw(),
            },
        )?;
        let size = window.inner_size();
        let presenter = Presenter::new(
            &ctx,
            surface,
            vk::Extent2D {
                width: size.width.max(1),
                height: size.height.max(1),
            },
            options.present,
        )?;
        let mut options = options;
        (options.width, options.height) = (size.width.max(1), size.height.max(1));
        let app = make_app(&ctx, &options)?;
        let driver = Driver::new(ctx, presenter, app, options, scheduler);
        let egui_state = egui_winit::State::new(
            driver.egui.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            None,
        );
        log::info!("window {}x{}", size.width, size.height);
        Ok(Running {
            driver,
            egui_state,
            window,
            mouse: Mouse::default(),
            modifiers: ModifiersState::default(),
            last: Instant::now(),
            minimized: size.width == 0 || size.height == 0,
        })
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        log::error!("{e:#}");
        self.error = Some(e);
        self.running = None;
        event_loop.exit();
    }
}

impl ApplicationHandler for Handler {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_none() && self.options.is_some() {
            match self.start(event_loop) {
                Ok(r) => self.running = Some(r),
                Err(e) => self.fail(event_loop, e),
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        let consumed = r.egui_state.on_window_event(&r.window, &event).consumed;
        let result = match event {
            WindowEvent::CloseRequested => {
                let done = r.driver.finish();
                self.running = None;
                event_loop.exit();
                if let Err(e) = done {
                    self.error = Some(e);
                }
                return;
            }
            WindowEvent::Resized(size) => r.resized(size),
            WindowEvent::DroppedFile(path) => {
                r.driver.app.open(&path.to_string_lossy());
                Ok(())
            }
            WindowEvent::ModifiersChanged(m) => {
                r.modifiers = m.state();
                Ok(())
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                let take = down && !consumed && !r.driver.egui.is_pointer_over_egui();
                let shift = r.modifiers.shift_key();
                match button {
                    MouseButton::Left if take || !down => {
                        r.mouse.orbit = down && !shift;
                        r.mouse.pan = down && shift;
                    }
                    MouseButton::Middle if take || !down => r.mouse.pan = down,
                    MouseButton::Right if take || !down => r.mouse.look = down,
                    _ => {}
                }
                Ok(())
            }
            WindowEvent::CursorMoved { position, .. } => {
                let p = (position.x, position.y);
                if let Some(old) = r.mouse.position {
                    let (dx, dy) = ((p.0 - old.0) as f32, (p.1 - old.1) as f32);
                    let camera = &mut r.driver.app.camera;
                    if r.mouse.orbit {
                        camera.orbit(dx, dy);
                    }
                    if r.mouse.pan {
                        camera.pan(dx, dy);
                    }
                    if r.mouse.look {
                        camera.look(dx, dy);
                    }
                }
                r.mouse.position = Some(p);
                Ok(())
            }
            WindowEvent::MouseWheel { delta, .. } if !consumed => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                r.driver.app.camera.dolly(steps);
                Ok(())
            }
            WindowEvent::KeyboardInput { event, .. } => {
                // Ctrl+Q quits like closing the window (the run is checked for validation
                // messages either way).
                if event.state == ElementState::Pressed
                    && r.modifiers.control_key()
                    && event.physical_key == PhysicalKey::Code(KeyCode::KeyQ)
                {
                    r.driver.quit = true;
                } else if !r.driver.egui.egui_wants_keyboard_input() {
                    if let PhysicalKey::Code(code) = event.physical_key {
                        if let Some(key) = key_of(code) {
                            r.driver
                                .app
                                .key(key, event.state == ElementState::Pressed && !event.repeat);
                        }
                    }
                }
                Ok(())
            }
            WindowEvent::RedrawRequested => r.redraw(),
            _ => Ok(()),
        };
        let done = self.running.as_ref().is_some_and(|r| r.driver.done());
        match result {
            Err(e) => self.fail(event_loop, e),
            Ok(()) if done => {
                if let Some(mut r) = self.running.take() {
                    if let Err(e) = r.driver.finish() {
                        self.error = Some(e);
                    }
                }
                event_loop.exit();
            }
            Ok(()) => {}
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        if let Some(r) = &self.running {
            if !r.minimized {
                r.window.request_redraw();
            }
        }
    }
}

impl Running {
    fn resized(&mut self, size: PhysicalSize<u32>) -> anyhow::Result<()> {
        log::info!("window resized to {}x{}", size.width, size.height);
        self.minimized = size.width == 0 || size.height == 0;
        if self.minimized {
            return Ok(());
        }
        // The swapchain follows at once; the renderers follow the picture's area once it is
        // still (Driver::step).
        self.driver.resize(size.width, size.height)
    }

    fn redraw(&mut self) -> anyhow::Result<()> {
        if self.minimized {
            return Ok(());
        }
        let now = Instant::now();
        let dt = now.duration_since(self.last).as_secs_f32().min(0.25);
        self.last = now;
        let input = self.egui_state.take_egui_input(&self.window);
        let output = self.driver.step(input, dt)?;
        self.egui_state.handle_platform_output(&self.window, output);
        Ok(())
    }
}

fn key_of(code: KeyCode) -> Option<Key> {
    Some(match code {
        KeyCode::KeyW => Key::W,
        KeyCode::KeyA => Key::A,
        KeyCode::KeyS => Key::S,
        KeyCode::KeyD => Key::D,
        KeyCode::KeyQ => Key::Q,
        KeyCode::KeyE => Key::E,
        KeyCode::ShiftLeft | KeyCode::ShiftRight => Key::Shift,
        KeyCode::KeyF => Key::F,
        KeyCode::KeyR => Key::R,
        _ => return None,
    })
}
