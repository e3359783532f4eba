//! Decoded images, glTF samplers and textures (an image with a sampler). Colour space is not a
//! property of the image: the material slot that uses a texture decides (base colour, emissive and
//! specular colour are sRGB; everything else is linear data).

/// The largest width or height an image file may claim (textures and environment maps). Import
/// knows no device (the scene layer never sees the GPU), so this is the common
/// `maxImageDimension2D` of desktop GPUs and lavapipe, not a queried one; upload checks it again.
/// 16384 x 16384 RGBA8 with its mips is 1.4 GB.
pub const MAX_IMAGE_DIMENSION: u32 = 16384;

/// The largest compression ratio of deflate (a 258-byte match in 2 bits, with the block
/// overhead): no PNG or zip-compressed EXR holds more than this many bytes a byte of file.
pub const DEFLATE_MAX_RATIO: u64 = 1032;

/// Checks the size an image header claims before anything is allocated for it: neither side
/// 0 or above [`MAX_IMAGE_DIMENSION`], and the file at least `min_bytes(width, height)` long (the
/// fewest bytes its format can encode that many pixels in). `what` names the format's header
/// ("PNG header"); the error is the message, for the caller to prefix with the file and object.
pub fn check_claimed_size(
    what: &str,
    width: u64,
    height: u64,
    file_bytes: u64,
    min_bytes: impl FnOnce(u64, u64) -> u64,
) -> Result<(), String> {
    if width == 0 || height == 0 {
        return Err(format!(
            "{what} claims {width}x{height} pixels: the image is empty"
        ));
    }
    let max = u64::from(MAX_IMAGE_DIMENSION);
    if width > max || height > max {
        return Err(format!(
            "{what} claims {width}x{height} pixels, more than the {max}x{max} limit"
        ));
    }
    let needed = min_bytes(width, height);
    if file_bytes < needed {
        return Err(format!(
            "{what} claims {width}x{height} pixels, which {file_bytes} bytes cannot hold (at least {needed} bytes are needed): the file is truncated or its header is corrupt"
        ));
    }
    Ok(())
}

/// An 8-bit RGBA image as decoded from the file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Image {
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// Rows top to bottom, RGBA8.
    pub pixels: Vec<u8>,
}

impl Image {
    pub fn texel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [
            self.pixels[i],
            self.pixels[i + 1],
            self.pixels[i + 2],
            self.pixels[i + 3],
        ]
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Filter {
    Nearest,
    #[default]
    Linear,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// glTF sampler. glTF leaves unset filters to the implementation: we use linear with linear mips.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Sampler {
    pub mag_filter: Filter,
    pub min_filter: Filter,
    /// None: no mip maps are used (glTF's NEAREST / LINEAR min filters).
    pub mipmap_filter: Option<Filter>,
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
}

impl Sampler {
    pub fn gltf_default() -> Sampler {
        Sampler {
            mipmap_filter: Some(Filter::Linear),
            ..Sampler::default()
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub name: String,
    pub image: u32,
    pub sampler: u32,
}

/// sRGB transfer function, decoding.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

pub fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

fn wrap(coord: f32, size: u32, mode: Wrap) -> u32 {
    let n = size as f32;
    let t = match mode {
        Wrap::Repeat => coord.rem_euclid(1.0),
        Wrap::ClampToEdge => coord.clamp(0.0, 1.0),
        Wrap::MirroredRepeat => {
            let m = coord.rem_euclid(2.0);
            if m > 1.0 {
                2.0 - m
            } else {
                m
            }
        }
    };
    ((t * n) as u32).min(size - 1)
}

/// The texel nearest to `uv` through the texture's sampler wrap modes, rgb decoded from sRGB.
pub fn sample_srgb_nearest(scene: &super::Scene, texture: u32, uv: glam::Vec2) -> glam::Vec3 {
    let Some(tex) = scene.textures.get(texture as usize) else {
        return glam::Vec3::ZERO;
    };
    let (Some(img), Some(s)) = (
        scene.images.get(tex.image as usize),
        scene.samplers.get(tex.sampler as usize),
    ) else {
        return glam::Vec3::ZERO;
    };
    if img.width == 0 || img.height == 0 {
        return glam::Vec3::ZERO;
    }
    let t = img.texel(
        wrap(uv.x, img.width, s.wrap_s),
        wrap(uv.y, img.height, s.wrap_t),
    );
    glam::Vec3::new(
        srgb_to_linear(t[0] as f32 / 255.0),
        srgb_to_linear(t[1] as f32 / 255.0),
        srgb_to_linear(t[2] as f32 / 255.0),
    )
}

/// Mean luminance of an sRGB texture over a triangle, from its vertices, edge midpoints and
/// centroid; a colour that is not black counts at least a little, so it stays samplable.
pub fn mean_over_triangle(
    scene: &super::Scene,
    r: &super::TextureRef,
    uv: &[glam::Vec2; 3],
) -> f32 {
    const POINTS: [[f32; 3]; 7] = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.5, 0.5, 0.0],
        [0.0, 0.5, 0.5],
        [0.5, 0.0, 0.5],
        [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
    ];
    let mut sum = 0.0;
    for b in POINTS {
        let p = uv[0] * b[0] + uv[1] * b[1] + uv[2] * b[2];
        let c = sample_srgb_nearest(scene, r.texture, r.transform.apply(p));
        sum += super::lights::luminance(c).max(if c.max_element() > 0.0 { 1e-4 } else { 0.0 });
    }
    sum / POINTS.len() as f32
}
