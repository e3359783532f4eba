//! Ray-traced AO on lavapipe: the rasterized G-buffer, depth reconstruction and AO rays.
//! - An unoccluded plane has AO exactly 1 in every pixel.
//! - Closed form: with unlimited radius, a floor point at distance x from the foot of a very wide
//!   wall of height h has AO = 1/2 + x / (2 sqrt(x^2 + h^2)); checked along a line of pixels of
//!   the converged, unfiltered AO (the box filter over each pixel computed on the CPU).

mod common;

use glam::{Mat4, Vec3, Vec4Swizzles};
use std::sync::Arc;
use vkrt::render::ao::{AoRenderer, AoSettings};
use vkrt::render::SceneGpu;
use vkrt::scene::{Camera, Instance, Material, Mesh, Primitive, Projection, Scene};

/// A quad with corners `o`, `o + u`, `o + u + v`, `o + v`, front face towards u x v.
fn quad(o: Vec3, u: Vec3, v: Vec3) -> Primitive {
    let n = u.cross(v).normalize();
    Primitive {
        positions: vec![o, o + u, o + u + v, o + v],
        normals: vec![n; 4],
        tangents: Vec::new(),
        uv0: Vec::new(),
        uv1: Vec::new(),
        indices: vec![0, 1, 2, 0, 2, 3],
        material: 0,
    }
}

fn scene(name: &str, prims: Vec<Primitive>, camera: Camera) -> Scene {
    let meshes: Vec<Mesh> = prims
        .into_iter()
        .enumerate()
        .map(|(i, p)| Mesh::single(&format!("{name} {i}"), p))
        .collect();
    let instances = (0..meshes.len() as u32)
        .map(|mesh| Instance {
            mesh,
            transform: Mat4::IDENTITY,
        })
        .collect();
    Scene::new(
        name,
        meshes,
        vec![Material::diffuse("grey", Vec3::splat(0.5))],
        instances,
        camera,
    )
}

/// A floor (y = 0, front face up) of half side `half`.
fn floor(half: f32) -> Primitive {
    quad(
        Vec3::new(-half, 0.0, half),
        Vec3::new(2.0 * half, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -2.0 * half),
    )
}

fn render_ao(
    ctx: &Arc<vkrt::gpu::Context>,
    scene: &Scene,
    settings: AoSettings,
    frames: u32,
) -> Vec<f32> {
    let gpu = Arc::new(SceneGpu::upload(ctx, scene).expect("upload"));
    let mut ao = AoRenderer::new(ctx, gpu, &scene.camera, settings).expect("ao renderer");
    ao.render(frames, |_| {}).expect("render");
    assert_eq!(ao.frames_done(), frames);
    ao.read_image().expect("readback")
}

#[test]
fn unoccluded_plane_is_one_everywhere() {
    let Some(gpu) = common::gpu("unoccluded_plane_is_one_everywhere") else {
        return;
    };
    // Looking down at a plane at an angle, so depth varies across the image; with a bounded
    // and an unlimited radius.
    let camera = Camera::look_at(Vec3::new(0.0, 2.0, 3.0), Vec3::ZERO, 40f32.to_radians());
    let s = scene("plane", vec![floor(1000.0)], camera);
    for radius in [None, Some(0.5)] {
        let settings = AoSettings {
            width: 48,
            height: 32,
            radius,
            rays: 4,
            seed: 3,
        };
        let rgba = render_ao(&gpu.ctx, &s, settings, 4);
        let wrong: Vec<(usize, f32)> = rgba
            .chunks_exact(4)
            .enumerate()
            .filter(|(_, p)| p[0] != 1.0 || p[1] != 1.0 || p[2] != 1.0)
            .map(|(i, p)| (i, p[0]))
            .collect();
        assert!(
            wrong.is_empty(),
            "radius {radius:?}: {} pixels are not 1: {:?}",
            wrong.len(),
            &wrong[..wrong.len().min(8)]
        );
    }
}

/// The closed form of AO on a floor at distance x from the foot of an infinitely wide wall of
/// height h (the wall hides the solid angle above its top edge's elevation; cosine weighting).
fn wall_ao(x: f64, h: f64) -> f64 {
    0.5 + x / (2.0 * (x * x + h * h).sqrt())
}

