//! The AOVs against closed forms (output/aov.rs, shaders_glsl/lib/path_aov.glsl):
//! - the albedo of a textured Lambert plane is its texture, texel by texel, and its depth,
//!   normal and position are the plane's;
//! - the normal of a sphere is the analytic one, in world space;
//! - the depth of a plane square to a perspective camera is its distance along the view axis at
//!   every pixel, not the ray length;
//! - through a mirror, albedo and normal are those of the object in the mirror, while depth and
//!   position stay the mirror's (a planted shader that stops at the mirror fails);
//! - the variance AOV predicts the spread of independent renders;
//! - turning AOVs on leaves the beauty bit for bit as it was.
//!
//! Where the shader cannot be planted, each test also checks that its own comparison rejects the
//! likeliest wrong answer (sRGB values not decoded, ray length for depth, camera-space normals,
//! the samples' variance for the mean's).

use crate::common;
use crate::gltf_writer;

use glam::{Mat4, Vec2, Vec3};
use gltf_writer::GltfWriter;
use serde_json::json;
use std::sync::Arc;
use vkrt::output::aov::AovImages;
use vkrt::render::{Backend, SamplerKind, SceneGpu};
use vkrt::scene::builtin::sphere;
use vkrt::scene::gltf::{load, LoadOptions};
use vkrt::scene::{Camera, Environment, Instance, Material, Mesh, Primitive, Projection, Scene};
use vkrt::session::{Progressive, RenderSettings};

fn aov_settings(size: u32, max_depth: u32) -> RenderSettings {
    RenderSettings {
        aov: true,
        ..common::settings(size, size, max_depth, 3)
    }
}

/// Renders `spp` and returns the beauty (RGBA) and the AOVs.
fn render_aovs(
    gpu: &common::GpuTest,
    scene: &Scene,
    settings: RenderSettings,
    spp: u32,
) -> (Vec<f32>, AovImages) {
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, scene).expect("upload"));
    let mut tracer =
        Progressive::new(&gpu.ctx, scene_gpu, &scene.camera, settings).expect("path tracer");
    tracer.render(spp, |_| {}).expect("render");
    let rgba = tracer.read_image().expect("image");
    (rgba, tracer.read_aovs().expect("aovs"))
}

fn quad(corners: [Vec3; 4], material: u32) -> Mesh {
    let normal = (corners[1] - corners[0])
        .cross(corners[2] - corners[0])
        .normalize();
    Mesh::single(
        "quad",
        Primitive {
            positions: corners.to_vec(),
            normals: vec![normal; 4],
            indices: vec![0, 1, 2, 0, 2, 3],
            material,
            ..Primitive::default()
        },
    )
}

fn placed(meshes: &[Mesh]) -> Vec<Instance> {
    (0..meshes.len() as u32)
        .map(|mesh| Instance {
            mesh,
            transform: Mat4::IDENTITY,
        })
        .collect()
}

/// An orthographic camera at `eye` looking along `forward` (+Y up unless that is `forward`).
fn orthographic(eye: Vec3, forward: Vec3, ymag: f32) -> Camera {
    let up = if forward.normalize().abs().dot(Vec3::Y) > 0.999 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    Camera {
        transform: Mat4::look_at_rh(eye, eye + forward, up).inverse(),
        projection: Projection::Orthographic { ymag },
    }
}

fn srgb_to_linear(c: u8) -> f64 {
    let c = c as f64 / 255.0;
    match c <= 0.04045 {
        true => c / 12.92,
        false => ((c + 0.055) / 1.055).powf(2.4),
    }
}

fn worst(a: &[[f32; 3]], want: impl Fn(usize) -> Option<[f64; 3]>) -> (f64, usize) {
    let mut worst = (0.0f64, 0usize);
    for (i, p) in a.iter().enumerate() {
        if let Some(w) = want(i) {
            for c in 0..3 {
                let d = (p[c] as f64 - w[c]).abs();
                if d.is_nan() || d > worst.0 {
                    worst = (if d.is_nan() { f64::INFINITY } else { d }, i);
                }
            }
        }
    }
    worst
}

