//! `vkrt view` with no display: a `VK_EXT_headless_surface` swapchain, virtual time, input only
//! from the script. Used by tests and scripts; the frames are the windowed viewer's frames.

use super::driver::Driver;
use super::presenter::Presenter;
use super::script::HEADLESS_FRAME_DT;
use super::{context, make_app, script_scheduler, ViewerOptions};
use crate::gpu::surface::{self, Surface, SurfaceTarget};
use ash::vk;

pub fn run(options: ViewerOptions) -> anyhow::Result<()> {
    let scheduler = script_scheduler(&options)?;
    let ctx = context(&options, surface::instance_extensions(None)?)?;
    let surface = Surface::new(&ctx, SurfaceTarget::Headless)?;
    let size = vk::Extent2D {
        width: options.width,
        height: options.height,
    };
    let presenter = Presenter::new(&ctx, surface, size, options.present)?;
    let app = make_app(&ctx, &options)?;
    let mut driver = Driver::new(ctx, presenter, app, options, scheduler);
    while !driver.done() {
        driver.step(egui::RawInput::default(), HEADLESS_FRAME_DT as f32)?;
    }
    log::info!("headless: {} frames", driver.frame);
    driver.finish()
}
