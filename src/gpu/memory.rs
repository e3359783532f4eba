//! Buffers and images on the vk-mem allocator. Each resource holds its context, so it cannot
//! outlive the device; callers wait for the GPU before dropping what it still reads.

use super::context::Context;
use super::error::{GpuError, GpuResult, VkContext};
use ash::vk;
use std::sync::Arc;
use vk_mem::Alloc;

/// Where a buffer lives, which decides how the CPU reaches it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// Device-local; filled by copies.
    Gpu,
    /// Host-visible, written by the CPU sequentially (staging, uniforms).
    Upload,
    /// Host-visible and cached, read back by the CPU.
    Readback,
}

pub struct Buffer {
    ctx: Arc<Context>,
    pub raw: vk::Buffer,
    allocation: vk_mem::Allocation,
    pub size: u64,
    /// Device address, when created with SHADER_DEVICE_ADDRESS usage (else 0).
    pub address: vk::DeviceAddress,
    mapped: *mut u8,
}

// SAFETY: the mapped pointer is only dereferenced through &mut self or for reads the caller
// synchronises with the GPU; vk-mem allocations may be used from any thread.
unsafe impl Send for Buffer {}
unsafe impl Sync for Buffer {}

impl Buffer {
    pub fn new(
        ctx: &Arc<Context>,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: Location,
        name: &str,
    ) -> GpuResult<Buffer> {
        Self::with_alignment(ctx, size, usage, location, 0, name)
    }

    pub fn with_alignment(
        ctx: &Arc<Context>,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: Location,
        alignment: u64,
        name: &str,
    ) -> GpuResult<Buffer> {
        let size = size.max(4);
        let usage = match location {
            Location::Gpu => usage | vk::BufferUsageFlags::TRANSFER_DST,
            _ => usage,
        };
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        let (mem_usage, flags) = match location {
            Location::Gpu => (
                vk_mem::MemoryUsage::AutoPreferDevice,
                vk_mem::AllocationCreateFlags::empty(),
            ),
            Location::Upload => (
                vk_mem::MemoryUsage::AutoPreferHost,
                vk_mem::AllocationCreateFlags::HOST_ACCESS_SEQUENTIAL_WRITE
                    | vk_mem::AllocationCreateFlags::MAPPED,
            ),
            Location::Readback => (
                vk_mem::MemoryUsage::AutoPreferHost,
                vk_mem::AllocationCreateFlags::HOST_ACCESS_RANDOM
                    | vk_mem::AllocationCreateFlags::MAPPED,
            ),
        };
        // Large staging and readback buffers are short-lived: in their own memory they go back
        // to the system when dropped, where VMA would keep the emptied block for reuse.
        let flags = if location != Location::Gpu && size >= DEDICATED_HOST_BYTES {
            flags | vk_mem::AllocationCreateFlags::DEDICATED_MEMORY
        } else {
            flags
        };
        let alloc_info = vk_mem::AllocationCreateInfo {
            usage: mem_usage,
            flags,
            ..Default::default()
        };
        let allocator = ctx.allocator();
        // SAFETY: valid create infos; the allocator outlives the buffer (it holds the context).
        let (raw, allocation) = unsafe {
            if alignment > 0 {
                allocator.create_buffer_with_alignment(&info, &alloc_info, alignment)
            } else {
                allocator.create_buffer(&info, &alloc_info)
            }
        }
        .map_err(|r| {
            allocation_error(
                ctx,
                r,
                "vmaCreateBuffer",
                format!("the buffer {name}"),
                size,
            )
        })?;
        let mapped = allocator.get_allocation_info(&allocation).mapped_data as *mut u8;
        if location != Location::Gpu && mapped.is_null() {
            return Err(GpuError::Invalid(format!(
                "buffer '{name}' is not host-mapped"
            )));
        }
        let address = if usage.contains(vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS) {
            // SAFETY: the buffer was created with device-address usage.
            unsafe {
                ctx.device
                    .get_buffer_device_address(&vk::BufferDeviceAddressInfo::default().buffer(raw))
            }
        } else {
            0
        };
        ctx.set_name(raw, name);
        Ok(Buffer {
            ctx: ctx.clone(),
            raw,
            allocation,
            size,
            address,
            mapped,
        })
    }

