//! The swapchain: UNORM images (the viewer encodes sRGB itself, so egui's colours and the
//! headless surface, which offers UNORM only, behave the same), recreated on resize and when
//! presentation reports it out of date or suboptimal.

use super::error::VkContext;
use super::surface::Surface;
use super::{Context, GpuError, GpuResult};
use ash::{khr, vk};
use std::sync::Arc;

/// `--present`: FIFO (vsync, always available) by default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum PresentMode {
    #[default]
    Fifo,
    Mailbox,
    Immediate,
}

impl PresentMode {
    fn vk(self) -> vk::PresentModeKHR {
        match self {
            PresentMode::Fifo => vk::PresentModeKHR::FIFO,
            PresentMode::Mailbox => vk::PresentModeKHR::MAILBOX,
            PresentMode::Immediate => vk::PresentModeKHR::IMMEDIATE,
        }
    }
}

pub struct Swapchain {
    ctx: Arc<Context>,
    pub loader: khr::swapchain::Device,
    pub raw: vk::SwapchainKHR,
    pub images: Vec<vk::Image>,
    pub views: Vec<vk::ImageView>,
    /// Signalled by the frame that renders into image i, waited for by its presentation: one
    /// per image, because a presentation may still hold the semaphore of an earlier frame.
    pub rendered: Vec<vk::Semaphore>,
    /// Signalled by acquiring for frame slot s, waited for by that frame: one per frame slot,
    /// because a slot's semaphore is free again once the slot's previous frame completed.
    acquired: Vec<vk::Semaphore>,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    /// The swapchain images can be copied from (screenshots of what is shown).
    pub readable: bool,
}

/// What acquiring gave.
pub enum Acquired {
    Image { index: u32, suboptimal: bool },
    OutOfDate,
}

