//! Analytic scenes with closed-form answers: the furnace, a plane under a square light, and a
//! plane under many triangle lights (each light sampler must converge to the same closed form).

use crate::common;

use common::{assert_converges_to, converges_in_channel, gpu, render, settings};
use glam::{Mat4, Vec3};
use vkrt::render::{Backend, LightSampler};
use vkrt::scene::{builtin, Camera, Instance, Material, Mesh, Primitive, Scene};
use vkrt::session::RenderSettings;
use vkrt::shaders::TESTS_TRACE_LIGHT_LEAF_NO_PARENT_RGEN;

const SAMPLERS: [LightSampler; 3] = [
    LightSampler::Bvh,
    LightSampler::Power,
    LightSampler::Uniform,
];

/// 4.5 standard errors: a false failure about once in 150,000 checks per channel.
const Z: f64 = 4.5;

fn furnace_expected(le: f64, r: f64, depth: u32) -> f64 {
    le * (1.0 - r.powi(depth as i32 + 1)) / (1.0 - r)
}

#[test]
fn furnace_converges_to_the_truncated_series() {
    let Some(gpu) = gpu("furnace_converges_to_the_truncated_series") else {
        return;
    };
    // (emission, albedo, depth): depth 0 is emission alone, so it must be exact; the others
    // exercise NEE + MIS, many bounces and Russian roulette.
    for (le, r, depth, spp) in [
        (1.0f32, 0.5f32, 0u32, 4u32),
        (1.0, 0.5, 3, 64),
        (0.5, 0.8, 16, 64),
    ] {
        let scene = builtin::furnace_sphere(le, r);
        let rgba = render(&gpu.ctx, &scene, settings(32, 32, depth, 7), spp);
        let want = furnace_expected(le as f64, r as f64, depth);
        assert_converges_to(
            &rgba,
            [want; 3],
            Z,
            &format!("furnace Le={le} r={r} depth={depth}"),
        );
    }
}

#[test]
fn plane_under_a_square_light_matches_the_closed_form() {
    let Some(gpu) = gpu("plane_under_a_square_light_matches_the_closed_form") else {
        return;
    };
    // A small light (NEE does the work) and a large one (BSDF sampling finds it often): MIS must
    // combine both without bias.
    for (half, height, radiance, albedo) in
        [(0.05f32, 1.0f32, 50.0f32, 0.8f32), (2.0, 1.0, 2.0, 0.5)]
    {
        let scene = builtin::lit_plane(half, height, radiance, albedo, true);
        for light_sampler in SAMPLERS {
            let s = RenderSettings {
                light_sampler,
                ..settings(32, 32, 4, 3)
            };
            let rgba = render(&gpu.ctx, &scene, s, 64);
            let e = builtin::square_light_irradiance(half, height, radiance) as f64;
            let want = albedo as f64 / std::f64::consts::PI * e;
            assert_converges_to(
                &rgba,
                [want; 3],
                Z,
                &format!("lit plane half={half} h={height}, {}", light_sampler.name()),
            );
        }
    }
}

#[test]
fn emitters_are_one_sided() {
    let Some(gpu) = gpu("emitters_are_one_sided") else {
        return;
    };
    // The same light turned to face away from the plane lights nothing, by either strategy.
    let scene = builtin::lit_plane(0.5, 1.0, 10.0, 0.8, false);
    let rgba = render(&gpu.ctx, &scene, settings(16, 16, 4, 3), 16);
    let max = rgba
        .chunks_exact(4)
        .flat_map(|p| p[..3].iter().copied())
        .fold(0.0f32, f32::max);
    assert_eq!(max, 0.0, "a back-facing emitter lit the plane");
    // And facing it, it does.
    let scene = builtin::lit_plane(0.5, 1.0, 10.0, 0.8, true);
    let rgba = render(&gpu.ctx, &scene, settings(16, 16, 4, 3), 4);
    assert!(rgba.chunks_exact(4).all(|p| p[0] > 0.0));
}

#[test]
fn vertex_colours_multiply_the_albedo() {
    let Some(gpu) = gpu("vertex_colours_multiply_the_albedo") else {
        return;
    };
    // The furnace with a white base and COLOR_0 = c on every vertex: albedo c per channel, so
    // each channel converges to its own series (the emission is not tinted). c is what the GPU
    // sees: 16-bit unorm.
    let c = [0.9f32, 0.5, 0.2];
    let mut scene = builtin::furnace_sphere(1.0, 1.0);
    let prim = &mut scene.meshes[0].primitives[0];
    prim.colors = vec![glam::Vec4::new(c[0], c[1], c[2], 1.0); prim.positions.len()];
    let depth = 8;
    let rgba = render(&gpu.ctx, &scene, settings(32, 32, depth, 3), 64);
    let want = c.map(|x| {
        let q = (x as f64 * 65535.0).round() / 65535.0;
        furnace_expected(1.0, q, depth)
    });
    assert_converges_to(&rgba, want, Z, "furnace with vertex colours");
}

