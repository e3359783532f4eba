//! Geometry helpers the built-in scenes share: a quad-by-quad mesh builder that winds each face
//! by the side it must face, and icospheres (inward for the furnace; outward, `sphere`, for tests
//! that place a ball). Apart so that the scenes read as what they place, not how it is wound.

use glam::{Mat4, Vec3};

use crate::scene::{Instance, Mesh, Primitive};

/// Collects quads into one mesh, orienting each by the direction its front face must point to, so
/// the scene code states intent ("faces into the box") instead of hand-ordered corners.
pub(super) struct MeshBuilder {
    name: String,
    mesh: Primitive,
}

impl MeshBuilder {
    pub(super) fn new(name: &str, material: u32) -> Self {
        Self {
            name: name.into(),
            mesh: Primitive {
                material,
                ..Primitive::default()
            },
        }
    }

    /// A planar quad from corners in cyclic order (either direction), wound so that its front
    /// face points to the side of `facing`.
    pub(super) fn quad(&mut self, corners: [Vec3; 4], facing: Vec3) -> &mut Self {
        let base = self.mesh.positions.len() as u32;
        self.mesh.positions.extend_from_slice(&corners);
        let normal = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
        let tris: [u32; 6] = if normal.dot(facing) >= 0.0 {
            [0, 1, 2, 0, 2, 3]
        } else {
            [0, 2, 1, 0, 3, 2]
        };
        self.mesh.indices.extend(tris.iter().map(|i| base + i));
        self
    }

    /// An axis-aligned square in the y = `y` plane, centred on the Y axis, facing up or down.
    pub(super) fn horizontal_square(&mut self, half: f32, y: f32, up: bool) -> &mut Self {
        let corners = [
            Vec3::new(-half, y, -half),
            Vec3::new(half, y, -half),
            Vec3::new(half, y, half),
            Vec3::new(-half, y, half),
        ];
        self.quad(corners, if up { Vec3::Y } else { -Vec3::Y })
    }

    /// A block standing on y = 0: its top outline (four corners in cyclic order) extruded down.
    /// Faces point out of the block; the bottom is left out, as it rests on the floor.
    pub(super) fn block(&mut self, top: [[f32; 2]; 4], height: f32) -> &mut Self {
        let up = |c: [f32; 2]| Vec3::new(c[0], height, c[1]);
        let down = |c: [f32; 2]| Vec3::new(c[0], 0.0, c[1]);
        let centre = top.iter().map(|&c| down(c)).sum::<Vec3>() / 4.0;
        self.quad(top.map(up), Vec3::Y);
        for i in 0..4 {
            let (a, b) = (top[i], top[(i + 1) % 4]);
            let side = [down(a), down(b), up(b), up(a)];
            let outward = (down(a) + down(b)) * 0.5 - centre;
            self.quad(side, outward);
        }
        self
    }

    pub(super) fn build(&mut self) -> Mesh {
        Mesh::single(&self.name, std::mem::take(&mut self.mesh))
    }
}

/// Meshes placed once each, untransformed.
pub(super) fn identity_instances(meshes: &[Mesh]) -> Vec<Instance> {
    (0..meshes.len() as u32)
        .map(|mesh| Instance {
            mesh,
            transform: Mat4::IDENTITY,
        })
        .collect()
}

/// A watertight icosphere (level 3: 1280 triangles) of radius 1 around the origin, every triangle
/// facing inward.
pub(super) fn inward_icosphere(levels: u32) -> (Vec<Vec3>, Vec<u32>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let faces: [[u32; 3]; 20] = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    // Orient by geometry rather than trusting the table's winding; subdivision then inherits it.
    let mut tris: Vec<[u32; 3]> = faces
        .iter()
        .map(|&[a, b, c]| {
            let (pa, pb, pc) = (
                positions[a as usize],
                positions[b as usize],
                positions[c as usize],
            );
            if (pb - pa).cross(pc - pa).dot(pa + pb + pc) > 0.0 {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect();
    for _ in 0..levels {
        // Shared midpoints keep the sphere watertight: both triangles of an edge get the same vertex.
        let mut midpoints = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push((positions[a as usize] + positions[b as usize]).normalize());
                positions.len() as u32 - 1
            })
        };
        tris = tris
            .iter()
            .flat_map(|&[a, b, c]| {
                let ab = midpoint(a, b, &mut positions);
                let bc = midpoint(b, c, &mut positions);
                let ca = midpoint(c, a, &mut positions);
                [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            })
            .collect();
    }
    (positions, tris.into_iter().flatten().collect())
}

/// A unit icosphere around the origin (level 3: 1280 triangles) facing outward, as a primitive
/// with per-vertex normals (the sphere's own) and `material`.
pub fn sphere(levels: u32, material: u32) -> Primitive {
    let (positions, mut indices) = inward_icosphere(levels);
    for t in indices.chunks_exact_mut(3) {
        t.swap(1, 2);
    }
    Primitive {
        normals: positions.clone(),
        positions,
        indices,
        material,
        ..Primitive::default()
    }
}
