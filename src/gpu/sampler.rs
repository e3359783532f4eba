//! Sampler objects. Textures in the bindless array are combined image samplers, each pairing an
//! image view with one of these.

use super::context::Context;
use super::error::{GpuResult, VkContext};
use ash::vk;
use std::sync::Arc;

/// What a sampler does, in Vulkan's own terms (render/ maps glTF samplers onto it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerDesc {
    pub mag_filter: vk::Filter,
    pub min_filter: vk::Filter,
    pub mipmap_mode: vk::SamplerMipmapMode,
    /// False clamps sampling to level 0 (glTF min filters without a mipmap part).
    pub use_mips: bool,
    pub address_u: vk::SamplerAddressMode,
    pub address_v: vk::SamplerAddressMode,
}

impl SamplerDesc {
    /// Nearest texels, level 0, clamped at the edges: what passes that read images texel by
    /// texel (`texelFetch`) bind them with.
    pub const NEAREST_CLAMP: SamplerDesc = SamplerDesc {
        mag_filter: vk::Filter::NEAREST,
        min_filter: vk::Filter::NEAREST,
        mipmap_mode: vk::SamplerMipmapMode::NEAREST,
        use_mips: false,
        address_u: vk::SamplerAddressMode::CLAMP_TO_EDGE,
        address_v: vk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
}

pub struct Sampler {
    ctx: Arc<Context>,
    pub raw: vk::Sampler,
}

impl Sampler {
    pub fn new(ctx: &Arc<Context>, desc: &SamplerDesc, name: &str) -> GpuResult<Sampler> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(desc.mag_filter)
            .min_filter(desc.min_filter)
            .mipmap_mode(desc.mipmap_mode)
            .address_mode_u(desc.address_u)
            .address_mode_v(desc.address_v)
            .address_mode_w(vk::SamplerAddressMode::REPEAT)
            .min_lod(0.0)
            .max_lod(if desc.use_mips {
                vk::LOD_CLAMP_NONE
            } else {
                0.0
            });
        // SAFETY: valid device and create info.
        let raw = unsafe { ctx.device.create_sampler(&info, None) }.vk("vkCreateSampler")?;
        ctx.set_name(raw, name);
        Ok(Sampler {
            ctx: ctx.clone(),
            raw,
        })
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no submission using the sampler is in flight.
        unsafe { self.ctx.device.destroy_sampler(self.raw, None) };
    }
}
