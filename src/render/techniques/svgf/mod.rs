//! SVGF (Schied et al. 2017, "Spatiotemporal Variance-Guided Filtering"): the real-time denoiser of
//! the viewer's path-traced view, as graph passes after the path tracer's one sample a pixel:
//!
//! ```text
//! trace (pathtrace/trace_aov.*: colour, first-hit albedo, normal, depth, position)
//!   -> svgf temporal   this frame's geometry; demodulated illumination (colour / albedo), its
//!                      luminance moments, the albedo and the colour folded into the
//!                      reprojected history
//!   -> svgf variance   luminance variance of the history's mean (spatial for short histories)
//!   -> svgf a-trous xN variance-guided, edge-aware (depth plane, normal, luminance)
//!   -> svgf remodulate the colour's mean plus the filter's change of the illumination times
//!                      the mean albedo (or a debug view)
//!   (render/compose.rs then shows it through the display pass: tone map, 8-bit sRGB)
//! ```
//!
//! Its G-buffer is the path tracer's own first-hit AOVs rather than the AO pipeline's raster pass:
//! they belong to the very sample being filtered (the raster G-buffer's jitter is one per frame,
//! the path tracer's one per pixel), and the raster G-buffer's fragment shader needs ray queries,
//! which the ray-tracing-pipeline backend's GPUs lack. The AO's code is what is shared: the
//! same-surface test of its temporal stage, its A-Trous kernel and geometric weights
//! (lib/ao_surface.glsl), and the frame runtime's history pairs.
//!
//! With a still camera the history is each pixel's running mean and the variance that stops the
//! filter is the mean's, so the picture converges to the path tracer's accumulation; in motion the
//! history is an exponential average over `max_history` frames. The history is kept unfiltered (the
//! paper feeds the first A-Trous iteration back), so the filter's blur never accumulates into the
//! converged mean.

mod passes;
mod technique;

pub use crate::shaders::blocks::{SvgfAtrousParams, SvgfView};
pub use passes::{SvgfInput, SvgfOutputs};
pub use technique::Svgf;

use crate::shaders;
use ash::vk;

/// The format of every SVGF image but the display: four floats.
pub const FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// What SVGF shows: the denoised image, or a debug view of its state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SvgfOutput {
    #[default]
    Image,
    /// The standard deviation of the illumination's luminance the filter starts from (grey).
    Variance,
    /// The history length over `max_history` (grey; white: a full history).
    History,
    /// The filtered demodulated illumination, before remodulation.
    Illumination,
}

impl SvgfOutput {
    fn shader_value(self) -> u32 {
        match self {
            SvgfOutput::Image => 0,
            SvgfOutput::Variance => 1,
            SvgfOutput::History => 2,
            SvgfOutput::Illumination => 3,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct SvgfSettings {
    pub width: u32,
    pub height: u32,
    /// History length cap while the camera moves: an exponential average over about this many
    /// frames (the paper's alpha 0.2 is 5; longer keeps less noise and more lag).
    pub max_history: f32,
    /// The cap while the camera is still: a running mean of this many samples.
    pub still_max_history: f32,
    /// Luminance edge-stopping width in standard deviations (the paper's sigma_l).
    pub phi_luminance: f32,
    pub atrous_iterations: u32,
    /// The A-Trous radius is full below this history length and shrinks as 1 / length above.
    pub atrous_full_count: f32,
}

impl Default for SvgfSettings {
    fn default() -> Self {
        SvgfSettings {
            width: 0,
            height: 0,
            max_history: 24.0,
            still_max_history: 65536.0,
            phi_luminance: 4.0,
            atrous_iterations: 5,
            atrous_full_count: 64.0,
        }
    }
}

impl SvgfSettings {
    pub fn check(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err(format!(
                "SVGF at {}x{}: the size must not be 0",
                self.width, self.height
            ));
        }
        if !(self.max_history >= 1.0 && self.still_max_history >= self.max_history) {
            return Err(format!(
                "SVGF history caps {} (moving) and {} (still): need 1 <= moving <= still",
                self.max_history, self.still_max_history
            ));
        }
        if !(self.phi_luminance > 0.0 && self.atrous_full_count >= 1.0) {
            return Err(format!(
                "SVGF phi_luminance {} must be > 0 and atrous_full_count {} >= 1",
                self.phi_luminance, self.atrous_full_count
            ));
        }
        if self.atrous_iterations > 8 {
            return Err(format!(
                "SVGF takes at most 8 A-Trous iterations, not {}",
                self.atrous_iterations
            ));
        }
        Ok(())
    }
}

/// The temporal stage's shader (tests plant defects with another).
pub type TemporalShader = &'static shaders::Shader;
