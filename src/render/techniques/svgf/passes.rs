//! SVGF's passes of one frame, each declared once on the frame graph. The geometry and the history
//! (illumination, moments, albedo, colour) are the runtime's history pairs: this frame writes
//! `current` and reads `previous`; whether `previous` holds anything is the runtime's answer
//! (`History::valid`), unless the technique was reset since. The picture is render/compose.rs's
//! display pass.

use super::{Svgf, SvgfAtrousParams, FORMAT};
use crate::gpu::GpuResult;
use crate::graph::{ImageDesc, ImageId};
use crate::render::runtime::Frame;
use crate::render::techniques::pathtrace::DispatchImages;
use ash::vk;

/// What SVGF filters: one frame's samples and their first-hit AOV sums (pathtrace/trace_aov.*).
#[derive(Clone, Copy, Debug)]
pub struct SvgfInput {
    pub samples: ImageId,
    pub albedo_depth: ImageId,
    pub normal_hits: ImageId,
    pub position: ImageId,
}

impl SvgfInput {
    /// The input from a path-traced dispatch; `None` when it traced no AOVs.
    pub fn from_dispatch(d: &DispatchImages) -> Option<SvgfInput> {
        let [albedo_depth, normal_hits, position, _] = d.aov_sums?;
        Some(SvgfInput {
            samples: d.samples,
            albedo_depth,
            normal_hits,
            position,
        })
    }
}

/// The ids of what one SVGF frame made.
#[derive(Clone, Copy, Debug)]
pub struct SvgfOutputs {
    /// The denoised image (or the debug view), linear RGB, alpha 1.
    pub image: ImageId,
}

impl Svgf {
    /// Adds one frame's passes, filtering `input`.
    pub fn add_passes<'a>(
        &'a mut self,
        frame: &mut Frame<'_, 'a>,
        input: SvgfInput,
    ) -> GpuResult<SvgfOutputs> {
        let (w, h) = (self.settings.width, self.settings.height);
        let desc = ImageDesc::new_2d(w, h, FORMAT);
        let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED;
        let geometry = frame.history("svgf geometry", desc, usage)?;
        let position = frame.history("svgf position", desc, usage)?;
        let illumination = frame.history("svgf illumination", desc, usage)?;
        let moments = frame.history("svgf moments", desc, usage)?;
        let albedo = frame.history("svgf albedo", desc, usage)?;
        let colour = frame.history("svgf colour", desc, usage)?;
        // The pairs are made and written together: one answers for all.
        self.begin_frame(geometry.valid);
        let this: &'a Svgf = self;
        let p = &this.pipelines;
        let sampler = this.sampler.raw;
        let camera = frame.uniform(&this.camera)?;
        let view = frame.uniform(&this.view)?;
        let g = frame.graph();
        g.compute("svgf temporal", &p.temporal)
            .uniform("camera", camera)
            .uniform("svgf", view)
            .image("samples", input.samples)
            .image("aov_albedo_depth", input.albedo_depth)
            .image("aov_normal_hits", input.normal_hits)
            .image("aov_position", input.position)
            .sampled("prev_geometry", geometry.previous, sampler)
            .sampled("prev_position", position.previous, sampler)
            .sampled("prev_illumination", illumination.previous, sampler)
            .sampled("prev_moments", moments.previous, sampler)
            .sampled("prev_albedo", albedo.previous, sampler)
            .sampled("prev_colour", colour.previous, sampler)
            .image("geometry", geometry.current)
            .image("position", position.current)
            .image("illumination", illumination.current)
            .image("moments", moments.current)
            .image("albedo", albedo.current)
            .image("colour", colour.current)
            .dispatch_2d(w, h)?;
        let estimate = g.graph().transient_image("svgf variance", desc);
        g.compute("svgf variance", &p.variance)
            .uniform("camera", camera)
            .sampled("illumination", illumination.current, sampler)
            .sampled("moments", moments.current, sampler)
            .sampled("geometry", geometry.current, sampler)
            .image("filtered", estimate)
            .dispatch_2d(w, h)?;
        let mut source = estimate;
        for i in 0..this.settings.atrous_iterations {
            let name = format!("svgf a-trous {i}");
            let target = g.graph().transient_image(&name, desc);
            g.compute(&name, &p.atrous)
                .uniform("camera", camera)
                .uniform("svgf", view)
                .sampled("source", source, sampler)
                .sampled("illumination", illumination.current, sampler)
                .sampled("geometry", geometry.current, sampler)
                .image("filtered", target)
                .push(&SvgfAtrousParams { step: 1 << i })
                .dispatch_2d(w, h)?;
            source = target;
        }
        let image = g.graph().transient_image("svgf image", desc);
        g.compute("svgf remodulate", &p.remodulate)
            .uniform("camera", camera)
            .uniform("svgf", view)
            .sampled("filtered", source, sampler)
            .sampled("estimate", estimate, sampler)
            .sampled("illumination", illumination.current, sampler)
            .sampled("albedo", albedo.current, sampler)
            .sampled("colour", colour.current, sampler)
            .image("image", image)
            .dispatch_2d(w, h)?;
        Ok(SvgfOutputs { image })
    }
}
