//! A mirrored (negative-determinant) instance shades as the mirror image of the unmirrored one.
//!
//! One scene, symmetric about the plane x = 0: a floor, a camera on the plane looking along it,
//! an object on the right, and the same mesh placed on the left through a transform with scale
//! (-1, 1, 1). The object is everything a mirror can get wrong: a one-sided emitter that the
//! camera sees from its front (the winding reverses under a mirror, the emitting side must not),
//! a glossy surface with smooth vertex normals that differ from the geometric normal, vertex
//! tangents and a normal map tilted along both tangent axes (the bitangent must turn around), and
//! a texture whose UVs follow the mirror. The image must then be symmetric: each pixel against
//! the pixel mirrored across the centre column, with Welch's t-test over independent blocks,
//! Sidak-corrected over the pixels.
//!
//! Negative controls at the same sample count: the pipeline backend with the mirror flip removed
//! from surface.glsl (`VKRT_PLANTED_IGNORE_MIRROR`), and a scene whose left copy is translated
//! instead of mirrored (same handedness), must both be rejected.

use crate::common;

use common::{gpu, luminance_blocks, pixels_that_differ, settings};
use glam::{Mat4, Vec2, Vec3, Vec4};
use vkrt::render::Backend;
use vkrt::scene::{
    Camera, Environment, Filter, Image, Instance, Material, Mesh, Primitive, Sampler, Scene,
    Texture, TextureRef, Wrap,
};
use vkrt::session::RenderSettings;
use vkrt::shaders::TESTS_TRACE_IGNORE_MIRROR_RGEN;

/// Family-wise significance over the pixels of one comparison.
const ALPHA: f64 = 0.01;
const WIDTH: u32 = 40;
const HEIGHT: u32 = 28;
/// 12 blocks of 48 samples: enough to see the planted defects in dozens of pixels (see the
/// printed counts), a few seconds on lavapipe.
const BLOCKS: u32 = 12;
const SPP: u32 = 48;

/// How the left copy is placed.
#[derive(Clone, Copy, PartialEq)]
enum LeftCopy {
    Mirrored,
    /// The control: same handedness, at the mirrored position.
    Translated,
}

/// A 4x4 tangent-space normal map tilted towards +u and +v (so a bitangent that does not turn
/// around under the mirror tilts the wrong way), and a base-colour texture darker on one side.
fn textures(scene: &mut Scene) -> (TextureRef, TextureRef) {
    let n = Vec3::new(0.35, 0.3, 0.89).normalize();
    let encode = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
    let normal: Vec<u8> = (0..16)
        .flat_map(|_| [encode(n.x), encode(n.y), encode(n.z), 255])
        .collect();
    let colour: Vec<u8> = (0..16)
        .flat_map(|i| {
            if i % 4 < 2 {
                [230, 200, 160, 255]
            } else {
                [90, 140, 220, 255]
            }
        })
        .collect();
    scene.images = vec![
        Image {
            name: "normal".into(),
            width: 4,
            height: 4,
            pixels: normal,
        },
        Image {
            name: "colour".into(),
            width: 4,
            height: 4,
            pixels: colour,
        },
    ];
    scene.samplers = vec![Sampler {
        mag_filter: Filter::Nearest,
        min_filter: Filter::Nearest,
        mipmap_filter: None,
        wrap_s: Wrap::ClampToEdge,
        wrap_t: Wrap::ClampToEdge,
    }];
    scene.textures = vec![
        Texture {
            name: "normal".into(),
            image: 0,
            sampler: 0,
        },
        Texture {
            name: "colour".into(),
            image: 1,
            sampler: 0,
        },
    ];
    (TextureRef::new(0), TextureRef::new(1))
}

/// The object, in its own frame (placed at x > 0 on the right): a bent glossy panel and an
/// emitting triangle facing the camera, down and towards the middle.
fn object() -> Mesh {
    let panel = Primitive {
        positions: vec![
            Vec3::new(0.0, 0.0, -0.4),
            Vec3::new(0.7, 0.0, 0.1),
            Vec3::new(0.6, 0.8, 0.0),
            Vec3::new(0.0, 0.7, -0.3),
        ],
        // Bent towards -x at the top: interpolated normals differ from the facet's.
        normals: vec![
            Vec3::new(-0.2, 0.1, 1.0).normalize(),
            Vec3::new(0.3, 0.0, 1.0).normalize(),
            Vec3::new(0.0, 0.4, 1.0).normalize(),
            Vec3::new(-0.5, 0.3, 1.0).normalize(),
        ],
        tangents: vec![Vec4::new(1.0, 0.0, -0.2, 1.0); 4],
        uv0: vec![
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
        ],
        indices: vec![0, 1, 2, 0, 2, 3],
        material: 1,
        ..Primitive::default()
    };
    // Counter-clockwise seen from `facing`: the emitting side.
    let facing = Vec3::new(-0.35, -0.3, 0.9);
    let c = Vec3::new(0.3, 1.1, 0.2);
    let (t, b) = facing.normalize().any_orthonormal_pair();
    let positions = vec![c + 0.25 * t, c + 0.25 * b, c - 0.2 * t - 0.2 * b];
    let ccw = (positions[1] - positions[0])
        .cross(positions[2] - positions[0])
        .dot(facing)
        > 0.0;
    let light = Primitive {
        positions,
        indices: if ccw { vec![0, 1, 2] } else { vec![0, 2, 1] },
        material: 2,
        ..Primitive::default()
    };
    Mesh {
        name: "object".into(),
        primitives: vec![panel, light],
    }
}

