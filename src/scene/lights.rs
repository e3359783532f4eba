//! Emissive triangles in world space, and the alias table that picks one in proportion to its power,
//! for next-event estimation on the GPU.

use std::f32::consts::PI;

use glam::Vec3;

use super::{texture, PunctualKind, PunctualLight, Scene};

/// Rec.709 / sRGB luminance of a linear colour.
pub fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

/// Walker's alias table (built with Vose's method): O(1) sampling of a discrete distribution with
/// two uniforms, which is what the shader does.
#[derive(Clone, Debug, PartialEq)]
pub struct AliasTable {
    /// Probability of keeping column i rather than taking its alias.
    pub prob: Vec<f32>,
    pub alias: Vec<u32>,
    /// The normalised distribution the table reproduces; the shader needs it for MIS pdfs.
    pub pmf: Vec<f32>,
}

impl AliasTable {
    /// None when there is nothing to sample: no weights, a zero total, or a weight that is negative
    /// or not finite (a corrupt scene should not turn into a silently wrong distribution).
    pub fn new(weights: &[f32]) -> Option<AliasTable> {
        if weights.is_empty() || weights.iter().any(|w| !w.is_finite() || *w < 0.0) {
            return None;
        }
        // f64 so that a million tiny weights next to a huge one still sum and scale accurately.
        let total: f64 = weights.iter().map(|&w| f64::from(w)).sum();
        if total <= 0.0 || !total.is_finite() {
            return None;
        }
        let n = weights.len();
        let mut scaled: Vec<f64> = weights
            .iter()
            .map(|&w| f64::from(w) * n as f64 / total)
            .collect();
        let mut prob = vec![0.0f32; n];
        let mut alias: Vec<u32> = (0..n as u32).collect();

        // Reversed so that low indices are paired first; only the order of the work changes.
        let mut small: Vec<usize> = (0..n).rev().filter(|&i| scaled[i] < 1.0).collect();
        let mut large: Vec<usize> = (0..n).rev().filter(|&i| scaled[i] >= 1.0).collect();
        while let (Some(&l), Some(&g)) = (small.last(), large.last()) {
            small.pop();
            large.pop();
            prob[l] = scaled[l].clamp(0.0, 1.0) as f32;
            alias[l] = g as u32;
            scaled[g] = (scaled[g] + scaled[l]) - 1.0;
            if scaled[g] < 1.0 {
                small.push(g);
            } else {
                large.push(g);
            }
        }
        // Whatever is left is 1 up to rounding. A zero weight can only be left over through
        // rounding too, and must still never be sampled: send it wholly to the heaviest entry.
        let heaviest = (0..n)
            .max_by(|&a, &b| weights[a].total_cmp(&weights[b]))
            .unwrap_or(0);
        for i in large.into_iter().chain(small) {
            if weights[i] > 0.0 {
                prob[i] = 1.0;
                alias[i] = i as u32;
            } else {
                prob[i] = 0.0;
                alias[i] = heaviest as u32;
            }
        }
        let pmf = weights
            .iter()
            .map(|&w| (f64::from(w) / total) as f32)
            .collect();
        Some(AliasTable { prob, alias, pmf })
    }

    pub fn len(&self) -> usize {
        self.prob.len()
    }

    pub fn is_empty(&self) -> bool {
        self.prob.is_empty()
    }

    /// Exactly the shader's arithmetic, so CPU statistics test what the GPU will do.
    /// `bits`: 32 random bits for the column (floor(bits x n / 2^32), as `rng_index` in GLSL, so
    /// tables of more than 2^24 entries are sampled whole); `u2` uniform in [0, 1).
    pub fn sample(&self, bits: u32, u2: f32) -> u32 {
        let i = alias_column(bits, self.prob.len());
        if u2 < self.prob[i] {
            i as u32
        } else {
            self.alias[i]
        }
    }
}

/// floor(bits x n / 2^32): a uniform column of n from 32 random bits, the GLSL `rng_index`.
pub fn alias_column(bits: u32, n: usize) -> usize {
    ((u64::from(bits) * n as u64) >> 32) as usize
}

