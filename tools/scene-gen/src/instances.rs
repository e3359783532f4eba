//! K small distinct meshes and N nodes, each placing one of them at a uniformly random position
//! in a cube, with a uniformly random rotation and a random scale. The nodes come in the order
//! they were drawn: spatially unsorted, as a scattered scene's instances arrive from a file.
//!
//! The meshes are convex and centred on the origin, about a metre across: a box, a tetrahedron,
//! an octahedron, a UV sphere, then prisms of 5, 6, ... sides for K > 4. Flat-shaded ones get
//! their winding from the face's side of the centre, so every face is counter-clockwise seen from
//! outside.

use crate::gltf::{self, round, WriteLe, ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, FLOAT, UNSIGNED_INT};
use anyhow::{bail, Result};
use serde_json::json;
use std::io::Write;
use std::path::Path;

use crate::vec3::{cross, dot, sub, V3};

/// SplitMix64: small, seedable, and good enough for placing boxes.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed ^ 0x5DEE_CE66_D1CE_4E5B)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn below(&mut self, n: u64) -> u64 {
        ((self.next_u64() as u128 * n as u128) >> 64) as u64
    }
}

/// A uniformly random unit quaternion (x, y, z, w), Shoemake's method.
pub fn random_rotation(rng: &mut Rng) -> [f64; 4] {
    let (u1, u2, u3) = (rng.unit(), rng.unit(), rng.unit());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    [
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    ]
}

/// An indexed triangle mesh.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub name: String,
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
}

impl Mesh {
    pub fn triangles(&self) -> u64 {
        self.indices.len() as u64 / 3
    }
    fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in &self.positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }
}

fn to_f32(a: V3) -> [f32; 3] {
    a.map(|x| x as f32)
}

/// Flat-shaded mesh of a convex solid centred on the origin, from its triangles in any winding.
fn flat(name: &str, triangles: &[[V3; 3]]) -> Mesh {
    let mut m = Mesh {
        name: name.into(),
        ..Mesh::default()
    };
    for &[a, b, c] in triangles {
        let mut n = cross(sub(b, a), sub(c, a));
        let centroid = [
            (a[0] + b[0] + c[0]) / 3.0,
            (a[1] + b[1] + c[1]) / 3.0,
            (a[2] + b[2] + c[2]) / 3.0,
        ];
        let (b, c) = if dot(n, centroid) < 0.0 {
            n = n.map(|x| -x);
            (c, b)
        } else {
            (b, c)
        };
        let l = dot(n, n).sqrt();
        let n = to_f32(n.map(|x| x / l));
        let base = m.positions.len() as u32;
        m.positions.extend([to_f32(a), to_f32(b), to_f32(c)]);
        m.normals.extend([n; 3]);
        m.indices.extend([base, base + 1, base + 2]);
    }
    m
}

/// Quads (a, b, c, d in order around the face) as two triangles each.
fn quads(q: &[[V3; 4]]) -> Vec<[V3; 3]> {
    q.iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect()
}

fn cube() -> Mesh {
    let h = 0.5;
    let v = |x: f64, y: f64, z: f64| [x * h, y * h, z * h];
    let mut faces = Vec::new();
    for s in [-1.0, 1.0] {
        faces.push([v(s, -1., -1.), v(s, 1., -1.), v(s, 1., 1.), v(s, -1., 1.)]);
        faces.push([v(-1., s, -1.), v(1., s, -1.), v(1., s, 1.), v(-1., s, 1.)]);
        faces.push([v(-1., -1., s), v(1., -1., s), v(1., 1., s), v(-1., 1., s)]);
    }
    flat("box", &quads(&faces))
}

fn tetrahedron() -> Mesh {
    let h = 0.5;
    let p = [[h, h, h], [h, -h, -h], [-h, h, -h], [-h, -h, h]];
    flat(
        "tetrahedron",
        &[
            [p[0], p[1], p[2]],
            [p[0], p[1], p[3]],
            [p[0], p[2], p[3]],
            [p[1], p[2], p[3]],
        ],
    )
}

