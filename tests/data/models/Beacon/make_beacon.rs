//! Generator of the Beacon test model (CC0, made by the vkrt project): a UV sphere of panels
//! with a band of lamp windows round its equator. It stands in for Khronos' DamagedHelmet
//! (CC BY-NC, which may not be redistributed) with the same features: one mesh without tangents
//! (the importer generates them), base colour, metallic-roughness, occlusion, normal and emissive
//! textures, JPEG and PNG images, and an emission of at most 1 (a glow, not a light) that covers
//! only the lamp windows.
//!
//! It is included by tests/gltf_import.rs, which runs it by hand:
//!
//! `cargo test --test suite -- --ignored --exact gltf_import::regenerate_beacon`
//!
//! rewrites the committed files in this folder; `beacon_files_are_what_the_generator_writes`
//! checks on every run that they still match this code.
#![allow(dead_code)]

use std::f64::consts::PI;
use std::path::Path;

use glam::{Quat, Vec2, Vec3};
use image::codecs::jpeg::JpegEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder};
use serde_json::json;

use crate::gltf_writer::{GltfWriter, LINEAR, LINEAR_MIPMAP_LINEAR, REPEAT};

/// Longitude and latitude steps of the sphere.
pub const SEGMENTS: usize = 48;
pub const RINGS: usize = 32;
pub const VERTICES: usize = (SEGMENTS + 1) * (RINGS + 1);
/// Quads, less the degenerate half of each quad touching a pole.
pub const TRIANGLES: usize = 2 * SEGMENTS * (RINGS - 1);
/// The node's turn about +X (radians): the top leans towards a framed camera on +Z.
pub const TILT: f32 = 0.35;

/// The files, in the order the document's images list them (= texture order).
pub const IMAGES: [(&str, u32, u32); 5] = [
    ("Beacon_baseColor.jpg", 256, 128),
    ("Beacon_metallicRoughness.png", 128, 128),
    ("Beacon_emissive.png", 128, 128),
    ("Beacon_occlusion.jpg", 128, 128),
    ("Beacon_normal.png", 128, 128),
];

/// Where a texel lies on the panel layout: 8 columns, 8 rows, and the lamp band round the
/// equator.
struct Layout {
    /// Distance to the nearest groove between panels, in UV units (u scaled by 2: the sphere's
    /// u spans twice the arc of v).
    groove: f64,
    /// Inside the band of lamps (|v - 0.5| < 0.06).
    band: bool,
    /// Inside a lamp window of the band.
    lamp: bool,
    /// Checkerboard parity of the panel.
    odd: bool,
}

fn layout(u: f64, v: f64) -> Layout {
    let band = (v - 0.5).abs() < 0.06;
    let (cu, cv) = (u * 8.0, v * 8.0);
    let du = (cu - cu.round()).abs() / 8.0 * 2.0;
    let dv = (cv - cv.round()).abs() / 8.0;
    let edge = (v - 0.5).abs() - 0.06;
    let groove = if band {
        edge.abs()
    } else {
        du.min(dv).min(edge.abs())
    };
    let lamp = band && (v - 0.5).abs() < 0.035 && (cu.fract() - 0.5).abs() < 0.3;
    let odd = (cu.floor() as i64 + cv.floor() as i64) % 2 == 1;
    Layout {
        groove,
        band,
        lamp,
        odd,
    }
}

/// A fixed pseudo-random value in [-1, 1] per texel, so the JPEGs have some texture.
fn noise(x: u32, y: u32, channel: u32) -> f64 {
    let mut h = x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77) ^ channel << 24;
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    f64::from(h & 0xFFFF) / 32767.5 - 1.0
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn byte(x: f64) -> u8 {
    (x.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// RGB8 texels of a `w` x `h` image, rows top (v = 0) to bottom, from a function of (u, v) at
/// texel centres.
fn image(w: u32, h: u32, f: impl Fn(u32, u32, f64, f64) -> [f64; 3]) -> Vec<u8> {
    let mut out = Vec::with_capacity((w * h * 3) as usize);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = (
                (f64::from(x) + 0.5) / f64::from(w),
                (f64::from(y) + 0.5) / f64::from(h),
            );
            out.extend(f(x, y, u, v).map(byte));
        }
    }
    out
}

/// Panel depth: 0 on a panel, down to -1 in the middle of a groove about 0.03 wide.
fn height(u: f64, v: f64) -> f64 {
    -(1.0 - smoothstep(0.004, 0.016, layout(u, v).groove))
}