    /// Writes `data` at byte `offset` of a host-visible buffer.
    pub fn write<T: bytemuck::Pod>(&mut self, offset: u64, data: &[T]) -> GpuResult<()> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        super::traffic::note_written(bytes.len() as u64);
        if self.mapped.is_null() || offset + bytes.len() as u64 > self.size {
            return Err(GpuError::Invalid(format!(
                "write of {} bytes at {offset} into a {}-byte {} buffer",
                bytes.len(),
                self.size,
                if self.mapped.is_null() {
                    "device-local"
                } else {
                    "mapped"
                }
            )));
        }
        // SAFETY: bounds checked above; the mapping covers the whole buffer.
        unsafe {
            std::ptr::copy_nonoverlapping(
                bytes.as_ptr(),
                self.mapped.add(offset as usize),
                bytes.len(),
            )
        };
        self.ctx
            .allocator()
            .flush_allocation(&self.allocation, offset, bytes.len() as u64)
            .vk("vmaFlushAllocation")?;
        Ok(())
    }

    /// Reads `count` values of T from a host-visible buffer (after the GPU finished writing it).
    pub fn read<T: bytemuck::Pod>(&self, offset: u64, count: usize) -> GpuResult<Vec<T>> {
        let len = count * std::mem::size_of::<T>();
        super::traffic::note_read(len as u64);
        if self.mapped.is_null() || offset + len as u64 > self.size {
            return Err(GpuError::Invalid(format!(
                "read of {len} bytes at {offset} from a {}-byte buffer",
                self.size
            )));
        }
        self.ctx
            .allocator()
            .invalidate_allocation(&self.allocation, offset, len as u64)
            .vk("vmaInvalidateAllocation")?;
        let mut out = vec![T::zeroed(); count];
        // SAFETY: bounds checked; `out` has exactly `len` bytes.
        unsafe {
            std::ptr::copy_nonoverlapping(
                self.mapped.add(offset as usize),
                out.as_mut_ptr() as *mut u8,
                len,
            );
        }
        Ok(out)
    }

    pub fn descriptor(&self) -> vk::DescriptorBufferInfo {
        vk::DescriptorBufferInfo::default()
            .buffer(self.raw)
            .offset(0)
            .range(vk::WHOLE_SIZE)
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU no longer uses the buffer.
        unsafe {
            self.ctx
                .allocator()
                .destroy_buffer(self.raw, &mut self.allocation)
        };
    }
}

/// A 2D image with a view of all its mip levels.
pub struct Image {
    ctx: Arc<Context>,
    pub raw: vk::Image,
    pub view: vk::ImageView,
    allocation: vk_mem::Allocation,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    pub mip_levels: u32,
}

// SAFETY: handles only; vk-mem allocations may be used from any thread.
unsafe impl Send for Image {}
unsafe impl Sync for Image {}

impl Image {
    pub fn new_2d(
        ctx: &Arc<Context>,
        width: u32,
        height: u32,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        name: &str,
    ) -> GpuResult<Image> {
        Self::with_mips(ctx, width, height, 1, format, usage, name)
    }

    pub fn with_mips(
        ctx: &Arc<Context>,
        width: u32,
        height: u32,
        mip_levels: u32,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        name: &str,
    ) -> GpuResult<Image> {
        if width == 0 || height == 0 {
            return Err(GpuError::Invalid(format!(
                "image '{name}' has zero size {width}x{height}"
            )));
        }
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })
            .mip_levels(mip_levels.max(1))
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        let alloc_info = vk_mem::AllocationCreateInfo {
            usage: vk_mem::MemoryUsage::AutoPreferDevice,
            ..Default::default()
        };
        // SAFETY: valid create infos.
        let (raw, mut allocation) = unsafe { ctx.allocator().create_image(&info, &alloc_info) }
            .map_err(|r| {
                // The texels of every level, a little under 4/3 of the first's with mips.
                let level0 = width as u64 * height as u64 * texel_bytes(format);
                let bytes = match mip_levels > 1 {
                    true => level0 * 4 / 3,
                    false => level0,
                };
                allocation_error(
                    ctx,
                    r,
                    "vmaCreateImage",
                    format!("the image {name}, {width}x{height} {format:?}"),
                    bytes,
                )
            })?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(color_range().level_count(mip_levels.max(1)));
        // SAFETY: the image is valid.
        let view = match unsafe { ctx.device.create_image_view(&view_info, None) } {
            Ok(v) => v,
            Err(e) => {
                // SAFETY: the image was never used.
                unsafe { ctx.allocator().destroy_image(raw, &mut allocation) };
                return Err(GpuError::Vulkan {
                    what: "vkCreateImageView",
                    result: e,
                });
            }
        };
        ctx.set_name(raw, name);
        ctx.set_name(view, &format!("{name} view"));
        Ok(Image {
            ctx: ctx.clone(),
            raw,
            view,
            allocation,
            format,
            extent: vk::Extent2D { width, height },
            mip_levels: mip_levels.max(1),
        })
    }
}

