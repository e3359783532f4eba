//! N unit quads in a grid on the ground (facing +Y), each with a material of its own whose base
//! colour is an S x S PNG of its own beside `scene.gltf` (external `uri`s; the geometry in
//! `scene.bin`). The images are procedural and distinct: a two-colour gradient in the quad's own
//! hues, one of four patterns (checks, stripes, rings, diagonal bands), mild per-texel noise (so
//! the files are not trivially compressible, as photographs are not) and the index in digits.
//!
//! One image is in memory at a time; each is written with fast PNG compression.

use crate::gltf::{self, round, WriteLe, ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, FLOAT, UNSIGNED_INT};
use crate::instances::Rng;
use anyhow::{bail, Context, Result};
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder};
use serde_json::json;
use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::Path;

/// Hue, saturation, value in [0, 1] to linear-ish RGB in [0, 1].
pub fn hsv(h: f64, s: f64, v: f64) -> [f64; 3] {
    let h6 = (h.rem_euclid(1.0)) * 6.0;
    let i = h6.floor() as u32 % 6;
    let f = h6 - h6.floor();
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    match i {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

/// 3 x 5 bitmaps of the digits, one row a byte, the top row first, bit 2 the left column.
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

/// Whether texel (x, y) of a `size`-square image is inside the drawn `digits`: digits a
/// third of the image high, centred, a blank column between them.
fn in_digits(size: u32, x: u32, y: u32, digits: &[u8]) -> bool {
    let cell = (size / 15).max(1); // a font pixel: the 5 rows span a third of the image
    let width = (digits.len() as u32 * 4 - 1) * cell;
    let height = 5 * cell;
    let (x0, y0) = (
        (size.saturating_sub(width)) / 2,
        (size.saturating_sub(height)) / 2,
    );
    if x < x0 || y < y0 || x >= x0 + width || y >= y0 + height {
        return false;
    }
    let (cx, cy) = ((x - x0) / cell, (y - y0) / cell);
    let (d, col) = ((cx / 4) as usize, cx % 4);
    col < 3 && DIGITS[digits[d] as usize][cy as usize] & (4 >> col) != 0
}

/// Texture `index`'s texels, RGB8, row by row into `out` (size x size x 3 bytes).
pub fn paint(index: usize, size: u32, noise: u8, out: &mut [u8]) {
    assert_eq!(out.len(), size as usize * size as usize * 3);
    let hue = (index as f64 * 0.618_034).fract();
    let a = hsv(hue, 0.7, 0.9).map(|c| c * 255.0);
    let b = hsv(hue + 0.33, 0.6, 0.5).map(|c| c * 255.0);
    let digits: Vec<u8> = index.to_string().bytes().map(|c| c - b'0').collect();
    let pattern = index % 4;
    let period = (size / (4 + (index as u32 % 5) * 2)).max(2);
    let mut rng = Rng::new(index as u64);
    let inv = 1.0 / size as f32;
    let (a, b) = (a.map(|x| x as f32), b.map(|x| x as f32));
    for y in 0..size {
        let row = &mut out[(y * size * 3) as usize..((y + 1) * size * 3) as usize];
        let v = y as f32 * inv;
        for x in 0..size {
            let u = x as f32 * inv;
            let on = match pattern {
                0 => ((x / period) + (y / period)).is_multiple_of(2),
                1 => (x / period).is_multiple_of(2),
                2 => {
                    let (dx, dy) = (x as i64 - size as i64 / 2, y as i64 - size as i64 / 2);
                    let r2 = (dx * dx + dy * dy) as u64;
                    (r2 / (period as u64 * period as u64 * 2)).is_multiple_of(2)
                }
                _ => ((x + y) / period).is_multiple_of(2),
            };
            let t = 0.5 * (u + v);
            let shade = if on { 1.0 } else { 0.75 };
            let texel = &mut row[(x * 3) as usize..(x * 3 + 3) as usize];
            if in_digits(size, x, y, &digits) {
                texel.copy_from_slice(&[20, 20, 20]);
                continue;
            }
            let r = rng.next_u64();
            for c in 0..3 {
                let base = (a[c] + (b[c] - a[c]) * t) * shade;
                let n = if noise == 0 {
                    0.0
                } else {
                    ((r >> (c * 8)) & 0xFF) as f32 / 255.0 * (2.0 * noise as f32) - noise as f32
                };
                texel[c] = (base + n).clamp(0.0, 255.0) as u8;
            }
        }
    }
}

/// The name of texture `index`'s file, zero-padded to sort.
pub fn file_name(index: usize, count: usize) -> String {
    let width = (count.saturating_sub(1)).to_string().len().max(3);
    format!("tex_{index:0width$}.png")
}

pub struct Written {
    pub triangles: u64,
    /// Bytes of every file written: scene.gltf, scene.bin and the PNGs.
    pub bytes: u64,
    /// Texels of all the textures.
    pub texels: u64,
}

/// Spacing of the quads' grid, metres (the quads are 1 m square).
const SPACING: f64 = 1.1;

pub fn write(dir: &Path, count: usize, size: u32, noise: u8) -> Result<Written> {
    if count == 0 || size == 0 {
        bail!("--count and --size must be at least 1");
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let cols = (count as f64).sqrt().ceil() as usize;
    let rows = count.div_ceil(cols);

    // One quad shared by every mesh: on the ground, facing +Y, v = 0 at the far (-Z) edge so
    // the digits read upright from the camera.
    let positions: [f32; 12] = [
        -0.5, 0.0, -0.5, -0.5, 0.0, 0.5, 0.5, 0.0, 0.5, 0.5, 0.0, -0.5,
    ];
    let normals: [f32; 12] = [0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let uvs: [f32; 8] = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0];
    let indices: [u32; 6] = [0, 1, 2, 0, 2, 3];
    let mut layout = gltf::Layout::default();
    let p = layout.array(
        4,
        "VEC3",
        FLOAT,
        ARRAY_BUFFER,
        Some(([-0.5, 0.0, -0.5], [0.5, 0.0, 0.5])),
    );
    let n = layout.array(4, "VEC3", FLOAT, ARRAY_BUFFER, None);
    let t = layout.array(4, "VEC2", FLOAT, ARRAY_BUFFER, None);
    let i = layout.array(6, "SCALAR", UNSIGNED_INT, ELEMENT_ARRAY_BUFFER, None);

    let mut doc = gltf::document("textures");
    let mut meshes = Vec::new();
    let mut materials = Vec::new();
    let mut textures = Vec::new();
    let mut images = Vec::new();
    let nodes = doc["nodes"].as_array_mut().unwrap();
    for k in 0..count {
        let (c, r) = (k % cols, k / cols);
        let x = (c as f64 - (cols - 1) as f64 / 2.0) * SPACING;
        let z = (r as f64 - (rows - 1) as f64 / 2.0) * SPACING;
        nodes.push(json!({
            "name": format!("quad{k}"),
            "mesh": k,
            "translation": [round(x, 4), 0.0, round(z, 4)],
        }));
        meshes.push(json!({
            "name": format!("quad{k}"),
            "primitives": [{
                "attributes": {"POSITION": p, "NORMAL": n, "TEXCOORD_0": t},
                "indices": i,
                "material": k,
                "mode": 4,
            }],
        }));
        materials.push(json!({
            "name": format!("tex{k}"),
            "pbrMetallicRoughness": {
                "baseColorTexture": {"index": k},
                "metallicFactor": 0.0,
                "roughnessFactor": 0.8,
            },
        }));
        textures.push(json!({"sampler": 0, "source": k}));
        images.push(json!({"uri": file_name(k, count), "mimeType": "image/png"}));
    }
    let half = [cols as f64 * SPACING / 2.0, rows as f64 * SPACING / 2.0];
    gltf::add_camera_and_light(&mut doc, [0.0; 3], half[0].hypot(half[1]) * 0.9);
    gltf::all_nodes_in_scene(&mut doc);
    doc["meshes"] = json!(meshes);
    doc["materials"] = json!(materials);
    doc["textures"] = json!(textures);
    doc["images"] = json!(images);
    // Trilinear, repeating.
    doc["samplers"] =
        json!([{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}]);
    doc["accessors"] = json!(layout.accessors);
    doc["bufferViews"] = json!(layout.views);
    doc["buffers"] = json!([{"uri": "scene.bin", "byteLength": layout.len}]);

    let mut bytes = 0;
    let bin = dir.join("scene.bin");
    {
        let mut out = gltf::Counted {
            inner: BufWriter::new(
                File::create(&bin).with_context(|| format!("creating {}", bin.display()))?,
            ),
            written: 0,
        };
        out.f32s(&positions)?;
        out.f32s(&normals)?;
        out.f32s(&uvs)?;
        out.u32s(&indices)?;
        out.flush()?;
        assert_eq!(out.written, layout.len);
        bytes += out.written;
    }
    let gltf_path = dir.join("scene.gltf");
    let text = serde_json::to_vec_pretty(&doc)?;
    std::fs::write(&gltf_path, &text)
        .with_context(|| format!("writing {}", gltf_path.display()))?;
    bytes += text.len() as u64;

    let progress = std::io::stderr().is_terminal();
    let mut texels = vec![0u8; size as usize * size as usize * 3];
    for k in 0..count {
        paint(k, size, noise, &mut texels);
        let path = dir.join(file_name(k, count));
        let file = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Sub)
            .write_image(&texels, size, size, ExtendedColorType::Rgb8)
            .with_context(|| format!("encoding {}", path.display()))?;
        out.flush()
            .with_context(|| format!("writing {}", path.display()))?;
        bytes += std::fs::metadata(&path)?.len();
        if progress {
            eprint!("\rscene-gen: {}/{count} textures", k + 1);
        }
    }
    if progress {
        eprintln!();
    }
    Ok(Written {
        triangles: 2 * count as u64,
        bytes,
        texels: count as u64 * size as u64 * size as u64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digits_are_drawn_and_textures_differ() {
        let size = 60;
        let mut a = vec![0u8; size * size * 3];
        let mut b = a.clone();
        paint(7, size as u32, 0, &mut a);
        paint(8, size as u32, 0, &mut b);
        assert_ne!(a, b);
        // The centre of an 8 is its middle bar, drawn dark; a 7 has nothing there.
        let centre = (size / 2 * size + size / 2) * 3;
        assert_eq!(&b[centre..centre + 3], &[20, 20, 20]);
        assert_ne!(&a[centre..centre + 3], &[20, 20, 20]);
    }

    #[test]
    fn file_names_sort() {
        assert_eq!(file_name(7, 100), "tex_007.png");
        assert_eq!(file_name(7, 1001), "tex_0007.png");
    }
}
