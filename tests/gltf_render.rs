//! glTF files rendered on the device: the repository's real models (tests/data/models) render
//! finite images whose silhouette, textures and emission match what a CPU ray cast of the loaded
//! model predicts, and a glTF export of the built-in Cornell box renders to the same image as the
//! built-in one. Images go to a per-process temporary folder for looking at.

use crate::common;
use crate::gltf_writer;

use common::{gpu, render, settings};
use glam::{Vec2, Vec3};
use std::path::{Path, PathBuf};
use vkrt::scene::gltf::{load, LoadOptions};
use vkrt::scene::texture::srgb_to_linear;
use vkrt::scene::{builtin, Environment, Projection, Scene};

fn model(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/models")
        .join(rel)
}

/// Per process and per test (both tests of this binary run at once).
fn output_dir(test: &str) -> PathBuf {
    common::cli::temp_dir(test)
}

const SIZE: u32 = 96;
const SPP: u32 = 16;
/// Sub-pixel rays per axis of the CPU ray cast.
const SUB: u32 = 3;

/// What the CPU sees through each of a pixel's SUB x SUB sub-pixel positions: the UV of the
/// nearest hit, or None for the background.
fn ray_cast(scene: &Scene) -> Vec<Vec<Option<Vec2>>> {
    let cam = &scene.camera;
    let Projection::Perspective { yfov, .. } = cam.projection else {
        panic!("framed cameras are perspective");
    };
    let tan = (0.5 * yfov).tan();
    let origin = cam.position();
    let tris: Vec<([Vec3; 3], [Vec2; 3])> = scene
        .instances
        .iter()
        .flat_map(|inst| {
            scene.meshes[inst.mesh as usize]
                .primitives
                .iter()
                .flat_map(move |p| {
                    (0..p.triangle_count()).map(move |t| {
                        (
                            p.triangle(t).map(|v| inst.transform.transform_point3(v)),
                            p.triangle_uv(t, 0),
                        )
                    })
                })
        })
        .collect();
    let (lo, hi) = scene.bounds().expect("bounds");
    let (centre, radius) = (0.5 * (lo + hi), 0.5 * (hi - lo).length());
    let mut out = Vec::with_capacity((SIZE * SIZE) as usize);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let mut subs = Vec::new();
            for k in 0..SUB * SUB {
                // As camera.glsl: ndc from pixel + jitter, image rows going down.
                let j = Vec2::new((k % SUB) as f32 + 0.5, (k / SUB) as f32 + 0.5) / SUB as f32;
                let ndc = (Vec2::new(x as f32, y as f32) + j) / SIZE as f32 * 2.0 - 1.0;
                let d = cam
                    .transform
                    .transform_vector3(Vec3::new(ndc.x * tan, -ndc.y * tan, -1.0))
                    .normalize();
                let oc = origin - centre;
                let b = oc.dot(d);
                if b * b - (oc.length_squared() - radius * radius) < 0.0 {
                    subs.push(None);
                    continue;
                }
                let mut best: Option<(f32, Vec2)> = None;
                for ([p0, p1, p2], [t0, t1, t2]) in &tris {
                    // Moller-Trumbore, both faces.
                    let (e1, e2) = (*p1 - *p0, *p2 - *p0);
                    let pv = d.cross(e2);
                    let det = e1.dot(pv);
                    if det.abs() < 1e-12 {
                        continue;
                    }
                    let tv = origin - *p0;
                    let u = tv.dot(pv) / det;
                    let qv = tv.cross(e1);
                    let v = d.dot(qv) / det;
                    let t = e2.dot(qv) / det;
                    if u < 0.0 || v < 0.0 || u + v > 1.0 || t <= 0.0 {
                        continue;
                    }
                    if best.is_none_or(|(bt, _)| t < bt) {
                        best = Some((t, *t0 * (1.0 - u - v) + *t1 * u + *t2 * v));
                    }
                }
                subs.push(best.map(|(_, uv)| uv));
            }
            out.push(subs);
        }
    }
    out
}

/// The texels of `image` within `margin` texels of `uv` (repeat wrap).
fn texels_near(scene: &Scene, image: usize, uv: Vec2, margin: i64) -> Vec<[u8; 4]> {
    let img = &scene.images[image];
    let (w, h) = (i64::from(img.width), i64::from(img.height));
    let (cx, cy) = (
        (uv.x * w as f32).floor() as i64,
        (uv.y * h as f32).floor() as i64,
    );
    let mut out = Vec::new();
    for dy in -margin..=margin {
        for dx in -margin..=margin {
            let (x, y) = ((cx + dx).rem_euclid(w), (cy + dy).clamp(0, h - 1));
            out.push(img.texel(x as u32, y as u32));
        }
    }
    out
}

