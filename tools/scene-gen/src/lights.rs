//! `lights --count N`: the many-light scene (issue 31). N small emissive quads (2N emissive
//! triangles) hang low over a 20 m floor, of four powers spanning 64x and tilted up to 60 degrees
//! from straight down, among rows of walls that hide most of them from any point. Each quad
//! lights a patch of floor a metre or two across: a light sampler that ignores where the shading
//! point is spends almost every shadow ray on lights that are far, behind a wall or facing away.
//!
//! One mesh per power (all its quads in one primitive), one for the walls, one for the floor; a
//! camera above one corner looking across; no punctual light and no environment, so the quads
//! are the only light (KHR_materials_emissive_strength makes them brighter than 1, so vkrt adds
//! no default environment).

use crate::gltf::{self, WriteLe, ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, FLOAT, UNSIGNED_INT};
use crate::vec3::{cross, normalize, V3};
use anyhow::{bail, Result};
use serde_json::json;
use std::io::Write;
use std::path::Path;

/// Half the floor's side, metres; the lights and walls stay within it.
const HALF: f64 = 10.0;
/// Side of a light quad at 10^4 lights, metres; at N lights it is QUAD x sqrt(10^4 / N), so that
/// the lights' total power (and the picture's exposure) is the same at every count.
const QUAD: f64 = 0.1;
/// (colour, emissive strength) of the four kinds of light.
const POWERS: [([f64; 3], f64); 4] = [
    ([1.0, 0.85, 0.7], 0.25),
    ([0.7, 0.85, 1.0], 1.0),
    ([1.0, 1.0, 1.0], 4.0),
    ([1.0, 0.6, 0.35], 16.0),
];

/// A deterministic generator (SplitMix64) so that a seed gives the same scene everywhere.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Triangles listed as positions and indices, ready for one primitive.
#[derive(Default)]
struct Geometry {
    positions: Vec<f32>,
    indices: Vec<u32>,
}

impl Geometry {
    /// A quad with corners `c[0..4]` in counter-clockwise order seen from its front.
    fn quad(&mut self, c: [V3; 4]) {
        let base = (self.positions.len() / 3) as u32;
        for p in c {
            self.positions.extend(p.map(|x| x as f32));
        }
        self.indices
            .extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }

    /// An axis-aligned box from `lo` to `hi`, its faces outwards.
    fn cuboid(&mut self, lo: V3, hi: V3) {
        let p = |x: usize, y: usize, z: usize| {
            [[lo[0], hi[0]][x], [lo[1], hi[1]][y], [lo[2], hi[2]][z]]
        };
        self.quad([p(0, 0, 1), p(1, 0, 1), p(1, 1, 1), p(0, 1, 1)]); // +Z
        self.quad([p(1, 0, 0), p(0, 0, 0), p(0, 1, 0), p(1, 1, 0)]); // -Z
        self.quad([p(1, 0, 1), p(1, 0, 0), p(1, 1, 0), p(1, 1, 1)]); // +X
        self.quad([p(0, 0, 0), p(0, 0, 1), p(0, 1, 1), p(0, 1, 0)]); // -X
        self.quad([p(0, 1, 1), p(1, 1, 1), p(1, 1, 0), p(0, 1, 0)]); // +Y
        self.quad([p(0, 0, 0), p(1, 0, 0), p(1, 0, 1), p(0, 0, 1)]); // -Y
    }

    fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in self.positions.chunks_exact(3) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }
}

/// Rows of 0.2 m thick, 1.2 m high walls along X every 2.5 m, each row broken into 3 m pieces
/// with 1 m gaps, alternate rows offset: most lights are hidden from most of the floor.
fn walls() -> Geometry {
    let mut g = Geometry::default();
    let mut row = 0;
    let mut z = -HALF + 1.25;
    while z < HALF {
        let mut x = -HALF + if row % 2 == 0 { 0.0 } else { 2.0 };
        while x < HALF {
            let x1 = (x + 3.0).min(HALF);
            g.cuboid([x, 0.0, z - 0.1], [x1, 1.2, z + 0.1]);
            x += 4.0;
        }
        z += 2.5;
        row += 1;
    }
    g
}

/// `count` quads facing down-ish (up to 60 degrees off -Y), 0.2 to 0.9 m over the floor (plus
/// their side, so that none dips into it), each of
/// a random kind; one geometry per kind.
fn lights(count: u64, seed: u64) -> Vec<Geometry> {
    let mut rng = Rng(seed);
    let side = QUAD * (1e4 / count as f64).sqrt();
    let mut out: Vec<Geometry> = (0..POWERS.len()).map(|_| Geometry::default()).collect();
    for _ in 0..count {
        let kind = ((rng.next() * POWERS.len() as f64) as usize).min(POWERS.len() - 1);
        let c = [
            (rng.next() * 2.0 - 1.0) * (HALF - 0.2),
            // Over the floor whatever the tilt: a quad's corner is side / sqrt(2) from its centre.
            side + 0.2 + 0.7 * rng.next(),
            (rng.next() * 2.0 - 1.0) * (HALF - 0.2),
        ];
        // The emitting normal: -Y tilted by up to 60 degrees towards a random azimuth.
        let (tilt, azimuth) = (
            rng.next() * 60f64.to_radians(),
            rng.next() * std::f64::consts::TAU,
        );
        let n = [
            tilt.sin() * azimuth.cos(),
            -tilt.cos(),
            tilt.sin() * azimuth.sin(),
        ];
        let t = normalize(cross(
            n,
            if n[1].abs() < 0.9 {
                [0.0, 1.0, 0.0]
            } else {
                [1.0, 0.0, 0.0]
            },
        ));
        let b = cross(n, t);
        let h = side / 2.0;
        let corner = |s: f64, r: f64| -> V3 {
            [
                c[0] + h * (s * t[0] + r * b[0]),
                c[1] + h * (s * t[1] + r * b[1]),
                c[2] + h * (s * t[2] + r * b[2]),
            ]
        };
        // Counter-clockwise about n: t, b, n right-handed.
        out[kind].quad([
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
        ]);
    }
    out
}

