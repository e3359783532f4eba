//! Puts a frame on the screen: `Presenter::frame` owns it from begin to present. It begins a
//! frame of the runtime, lets the view's chain (render/compose.rs) add its passes, imports the
//! acquired swapchain image into the same graph, and adds three passes after the chain's picture:
//!
//! ```text
//! (chain)      ... -> display | noise view        8-bit sRGB picture
//! show picture       clear the swapchain image, blit the picture into the panels' free rect
//! egui               the UI drawn over it (egui-ash-renderer, dynamic rendering)
//! [screenshot]       the swapchain image and the chain's linear images copied to host buffers
//!                    (only when asked)
//! ```
//!
//! The frame waits for the acquire semaphore, signals the image's `rendered` semaphore and is
//! presented. Nothing is read back in the steady state: the picture never leaves the GPU.

use crate::gpu::commands::CommandPool;
use crate::gpu::frames::DEFAULT_FRAMES_IN_FLIGHT;
use crate::gpu::surface::Surface;
use crate::gpu::swapchain::{Acquired, PresentMode, Swapchain};
use crate::gpu::{Context, GpuError, GpuResult};
use crate::graph::{Access, FinalState, ImageDesc, ImageId, PassKind, ResourceState, Sync};
use crate::render::runtime::{Frame, FrameRuntime, HostKey, Readback};
use ash::vk;
use egui_ash_renderer::allocator::VkMemAllocator;
use egui_ash_renderer::{DynamicRendering, Options, RenderMode, Renderer};
use std::sync::Arc;

/// The host buffer a screenshot is copied into.
const SCREENSHOT: HostKey<u8> = HostKey::new("screenshot");
/// Behind the picture, where the panels leave space.
const BACKGROUND: [f32; 4] = [0.02, 0.02, 0.02, 1.0];

/// What a frame's chain gives the presenter.
pub struct Shown {
    /// The picture (8-bit sRGB).
    pub picture: ImageId,
    /// Float images a screenshot frame also copies to the host, after the UI.
    pub also_read: Vec<(HostKey<f32>, ImageId)>,
}

/// What `Presenter::frame` did.
pub struct Presented<T> {
    /// Whether a picture reached the screen.
    pub shown: bool,
    /// The copies of `Shown::also_read`, in its order, on a screenshot frame.
    pub also_read: Vec<Readback<f32>>,
    /// What the chain returned, or its error.
    pub chain: anyhow::Result<T>,
    /// Wall time of the presentation passes, the submission and the present.
    pub present_ms: f64,
}

/// What the UI adds over the picture this frame.
pub struct Overlay<'a> {
    /// Where the picture goes: x, y, width, height in pixels (the part the panels leave).
    pub target: [u32; 4],
    pub primitives: &'a [egui::ClippedPrimitive],
    pub pixels_per_point: f32,
    /// Copy what is shown for `read_screenshot`.
    pub screenshot: bool,
}

pub struct Presenter {
    ctx: Arc<Context>,
    // Dropped in this order: the egui renderer and the swapchain before the surface.
    egui: Renderer<VkMemAllocator>,
    swapchain: Swapchain,
    surface: Surface,
    upload_pool: CommandPool,
    /// The extent of the last screenshot taken, and its copy.
    screenshot: Option<(vk::Extent2D, Readback<u8>)>,
    present_mode: PresentMode,
    needs_recreate: bool,
}

impl Presenter {
    pub fn new(
        ctx: &Arc<Context>,
        surface: Surface,
        size: vk::Extent2D,
        present_mode: PresentMode,
    ) -> GpuResult<Presenter> {
        let swapchain = Swapchain::new(
            ctx,
            &surface,
            size,
            present_mode,
            DEFAULT_FRAMES_IN_FLIGHT,
            None,
        )?;
        let egui = Renderer::with_vk_mem_allocator(
            ctx.shared_allocator(),
            ctx.device.clone(),
            RenderMode::DynamicRendering(DynamicRendering {
                color_attachment_format: swapchain.format,
                depth_attachment_format: None,
                stencil_attachment_format: None,
            }),
            Options {
                in_flight_frames: DEFAULT_FRAMES_IN_FLIGHT,
                enable_depth_test: false,
                enable_depth_write: false,
                // UNORM target: egui's shader writes its sRGB-encoded colours as they are.
                srgb_framebuffer: false,
            },
        )
        .map_err(|e| GpuError::Invalid(format!("egui renderer: {e}")))?;
        let upload_pool = CommandPool::new(
            ctx,
            vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER,
            "egui uploads",
        )?;
        Ok(Presenter {
            ctx: ctx.clone(),
            egui,
            swapchain,
            surface,
            upload_pool,
            screenshot: None,
            present_mode,
            needs_recreate: false,
        })
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.swapchain.extent
    }

