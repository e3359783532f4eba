//! The display pass every chain ends with: a linear image to 8-bit sRGB (post/display.comp),
//! tone mapped (radiance: the path tracer, SVGF) or not (values already in [0, 1]: AO and the
//! G-buffer views). One pipeline serves every chain; render/compose.rs declares the pass.
//!
//! The picture is either a transient of the frame (a headless frame that reads nothing of it
//! culls the pass), or kept across frames under a key of its own, so a frame that changes
//! nothing shows the last picture without running the pass.

use crate::gpu::pipeline::ComputePipeline;
use crate::gpu::{Context, GpuResult};
use crate::graph::{ImageDesc, ImageId};
use crate::render::runtime::Frame;
use crate::shaders::{self, blocks::DisplayParams};
use ash::vk;
use std::sync::Arc;

/// The format of every picture: sRGB-encoded values in a UNORM image (the shader encodes).
pub const DISPLAY_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// How linear values become display values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Curve {
    /// Khronos PBR Neutral, then sRGB: for radiance.
    Tonemap,
    /// sRGB only: for values already in [0, 1].
    Srgb,
}

impl Curve {
    /// The shader's CURVE_TONEMAP / CURVE_NONE.
    fn shader_value(self) -> u32 {
        match self {
            Curve::Tonemap => 0,
            Curve::Srgb => 1,
        }
    }
}

/// Where the picture lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keep {
    /// A transient of this frame.
    No,
    /// The runtime's persistent image of this key; `fresh` false means it already shows the
    /// input as it is, and no pass runs (unless the image is new).
    As { key: &'static str, fresh: bool },
}

pub struct Display {
    pipeline: ComputePipeline,
}

impl Display {
    pub fn new(ctx: &Arc<Context>) -> GpuResult<Display> {
        let s = &shaders::POST_DISPLAY_COMP;
        Ok(Display {
            pipeline: ComputePipeline::new(ctx, s.spirv, &s.layout, s.path)?,
        })
    }

    /// The picture of `linear` (a float image), by `curve`, declared as the pass `name`.
    pub fn add_pass<'a>(
        &'a self,
        frame: &mut Frame<'_, 'a>,
        name: &str,
        linear: ImageId,
        curve: Curve,
        keep: Keep,
    ) -> GpuResult<ImageId> {
        let desc = frame
            .graph()
            .declared()
            .resource(linear.0)
            .image_desc()
            .ok_or_else(|| crate::gpu::GpuError::Invalid(format!("{name}: not an image")))?;
        let desc = ImageDesc::new_2d(desc.width, desc.height, DISPLAY_FORMAT);
        let (picture, run) = match keep {
            Keep::No => (frame.graph().graph().transient_image(name, desc), true),
            Keep::As { key, fresh } => {
                let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
                let new = !frame.has_persistent_image(key, desc, usage);
                (frame.persistent_image(key, desc, usage)?, fresh || new)
            }
        };
        if run {
            let params = DisplayParams {
                curve: curve.shader_value(),
                exposure: 1.0,
            };
            frame
                .graph()
                .compute(name, &self.pipeline)
                .image("linear_image", linear)
                .image("display", picture)
                .push(&params)
                .dispatch_2d(desc.width, desc.height)?;
        }
        Ok(picture)
    }
}