/// The pixels whose every sub-pixel ray hits the model where `texel_ok` holds for every texel of
/// `image` within 2 texels (texture filtering and mip levels blur no further at this size).
fn pure(
    scene: &Scene,
    cast: &[Vec<Option<Vec2>>],
    image: usize,
    texel_ok: impl Fn([u8; 4]) -> bool,
) -> Vec<usize> {
    (0..cast.len())
        .filter(|&i| {
            cast[i].iter().all(|s| {
                s.is_some_and(|uv| texels_near(scene, image, uv, 2).into_iter().all(&texel_ok))
            })
        })
        .collect()
}

/// Mean and standard error of channel `c` of `rgba` over `pixels`.
fn mean_se(rgba: &[f32], pixels: &[usize], c: usize) -> (f64, f64) {
    let n = pixels.len() as f64;
    let xs: Vec<f64> = pixels.iter().map(|&i| f64::from(rgba[4 * i + c])).collect();
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, (var / n).sqrt())
}

/// Every way `rgba` disagrees with the CPU ray cast of `scene`: non-finite or negative values;
/// background where the model is, or anything but the environment's exact 1 where it is not.
fn silhouette_faults(file: &str, rgba: &[f32], cast: &[Vec<Option<Vec2>>]) -> Vec<String> {
    let mut faults = Vec::new();
    if !rgba.iter().all(|v| v.is_finite() && *v >= 0.0) {
        faults.push(format!("{file}: non-finite or negative values"));
    }
    // A pixel is judged only where it and its 8 neighbours agree: the render's jitter covers
    // the whole pixel, the CPU's SUB x SUB rays only part of it.
    let n = SIZE as i64;
    let around = |i: usize, f: fn(&Option<Vec2>) -> bool| {
        let (x, y) = (i as i64 % n, i as i64 / n);
        (-1..=1).all(|dy| {
            (-1..=1).all(|dx| {
                let (x, y) = ((x + dx).clamp(0, n - 1), (y + dy).clamp(0, n - 1));
                cast[(y * n + x) as usize].iter().all(f)
            })
        })
    };
    let (mut misses, mut hits, mut bad_misses, mut bad_hits) = (0, 0, 0, 0);
    for i in 0..cast.len() {
        let px = &rgba[4 * i..4 * i + 3];
        let background = px.iter().all(|&c| (c - 1.0).abs() < 1e-5);
        if around(i, Option::is_none) {
            misses += 1;
            bad_misses += usize::from(!background);
        } else if around(i, Option::is_some) {
            hits += 1;
            let lum = 0.2126 * px[0] + 0.7152 * px[1] + 0.0722 * px[2];
            bad_hits += usize::from(background || lum < 0.01);
        }
    }
    println!(
        "{file}: {hits} model pixels ({bad_hits} look like background or black), {misses} \
         background pixels ({bad_misses} are not the environment)"
    );
    if hits < (SIZE * SIZE / 8) as usize || bad_hits > 0 || bad_misses > 0 {
        faults.push(format!(
            "{file}: silhouette differs from the CPU ray cast: {bad_hits} of {hits} model pixels \
             look like background or black, {bad_misses} of {misses} background pixels are not"
        ));
    }
    faults
}

/// Beacon's textures and emission against the loaded model: the difference between a render and
/// one of the same model without emission is, on lamp pixels, the lamp texel's decoded colour
/// (emissive factor 1) and elsewhere 0, within 4 standard errors plus 0.03 for texture filtering
/// that still reaches a judged pixel; orange base-colour panels are red (R - B > 0.25 against
/// about 0.55 expected), grey ones neutral (|R - B| < 0.1).
fn beacon_faults(
    file: &str,
    scene: &Scene,
    cast: &[Vec<Option<Vec2>>],
    rgba: &[f32],
    dark: &[f32],
) -> Vec<String> {
    let mut faults = Vec::new();
    let m = &scene.materials[0];
    let emissive = scene.textures[m.emissive_texture.expect("emissive").texture as usize].image;
    let base = scene.textures[m.base_color_texture.expect("base colour").texture as usize].image;
    let lamp_texel: [u8; 4] = scene.images[emissive as usize]
        .pixels
        .chunks_exact(4)
        .find(|t| t[..3] != [0, 0, 0])
        .expect("a lamp texel")
        .try_into()
        .unwrap();
    let want =
        Vec3::from_array([0, 1, 2].map(|c| srgb_to_linear(f32::from(lamp_texel[c]) / 255.0)))
            * m.emission;
    let lamps = pure(scene, cast, emissive as usize, |t| t == lamp_texel);
    let unlit = pure(scene, cast, emissive as usize, |t| t[..3] == [0, 0, 0]);
    let diff: Vec<f32> = rgba.iter().zip(dark).map(|(a, b)| a - b).collect();
    for (what, pixels, want) in [("lamp", &lamps, want), ("unlit", &unlit, Vec3::ZERO)] {
        for c in 0..3 {
            let (mean, se) = mean_se(&diff, pixels, c);
            let ok = pixels.len() >= 10 && (mean - f64::from(want[c])).abs() < 4.0 * se + 0.03;
            println!(
                "{file}: {what} pixels ({}): emission channel {c} {mean:.4} +- {se:.4}, want {:.4}",
                pixels.len(),
                want[c]
            );
            if !ok {
                faults.push(format!(
                    "{file}: emission on {} {what} pixels, channel {c}: {mean:.4} +- {se:.4}, want {:.4}",
                    pixels.len(),
                    want[c]
                ));
            }
        }
    }
    let no_glow = |t: [u8; 4]| t[..3] == [0, 0, 0];
    let panels = |red: bool| {
        let by_colour = pure(scene, cast, base as usize, |t| {
            let (r, b) = (i32::from(t[0]), i32::from(t[2]));
            if red {
                r > 150 && r - b > 120
            } else {
                r > 150 && (r - b).abs() < 20
            }
        });
        let unlit_set: std::collections::HashSet<usize> =
            pure(scene, cast, emissive as usize, no_glow)
                .into_iter()
                .collect();
        by_colour
            .into_iter()
            .filter(|i| unlit_set.contains(i))
            .collect::<Vec<_>>()
    };
    for (what, pixels, lo, hi) in [
        ("orange", panels(true), 0.25, 1.0),
        ("grey", panels(false), -0.1, 0.1),
    ] {
        let r_minus_b: Vec<f32> = (0..rgba.len() / 4)
            .flat_map(|i| [rgba[4 * i] - rgba[4 * i + 2]; 4])
            .collect();
        let (mean, se) = mean_se(&r_minus_b, &pixels, 0);
        println!(
            "{file}: {what} panel pixels ({}): R - B {mean:.4} +- {se:.4}, want in [{lo}, {hi}]",
            pixels.len()
        );
        if pixels.len() < 10 || !(lo..hi).contains(&mean) {
            faults.push(format!(
                "{file}: {what} panels ({} pixels) have R - B {mean:.4}, want in [{lo}, {hi}]",
                pixels.len()
            ));
        }
    }
    faults
}

