//! Ray-traced AO on lavapipe (validation with sync validation on: any message fails a test).
//! - An unoccluded plane has AO exactly 1 in every pixel, at every combination of filter, half
//!   resolution and interleaving.
//! - Closed form: with unlimited radius, a floor point at distance x from the foot of a very wide
//!   wall of height h has AO = 1/2 + x / (2 sqrt(x^2 + h^2)); checked along a line of pixels of
//!   the converged, unfiltered AO (the box filter over each pixel computed on the CPU), and 1/2
//!   at the foot of a very tall wall.
//! - Convergence: filters off, N frames against a high-sample reference within noise.
//! - Blue noise lowers the error of block means against white noise.
//! - Interleaved and half-resolution output has no holes after the first frame.
//! - Motion: a filtered orbit stays close to a reference and flickers far less than no reuse.
//!   History images (depth, normal, AO history) are carried across every one of these frames.

use crate::common;

use glam::{Mat4, Vec3, Vec4Swizzles};
use std::sync::Arc;
use vkrt::render::techniques::ao::{AoFilter, AoSettings};
use vkrt::render::SceneGpu;
use vkrt::scene::{Camera, Instance, Material, Mesh, Primitive, Projection, Scene};
use vkrt::session::{AoImage, AoSession};

/// A quad with corners `o`, `o + u`, `o + u + v`, `o + v`, front face towards u x v.
fn quad(o: Vec3, u: Vec3, v: Vec3) -> Primitive {
    let n = u.cross(v).normalize();
    Primitive {
        positions: vec![o, o + u, o + u + v, o + v],
        normals: vec![n; 4],
        tangents: Vec::new(),
        uv0: Vec::new(),
        uv1: Vec::new(),
        colors: Vec::new(),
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
    let mut ao = AoSession::new(ctx, gpu, &scene.camera, settings).expect("ao renderer");
    ao.render(frames, |_| {}).expect("render");
    assert_eq!(ao.frames_done(), frames);
    ao.read_image().expect("readback")
}

/// Every combination of filter, half resolution and interleaving.
fn stage_combinations() -> Vec<(AoFilter, bool, bool)> {
    let mut all = Vec::new();
    for filter in [AoFilter::Off, AoFilter::Temporal, AoFilter::Full] {
        for half_res in [false, true] {
            for interleave in [false, true] {
                all.push((filter, half_res, interleave));
            }
        }
    }
    all
}

#[test]
fn unoccluded_plane_is_one_everywhere() {
    let Some(gpu) = common::gpu("unoccluded_plane_is_one_everywhere") else {
        return;
    };
    // Looking down at a plane at an angle, so depth varies across the image; with a bounded
    // and an unlimited radius, through every stage combination (4 frames: every interleaved
    // pixel traced once).
    let camera = Camera::look_at(Vec3::new(0.0, 2.0, 3.0), Vec3::ZERO, 40f32.to_radians());
    let s = scene("plane", vec![floor(1000.0)], camera);
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &s).expect("upload"));
    for (filter, half_res, interleave) in stage_combinations() {
        for radius in [None, Some(0.5)] {
            let settings = AoSettings {
                width: 48,
                height: 32,
                radius,
                rays: 2,
                seed: 3,
                filter,
                half_res,
                interleave,
                ..Default::default()
            };
            let mut ao = AoSession::new(&gpu.ctx, scene_gpu.clone(), &s.camera, settings)
                .expect("ao renderer");
            ao.render(4, |_| {}).expect("render");
            let image = ao.read_ao().expect("readback");
            let wrong: Vec<(usize, f32)> = image
                .ao
                .iter()
                .enumerate()
                .filter(|(_, &a)| a != 1.0)
                .map(|(i, &a)| (i, a))
                .collect();
            let holes = (0..image.ao.len())
                .filter(|&i| image.background[i] || image.support[i] <= 0.0)
                .count();
            let what = format!(
                "filter {filter}, half res {half_res}, interleave {interleave}, radius {radius:?}"
            );
            assert!(
                wrong.is_empty(),
                "{what}: {} pixels are not 1: {:?}",
                wrong.len(),
                &wrong[..wrong.len().min(8)]
            );
            assert_eq!(holes, 0, "{what}: background or pixels with no sample");
        }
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
            ..Default::default()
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

/// One AO render of `scene` from its camera: the image after `frames` frames.
fn ao_image(
    ctx: &Arc<vkrt::gpu::Context>,
    scene_gpu: &Arc<SceneGpu>,
    camera: &Camera,
    settings: AoSettings,
    frames: u32,
) -> AoImage {
    let mut ao = AoSession::new(ctx, scene_gpu.clone(), camera, settings).expect("ao renderer");
    ao.render(frames, |_| {}).expect("render");
    ao.read_ao().expect("readback")
}

fn cornell(size: u32) -> (Scene, AoSettings) {
    let s = vkrt::scene::builtin::cornell_box();
    let settings = AoSettings {
        width: size,
        height: size,
        ..Default::default()
    };
    (s, settings)
}

/// Convergence: with filters off, the AO after N frames of one ray matches a high-sample
/// reference of the same view within noise, pixel by pixel (the z-score of each pixel against
/// the Bernoulli standard error of both renders), and without bias over the image. Run at full
/// resolution and at half resolution with interleaving (the reference then has the same AO
/// pixels: its own settings, many rays).
#[test]
fn filters_off_converge_to_a_high_sample_reference() {
    let Some(gpu) = common::gpu("filters_off_converge_to_a_high_sample_reference") else {
        return;
    };
    let (s, base) = cornell(40);
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &s).expect("upload"));
    for (half_res, interleave) in [(false, false), (true, true)] {
        let settings = AoSettings {
            half_res,
            interleave,
            seed: 5,
            ..base.clone()
        };
        // 32 samples a pixel in both cases (interleaving traces a pixel every fourth frame).
        let frames = if interleave { 128 } else { 32 };
        let n = 32.0;
        let got = ao_image(&gpu.ctx, &scene_gpu, &s.camera, settings.clone(), frames);
        let (ref_frames, ref_rays) = (if interleave { 64 } else { 16 }, 32u32);
        let n_ref = (ref_frames / if interleave { 4 } else { 1 }) as f64 * ref_rays as f64;
        let reference = ao_image(
            &gpu.ctx,
            &scene_gpu,
            &s.camera,
            AoSettings {
                rays: ref_rays,
                seed: 99,
                ..settings
            },
            ref_frames,
        );
        let (mut count, mut outliers, mut max_z, mut bias, mut mean_z2) = (0, 0, 0.0f64, 0.0, 0.0);
        for (i, (&a, &r)) in got.ao.iter().zip(&reference.ao).enumerate() {
            if reference.background[i] {
                continue;
            }
            assert!(got.support[i] > 0.0, "pixel {i} has no sample");
            let p = (r as f64).clamp(0.02, 0.98);
            // Per frame the estimate is Bernoulli in the pixel-averaged AO: p(1-p) bounds it
            // (and the reference's many rays per frame only lower theirs).
            let sigma = (p * (1.0 - p) * (1.0 / n + 1.0 / n_ref)).sqrt();
            let z = (a as f64 - r as f64) / sigma;
            max_z = max_z.max(z.abs());
            mean_z2 += z * z;
            bias += a as f64 - r as f64;
            outliers += (z.abs() > 3.5) as usize;
            count += 1;
        }
        bias /= count as f64;
        mean_z2 /= count as f64;
        println!(
            "half res {half_res}, interleave {interleave}: {count} pixels, mean z^2 {mean_z2:.3}, \
             max |z| {max_z:.2}, {outliers} beyond 3.5, mean error {bias:.5}"
        );
        assert!(count > 1000, "{count} pixels");
        // Beyond 3.5 sigma: 0.05% of a normal; allow 0.5%.
        assert!(
            outliers * 200 <= count,
            "{outliers} of {count} pixels beyond 3.5 sigma"
        );
        // Mean z^2 is 1 for a calibrated estimate (less: the bound is loose where rays agree).
        assert!(mean_z2 < 1.3, "mean z^2 {mean_z2:.3}");
        let sigma_mean = 0.5 * (1.0 / n + 1.0 / n_ref).sqrt() / (count as f64).sqrt();
        assert!(
            bias.abs() < 4.0 * sigma_mean,
            "mean error {bias:.5} vs sigma {sigma_mean:.5}"
        );
    }
}