/// An emitting triangle in world space. Its front (emitting) face is the side that
/// cross(p1 - p0, p2 - p0) points to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightTriangle {
    pub p0: Vec3,
    pub p1: Vec3,
    pub p2: Vec3,
    /// Emitted radiance factor, linear Rec.709 (an emissive texture multiplies it on the GPU).
    pub emission: Vec3,
    /// World-space area in square metres.
    pub area: f32,
    /// Row of the GPU geometry table (instance x primitive) and triangle within the primitive, so
    /// the shader can find the triangle's texture coordinates.
    pub geometry: u32,
    pub primitive: u32,
    /// The mean of the emissive texture over the triangle, estimated at seven points (1 without a
    /// texture): it scales the power used for selection, so black texels cost no light samples.
    pub texture_scale: f32,
    /// p1 and p2 were swapped (a mirroring instance transform) to keep the emitting side.
    pub mirrored: bool,
}

impl LightTriangle {
    /// Emitted power of a one-sided Lambertian emitter, as a luminance: L * A * PI.
    pub fn power(&self) -> f32 {
        selection_luminance(self.emission) * self.texture_scale * self.area * PI
    }

    /// Unit geometric normal of the emitting side (zero for a degenerate triangle).
    pub fn normal(&self) -> Vec3 {
        (self.p1 - self.p0)
            .cross(self.p2 - self.p0)
            .normalize_or_zero()
    }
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

/// Every light of a scene, in the order of the GPU light table: emissive triangles, then punctual
/// lights, then the environment. One alias table picks among all of them by power.
#[derive(Clone, Debug, Default)]
pub struct LightSet {
    pub triangles: Vec<LightTriangle>,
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

        let mut triangles = Vec::new();
        let mut geometry_offset = Vec::new();
        for inst in &scene.instances {
            // A mirroring transform turns object-space CCW into world-space CW; the emitting side
            // is still the object's front side (glTF), so swap two vertices to keep the
            // world-space cross product pointing out of it.
            let mirrored = inst.transform.determinant() < 0.0;
            for prim in &scene.meshes[inst.mesh as usize].primitives {
                let geometry = geometry_offset.len() as u32;
                let material = &scene.materials[prim.material as usize];
                if !material.is_emissive() {
                    geometry_offset.push(u32::MAX);
                    continue;
                }
                geometry_offset.push(triangles.len() as u32);
                for t in 0..prim.triangle_count() {
                    let [a, b, c] = prim.triangle(t).map(|p| inst.transform.transform_point3(p));
                    let (p1, p2) = if mirrored { (c, b) } else { (b, c) };
                    let area = 0.5 * (p1 - a).cross(p2 - a).length();
                    let texture_scale = match &material.emissive_texture {
                        Some(r) => {
                            texture::mean_over_triangle(scene, r, &prim.triangle_uv(t, r.tex_coord))
                        }
                        None => 1.0,
                    };
                    triangles.push(LightTriangle {
                        p0: a,
                        p1,
                        p2,
                        emission: material.emission,
                        area,
                        geometry,
                        primitive: t as u32,
                        texture_scale,
                        mirrored,
                    });
                }
            }
        }

        let mut weights: Vec<f32> = triangles.iter().map(LightTriangle::power).collect();
        for l in &scene.lights {
            let i = selection_luminance(l.intensity);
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
        let total_power = weights.iter().map(|&w| f64::from(w)).sum::<f64>() as f32;
        LightSet {
            table: AliasTable::new(&weights),
            triangles,
            punctual: scene.lights.clone(),
            environment,
            geometry_offset,
            total_power,
            scene_radius,
            scene_centre,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Camera, Instance, Material, Mesh, Primitive};
    use crate::stats::{chi_square_p, gamma_q, ln_gamma};
    use glam::Mat4;

    /// 24-bit uniforms from a 64-bit LCG, like a shader turning random bits into a float.
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }

