//! Puts a rendered picture and the UI on the screen. Each frame (two in flight): the picture
//! (8-bit sRGB, what the renderers' display passes made) is copied into the frame slot's display
//! image, blitted into the acquired swapchain image (scaled while the render size catches up
//! with a resized window), egui is drawn over it with dynamic rendering, and the frame is
//! presented. A screenshot copies the swapchain image after egui, so it is what is shown.

use super::surface::Surface;
use super::swapchain::{Acquired, PresentMode, Swapchain};
use crate::gpu::error::VkContext;
use crate::gpu::frames::{Frames, DEFAULT_FRAMES_IN_FLIGHT};
use crate::gpu::memory::{color_range, Buffer, Image, Location};
use crate::gpu::{Context, GpuError, GpuResult};
use ash::vk;
use egui_ash_renderer::allocator::VkMemAllocator;
use egui_ash_renderer::{DynamicRendering, Options, RenderMode, Renderer};
use std::sync::Arc;

/// A picture to show: 8-bit RGBA, sRGB-encoded, rows top to bottom.
pub struct Picture<'a> {
    pub width: u32,
    pub height: u32,
    pub rgba: &'a [u8],
}

struct Slot {
    acquired: vk::Semaphore,
    staging: Option<Buffer>,
    display: Option<Image>,
}

pub struct Presenter {
    ctx: Arc<Context>,
    // Dropped in this order: the egui renderer and the swapchain before the surface.
    egui: Renderer<VkMemAllocator>,
    swapchain: Swapchain,
    surface: Surface,
    frames: Frames,
    slots: Vec<Slot>,
    upload_pool: vk::CommandPool,
    screenshot: Option<(Buffer, vk::Extent2D, u64)>,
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
        let swapchain = Swapchain::new(ctx, &surface, size, present_mode, None)?;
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
        let frames = Frames::new(ctx, DEFAULT_FRAMES_IN_FLIGHT, "viewer")?;
        let mut slots = Vec::new();
        for i in 0..frames.count() {
            // SAFETY: plain object creation.
            let acquired = unsafe {
                ctx.device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            }
            .vk("vkCreateSemaphore")?;
            ctx.set_name(acquired, &format!("viewer slot {i} image acquired"));
            slots.push(Slot {
                acquired,
                staging: None,
                display: None,
            });
        }
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: plain object creation.
        let upload_pool = unsafe { ctx.device.create_command_pool(&pool_info, None) }
            .vk("vkCreateCommandPool")?;
        Ok(Presenter {
            ctx: ctx.clone(),
            egui,
            swapchain,
            surface,
            frames,
            slots,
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

    /// Recreates the swapchain at `size` (the window's new size) once the device is idle.
    pub fn resize(&mut self, size: vk::Extent2D) -> GpuResult<()> {
        self.frames.wait_all()?;
        self.ctx.wait_idle();
        let new = Swapchain::new(
            &self.ctx,
            &self.surface,
            size,
            self.present_mode,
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
    /// does that), which only happens when the font atlas changes; frees wait for the device.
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
                        .set_texture(queue, self.upload_pool, *id, image)
                        .map_err(|e| GpuError::Invalid(format!("egui texture: {e}")))?;
                }
            }
        }
        if !delta.free.is_empty() {
            self.frames.wait_all()?;
            for id in &delta.free {
                self.egui
                    .free_texture(*id)
                    .map_err(|e| GpuError::Invalid(format!("egui texture: {e}")))?;
            }
        }
        Ok(())
    }