/// Blue-noise stratification: in one frame of one ray a pixel, neighbouring pixels' errors
/// cancel, so the error of 4x4 block means against a converged reference is well below white
/// noise's (with white noise block means are 16 independent samples).
#[test]
fn blue_noise_lowers_the_error_of_block_means() {
    let Some(gpu) = common::gpu("blue_noise_lowers_the_error_of_block_means") else {
        return;
    };
    let (s, base) = cornell(64);
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &s).expect("upload"));
    let reference = ao_image(
        &gpu.ctx,
        &scene_gpu,
        &s.camera,
        AoSettings {
            rays: 64,
            ..base.clone()
        },
        16,
    );
    let block_rmse = |image: &AoImage| {
        let (mut sum, mut blocks) = (0.0f64, 0);
        for by in 0..16 {
            for bx in 0..16 {
                let (mut a, mut r, mut all) = (0.0f64, 0.0f64, true);
                for y in 0..4 {
                    for x in 0..4 {
                        let i = ((by * 4 + y) * 64 + bx * 4 + x) as usize;
                        all &= !reference.background[i];
                        a += image.ao[i] as f64;
                        r += reference.ao[i] as f64;
                    }
                }
                if all {
                    sum += ((a - r) / 16.0).powi(2);
                    blocks += 1;
                }
            }
        }
        (sum / blocks as f64).sqrt()
    };
    // Average over several frames (independent rotations) so the comparison is not luck.
    let mut rmse = [0.0f64; 2];
    for (k, blue_noise) in [false, true].into_iter().enumerate() {
        for seed in 0..8 {
            let one = ao_image(
                &gpu.ctx,
                &scene_gpu,
                &s.camera,
                AoSettings {
                    blue_noise,
                    seed,
                    ..base.clone()
                },
                1,
            );
            rmse[k] += block_rmse(&one) / 8.0;
        }
    }
    println!(
        "4x4 block-mean RMSE of one frame: white {:.4}, blue {:.4} (ratio {:.3})",
        rmse[0],
        rmse[1],
        rmse[1] / rmse[0]
    );
    assert!(
        rmse[1] < 0.8 * rmse[0],
        "blue noise {:.4} vs white {:.4}",
        rmse[1],
        rmse[0]
    );
}

