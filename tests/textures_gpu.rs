//! Texture sampling on the GPU, end to end: each case is a glTF file (written here, loaded by
//! vkrt's importer) of one textured quad filling an orthographic view, lit so that every pixel is
//! a closed-form function of the texture at the hit's UV. A CPU reference written from the specs
//! (sRGB EOTF, glTF sampler enums, the Vulkan texel filtering and wrapping rules,
//! KHR_texture_transform's T x R x S, the glTF BRDF) predicts every pixel, and each case has
//! planted defects (in the reference) that the same comparison must reject.
//!
//! The setups, all with no environment (so nothing but the stated light reaches the camera):
//! - "lit": a Lambert quad (KHR_materials_specular specularFactor 0, metallic 0) under a
//!   directional light of intensity pi shining head-on, max depth 1: one delta-light sample,
//!   f cos E = (base / pi) x 1 x pi, so the pixel is the base colour itself;
//! - "emissive": max depth 0, so camera rays see emissiveFactor x texture and nothing else;
//! - "metal-rough": as "lit" but metallic and roughness from the texture and the light 40 degrees
//!   off the normal; the pixel is the glTF BRDF f(wo, wi) cos(theta_i) E, computed in f64 (the
//!   orthographic camera makes wo the normal at every pixel).
//!
//! Pixel footprint: the camera jitters each sample uniformly inside its pixel (lib/camera.glsl),
//! so a pixel's value is a mean of the integrand at points of the pixel. Such a mean lies between
//! the integrand's least and greatest value over the pixel, whatever the sample count: the
//! reference gives each pixel that envelope (sampled on a sub-pixel grid), and a pixel passes when
//! it lies inside it up to a small tolerance (see `SRGB_CODE_TOLERANCE`, `TOLERANCE_*`). Nothing
//! here is statistical: the light sample is deterministic and the only randomness is where in
//! the pixel each sample lands. A planted defect changes the reference only; the comparison and
//! the render stay the same.
//!
//! Level of detail: every texture is magnified (at most half a texel per pixel, asserted per
//! case), so the ray-cone LOD of lib/material.glsl is negative, Vulkan picks the magnification
//! filter and level 0, and the mip chain built by src/render/scene_gpu/textures.rs is never read. The
//! mipmapped min filters some cases declare check exactly that: a LOD that went up would blend in
//! the 2x2 mip level and fail.

use crate::common;
use crate::gltf_writer;

use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::OnceLock;

use glam::{Mat4, Quat, Vec2, Vec3};
use gltf_writer::{
    GltfWriter, CLAMP_TO_EDGE, LINEAR, LINEAR_MIPMAP_LINEAR, MIRRORED_REPEAT, NEAREST, REPEAT,
};
use serde_json::{json, Value};
use vkrt::scene::gltf::{load, LoadOptions};
use vkrt::scene::Environment;

/// Image size (square) and samples per pixel of every render.
const SIZE: u32 = 48;
const SPP: u32 = 16;

/// Sub-pixel grid of the reference envelope: GRID x GRID points over the pixel widened by
/// MARGIN pixels on every side. The margin covers (a) the hit's float error, far below it; (b)
/// the GPU's bilinear weights, which Vulkan lets a device quantise (lavapipe: 8 bits), i.e. a
/// shift of the sample point by at most 1/256 texel, under 0.05 pixel for these texels of at most
/// 12 pixels; and (c) the grid's own gaps: a texel (a parallelogram at least 4 pixels wide, with
/// angles of 45 degrees or more) that reaches into the pixel contains a grid point within about
/// 2.5 grid steps (0.23 pixel) of it.
const GRID: usize = 16;
const MARGIN: f64 = 0.25;

/// The device's sRGB decode, in 8-bit code values: a decoded texel must lie within half a code
/// value of its own code (so that it still names that code and no neighbour). Vulkan does not
/// pin the decode down to the exact EOTF: lavapipe's (measured over all 256 codes with a 16x16
/// emissive texture, nearest) is off by up to 0.34 of a code value, 1.2e-3 absolute at code 215
/// and 2.5% relative at code 7. Reading sRGB as linear is off by tens of code values.
const SRGB_CODE_TOLERANCE: f64 = 0.5;

/// What the envelope does not cover: float arithmetic on the GPU (f32 hit points, BRDF, UNORM
/// conversion and the accumulation, ~1e-6 relative). One 8-bit step of a linear texel is
/// 1/255 = 3.9e-3, so these still tell apart neighbouring code values of a linear texture.
const TOLERANCE_ABS: f64 = 2.0e-5;
const TOLERANCE_REL: f64 = 1.0e-4;

// ---------------------------------------------------------------------------------------------
// CPU reference, from the specs