    /// Shows `picture` with egui's `primitives` over it. `screenshot` also copies what is
    /// shown for `read_screenshot`. Returns false when nothing could be presented (the swapchain
    /// was out of date: it is recreated by the caller through `resize`).
    /// `target` is where the picture goes (x, y, width, height in pixels: the part of the
    /// window the panels leave); the rest is cleared and egui draws the panels there.
    pub fn present(
        &mut self,
        picture: &Picture<'_>,
        target: [u32; 4],
        primitives: &[egui::ClippedPrimitive],
        pixels_per_point: f32,
        screenshot: bool,
    ) -> GpuResult<bool> {
        let start = self.frames.begin()?;
        let slot = start.slot;
        let acquired = self.slots[slot].acquired;
        let index = match self.swapchain.acquire(acquired) {
            Ok(Acquired::Image { index, suboptimal }) => {
                self.needs_recreate |= suboptimal;
                index
            }
            Ok(Acquired::OutOfDate) => {
                self.frames.submit()?;
                self.needs_recreate = true;
                return Ok(false);
            }
            Err(e) => {
                self.frames.submit()?;
                return Err(e);
            }
        };
        let recorded = self.record(
            start.cmd,
            slot,
            index,
            picture,
            target,
            primitives,
            pixels_per_point,
            screenshot,
        );
        let waits = [(
            acquired,
            vk::PipelineStageFlags::TRANSFER | vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT,
        )];
        let signals = [self.swapchain.rendered[index as usize]];
        let frame = self.frames.submit_with(&waits, &signals)?;
        recorded?;
        if screenshot {
            if let Some((_, _, f)) = &mut self.screenshot {
                *f = frame;
            }
        }
        self.needs_recreate |= self.swapchain.present(index)?;
        Ok(true)
    }

