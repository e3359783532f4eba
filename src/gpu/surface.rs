//! Where the viewer presents: a window's surface (through ash-window), or with no display a
//! `VK_EXT_headless_surface`, so headless runs go through the same swapchain code as windows.

use super::{Context, GpuError, GpuResult};
use ash::{ext, khr, vk};
use std::ffi::CStr;
use std::sync::Arc;
use winit::raw_window_handle::{RawDisplayHandle, RawWindowHandle};

/// What the surface is made from.
#[derive(Clone, Copy)]
pub enum SurfaceTarget {
    Window {
        display: RawDisplayHandle,
        window: RawWindowHandle,
    },
    Headless,
}

/// The instance extensions a surface of this kind needs.
pub fn instance_extensions(display: Option<RawDisplayHandle>) -> GpuResult<Vec<&'static CStr>> {
    match display {
        None => Ok(vec![khr::surface::NAME, ext::headless_surface::NAME]),
        Some(display) => {
            let names = ash_window::enumerate_required_extensions(display).map_err(|result| {
                GpuError::Vulkan {
                    what: "the window system's surface extensions",
                    result,
                }
            })?;
            // SAFETY: ash-window returns pointers to its 'static extension-name constants.
            Ok(names
                .iter()
                .map(|&p| unsafe { CStr::from_ptr(p) })
                .collect())
        }
    }
}

pub struct Surface {
    ctx: Arc<Context>,
    pub loader: khr::surface::Instance,
    pub raw: vk::SurfaceKHR,
    pub headless: bool,
}

impl Surface {
    pub fn new(ctx: &Arc<Context>, target: SurfaceTarget) -> GpuResult<Surface> {
        let loader = khr::surface::Instance::new(&ctx.entry, &ctx.instance);
        let (raw, headless) = match target {
            // SAFETY: the handles come from a live winit window that outlives the surface (the
            // viewer drops the surface before the window).
            SurfaceTarget::Window { display, window } => unsafe {
                let raw =
                    ash_window::create_surface(&ctx.entry, &ctx.instance, display, window, None)
                        .map_err(|result| GpuError::Vulkan {
                            what: "vkCreate*SurfaceKHR",
                            result,
                        })?;
                (raw, false)
            },
            SurfaceTarget::Headless => {
                let headless = ext::headless_surface::Instance::new(&ctx.entry, &ctx.instance);
                // SAFETY: the extension was enabled on the instance (instance_extensions).
                let raw = unsafe {
                    headless
                        .create_headless_surface(&vk::HeadlessSurfaceCreateInfoEXT::default(), None)
                }
                .map_err(|result| GpuError::Vulkan {
                    what: "vkCreateHeadlessSurfaceEXT",
                    result,
                })?;
                (raw, true)
            }
        };
        let surface = Surface {
            ctx: ctx.clone(),
            loader,
            raw,
            headless,
        };
        // SAFETY: plain query on the context's device and queue family.
        let supported = unsafe {
            surface.loader.get_physical_device_surface_support(
                ctx.physical,
                ctx.queue_family,
                surface.raw,
            )
        }
        .unwrap_or(false);
        if !supported {
            return Err(GpuError::Unsupported(format!(
                "{}: its queue cannot present to this surface",
                ctx.report.name
            )));
        }
        Ok(surface)
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: the swapchain made from it is destroyed first (the presenter drops it first).
        unsafe { self.loader.destroy_surface(self.raw, None) };
        let _ = &self.ctx;
    }
}