/// sRGB EOTF (IEC 61966-2-1), code value in [0, 1] to linear.
fn srgb_eotf(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[derive(Clone, Copy, Debug)]
enum Decode {
    Linear,
    Srgb {
        code_offset: f64,
    },
    /// A planted defect: a pure power 2.2 instead of the sRGB curve.
    Gamma22 {
        code_offset: f64,
    },
}

/// An 8-bit RGBA image, rows top to bottom (glTF: UV (0, 0) is the top-left corner).
#[derive(Clone)]
struct Texels {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl Texels {
    /// Texel (i, j) as floats: each channel c / 255, or for sRGB (rgb only; Vulkan decodes per
    /// texel, before filtering) the EOTF of (c + `code_offset`) / 255: the offset brackets the
    /// device's decode (see SRGB_CODE_TOLERANCE).
    fn fetch(&self, i: i64, j: i64, decode: Decode) -> [f64; 4] {
        let k = 4 * (j as usize * self.width as usize + i as usize);
        let mut out = [0.0; 4];
        for (c, o) in out.iter_mut().enumerate() {
            let code = self.rgba[k + c] as f64;
            *o = match decode {
                Decode::Srgb { code_offset } if c < 3 => srgb_eotf((code + code_offset) / 255.0),
                Decode::Gamma22 { code_offset } if c < 3 => {
                    ((code + code_offset).max(0.0) / 255.0).powf(2.2)
                }
                _ => code / 255.0,
            };
        }
        out
    }
}

impl Texels {
    /// Mip level 1 (for a planted defect): 2x2 boxes averaged, in linear light for sRGB, and
    /// rounded back to 8-bit codes.
    fn level1(&self, srgb: bool) -> Texels {
        let (w, h) = (self.width / 2, self.height / 2);
        let mut rgba = Vec::new();
        for j in 0..h as i64 {
            for i in 0..w as i64 {
                let mut sum = [0.0; 4];
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let decode = if srgb {
                        Decode::Srgb { code_offset: 0.0 }
                    } else {
                        Decode::Linear
                    };
                    let t = self.fetch(2 * i + di, 2 * j + dj, decode);
                    for c in 0..4 {
                        sum[c] += t[c] / 4.0;
                    }
                }
                for (c, v) in sum.into_iter().enumerate() {
                    let code = if srgb && c < 3 { srgb_oetf(v) } else { v };
                    rgba.push((code * 255.0).round() as u8);
                }
            }
        }
        Texels {
            width: w,
            height: h,
            rgba,
        }
    }
}

/// The inverse of `srgb_eotf`.
fn srgb_oetf(l: f64) -> f64 {
    if l <= 0.003_130_8 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// A texel index through a glTF wrap mode (Vulkan spec, "Wrapping Operation": the mode applies
/// to integer texel coordinates, each tap of a bilinear footprint on its own).
fn wrap_index(i: i64, size: i64, mode: u32) -> i64 {
    match mode {
        REPEAT => i.rem_euclid(size),
        // (size - 1) - mirror((i mod 2 size) - size), mirror(n) = n >= 0 ? n : -(1 + n).
        MIRRORED_REPEAT => {
            let n = i.rem_euclid(2 * size) - size;
            let mirror = if n >= 0 { n } else { -(1 + n) };
            (size - 1) - mirror
        }
        CLAMP_TO_EDGE => i.clamp(0, size - 1),
        other => panic!("not a glTF wrap mode: {other}"),
    }
}

/// The texture at `uv` with glTF filter `filter` (9728 nearest, 9729 linear) at level 0.
fn lookup(t: &Texels, uv: [f64; 2], filter: u32, wrap: [u32; 2], decode: Decode) -> [f64; 4] {
    let (w, h) = (t.width as i64, t.height as i64);
    let (x, y) = (uv[0] * w as f64, uv[1] * h as f64);
    match filter {
        NEAREST => t.fetch(
            wrap_index(x.floor() as i64, w, wrap[0]),
            wrap_index(y.floor() as i64, h, wrap[1]),
            decode,
        ),
        LINEAR => {
            // Texel centres sit at half-integers: taps floor(x - 1/2) and the next one.
            let (x, y) = (x - 0.5, y - 0.5);
            let (i0, j0) = (x.floor() as i64, y.floor() as i64);
            let (a, b) = (x - x.floor(), y - y.floor());
            let mut out = [0.0; 4];
            for (di, dj, weight) in [
                (0, 0, (1.0 - a) * (1.0 - b)),
                (1, 0, a * (1.0 - b)),
                (0, 1, (1.0 - a) * b),
                (1, 1, a * b),
            ] {
                let texel = t.fetch(
                    wrap_index(i0 + di, w, wrap[0]),
                    wrap_index(j0 + dj, h, wrap[1]),
                    decode,
                );
                for c in 0..4 {
                    out[c] += weight * texel[c];
                }
            }
            out
        }
        other => panic!("not a glTF magnification filter: {other}"),
    }
}

/// KHR_texture_transform. The extension's listing (`translation * rotation * scale`, GLSL
/// column-major) is ambiguous about the rotation's sign; its text is not: the rotation turns UVs
/// counter-clockwise in image space (u right, v down), and its example (offset [0, 1], rotation
/// pi/2, scale 0.5) "utilizes only the lower left quadrant of the source image". Both hold for
///   u' = cos r u + sin r v,   v' = -sin r u + cos r v
/// (u = 1 turns to v = -1, up; the unit square lands on [0, 0.5] x [0.5, 1]).
#[derive(Clone, Copy, Debug)]
struct Transform {
    offset: [f64; 2],
    rotation: f64,
    scale: [f64; 2],
    tex_coord: Option<usize>,
}

impl Transform {
    fn apply(&self, uv: [f64; 2], defect: Defect) -> [f64; 2] {
        let rotation = if defect == Defect::RotationSign {
            -self.rotation
        } else {
            self.rotation
        };
        let (s, c) = rotation.sin_cos();
        let rotate = |p: [f64; 2]| [c * p[0] + s * p[1], -s * p[0] + c * p[1]];
        let scale = |p: [f64; 2]| [self.scale[0] * p[0], self.scale[1] * p[1]];
        let turned = if defect == Defect::ScaleAfterRotation {
            scale(rotate(uv))
        } else {
            rotate(scale(uv))
        };
        let offset = if defect == Defect::NoOffset {
            [0.0, 0.0]
        } else {
            self.offset
        };
        [turned[0] + offset[0], turned[1] + offset[1]]
    }

    fn json(&self) -> Value {
        let mut v =
            json!({ "offset": self.offset, "rotation": self.rotation, "scale": self.scale });
        if let Some(tc) = self.tex_coord {
            v["texCoord"] = json!(tc);
        }
        v
    }
}

/// The glTF metallic-roughness BRDF (glTF 2.0 Appendix B) with KHR_materials_specular's
/// specularFactor 0: the dielectric's Fresnel term is 0, so its BRDF is Lambert alone, and the
/// metal's is the GGX lobe with Schlick Fresnel F0 = base colour, F90 = 1. Returns f cos(theta_i)
/// for unit wo, wi in the frame whose +Z is the normal.
fn metal_rough_f_cos(
    base: [f64; 3],
    metallic: f64,
    roughness: f64,
    wo: [f64; 3],
    wi: [f64; 3],
) -> [f64; 3] {
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let sum = [wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]];
    let len = dot(sum, sum).sqrt();
    let h = [sum[0] / len, sum[1] / len, sum[2] / len];
    let (n_l, n_v, n_h, v_h) = (wi[2], wo[2], h[2], dot(wo, h));
    let a2 = (roughness * roughness).powi(2);
    // Trowbridge-Reitz: alpha^2 / (pi ((n.h)^2 (alpha^2 - 1) + 1)^2).
    let d = a2 / (PI * (n_h * n_h * (a2 - 1.0) + 1.0).powi(2));
    // Height-correlated Smith G2 (Heitz 2014, "Understanding the Masking-Shadowing Function"),
    // written as the visibility V = G2 / (4 n.l n.v) the way the glTF spec's notes write it.
    let vis = 0.5
        / (n_l * (n_v * n_v * (1.0 - a2) + a2).sqrt() + n_v * (n_l * n_l * (1.0 - a2) + a2).sqrt());
    let schlick = (1.0 - v_h.abs()).powi(5);
    let mut out = [0.0; 3];
    for c in 0..3 {
        let metal = (base[c] + (1.0 - base[c]) * schlick) * d * vis;
        let dielectric = base[c] / PI;
        out[c] = ((1.0 - metallic) * dielectric + metallic * metal) * n_l;
    }
    out
}

/// Where the light comes from in the metal-rough setup (unit, towards the light; +Z the normal).
fn light_dir(angle_deg: f64) -> [f64; 3] {
    let a = angle_deg.to_radians();
    [a.sin(), 0.0, a.cos()]
}

// ---------------------------------------------------------------------------------------------
// Cases

/// A UV set as an affine function of the normalised image position (s, t) in [0, 1]^2, s to the
/// right, t down: uv = (m[0] . (s, t, 1), m[1] . (s, t, 1)). The quad's corners carry its values,
/// and an affine map is interpolated exactly by both triangles.
#[derive(Clone, Copy, Debug)]
struct Affine([[f64; 3]; 2]);

impl Affine {
    const IDENTITY: Affine = Affine([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);

    /// uv from `lo` at (s, t) = (0, 0) to `hi` at (1, 1), axis by axis.
    fn span(lo: [f64; 2], hi: [f64; 2]) -> Affine {
        Affine([[hi[0] - lo[0], 0.0, lo[0]], [0.0, hi[1] - lo[1], lo[1]]])
    }

    fn at(&self, s: f64, t: f64) -> [f64; 2] {
        let [a, b] = self.0;
        [a[0] * s + a[1] * t + a[2], b[0] * s + b[1] * t + b[2]]
    }
}

#[derive(Clone, Copy, Debug)]
enum Shading {
    /// Lambert under a head-on directional light of intensity pi: pixel = factor x texture.
    Lit { factor: [f64; 3] },
    /// Max depth 0: pixel = emissiveFactor x texture.
    Emissive { factor: [f64; 3] },
    /// Metallic (B) and roughness (G) from the texture, the light `light_deg` off the normal.
    MetalRough { base: [f64; 3], light_deg: f64 },
}

const LIGHT_INTENSITY: f64 = PI;

/// A defect planted in the reference: the comparison with the real render must reject it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Defect {
    None,
    /// sRGB textures read as if linear.
    NoSrgbDecode,
    /// sRGB textures decoded with a power 2.2.
    Gamma22,
    /// A linear texture decoded as sRGB.
    DecodedAsSrgb,
    /// Metallic from G and roughness from B.
    SwapMetalRough,
    /// This filter instead of the sampler's.
    Filter(u32),
    WrapS(u32),
    WrapT(u32),
    RotationSign,
    /// S x R instead of R x S (matters for a non-uniform scale).
    ScaleAfterRotation,
    NoOffset,
    /// This UV set instead of the one the material names.
    TexCoord(usize),
    /// Mip level 1 instead of level 0 (a level of detail gone wrong).
    MipLevel1,
}

#[derive(Clone)]
struct Case {
    name: &'static str,
    texels: Texels,
    mag: u32,
    min: u32,
    wrap: [u32; 2],
    uv0: Affine,
    uv1: Option<Affine>,
    /// textureInfo.texCoord.
    tex_coord: usize,
    transform: Option<Transform>,
    shading: Shading,
    defects: Vec<Defect>,
}

impl Case {
    fn srgb(&self) -> bool {
        !matches!(self.shading, Shading::MetalRough { .. })
    }

    /// The reference's value of the pixel integrand at image position (s, t), with sRGB texels
    /// read `code_offset` code values away from their own (see SRGB_CODE_TOLERANCE).
    fn value(&self, s: f64, t: f64, defect: Defect, code_offset: f64) -> [f64; 3] {
        let set = match defect {
            Defect::TexCoord(set) => set,
            _ => self
                .transform
                .and_then(|x| x.tex_coord)
                .unwrap_or(self.tex_coord),
        };
        let uv = match set {
            0 => self.uv0.at(s, t),
            1 => self.uv1.expect("the case has TEXCOORD_1").at(s, t),
            other => panic!("no TEXCOORD_{other}"),
        };
        let uv = match &self.transform {
            Some(x) => x.apply(uv, defect),
            None => uv,
        };
        let filter = match defect {
            Defect::Filter(f) => f,
            _ => self.mag,
        };
        let mut wrap = self.wrap;
        match defect {
            Defect::WrapS(m) => wrap[0] = m,
            Defect::WrapT(m) => wrap[1] = m,
            _ => {}
        }
        let decode = match (self.srgb(), defect) {
            (true, Defect::NoSrgbDecode) => Decode::Linear,
            (true, Defect::Gamma22) => Decode::Gamma22 { code_offset },
            (true, _) => Decode::Srgb { code_offset },
            (false, Defect::DecodedAsSrgb) => Decode::Srgb { code_offset: 0.0 },
            (false, _) => Decode::Linear,
        };
        let tex = lookup(&self.texels, uv, filter, wrap, decode);
        match self.shading {
            Shading::Lit { factor } | Shading::Emissive { factor } => {
                [factor[0] * tex[0], factor[1] * tex[1], factor[2] * tex[2]]
            }
            Shading::MetalRough { base, light_deg } => {
                let (rough, metal) = if defect == Defect::SwapMetalRough {
                    (tex[2], tex[1])
                } else {
                    (tex[1], tex[2])
                };
                let f =
                    metal_rough_f_cos(base, metal, rough, [0.0, 0.0, 1.0], light_dir(light_deg));
                f.map(|v| v * LIGHT_INTENSITY)
            }
        }
    }

    /// Least and greatest value of each channel over pixel (px, py), widened by MARGIN, with
    /// sRGB texels SRGB_CODE_TOLERANCE code values down for the least and up for the greatest
    /// (the pixel is a non-negative multiple of a filter with non-negative weights: monotone;
    /// the metal-rough case is not, but it reads a linear texture).
    fn envelope(&self, px: u32, py: u32, defect: Defect) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let n = SIZE as f64;
        for a in 0..=GRID {
            for b in 0..=GRID {
                let step = (1.0 + 2.0 * MARGIN) / GRID as f64;
                let s = (px as f64 - MARGIN + a as f64 * step) / n;
                let t = (py as f64 - MARGIN + b as f64 * step) / n;
                let down = self.value(s, t, defect, -SRGB_CODE_TOLERANCE);
                let up = self.value(s, t, defect, SRGB_CODE_TOLERANCE);
                for c in 0..3 {
                    lo[c] = lo[c].min(down[c]);
                    hi[c] = hi[c].max(up[c]);
                }
            }
        }
        (lo, hi)
    }

    /// Texels per pixel along the worst direction: the Frobenius norm of d(texel)/d(pixel), an
    /// upper bound of its largest singular value.
    fn texels_per_pixel(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for set in [self.uv0, self.uv1.unwrap_or(self.uv0)] {
            let d = |s: f64, t: f64| {
                let uv = set.at(s, t);
                self.transform.map_or(uv, |x| x.apply(uv, Defect::None))
            };
            let o = d(0.0, 0.0);
            let du = d(1.0, 0.0);
            let dv = d(0.0, 1.0);
            let (w, h) = (self.texels.width as f64, self.texels.height as f64);
            let j = [
                (du[0] - o[0]) * w,
                (dv[0] - o[0]) * w,
                (du[1] - o[1]) * h,
                (dv[1] - o[1]) * h,
            ];
            let frobenius = j.iter().map(|x| x * x).sum::<f64>().sqrt();
            worst = worst.max(frobenius / SIZE as f64);
        }
        worst
    }

    // -- the glTF file

    fn texture_info(&self, texture: usize) -> Value {
        let mut info = json!({ "index": texture, "texCoord": self.tex_coord });
        if let Some(x) = &self.transform {
            info["extensions"] = json!({ "KHR_texture_transform": x.json() });
        }
        info
    }

    fn gltf(&self) -> GltfWriter {
        let mut w = GltfWriter::new();
        w.use_extension("KHR_materials_specular", false);
        if self.transform.is_some() {
            w.use_extension("KHR_texture_transform", false);
        }
        let t = &self.texels;
        let image = w.png_image(t.width, t.height, &t.rgba);
        let sampler = w.sampler(self.mag, self.min, self.wrap[0], self.wrap[1]);
        let texture = w.texture(image, sampler);
        let info = self.texture_info(texture);
        let no_specular = json!({ "KHR_materials_specular": { "specularFactor": 0.0 } });
        let material = match self.shading {
            Shading::Lit { factor } => json!({
                "pbrMetallicRoughness": {
                    "baseColorFactor": [factor[0], factor[1], factor[2], 1.0],
                    "baseColorTexture": info,
                    "metallicFactor": 0.0,
                    "roughnessFactor": 1.0,
                },
                "extensions": no_specular,
            }),
            Shading::Emissive { factor } => json!({
                "pbrMetallicRoughness": { "baseColorFactor": [0.0, 0.0, 0.0, 1.0] },
                "emissiveFactor": factor,
                "emissiveTexture": info,
            }),
            Shading::MetalRough { base, .. } => json!({
                "pbrMetallicRoughness": {
                    "baseColorFactor": [base[0], base[1], base[2], 1.0],
                    "metallicFactor": 1.0,
                    "roughnessFactor": 1.0,
                    "metallicRoughnessTexture": info,
                },
                "extensions": no_specular,
            }),
        };
        let material = w.add("materials", material);

        // The quad overhangs the view by 1/8 on every side so that no ray grazes its edge; the
        // orthographic view spans x, y in [-1, 1]: x = 2 s - 1, y = 1 - 2 t.
        let corners = [
            (-0.125, 1.125),
            (1.125, 1.125),
            (1.125, -0.125),
            (-0.125, -0.125),
        ];
        let position =
            |(s, t): (f64, f64)| Vec3::new((2.0 * s - 1.0) as f32, (1.0 - 2.0 * t) as f32, 0.0);
        let uv = |set: Affine| {
            corners.map(|(s, t)| {
                let p = set.at(s, t);
                Vec2::new(p[0] as f32, p[1] as f32)
            })
        };
        let mesh = w.quad_mesh(
            corners.map(position),
            Vec3::Z,
            uv(self.uv0),
            self.uv1.map(uv),
            material,
        );
        let quad = w.node(json!({ "mesh": mesh }));
        let camera =
            w.orthographic_camera(1.0, 1.0, &Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)));
        let mut roots = vec![quad, camera];
        let light_deg = match self.shading {
            Shading::Lit { .. } => Some(0.0),
            Shading::MetalRough { light_deg, .. } => Some(light_deg),
            Shading::Emissive { .. } => None,
        };
        if let Some(deg) = light_deg {
            // The node's -Z is the direction of travel: turning +Z towards +X by `deg` about Y
            // puts the light at light_dir(deg).
            let q = Quat::from_rotation_y((deg as f32).to_radians());
            roots.push(w.directional_light(Vec3::ONE, LIGHT_INTENSITY as f32, q));
        }
        w.scene(&roots);
        w
    }

    fn max_depth(&self) -> u32 {
        match self.shading {
            Shading::Emissive { .. } => 0,
            _ => 1,
        }
    }
}