/// Interleaved and half-resolution output has no holes after the first frame: every pixel that
/// shows a surface has at least one sample behind it, at every filter setting, and its AO is in
/// [0, 1].
#[test]
fn interleaved_and_half_resolution_output_has_no_holes() {
    let Some(gpu) = common::gpu("interleaved_and_half_resolution_output_has_no_holes") else {
        return;
    };
    let (s, base) = cornell(61); // odd: the last AO row and column are partial blocks
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &s).expect("upload"));
    for (filter, half_res, interleave) in stage_combinations() {
        if !half_res && !interleave {
            continue;
        }
        let settings = AoSettings {
            filter,
            half_res,
            interleave,
            ..base.clone()
        };
        for frames in [1, 2, 5] {
            let image = ao_image(&gpu.ctx, &scene_gpu, &s.camera, settings.clone(), frames);
            let surface = image.background.iter().filter(|&&b| !b).count();
            assert!(surface > 3000, "{surface} surface pixels");
            let holes: Vec<usize> = (0..image.ao.len())
                .filter(|&i| !image.background[i])
                .filter(|&i| image.support[i] <= 0.0 || !(0.0..=1.0).contains(&image.ao[i]))
                .collect();
            assert!(
                holes.is_empty(),
                "filter {filter}, half res {half_res}, interleave {interleave}, {frames} frames: \
                 {} holes, first at {:?}",
                holes.len(),
                holes.first().map(|&i| (i % 61, i / 61))
            );
        }
    }
}