    #[allow(clippy::too_many_arguments)]
    fn record(
        &mut self,
        cmd: vk::CommandBuffer,
        slot: usize,
        index: u32,
        picture: &Picture<'_>,
        target_rect: [u32; 4],
        primitives: &[egui::ClippedPrimitive],
        pixels_per_point: f32,
        screenshot: bool,
    ) -> GpuResult<()> {
        let (w, h) = (picture.width.max(1), picture.height.max(1));
        let bytes = w as u64 * h as u64 * 4;
        if picture.rgba.len() as u64 != bytes {
            return Err(GpuError::Invalid(format!(
                "a {}x{} picture of {} bytes",
                picture.width,
                picture.height,
                picture.rgba.len()
            )));
        }
        self.ensure_slot(slot, w, h)?;
        let s = &mut self.slots[slot];
        let (Some(staging), Some(display)) = (s.staging.as_mut(), s.display.as_ref()) else {
            unreachable!("ensure_slot made both");
        };
        staging.write(0, picture.rgba)?;
        let device = &self.ctx.device;
        let target = self.swapchain.images[index as usize];
        let extent = self.swapchain.extent;
        // SAFETY: every image and buffer is alive until this slot's fence (the staging buffer
        // and display image are this slot's; the swapchain image was acquired for this frame).
        unsafe {
            barrier(device, cmd, display.raw, UNDEFINED, COPY_DST);
            let region = vk::BufferImageCopy::default()
                .image_subresource(layers())
                .image_extent(vk::Extent3D {
                    width: w,
                    height: h,
                    depth: 1,
                });
            device.cmd_copy_buffer_to_image(
                cmd,
                staging.raw,
                display.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            );
            barrier(device, cmd, display.raw, COPY_DST, BLIT_SRC);
            barrier(device, cmd, target, ACQUIRED, CLEAR_DST);
            let corner = |x: u32, y: u32| vk::Offset3D {
                x: x as i32,
                y: y as i32,
                z: 1,
            };
            let clear = vk::ClearColorValue {
                float32: [0.02, 0.02, 0.02, 1.0],
            };
            device.cmd_clear_color_image(
                cmd,
                target,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &clear,
                &[color_range()],
            );
            // The clear and the blit both write: order them.
            barrier(device, cmd, target, CLEAR_DST, BLIT_DST);
            let x0 = target_rect[0].min(extent.width.saturating_sub(1));
            let y0 = target_rect[1].min(extent.height.saturating_sub(1));
            let x1 = (target_rect[0] + target_rect[2]).clamp(x0 + 1, extent.width);
            let y1 = (target_rect[1] + target_rect[3]).clamp(y0 + 1, extent.height);
            let blit = vk::ImageBlit::default()
                .src_subresource(layers())
                .src_offsets([vk::Offset3D::default(), corner(w, h)])
                .dst_subresource(layers())
                .dst_offsets([
                    vk::Offset3D {
                        x: x0 as i32,
                        y: y0 as i32,
                        z: 0,
                    },
                    corner(x1, y1),
                ]);
            device.cmd_blit_image(
                cmd,
                display.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                target,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[blit],
                vk::Filter::LINEAR,
            );
            barrier(device, cmd, target, BLIT_DST, ATTACHMENT);
            let attachment = [vk::RenderingAttachmentInfo::default()
                .image_view(self.swapchain.views[index as usize])
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::LOAD)
                .store_op(vk::AttachmentStoreOp::STORE)];
            let info = vk::RenderingInfo::default()
                .render_area(vk::Rect2D {
                    offset: vk::Offset2D::default(),
                    extent,
                })
                .layer_count(1)
                .color_attachments(&attachment);
            device.cmd_begin_rendering(cmd, &info);
        }
        let drawn = self
            .egui
            .cmd_draw(cmd, extent, pixels_per_point, primitives)
            .map_err(|e| GpuError::Invalid(format!("egui draw: {e}")));
        // SAFETY: rendering began above on this command buffer.
        unsafe { device.cmd_end_rendering(cmd) };
        drawn?;
        if screenshot && self.swapchain.readable {
            let size = extent.width as u64 * extent.height as u64 * 4;
            let reuse =
                matches!(&self.screenshot, Some((b, e, _)) if b.size >= size && *e == extent);
            if !reuse {
                if let Some(old) = self.screenshot.take() {
                    self.frames.defer(old.0);
                }
                let buffer = Buffer::new(
                    &self.ctx,
                    size,
                    vk::BufferUsageFlags::TRANSFER_DST,
                    Location::Readback,
                    "viewer screenshot",
                )?;
                self.screenshot = Some((buffer, extent, 0));
            }
            let Some((buffer, _, _)) = &self.screenshot else {
                unreachable!("made above")
            };
            // SAFETY: as above; the readback buffer is read only after this frame's fence.
            unsafe {
                barrier(device, cmd, target, ATTACHMENT_WRITTEN, COPY_SRC);
                let region = vk::BufferImageCopy::default()
                    .image_subresource(layers())
                    .image_extent(vk::Extent3D {
                        width: extent.width,
                        height: extent.height,
                        depth: 1,
                    });
                device.cmd_copy_image_to_buffer(
                    cmd,
                    target,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    buffer.raw,
                    &[region],
                );
                barrier(device, cmd, target, COPY_SRC_DONE, PRESENT);
                let host = vk::MemoryBarrier2::default()
                    .src_stage_mask(vk::PipelineStageFlags2::COPY)
                    .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                    .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                    .dst_access_mask(vk::AccessFlags2::HOST_READ);
                device.cmd_pipeline_barrier2(
                    cmd,
                    &vk::DependencyInfo::default().memory_barriers(&[host]),
                );
            }
        } else {
            if screenshot {
                log::warn!("the surface's images cannot be copied: no screenshot");
            }
            // SAFETY: as above.
            unsafe { barrier(device, cmd, target, ATTACHMENT_WRITTEN, PRESENT) };
        }
        Ok(())
    }

    fn ensure_slot(&mut self, slot: usize, w: u32, h: u32) -> GpuResult<()> {
        let s = &mut self.slots[slot];
        let fits = s
            .display
            .as_ref()
            .is_some_and(|d| d.extent.width == w && d.extent.height == h);
        if fits {
            return Ok(());
        }
        // This slot's previous frame is complete (begin waited for it): nothing uses them.
        s.display = Some(Image::new_2d(
            &self.ctx,
            w,
            h,
            vk::Format::R8G8B8A8_UNORM,
            // SAMPLED only because every Image gets a view, which needs a view-able usage.
            vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::SAMPLED,
            &format!("viewer display {slot}"),
        )?);
        s.staging = Some(Buffer::new(
            &self.ctx,
            w as u64 * h as u64 * 4,
            vk::BufferUsageFlags::TRANSFER_SRC,
            Location::Upload,
            &format!("viewer picture staging {slot}"),
        )?);
        Ok(())
    }

    /// The last screenshot's pixels (RGBA8, what was shown) once its frame is done.
    pub fn read_screenshot(&mut self) -> GpuResult<Option<(u32, u32, Vec<u8>)>> {
        let Some((_, extent, frame)) = &self.screenshot else {
            return Ok(None);
        };
        let (extent, frame) = (*extent, *frame);
        self.frames.wait(frame)?;
        let Some((buffer, _, _)) = &self.screenshot else {
            return Ok(None);
        };
        let mut rgba: Vec<u8> = buffer.read(0, (extent.width * extent.height * 4) as usize)?;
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

    /// Waits for every frame (before the renderers or the scene change under them).
    pub fn wait_idle(&mut self) -> GpuResult<()> {
        self.frames.wait_all()
    }
}