/// Deterministic texels: a small integer hash per texel and channel.
fn texels(width: u32, height: u32, channel: impl Fn(u32, u32, usize, u32) -> u8) -> Texels {
    let mut rgba = Vec::with_capacity((4 * width * height) as usize);
    for j in 0..height {
        for i in 0..width {
            for c in 0..4 {
                let mut h = (i * 73_856_093) ^ (j * 19_349_663) ^ ((c as u32 + 1) * 83_492_791);
                h ^= h >> 13;
                h = h.wrapping_mul(0x5bd1_e995);
                h ^= h >> 15;
                rgba.push(channel(i, j, c, h));
            }
        }
    }
    Texels {
        width,
        height,
        rgba,
    }
}

/// Colour texels: rgb spread over [0, 255] with every fourth texel dark (code values under 11,
/// the sRGB curve's linear segment), alpha opaque.
fn colour_texels(width: u32, height: u32) -> Texels {
    texels(width, height, |i, j, c, h| match c {
        3 => 255,
        _ if (i + 2 * j) % 4 == 1 => (h % 11) as u8,
        _ => (h % 256) as u8,
    })
}

fn cases() -> Vec<Case> {
    let colour4 = colour_texels(4, 4);
    let lit = Shading::Lit {
        factor: [1.0, 0.9, 0.8],
    };
    let base = Case {
        name: "",
        texels: colour4.clone(),
        mag: NEAREST,
        min: LINEAR_MIPMAP_LINEAR,
        wrap: [REPEAT, REPEAT],
        uv0: Affine::IDENTITY,
        uv1: None,
        tex_coord: 0,
        transform: None,
        shading: lit,
        defects: vec![],
    };
    // UVs over [-1, 2]^2: three periods each way, so every wrap mode shows.
    let wide = Affine::span([-1.0, -1.0], [2.0, 2.0]);
    // A second UV set unlike the first: transposed, scaled and shifted.
    let other_set = Affine([[0.0, 1.3, -0.15], [0.85, 0.0, 0.1]]);
    vec![
        Case {
            name: "base_colour_srgb_nearest",
            defects: vec![
                Defect::NoSrgbDecode,
                Defect::Gamma22,
                Defect::Filter(LINEAR),
                Defect::MipLevel1,
            ],
            ..base.clone()
        },
        Case {
            name: "linear_filtering",
            mag: LINEAR,
            defects: vec![Defect::Filter(NEAREST), Defect::MipLevel1],
            ..base.clone()
        },
        Case {
            name: "metallic_roughness",
            // Roughness (G) in [0.25, 1]; metallic (B) over [0, 1].
            texels: texels(4, 4, |_, _, c, h| match c {
                1 => 64 + (h % 192) as u8,
                3 => 255,
                _ => (h % 256) as u8,
            }),
            shading: Shading::MetalRough {
                base: [0.95, 0.65, 0.3],
                light_deg: 40.0,
            },
            defects: vec![Defect::SwapMetalRough, Defect::DecodedAsSrgb],
            ..base.clone()
        },
        Case {
            name: "emissive",
            mag: LINEAR,
            min: LINEAR,
            wrap: [CLAMP_TO_EDGE, CLAMP_TO_EDGE],
            shading: Shading::Emissive {
                factor: [1.0, 0.8, 0.6],
            },
            defects: vec![Defect::NoSrgbDecode],
            ..base.clone()
        },
        Case {
            name: "wrap_repeat_s_mirrored_t",
            wrap: [REPEAT, MIRRORED_REPEAT],
            uv0: wide,
            defects: vec![Defect::WrapT(REPEAT), Defect::WrapS(MIRRORED_REPEAT)],
            ..base.clone()
        },
        Case {
            name: "wrap_mirrored_s_clamp_t_linear",
            mag: LINEAR,
            wrap: [MIRRORED_REPEAT, CLAMP_TO_EDGE],
            uv0: wide,
            defects: vec![Defect::WrapS(REPEAT), Defect::WrapT(REPEAT)],
            ..base.clone()
        },
        Case {
            name: "wrap_clamp_s_repeat_t",
            wrap: [CLAMP_TO_EDGE, REPEAT],
            uv0: wide,
            defects: vec![Defect::WrapS(MIRRORED_REPEAT), Defect::WrapT(CLAMP_TO_EDGE)],
            ..base.clone()
        },
        Case {
            name: "texture_transform",
            texels: colour_texels(8, 8),
            transform: Some(Transform {
                offset: [0.3, -0.2],
                rotation: 0.6,
                scale: [1.5, 0.8],
                tex_coord: None,
            }),
            defects: vec![
                Defect::RotationSign,
                Defect::ScaleAfterRotation,
                Defect::NoOffset,
            ],
            ..base.clone()
        },
        Case {
            name: "texture_transform_tex_coord_override",
            mag: LINEAR,
            uv1: Some(other_set),
            tex_coord: 0,
            transform: Some(Transform {
                offset: [0.1, 0.2],
                rotation: -0.4,
                scale: [1.0, 1.0],
                tex_coord: Some(1),
            }),
            defects: vec![Defect::TexCoord(0)],
            ..base.clone()
        },
        Case {
            name: "tex_coord_1",
            uv1: Some(other_set),
            tex_coord: 1,
            defects: vec![Defect::TexCoord(0)],
            ..base.clone()
        },
    ]
}

