//! One mesh of about N unique triangles: a grid over a 100 m square, displaced by a sum of sines,
//! with the sines' analytic normals. Rows of cells run along +X, rows follow each other along +Z,
//! two triangles a cell, so the index order is the grid's (spatially coherent, unsorted).
//!
//! The arrays are streamed: one pass over the vertices finds the height range (POSITION's
//! min/max must precede the data in the JSON), then positions, normals and indices are computed
//! and written in turn, so memory stays flat whatever N is.

use crate::gltf::{self, WriteLe, ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, FLOAT, UNSIGNED_INT};
use anyhow::{bail, Result};
use serde_json::json;
use std::io::{self, Write};
use std::path::Path;

/// Side of the square, metres.
pub const SIZE: f64 = 100.0;

/// (amplitude m, wavelength m, direction radians, phase radians) of each sine.
const WAVES: [(f64, f64, f64, f64); 5] = [
    (5.0, 70.0, 0.3, 0.0),
    (2.5, 31.0, 1.9, 1.0),
    (1.2, 13.0, -0.7, 2.0),
    (0.5, 5.3, 2.6, 0.5),
    (0.2, 1.9, 0.9, 4.0),
];

/// The surface's height at (x, z) and its gradient (dh/dx, dh/dz).
pub fn height(x: f64, z: f64) -> (f64, f64, f64) {
    let (mut h, mut dx, mut dz) = (0.0, 0.0, 0.0);
    for (a, wavelength, dir, phase) in WAVES {
        let k = std::f64::consts::TAU / wavelength;
        let (kx, kz) = (k * dir.cos(), k * dir.sin());
        let (s, c) = (kx * x + kz * z + phase).sin_cos();
        h += a * s;
        dx += a * kx * c;
        dz += a * kz * c;
    }
    (h, dx, dz)
}

/// Cells along X and Z for about `triangles` triangles (two a cell): a grid within 10% of
/// square whose 2 nx nz comes nearest the target.
pub fn grid(triangles: u64) -> (u64, u64) {
    let cells = (triangles / 2).max(1);
    let side = (cells as f64).sqrt();
    let lo = ((side * 0.9).floor() as u64).max(1);
    let hi = ((side * 1.1).ceil() as u64).max(lo);
    (lo..=hi)
        .map(|nx| (nx, ((cells as f64 / nx as f64).round() as u64).max(1)))
        .min_by_key(|&(nx, nz)| (nx * nz).abs_diff(cells))
        .unwrap()
}

struct Grid {
    nx: u64,
    nz: u64,
}

impl Grid {
    fn vertices(&self) -> u64 {
        (self.nx + 1) * (self.nz + 1)
    }
    fn triangles(&self) -> u64 {
        2 * self.nx * self.nz
    }
    /// Vertex (i, j)'s x and z: the square spans [-SIZE/2, SIZE/2] along the longer side.
    fn xz(&self, i: u64, j: u64) -> (f64, f64) {
        let step = SIZE / self.nx.max(self.nz) as f64;
        (
            (i as f64 - self.nx as f64 / 2.0) * step,
            (j as f64 - self.nz as f64 / 2.0) * step,
        )
    }
    fn each_vertex(&self, mut f: impl FnMut(f64, f64) -> io::Result<()>) -> io::Result<()> {
        for j in 0..=self.nz {
            for i in 0..=self.nx {
                let (x, z) = self.xz(i, j);
                f(x, z)?;
            }
        }
        Ok(())
    }
}

/// What was written, for the summary line.
pub struct Written {
    pub triangles: u64,
    pub vertices: u64,
    pub bytes: u64,
}