fn octahedron() -> Mesh {
    let r = 0.6;
    let mut t = Vec::new();
    for sx in [-r, r] {
        for sy in [-r, r] {
            for sz in [-r, r] {
                t.push([[sx, 0.0, 0.0], [0.0, sy, 0.0], [0.0, 0.0, sz]]);
            }
        }
    }
    flat("octahedron", &t)
}

/// A prism of `sides` sides about +Y, flat-shaded.
fn prism(sides: u32) -> Mesh {
    let (r, h) = (0.5, 0.5);
    let ring = |y: f64| -> Vec<V3> {
        (0..sides)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / sides as f64;
                [r * a.cos(), y, r * a.sin()]
            })
            .collect()
    };
    let (lo, hi) = (ring(-h), ring(h));
    let mut t = Vec::new();
    for i in 0..sides as usize {
        let j = (i + 1) % sides as usize;
        t.extend(quads(&[[lo[i], lo[j], hi[j], hi[i]]]));
    }
    for i in 1..sides as usize - 1 {
        t.push([lo[0], lo[i], lo[i + 1]]);
        t.push([hi[0], hi[i], hi[i + 1]]);
    }
    flat(&format!("prism{sides}"), &t)
}

/// A UV sphere with smooth normals: `stacks` bands from pole to pole, `slices` around.
fn sphere(stacks: u32, slices: u32) -> Mesh {
    let r = 0.5f64;
    let mut m = Mesh {
        name: "sphere".into(),
        ..Mesh::default()
    };
    // Poles first, then the rings between them.
    m.positions.push([0.0, r as f32, 0.0]);
    m.positions.push([0.0, -r as f32, 0.0]);
    for s in 1..stacks {
        let theta = std::f64::consts::PI * s as f64 / stacks as f64;
        for k in 0..slices {
            let phi = std::f64::consts::TAU * k as f64 / slices as f64;
            m.positions.push(to_f32([
                r * theta.sin() * phi.cos(),
                r * theta.cos(),
                r * theta.sin() * phi.sin(),
            ]));
        }
    }
    m.normals = m
        .positions
        .iter()
        .map(|p| p.map(|x| x / r as f32))
        .collect();
    let at = |s: u32, k: u32| 2 + (s - 1) * slices + k % slices;
    // Counter-clockwise seen from outside: phi turns from +X towards +Z, which is clockwise seen
    // from +Y, so each face lists the next slice before the current one.
    for k in 0..slices {
        m.indices.extend([0, at(1, k + 1), at(1, k)]);
        m.indices
            .extend([1, at(stacks - 1, k), at(stacks - 1, k + 1)]);
    }
    for s in 1..stacks - 1 {
        for k in 0..slices {
            let (a, b, c, d) = (at(s, k), at(s, k + 1), at(s + 1, k + 1), at(s + 1, k));
            m.indices.extend([a, b, c, a, c, d]);
        }
    }
    m
}

/// The first `k` meshes of the sequence box, tetrahedron, octahedron, sphere, prism5, prism6, ...
pub fn meshes(k: u32) -> Vec<Mesh> {
    (0..k)
        .map(|i| match i {
            0 => cube(),
            1 => tetrahedron(),
            2 => octahedron(),
            3 => sphere(6, 10),
            _ => prism(i + 1),
        })
        .collect()
}

/// Half the side of the cube the instances fill: about 5 m between neighbours.
pub fn half_extent(count: u64) -> f64 {
    2.5 * (count.max(1) as f64).cbrt()
}

pub struct Written {
    /// Triangles traced: every instance's mesh counted once per instance.
    pub triangles: u64,
    /// Triangles stored: each mesh once.
    pub unique: u64,
    pub bytes: u64,
}

