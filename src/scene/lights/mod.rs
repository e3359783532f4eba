//! Every light of a scene for next-event estimation on the GPU: the emissive triangles in world
//! space, the punctual lights and the environment, with what each of the three light samplers
//! (`--light-sampler bvh|power|uniform`, lib/lights.glsl) reads.
//!
//! The light set (here) lists every light in the order of the GPU light table and weighs each by
//! power; `triangles` extracts the emissive triangles from the scene, `alias` builds the table
//! that picks among the weights (`power`), and `bvh` the tree over the local lights (`bvh`).

mod alias;
pub mod bvh;
mod triangles;

pub use alias::{alias_column, AliasTable};
pub use bvh::{LightBounds, LightBvh};
pub use triangles::LightTriangle;

use std::f32::consts::PI;

use glam::Vec3;

use super::{PunctualKind, PunctualLight, Scene};
use triangles::emissive_triangles;

/// Rec.709 / sRGB luminance of a linear colour.
pub fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

/// Luminance for light selection; Rec.709 weights are positive, so the fallback only guards a
/// colour whose luminance cancels out.
fn selection_luminance(c: Vec3) -> f32 {
    let l = luminance(c);
    if l <= 0.0 && c.max_element() > 0.0 {
        c.max_element()
    } else {
        l.max(0.0)
    }
}

/// What one entry of the GPU light table is. The numbers are the shader's (lib/lights.glsl).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightKind {
    Triangle = 0,
    Point = 1,
    Spot = 2,
    Directional = 3,
    Environment = 4,
}

/// Every light of a scene, in the order of the GPU light table: emissive triangles, point and spot
/// lights, then the infinite lights (directional lights and the environment), so that the BVH
/// sampler finds the infinite lights as one range. One alias table picks among all of them by
/// power; the BVH covers the local lights (those before `infinite_first`).
#[derive(Clone, Debug)]
pub struct LightSet {
    pub triangles: Vec<LightTriangle>,
    /// The scene's punctual lights, point and spot before directional (each group in the
    /// scene's order).
    pub punctual: Vec<PunctualLight>,
    /// Index of the environment's entry, when the scene has one that emits.
    pub environment: Option<u32>,
    /// None when nothing emits any power.
    pub table: Option<AliasTable>,
    /// Per GPU geometry row (instances in order, each mesh's primitives in order): the light index
    /// of the row's triangle 0, or u32::MAX if it does not emit. A hit on an emissive triangle
    /// finds its light as geometry_offset[row] + primitive_id, which is why every triangle of an
    /// emissive primitive is listed, zero-area ones included (with weight 0).
    pub geometry_offset: Vec<u32>,
    /// Sum of the entries' powers.
    pub total_power: f32,
    /// The first infinite light's index: every light before it is in `bvh`.
    pub infinite_first: u32,
    /// The local lights' share of `total_power`: the BVH sampler descends the tree with this
    /// probability and picks an infinite light by its power otherwise, so that an infinite
    /// light's pmf is the same under `bvh` as under `power`.
    pub tree_share: f32,
    pub bvh: LightBvh,
    /// Radius of the scene's bounding sphere: directional and environment light power is the flux
    /// through a disc of this radius.
    pub scene_radius: f32,
    pub scene_centre: Vec3,
}

/// Flux through a disc of radius r from irradiance e: the power of a distant light for selection.
fn distant_power(e: f32, r: f32) -> f32 {
    PI * r * r * e
}

