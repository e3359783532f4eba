//! Light selection (lib/lights.glsl, lib/light_bvh.glsl) tested for what MIS needs of it: that
//! each sampler picks lights with the probabilities it claims, and that `light_select_pmf`
//! gives exactly the probability the pick used.
//!
//! - Chi-square: at 12 shading points around a cloud of 160 emissive triangles of varied power and
//!   orientation, point and spot lights, a directional light and an environment, the GLSL's
//!   picks (shaders_glsl/tests/light_bvh.comp, with the scene's own set 0) are fitted against
//!   tests/support/light_bvh_f64.rs, an f64 model of the same importance from pbrt-v4, under
//!   each sampler. 40,000 picks a point, bins expected under 5 pooled, significance 0.01
//!   Sidak-corrected over the 36 fits. A light the model gives 0 must never be picked.
//! - Every pick's pmf equals `light_select_pmf` of the picked light (relative 1e-5), and the
//!   f64 model's (relative 1e-3).
//! - The pmfs of all lights at each point sum to 1.
//! - Planted: an importance that ignores the orientation cone must fail the chi-square; a leaf's
//!   pmf without its parents' share must fail the pick-equals-pmf and sum checks.

use crate::common;
use crate::common::compute::dispatch_with_sets;
use crate::common::stats::{chi_square_p, sidak};
use crate::light_bvh_f64::{self as model, Mode, V};

use ash::vk;
use common::{gpu, lcg};
use glam::{Mat4, Vec3};
use std::sync::Arc;
use vkrt::gpu::descriptors::{write_named, DescriptorSet};
use vkrt::gpu::memory::{upload_buffer, Buffer, Location};
use vkrt::gpu::pipeline::ComputePipeline;
use vkrt::gpu::Context;
use vkrt::render::SceneGpu;
use vkrt::scene::lights::LightSet;
use vkrt::scene::triangle_order::TriangleOrder;
use vkrt::scene::{
    Camera, Environment, Instance, Material, Mesh, Primitive, PunctualKind, PunctualLight, Scene,
};
use vkrt::shaders::{
    Shader, TESTS_LIGHT_BVH_COMP, TESTS_LIGHT_BVH_LEAF_NO_PARENT_COMP, TESTS_LIGHT_BVH_NO_CONE_COMP,
};

const PER_POINT: u32 = 40_000;
const POINTS: usize = 12;
const MODES: [(Mode, u32); 3] = [(Mode::Bvh, 0), (Mode::Power, 1), (Mode::Uniform, 2)];

fn unit(s: &mut u64) -> Vec3 {
    loop {
        let v = Vec3::new(lcg(s), lcg(s), lcg(s)) * 2.0 - 1.0;
        if (0.01..=1.0).contains(&v.length_squared()) {
            return v.normalize();
        }
    }
}