/// Irradiance at the origin (normal +Y) from a one-sided Lambertian triangle of radiance `le`
/// wholly above the horizon: Lambert's polygon formula, E = le / 2 |sum of theta_i (n . g_i)|,
/// with theta_i the angle an edge subtends and g_i the unit normal of the plane through it and
/// the origin; zero when the origin is behind the triangle.
fn triangle_irradiance(q: [Vec3; 3], le: f64) -> f64 {
    let v = q.map(|p| p.as_dvec3());
    if (v[1] - v[0]).cross(v[2] - v[0]).dot(-v[0]) <= 0.0 {
        return 0.0;
    }
    let sum: f64 = (0..3)
        .map(|i| {
            let (a, b) = (v[i].normalize(), v[(i + 1) % 3].normalize());
            a.dot(b).clamp(-1.0, 1.0).acos() * a.cross(b).normalize().y
        })
        .sum();
    0.5 * le * sum.abs()
}

/// A Lambert floor (albedo 0.8) seen straight down through a 0.5 degree camera, under three
/// rings of triangle lights around the vertical through the origin, each ring in its own band of
/// elevation and each light in its own azimuth, so that none hides another from the origin:
/// 8 large ones (0.5 m) at 40 degrees, 16 small ones at 72, 24 small ones at 11. Each faces the
/// origin tilted up to 30 degrees off it, every fifth faces away; radiance from 1 to 20. Returns
/// the scene and the closed-form radiance of the floor at one bounce.
fn many_lights() -> (Scene, f64) {
    let mut s = 9u64;
    let mut next = || common::lcg(&mut s);
    let floor = Primitive {
        positions: vec![
            Vec3::new(-10.0, 0.0, -10.0),
            Vec3::new(10.0, 0.0, -10.0),
            Vec3::new(10.0, 0.0, 10.0),
            Vec3::new(-10.0, 0.0, 10.0),
        ],
        indices: vec![0, 3, 2, 0, 2, 1],
        material: 0,
        ..Primitive::default()
    };
    let albedo = 0.8;
    let mut materials = vec![Material::diffuse("floor", Vec3::splat(albedo))];
    let mut lights = Vec::new();
    let mut e = 0.0;
    for (count, radius, height, side) in [
        (8, 1.2f32, 1.0f32, 0.5f32),
        (16, 0.4, 1.2, 0.08),
        (24, 2.0, 0.4, 0.1),
    ] {
        for k in 0..count {
            let phi = std::f32::consts::TAU * (k as f32 + 0.5 * next()) / count as f32;
            let c = Vec3::new(radius * phi.cos(), height, radius * phi.sin());
            // Towards the origin, tilted; every fifth turned away.
            let mut n = (-c).normalize() + 0.5 * (Vec3::new(next(), next(), next()) - 0.5);
            if lights.len() % 5 == 4 {
                n = -n;
            }
            let n = n.normalize();
            let t = n
                .cross(if n.y.abs() < 0.9 { Vec3::Y } else { Vec3::X })
                .normalize();
            let b = n.cross(t);
            let q = [0.0f32, 2.1, 4.2].map(|a| c + 0.5 * side * (a.cos() * t + a.sin() * b));
            let le = 1.0 + 19.0 * next();
            e += triangle_irradiance(q, le as f64);
            materials.push(Material::emitter("light", Vec3::ZERO, Vec3::splat(le)));
            lights.push(Primitive {
                positions: q.to_vec(),
                indices: vec![0, 1, 2],
                material: materials.len() as u32 - 1,
                ..Primitive::default()
            });
        }
    }
    let meshes = vec![
        Mesh::single("floor", floor),
        Mesh {
            name: "lights".into(),
            primitives: lights,
        },
    ];
    let instances = (0..2)
        .map(|mesh| Instance {
            mesh,
            transform: Mat4::IDENTITY,
        })
        .collect();
    let scene = Scene::new(
        "many lights",
        meshes,
        materials,
        instances,
        Camera::look_at(Vec3::new(0.0, 0.25, 0.0), Vec3::ZERO, 0.5f32.to_radians()),
    );
    (scene, albedo as f64 / std::f64::consts::PI * e)
}

#[test]
fn many_lights_match_the_polygon_closed_form_under_each_sampler() {
    let Some(gpu) = gpu("many_lights_match_the_polygon_closed_form_under_each_sampler") else {
        return;
    };
    let (scene, want) = many_lights();
    // Depth 1: the floor's direct light, found by NEE and by BSDF sampling, weighted by MIS
    // with each sampler's pmf of the light a BSDF ray hits.
    for light_sampler in SAMPLERS {
        let s = RenderSettings {
            light_sampler,
            ..settings(16, 16, 1, 5)
        };
        let rgba = render(&gpu.ctx, &scene, s, 256);
        assert_converges_to(
            &rgba,
            [want; 3],
            Z,
            &format!("48 triangle lights, {}", light_sampler.name()),
        );
    }
    // Planted: the BVH's pmf of a light without its parents' share (a raygen of the pipeline
    // backend compiled with it) biases MIS, and the same check must see it.
    assert!(
        gpu.ctx.rt_pipeline.is_some(),
        "the planted raygen needs the pipeline backend"
    );
    {
        let s = RenderSettings {
            backend: Backend::Pipeline,
            raygen_override: Some(&TESTS_TRACE_LIGHT_LEAF_NO_PARENT_RGEN),
            ..settings(16, 16, 1, 5)
        };
        let rgba = render(&gpu.ctx, &scene, s, 256);
        let verdict = converges_in_channel(&rgba, 0, want, Z);
        println!("planted leaf pmf without its parents' share: {verdict:?}");
        let seen = (0..3).any(|c| converges_in_channel(&rgba, c, want, Z).is_err());
        assert!(
            seen,
            "a leaf pmf without its parents' share passes the closed form"
        );
    }
}