impl Swapchain {
    /// A swapchain for `surface` of about `wanted` pixels (the window's size; a headless
    /// surface takes whatever it is given). `old` is retired by the new one.
    pub fn new(
        ctx: &Arc<Context>,
        surface: &Surface,
        wanted: vk::Extent2D,
        mode: PresentMode,
        frame_slots: usize,
        old: Option<&Swapchain>,
    ) -> GpuResult<Swapchain> {
        let physical = ctx.physical;
        // SAFETY: plain queries on a live surface.
        let (caps, formats, modes) = unsafe {
            (
                surface
                    .loader
                    .get_physical_device_surface_capabilities(physical, surface.raw)
                    .vk("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?,
                surface
                    .loader
                    .get_physical_device_surface_formats(physical, surface.raw)
                    .vk("vkGetPhysicalDeviceSurfaceFormatsKHR")?,
                surface
                    .loader
                    .get_physical_device_surface_present_modes(physical, surface.raw)
                    .vk("vkGetPhysicalDeviceSurfacePresentModesKHR")?,
            )
        };
        let format = [vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM]
            .into_iter()
            .find_map(|f| formats.iter().find(|s| s.format == f))
            .copied()
            .ok_or_else(|| {
                GpuError::Unsupported(format!(
                    "the surface offers no 8-bit UNORM format (it offers {:?})",
                    formats.iter().map(|f| f.format).collect::<Vec<_>>()
                ))
            })?;
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: wanted.width.clamp(
                    caps.min_image_extent.width.max(1),
                    caps.max_image_extent.width,
                ),
                height: wanted.height.clamp(
                    caps.min_image_extent.height.max(1),
                    caps.max_image_extent.height,
                ),
            }
        };
        if extent.width == 0 || extent.height == 0 {
            return Err(GpuError::Invalid("a swapchain of zero size".into()));
        }
        let present_mode = if modes.contains(&mode.vk()) {
            mode.vk()
        } else {
            log::warn!("present mode {mode:?} is not offered by the surface: using FIFO");
            vk::PresentModeKHR::FIFO
        };
        let mut count = (caps.min_image_count + 1).max(2);
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let readable = caps
            .supported_usage_flags
            .contains(vk::ImageUsageFlags::TRANSFER_SRC);
        let mut usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_DST;
        if readable {
            usage |= vk::ImageUsageFlags::TRANSFER_SRC;
        }
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface.raw)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(present_mode)
            .clipped(true)
            .old_swapchain(old.map_or(vk::SwapchainKHR::null(), |o| o.raw));
        let loader = khr::swapchain::Device::new(&ctx.instance, &ctx.device);
        // SAFETY: the surface is live; the old swapchain (if any) is retired by this call and
        // destroyed by its owner after the device has finished with it.
        let raw = unsafe { loader.create_swapchain(&info, None) }.vk("vkCreateSwapchainKHR")?;
        let mut swapchain = Swapchain {
            ctx: ctx.clone(),
            loader,
            raw,
            images: Vec::new(),
            views: Vec::new(),
            rendered: Vec::new(),
            acquired: Vec::new(),
            format: format.format,
            extent,
            readable,
        };
        // SAFETY: a live swapchain.
        swapchain.images =
            unsafe { swapchain.loader.get_swapchain_images(raw) }.vk("vkGetSwapchainImagesKHR")?;
        for (i, &image) in swapchain.images.clone().iter().enumerate() {
            ctx.set_name(image, &format!("swapchain image {i}"));
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format.format)
                .subresource_range(super::memory::color_range());
            // SAFETY: the image belongs to the swapchain; the view is destroyed before it.
            let view = unsafe { ctx.device.create_image_view(&view_info, None) }
                .vk("vkCreateImageView")?;
            swapchain.views.push(view);
            // SAFETY: plain object creation.
            let semaphore = unsafe {
                ctx.device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            }
            .vk("vkCreateSemaphore")?;
            ctx.set_name(semaphore, &format!("swapchain image {i} rendered"));
            swapchain.rendered.push(semaphore);
        }
        for slot in 0..frame_slots.max(1) {
            // SAFETY: plain object creation.
            let semaphore = unsafe {
                ctx.device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            }
            .vk("vkCreateSemaphore")?;
            ctx.set_name(semaphore, &format!("frame slot {slot} image acquired"));
            swapchain.acquired.push(semaphore);
        }
        log::info!(
            "swapchain {}x{} {:?} {:?}, {} images",
            extent.width,
            extent.height,
            format.format,
            present_mode,
            swapchain.images.len()
        );
        Ok(swapchain)
    }

    /// The semaphore frame slot `slot` acquires with.
    pub fn acquire_semaphore(&self, slot: usize) -> vk::Semaphore {
        self.acquired[slot % self.acquired.len()]
    }

    pub fn acquire(&self, signal: vk::Semaphore) -> GpuResult<Acquired> {
        // SAFETY: the semaphore is unsignalled: its last wait (the frame slot's previous
        // submission) has completed, which the caller ensures by beginning the frame first.
        match unsafe {
            self.loader
                .acquire_next_image(self.raw, u64::MAX, signal, vk::Fence::null())
        } {
            Ok((index, suboptimal)) => Ok(Acquired::Image { index, suboptimal }),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Acquired::OutOfDate),
            Err(result) => Err(GpuError::Vulkan {
                what: "vkAcquireNextImageKHR",
                result,
            }),
        }
    }

    /// Presents image `index` once `rendered[index]` is signalled; true when the swapchain
    /// should be recreated (out of date or suboptimal).
    pub fn present(&self, index: u32) -> GpuResult<bool> {
        let swapchains = [self.raw];
        let indices = [index];
        let waits = [self.rendered[index as usize]];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        let queue = self
            .ctx
            .queue
            .lock()
            .map_err(|_| GpuError::Invalid("queue lock poisoned".into()))?;
        // SAFETY: the image was acquired and rendered by a submitted frame.
        match unsafe { self.loader.queue_present(*queue, &info) } {
            Ok(suboptimal) => Ok(suboptimal),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(true),
            Err(result) => Err(GpuError::Vulkan {
                what: "vkQueuePresentKHR",
                result,
            }),
        }
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        // SAFETY: the owner waits for the device before dropping a swapchain.
        unsafe {
            for &v in &self.views {
                self.ctx.device.destroy_image_view(v, None);
            }
            for &s in self.rendered.iter().chain(&self.acquired) {
                self.ctx.device.destroy_semaphore(s, None);
            }
            self.loader.destroy_swapchain(self.raw, None);
        }
    }
}