/// The floor point (y = 0) the camera sees at image position (px, py), as camera.glsl's
/// `camera_ray` builds rays.
fn floor_hit(camera: &Camera, w: u32, h: u32, px: f64, py: f64) -> Option<Vec3> {
    let Projection::Perspective { yfov, .. } = camera.projection else {
        unreachable!()
    };
    let t = (yfov as f64 * 0.5).tan();
    let aspect = w as f64 / h as f64;
    let ndc = (px / w as f64 * 2.0 - 1.0, py / h as f64 * 2.0 - 1.0);
    let local = Vec3::new((ndc.0 * t * aspect) as f32, (-ndc.1 * t) as f32, -1.0);
    let m = camera.transform;
    let origin = m.w_axis.xyz();
    let dir = (m * local.extend(0.0)).xyz().normalize();
    if dir.y >= 0.0 {
        return None;
    }
    Some(origin + dir * (-origin.y / dir.y))
}

#[test]
fn wall_closed_form_along_a_line_of_pixels() {
    let Some(gpu) = common::gpu("wall_closed_form_along_a_line_of_pixels") else {
        return;
    };
    wall_case(&gpu, 1.0, 1000.0);
}

/// A very tall wall: AO tends to 1/2 at its foot.
#[test]
fn very_tall_wall_gives_one_half_at_its_foot() {
    let Some(gpu) = common::gpu("very_tall_wall_gives_one_half_at_its_foot") else {
        return;
    };
    wall_case(&gpu, 1000.0, 1.0e5);
}

/// Floor and a wall at z = 0 from y = 0 to `h`, `2 half` wide, facing +z.
fn wall_case(gpu: &common::GpuTest, h: f32, half: f32) {
    let wall = quad(
        Vec3::new(-half, 0.0, 0.0),
        Vec3::new(2.0 * half, 0.0, 0.0),
        Vec3::new(0.0, h, 0.0),
    );
    // High above the floor in front of the wall, looking nearly straight down.
    let camera = Camera::look_at(
        Vec3::new(0.0, 20.0, 1.6),
        Vec3::new(0.0, 0.0, 1.5),
        9f32.to_radians(),
    );
    let s = scene("wall", vec![floor(half), wall], camera.clone());
    let (w, ht) = (16u32, 64u32);
    let (rays, frames) = (64u32, 64u32);
    let rgba = render_ao(
        &gpu.ctx,
        &s,
        AoSettings {
            width: w,
            height: ht,
            radius: None,
            rays,
            seed: 11,
        },
        frames,
    );
    let n = (rays * frames) as f64;
    let mut checked = 0;
    let mut max_err = 0.0f64;
    let mut max_z = 0.0f64;
    let mut bias = 0.0f64;
    for col in [w / 2 - 1, w / 2] {
        for row in 0..ht {
            // The box filter over the pixel, on a 6 x 6 grid.
            let mut sum = 0.0;
            let mut ok = true;
            for i in 0..6 {
                for j in 0..6 {
                    let px = col as f64 + (i as f64 + 0.5) / 6.0;
                    let py = row as f64 + (j as f64 + 0.5) / 6.0;
                    match floor_hit(&camera, w, ht, px, py) {
                        // Away from the foot (where the pixel may see the wall itself).
                        Some(p) if p.z > 0.05 => sum += wall_ao(p.z as f64, h as f64),
                        _ => ok = false,
                    }
                }
            }
            if !ok {
                continue;
            }
            let expected = sum / 36.0;
            let got = rgba[((row * w + col) * 4) as usize] as f64;
            let sigma = (expected * (1.0 - expected) / n).sqrt().max(1e-4);
            let err = got - expected;
            max_err = max_err.max(err.abs());
            max_z = max_z.max(err.abs() / sigma);
            bias += err;
            checked += 1;
        }
    }
    bias /= checked as f64;
    println!(
        "wall of height {h}: {checked} pixels, max |error| {max_err:.5}, max z {max_z:.2}, mean error {bias:.5} \
         ({n} rays a pixel)"
    );
    assert!(checked >= 64, "only {checked} pixels checked");
    // Per pixel, 5 binomial standard errors (a Sidak bound over ~128 pixels at 0.01 is ~3.8).
    assert!(max_z < 5.0, "max z {max_z:.2} (max error {max_err:.5})");
    // No bias: the mean error over the line within 4 standard errors of that mean.
    let sigma_mean = 0.5 / (n * checked as f64).sqrt();
    assert!(
        bias.abs() < 4.0 * sigma_mean,
        "mean error {bias:.5} vs sigma {sigma_mean:.5}"
    );
}
