//! A cloud of scattered instances, for the TLAS build's instance order: its own order is the
//! worst case for a builder that keeps the order it is given.

use glam::{Mat4, Vec3};

use crate::scene::{Camera, Environment, Instance, Material, Mesh, Primitive, Scene};

/// `count` small tetrahedra (4 triangles each) at random positions, orientations and sizes in
/// a 2 m cube, listed in random order, under a uniform white sky. Four meshes, each with its own
/// colour, are placed in turn, so an instance that found another's geometry row would show the
/// wrong colour and shape. Lavapipe builds the TLAS in the order it is given: in this scene's
/// own order, each node's box spans the whole cloud (render/scene_gpu/instance_order.rs sorts it first).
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
    scene.environment = Environment::Uniform(Vec3::ONE);
    scene
}