        fn next_bits(&mut self) -> u32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 32) as u32
        }
    }

    #[test]
    fn chi_square_helper_matches_known_values() {
        // Q(k/2, x/2) is the chi-square survival function; reference values from tables.
        assert!((gamma_q(0.5, 3.841_458_820_694_124 / 2.0) - 0.05).abs() < 1e-9);
        assert!((gamma_q(5.0, 23.209_251_158_954_356 / 2.0) - 0.01).abs() < 1e-9);
        assert!((gamma_q(50.0, 124.342 / 2.0) - 0.05).abs() < 1e-5);
        assert!((gamma_q(1.0, 2.0) - (-2.0f64).exp()).abs() < 1e-12);
        assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-12);
    }

    fn check_reconstruction(weights: &[f32]) {
        let t = AliasTable::new(weights).unwrap();
        let n = weights.len();
        let total: f64 = weights.iter().map(|&w| f64::from(w)).sum();
        let mut mass: Vec<f64> = t.prob.iter().map(|&p| f64::from(p)).collect();
        for j in 0..n {
            mass[t.alias[j] as usize] += 1.0 - f64::from(t.prob[j]);
        }
        for i in 0..n {
            let got = mass[i] / n as f64;
            assert!(
                (got - f64::from(t.pmf[i])).abs() < 1e-5,
                "entry {i}: table gives {got}, pmf {}",
                t.pmf[i]
            );
            assert!((f64::from(t.pmf[i]) - f64::from(weights[i]) / total).abs() < 1e-7);
            assert!((0.0..=1.0).contains(&t.prob[i]));
            if weights[i] == 0.0 {
                assert_eq!(t.prob[i], 0.0, "zero weight {i} must never be kept");
                assert!(
                    weights[t.alias[i] as usize] > 0.0,
                    "zero weight {i} must alias a positive one"
                );
            }
        }
    }

    #[test]
    fn alias_table_reconstructs_the_pmf() {
        check_reconstruction(&[1.0]);
        check_reconstruction(&[0.0, 3.0]);
        check_reconstruction(&[2.0; 7]);
        check_reconstruction(&[1e6, 1e-6, 0.0, 1e-3, 0.0, 1.0]);
        let mut r = Lcg(7);
        let many: Vec<f32> = (0..5000)
            .map(|i| {
                if i % 13 == 0 {
                    0.0
                } else {
                    r.next().powi(4) * 100.0
                }
            })
            .collect();
        check_reconstruction(&many);
        // Many equal tiny weights next to one huge one stress the rounding of the leftovers.
        let mut skewed = vec![1e-4f32; 10_000];
        skewed[1234] = 1e5;
        skewed[17] = 0.0;
        check_reconstruction(&skewed);
    }

    #[test]
    fn alias_table_rejects_bad_weights() {
        assert!(AliasTable::new(&[]).is_none());
        assert!(AliasTable::new(&[0.0, 0.0]).is_none());
        assert!(AliasTable::new(&[1.0, -1.0]).is_none());
        assert!(AliasTable::new(&[1.0, f32::NAN]).is_none());
        assert!(AliasTable::new(&[1.0, f32::INFINITY]).is_none());
    }

    #[test]
    fn alias_table_samples_fit_the_pmf() {
        // Zeros, a dominant entry and entries too rare for their own bin (pooled).
        let weights = [
            0.0, 1.0, 2.0, 0.0, 5.0, 1e-5, 3.5, 0.0, 10.0, 0.25, 2e-6, 0.7, 4.0, 0.0, 1.0,
        ];
        let table = AliasTable::new(&weights).unwrap();
        let samples = 1_000_000u64;
        let mut counts = vec![0u64; weights.len()];
        let mut rng = Lcg(0x9e37_79b9_7f4a_7c15);
        for _ in 0..samples {
            counts[table.sample(rng.next_bits(), rng.next()) as usize] += 1;
        }
        for (i, &w) in weights.iter().enumerate() {
            if w == 0.0 {
                assert_eq!(counts[i], 0, "zero-weight entry {i} was sampled");
            }
        }
        let expected: Vec<f64> = table
            .pmf
            .iter()
            .map(|&p| f64::from(p) * samples as f64)
            .collect();
        let p = chi_square_p(&counts, &expected);
        assert!(
            p > 0.01,
            "chi-square p-value {p}: counts {counts:?} expected {expected:?}"
        );
        // The test must also have the power to notice a wrong table: shift 1% of entry 8's mass.
        let mut wrong = expected.clone();
        wrong[8] *= 0.99;
        wrong[4] += expected[8] * 0.01;
        assert!(chi_square_p(&counts, &wrong) < 1e-6);
    }

    #[test]
    fn sample_edges() {
        let t = AliasTable::new(&[0.0, 1.0]).unwrap();
        // The largest bits still land on the last column.
        assert_eq!(t.sample(u32::MAX, 0.0), 1);
        assert_eq!(t.sample(0, 0.0), 1);
        assert_eq!(t.sample(0, 0.999_999_9), 1);
        // Every column of a table larger than 2^24 is reachable (a 24-bit float would skip odd
        // ones at 2^25 entries).
        let n = (1usize << 25) + 3;
        for column in [1usize, 7, n - 1] {
            let bits = (((column as u64) << 32).div_ceil(n as u64)) as u32;
            assert_eq!(alias_column(bits, n), column);
        }
        assert_eq!(alias_column(u32::MAX, n), n - 1);
    }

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