pub fn write(path: &Path, count: u64, k: u32, seed: u64) -> Result<Written> {
    if k == 0 {
        bail!("--meshes must be at least 1");
    }
    let meshes = meshes(k);
    let mut layout = gltf::Layout::default();
    let mut gltf_meshes = Vec::new();
    let mut materials = Vec::new();
    for (i, m) in meshes.iter().enumerate() {
        let n = m.positions.len() as u64;
        let p = layout.array(n, "VEC3", FLOAT, ARRAY_BUFFER, Some(m.bounds()));
        let nrm = layout.array(n, "VEC3", FLOAT, ARRAY_BUFFER, None);
        let idx = layout.array(
            m.indices.len() as u64,
            "SCALAR",
            UNSIGNED_INT,
            ELEMENT_ARRAY_BUFFER,
            None,
        );
        gltf_meshes.push(json!({
            "name": m.name,
            "primitives": [{
                "attributes": {"POSITION": p, "NORMAL": nrm},
                "indices": idx,
                "material": i,
                "mode": 4,
            }],
        }));
        // One colour a mesh, hues spread by the golden angle.
        let hue = (i as f64 * 0.618_034).fract();
        let [r, g, b] = crate::textures::hsv(hue, 0.55, 0.8);
        materials.push(json!({
            "name": format!("{}-material", m.name),
            "pbrMetallicRoughness": {
                "baseColorFactor": [round(r, 3), round(g, 3), round(b, 3), 1.0],
                "metallicFactor": 0.0,
                "roughnessFactor": 0.6,
            },
        }));
    }

    let mut doc = gltf::document("instances");
    let half = half_extent(count);
    let mut rng = Rng::new(seed);
    let mut triangles = 0;
    let nodes = doc["nodes"].as_array_mut().unwrap();
    nodes.reserve(count as usize + 2);
    for n in 0..count {
        let mesh = rng.below(k as u64) as usize;
        triangles += meshes[mesh].triangles();
        let t = [0, 1, 2].map(|_| round((2.0 * rng.unit() - 1.0) * half, 4));
        let r = random_rotation(&mut rng).map(|x| round(x, 7));
        let s = round(0.5 + rng.unit(), 4);
        nodes.push(json!({
            "name": format!("i{n}"),
            "mesh": mesh,
            "translation": t,
            "rotation": r,
            "scale": [s, s, s],
        }));
    }
    gltf::add_camera_and_light(&mut doc, [0.0; 3], half * 3f64.sqrt() * 0.8);
    gltf::all_nodes_in_scene(&mut doc);
    doc["meshes"] = json!(gltf_meshes);
    doc["materials"] = json!(materials);
    doc["accessors"] = json!(layout.accessors);
    doc["bufferViews"] = json!(layout.views);
    doc["buffers"] = json!([{"byteLength": layout.len}]);

    let bytes = gltf::write_glb(path, &doc, layout.len, |out: &mut dyn Write| {
        for m in &meshes {
            out.f32s(m.positions.as_flattened())?;
            out.f32s(m.normals.as_flattened())?;
            out.u32s(&m.indices)?;
        }
        Ok(())
    })?;
    Ok(Written {
        triangles,
        unique: meshes.iter().map(Mesh::triangles).sum(),
        bytes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed, outward-facing meshes: the signed volume from the triangles is positive and the
    /// normals point away from the centre.
    #[test]
    fn meshes_are_closed_and_face_outwards() {
        for m in meshes(8) {
            let p = |i: u32| m.positions[i as usize].map(|x| x as f64);
            let mut volume = 0.0;
            for t in m.indices.chunks(3) {
                let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
                volume += dot(a, cross(b, c)) / 6.0;
                let centroid = [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0);
                let face = cross(sub(b, a), sub(c, a));
                assert!(dot(face, centroid) > 0.0, "{}: an inward face", m.name);
            }
            assert!(volume > 0.05 && volume < 1.1, "{}: volume {volume}", m.name);
            for (q, n) in m.positions.iter().zip(&m.normals) {
                let d = dot(q.map(|x| x as f64), n.map(|x| x as f64));
                assert!(d > 0.0, "{}: an inward normal", m.name);
            }
        }
    }

    #[test]
    fn rotations_are_unit_quaternions() {
        let mut rng = Rng::new(7);
        for _ in 0..1000 {
            let q = random_rotation(&mut rng);
            let l: f64 = q.iter().map(|x| x * x).sum();
            assert!((l - 1.0).abs() < 1e-12);
        }
    }
}