// ---------------------------------------------------------------------------------------------
// Rendering (once per test binary, on one context) and the comparison

struct Rendered {
    case: Case,
    rgba: Vec<f32>,
}

fn output_dir() -> PathBuf {
    // Per process: two runs at once must not overwrite each other's glTF files.
    common::cli::temp_dir("textures_gpu")
}

/// Every case rendered on one device (None: no device, a reported skip).
fn renders() -> Option<&'static [Rendered]> {
    static RENDERS: OnceLock<Option<Vec<Rendered>>> = OnceLock::new();
    RENDERS
        .get_or_init(|| {
            let gpu = common::gpu("textures_gpu")?;
            let start = std::time::Instant::now();
            let dir = output_dir();
            let mut out = Vec::new();
            for case in cases() {
                let path = dir.join(format!("{}.gltf", case.name));
                case.gltf().write_embedded(&path);
                let mut scene = load(&path, &LoadOptions::default())
                    .unwrap_or_else(|e| panic!("{}: {e}", case.name));
                scene.environment = Environment::None;
                let settings = common::settings(SIZE, SIZE, case.max_depth(), 7);
                let rgba = common::render(&gpu.ctx, &scene, settings, SPP);
                vkrt::output::write_png(&dir.join(format!("{}.png", case.name)), SIZE, SIZE, &rgba)
                    .expect("png");
                out.push(Rendered { case, rgba });
            }
            gpu.assert_no_validation_messages();
            println!(
                "rendered {} cases in {:.1} s; images and files in {}",
                out.len(),
                start.elapsed().as_secs_f64(),
                dir.display()
            );
            Some(out)
        })
        .as_deref()
}