impl LightSet {
    pub fn len(&self) -> usize {
        self.triangles.len() + self.punctual.len() + usize::from(self.environment.is_some())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn collect(scene: &Scene) -> LightSet {
        let (lo, hi) = scene.bounds().unwrap_or((Vec3::ZERO, Vec3::ZERO));
        let scene_centre = 0.5 * (lo + hi);
        let scene_radius = (0.5 * (hi - lo).length()).max(1e-3);

        let (triangles, geometry_offset) = emissive_triangles(scene);
        let mut punctual = scene.lights.clone();
        punctual.sort_by_key(|l| l.kind == PunctualKind::Directional);

        let mut weights: Vec<f32> = triangles.iter().map(LightTriangle::power).collect();
        let mut bounds: Vec<LightBounds> = triangles.iter().map(LightBounds::triangle).collect();
        for l in &punctual {
            let i = selection_luminance(l.intensity);
            bounds.extend(LightBounds::punctual(l, i));
            weights.push(match l.kind {
                PunctualKind::Point => 4.0 * PI * i,
                // The cone's solid angle, counting the smooth falloff as half in (pbrt's estimate).
                PunctualKind::Spot {
                    inner_cone,
                    outer_cone,
                } => 2.0 * PI * (1.0 - 0.5 * (inner_cone.cos() + outer_cone.cos())) * i,
                PunctualKind::Directional => distant_power(i, scene_radius),
            });
        }
        let mut environment = None;
        let env_mean = selection_luminance(scene.environment.mean_radiance());
        if env_mean > 0.0 {
            environment = Some(weights.len() as u32);
            // Irradiance from a uniform sky is PI L on each side; pbrt counts the whole sphere.
            weights.push(distant_power(4.0 * PI * env_mean, scene_radius));
        }
        let total = weights.iter().map(|&w| f64::from(w)).sum::<f64>();
        let local = weights[..bounds.len()]
            .iter()
            .map(|&w| f64::from(w))
            .sum::<f64>();
        LightSet {
            table: AliasTable::new(&weights),
            triangles,
            punctual,
            environment,
            geometry_offset,
            total_power: total as f32,
            infinite_first: bounds.len() as u32,
            tree_share: if total > 0.0 {
                (local / total) as f32
            } else {
                0.0
            },
            bvh: LightBvh::build(&bounds),
            scene_radius,
            scene_centre,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Camera, Instance, Material, Mesh, Primitive};
    use glam::Mat4;

    /// A quad in the y = 0 plane, corners +-hx and +-hz, facing -Y if `down` else +Y.
    fn quad(name: &str, hx: f32, hz: f32, down: bool, material: u32) -> Mesh {
        let positions = vec![
            Vec3::new(-hx, 0.0, -hz),
            Vec3::new(hx, 0.0, -hz),
            Vec3::new(hx, 0.0, hz),
            Vec3::new(-hx, 0.0, hz),
        ];
        // Seen from +Y, (-x,-z) -> (-x,+z) -> (+x,+z) is counter-clockwise.
        let indices = if down {
            vec![0, 1, 2, 0, 2, 3]
        } else {
            vec![0, 3, 2, 0, 2, 1]
        };
        Mesh::single(
            name,
            Primitive {
                positions,
                indices,
                material,
                ..Primitive::default()
            },
        )
    }

    fn scene(meshes: Vec<Mesh>, materials: Vec<Material>, instances: Vec<Instance>) -> Scene {
        Scene::new(
            "test",
            meshes,
            materials,
            instances,
            Camera::look_at(Vec3::new(0.0, 1.0, 5.0), Vec3::ZERO, 0.7),
        )
    }

    #[test]
    fn two_quads_pmf_follows_power_and_offsets_index_instances() {
        let small = Vec3::new(1.0, 2.0, 3.0);
        let big = Vec3::new(0.5, 0.5, 0.5);
        let s = scene(
            vec![
                quad("floor", 5.0, 5.0, false, 0),
                quad("small", 0.1, 0.1, true, 1),
                quad("big", 0.5, 0.25, true, 2),
            ],
            vec![
                Material::diffuse("white", Vec3::splat(0.8)),
                Material::emitter("small", Vec3::ZERO, small),
                Material::emitter("big", Vec3::ZERO, big),
            ],
            vec![
                Instance {
                    mesh: 0,
                    transform: Mat4::IDENTITY,
                },
                Instance {
                    mesh: 1,
                    transform: Mat4::from_translation(Vec3::new(0.0, 2.0, 0.0)),
                },
                Instance {
                    mesh: 0,
                    transform: Mat4::from_translation(Vec3::Y),
                },
                Instance {
                    mesh: 2,
                    transform: Mat4::from_translation(Vec3::new(1.0, 2.0, 0.0)),
                },
                Instance {
                    mesh: 1,
                    transform: Mat4::from_translation(Vec3::new(-1.0, 2.0, 0.0)),
                },
            ],
        );
        let lights = LightSet::collect(&s);
        assert_eq!(lights.geometry_offset, [u32::MAX, 0, u32::MAX, 2, 4]);
        assert_eq!(lights.triangles.len(), 6);

        let p_small = luminance(small) * 0.02 * PI; // each triangle is half of a 0.2 x 0.2 quad
        let p_big = luminance(big) * 0.25 * PI; // half of 1.0 x 0.5
        let expected = [p_small, p_small, p_big, p_big, p_small, p_small];
        let total: f32 = expected.iter().sum();
        assert!((lights.total_power - total).abs() < 1e-5 * total);
        let table = lights.table.as_ref().unwrap();
        for (i, (&pmf, &power)) in table.pmf.iter().zip(&expected).enumerate() {
            assert!(
                (pmf - power / total).abs() < 1e-6,
                "light {i}: pmf {pmf}, expected {}",
                power / total
            );
            assert!(
                (lights.triangles[i].area - if i == 2 || i == 3 { 0.25 } else { 0.02 }).abs()
                    < 1e-6
            );
        }
        for t in &lights.triangles {
            assert!(t.normal().abs_diff_eq(-Vec3::Y, 1e-6));
        }
        // The light index of the second triangle of the last instance.
        assert!(
            (lights.triangles[(lights.geometry_offset[4] + 1) as usize]
                .p0
                .x
                + 1.1)
                .abs()
                < 1e-6
        );
    }

    #[test]
    fn mirrored_instance_keeps_its_emitting_side() {
        let s = scene(
            vec![quad("light", 0.5, 0.25, true, 0)],
            vec![Material::emitter("light", Vec3::ZERO, Vec3::ONE)],
            vec![
                Instance {
                    mesh: 0,
                    transform: Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)),
                },
                Instance {
                    mesh: 0,
                    transform: Mat4::from_scale(Vec3::new(2.0, 1.0, -3.0)),
                },
                // Rotated upside down: now it faces up, and must say so.
                Instance {
                    mesh: 0,
                    transform: Mat4::from_rotation_x(PI),
                },
            ],
        );
        let lights = LightSet::collect(&s);
        assert_eq!(lights.geometry_offset, [0, 2, 4]);
        for (i, t) in lights.triangles.iter().enumerate() {
            let want = if i < 4 { -Vec3::Y } else { Vec3::Y };
            assert!(
                t.normal().abs_diff_eq(want, 1e-5),
                "light {i}: normal {}",
                t.normal()
            );
        }
        assert!((lights.triangles[0].area - 0.25).abs() < 1e-6);
        assert!(
            (lights.triangles[2].area - 1.5).abs() < 1e-5,
            "a scale changes the area"
        );
    }

