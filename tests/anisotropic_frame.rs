//! KHR_materials_anisotropy through the whole path tracer: the direction the lobe is stretched
//! along is the tangent turned counter-clockwise by anisotropyRotation, or the direction in
//! anisotropyTexture, in the shading frame the integrator builds (lib/pathtrace.glsl,
//! lib/material.glsl). A brushed metal floor under a square light, seen at an angle:
//! - the tangent turned 45 degrees by the rotation renders as the tangent already turned;
//! - a texture holding that direction renders the same;
//! - the rotation the other way (a clockwise reading of the extension) differs, and so does
//!   the isotropic floor, so the comparisons can tell directions apart.
//!
//! Per pixel, Welch's t-test over 16 blocks, Sidak-corrected.

use crate::common;

use common::{gpu, luminance_blocks, pixels_that_differ, settings};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_PI_4;
use std::path::Path;
use vkrt::scene::{
    builtin, Anisotropy, Filter, Image, Material, Mesh, Primitive, Sampler, Scene, Texture,
    TextureRef, Wrap,
};

const ALPHA: f64 = 0.01;
const BLOCKS: u32 = 16;
const SPP: u32 = 32;

enum Direction {
    /// The vertex tangent, turned by the rotation.
    Rotated { tangent: Vec3, rotation: f32 },
    /// The tangent along +x and a texture holding the direction at 45 degrees.
    Texture,
    /// No anisotropy.
    Isotropic,
}

fn scene(direction: Direction) -> Scene {
    let mut scene = builtin::lit_plane(0.4, 2.0, 10.0, 0.8, true);
    let (tangent, anisotropy) = match direction {
        Direction::Rotated { tangent, rotation } => (
            tangent,
            Some(Anisotropy {
                strength: 1.0,
                rotation,
                texture: None,
            }),
        ),
        Direction::Texture => {
            // rg = (cos 45, sin 45) as a normal map stores xy; b = 1, the full strength.
            let c = ((0.5 + 0.5 * FRAC_PI_4.cos()) * 255.0).round() as u8;
            scene.images.push(Image {
                name: "direction".into(),
                width: 2,
                height: 2,
                pixels: [c, c, 255, 255].repeat(4),
            });
            scene.samplers.push(Sampler {
                mag_filter: Filter::Nearest,
                min_filter: Filter::Nearest,
                mipmap_filter: None,
                wrap_s: Wrap::Repeat,
                wrap_t: Wrap::Repeat,
            });
            scene.textures.push(Texture {
                name: "direction".into(),
                image: 0,
                sampler: 0,
            });
            (
                Vec3::X,
                Some(Anisotropy {
                    strength: 1.0,
                    rotation: 0.0,
                    texture: Some(TextureRef::new(0)),
                }),
            )
        }
        Direction::Isotropic => (Vec3::X, None),
    };
    let h = 3.0f32;
    let floor = Primitive {
        positions: vec![
            Vec3::new(-h, 0.0, -h),
            Vec3::new(h, 0.0, -h),
            Vec3::new(h, 0.0, h),
            Vec3::new(-h, 0.0, h),
        ],
        normals: vec![Vec3::Y; 4],
        tangents: vec![tangent.normalize().extend(1.0); 4],
        uv0: vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ],
        indices: vec![0, 3, 2, 0, 2, 1],
        material: 0,
        ..Primitive::default()
    };
    scene.meshes[0] = Mesh::single("floor", floor);
    scene.materials[0] = Material {
        metallic: 1.0,
        roughness: 0.25,
        anisotropy,
        ..Material::diffuse("brushed", Vec3::splat(0.9))
    };
    scene.camera = vkrt::scene::Camera::look_at(
        Vec3::new(0.6, 1.3, 2.2),
        Vec3::new(0.0, 0.0, -0.4),
        55f32.to_radians(),
    );
    scene
}

fn blocks(ctx: &std::sync::Arc<vkrt::gpu::Context>, s: &Scene, seed: u32) -> Vec<Vec<f64>> {
    luminance_blocks(ctx, s, settings(16, 16, 3, seed), BLOCKS, SPP)
}

/// The mean image as a grey PNG (x / (1 + x)) in target/test-output, to look at.
fn save(name: &str, runs: &[Vec<f64>]) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-output");
    std::fs::create_dir_all(&dir).expect("test output directory");
    let pixels: Vec<u8> = (0..runs[0].len())
        .map(|p| {
            let m = runs.iter().map(|r| r[p]).sum::<f64>() / runs.len() as f64;
            (255.0 * (m / (1.0 + m)).powf(1.0 / 2.2)).round() as u8
        })
        .collect();
    image::save_buffer(
        dir.join(format!("anisotropy_{name}.png")),
        &pixels,
        16,
        16,
        image::ExtendedColorType::L8,
    )
    .expect("png");
}

#[test]
fn the_anisotropy_direction_follows_tangent_rotation_and_texture() {
    let Some(gpu) = gpu("the_anisotropy_direction_follows_tangent_rotation_and_texture") else {
        return;
    };
    let turned = Vec3::new(1.0, 0.0, -1.0); // +x turned 45 degrees towards the bitangent -z
    let reference = blocks(
        &gpu.ctx,
        &scene(Direction::Rotated {
            tangent: turned,
            rotation: 0.0,
        }),
        1,
    );
    let rotated = blocks(
        &gpu.ctx,
        &scene(Direction::Rotated {
            tangent: Vec3::X,
            rotation: FRAC_PI_4,
        }),
        2,
    );
    let textured = blocks(&gpu.ctx, &scene(Direction::Texture), 3);
    let clockwise = blocks(
        &gpu.ctx,
        &scene(Direction::Rotated {
            tangent: Vec3::X,
            rotation: -FRAC_PI_4,
        }),
        4,
    );
    let isotropic = blocks(&gpu.ctx, &scene(Direction::Isotropic), 5);
    for (name, runs) in [
        ("reference", &reference),
        ("rotated", &rotated),
        ("textured", &textured),
        ("clockwise", &clockwise),
        ("isotropic", &isotropic),
    ] {
        save(name, runs);
    }
    gpu.assert_no_validation_messages();
    let (r_rot, pixels) = pixels_that_differ(&reference, &rotated, ALPHA);
    let (r_tex, _) = pixels_that_differ(&reference, &textured, ALPHA);
    let (r_cw, _) = pixels_that_differ(&reference, &clockwise, ALPHA);
    let (r_iso, _) = pixels_that_differ(&reference, &isotropic, ALPHA);
    println!(
        "of {pixels} pixels, against the turned tangent: rotation {r_rot}, texture {r_tex}, clockwise {r_cw}, isotropic {r_iso} differ"
    );
    assert!(r_rot <= 1, "the rotation does not turn the tangent");
    assert!(
        r_tex <= 1,
        "the texture's direction is not the tangent turned"
    );
    assert!(
        r_cw >= 10,
        "a clockwise rotation looks the same: the test cannot see directions"
    );
    assert!(
        r_iso >= 10,
        "the isotropic floor looks the same: the test cannot see anisotropy"
    );
}