impl Drop for Presenter {
    fn drop(&mut self) {
        if let Err(e) = self.frames.wait_all() {
            log::error!("waiting for the viewer's frames: {e}");
        }
        self.ctx.wait_idle();
        // SAFETY: the device is idle; nothing uses the semaphores or the pool.
        unsafe {
            for s in &self.slots {
                self.ctx.device.destroy_semaphore(s.acquired, None);
            }
            self.ctx.device.destroy_command_pool(self.upload_pool, None);
        }
    }
}

fn layers() -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .layer_count(1)
}

/// An image's layout and the stage and access of its last (or next) use, for `barrier`.
type State = (vk::ImageLayout, vk::PipelineStageFlags2, vk::AccessFlags2);

use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};
const UNDEFINED: State = (L::UNDEFINED, S::NONE, A::NONE);
/// A swapchain image just acquired: the acquire semaphore's wait covers these stages.
const ACQUIRED: State = (
    L::UNDEFINED,
    S::from_raw(S::TRANSFER.as_raw() | S::COLOR_ATTACHMENT_OUTPUT.as_raw()),
    A::NONE,
);
const COPY_DST: State = (L::TRANSFER_DST_OPTIMAL, S::COPY, A::TRANSFER_WRITE);
const CLEAR_DST: State = (L::TRANSFER_DST_OPTIMAL, S::CLEAR, A::TRANSFER_WRITE);
const BLIT_DST: State = (L::TRANSFER_DST_OPTIMAL, S::BLIT, A::TRANSFER_WRITE);
const BLIT_SRC: State = (L::TRANSFER_SRC_OPTIMAL, S::BLIT, A::TRANSFER_READ);
const COPY_SRC: State = (L::TRANSFER_SRC_OPTIMAL, S::COPY, A::TRANSFER_READ);
/// After the copy out: a layout change only has to wait for it, not make anything visible.
const COPY_SRC_DONE: State = (L::TRANSFER_SRC_OPTIMAL, S::COPY, A::NONE);
const ATTACHMENT: State = (
    L::COLOR_ATTACHMENT_OPTIMAL,
    S::COLOR_ATTACHMENT_OUTPUT,
    A::from_raw(A::COLOR_ATTACHMENT_READ.as_raw() | A::COLOR_ATTACHMENT_WRITE.as_raw()),
);
const ATTACHMENT_WRITTEN: State = (
    L::COLOR_ATTACHMENT_OPTIMAL,
    S::COLOR_ATTACHMENT_OUTPUT,
    A::COLOR_ATTACHMENT_WRITE,
);
const PRESENT: State = (L::PRESENT_SRC_KHR, S::NONE, A::NONE);

/// # Safety
/// `cmd` is recording and `image` is alive until it completes.
unsafe fn barrier(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    from: State,
    to: State,
) {
    let b = [vk::ImageMemoryBarrier2::default()
        .old_layout(from.0)
        .src_stage_mask(from.1)
        .src_access_mask(from.2)
        .new_layout(to.0)
        .dst_stage_mask(to.1)
        .dst_access_mask(to.2)
        .image(image)
        .subresource_range(color_range())];
    device.cmd_pipeline_barrier2(
        cmd,
        &vk::DependencyInfo::default().image_memory_barriers(&b),
    );
}