/// How a render compares with the reference under one defect (or none).
#[derive(Debug)]
struct Verdict {
    outside: usize,
    pixels: usize,
    /// The pixel closest to leaving (or farthest out of) its envelope: (excess over the
    /// tolerance, negative inside; x, y, channel, value, lo, hi).
    worst: (f64, u32, u32, usize, f64, f64, f64),
}

impl Verdict {
    fn passes(&self) -> bool {
        self.outside == 0
    }
}

fn compare(r: &Rendered, defect: Defect) -> Verdict {
    let (case, defect) = match defect {
        Defect::MipLevel1 => {
            let texels = r.case.texels.level1(r.case.srgb());
            (
                Case {
                    texels,
                    ..r.case.clone()
                },
                Defect::None,
            )
        }
        other => (r.case.clone(), other),
    };
    let mut outside = 0;
    let mut worst = (f64::NEG_INFINITY, 0, 0, 0, 0.0, 0.0, 0.0);
    for py in 0..SIZE {
        for px in 0..SIZE {
            let (lo, hi) = case.envelope(px, py, defect);
            let pixel = &r.rgba[4 * (py * SIZE + px) as usize..][..3];
            let mut out = false;
            for c in 0..3 {
                let v = pixel[c] as f64;
                let tolerance = TOLERANCE_ABS + TOLERANCE_REL * hi[c].abs();
                let excess = (lo[c] - v).max(v - hi[c]);
                if excess > tolerance {
                    out = true;
                }
                if excess - tolerance > worst.0 {
                    worst = (excess - tolerance, px, py, c, v, lo[c], hi[c]);
                }
            }
            outside += out as usize;
        }
    }
    Verdict {
        outside,
        pixels: (SIZE * SIZE) as usize,
        worst,
    }
}