/// The camera of frame `k` of a slow orbit (0.4 degrees a frame) about the Cornell box's
/// vertical axis, from its default view.
fn orbit(camera: &Camera, k: u32) -> Camera {
    let centre = Vec3::new(0.0, 0.5, 0.0);
    let eye = camera.transform.w_axis.xyz();
    let rotation = glam::Quat::from_rotation_y((0.4 * k as f32).to_radians());
    let mut c = Camera::look_at(centre + rotation * (eye - centre), centre, camera.yfov());
    c.projection = camera.projection;
    c
}

/// Mean absolute frame-to-frame difference of `sequence` over pixels that the reference says
/// did not change (static regions: AO moved by under 0.01 between the frames).
fn flicker(sequence: &[AoImage], reference: &[AoImage]) -> f64 {
    let (mut sum, mut count) = (0.0f64, 0usize);
    for k in 1..sequence.len() {
        for i in 0..sequence[k].ao.len() {
            let (r0, r1) = (&reference[k - 1], &reference[k]);
            if r0.background[i] || r1.background[i] || (r1.ao[i] - r0.ao[i]).abs() >= 0.01 {
                continue;
            }
            sum += (sequence[k].ao[i] - sequence[k - 1].ao[i]).abs() as f64;
            count += 1;
        }
    }
    sum / count as f64
}

/// Motion: 30 frames of a slow orbit, rendered with temporal + spatial + A-Trous reuse (one ray
/// a pixel, after 16 frames of looking at the start), with no reuse and one ray, and as a
/// reference with 256 samples a pixel per frame. The filtered sequence stays close to the
/// reference every frame (mean absolute error under 0.06; 0.09 at half resolution with
/// interleaving, a sixteenth of the rays), and flickers at least 15 times less than the
/// unfiltered one in static regions. Measured (lavapipe, 64x64): error 0.041 (worst 0.051),
/// flicker 23x less; half resolution + interleave 0.069 (worst 0.078), 34x less. Without the
/// temporal stage (history capped at one sample) spatial reuse and A-Trous alone reach 9.6x and
/// 9.4x, which this bound rejects.
#[test]
fn filtered_orbit_stays_close_to_the_reference_and_does_not_flicker() {
    let Some(gpu) = common::gpu("filtered_orbit_stays_close_to_the_reference_and_does_not_flicker")
    else {
        return;
    };
    let (s, base) = cornell(64);
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &s).expect("upload"));
    let frames = 30;
    let poses: Vec<Camera> = (0..frames).map(|k| orbit(&s.camera, k)).collect();
    let sequence = |settings: AoSettings, per_pose: u32, warm_up: u32| -> Vec<AoImage> {
        let mut ao =
            AoSession::new(&gpu.ctx, scene_gpu.clone(), &poses[0], settings).expect("ao renderer");
        if warm_up > 0 {
            ao.render(warm_up, |_| {}).expect("warm-up");
        }
        poses
            .iter()
            .map(|pose| {
                ao.set_camera(pose).expect("camera");
                ao.render(per_pose, |_| {}).expect("render");
                ao.read_ao().expect("readback")
            })
            .collect()
    };
    let reference = sequence(
        AoSettings {
            rays: 64,
            seed: 1,
            ..base.clone()
        },
        4,
        0,
    );
    let unfiltered = sequence(
        AoSettings {
            seed: 2,
            ..base.clone()
        },
        1,
        0,
    );
    let unfiltered_flicker = flicker(&unfiltered, &reference);
    for (half_res, interleave, max_error, flicker_factor) in
        [(false, false, 0.06, 15.0), (true, true, 0.09, 15.0)]
    {
        let filtered = sequence(
            AoSettings {
                filter: AoFilter::Full,
                half_res,
                interleave,
                seed: 3,
                ..base.clone()
            },
            1,
            16,
        );
        let errors: Vec<f64> = filtered
            .iter()
            .zip(&reference)
            .map(|(f, r)| {
                let (mut sum, mut n) = (0.0f64, 0);
                for i in 0..f.ao.len() {
                    if !r.background[i] {
                        sum += (f.ao[i] - r.ao[i]).abs() as f64;
                        n += 1;
                    }
                }
                sum / n as f64
            })
            .collect();
        let worst = errors.iter().cloned().fold(0.0, f64::max);
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let filtered_flicker = flicker(&filtered, &reference);
        println!(
            "orbit, half res {half_res}, interleave {interleave}: mean absolute error vs reference \
             {mean:.4} (worst frame {worst:.4}); flicker {filtered_flicker:.4} vs unfiltered \
             {unfiltered_flicker:.4} (x{:.1} less)",
            unfiltered_flicker / filtered_flicker
        );
        assert!(
            worst < max_error,
            "worst frame error {worst:.4}: {errors:?}"
        );
        assert!(
            filtered_flicker * flicker_factor < unfiltered_flicker,
            "flicker {filtered_flicker:.4} vs unfiltered {unfiltered_flicker:.4}"
        );
    }
}

