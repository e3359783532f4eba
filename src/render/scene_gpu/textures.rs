//! Material textures on the GPU: one image per (glTF texture, colour space) that materials use,
//! with its full mip chain made on the CPU at load, and a sampler per distinct glTF sampler.
//! Together they fill the bindless `textures[]` array (set 0), in slot order.

use crate::gpu::memory::{upload_image, Image};
use crate::gpu::sampler::{Sampler, SamplerDesc};
use crate::gpu::{Context, GpuError, GpuResult};
use crate::scene::texture::{linear_to_srgb, srgb_to_linear, MAX_IMAGE_DIMENSION};
use crate::scene::{self, Filter, Scene, Wrap};
use ash::vk;
use std::collections::HashMap;
use std::sync::Arc;

/// Source texels of output texel `i` along an axis of `n` texels halved to `half`: two, or three
/// for the last texel of an odd size, so no row or column of the source is dropped.
fn taps(i: usize, n: usize, half: usize) -> Vec<usize> {
    if n == 1 {
        return vec![0];
    }
    let mut t = vec![2 * i, 2 * i + 1];
    if n % 2 == 1 && i + 1 == half {
        t.push(2 * i + 2);
    }
    t
}

/// Mip levels of an RGBA8 image, level 0 first, each half the size of the previous (rounded down,
/// at least 1), by a 2x2 box filter. Colour channels of sRGB images are averaged as linear light
/// (averaging encoded values darkens every minified texture); alpha is always linear.
pub fn mip_chain(width: u32, height: u32, pixels: &[u8], srgb: bool) -> Vec<Vec<u8>> {
    let decode: Vec<f32> = (0..256)
        .map(|v| {
            let c = v as f32 / 255.0;
            if srgb {
                srgb_to_linear(c)
            } else {
                c
            }
        })
        .collect();
    let encode = |c: f32| -> u8 {
        let e = if srgb { linear_to_srgb(c) } else { c };
        (e.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
    };
    let mut levels = vec![pixels.to_vec()];
    let (mut w, mut h) = (width as usize, height as usize);
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let src = levels.last().map(Vec::as_slice).unwrap_or_default();
        let mut dst = vec![0u8; nw * nh * 4];
        for y in 0..nh {
            for x in 0..nw {
                let mut acc = [0.0f32; 4];
                let xs = taps(x, w, nw);
                let ys = taps(y, h, nh);
                for &sy in &ys {
                    for &sx in &xs {
                        let i = 4 * (sy * w + sx);
                        for c in 0..3 {
                            acc[c] += decode[src[i + c] as usize];
                        }
                        acc[3] += src[i + 3] as f32 / 255.0;
                    }
                }
                let scale = 1.0 / (xs.len() * ys.len()) as f32;
                let o = 4 * (y * nw + x);
                for c in 0..3 {
                    dst[o + c] = encode(acc[c] * scale);
                }
                dst[o + 3] = ((acc[3] * scale).clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
            }
        }
        levels.push(dst);
        (w, h) = (nw, nh);
    }
    levels
}

fn filter(f: Filter) -> vk::Filter {
    match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    }
}

fn address(w: Wrap) -> vk::SamplerAddressMode {
    match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    }
}

pub fn sampler_desc(s: &scene::Sampler) -> SamplerDesc {
    SamplerDesc {
        mag_filter: filter(s.mag_filter),
        min_filter: filter(s.min_filter),
        mipmap_mode: match s.mipmap_filter {
            Some(Filter::Nearest) => vk::SamplerMipmapMode::NEAREST,
            _ => vk::SamplerMipmapMode::LINEAR,
        },
        use_mips: s.mipmap_filter.is_some(),
        address_u: address(s.wrap_s),
        address_v: address(s.wrap_t),
    }
}

/// Texture `texture` and its image, checked: both exist, the image is no larger than
/// [`MAX_IMAGE_DIMENSION`] a side nor than `max_side`, the device's limit (glTF import refuses
/// larger ones; this catches scenes made otherwise, and devices with smaller limits, before
/// Vulkan sees an extent it does not support) and its pixels fill it.
fn texture_image(
    scene: &Scene,
    texture: u32,
    max_side: u32,
) -> GpuResult<(&scene::Texture, &scene::Image)> {
    let invalid =
        |m: String| GpuError::Invalid(format!("scene '{}': texture {texture}: {m}", scene.name));
    let tex = scene
        .textures
        .get(texture as usize)
        .ok_or_else(|| invalid("does not exist".into()))?;
    let img = scene
        .images
        .get(tex.image as usize)
        .ok_or_else(|| invalid(format!("image {} does not exist", tex.image)))?;
    let max = MAX_IMAGE_DIMENSION.min(max_side);
    if img.width == 0 || img.height == 0 || img.width > max || img.height > max {
        return Err(invalid(format!(
            "image {} ('{}') is {}x{}; textures are 1x1 to {max}x{max}{}",
            tex.image,
            img.name,
            img.width,
            img.height,
            if max < MAX_IMAGE_DIMENSION {
                " on this device (maxImageDimension2D)"
            } else {
                ""
            }
        )));
    }
    if img.pixels.len() as u64 != 4 * u64::from(img.width) * u64::from(img.height) {
        return Err(invalid(format!(
            "image {} ('{}') has {} bytes of pixels, not {}x{} RGBA8",
            tex.image,
            img.name,
            img.pixels.len(),
            img.width,
            img.height
        )));
    }
    Ok((tex, img))
}