/// The case passes against the true reference, and each planted defect fails the same
/// comparison on at least 2% of the pixels (so no rejection hangs on one pixel).
fn check(name: &str) {
    let Some(renders) = renders() else {
        return;
    };
    let r = renders
        .iter()
        .find(|r| r.case.name == name)
        .unwrap_or_else(|| panic!("no case {name}"));
    let tpp = r.case.texels_per_pixel();
    assert!(tpp <= 0.5, "{name}: {tpp} texels per pixel: not magnified");
    let real = compare(r, Defect::None);
    println!(
        "{name}: {} of {} pixels outside; closest to the edge: excess over tolerance {:.3e} (pixel {},{} channel {}: {:.5} vs [{:.5}, {:.5}]); {tpp:.3} texels/pixel",
        real.outside, real.pixels, real.worst.0, real.worst.1, real.worst.2, real.worst.3, real.worst.4, real.worst.5, real.worst.6
    );
    assert!(
        real.passes(),
        "{name}: the render differs from the reference: {real:?}"
    );
    assert!(
        !r.case.defects.is_empty(),
        "{name}: a case without a planted defect"
    );
    for &defect in &r.case.defects {
        let v = compare(r, defect);
        println!(
            "{name}: planted {defect:?}: {} of {} pixels outside (worst excess {:.3e})",
            v.outside, v.pixels, v.worst.0
        );
        assert!(
            v.outside * 50 >= v.pixels,
            "{name}: planted {defect:?} is not rejected: {v:?}"
        );
    }
}