/// A still camera: the temporal history is the unfiltered running mean (every pixel keeps its own
/// history, whatever surfaces or background the jitter lands on), and the full filter's bias (a
/// blur brightens the convex AO profile near creases; the Cornell box is mostly creases) is
/// small after 32 frames and gone once the history is long enough for the A-Trous radius to
/// have shrunk to nothing (160 frames).
#[test]
fn filters_on_a_still_camera_keep_the_mean() {
    let Some(gpu) = common::gpu("filters_on_a_still_camera_keep_the_mean") else {
        return;
    };
    let (s, base) = cornell(48);
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &s).expect("upload"));
    let mean = |a: &AoImage| {
        let surface = (0..a.ao.len()).filter(|&i| !a.background[i]);
        surface.clone().map(|i| a.ao[i] as f64).sum::<f64>() / surface.count() as f64
    };
    // The unfiltered reference of each frame count is rendered once and shared by its filters.
    let mut unfiltered_of: std::collections::HashMap<u32, AoImage> = Default::default();
    for (filter, frames, max_shift) in [
        (AoFilter::Temporal, 32, 1e-4),
        (AoFilter::Full, 32, 0.03),
        (AoFilter::Full, 160, 0.002),
    ] {
        let unfiltered = unfiltered_of
            .entry(frames)
            .or_insert_with(|| ao_image(&gpu.ctx, &scene_gpu, &s.camera, base.clone(), frames));
        let image = ao_image(
            &gpu.ctx,
            &scene_gpu,
            &s.camera,
            AoSettings {
                filter,
                ..base.clone()
            },
            frames,
        );
        let shift = mean(&image) - mean(unfiltered);
        println!(
            "still camera, {frames} frames, filter {filter}: mean {:.4} vs unfiltered {:.4} \
             (shift {shift:+.4})",
            mean(&image),
            mean(unfiltered),
        );
        assert!(
            shift.abs() < max_shift,
            "filter {filter}, {frames} frames: mean shifted by {shift:+.5}"
        );
    }
}