fn textures() -> [Vec<u8>; 5] {
    let [(_, bw, bh), (_, w, h), ..] = IMAGES;
    let base = image(bw, bh, |x, y, u, v| {
        let l = layout(u, v);
        let c = if l.groove < 0.008 {
            [0.08, 0.08, 0.09]
        } else if l.band {
            [0.85, 0.85, 0.8]
        } else if l.odd {
            [0.8, 0.3, 0.1]
        } else {
            [0.72, 0.73, 0.75]
        };
        [0, 1, 2].map(|k| c[k] * (1.0 + 0.06 * noise(x, y, k as u32)))
    });
    // glTF: G roughness, B metalness (R unused).
    let metal_rough = image(w, h, |_, _, u, v| {
        let l = layout(u, v);
        if l.groove < 0.008 {
            [0.0, 0.9, 0.0]
        } else if l.band {
            [0.0, 0.1, 0.0]
        } else if l.odd {
            [0.0, 0.6, 0.0]
        } else {
            [0.0, 0.35, 1.0]
        }
    });
    let emissive = image(w, h, |_, _, u, v| {
        if layout(u, v).lamp {
            [1.0, 0.78, 0.35]
        } else {
            [0.0; 3]
        }
    });
    let occlusion = image(w, h, |_, _, u, v| {
        [0.3 + 0.7 * smoothstep(0.0, 0.04, layout(u, v).groove); 3]
    });
    // Tangent space: x along +u, y along -v (image up), z out of the surface.
    let normal = image(w, h, |_, _, u, v| {
        let e = 0.5 / f64::from(w);
        let dhdu = (height(u + e, v) - height(u - e, v)) / (2.0 * e);
        let dhdv = (height(u, v + e) - height(u, v - e)) / (2.0 * e);
        // Grooves 0.01 UV deep (u in units of v).
        let (sx, sy) = (-0.01 * dhdu / 2.0, 0.01 * dhdv);
        let n = Vec3::new(sx as f32, sy as f32, 1.0).normalize();
        [n.x, n.y, n.z].map(|c| f64::from(c) * 0.5 + 0.5)
    });
    let jpeg = |w: u32, h: u32, rgb: &[u8]| {
        let mut out = Vec::new();
        JpegEncoder::new_with_quality(&mut out, 90)
            .encode(rgb, w, h, ExtendedColorType::Rgb8)
            .expect("JPEG encoding");
        out
    };
    let png = |w: u32, h: u32, rgb: &[u8]| {
        let mut out = Vec::new();
        PngEncoder::new_with_quality(&mut out, CompressionType::Best, FilterType::Adaptive)
            .write_image(rgb, w, h, ExtendedColorType::Rgb8)
            .expect("PNG encoding");
        out
    };
    [
        jpeg(bw, bh, &base),
        png(w, h, &metal_rough),
        png(w, h, &emissive),
        jpeg(w, h, &occlusion),
        png(w, h, &normal),
    ]
}

/// The document and geometry buffer, without images.
fn geometry() -> GltfWriter {
    let mut positions = Vec::with_capacity(VERTICES);
    let mut normals = Vec::with_capacity(VERTICES);
    let mut uvs = Vec::with_capacity(VERTICES);
    for j in 0..=RINGS {
        for i in 0..=SEGMENTS {
            let (u, v) = (i as f64 / SEGMENTS as f64, j as f64 / RINGS as f64);
            // v = 0 is the north pole (+Y), u = 0 faces +Z and u grows towards +X.
            let (theta, phi) = (PI * v, 2.0 * PI * u);
            let n = [
                theta.sin() * phi.sin(),
                theta.cos(),
                theta.sin() * phi.cos(),
            ]
            .map(|c| c as f32);
            positions.push(Vec3::from(n));
            normals.push(Vec3::from(n));
            uvs.push(Vec2::new(u as f32, v as f32));
        }
    }
    let mut indices: Vec<u16> = Vec::with_capacity(3 * TRIANGLES);
    let at = |i: usize, j: usize| (j * (SEGMENTS + 1) + i) as u16;
    for j in 0..RINGS {
        for i in 0..SEGMENTS {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            // Counter-clockwise seen from outside; skip the half that collapses at a pole.
            if j != 0 {
                indices.extend([a, c, b]);
            }
            if j != RINGS - 1 {
                indices.extend([b, c, d]);
            }
        }
    }
    assert_eq!(indices.len(), 3 * TRIANGLES);

    let mut w = GltfWriter::new();
    w.root["asset"] = json!({
        "version": "2.0",
        "generator": "vkrt tests/data/models/Beacon/make_beacon.rs",
        "copyright": "CC0 1.0 Universal, made by the vkrt project",
    });
    let attributes = json!({
        "POSITION": w.positions(&positions),
        "NORMAL": w.vec3(&normals),
        "TEXCOORD_0": w.vec2(&uvs),
    });
    let indices = w.indices_u16(&indices);
    let sampler = w.sampler(LINEAR, LINEAR_MIPMAP_LINEAR, REPEAT, REPEAT);
    for k in 0..IMAGES.len() {
        w.add("textures", json!({ "source": k, "sampler": sampler }));
    }
    w.add(
        "materials",
        json!({
            "name": "Beacon",
            "pbrMetallicRoughness": {
                "baseColorTexture": { "index": 0 },
                "metallicRoughnessTexture": { "index": 1 },
            },
            "emissiveTexture": { "index": 2 },
            "emissiveFactor": [1.0, 1.0, 1.0],
            "occlusionTexture": { "index": 3 },
            "normalTexture": { "index": 4 },
        }),
    );
    let mesh = w.add(
        "meshes",
        json!({ "name": "Beacon", "primitives": [
            { "attributes": attributes, "indices": indices, "material": 0 },
        ] }),
    );
    let node = w.node(json!({
        "name": "Beacon",
        "mesh": mesh,
        "rotation": Quat::from_rotation_x(TILT).to_array(),
    }));
    w.scene(&[node]);
    w
}

fn mime(name: &str) -> &'static str {
    if name.ends_with(".png") {
        "image/png"
    } else {
        "image/jpeg"
    }
}

/// Writes Beacon.gltf, Beacon.bin, the five images and Beacon.glb (images in its binary chunk)
/// into `dir`.
pub fn write(dir: &Path) {
    std::fs::create_dir_all(dir).expect("Beacon folder");
    let images = textures();
    let mut gltf = geometry();
    let mut glb = geometry();
    for ((name, _, _), bytes) in IMAGES.iter().zip(&images) {
        std::fs::write(dir.join(name), bytes).expect("image file");
        gltf.add("images", json!({ "name": name, "uri": name }));
        let view = glb.view(bytes, None);
        glb.add(
            "images",
            json!({ "name": name, "bufferView": view, "mimeType": mime(name) }),
        );
    }
    gltf.write_with_bin(&dir.join("Beacon.gltf"), "Beacon.bin", "Beacon.bin");
    glb.write_glb(&dir.join("Beacon.glb"));
}