#[test]
fn base_colour_is_srgb_decoded_and_nearest_filtered() {
    check("base_colour_srgb_nearest");
}

#[test]
fn linear_filtering_interpolates_texel_centres() {
    check("linear_filtering");
}

#[test]
fn metallic_from_blue_roughness_from_green() {
    check("metallic_roughness");
}

#[test]
fn emissive_texture_scales_emission() {
    check("emissive");
}

#[test]
fn wrap_repeat_and_mirrored_repeat() {
    check("wrap_repeat_s_mirrored_t");
}

#[test]
fn wrap_mirrored_repeat_and_clamp_with_linear_filtering() {
    check("wrap_mirrored_s_clamp_t_linear");
}

#[test]
fn wrap_clamp_and_repeat() {
    check("wrap_clamp_s_repeat_t");
}

#[test]
fn texture_transform_offset_rotation_scale() {
    check("texture_transform");
}

#[test]
fn texture_transform_tex_coord_overrides_the_texture_info() {
    check("texture_transform_tex_coord_override");
}

#[test]
fn tex_coord_1_is_used_when_named() {
    check("tex_coord_1");
}

/// The reference itself, on cases whose answers are known by hand.
#[test]
fn reference_wraps_filters_and_transforms_as_the_specs_say() {
    let t = Texels {
        width: 2,
        height: 1,
        rgba: vec![0, 0, 0, 255, 255, 255, 255, 255],
    };
    let at = |u: f64, filter, mode| lookup(&t, [u, 0.5], filter, [mode, REPEAT], Decode::Linear)[0];
    // Nearest: u in [1, 1.5) is texel 0 again (repeat), texel 1 (mirrored: 2 - u in (0.5, 1]),
    // the last texel (clamp).
    assert_eq!(at(1.25, NEAREST, REPEAT), 0.0);
    assert_eq!(at(1.25, NEAREST, MIRRORED_REPEAT), 1.0);
    assert_eq!(at(1.25, NEAREST, CLAMP_TO_EDGE), 1.0);
    assert_eq!(at(-0.25, NEAREST, MIRRORED_REPEAT), 0.0);
    // Linear: halfway between the texel centres, and at u = 0 (the edge) half of each
    // neighbour (repeat: texels 1 and 0) or all of texel 0 (mirrored, clamp).
    assert!((at(0.5, LINEAR, REPEAT) - 0.5).abs() < 1e-12);
    assert!((at(0.0, LINEAR, REPEAT) - 0.5).abs() < 1e-12);
    assert_eq!(at(0.0, LINEAR, MIRRORED_REPEAT), 0.0);
    assert_eq!(at(0.0, LINEAR, CLAMP_TO_EDGE), 0.0);
    // sRGB: 0.5 decodes to 0.214; the linear segment's end meets the curve.
    assert!((srgb_eotf(0.5) - 0.214_041).abs() < 1e-6);
    assert!((srgb_oetf(srgb_eotf(0.3)) - 0.3).abs() < 1e-12);
    assert!((0.04045_f64 / 12.92 - ((0.04045 + 0.055) / 1.055_f64).powf(2.4)).abs() < 1e-7);
    // KHR_texture_transform's own example: the lower-left quadrant.
    let x = Transform {
        offset: [0.0, 1.0],
        rotation: std::f64::consts::FRAC_PI_2,
        scale: [0.5, 0.5],
        tex_coord: None,
    };
    for (uv, want) in [
        ([0.0, 0.0], [0.0, 1.0]),
        ([1.0, 0.0], [0.0, 0.5]),
        ([1.0, 1.0], [0.5, 0.5]),
    ] {
        let got = x.apply(uv, Defect::None);
        assert!(
            (got[0] - want[0]).abs() < 1e-12 && (got[1] - want[1]).abs() < 1e-12,
            "{uv:?} -> {got:?}"
        );
    }
    // The BRDF: Lambert alone at metallic 0; head-on, the metal lobe is F0 / (4 pi alpha^2).
    let f = metal_rough_f_cos([0.5; 3], 0.0, 0.7, [0.0, 0.0, 1.0], light_dir(60.0));
    assert!((f[0] - 0.5 / PI * 0.5).abs() < 1e-12);
    let f = metal_rough_f_cos([0.5; 3], 1.0, 0.7, [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]);
    assert!(
        (f[0] - 0.5 / (4.0 * PI * 0.7f64.powi(4))).abs() < 1e-9,
        "{f:?}"
    );
}
