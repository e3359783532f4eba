//! The Cornell box, the scene for looking at: the measured room and blocks in a 1 m cube.

use glam::Vec3;

use super::mesh::{identity_instances, MeshBuilder};
use crate::scene::{Camera, Material, Scene};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::builtin::tests::{centroid, normal, triangles};
    use crate::scene::lights::LightSet;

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
}