pub struct TextureSet {
    _images: Vec<Image>,
    _samplers: Vec<Sampler>,
    /// The bindless array's contents, slot by slot.
    pub descriptors: Vec<(vk::ImageView, vk::Sampler)>,
    slots: HashMap<(u32, bool), u32>,
    pub bytes: u64,
}

impl TextureSet {
    /// Uploads every texture some material uses, in the colour space of the slot that uses it.
    pub fn upload(ctx: &Arc<Context>, scene: &Scene) -> GpuResult<TextureSet> {
        let mut wanted: Vec<(u32, bool)> = Vec::new();
        for m in &scene.materials {
            for (r, srgb) in m.texture_uses() {
                if !wanted.contains(&(r.texture, srgb)) {
                    wanted.push((r.texture, srgb));
                }
            }
        }
        let mut sampler_index: HashMap<SamplerDesc, usize> = HashMap::new();
        let mut samplers = Vec::new();
        let mut images = Vec::with_capacity(wanted.len());
        let mut descriptors = Vec::with_capacity(wanted.len());
        let mut slots = HashMap::new();
        let mut views: HashMap<(u32, bool), vk::ImageView> = HashMap::new();
        let mut bytes = 0u64;
        for (slot, &(texture, srgb)) in wanted.iter().enumerate() {
            let (tex, img) = texture_image(scene, texture, ctx.limits.max_image_dimension_2d)?;
            // One GPU image per (image, colour space), however many textures name it.
            let view = match views.get(&(tex.image, srgb)) {
                Some(&view) => view,
                None => {
                    let levels = mip_chain(img.width, img.height, &img.pixels, srgb);
                    let format = if srgb {
                        vk::Format::R8G8B8A8_SRGB
                    } else {
                        vk::Format::R8G8B8A8_UNORM
                    };
                    let name = format!(
                        "texture {texture} '{}' ({})",
                        img.name,
                        if srgb { "sRGB" } else { "linear" }
                    );
                    let image = Image::with_mips(
                        ctx,
                        img.width,
                        img.height,
                        levels.len() as u32,
                        format,
                        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
                        &name,
                    )?;
                    let refs: Vec<&[u8]> = levels.iter().map(Vec::as_slice).collect();
                    bytes += refs.iter().map(|l| l.len() as u64).sum::<u64>();
                    upload_image(
                        ctx,
                        &image,
                        &refs,
                        // Uploaded once, before any frame: the widest wait costs nothing.
                        vk::PipelineStageFlags2::ALL_COMMANDS,
                    )?;
                    let view = image.view;
                    views.insert((tex.image, srgb), view);
                    images.push(image);
                    view
                }
            };
            let sampler = scene.samplers.get(tex.sampler as usize).ok_or_else(|| {
                GpuError::Invalid(format!(
                    "scene '{}': texture {texture} uses sampler {}, which does not exist",
                    scene.name, tex.sampler
                ))
            })?;
            let desc = sampler_desc(sampler);
            let s = match sampler_index.get(&desc) {
                Some(&i) => i,
                None => {
                    let i = samplers.len();
                    samplers.push(Sampler::new(ctx, &desc, &format!("sampler {i}"))?);
                    sampler_index.insert(desc, i);
                    i
                }
            };
            descriptors.push((view, samplers[s].raw));
            slots.insert((texture, srgb), slot as u32);
        }
        Ok(TextureSet {
            _images: images,
            _samplers: samplers,
            descriptors,
            slots,
            bytes,
        })
    }

    /// The bindless index of `texture` decoded as sRGB or linear, if some material uses it so.
    pub fn slot(&self, texture: u32, srgb: bool) -> Option<u32> {
        self.slots.get(&(texture, srgb)).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mip_chain_halves_down_to_one_texel() {
        let (w, h) = (5u32, 3u32);
        let px: Vec<u8> = (0..w * h * 4).map(|i| (i * 7 % 256) as u8).collect();
        let levels = mip_chain(w, h, &px, false);
        let sizes: Vec<usize> = levels.iter().map(Vec::len).collect();
        assert_eq!(sizes, vec![5 * 3 * 4, 2 * 4, 4]);
    }

    #[test]
    fn odd_sizes_keep_their_last_column() {
        // 3x1: a white last column must reach level 1 (a third of it), not vanish.
        let px = [0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255, 255];
        let levels = mip_chain(3, 1, &px, false);
        assert_eq!(levels[1][0], 85);
    }

    #[test]
    fn srgb_mips_average_light_not_code_values() {
        // A black/white checker: linear average 0.5, which sRGB encodes as 188, not 128.
        let px = [
            0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 255,
        ];
        let srgb = mip_chain(2, 2, &px, true);
        assert_eq!(&srgb[1][..3], &[188, 188, 188]);
        assert_eq!(srgb[1][3], 255);
        let linear = mip_chain(2, 2, &px, false);
        assert_eq!(&linear[1][..3], &[128, 128, 128]);
    }
}
