//! What a progressive render is asked to do: the image, the estimator's parameters and how the
//! session batches, queues and checkpoints its submissions. The estimator's parameters become
//! each dispatch's push constants (`params`).

use crate::gpu::frames::DEFAULT_FRAMES_IN_FLIGHT;
use crate::render::gpu_types::PathTraceParams;
use crate::render::{Adaptive, Backend, LightSampler, SamplerKind, Vndf};
use std::time::Duration;

#[derive(Clone, Debug)]
pub struct RenderSettings {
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
    /// Where each path's random numbers come from.
    pub sampler: SamplerKind,
    /// How next-event estimation picks its light.
    pub light_sampler: LightSampler,
    /// Submissions the GPU may have queued while the CPU records the next.
    pub frames_in_flight: usize,
    /// Ray queries in compute or the ray-tracing pipeline; both compute the same estimator.
    pub backend: Backend,
    /// Trace the AOVs beside the beauty (`read_aovs`); the beauty is the same either way.
    pub aov: bool,
    /// Adaptive sampling: pixels stop taking samples once converged (`--noise-threshold`).
    pub adaptive: Option<Adaptive>,
    /// Copy the estimator's state to host memory this often while rendering (a `Checkpoint`,
    /// taken in a frame's readback without waiting for the GPU): what a render whose device is
    /// lost can still save. None: never.
    pub checkpoint_every: Option<Duration>,
    /// Tests only: a different raygen shader for the pipeline backend (a planted bug).
    #[cfg(feature = "test-support")]
    pub raygen_override: Option<&'static crate::shaders::Shader>,
    /// Tests only: a different adaptive fold (a planted biased rule).
    #[cfg(feature = "test-support")]
    pub adaptive_fold_override: Option<&'static crate::shaders::Shader>,
    /// Tests only: waiting for this frame (or a later one) fails as if the device were lost.
    #[cfg(feature = "test-support")]
    pub fail_at_frame: Option<u64>,
}

impl RenderSettings {
    /// The raygen shader a test planted, if any (none outside the test builds).
    pub fn raygen_override(&self) -> Option<&'static crate::shaders::Shader> {
        #[cfg(feature = "test-support")]
        return self.raygen_override;
        #[cfg(not(feature = "test-support"))]
        None
    }

    /// The adaptive fold a test planted, if any (none outside the test builds).
    pub fn adaptive_fold_override(&self) -> Option<&'static crate::shaders::Shader> {
        #[cfg(feature = "test-support")]
        return self.adaptive_fold_override;
        #[cfg(not(feature = "test-support"))]
        None
    }

    /// The push constants of a dispatch of `samples` samples per pixel from `sample_index` on.
    pub fn params(&self, sample_index: u32, samples: u32) -> PathTraceParams {
        PathTraceParams {
            sample_index,
            samples_per_dispatch: samples,
            seed: self.seed,
            max_depth: self.max_depth,
            clamp_radiance: self.clamp.unwrap_or(0.0),
            vndf_variant: self.vndf.shader_value(),
            sampler_kind: self.sampler.shader_value(),
            light_sampler: self.light_sampler.shader_value(),
        }
    }
}

impl Default for RenderSettings {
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
            sampler: SamplerKind::default(),
            light_sampler: LightSampler::default(),
            frames_in_flight: DEFAULT_FRAMES_IN_FLIGHT,
            backend: Backend::Auto,
            aov: false,
            adaptive: None,
            checkpoint_every: None,
            #[cfg(feature = "test-support")]
            raygen_override: None,
            #[cfg(feature = "test-support")]
            adaptive_fold_override: None,
            #[cfg(feature = "test-support")]
            fail_at_frame: None,
        }
    }
}