    pub fn headless(&self) -> bool {
        self.surface.headless
    }

    /// Recreates the swapchain at `size` (the window's new size). The caller has waited for
    /// every frame in flight; this waits for the presentation engine too.
    pub fn resize(&mut self, size: vk::Extent2D) -> GpuResult<()> {
        self.ctx.wait_idle();
        let new = Swapchain::new(
            &self.ctx,
            &self.surface,
            size,
            self.present_mode,
            DEFAULT_FRAMES_IN_FLIGHT,
            Some(&self.swapchain),
        )?;
        // The old one is retired by the new one and idle: dropping it destroys it.
        self.swapchain = new;
        self.needs_recreate = false;
        Ok(())
    }

    /// Whether the last present asked for a new swapchain (out of date or suboptimal).
    pub fn needs_recreate(&self) -> bool {
        self.needs_recreate
    }

    /// Applies egui's texture changes. Uploads wait for the queue to go idle (egui-ash-renderer
    /// does that), which only happens when the font atlas changes; the caller waits for the
    /// frames in flight before textures are freed (`frees_textures`).
    pub fn update_textures(&mut self, delta: &egui::TexturesDelta) -> GpuResult<()> {
        if !delta.set.is_empty() {
            let queue = *self
                .ctx
                .queue
                .lock()
                .map_err(|_| GpuError::Invalid("queue lock poisoned".into()))?;
            for (id, images) in &delta.set {
                for image in images {
                    self.egui
                        .set_texture(queue, self.upload_pool.raw, *id, image)
                        .map_err(|e| GpuError::Invalid(format!("egui texture: {e}")))?;
                }
            }
        }
        for id in &delta.free {
            self.egui
                .free_texture(*id)
                .map_err(|e| GpuError::Invalid(format!("egui texture: {e}")))?;
        }
        Ok(())
    }

    /// One frame, from begin to present: begins a frame of `runtime`, lets `chain` add the
    /// technique's passes (its picture, and what a screenshot also copies), adds the
    /// presentation passes, submits and presents. A chain's error still presents the frame
    /// (without a picture) and comes back in `Presented::chain`. `shown` is false when nothing
    /// could be presented (the swapchain was out of date: the frame is still submitted, and the
    /// caller recreates the swapchain through `resize`).
    pub fn frame<'a, T>(
        &'a mut self,
        runtime: &mut FrameRuntime,
        overlay: Overlay<'a>,
        chain: impl FnOnce(&mut Frame<'_, 'a>) -> anyhow::Result<(Shown, T)>,
    ) -> GpuResult<Presented<T>> {
        let mut frame = runtime.begin()?;
        let (picture, also_read, chain) = match chain(&mut frame) {
            Ok((shown, value)) => (Some(shown.picture), shown.also_read, Ok(value)),
            Err(e) => (None, Vec::new(), Err(e)),
        };
        let started = std::time::Instant::now();
        let (shown, also_read) = self.present(frame, picture, overlay, &also_read)?;
        Ok(Presented {
            shown,
            also_read,
            chain,
            present_ms: started.elapsed().as_secs_f64() * 1e3,
        })
    }

    /// Adds the presentation passes to `frame` after the technique's, whose picture is
    /// `picture` (None shows only the background), submits it and presents.
    fn present<'a>(
        &'a mut self,
        mut frame: Frame<'_, 'a>,
        picture: Option<ImageId>,
        overlay: Overlay<'a>,
        also_read: &[(HostKey<f32>, ImageId)],
    ) -> GpuResult<(bool, Vec<Readback<f32>>)> {
        let Presenter {
            egui,
            swapchain,
            screenshot,
            needs_recreate,
            ..
        } = self;
        let acquired = swapchain.acquire_semaphore(frame.slot());
        let index = match swapchain.acquire(acquired) {
            Ok(Acquired::Image { index, suboptimal }) => {
                *needs_recreate |= suboptimal;
                index
            }
            Ok(Acquired::OutOfDate) => {
                frame.submit()?;
                *needs_recreate = true;
                return Ok((false, Vec::new()));
            }
            Err(e) => {
                frame.submit()?;
                return Err(e);
            }
        };
        let declared = declare(
            &mut frame, swapchain, index, egui, picture, &overlay, also_read,
        );
        // Transfers and attachment writes wait for the acquire; the image's semaphore tells
        // the presentation engine the frame is done with it.
        let waits = [(
            acquired,
            vk::PipelineStageFlags::TRANSFER | vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
        )];
        let signals = [swapchain.rendered[index as usize]];
        frame.submit_with(&waits, &signals)?;
        let (copy, also) = declared?;
        if let Some(copy) = copy {
            *screenshot = Some((swapchain.extent, copy));
        }
        *needs_recreate |= swapchain.present(index)?;
        Ok((true, also))
    }

    /// The last screenshot's pixels (RGBA8, what was shown), after its frame's fence.
    pub fn read_screenshot(
        &mut self,
        runtime: &mut FrameRuntime,
    ) -> GpuResult<Option<(u32, u32, Vec<u8>)>> {
        let Some((extent, copy)) = self.screenshot else {
            return Ok(None);
        };
        let mut rgba = runtime.read(&copy)?;
        if self.swapchain.format == vk::Format::B8G8R8A8_UNORM {
            for p in rgba.chunks_exact_mut(4) {
                p.swap(0, 2);
            }
        }
        for p in rgba.chunks_exact_mut(4) {
            p[3] = 255;
        }
        Ok(Some((extent.width, extent.height, rgba)))
    }
}