pub fn color_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .base_mip_level(0)
        .level_count(1)
        .base_array_layer(0)
        .layer_count(1)
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU no longer uses the image.
        unsafe {
            self.ctx.device.destroy_image_view(self.view, None);
            self.ctx
                .allocator()
                .destroy_image(self.raw, &mut self.allocation);
        }
    }
}

/// An allocation's failure: out of memory (the device's, or `--memory-limit`'s) says what and how
/// much, with the device's memory in use and its budget; anything else stays a Vulkan error.
pub fn allocation_error(
    ctx: &Context,
    result: vk::Result,
    call: &'static str,
    what: String,
    bytes: u64,
) -> GpuError {
    match result {
        vk::Result::ERROR_OUT_OF_DEVICE_MEMORY | vk::Result::ERROR_OUT_OF_HOST_MEMORY => {
            GpuError::OutOfDeviceMemory {
                what,
                bytes,
                report: ctx.memory_report(),
            }
        }
        result => GpuError::Vulkan { what: call, result },
    }
}

/// Bytes a texel of `format` takes (the formats vkrt makes; 4 for any other).
fn texel_bytes(format: vk::Format) -> u64 {
    match format {
        vk::Format::R32G32B32A32_SFLOAT => 16,
        vk::Format::R16G16B16A16_SFLOAT | vk::Format::R32G32_SFLOAT => 8,
        vk::Format::R8_UNORM => 1,
        vk::Format::R16_SFLOAT | vk::Format::R16_UNORM | vk::Format::R8G8_UNORM => 2,
        _ => 4,
    }
}

/// Fills a sampled image's mip levels (tightly packed, level 0 first, each `bytes_per_texel` x
/// width x height) from one staging buffer and leaves it in SHADER_READ_ONLY_OPTIMAL for
/// `dst_stages`.
pub fn upload_image(
    ctx: &Arc<Context>,
    image: &Image,
    levels: &[&[u8]],
    dst_stages: vk::PipelineStageFlags2,
) -> GpuResult<()> {
    upload_image_to(
        ctx,
        image,
        levels,
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        dst_stages,
        vk::AccessFlags2::SHADER_SAMPLED_READ,
    )
}

/// `upload_image` leaving the image in `layout`, made visible to `dst_access` at `dst_stages`
/// (a storage image that shaders go on writing: GENERAL, storage read and write).
pub fn upload_image_to(
    ctx: &Arc<Context>,
    image: &Image,
    levels: &[&[u8]],
    layout: vk::ImageLayout,
    dst_stages: vk::PipelineStageFlags2,
    dst_access: vk::AccessFlags2,
) -> GpuResult<()> {
    let total: usize = levels.iter().map(|l| l.len()).sum();
    let mut staging = Buffer::new(
        ctx,
        total.max(4) as u64,
        vk::BufferUsageFlags::TRANSFER_SRC,
        Location::Upload,
        "texture staging",
    )?;
    let mut regions = Vec::with_capacity(levels.len());
    let mut offset = 0u64;
    for (level, data) in levels.iter().enumerate() {
        staging.write(offset, data)?;
        let w = (image.extent.width >> level).max(1);
        let h = (image.extent.height >> level).max(1);
        regions.push(
            vk::BufferImageCopy::default()
                .buffer_offset(offset)
                .image_subresource(
                    vk::ImageSubresourceLayers::default()
                        .aspect_mask(vk::ImageAspectFlags::COLOR)
                        .mip_level(level as u32)
                        .layer_count(1),
                )
                .image_extent(vk::Extent3D {
                    width: w,
                    height: h,
                    depth: 1,
                }),
        );
        offset += data.len() as u64;
    }
    let range = color_range().level_count(image.mip_levels);
    super::commands::one_shot(ctx, |cmd| {
        let to_dst = [vk::ImageMemoryBarrier2::default()
            .dst_stage_mask(vk::PipelineStageFlags2::COPY)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .image(image.raw)
            .subresource_range(range)];
        let to_read = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(dst_stages)
            .dst_access_mask(dst_access)
            .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .new_layout(layout)
            .image(image.raw)
            .subresource_range(range)];
        // SAFETY: the staging buffer holds every region; barriers cover all levels.
        unsafe {
            ctx.device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&to_dst),
            );
            ctx.device.cmd_copy_buffer_to_image(
                cmd,
                staging.raw,
                image.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &regions,
            );
            ctx.device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&to_read),
            );
        }
    })
}

