//! What a progressive session reads back on request: one frame with no samples copies the state
//! or the picture, and the session waits for it (the steady state reads only counters).

use super::{Progressive, Reads, StateReadback};
use crate::gpu::{GpuError, GpuResult};
use crate::output::aov::AovImages;
use crate::output::saved::state::RenderState;
use crate::render::runtime::Readback;
use crate::session::RenderStats;

impl Progressive {
    /// What `read` copied, as the estimator's state (the frame must be complete).
    pub(super) fn read_state_back(&mut self, read: &StateReadback) -> GpuResult<RenderState> {
        let accumulation = self.runtime.read(&read.accumulation)?;
        let aovs = match &read.aovs {
            None => None,
            Some(keys) => Some(self.read_images(keys)?),
        };
        let adaptive = match &read.adaptive {
            None => None,
            Some(keys) => Some(self.read_images(keys)?),
        };
        Ok(RenderState {
            width: self.settings.width,
            height: self.settings.height,
            accumulation,
            aovs,
            adaptive,
        })
    }

    fn read_images<const N: usize>(
        &mut self,
        keys: &[Readback<f32>; N],
    ) -> GpuResult<[Vec<f32>; N]> {
        let mut images = Vec::with_capacity(N);
        for key in keys {
            images.push(self.runtime.read(key)?);
        }
        images
            .try_into()
            .map_err(|_| GpuError::Invalid("state readback".into()))
    }

    /// One frame with no samples that copies `reads` back, waited for: the state so far and
    /// the picture, as asked.
    fn read_now(&mut self, reads: Reads) -> GpuResult<(Option<RenderState>, Option<Vec<u8>>)> {
        self.drain(&mut RenderStats::default(), &mut |_| {})?;
        let submission = self.submit(0, 0, reads)?;
        self.drain(&mut RenderStats::default(), &mut |_| {})?;
        let state = match submission.state {
            None => None,
            Some(read) => Some(self.read_state_back(&read)?),
        };
        let picture = match submission.picture {
            None => None,
            Some(read) => Some(self.runtime.read(&read)?),
        };
        Ok((state, picture))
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

    /// The image so far tonemapped (Khronos PBR Neutral) and sRGB-encoded on the GPU: 8-bit
    /// RGBA, alpha 255, rows top to bottom (what a PNG holds).
    pub fn read_tonemapped(&mut self) -> GpuResult<Vec<u8>> {
        let reads = Reads {
            picture: true,
            ..Reads::default()
        };
        let (_, picture) = self.read_now(reads)?;
        picture.ok_or_else(|| GpuError::Invalid("picture readback".into()))
    }

    /// The AOVs of the image so far (`settings.aov` must be on), finished by `AovImages`.
    pub fn read_aovs(&mut self) -> GpuResult<AovImages> {
        if !self.settings.aov {
            return Err(GpuError::Invalid(
                "the path tracer was made without AOVs".into(),
            ));
        }
        self.read_state()?
            .aov_images()
            .ok_or_else(|| GpuError::Invalid("AOV readback".into()))
    }

    /// The image so far as `vkrt compare` reads a render: the mean, the variance of each pixel's
    /// mean and the samples each pixel accepted, all from one state read (`settings.aov` must be
    /// on), named `name` in messages.
    pub fn read_estimate(&mut self, name: &str) -> GpuResult<crate::compare::Estimate> {
        if !self.settings.aov {
            return Err(GpuError::Invalid(
                "the path tracer was made without AOVs: no variance to compare with".into(),
            ));
        }
        let state = self.read_state()?;
        let aovs = (state.aov_images()).ok_or_else(|| GpuError::Invalid("AOV readback".into()))?;
        let rgba = state.beauty();
        Ok(crate::compare::Estimate {
            variance: Some(aovs.variance.iter().map(|v| v.map(f64::from)).collect()),
            samples: Some(
                (state.accumulation.chunks_exact(4))
                    .map(|p| f64::from(p[3]))
                    .collect(),
            ),
            ..crate::compare::Estimate::from_rgba(name, state.width, state.height, &rgba)
        })
    }

    /// The estimator's state so far: the accumulation, and the AOVs' state when it traces
    /// them.
    pub fn read_state(&mut self) -> GpuResult<RenderState> {
        let (state, _) = self.read_now(Reads::STATE)?;
        state.ok_or_else(|| GpuError::Invalid("state readback".into()))
    }

    /// The state so far and the picture, read back by one frame (what `vkrt render` saves).
    pub fn read_state_and_picture(&mut self) -> GpuResult<(RenderState, Vec<u8>)> {
        let reads = Reads {
            picture: true,
            ..Reads::STATE
        };
        match self.read_now(reads)? {
            (Some(state), Some(picture)) => Ok((state, picture)),
            _ => Err(GpuError::Invalid("state and picture readback".into())),
        }
    }

    /// The accumulation image as stored: rgb = running mean, a = samples accepted.
    fn read_accumulation(&mut self) -> GpuResult<Vec<f32>> {
        let reads = Reads {
            accumulation: true,
            ..Reads::default()
        };
        let (state, _) = self.read_now(reads)?;
        state
            .map(|s| s.accumulation)
            .ok_or_else(|| GpuError::Invalid("accumulation readback".into()))
    }
}