fn load_model(file: &str) -> Scene {
    let mut scene = load(
        &model(file),
        &LoadOptions {
            camera: None,
            aspect: 1.0,
            ..LoadOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{file}: {e}"));
    // What `vkrt render` does for a file without punctual lights (Beacon's lamps are a glow).
    scene.environment = Environment::Uniform(Vec3::ONE);
    scene
}

#[test]
fn real_models_render_finite_lit_images() {
    let Some(gpu) = gpu("real_models_render_finite_lit_images") else {
        return;
    };
    let dir = output_dir("models");
    let s = settings(SIZE, SIZE, 8, 1);
    let mut faults = Vec::new();
    let beacon = load_model("Beacon/Beacon.gltf");
    let cast = ray_cast(&beacon);
    let mut dark_scene = beacon.clone();
    dark_scene.materials[0].emission = Vec3::ZERO;
    let dark = render(&gpu.ctx, &dark_scene, settings(SIZE, SIZE, 8, 2), SPP);
    for (file, name) in [
        ("Beacon/Beacon.gltf", "beacon"),
        ("Beacon/Beacon.glb", "beacon_glb"),
        ("Suzanne/Suzanne.gltf", "suzanne"),
    ] {
        let scene = load_model(file);
        let rgba = render(&gpu.ctx, &scene, s.clone(), SPP);
        let out = dir.join(format!("{name}.png"));
        vkrt::output::write_png(&out, SIZE, SIZE, &rgba).expect("png");
        println!("{file}: wrote {}", out.display());
        if name == "suzanne" {
            faults.extend(silhouette_faults(file, &rgba, &ray_cast(&scene)));
        } else {
            faults.extend(silhouette_faults(file, &rgba, &cast));
            faults.extend(beacon_faults(file, &scene, &cast, &rgba, &dark));
        }
    }
    assert!(faults.is_empty(), "{}", faults.join("\n"));
}

#[test]
fn gltf_cornell_box_renders_like_the_built_in_one() {
    let Some(gpu) = gpu("gltf_cornell_box_renders_like_the_built_in_one") else {
        return;
    };
    let dir = output_dir("cornell");
    let path = dir.join("cornell_export.gltf");
    let original = builtin::cornell_box();
    gltf_writer::export_scene(&original).write_embedded(&path);
    let loaded = load(
        &path,
        &LoadOptions {
            camera: None,
            aspect: 1.0,
            ..LoadOptions::default()
        },
    )
    .expect("load");
    let s = settings(48, 48, 6, 11);
    let a = render(&gpu.ctx, &original, s.clone(), 8);
    let b = render(&gpu.ctx, &loaded, s, 8);
    // Same triangles in the same order, same materials and camera: the same paths, so the same
    // bits. (The light's emission travels as factor / 17 x strength 17; for these values that
    // round trip is exact.)
    let identical = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.to_bits() == y.to_bits())
        .count();
    println!(
        "cornell built-in vs glTF: {identical}/{} values identical",
        a.len()
    );
    assert_eq!(
        identical,
        a.len(),
        "the glTF Cornell box renders differently"
    );
}
