//! The progressive path tracer (ray query): one sample per pixel per dispatch folded into a running
//! mean, with dispatches batched into submissions sized by measured time.

use super::gpu_types::{CameraConstants, PathTraceParams, PathTraceStats};
use super::scene_gpu::SceneGpu;
use crate::gpu::commands::{image_barrier, memory_barrier, Access, Recorder};
use crate::gpu::descriptors::DescriptorSet;
use crate::gpu::memory::{Buffer, Image, Location};
use crate::gpu::pipeline::ComputePipeline;
use crate::gpu::{Context, GpuError, GpuResult, RayTracingPath};
use crate::scene::{Camera, Projection};
use crate::shaders;
use ash::vk;
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Clone, Debug)]
pub struct PathTracerSettings {
    pub width: u32,
    pub height: u32,
    /// Bounces: 0 = emitted light only, 1 = direct lighting, ...
    pub max_depth: u32,
    pub seed: u32,
    /// Firefly clamp on each sample's largest component; `None` keeps the estimate unbiased.
    pub clamp: Option<f32>,
    /// Samples each dispatch takes per pixel. Part of the result's arithmetic (the running mean
    /// folds them in together), so it is fixed per render; submissions batch whole dispatches.
    pub samples_per_dispatch: u32,
    /// Wall time a submission should take; GPUs kill submissions that run for seconds.
    pub target_submission: Duration,
    /// Which GGX visible-normal sampler draws specular bounces (both give the same estimator).
    pub vndf: Vndf,
}

/// GGX visible-normal sampling: Heitz 2018 or Dupuy & Benyoub 2023 (spherical caps).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Vndf {
    Heitz,
    #[default]
    SphericalCaps,
}

impl Vndf {
    /// The shader's VNDF_HEITZ / VNDF_CAPS.
    pub fn shader_value(self) -> u32 {
        match self {
            Vndf::Heitz => 0,
            Vndf::SphericalCaps => 1,
        }
    }
}

/// Camera constants for an image of `width` x `height`; the image's aspect wins over glTF's
/// aspectRatio. Ray-cone terms: a perspective pixel subtends 2 tan(yfov/2) / height radians; an
/// orthographic one is 2 ymag / height metres wide and does not spread.
pub fn camera_constants(camera: &Camera, width: u32, height: u32) -> CameraConstants {
    let aspect = width as f32 / height as f32;
    let (projection, half, spread, pixel_width) = match camera.projection {
        Projection::Perspective { yfov, .. } => {
            let t = (yfov * 0.5).tan();
            (0, t, 2.0 * t / height as f32, 0.0)
        }
        Projection::Orthographic { ymag } => (1, ymag, 0.0, 2.0 * ymag / height as f32),
    };
    CameraConstants {
        world_from_camera: camera.transform.to_cols_array_2d(),
        tan_half_fov_y: half,
        aspect,
        width,
        height,
        projection,
        pixel_spread: spread,
        pixel_width,
        camera_pad: 0,
    }
}

impl Default for PathTracerSettings {
    fn default() -> Self {
        Self {
            width: 512,
            height: 512,
            max_depth: 32,
            seed: 0,
            clamp: None,
            samples_per_dispatch: 1,
            target_submission: Duration::from_millis(100),
            vndf: Vndf::default(),
        }
    }
}

#[derive(Clone, Copy, Debug, Default)]
pub struct RenderStats {
    pub samples_per_pixel: u32,
    pub rays: u64,
    pub invalid_samples: u64,
    pub gpu_time: Duration,
    pub submissions: u32,
}

impl RenderStats {
    pub fn rays_per_second(&self) -> f64 {
        self.rays as f64 / self.gpu_time.as_secs_f64().max(1e-9)
    }
}