/// 160 emissive triangles in a 4 x 2 x 4 m cloud, facing every way, of four emissions spanning
/// 100x; two flat quads facing down; two point lights, two spots (one narrow); a directional light; a uniform environment;
/// a floor that does not emit.
fn scene() -> Scene {
    let mut s = 11;
    let emissions = [0.2f32, 1.0, 5.0, 20.0];
    let mut materials = vec![Material::diffuse("floor", Vec3::splat(0.5))];
    let mut meshes = vec![Mesh::single(
        "floor",
        Primitive {
            positions: vec![
                Vec3::new(-5.0, 0.0, -5.0),
                Vec3::new(5.0, 0.0, -5.0),
                Vec3::new(5.0, 0.0, 5.0),
                Vec3::new(-5.0, 0.0, 5.0),
            ],
            indices: vec![0, 3, 2, 0, 2, 1],
            material: 0,
            ..Primitive::default()
        },
    )];
    for (k, &e) in emissions.iter().enumerate() {
        materials.push(Material::emitter(
            &format!("light {e}"),
            Vec3::ZERO,
            Vec3::new(e, 0.8 * e, 0.6 * e),
        ));
        let mut positions = Vec::new();
        for _ in 0..40 {
            let c = Vec3::new(
                lcg(&mut s) * 4.0 - 2.0,
                1.0 + 2.0 * lcg(&mut s),
                lcg(&mut s) * 4.0 - 2.0,
            );
            let size = 0.05 + 0.3 * lcg(&mut s);
            for _ in 0..3 {
                positions.push(c + size * unit(&mut s));
            }
        }
        let indices = (0..positions.len() as u32).collect();
        meshes.push(Mesh::single(
            &format!("lights {e}"),
            Primitive {
                positions,
                indices,
                material: k as u32 + 1,
                ..Primitive::default()
            },
        ));
    }
    // Two flat quads (two triangles of one cone each): their nodes go by power.
    materials.push(Material::emitter("quad", Vec3::ZERO, Vec3::splat(3.0)));
    for (y, x) in [(2.5f32, 0.5f32), (1.5, -1.0)] {
        meshes.push(Mesh::single(
            "quad",
            Primitive {
                positions: vec![
                    Vec3::new(x - 0.3, y, -0.2),
                    Vec3::new(x + 0.3, y, -0.2),
                    Vec3::new(x + 0.3, y, 0.2),
                    Vec3::new(x - 0.3, y, 0.2),
                ],
                indices: vec![0, 1, 2, 0, 2, 3], // facing down
                material: materials.len() as u32 - 1,
                ..Primitive::default()
            },
        ));
    }
    let instances = (0..meshes.len() as u32)
        .map(|mesh| Instance {
            mesh,
            transform: Mat4::IDENTITY,
        })
        .collect();
    let mut scene = Scene::new(
        "light cloud",
        meshes,
        materials,
        instances,
        Camera::look_at(Vec3::new(0.0, 2.0, 8.0), Vec3::ZERO, 0.7),
    );
    let light = |kind, position: Vec3, direction: Vec3, i: f32| PunctualLight {
        name: "punctual".into(),
        kind,
        intensity: Vec3::splat(i),
        position,
        direction: direction.normalize(),
        range: None,
    };
    scene.lights = vec![
        light(
            PunctualKind::Directional,
            Vec3::ZERO,
            Vec3::new(0.3, -1.0, 0.2),
            2.0,
        ),
        light(PunctualKind::Point, Vec3::new(1.0, 2.5, 0.5), Vec3::Z, 10.0),
        light(
            PunctualKind::Spot {
                inner_cone: 0.1,
                outer_cone: 0.2,
            },
            Vec3::new(-1.5, 3.0, 1.0),
            Vec3::NEG_Y,
            50.0,
        ),
        light(
            PunctualKind::Point,
            Vec3::new(-0.5, 1.2, -1.5),
            Vec3::Z,
            3.0,
        ),
        light(
            PunctualKind::Spot {
                inner_cone: 0.5,
                outer_cone: 0.9,
            },
            Vec3::new(2.0, 1.5, -1.0),
            Vec3::new(-1.0, -0.5, 0.0),
            20.0,
        ),
    ];
    scene.environment = Environment::Uniform(Vec3::splat(0.05));
    scene
}

/// Shading points: on the floor facing up, among the lights and beside them facing any way.
fn points() -> Vec<(V, V)> {
    let mut s = 5;
    let f = |v: Vec3| [v.x as f64, v.y as f64, v.z as f64];
    let mut out = vec![
        (f(Vec3::ZERO), f(Vec3::Y)),
        (f(Vec3::new(1.5, 0.0, -1.0)), f(Vec3::Y)),
        (f(Vec3::new(0.0, 2.0, 0.0)), f(Vec3::X)),
    ];
    while out.len() < POINTS {
        let p = Vec3::new(
            lcg(&mut s) * 8.0 - 4.0,
            lcg(&mut s) * 4.0,
            lcg(&mut s) * 8.0 - 4.0,
        );
        out.push((f(p), f(unit(&mut s))));
    }
    out
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    count: u32,
    seed: u32,
    task: u32,
    per_point: u32,
    light_sampler: u32,
    keep_scene_bindings: u32,
}

/// The uploaded scene, its light set as the upload built it, and a way to run the shader.
struct Harness {
    ctx: Arc<Context>,
    scene: SceneGpu,
    set: LightSet,
    points: Vec<(V, V)>,
    point_buffer: Buffer,
}

impl Harness {
    fn new(ctx: &Arc<Context>) -> Harness {
        // In the order the upload would put it, so that this light set is the uploaded one.
        let mut s = scene();
        s.sort_triangles(TriangleOrder::default());
        let set = LightSet::collect(&s);
        let scene = SceneGpu::upload(ctx, &s).expect("upload");
        let points = points();
        let flat: Vec<[f32; 4]> = points
            .iter()
            .flat_map(|(p, n)| {
                [
                    [p[0] as f32, p[1] as f32, p[2] as f32, 0.0],
                    [n[0] as f32, n[1] as f32, n[2] as f32, 0.0],
                ]
            })
            .collect();
        let point_buffer =
            upload_buffer(ctx, &flat, vk::BufferUsageFlags::STORAGE_BUFFER, "points")
                .expect("points");
        Harness {
            ctx: ctx.clone(),
            scene,
            set,
            points,
            point_buffer,
        }
    }

