//! The viewer's false-colour view of the path tracer's noise (post/noise_view.comp): a display
//! pass that reads the accumulation and the AOVs' sum of squared deviations and shows each
//! pixel's relative standard error on a log scale, 0.1% (dark blue) to 100% (red). `colour` is
//! the shader's CPU twin, which the tests check it against.

use crate::gpu::pipeline::ComputePipeline;
use crate::gpu::{Context, GpuResult};
use crate::graph::{ImageDesc, ImageId};
use crate::render::runtime::Frame;
use crate::render::techniques::display::DISPLAY_FORMAT;
use crate::shaders;
use std::sync::Arc;

/// The shader's ramp: display-referred colours at t = 0, 1/4, 1/2, 3/4, 1.
const RAMP: [[f32; 3]; 5] = [
    [0.05, 0.05, 0.35],
    [0.10, 0.45, 0.85],
    [0.20, 0.80, 0.30],
    [0.95, 0.85, 0.10],
    [0.90, 0.10, 0.05],
];

/// What a pixel with fewer than two samples shows.
pub const UNKNOWN: [f32; 3] = [1.0, 0.0, 1.0];

/// The relative standard error of a pixel's mean from its accumulation texel (mean, n) and its
/// sum of squared deviations; None below two samples.
pub fn relative_error(accumulation: [f32; 4], m2: [f32; 3]) -> Option<f64> {
    let n = accumulation[3] as f64;
    if n < 2.0 {
        return None;
    }
    let variance = m2.iter().map(|&v| v as f64).sum::<f64>() / (3.0 * (n - 1.0) * n);
    let mean = (accumulation[..3].iter().map(|&v| v as f64).sum::<f64>() / 3.0).max(1e-6);
    Some(variance.max(0.0).sqrt() / mean)
}

/// The colour the view gives a relative error (None: unknown).
pub fn colour(relative: Option<f64>) -> [f32; 3] {
    let Some(r) = relative else {
        return UNKNOWN;
    };
    let t = ((r.max(1e-6).log10() + 3.0) / 3.0).clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = (t - i as f64) as f32;
    std::array::from_fn(|c| RAMP[i][c] + (RAMP[i + 1][c] - RAMP[i][c]) * f)
}

pub struct NoiseView {
    pipeline: ComputePipeline,
}

impl NoiseView {
    pub fn new(ctx: &Arc<Context>) -> GpuResult<NoiseView> {
        let s = &shaders::POST_NOISE_VIEW_COMP;
        Ok(NoiseView {
            pipeline: ComputePipeline::new(ctx, s.spirv, &s.layout, s.path)?,
        })
    }

    /// The picture of `accumulation` and its `moments` (the AOVs' running sums), a transient.
    pub fn add_pass<'a>(
        &'a self,
        frame: &mut Frame<'_, 'a>,
        accumulation: ImageId,
        moments: ImageId,
        width: u32,
        height: u32,
    ) -> GpuResult<ImageId> {
        let desc = ImageDesc::new_2d(width, height, DISPLAY_FORMAT);
        let picture = frame.graph().graph().transient_image("noise view", desc);
        frame
            .graph()
            .compute("noise view", &self.pipeline)
            .image("accumulation", accumulation)
            .image("moments", moments)
            .image("display", picture)
            .dispatch_2d(width, height)?;
        Ok(picture)
    }
}
