//! Built-in scenes: the Cornell box for looking at, two analytic scenes whose correct image is
//! known in closed form, for testing light transport, and a cloud of scattered instances for
//! the TLAS build's instance order.
//!
//! One file per scene family (`cornell`, `analytic`, `instances`), the geometry helpers they share
//! in `mesh`, and here the registry of names that `--scene` accepts.

mod analytic;
mod cornell;
mod instances;
mod mesh;

pub use analytic::{furnace_sphere, lit_plane, square_light_irradiance};
pub use cornell::cornell_box;
pub use instances::scattered_instances;
pub use mesh::sphere;

use super::Scene;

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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    pub(super) fn triangles(scene: &Scene, mesh: usize) -> Vec<[Vec3; 3]> {
        let m = &scene.meshes[mesh].primitives[0];
        (0..m.triangle_count()).map(|t| m.triangle(t)).collect()
    }

    pub(super) fn normal(t: &[Vec3; 3]) -> Vec3 {
        (t[1] - t[0]).cross(t[2] - t[0]).normalize()
    }

    pub(super) fn centroid(t: &[Vec3; 3]) -> Vec3 {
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
}