impl Drop for Presenter {
    fn drop(&mut self) {
        // The egui renderer's buffers and the swapchain may be in use by frames in flight of
        // a runtime that outlives this.
        self.ctx.wait_idle();
    }
}

/// A screenshot frame's copies: the swapchain image's (if it can be copied) and `also_read`'s.
type Copies = (Option<Readback<u8>>, Vec<Readback<f32>>);

/// The presentation passes; returns the screenshot's copy when one was added, and the copies of
/// `also_read`.
fn declare<'a>(
    frame: &mut Frame<'_, 'a>,
    swapchain: &Swapchain,
    index: u32,
    egui: &'a mut Renderer<VkMemAllocator>,
    picture: Option<ImageId>,
    overlay: &Overlay<'a>,
    also_read: &[(HostKey<f32>, ImageId)],
) -> GpuResult<Copies> {
    let extent = swapchain.extent;
    let i = index as usize;
    let target = frame.import_external_image(
        &format!("swapchain image {index}"),
        swapchain.images[i],
        swapchain.views[i],
        ImageDesc::new_2d(extent.width, extent.height, swapchain.format),
        // Earlier contents do not matter; the acquire semaphore's wait releases the image.
        ResourceState::acquired(
            vk::PipelineStageFlags2::ALL_TRANSFER
                | vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        ),
        FinalState {
            layout: vk::ImageLayout::PRESENT_SRC_KHR,
            sync: Sync::NONE,
        },
    );
    let [x, y, w, h] = overlay.target;
    let x0 = x.min(extent.width.saturating_sub(1));
    let y0 = y.min(extent.height.saturating_sub(1));
    let x1 = (x + w).clamp(x0 + 1, extent.width);
    let y1 = (y + h).clamp(y0 + 1, extent.height);
    let g = frame.graph();
    match picture {
        Some(p) => g.blit_into("show picture", p, target, [x0, y0, x1, y1], BACKGROUND),
        None => g.clear_image("show picture", target, BACKGROUND),
    };
    let (primitives, ppp) = (overlay.primitives, overlay.pixels_per_point);
    g.custom(
        "egui",
        PassKind::Graphics,
        &[(target.0, Access::ColorAttachment)],
        move |pc| {
            pc.begin_rendering(&[(target, [0.0; 4])], None, extent)?;
            let drawn = egui
                .cmd_draw(pc.cmd, extent, ppp, primitives)
                .map_err(|e| GpuError::Invalid(format!("egui draw: {e}")));
            pc.end_rendering();
            drawn
        },
    );
    if !overlay.screenshot {
        return Ok((None, Vec::new()));
    }
    // One copy pass after the UI, with the technique's images: by then only transfers read them.
    let readable = swapchain.readable;
    if !readable {
        log::warn!("the surface's images cannot be copied: no screenshot");
    }
    frame.read_back_all("screenshot", |r| {
        let mut also = Vec::with_capacity(also_read.len());
        for &(key, image) in also_read {
            also.push(r.add(key, image)?);
        }
        let shown = match readable {
            true => Some(r.add(SCREENSHOT, target)?),
            false => None,
        };
        Ok((shown, also))
    })
}