pub struct PathTracer {
    ctx: Arc<Context>,
    _scene: Arc<SceneGpu>,
    pipeline: ComputePipeline,
    sets: [DescriptorSet; 3],
    accumulation: Image,
    _camera: Buffer,
    stats: Buffer,
    readback: Buffer,
    recorder: Recorder,
    settings: PathTracerSettings,
    samples_done: u32,
    batch: u32,
    totals: RenderStats,
}

impl PathTracer {
    pub fn new(
        ctx: &Arc<Context>,
        scene: Arc<SceneGpu>,
        camera: &Camera,
        settings: PathTracerSettings,
    ) -> GpuResult<PathTracer> {
        if !ctx.caps.supports(RayTracingPath::RayQuery) {
            return Err(GpuError::Unsupported(format!(
                "{} has no ray queries ({}); the path tracer needs VK_KHR_ray_query",
                ctx.report.name,
                ctx.caps.describe()
            )));
        }
        let (w, h) = (settings.width, settings.height);
        if w == 0 || h == 0 || settings.samples_per_dispatch == 0 {
            return Err(GpuError::Invalid(format!(
                "render size {w}x{h} with {} samples per dispatch",
                settings.samples_per_dispatch
            )));
        }
        let shader = &shaders::PATHTRACE_TRACE_COMP;
        let pipeline =
            ComputePipeline::new(ctx, shader.spirv, &shader.layout, "pathtrace/trace.comp")?;

        let accumulation = Image::new_2d(
            ctx,
            w,
            h,
            vk::Format::R32G32B32A32_SFLOAT,
            vk::ImageUsageFlags::STORAGE
                | vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::TRANSFER_DST,
            "accumulation",
        )?;
        let constants = camera_constants(camera, w, h);
        let mut camera_buffer = Buffer::new(
            ctx,
            std::mem::size_of::<CameraConstants>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            Location::Upload,
            "camera constants",
        )?;
        camera_buffer.write(0, &[constants])?;
        let stats = Buffer::new(
            ctx,
            std::mem::size_of::<PathTraceStats>() as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            Location::Readback,
            "path-trace stats",
        )?;
        let readback = Buffer::new(
            ctx,
            w as u64 * h as u64 * 16,
            vk::BufferUsageFlags::TRANSFER_DST,
            Location::Readback,
            "accumulation readback",
        )?;

        let layout = &pipeline.layout;
        let frame = DescriptorSet::new(ctx, layout, 0, "path-trace frame set")?;
        frame.write_buffer(0, &scene.frame)?;
        frame.write_acceleration_structure(1, &scene.tlas)?;
        frame.write_buffer(2, &scene.vertices)?;
        frame.write_buffer(3, &scene.indices)?;
        frame.write_buffer(4, &scene.geometries)?;
        frame.write_buffer(5, &scene.materials)?;
        frame.write_buffer(6, &scene.lights)?;
        frame.write_sampled_images(
            7,
            0,
            &[(scene.environment_map.view, scene.environment_sampler.raw)],
        )?;
        frame.write_buffer(8, &scene.environment_distribution)?;
        frame.write_sampled_images(9, 0, &scene.textures.descriptors)?;
        let view = DescriptorSet::new(ctx, layout, 1, "path-trace view set")?;
        view.write_buffer(0, &camera_buffer)?;
        view.write_storage_image(1, &accumulation)?;
        let pass = DescriptorSet::new(ctx, layout, 2, "path-trace pass set")?;
        pass.write_buffer(0, &stats)?;

        let recorder = Recorder::new(ctx, "path-trace commands")?;
        let mut pt = PathTracer {
            ctx: ctx.clone(),
            _scene: scene,
            pipeline,
            sets: [frame, view, pass],
            accumulation,
            _camera: camera_buffer,
            stats,
            readback,
            recorder,
            settings,
            samples_done: 0,
            batch: 1,
            totals: RenderStats::default(),
        };
        pt.reset()?;
        Ok(pt)
    }

    pub fn settings(&self) -> &PathTracerSettings {
        &self.settings
    }

    pub fn samples_done(&self) -> u32 {
        self.samples_done
    }