/// AO's display encoding runs on the GPU (post/display.comp with no tone map, the end of the AO chain): the
/// normal view of the Cornell box (every channel different) encoded there matches the CPU's
/// exact sRGB encoding of the same linear image within one step of 255. Negative controls on
/// the same bytes: no sRGB curve, and red and blue swapped, are both far outside one step.
#[test]
fn ao_display_encoding_on_the_gpu_matches_the_cpu_srgb() {
    let Some(gpu) = common::gpu("ao_display_encoding_on_the_gpu_matches_the_cpu_srgb") else {
        return;
    };
    let s = vkrt::scene::builtin::cornell_box();
    let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &s).expect("upload"));
    let settings = AoSettings {
        width: 40,
        height: 32,
        rays: 1,
        ..Default::default()
    };
    let mut ao = AoSession::new(&gpu.ctx, scene_gpu, &s.camera, settings).expect("ao");
    ao.set_output(vkrt::render::techniques::ao::AoOutput::Normal);
    ao.render(2, |_| {}).expect("render");
    let rgba = ao.read_rgba().expect("linear");
    let gpu_bytes = ao.read_display().expect("display");
    let cpu_bytes = vkrt::output::srgb_rgba8(&rgba);
    assert_eq!(gpu_bytes.len(), cpu_bytes.len());
    let worst = |reference: &[u8]| common::worst_byte_difference(&gpu_bytes, reference);
    let real = worst(&cpu_bytes);
    let linear: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| {
            let e = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
            [e(p[0]), e(p[1]), e(p[2]), 255]
        })
        .collect();
    let swapped: Vec<u8> = cpu_bytes
        .chunks_exact(4)
        .flat_map(|p| [p[2], p[1], p[0], p[3]])
        .collect();
    let (a, b) = (worst(&linear), worst(&swapped));
    println!("GPU vs CPU sRGB: {real}/255; vs no curve {a}/255; vs red and blue swapped {b}/255");
    assert!(real <= 1, "GPU and CPU encodings differ by {real}/255");
    assert!(
        a > 8 && b > 8,
        "the comparison cannot tell a missing curve ({a}) or swapped channels ({b})"
    );
}

#[test]
fn glass_lets_ambient_light_through() {
    let Some(gpu) = common::gpu("glass_lets_ambient_light_through") else {
        return;
    };
    // The camera sits between a floor and a roof 0.3 above it and sees only the floor; with an
    // unlimited radius every AO ray meets the roof. Opaque, it occludes all; glass
    // (transmission 1) nothing; half-transmissive, half the rays (coverage hashed per ray).
    let camera = Camera::look_at(
        Vec3::new(0.0, 0.2, 0.0),
        Vec3::new(0.0, 0.0, -0.1),
        60f32.to_radians(),
    );
    let roof = quad(
        Vec3::new(-1000.0, 0.3, 1000.0),
        Vec3::new(2000.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -2000.0),
    );
    for (transmission, want, tolerance) in
        [(0.0f32, 0.0f64, 0.0f64), (1.0, 1.0, 0.0), (0.5, 0.5, 0.03)]
    {
        let mut s = scene("roof", vec![floor(1000.0), roof.clone()], camera.clone());
        s.materials.push(Material {
            transmission,
            ..Material::diffuse("roof", Vec3::splat(0.5))
        });
        s.meshes[1].primitives[0].material = 1;
        let settings = AoSettings {
            width: 48,
            height: 32,
            radius: None,
            rays: 4,
            seed: 5,
            filter: AoFilter::Off,
            ..Default::default()
        };
        let image = render_ao(&gpu.ctx, &s, settings, 4);
        let ao: Vec<f64> = image.chunks_exact(4).map(|p| p[0] as f64).collect();
        let mean = ao.iter().sum::<f64>() / ao.len() as f64;
        println!("roof transmission {transmission}: mean AO {mean:.4}");
        assert!(
            (mean - want).abs() <= tolerance,
            "transmission {transmission}: mean AO {mean}, want {want}"
        );
    }
}