pub fn write(path: &Path, triangles: u64) -> Result<Written> {
    let (nx, nz) = grid(triangles);
    let g = Grid { nx, nz };
    if g.vertices() > u32::MAX as u64 {
        bail!("{} vertices: more than u32 indices address", g.vertices());
    }
    // Pass 1: the height range, computed as the data will be (in f32).
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    g.each_vertex(|x, z| {
        let y = height(x, z).0 as f32;
        lo = lo.min(y);
        hi = hi.max(y);
        Ok(())
    })?;
    let (x0, z0) = g.xz(0, 0);
    let (x1, z1) = g.xz(nx, nz);
    let min = [x0 as f32, lo, z0 as f32];
    let max = [x1 as f32, hi, z1 as f32];

    let mut layout = gltf::Layout::default();
    let positions = layout.array(g.vertices(), "VEC3", FLOAT, ARRAY_BUFFER, Some((min, max)));
    let normals = layout.array(g.vertices(), "VEC3", FLOAT, ARRAY_BUFFER, None);
    let indices = layout.array(
        3 * g.triangles(),
        "SCALAR",
        UNSIGNED_INT,
        ELEMENT_ARRAY_BUFFER,
        None,
    );

    let mut doc = gltf::document("heightfield");
    doc["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "heightfield", "mesh": 0}));
    doc["meshes"] = json!([{
        "name": "heightfield",
        "primitives": [{
            "attributes": {"POSITION": positions, "NORMAL": normals},
            "indices": indices,
            "material": 0,
            "mode": 4,
        }],
    }]);
    doc["materials"] = json!([{
        "name": "grey",
        "pbrMetallicRoughness": {
            "baseColorFactor": [0.5, 0.5, 0.5, 1.0],
            "metallicFactor": 0.0,
            "roughnessFactor": 0.7,
        },
    }]);
    // The camera frames the square's bounding sphere.
    let half = [(x1 - x0) / 2.0, (hi - lo) as f64 / 2.0, (z1 - z0) / 2.0];
    let radius = (half[0] * half[0] + half[1] * half[1] + half[2] * half[2]).sqrt();
    let center = [0.0, (hi + lo) as f64 / 2.0, 0.0];
    gltf::add_camera_and_light(&mut doc, center, radius * 0.85);
    gltf::all_nodes_in_scene(&mut doc);
    doc["accessors"] = json!(layout.accessors);
    doc["bufferViews"] = json!(layout.views);
    doc["buffers"] = json!([{"byteLength": layout.len}]);

    let bytes = gltf::write_glb(path, &doc, layout.len, |out: &mut dyn Write| {
        g.each_vertex(|x, z| out.f32s(&[x as f32, height(x, z).0 as f32, z as f32]))?;
        g.each_vertex(|x, z| {
            let (_, dx, dz) = height(x, z);
            let l = (dx * dx + 1.0 + dz * dz).sqrt();
            out.f32s(&[(-dx / l) as f32, (1.0 / l) as f32, (-dz / l) as f32])
        })?;
        // Counter-clockwise seen from +Y: (v, v + row, v + 1) and (v + 1, v + row, v + row + 1).
        let row = (nx + 1) as u32;
        for j in 0..nz as u32 {
            for i in 0..nx as u32 {
                let v = j * row + i;
                out.u32s(&[v, v + row, v + 1, v + 1, v + row, v + row + 1])?;
            }
        }
        Ok(())
    })?;
    Ok(Written {
        triangles: g.triangles(),
        vertices: g.vertices(),
        bytes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_gives_the_triangle_count_within_one_percent() {
        for n in [
            1_000u64, 12_345, 1_000_000, 4_000_000, 16_000_000, 33_554_432,
        ] {
            let (nx, nz) = grid(n);
            let t = 2 * nx * nz;
            let err = (t as f64 - n as f64).abs() / n as f64;
            assert!(err < 0.01, "{n}: {nx} x {nz} cells give {t} triangles");
        }
        assert_eq!(grid(0), (1, 1));
    }

    #[test]
    fn normals_are_the_gradient_of_the_height() {
        let (x, z, e) = (3.7, -12.1, 1e-5);
        let (_, dx, dz) = height(x, z);
        let fx = (height(x + e, z).0 - height(x - e, z).0) / (2.0 * e);
        let fz = (height(x, z + e).0 - height(x, z - e).0) / (2.0 * e);
        assert!((dx - fx).abs() < 1e-6 && (dz - fz).abs() < 1e-6);
    }
}
