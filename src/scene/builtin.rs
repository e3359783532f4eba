//! Built-in scenes: the Cornell box for looking at, two analytic scenes whose correct image is
//! known in closed form, for testing light transport, and a cloud of scattered instances for
//! the TLAS build's instance order.

use glam::{Mat4, Vec3};

use super::{Camera, Instance, Material, Mesh, Primitive, Scene};

/// The names `by_name` accepts.
pub const NAMES: &[&str] = &["cornell", "furnace", "lit_plane", "instances"];

/// A built-in scene by name; the parameterised ones get their documented defaults.
pub fn by_name(name: &str) -> Option<Scene> {
    match name {
        "cornell" => Some(cornell_box()),
        "furnace" => Some(furnace_sphere(1.0, 0.5)),
        "lit_plane" => Some(lit_plane(0.1, 1.0, 10.0, 0.8, true)),
        "instances" => Some(scattered_instances(100_000, 1)),
        _ => None,
    }
}

/// Collects quads into one mesh, orienting each by the direction its front face must point to, so
/// the scene code states intent ("faces into the box") instead of hand-ordered corners.
struct MeshBuilder {
    name: String,
    mesh: Primitive,
}

impl MeshBuilder {
    fn new(name: &str, material: u32) -> Self {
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
    fn quad(&mut self, corners: [Vec3; 4], facing: Vec3) -> &mut Self {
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
    fn horizontal_square(&mut self, half: f32, y: f32, up: bool) -> &mut Self {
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
    fn block(&mut self, top: [[f32; 2]; 4], height: f32) -> &mut Self {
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

    fn build(&mut self) -> Mesh {
        Mesh::single(&self.name, std::mem::take(&mut self.mesh))
    }
}

/// Meshes placed once each, untransformed.
fn identity_instances(meshes: &[Mesh]) -> Vec<Instance> {
    (0..meshes.len() as u32)
        .map(|mesh| Instance {
            mesh,
            transform: Mat4::IDENTITY,
        })
        .collect()
}

/// The Cornell box as a clean axis-aligned 1 m cube: x in [-0.5, 0.5], y in [0, 1], z in [-0.5, 0.5],
/// open towards +Z where the camera is. Red wall at x = -0.5 (the camera's left), green at x = +0.5.
/// The blocks are the measured Cornell ones (mm), turned to face the camera (the measured data
/// looks down +Z) and scaled by 1/555; the light is 0.25 m square, 1 mm below the ceiling.
pub fn cornell_box() -> Scene {
    const HALF: f32 = 0.5;
    const HEIGHT: f32 = 1.0;
    // Measured Cornell data: x across (red side large), z into the box. Rotating it by 180 degrees
    // about Y keeps handedness (and so winding) and puts the red wall on the left.
    let cornell = |x: f32, z: f32| [(278.0 - x) / 555.0, (279.6 - z) / 555.0];

    let (lo, hi) = (-HALF, HALF);
    let white = MeshBuilder::new("white", 0)
        .quad(
            [
                Vec3::new(lo, 0.0, lo),
                Vec3::new(hi, 0.0, lo),
                Vec3::new(hi, 0.0, hi),
                Vec3::new(lo, 0.0, hi),
            ],
            Vec3::Y,
        )
        .quad(
            [
                Vec3::new(lo, HEIGHT, lo),
                Vec3::new(hi, HEIGHT, lo),
                Vec3::new(hi, HEIGHT, hi),
                Vec3::new(lo, HEIGHT, hi),
            ],
            -Vec3::Y,
        )
        .quad(
            [
                Vec3::new(lo, 0.0, lo),
                Vec3::new(hi, 0.0, lo),
                Vec3::new(hi, HEIGHT, lo),
                Vec3::new(lo, HEIGHT, lo),
            ],
            Vec3::Z,
        )
        .block(
            [
                cornell(130.0, 65.0),
                cornell(82.0, 225.0),
                cornell(240.0, 272.0),
                cornell(290.0, 114.0),
            ],
            165.0 / 555.0,
        )
        .block(
            [
                cornell(423.0, 247.0),
                cornell(265.0, 296.0),
                cornell(314.0, 456.0),
                cornell(472.0, 406.0),
            ],
            330.0 / 555.0,
        )
        .build();
    let wall = |x: f32| {
        [
            Vec3::new(x, 0.0, lo),
            Vec3::new(x, 0.0, hi),
            Vec3::new(x, HEIGHT, hi),
            Vec3::new(x, HEIGHT, lo),
        ]
    };
    let red = MeshBuilder::new("red", 1).quad(wall(lo), Vec3::X).build();
    let green = MeshBuilder::new("green", 2)
        .quad(wall(hi), -Vec3::X)
        .build();
    // 1 mm below the ceiling so the two never z-fight; one-sided, so it must face down.
    let light = MeshBuilder::new("light", 3)
        .horizontal_square(0.125, HEIGHT - 0.001, false)
        .build();

    let meshes = vec![white, red, green, light];
    let instances = identity_instances(&meshes);
    // The measured camera: 35 mm lens on a 25 mm film, 800 mm in front of the opening.
    let yfov = 2.0 * (12.5f32 / 35.0).atan();
    Scene::new(
        "cornell",
        meshes,
        vec![
            Material::diffuse("white", Vec3::splat(0.73)),
            Material::diffuse("red", Vec3::new(0.63, 0.065, 0.05)),
            Material::diffuse("green", Vec3::new(0.14, 0.45, 0.091)),
            Material::emitter("light", Vec3::splat(0.78), Vec3::new(17.0, 12.0, 4.0)),
        ],
        instances,
        Camera::look_at(
            Vec3::new(0.0, 0.5 * HEIGHT, HALF + 800.0 / 555.0),
            Vec3::new(0.0, 0.5 * HEIGHT, 0.0),
            yfov,
        ),
    )
}

/// A watertight icosphere (level 3: 1280 triangles) of radius 1 around the origin, every triangle
/// facing inward.
fn inward_icosphere(levels: u32) -> (Vec<Vec3>, Vec<u32>) {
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

/// The furnace test: from inside a closed sphere whose surface emits `emission` and reflects with
/// `albedo`, every pixel converges to emission / (1 - albedo) (emission (1 - albedo^(d+1)) / (1 - albedo)
/// at path depth d), whatever the geometry's tessellation.
pub fn furnace_sphere(emission: f32, albedo: f32) -> Scene {
    let (positions, indices) = inward_icosphere(3);
    let mesh = Mesh::single(
        "sphere",
        Primitive {
            positions,
            indices,
            material: 0,
            ..Primitive::default()
        },
    );
    let meshes = vec![mesh];
    Scene::new(
        "furnace",
        meshes.clone(),
        vec![Material::emitter(
            "furnace",
            Vec3::splat(albedo),
            Vec3::splat(emission),
        )],
        identity_instances(&meshes),
        Camera::look_at(Vec3::ZERO, -Vec3::Z, 90f32.to_radians()),
    )
}

/// A 20 m diffuse floor at y = 0 under a square light of side 2 `light_half_size`, centred at
/// height `height` and facing down (or up, which must leave the floor black: emission is
/// one-sided). The camera sits between them looking straight down with a 0.5 degree field of view,
/// so every pixel sees the floor near the origin, whose radiance is
/// albedo / PI * square_light_irradiance(light_half_size, height, radiance).
pub fn lit_plane(
    light_half_size: f32,
    height: f32,
    radiance: f32,
    albedo: f32,
    light_faces_down: bool,
) -> Scene {
    let floor = MeshBuilder::new("floor", 0)
        .horizontal_square(10.0, 0.0, true)
        .build();
    let light = MeshBuilder::new("light", 1)
        .horizontal_square(light_half_size, height, !light_faces_down)
        .build();
    let meshes = vec![floor, light];
    let instances = identity_instances(&meshes);
    Scene::new(
        "lit_plane",
        meshes,
        vec![
            Material::diffuse("floor", Vec3::splat(albedo)),
            Material::emitter("light", Vec3::ZERO, Vec3::splat(radiance)),
        ],
        instances,
        Camera::look_at(
            Vec3::new(0.0, 0.5 * height, 0.0),
            Vec3::ZERO,
            0.5f32.to_radians(),
        ),
    )
}

/// Irradiance directly below the centre of a uniformly emitting square (radiance L, half side s)
/// parallel to the receiver at distance h.
///
/// The square is four a x a corner rectangles (a = s). The form factor from a point under the corner
/// of an a x b rectangle to it is
///
/// ```text
/// F = 1/(2 PI) [A/sqrt(1+A^2) atan(B/sqrt(1+A^2)) + B/sqrt(1+B^2) atan(A/sqrt(1+B^2))]
/// ```
///
/// with A = a/h, B = b/h; with A = B = X that is X/sqrt(1+X^2) atan(X/sqrt(1+X^2)) / PI.
/// Irradiance is PI L times the summed form factors, E = 4 L X/sqrt(1+X^2) atan(X/sqrt(1+X^2)),
/// which tends to L (2s)^2 / h^2 for a small light.
pub fn square_light_irradiance(half_size: f32, height: f32, radiance: f32) -> f32 {
    let x = f64::from(half_size) / f64::from(height);
    let k = x / (1.0 + x * x).sqrt();
    (4.0 * f64::from(radiance) * k * k.atan()) as f32
}

/// `count` small tetrahedra (4 triangles each) at random positions, orientations and sizes in
/// a 2 m cube, listed in random order, under a uniform white sky. Four meshes, each with its own
/// colour, are placed in turn, so an instance that found another's geometry row would show the
/// wrong colour and shape. Lavapipe builds the TLAS in the order it is given: in this scene's
/// own order, each node's box spans the whole cloud (render/scene_gpu.rs sorts it first).
pub fn scattered_instances(count: u32, seed: u64) -> Scene {
    let colours = [
        Vec3::new(0.8, 0.2, 0.15),
        Vec3::new(0.2, 0.7, 0.25),
        Vec3::new(0.2, 0.3, 0.85),
        Vec3::new(0.85, 0.8, 0.7),
    ];
    let corners = [
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(1.0, -1.0, -1.0),
        Vec3::new(-1.0, 1.0, -1.0),
        Vec3::new(-1.0, -1.0, 1.0),
    ];
    let meshes: Vec<Mesh> = (0..colours.len() as u32)
        .map(|m| {
            // Each mesh its own shape too: stretched along a different axis.
            let stretch = Vec3::ONE + Vec3::AXES[m as usize % 3] * (m as f32 * 0.5);
            let positions: Vec<Vec3> = corners.iter().map(|&c| c * stretch).collect();
            // Faces wound outward (counter-clockwise seen from outside).
            let indices = vec![0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2];
            Mesh::single(
                &format!("tetrahedron {m}"),
                Primitive {
                    positions,
                    indices,
                    material: m,
                    ..Primitive::default()
                },
            )
        })
        .collect();
    let materials = colours
        .iter()
        .enumerate()
        .map(|(i, &c)| Material::diffuse(&format!("colour {i}"), c))
        .collect();
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    // Scale so the cloud's density stays about the same whatever the count.
    let size = 0.6 / (count.max(1) as f32).cbrt();
    let instances = (0..count)
        .map(|i| {
            let position = Vec3::new(next(), next(), next()) * 2.0 - Vec3::ONE;
            let axis = (Vec3::new(next(), next(), next()) - 0.5).normalize_or(Vec3::Y);
            let rotation = glam::Quat::from_axis_angle(axis, next() * std::f32::consts::TAU);
            let scale = Vec3::splat(size * (0.5 + next()));
            Instance {
                mesh: i % colours.len() as u32,
                transform: Mat4::from_scale_rotation_translation(scale, rotation, position),
            }
        })
        .collect();
    let mut scene = Scene::new(
        "instances",
        meshes,
        materials,
        instances,
        Camera::look_at(Vec3::new(0.0, 0.4, 3.2), Vec3::ZERO, 45f32.to_radians()),
    );
    scene.environment = super::Environment::Uniform(Vec3::ONE);
    scene
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::lights::LightSet;
    use std::collections::HashMap;

    fn triangles(scene: &Scene, mesh: usize) -> Vec<[Vec3; 3]> {
        let m = &scene.meshes[mesh].primitives[0];
        (0..m.triangle_count()).map(|t| m.triangle(t)).collect()
    }

    fn normal(t: &[Vec3; 3]) -> Vec3 {
        (t[1] - t[0]).cross(t[2] - t[0]).normalize()
    }

    fn centroid(t: &[Vec3; 3]) -> Vec3 {
        (t[0] + t[1] + t[2]) / 3.0
    }

    #[test]
    fn every_builtin_validates() {
        for name in NAMES {
            let scene = by_name(name).unwrap_or_else(|| panic!("{name} is listed but unknown"));
            assert_eq!(scene.name, *name);
            scene.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        assert!(by_name("nope").is_none());
        for light_faces_down in [true, false] {
            lit_plane(0.5, 2.0, 3.0, 0.5, light_faces_down)
                .validate()
                .unwrap();
        }
        furnace_sphere(0.0, 0.9).validate().unwrap();
    }

    #[test]
    fn cornell_walls_face_into_the_box_and_the_light_faces_down() {
        let s = cornell_box();
        let inside = Vec3::new(0.0, 0.5, 0.0);
        // White mesh: floor, ceiling, back wall (6 triangles) then the blocks.
        let white = triangles(&s, 0);
        for t in &white[..6] {
            assert!(
                normal(t).dot(inside - centroid(t)) > 0.0,
                "white wall triangle faces out: {t:?}"
            );
        }
        // The blocks' faces point away from the block they belong to (5 quads each).
        for (block, tris) in white[6..].chunks(10).enumerate() {
            let c = tris.iter().map(centroid).sum::<Vec3>() / tris.len() as f32;
            for t in tris {
                assert!(
                    normal(t).dot(centroid(t) - c) > 0.0,
                    "block {block} face points inward: {t:?}"
                );
            }
        }
        for t in triangles(&s, 1) {
            assert!(
                normal(&t).abs_diff_eq(Vec3::X, 1e-6) && t[0].x == -0.5,
                "red is the left wall"
            );
        }
        for t in triangles(&s, 2) {
            assert!(
                normal(&t).abs_diff_eq(-Vec3::X, 1e-6) && t[0].x == 0.5,
                "green is the right wall"
            );
        }
        for t in triangles(&s, 3) {
            assert!(normal(&t).abs_diff_eq(-Vec3::Y, 1e-6));
            assert!(t
                .iter()
                .all(|p| (p.y - 0.999).abs() < 1e-6 && p.x.abs() <= 0.125 && p.z.abs() <= 0.125));
        }
        let lights = LightSet::collect(&s);
        assert_eq!(lights.geometry_offset, [u32::MAX, u32::MAX, u32::MAX, 0]);
        assert!((lights.triangles.iter().map(|t| t.area).sum::<f32>() - 0.0625).abs() < 1e-6);
    }

    #[test]
    fn cornell_blocks_stand_inside_the_box() {
        let s = cornell_box();
        let white = &s.meshes[0].primitives[0];
        for p in &white.positions {
            assert!(p.x.abs() <= 0.5 && p.z.abs() <= 0.5 && (0.0..=1.0).contains(&p.y));
        }
        // Short block on the camera's right and in front, tall block left and behind, as in the photo.
        let block_centre = |b: usize| {
            let tris = &triangles(&s, 0)[6 + 10 * b..16 + 10 * b];
            tris.iter().map(centroid).sum::<Vec3>() / 10.0
        };
        let (short, tall) = (block_centre(0), block_centre(1));
        assert!(short.x > 0.0 && short.z > 0.0, "short block at {short}");
        assert!(tall.x < 0.0 && tall.z < 0.0, "tall block at {tall}");
    }

    #[test]
    fn cornell_camera_sees_the_whole_box() {
        let s = cornell_box();
        assert!((s.camera.yfov().to_degrees() - 39.3).abs() < 0.05);
        let view = s.camera.transform.inverse();
        let tan = (0.5 * s.camera.yfov()).tan();
        for x in [-0.5, 0.5] {
            for y in [0.0, 1.0] {
                for z in [-0.5, 0.5] {
                    let p = view.transform_point3(Vec3::new(x, y, z));
                    assert!(p.z < 0.0, "corner behind the camera");
                    // A square image: the horizontal field of view equals the vertical one.
                    assert!(
                        p.x.abs() / -p.z <= tan && p.y.abs() / -p.z <= tan,
                        "corner ({x},{y},{z}) out of view"
                    );
                }
            }
        }
        // Looking down -Z, +X to the right.
        assert!(s
            .camera
            .transform
            .transform_vector3(-Vec3::Z)
            .abs_diff_eq(-Vec3::Z, 1e-6));
        assert!(s
            .camera
            .transform
            .transform_vector3(Vec3::X)
            .abs_diff_eq(Vec3::X, 1e-6));
    }

    #[test]
    fn furnace_sphere_is_closed_and_faces_inward() {
        let s = furnace_sphere(1.0, 0.5);
        let m = &s.meshes[0].primitives[0];
        assert_eq!(m.triangle_count(), 1280);
        for p in &m.positions {
            assert!((p.length() - 1.0).abs() < 1e-6);
        }
        for t in triangles(&s, 0) {
            assert!(
                normal(&t).dot(centroid(&t)) < 0.0,
                "triangle faces outward: {t:?}"
            );
        }
        // Closed and consistently wound: every directed edge once, its reverse exactly once.
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for t in m.indices.chunks_exact(3) {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *edges.entry((a, b)).or_default() += 1;
            }
        }
        for (&(a, b), &n) in &edges {
            assert_eq!(n, 1, "edge {a}->{b} used {n} times");
            assert_eq!(
                edges.get(&(b, a)),
                Some(&1),
                "edge {a}->{b} has no opposite"
            );
        }
        assert_eq!(edges.len(), 3 * 1280);
        // Euler characteristic of a sphere.
        assert_eq!(
            m.positions.len() as i64 - (edges.len() / 2) as i64 + 1280,
            2
        );

        let lights = LightSet::collect(&s);
        assert_eq!(lights.triangles.len(), 1280);
        assert!(s
            .camera
            .transform
            .transform_point3(Vec3::ZERO)
            .abs_diff_eq(Vec3::ZERO, 1e-6));
        assert!((s.camera.yfov() - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn lit_plane_geometry_and_camera() {
        for down in [true, false] {
            let s = lit_plane(0.1, 1.0, 10.0, 0.8, down);
            for t in triangles(&s, 0) {
                assert!(normal(&t).abs_diff_eq(Vec3::Y, 1e-6) && t.iter().all(|p| p.y == 0.0));
            }
            let want = if down { -Vec3::Y } else { Vec3::Y };
            for t in triangles(&s, 1) {
                assert!(normal(&t).abs_diff_eq(want, 1e-6) && t.iter().all(|p| p.y == 1.0));
            }
            let lights = LightSet::collect(&s);
            assert!((lights.triangles.iter().map(|t| t.area).sum::<f32>() - 0.04).abs() < 1e-6);
            let eye = s.camera.transform.transform_point3(Vec3::ZERO);
            assert!(eye.abs_diff_eq(Vec3::new(0.0, 0.5, 0.0), 1e-6));
            assert!(s
                .camera
                .transform
                .transform_vector3(-Vec3::Z)
                .abs_diff_eq(-Vec3::Y, 1e-6));
        }
    }

    /// Midpoint-rule integral of L cos cos / r^2 over the square, both cosines being h / r.
    fn brute_force_irradiance(half: f64, h: f64, radiance: f64) -> f64 {
        let n = 1000;
        let d = 2.0 * half / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            let x = -half + (i as f64 + 0.5) * d;
            for j in 0..n {
                let z = -half + (j as f64 + 0.5) * d;
                let r2 = x * x + z * z + h * h;
                sum += h * h / (r2 * r2);
            }
        }
        radiance * sum * d * d
    }

    #[test]
    fn square_light_irradiance_matches_integration() {
        for (half, h, l) in [
            (0.1, 1.0, 10.0),
            (1.0, 1.0, 1.0),
            (3.0, 0.5, 2.0),
            (0.5, 2.0, 7.0),
        ] {
            let closed = f64::from(square_light_irradiance(half as f32, h as f32, l as f32));
            let numeric = brute_force_irradiance(half, h, l);
            assert!(
                (closed - numeric).abs() < 1e-5 * numeric,
                "s={half} h={h}: {closed} vs {numeric}"
            );
        }
        // Small-light limit: E -> L A / h^2.
        let (half, h, l) = (1e-3f32, 1.0f32, 5.0f32);
        let limit = l * (2.0 * half).powi(2) / (h * h);
        assert!((square_light_irradiance(half, h, l) - limit).abs() < 1e-5 * limit);
        // An infinite plane of radiance L gives E = PI L.
        assert!((square_light_irradiance(1e6, 1.0, 1.0) - std::f32::consts::PI).abs() < 1e-5);
    }
}