    /// `count` invocations of `shader`'s `task` under `light_sampler`.
    fn run(&self, shader: &Shader, task: u32, light_sampler: u32, count: u32) -> Vec<[f32; 4]> {
        let ctx = &self.ctx;
        let pipeline =
            ComputePipeline::new(ctx, shader.spirv, &shader.layout, shader.path).expect("pipeline");
        let reflected = &pipeline.layout.reflected;
        let set0: Vec<_> = self
            .scene
            .set0_descriptors()
            .into_iter()
            .filter(|(n, _)| reflected.binding_by_name(n).is_some())
            .collect();
        assert!(set0.iter().any(|(n, _)| *n == "LightNodes"));
        let scene_set =
            DescriptorSet::new(ctx, &pipeline.layout, 0, "light bvh scene").expect("set 0");
        write_named(ctx, &pipeline.layout, 0, scene_set.raw, "light bvh", &set0).expect("write 0");
        let records = Buffer::new(
            ctx,
            count as u64 * 16,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Location::Readback,
            "light bvh records",
        )
        .expect("records");
        let pass_set =
            DescriptorSet::new(ctx, &pipeline.layout, 2, "light bvh pass").expect("set 2");
        pass_set.write_buffer(0, &records).expect("write records");
        pass_set
            .write_buffer(1, &self.point_buffer)
            .expect("write points");
        let params = Params {
            count,
            seed: 17,
            task,
            per_point: PER_POINT,
            light_sampler,
            keep_scene_bindings: 0,
        };
        dispatch_with_sets(
            ctx,
            &pipeline,
            &[&scene_set, &pass_set],
            bytemuck::bytes_of(&params),
            count.div_ceil(64),
        );
        records.read(0, count as usize).expect("read")
    }
}

/// What the picks at each point say against the model: the chi-square p-value, the worst
/// relative difference between a pick's pmf and light_select_pmf, and between it and the model.
struct Fit {
    p: Vec<f64>,
    pick_vs_pmf: f64,
    pick_vs_model: f64,
}

fn fit(h: &Harness, shader: &Shader, mode: Mode, value: u32) -> Fit {
    let records = h.run(shader, 0, value, PER_POINT * POINTS as u32);
    let lights = h.set.len();
    let mut out = Fit {
        p: Vec::new(),
        pick_vs_pmf: 0.0,
        pick_vs_model: 0.0,
    };
    for (k, &(p, n)) in h.points.iter().enumerate() {
        let want = model::pmfs(&h.set, mode, p, n);
        // One bin per light, and one for "no light" (the tree found nothing that matters).
        let mut observed = vec![0u64; lights + 1];
        for r in &records[k * PER_POINT as usize..(k + 1) * PER_POINT as usize] {
            let light = r[0].to_bits();
            if light == u32::MAX {
                observed[lights] += 1;
                continue;
            }
            observed[light as usize] += 1;
            let (pick, again) = (r[1] as f64, r[2] as f64);
            out.pick_vs_pmf = out.pick_vs_pmf.max((pick - again).abs() / pick.max(1e-30));
            let m = want[light as usize];
            out.pick_vs_model = out.pick_vs_model.max((pick - m).abs() / m.max(1e-30));
        }
        let none = (1.0 - want.iter().sum::<f64>()).max(0.0);
        let expected: Vec<f64> = want
            .iter()
            .chain(std::iter::once(&none))
            .map(|q| q * PER_POINT as f64)
            .collect();
        out.p.push(chi_square_p(&observed, &expected));
    }
    out
}

/// Whether light `i` sends any light to p at all (unshadowed): a triangle whose front faces p,
/// any point light, a spot whose outer cone holds p. The tree may give only these a pmf of 0 if
/// the cone test is conservative, so every one of them must get more.
fn reaches(set: &LightSet, i: usize, p: V) -> bool {
    let p = Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32);
    if let Some(t) = set.triangles.get(i) {
        return (p - t.p0).dot(t.normal()) > 1e-3;
    }
    match set
        .punctual
        .get(i - set.triangles.len())
        .map(|l| (l.kind, l))
    {
        Some((PunctualKind::Point, _)) => true,
        Some((PunctualKind::Spot { outer_cone, .. }, l)) => {
            (p - l.position).normalize().dot(l.direction) > outer_cone.cos() + 1e-3
        }
        _ => false,
    }
}

/// Per point, the sum over lights of light_select_pmf, and the worst difference from the model;
/// under bvh, every light that reaches a point must have a pmf there.
fn sums(h: &Harness, shader: &Shader, mode: Mode, value: u32) -> (Vec<f64>, f64) {
    let lights = h.set.len();
    let records = h.run(shader, 1, value, (lights * POINTS) as u32);
    let mut worst = 0.0f64;
    let sums = h
        .points
        .iter()
        .enumerate()
        .map(|(k, &(p, n))| {
            let want = model::pmfs(&h.set, mode, p, n);
            let got = &records[k * lights..(k + 1) * lights];
            if mode == Mode::Bvh {
                for (i, g) in got.iter().enumerate() {
                    assert!(
                        g[0] > 0.0 || !reaches(&h.set, i, p),
                        "light {i} reaches point {k} but the tree gives it no pmf"
                    );
                }
            }
            // Relative, but absolute for pmfs under 1e-4 (f32 rounding of unlikely lights).
            for (g, w) in got.iter().zip(&want) {
                worst = worst.max((g[0] as f64 - w).abs() / w.max(1e-4));
            }
            got.iter().map(|g| g[0] as f64).sum()
        })
        .collect();
    (sums, worst)
}