/// What was written, for the summary line.
pub struct Written {
    pub triangles: u64,
    pub emissive: u64,
    pub bytes: u64,
}

pub fn write(path: &Path, count: u64, seed: u64) -> Result<Written> {
    if count == 0 || count > 100_000_000 {
        bail!("--count {count}: give 1 to 100M lights");
    }
    let mut floor = Geometry::default();
    floor.quad([
        [-HALF, 0.0, HALF],
        [HALF, 0.0, HALF],
        [HALF, 0.0, -HALF],
        [-HALF, 0.0, -HALF],
    ]);
    // (name, geometry, material): the floor's and walls' materials, then one per power.
    let mut parts = vec![
        ("floor".to_string(), floor, 0),
        ("walls".to_string(), walls(), 1),
    ];
    for (k, g) in lights(count, seed).into_iter().enumerate() {
        if !g.indices.is_empty() {
            parts.push((format!("lights {}", POWERS[k].1), g, 2 + k));
        }
    }

    let mut layout = gltf::Layout::default();
    let mut doc = gltf::document("lights");
    let mut meshes = Vec::new();
    let mut materials = vec![
        json!({"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.6, 0.6, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.8}}),
        json!({"name": "walls", "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.65, 0.6, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.9}}),
    ];
    for (colour, strength) in POWERS {
        materials.push(json!({
            "name": format!("light {strength}"),
            "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.1, 0.1, 1.0], "metallicFactor": 0.0},
            "emissiveFactor": colour,
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": strength}},
        }));
    }
    let (mut triangles, mut emissive) = (0u64, 0u64);
    for (i, (name, g, material)) in parts.iter().enumerate() {
        let p = layout.array(
            (g.positions.len() / 3) as u64,
            "VEC3",
            FLOAT,
            ARRAY_BUFFER,
            Some(g.bounds()),
        );
        let ix = layout.array(
            g.indices.len() as u64,
            "SCALAR",
            UNSIGNED_INT,
            ELEMENT_ARRAY_BUFFER,
            None,
        );
        meshes.push(json!({"name": name, "primitives": [{"attributes": {"POSITION": p}, "indices": ix, "material": material, "mode": 4}]}));
        doc["nodes"]
            .as_array_mut()
            .unwrap()
            .push(json!({"name": name, "mesh": i}));
        triangles += g.indices.len() as u64 / 3;
        if *material >= 2 {
            emissive += g.indices.len() as u64 / 3;
        }
    }
    doc["meshes"] = json!(meshes);
    doc["materials"] = json!(materials);
    let eye = [-HALF * 0.2, 6.0, HALF * 1.05];
    doc["nodes"].as_array_mut().unwrap().push(
        json!({"name": "camera", "camera": 0, "matrix": gltf::look_at(eye, [0.0, 0.0, 1.0])}),
    );
    doc["cameras"] = json!([{"name": "camera", "type": "perspective", "perspective": {"yfov": gltf::YFOV, "znear": 0.01}}]);
    doc["extensionsUsed"] = json!(["KHR_materials_emissive_strength"]);
    gltf::all_nodes_in_scene(&mut doc);
    doc["accessors"] = json!(layout.accessors);
    doc["bufferViews"] = json!(layout.views);
    doc["buffers"] = json!([{"byteLength": layout.len}]);
    let bytes = gltf::write_glb(path, &doc, layout.len, |out: &mut dyn Write| {
        for (_, g, _) in &parts {
            out.f32s(&g.positions)?;
            out.u32s(&g.indices)?;
        }
        Ok(())
    })?;
    Ok(Written {
        triangles,
        emissive,
        bytes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vec3::{dot, sub};

    #[test]
    fn lights_face_down_within_60_degrees_and_keep_their_size() {
        for g in lights(500, 3) {
            for q in g.positions.chunks_exact(12) {
                let p = |k: usize| [q[3 * k] as f64, q[3 * k + 1] as f64, q[3 * k + 2] as f64];
                let n = normalize(cross(sub(p(1), p(0)), sub(p(2), p(0))));
                assert!(
                    dot(n, [0.0, -1.0, 0.0]) >= 60f64.to_radians().cos() - 1e-6,
                    "normal {n:?}"
                );
                let side = dot(sub(p(1), p(0)), sub(p(1), p(0))).sqrt();
                assert!((side - QUAD * (1e4f64 / 500.0).sqrt()).abs() < 1e-5);
                assert!(p(0)[1] > 0.1 && p(0)[1] < 1.0 + 2.0 * side);
            }
        }
    }
}