fn scene(left: LeftCopy) -> Scene {
    let floor = Primitive {
        positions: vec![
            Vec3::new(-3.0, 0.0, -3.0),
            Vec3::new(-3.0, 0.0, 3.0),
            Vec3::new(3.0, 0.0, 3.0),
            Vec3::new(3.0, 0.0, -3.0),
        ],
        indices: vec![0, 1, 2, 0, 2, 3],
        material: 0,
        ..Primitive::default()
    };
    let mut s = Scene::new(
        "mirrored instances",
        vec![Mesh::single("floor", floor), object()],
        Vec::new(),
        Vec::new(),
        Camera::look_at(
            Vec3::new(0.0, 1.3, 3.2),
            Vec3::new(0.0, 0.5, 0.0),
            45f32.to_radians(),
        ),
    );
    let (normal, colour) = textures(&mut s);
    s.materials = vec![
        Material::diffuse("floor", Vec3::splat(0.6)),
        Material {
            metallic: 0.6,
            roughness: 0.35,
            specular: 1.0,
            base_color_texture: Some(colour),
            normal_texture: Some(normal),
            ..Material::diffuse("panel", Vec3::ONE)
        },
        Material::emitter("light", Vec3::splat(0.5), Vec3::new(6.0, 5.0, 4.0)),
    ];
    let right = Mat4::from_translation(Vec3::new(0.45, 0.0, -0.2));
    let mirror = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
    let left_transform = match left {
        LeftCopy::Mirrored => mirror * right,
        // The object spans x in [0, 0.7]: this puts it where the mirror image is.
        LeftCopy::Translated => Mat4::from_translation(Vec3::new(-1.15, 0.0, -0.2)),
    };
    s.instances = vec![
        Instance {
            mesh: 0,
            transform: Mat4::IDENTITY,
        },
        Instance {
            mesh: 1,
            transform: right,
        },
        Instance {
            mesh: 1,
            transform: left_transform,
        },
    ];
    s.environment = Environment::Uniform(Vec3::splat(0.15));
    s.validate().expect("valid scene");
    s
}

/// The blocks with every row reversed: pixel (x, y) becomes (W - 1 - x, y).
fn flipped(blocks: &[Vec<f64>]) -> Vec<Vec<f64>> {
    blocks
        .iter()
        .map(|b| {
            b.chunks_exact(WIDTH as usize)
                .flat_map(|row| row.iter().rev().copied())
                .collect()
        })
        .collect()
}

/// Pixels that differ from their mirror images, and the pixel count.
fn asymmetric_pixels(test: &str, left: LeftCopy, planted: bool) -> Option<(usize, usize)> {
    let gpu = gpu(test)?;
    let s = scene(left);
    let base = RenderSettings {
        backend: if planted {
            Backend::Pipeline
        } else {
            Backend::Query
        },
        raygen_override: planted.then_some(&TESTS_TRACE_IGNORE_MIRROR_RGEN),
        ..settings(WIDTH, HEIGHT, 4, 77)
    };
    let blocks = luminance_blocks(&gpu.ctx, &s, base, BLOCKS, SPP);
    // Left and right halves only: the centre column (if any) is its own mirror image, and each
    // pair counted once.
    let half = |b: &[Vec<f64>]| -> Vec<Vec<f64>> {
        b.iter()
            .map(|img| {
                img.chunks_exact(WIDTH as usize)
                    .flat_map(|row| row[..WIDTH as usize / 2].iter().copied())
                    .collect()
            })
            .collect()
    };
    let (rejected, pixels) = pixels_that_differ(&half(&blocks), &half(&flipped(&blocks)), ALPHA);
    let mean = blocks.iter().flatten().sum::<f64>() / (blocks.len() * blocks[0].len()) as f64;
    // The mean luminance as a picture to look at (target/tmp/mirrored_instances-PID/<test>.png).
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("mirrored_instances-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let grey: Vec<f32> = (0..blocks[0].len())
        .flat_map(|p| {
            let v = (blocks.iter().map(|b| b[p]).sum::<f64>() / blocks.len() as f64) as f32;
            [v, v, v, 1.0]
        })
        .collect();
    vkrt::output::write_png(&dir.join(format!("{test}.png")), WIDTH, HEIGHT, &grey).expect("png");
    println!("{test}: mean luminance {mean:.4}; {rejected} of {pixels} pixel pairs differ at family-wise alpha {ALPHA}");
    Some((rejected, pixels))
}

#[test]
fn a_mirrored_instance_shades_as_the_mirror_image() {
    let Some((rejected, _)) = asymmetric_pixels(
        "a_mirrored_instance_shades_as_the_mirror_image",
        LeftCopy::Mirrored,
        false,
    ) else {
        return;
    };
    // Under symmetry the family-wise level says: no pair at all, but for a 1% chance.
    assert!(
        rejected <= 1,
        "{rejected} pixel pairs differ from their mirror images"
    );
}

#[test]
fn a_renderer_that_ignores_the_mirror_is_caught() {
    let Some((rejected, pixels)) = asymmetric_pixels(
        "a_renderer_that_ignores_the_mirror_is_caught",
        LeftCopy::Mirrored,
        true,
    ) else {
        return;
    };
    // Ten times what the symmetric scene may show (it shows none but for a 1% chance).
    assert!(
        rejected >= 10,
        "only {rejected} of {pixels} pixel pairs differ: the test cannot see a renderer that ignores mirroring"
    );
}

#[test]
fn a_copy_of_the_other_handedness_is_caught() {
    let Some((rejected, pixels)) = asymmetric_pixels(
        "a_copy_of_the_other_handedness_is_caught",
        LeftCopy::Translated,
        false,
    ) else {
        return;
    };
    assert!(
        rejected >= 10,
        "only {rejected} of {pixels} pixel pairs differ: the test cannot see a copy that is not mirrored"
    );
}
