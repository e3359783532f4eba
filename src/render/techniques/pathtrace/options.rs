//! The path tracer's choices that change how it traces but not what it estimates: the backend
//! (ray queries or the ray-tracing pipeline), the GGX visible-normal sampler and where a path's
//! random numbers come from. Each is also a command-line value (clap's `ValueEnum`).

use crate::gpu::{Context, GpuError, GpuResult, RayTracingPath};

/// How rays are traced. Also the command line's `--backend auto|query|pipeline`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// Ray queries where the device has them, else the ray-tracing pipeline.
    #[default]
    Auto,
    /// `VK_KHR_ray_query` from a compute shader.
    Query,
    /// `VK_KHR_ray_tracing_pipeline`: raygen, miss, closest-hit and any-hit shaders.
    Pipeline,
}

impl Backend {
    /// The backend `Auto` means on `ctx`, or an error if the device lacks the one asked for.
    pub fn resolve(self, ctx: &Context) -> GpuResult<Backend> {
        let query = ctx.caps.supports(RayTracingPath::RayQuery);
        let pipeline = ctx.caps.supports(RayTracingPath::Pipeline) && ctx.rt_pipeline.is_some();
        match self {
            Backend::Auto if query => Ok(Backend::Query),
            Backend::Auto if pipeline => Ok(Backend::Pipeline),
            Backend::Query if query => Ok(Backend::Query),
            Backend::Pipeline if pipeline => Ok(Backend::Pipeline),
            wanted => Err(GpuError::Unsupported(format!(
                "{} cannot trace with {} ({})",
                ctx.report.name,
                match wanted {
                    Backend::Query => "ray queries (VK_KHR_ray_query)",
                    Backend::Pipeline => "the ray-tracing pipeline (VK_KHR_ray_tracing_pipeline)",
                    Backend::Auto => "either ray queries or the ray-tracing pipeline",
                },
                ctx.caps.describe()
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Backend::Auto => "auto",
            Backend::Query => "ray query",
            Backend::Pipeline => "ray-tracing pipeline",
        }
    }
}

/// GGX visible-normal sampling: Heitz 2018 or Dupuy & Benyoub 2023 (spherical caps). Also the
/// command line's `--vndf heitz|caps`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Vndf {
    /// Heitz 2018, "Sampling the GGX Distribution of Visible Normals".
    Heitz,
    /// Dupuy and Benyoub 2023, "Sampling Visible GGX Normals with Spherical Caps".
    #[default]
    #[value(name = "caps")]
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

/// How next-event estimation picks the light it samples. Also the command line's
/// `--light-sampler`; each is unbiased, with its own variance (and random sequence).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum LightSampler {
    /// The light BVH: local lights by their importance at the shading point (distance, power,
    /// orientation; pbrt-v4's `BVHLightSampler`), infinite lights beside it by power.
    #[default]
    Bvh,
    /// One alias table over every light by power, wherever the shading point is.
    Power,
    /// Every light alike.
    Uniform,
}

impl LightSampler {
    /// The shader's LIGHT_SAMPLER_BVH / _POWER / _UNIFORM (lib/lights.glsl).
    pub fn shader_value(self) -> u32 {
        match self {
            LightSampler::Bvh => 0,
            LightSampler::Power => 1,
            LightSampler::Uniform => 2,
        }
    }

    /// As the command line and the EXR's `vkrt.lightSampler` write it.
    pub fn name(self) -> &'static str {
        match self {
            LightSampler::Bvh => "bvh",
            LightSampler::Power => "power",
            LightSampler::Uniform => "uniform",
        }
    }
}

/// Where a path's random numbers come from. Also the command line's `--sampler`; both are
/// counter-based on (pixel, sample index, seed) and give the same estimator (unbiased either way).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum SamplerKind {
    /// Shuffled, Owen-scrambled Sobol points padded in 4D sets (Burley 2020): lower error at
    /// the same sample count.
    #[default]
    Sobol,
    /// One PCG hash stream per sample (white noise): the goldens' sampler.
    Independent,
}

impl SamplerKind {
    /// The shader's SAMPLER_SOBOL / SAMPLER_INDEPENDENT (lib/sampler.glsl).
    pub fn shader_value(self) -> u32 {
        match self {
            SamplerKind::Independent => 0,
            SamplerKind::Sobol => 1,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Sobol => "sobol",
            SamplerKind::Independent => "independent",
        }
    }
}

/// Adaptive sampling (shaders_glsl/lib/adaptive_fold.glsl holds the rule and why it stays
/// unbiased): a pixel takes no more samples once both of its halves' relative standard errors
/// are under `threshold`, each half having at least `min_spp / 2` samples. `vkrt render
/// --noise-threshold T --min-spp N`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive {
    pub threshold: f32,
    pub min_spp: u32,
}

impl Adaptive {
    /// Cycles' default minimum is 0 (automatic); 16 keeps each half's variance estimate from
    /// resting on a handful of samples.
    pub const DEFAULT_MIN_SPP: u32 = 16;

    /// The samples each half must hold before it may converge.
    pub fn min_half(&self) -> u32 {
        self.min_spp.div_ceil(2)
    }
}