/// A device-local buffer filled with `data` through a staging copy.
pub fn upload_buffer<T: bytemuck::Pod>(
    ctx: &Arc<Context>,
    data: &[T],
    usage: vk::BufferUsageFlags,
    name: &str,
) -> GpuResult<Buffer> {
    upload_buffer_streamed(ctx, data.len(), usage, name, |emit| emit(data))
}

/// Host-visible buffers this large or larger get memory of their own (see `Buffer::new`).
const DEDICATED_HOST_BYTES: u64 = 16 << 20;

/// The largest staging buffer a streamed upload holds: the upload goes through it a chunk at a
/// time, so its host-visible memory does not grow with the scene.
pub const STAGING_CHUNK: u64 = 64 << 20;

/// A device-local buffer of `count` elements that `fill` writes in order, in pieces of any size,
/// through `emit` into a staging buffer of at most [`STAGING_CHUNK`] bytes, copied to the
/// device each time it is full: neither the caller nor the upload holds the whole buffer in host
/// memory (the vertices of a 16M-triangle scene are 512 MiB). Fewer or more than `count`
/// elements is an error.
pub fn upload_buffer_streamed<T: bytemuck::Pod>(
    ctx: &Arc<Context>,
    count: usize,
    usage: vk::BufferUsageFlags,
    name: &str,
    fill: impl FnOnce(&mut dyn FnMut(&[T]) -> GpuResult<()>) -> GpuResult<()>,
) -> GpuResult<Buffer> {
    upload_buffer_in_chunks(ctx, count, usage, name, STAGING_CHUNK, fill)
}

/// [`upload_buffer_streamed`] through a staging buffer of at most `chunk` bytes (at least 1).
pub fn upload_buffer_in_chunks<T: bytemuck::Pod>(
    ctx: &Arc<Context>,
    count: usize,
    usage: vk::BufferUsageFlags,
    name: &str,
    chunk: u64,
    fill: impl FnOnce(&mut dyn FnMut(&[T]) -> GpuResult<()>) -> GpuResult<()>,
) -> GpuResult<Buffer> {
    let bytes = (count * std::mem::size_of::<T>()) as u64;
    let buffer = Buffer::new(ctx, bytes, usage, Location::Gpu, name)?;
    if bytes == 0 {
        return Ok(buffer);
    }
    let chunk = bytes.min(chunk.max(1));
    let mut staging = Buffer::new(
        ctx,
        chunk,
        vk::BufferUsageFlags::TRANSFER_SRC,
        Location::Upload,
        &format!("{name} staging"),
    )?;
    // Bytes already on the device, and bytes waiting in the staging buffer.
    let (mut copied, mut filled) = (0u64, 0u64);
    let flush = |staging: &Buffer, copied: u64, filled: u64| {
        super::commands::one_shot(ctx, |cmd| {
            let region = [vk::BufferCopy {
                src_offset: 0,
                dst_offset: copied,
                size: filled,
            }];
            // SAFETY: both buffers are valid and large enough; one_shot waits, so the staging
            // buffer may be written again afterwards.
            unsafe {
                ctx.device
                    .cmd_copy_buffer(cmd, staging.raw, buffer.raw, &region)
            };
        })
    };
    fill(&mut |piece: &[T]| {
        let mut rest: &[u8] = bytemuck::cast_slice(piece);
        if copied + filled + rest.len() as u64 > bytes {
            return Err(GpuError::Invalid(format!(
                "{name}: more than the {bytes} bytes asked for"
            )));
        }
        while !rest.is_empty() {
            let n = (rest.len() as u64).min(chunk - filled) as usize;
            staging.write(filled, &rest[..n])?;
            filled += n as u64;
            rest = &rest[n..];
            if filled == chunk {
                flush(&staging, copied, filled)?;
                copied += filled;
                filled = 0;
            }
        }
        Ok(())
    })?;
    if filled > 0 {
        flush(&staging, copied, filled)?;
        copied += filled;
    }
    if copied != bytes {
        return Err(GpuError::Invalid(format!(
            "{name}: {copied} bytes written of {bytes}"
        )));
    }
    Ok(buffer)
}