const TEXELS: u32 = 4;

#[test]
fn albedo_of_a_textured_plane_is_its_texture() {
    let Some(gpu) = common::gpu("albedo_of_a_textured_plane_is_its_texture") else {
        return;
    };
    const SIZE: u32 = 32; // 8x8 pixels a texel: every pixel sees one texel
    let mut rgba8 = Vec::new();
    for i in 0..TEXELS * TEXELS {
        let h = i.wrapping_mul(2_654_435_761) ^ 0x5bd1_e995;
        rgba8.extend([
            (h & 0xff) as u8,
            (h >> 8 & 0xff) as u8,
            (h >> 16 & 0xff) as u8,
            255,
        ]);
    }
    // A Lambert quad (no specular lobe) filling an orthographic view from z = 1, texture 0..1
    // across the view, nearest filtering.
    let mut w = GltfWriter::new();
    w.use_extension("KHR_materials_specular", false);
    let image = w.png_image(TEXELS, TEXELS, &rgba8);
    let sampler = w.sampler(9728, 9728, 33071, 33071);
    let texture = w.texture(image, sampler);
    let material = w.add(
        "materials",
        json!({
            "pbrMetallicRoughness": {
                "baseColorTexture": { "index": texture },
                "metallicFactor": 0.0,
                "roughnessFactor": 1.0,
            },
            "extensions": { "KHR_materials_specular": { "specularFactor": 0.0 } },
        }),
    );
    let corners = [
        (-0.125f32, 1.125f32),
        (1.125, 1.125),
        (1.125, -0.125),
        (-0.125, -0.125),
    ];
    let mesh = w.quad_mesh(
        corners.map(|(s, t)| Vec3::new(2.0 * s - 1.0, 1.0 - 2.0 * t, 0.0)),
        Vec3::Z,
        corners.map(|(s, t)| Vec2::new(s, t)),
        None,
        material,
    );
    let node = w.node(json!({ "mesh": mesh }));
    let camera = w.orthographic_camera(1.0, 1.0, &Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)));
    w.scene(&[node, camera]);
    let dir = std::env::temp_dir().join(format!("vkrt-aov-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("textured_plane.gltf");
    w.write_embedded(&path);
    let mut scene = load(&path, &LoadOptions::default()).expect("load");
    scene.environment = Environment::None;

    let (_, aov) = render_aovs(&gpu, &scene, aov_settings(SIZE, 2), 8);
    let texel = |i: usize, decode: bool| {
        let (x, y) = (i as u32 % SIZE, i as u32 / SIZE);
        let t = ((y * TEXELS / SIZE) * TEXELS + x * TEXELS / SIZE) as usize;
        Some([0, 1, 2].map(|c| {
            let v = rgba8[4 * t + c];
            if decode {
                srgb_to_linear(v)
            } else {
                v as f64 / 255.0
            }
        }))
    };
    let (err, at) = worst(&aov.albedo, |i| texel(i, true));
    assert!(
        err < 2e-3,
        "albedo differs from its texel by {err} at pixel {at}: {:?}",
        aov.albedo[at]
    );
    // The comparison tells a texture that was not sRGB-decoded from one that was.
    let (err_raw, _) = worst(&aov.albedo, |i| texel(i, false));
    assert!(
        err_raw > 0.05,
        "the test cannot see a missing sRGB decode ({err_raw})"
    );

    let (err, at) = worst(&aov.normal, |_| Some([0.0, 0.0, 1.0]));
    assert!(
        err < 1e-5,
        "normal off by {err} at {at}: {:?}",
        aov.normal[at]
    );
    let depth_err = aov
        .depth
        .iter()
        .map(|d| (d - 1.0).abs())
        .fold(0.0f32, f32::max);
    assert!(depth_err < 1e-5, "depth off 1 by {depth_err}");
    // Position: the mean over the pixel's box of (x, y, 0), i.e. the pixel centre, up to the
    // jitter's sampling error (8 Sobol points: well under a tenth of a pixel).
    let pixel = 2.0 / SIZE as f64;
    let (err, at) = worst(&aov.position, |i| {
        let (x, y) = ((i as u32 % SIZE) as f64, (i as u32 / SIZE) as f64);
        Some([-1.0 + (x + 0.5) * pixel, 1.0 - (y + 0.5) * pixel, 0.0])
    });
    assert!(
        err < 0.1 * pixel,
        "position off the pixel centre by {err} at {at}"
    );
}

#[test]
fn the_normal_of_a_sphere_is_the_analytic_world_space_normal() {
    let Some(gpu) = common::gpu("the_normal_of_a_sphere_is_the_analytic_world_space_normal") else {
        return;
    };
    const SIZE: u32 = 48;
    // A unit sphere seen from +X (so world and camera axes differ), view half-height 1.25.
    let meshes = vec![Mesh::single("sphere", sphere(5, 0))];
    let mut scene = Scene::new(
        "sphere",
        meshes.clone(),
        vec![Material::diffuse("grey", Vec3::splat(0.5))],
        placed(&meshes),
        orthographic(Vec3::new(5.0, 0.0, 0.0), -Vec3::X, 1.25),
    );
    scene.environment = Environment::None;
    let (_, aov) = render_aovs(&gpu, &scene, aov_settings(SIZE, 1), 16);
    let pixel = 2.5 / SIZE as f64;
    // Camera right is world -Z, up is +Y: pixel (x, y) looks at world (., v, -u).
    let at = |i: usize| {
        let (x, y) = ((i as u32 % SIZE) as f64, (i as u32 / SIZE) as f64);
        (-1.25 + (x + 0.5) * pixel, 1.25 - (y + 0.5) * pixel)
    };
    let world = |i: usize| {
        let (u, v) = at(i);
        let r2 = u * u + v * v;
        (r2 < 0.8 * 0.8).then(|| [(1.0 - r2).sqrt(), v, -u])
    };
    let (err, i) = worst(&aov.normal, world);
    assert!(
        err < 0.02,
        "normal off the analytic one by {err} at {:?}: {:?}",
        at(i),
        aov.normal[i]
    );
    // The comparison tells world space from camera space (x right, y up, z towards the camera).
    let camera = |i: usize| {
        let (u, v) = at(i);
        let r2 = u * u + v * v;
        (r2 < 0.8 * 0.8).then(|| [u, v, (1.0 - r2).sqrt()])
    };
    assert!(
        worst(&aov.normal, camera).0 > 0.3,
        "the test cannot see camera-space normals"
    );
    // Off the sphere: no hit, no normal, no depth.
    for (i, n) in aov.normal.iter().enumerate() {
        let (u, v) = at(i);
        if u * u + v * v > 1.1 * 1.1 {
            assert_eq!(
                *n,
                [0.0; 3],
                "a normal where nothing was hit at {:?}",
                at(i)
            );
            assert!(
                aov.depth[i].is_infinite(),
                "a depth where nothing was hit at {:?}",
                at(i)
            );
        }
    }
}

#[test]
fn the_depth_of_a_plane_is_its_distance_along_the_view_axis() {
    let Some(gpu) = common::gpu("the_depth_of_a_plane_is_its_distance_along_the_view_axis") else {
        return;
    };
    const SIZE: u32 = 24;
    const D: f32 = 3.0;
    // A wall square to a 60-degree perspective camera looking down -Z, D away.
    let meshes = vec![quad(
        [
            Vec3::new(-10.0, -10.0, -D),
            Vec3::new(10.0, -10.0, -D),
            Vec3::new(10.0, 10.0, -D),
            Vec3::new(-10.0, 10.0, -D),
        ],
        0,
    )];
    let scene = Scene::new(
        "wall",
        meshes.clone(),
        vec![Material::diffuse("grey", Vec3::splat(0.5))],
        placed(&meshes),
        Camera::look_at(Vec3::ZERO, -Vec3::Z, 60f32.to_radians()),
    );
    let (_, aov) = render_aovs(&gpu, &scene, aov_settings(SIZE, 1), 4);
    let worst = aov
        .depth
        .iter()
        .map(|d| (d - D).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4 * D, "depth off {D} by {worst}");
    // The comparison tells view-axis depth from ray length, which is D / cos at the corners.
    let half = (30f32.to_radians()).tan();
    let corner_ray = D * (1.0 + 2.0 * half * half).sqrt();
    assert!(
        corner_ray - D > 100.0 * worst.max(1e-6),
        "the test cannot see ray length"
    );
    // Positions lie on the wall.
    for p in &aov.position {
        assert!((p[2] + D).abs() < 1e-4, "a position off the wall: {p:?}");
    }
}

/// A mirror at 45 degrees (normal (0, 1, 1)/sqrt 2) under an orthographic camera looking down
/// -Z reflects every camera ray straight up (+Y) onto a coloured Lambert ceiling at y = 3.
fn mirror_scene() -> Scene {
    let mirror = quad(
        [
            Vec3::new(-2.0, -2.0, 2.0),
            Vec3::new(2.0, -2.0, 2.0),
            Vec3::new(2.0, 2.0, -2.0),
            Vec3::new(-2.0, 2.0, -2.0),
        ],
        0,
    );
    let ceiling = quad(
        [
            Vec3::new(-6.0, 3.0, -6.0),
            Vec3::new(6.0, 3.0, -6.0),
            Vec3::new(6.0, 3.0, 6.0),
            Vec3::new(-6.0, 3.0, 6.0),
        ],
        1,
    );
    let meshes = vec![mirror, ceiling];
    let chrome = Material {
        name: "mirror".into(),
        metallic: 1.0,
        roughness: 0.0,
        ..Material::default()
    };
    Scene::new(
        "mirror",
        meshes.clone(),
        vec![
            chrome,
            Material::diffuse("ceiling", Vec3::new(0.2, 0.5, 0.8)),
        ],
        placed(&meshes),
        orthographic(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, 1.0),
    )
}

/// The worst albedo and normal errors against the ceiling's.
fn through_the_mirror(aov: &AovImages) -> (f64, f64) {
    (
        worst(&aov.albedo, |_| Some([0.2, 0.5, 0.8])).0,
        worst(&aov.normal, |_| Some([0.0, -1.0, 0.0])).0,
    )
}

#[test]
fn through_a_mirror_albedo_and_normal_are_the_reflected_objects() {
    let Some(gpu) = common::gpu("through_a_mirror_albedo_and_normal_are_the_reflected_objects")
    else {
        return;
    };
    const SIZE: u32 = 16;
    let scene = mirror_scene();
    // A path that Russian roulette ends at the ceiling still recorded it; 1 bounce is enough.
    let (_, aov) = render_aovs(&gpu, &scene, aov_settings(SIZE, 2), 4);
    let (albedo, normal) = through_the_mirror(&aov);
    assert!(
        albedo < 2e-3,
        "albedo through the mirror off the ceiling's by {albedo}"
    );
    assert!(
        normal < 2e-3,
        "normal through the mirror off the ceiling's by {normal}"
    );
    // Depth and position are the mirror's: the camera plane is z = 5 and the mirror z = -y.
    for (i, p) in aov.position.iter().enumerate() {
        assert!((p[1] + p[2]).abs() < 1e-4, "position off the mirror: {p:?}");
        assert!(
            (aov.depth[i] - (5.0 + p[1])).abs() < 1e-4,
            "depth {} at {p:?}",
            aov.depth[i]
        );
    }

    // Planted: the mirror taken as the surface (tests/trace_aov_no_mirror_chain.rgen).
    let planted = RenderSettings {
        backend: Backend::Pipeline,
        raygen_override: Some(&vkrt::shaders::TESTS_TRACE_AOV_NO_MIRROR_CHAIN_RGEN),
        ..aov_settings(SIZE, 2)
    };
    let (_, bad) = render_aovs(&gpu, &scene, planted, 4);
    let (albedo, normal) = through_the_mirror(&bad);
    assert!(
        albedo > 0.1 && normal > 0.1,
        "a shader that stops at the mirror passed (albedo {albedo}, normal {normal})"
    );
    // And the real pipeline backend agrees with ray queries.
    let pipeline = RenderSettings {
        backend: Backend::Pipeline,
        ..aov_settings(SIZE, 2)
    };
    let (_, good) = render_aovs(&gpu, &scene, pipeline, 4);
    let (albedo, normal) = through_the_mirror(&good);
    assert!(
        albedo < 2e-3 && normal < 2e-3,
        "the pipeline backend's AOVs: {albedo}, {normal}"
    );
}

#[test]
fn the_variance_aov_predicts_the_spread_of_independent_renders() {
    let Some(gpu) = common::gpu("the_variance_aov_predicts_the_spread_of_independent_renders")
    else {
        return;
    };
    // Inside the furnace every pixel has the same distribution; 64x64 pixels, 16 spp a block,
    // independent numbers so that two blocks are independent estimates. The spread's sum over
    // 4096 pixels has a relative standard deviation near sqrt(2 / 4096) = 0.022 (more with the
    // paths' tails), so +-10% is over 3 of them, and a 20% bias is not.
    let scene = vkrt::scene::builtin::furnace_sphere(1.0, 0.6);
    const SIZE: u32 = 64;
    const SPP: u32 = 16;
    for per_dispatch in [1, 4] {
        let settings = RenderSettings {
            sampler: SamplerKind::Independent,
            samples_per_dispatch: per_dispatch,
            ..aov_settings(SIZE, 16)
        };
        let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &scene).expect("upload"));
        let mut tracer =
            Progressive::new(&gpu.ctx, scene_gpu, &scene.camera, settings).expect("path tracer");
        tracer.render(SPP, |_| {}).expect("render");
        let first = tracer.read_image().expect("image");
        let v1 = tracer.read_aovs().expect("aovs").variance;
        tracer.render(SPP, |_| {}).expect("render");
        let both = tracer.read_image().expect("image");
        let v12 = tracer.read_aovs().expect("aovs").variance;
        // Block 2's own mean from the running means; E[(m1 - m2)^2] = 2 var(m1) = 4 var(m12).
        let mut spread = 0.0;
        let (mut predicted, mut predicted_both) = (0.0, 0.0);
        for i in 0..(SIZE * SIZE) as usize {
            for c in 0..3 {
                let m1 = first[4 * i + c] as f64;
                let m2 = 2.0 * both[4 * i + c] as f64 - m1;
                spread += (m1 - m2) * (m1 - m2);
                predicted += 2.0 * v1[i][c] as f64;
                predicted_both += 4.0 * v12[i][c] as f64;
            }
        }
        let ratio = spread / predicted;
        let ratio_both = spread / predicted_both;
        println!("{per_dispatch} per dispatch: spread / predicted {ratio:.3} (after one block), {ratio_both:.3} (after two)");
        let within = |r: f64| (0.9..1.1).contains(&r);
        assert!(within(ratio), "variance after one block: ratio {ratio}");
        assert!(
            within(ratio_both),
            "variance after two blocks: ratio {ratio_both}"
        );
        // The comparison rejects the samples' variance (not divided by n) and a 20% bias.
        assert!(!within(spread / (predicted * SPP as f64)));
        assert!(!within(spread / (predicted * 0.8)));
    }
}

#[test]
fn aovs_leave_the_beauty_bit_for_bit_unchanged() {
    let Some(gpu) = common::gpu("aovs_leave_the_beauty_bit_for_bit_unchanged") else {
        return;
    };
    let scene = vkrt::scene::builtin::cornell_box();
    for backend in [Backend::Query, Backend::Pipeline] {
        let plain = RenderSettings {
            backend,
            samples_per_dispatch: 2,
            ..common::settings(24, 24, 6, 11)
        };
        let with_aovs = RenderSettings {
            aov: true,
            ..plain.clone()
        };
        let a = common::render(&gpu.ctx, &scene, plain, 6);
        let (b, _) = render_aovs(&gpu, &scene, with_aovs, 6);
        let differ = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x.to_bits() != y.to_bits())
            .count();
        assert_eq!(
            differ, 0,
            "{backend:?}: {differ} values of the beauty changed with AOVs on"
        );
    }
}