    #[test]
    fn infinite_lights_come_last_and_the_tree_holds_the_rest() {
        use crate::scene::{Environment, PunctualKind, PunctualLight};
        let mut s = scene(
            vec![quad("light", 0.5, 0.5, true, 0)],
            vec![Material::emitter("light", Vec3::ZERO, Vec3::splat(2.0))],
            vec![Instance {
                mesh: 0,
                transform: Mat4::IDENTITY,
            }],
        );
        let light = |name: &str, kind| PunctualLight {
            name: name.into(),
            kind,
            intensity: Vec3::ONE,
            position: Vec3::Y,
            direction: Vec3::NEG_Y,
            range: None,
        };
        s.lights = vec![
            light("sun", PunctualKind::Directional),
            light("bulb", PunctualKind::Point),
            light(
                "spot",
                PunctualKind::Spot {
                    inner_cone: 0.2,
                    outer_cone: 0.4,
                },
            ),
        ];
        s.environment = Environment::Uniform(Vec3::splat(0.1));
        let lights = LightSet::collect(&s);
        let names: Vec<&str> = lights.punctual.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(
            names,
            ["bulb", "spot", "sun"],
            "directional lights after the others"
        );
        assert_eq!(
            lights.infinite_first, 4,
            "two triangles, a point and a spot in the tree"
        );
        assert_eq!(lights.environment, Some(5));
        let pmf = &lights.table.as_ref().unwrap().pmf;
        let local: f32 = pmf[..4].iter().sum();
        assert!((lights.tree_share - local).abs() < 1e-6);
        // Every local light has a leaf its trail leads to.
        let leaves = lights
            .bvh
            .nodes
            .iter()
            .filter(|n| n.child & bvh::LEAF != 0)
            .count();
        assert_eq!(leaves, 4);
    }

    #[test]
    fn degenerate_triangles_are_listed_with_zero_weight() {
        let mut m = quad("light", 0.5, 0.5, true, 0);
        m.primitives[0].indices.extend_from_slice(&[0, 0, 1]); // zero area, still primitive 2
        let s = scene(
            vec![m],
            vec![Material::emitter("light", Vec3::ZERO, Vec3::splat(4.0))],
            vec![Instance {
                mesh: 0,
                transform: Mat4::IDENTITY,
            }],
        );
        let lights = LightSet::collect(&s);
        assert_eq!(lights.triangles.len(), 3);
        let table = lights.table.unwrap();
        assert_eq!(table.pmf[2], 0.0);
        assert_eq!(table.prob[2], 0.0);

        let none = LightSet::collect(&scene(
            vec![quad("floor", 1.0, 1.0, false, 0)],
            vec![Material::diffuse("white", Vec3::ONE)],
            vec![Instance {
                mesh: 0,
                transform: Mat4::IDENTITY,
            }],
        ));
        assert!(none.triangles.is_empty() && none.table.is_none());
        assert_eq!(none.geometry_offset, [u32::MAX]);
        assert_eq!(none.total_power, 0.0);
    }
}