    pub fn totals(&self) -> RenderStats {
        self.totals
    }

    /// Clears the accumulation: the next sample is sample 0 again.
    pub fn reset(&mut self) -> GpuResult<()> {
        let ctx = &self.ctx;
        let cmd = self.recorder.begin()?;
        let image = self.accumulation.raw;
        // After any earlier render or readback of this image (a reset mid-session).
        image_barrier(
            ctx,
            cmd,
            image,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::GENERAL,
            Access::COMPUTE_WRITE.and(Access::TRANSFER_WRITE),
            Access::TRANSFER_WRITE,
        );
        let clear = vk::ClearColorValue { float32: [0.0; 4] };
        // SAFETY: the image is in GENERAL layout with TRANSFER_DST usage.
        unsafe {
            ctx.device.cmd_clear_color_image(
                cmd,
                image,
                vk::ImageLayout::GENERAL,
                &clear,
                &[crate::gpu::memory::color_range()],
            )
        };
        self.recorder.submit_and_wait()?;
        self.samples_done = 0;
        self.totals = RenderStats::default();
        Ok(())
    }

    /// Adds `samples` samples per pixel. `progress` is called after each submission with the
    /// samples done so far in this call.
    pub fn render(
        &mut self,
        samples: u32,
        mut progress: impl FnMut(u32),
    ) -> GpuResult<RenderStats> {
        let mut done = 0;
        let mut call = RenderStats::default();
        while done < samples {
            let dispatches = self
                .batch
                .min((samples - done).div_ceil(self.settings.samples_per_dispatch));
            let start = Instant::now();
            let taken = self.submit(dispatches, samples - done)?;
            let elapsed = start.elapsed();
            let s: Vec<PathTraceStats> = self.stats.read(0, 1)?;
            done += taken;
            self.samples_done += taken;
            call.rays += s[0].rays();
            call.invalid_samples += s[0].invalid_samples as u64;
            call.gpu_time += elapsed;
            call.submissions += 1;
            // Grow batches while submissions are short; shrink them if one ran long.
            let target = self.settings.target_submission;
            if elapsed * 2 < target && self.batch < 4096 {
                self.batch *= 2;
            } else if elapsed > target * 2 && self.batch > 1 {
                self.batch /= 2;
            }
            progress(done);
        }
        call.samples_per_pixel = done;
        self.totals.samples_per_pixel += done;
        self.totals.rays += call.rays;
        self.totals.invalid_samples += call.invalid_samples;
        self.totals.gpu_time += call.gpu_time;
        self.totals.submissions += call.submissions;
        if call.invalid_samples > 0 {
            log::warn!("{} NaN/Inf samples were discarded", call.invalid_samples);
        }
        Ok(call)
    }