#[test]
fn light_choice_fits_the_f64_model_under_each_sampler() {
    let Some(gpu) = gpu("light_choice_fits_the_f64_model_under_each_sampler") else {
        return;
    };
    let h = Harness::new(&gpu.ctx);
    assert_eq!(
        h.set.len(),
        164 + 5 + 1,
        "triangles, punctual lights, environment"
    );
    assert!(
        h.set.bvh.nodes.iter().filter(|n| n.by_power).count() >= 2,
        "the quads' nodes go by power"
    );
    let alpha = sidak(0.01, POINTS * MODES.len());
    for (mode, value) in MODES {
        let f = fit(&h, &TESTS_LIGHT_BVH_COMP, mode, value);
        let min = f.p.iter().copied().fold(1.0, f64::min);
        println!(
            "{mode:?}: smallest p {min:.3e} of {POINTS} points (reject below {alpha:.2e}); pick vs pmf {:.1e}, vs model {:.1e}",
            f.pick_vs_pmf, f.pick_vs_model
        );
        assert!(
            min > alpha,
            "{mode:?}: the picks do not fit the model (p = {:?})",
            f.p
        );
        assert!(
            f.pick_vs_pmf <= 1e-5,
            "{mode:?}: a pick's pmf is not light_select_pmf's"
        );
        assert!(
            f.pick_vs_model <= 1e-3,
            "{mode:?}: a pick's pmf is not the model's"
        );
        let (sums, worst) = sums(&h, &TESTS_LIGHT_BVH_COMP, mode, value);
        println!(
            "{mode:?}: pmf sums {:?}, worst pmf vs model {worst:.1e}",
            sums
        );
        assert!(
            sums.iter().all(|s| (s - 1.0).abs() < 1e-4),
            "{mode:?}: pmfs sum to {sums:?}"
        );
        assert!(
            worst < 1e-3,
            "{mode:?}: light_select_pmf differs from the model by {worst:.1e}"
        );
    }
    // The tree must matter at these points: some light the power sampler picks is one the BVH
    // gives nothing (it faces away), and the BVH's pmfs are not the power sampler's.
    let zero = h.points.iter().any(|&(p, n)| {
        let b = model::pmfs(&h.set, Mode::Bvh, p, n);
        let q = model::pmfs(&h.set, Mode::Power, p, n);
        b.iter().zip(&q).any(|(b, q)| *b == 0.0 && *q > 0.0)
    });
    assert!(
        zero,
        "no light faces away from any test point: the cone goes untested"
    );
}

#[test]
fn an_importance_without_the_cone_fails_the_chi_square() {
    let Some(gpu) = gpu("an_importance_without_the_cone_fails_the_chi_square") else {
        return;
    };
    let h = Harness::new(&gpu.ctx);
    let f = fit(&h, &TESTS_LIGHT_BVH_NO_CONE_COMP, Mode::Bvh, 0);
    let alpha = sidak(0.01, POINTS * MODES.len());
    let min = f.p.iter().copied().fold(1.0, f64::min);
    println!("planted no cone: smallest p {min:.3e} (reject below {alpha:.2e})");
    assert!(
        min < alpha,
        "the chi-square accepts an importance that ignores the cone"
    );
}

#[test]
fn a_leaf_pmf_without_its_parents_share_is_caught() {
    let Some(gpu) = gpu("a_leaf_pmf_without_its_parents_share_is_caught") else {
        return;
    };
    let h = Harness::new(&gpu.ctx);
    let f = fit(&h, &TESTS_LIGHT_BVH_LEAF_NO_PARENT_COMP, Mode::Bvh, 0);
    let (sums, _) = sums(&h, &TESTS_LIGHT_BVH_LEAF_NO_PARENT_COMP, Mode::Bvh, 0);
    println!(
        "planted leaf pmf: pick vs pmf {:.2e}, sums {sums:?}",
        f.pick_vs_pmf
    );
    assert!(
        f.pick_vs_pmf > 1e-3,
        "the pick-equals-pmf check misses a leaf pmf without its parents"
    );
    assert!(
        sums.iter().any(|s| (s - 1.0).abs() > 1e-2),
        "the sums miss it too"
    );
}
