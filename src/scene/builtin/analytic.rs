//! The two scenes whose correct image is known in closed form, for testing light transport: the
//! furnace (inside an emitting, reflecting sphere) and a floor under a square light, with the
//! closed-form irradiance the latter is checked against.

use glam::Vec3;

use super::mesh::{identity_instances, inward_icosphere, MeshBuilder};
use crate::scene::{Camera, Material, Mesh, Primitive, Scene};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::builtin::tests::{centroid, normal, triangles};
    use crate::scene::lights::LightSet;
    use std::collections::HashMap;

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