    /// Records `dispatches` dispatches (at most `limit` samples) into one submission; returns the
    /// samples per pixel it added.
    fn submit(&mut self, dispatches: u32, limit: u32) -> GpuResult<u32> {
        let ctx = &self.ctx;
        let device = &ctx.device;
        let cmd = self.recorder.begin()?;
        let (gx, gy) = self
            .pipeline
            .groups_for(self.settings.width, self.settings.height);
        let sets: Vec<vk::DescriptorSet> = self.sets.iter().map(|s| s.raw).collect();
        // SAFETY: all bound objects live as long as self; barriers order every access below.
        unsafe {
            // The previous submission's atomics on the counters finish before they are zeroed.
            memory_barrier(ctx, cmd, Access::COMPUTE_WRITE, Access::TRANSFER_WRITE);
            device.cmd_fill_buffer(cmd, self.stats.raw, 0, vk::WHOLE_SIZE, 0);
            // Uploads, AS builds and the previous submission's writes are visible to this one.
            // Ray queries read the TLAS through the acceleration-structure access type.
            memory_barrier(
                ctx,
                cmd,
                Access::ANY_WRITE,
                Access::COMPUTE_READ_WRITE.and(Access::COMPUTE_RAY_QUERY),
            );
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.pipeline.raw);
            device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                self.pipeline.layout.raw,
                0,
                &sets,
                &[],
            );
        }
        let mut added = 0;
        for d in 0..dispatches {
            let n = self.settings.samples_per_dispatch.min(limit - added);
            if n == 0 {
                break;
            }
            let params = PathTraceParams {
                sample_index: self.samples_done + added,
                samples_per_dispatch: n,
                seed: self.settings.seed,
                max_depth: self.settings.max_depth,
                clamp_radiance: self.settings.clamp.unwrap_or(0.0),
                vndf_variant: self.settings.vndf.shader_value(),
            };
            // SAFETY: as above.
            unsafe {
                if d > 0 {
                    // Each dispatch reads the running mean the previous one wrote.
                    memory_barrier(ctx, cmd, Access::COMPUTE_WRITE, Access::COMPUTE_READ_WRITE);
                }
                device.cmd_push_constants(
                    cmd,
                    self.pipeline.layout.raw,
                    self.pipeline.layout.push_stages,
                    0,
                    bytemuck::bytes_of(&params),
                );
                device.cmd_dispatch(cmd, gx, gy, 1);
            }
            added += n;
        }
        memory_barrier(ctx, cmd, Access::COMPUTE_WRITE, Access::HOST_READ);
        self.recorder.submit_and_wait()?;
        Ok(added)
    }

    /// The image so far as linear RGBA (alpha 1), rows top to bottom.
    pub fn read_image(&mut self) -> GpuResult<Vec<f32>> {
        let mut rgba = self.read_accumulation()?;
        // Alpha holds the per-pixel sample count; the output is opaque.
        for px in rgba.chunks_exact_mut(4) {
            px[3] = 1.0;
        }
        Ok(rgba)
    }

    /// Per-pixel accepted sample counts (the accumulation's alpha), for tests and diagnostics.
    pub fn read_sample_counts(&mut self) -> GpuResult<Vec<f32>> {
        Ok(self
            .read_accumulation()?
            .chunks_exact(4)
            .map(|p| p[3])
            .collect())
    }

    /// The accumulation image as stored: rgb = running mean, a = samples accepted.
    fn read_accumulation(&mut self) -> GpuResult<Vec<f32>> {
        let ctx = &self.ctx;
        let (w, h) = (self.settings.width, self.settings.height);
        let cmd = self.recorder.begin()?;
        let image = self.accumulation.raw;
        image_barrier(
            ctx,
            cmd,
            image,
            vk::ImageLayout::GENERAL,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            Access::COMPUTE_WRITE.and(Access::TRANSFER_WRITE),
            Access::TRANSFER_READ,
        );
        let region = [vk::BufferImageCopy::default()
            .image_subresource(
                vk::ImageSubresourceLayers::default()
                    .aspect_mask(vk::ImageAspectFlags::COLOR)
                    .mip_level(0)
                    .base_array_layer(0)
                    .layer_count(1),
            )
            .image_extent(vk::Extent3D {
                width: w,
                height: h,
                depth: 1,
            })];
        // SAFETY: the image is in TRANSFER_SRC_OPTIMAL layout; the buffer holds w*h*16 bytes.
        unsafe {
            ctx.device.cmd_copy_image_to_buffer(
                cmd,
                image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.readback.raw,
                &region,
            )
        };
        // Back to GENERAL for the next dispatches (ordered after the copy's reads).
        image_barrier(
            ctx,
            cmd,
            image,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            vk::ImageLayout::GENERAL,
            Access::TRANSFER_READ,
            Access::COMPUTE_READ_WRITE,
        );
        memory_barrier(ctx, cmd, Access::TRANSFER_WRITE, Access::HOST_READ);
        self.recorder.submit_and_wait()?;
        self.readback.read(0, (w * h * 4) as usize)
    }
}

impl Drop for PathTracer {
    fn drop(&mut self) {
        self.ctx.wait_idle();
    }
}
