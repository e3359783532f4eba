//! KHR_materials_iridescence on the glass lobe (shaders_glsl/lib/bsdf_dielectric.glsl through
//! lib/bsdf.glsl, run by shaders_glsl/tests/material_sampling_body.glsl):
//! - smooth iridescent glass reflects, per channel, the exact Fresnel mixed by the factor with
//!   the film's reflectance (the f64 model of tests/support/iridescence_f64.rs, over the glass's
//!   F0), and transmits the rest (radiance's 1/eta^2 undone): entering a volume, thin-walled,
//!   and from inside (the film seen at the refracted angle outside; total internal reflection
//!   past the critical angle). The sampler's means are those shares only if it chooses the
//!   event with the probability its weights assume, so this checks the split as well. A planted
//!   glass without its film fails;
//! - rough iridescent glass: every sample's pdf and weight are bsdf_pdf and
//!   bsdf_eval / bsdf_pdf (what MIS needs), and reflection plus transmission stays at most 1.
//!   The facets are sampled as for plain glass, whose chi-square fits are tests/glass_bsdf.rs';
//! - in a render, an analytic pane (the film's reflectance in every pixel, not the bare 0.04),
//!   and Khronos' IridescenceLamp loads with both of its films.

use crate::common;
use crate::glass_bsdf::{self, fresnel, Side};
use crate::iridescence_f64;
use crate::material_sampling::{Params, MODE_FURNACE, MODE_SAMPLE};
use vkrt::shaders::{
    Shader, TESTS_MATERIAL_SAMPLING_COMP, TESTS_MATERIAL_SAMPLING_GLASS_NO_FILM_COMP,
};

const IOR: f64 = glass_bsdf::IOR as f64;
/// (factor, film IOR, thickness in nm): films that reflect far from the bare glass.
const FILMS: [(f32, f32, f32); 3] = [(1.0, 1.8, 400.0), (1.0, 2.4, 250.0), (0.5, 1.3, 550.0)];

fn params(
    mode: u32,
    degrees: f32,
    roughness: f32,
    side: Side,
    film: (f32, f32, f32),
    seed: u32,
) -> Params {
    let t = degrees.to_radians();
    Params {
        wo_roughness: [t.sin(), 0.0, t.cos(), roughness],
        base_metallic: [1.0, 1.0, 1.0, 0.0],
        ior_eta_transmission_specular: [IOR as f32, side.eta(), 1.0, 1.0],
        coat: [0.0; 4],
        sheen: [0.0; 4],
        anisotropy: [0.0, film.0, film.1, film.2],
        diffuse_transmission: [1.0, 1.0, 1.0, 0.0],
        mode,
        variant: seed % 2,
        thin: (side == Side::Thin) as u32,
        seed,
    }
}

/// The model: what smooth glass reflects per channel, seen at cos_i from `side`.
fn reflectance(cos_i: f64, side: Side, (factor, film_ior, thickness): (f32, f32, f32)) -> [f64; 3] {
    let eta = side.eta() as f64;
    let fr = fresnel(cos_i, eta);
    if fr >= 1.0 {
        return [1.0; 3];
    }
    let c = if side == Side::Leaving {
        (1.0 - (1.0 - cos_i * cos_i) / (eta * eta)).sqrt()
    } else {
        cos_i
    };
    let f0 = ((IOR - 1.0) / (IOR + 1.0)).powi(2);
    let film = iridescence_f64::fresnel(1.0, film_ior as f64, c, thickness as f64, [f0; 3]);
    film.map(|f| fr + (f.min(1.0) - fr) * factor as f64)
}

/// Per channel: the mean reflected weight and its standard error, and the mean of all weights
/// with transmission's 1/eta^2 undone and its standard error.
fn smooth_shares(
    ctx: &std::sync::Arc<vkrt::gpu::Context>,
    shader: &Shader,
    p: &Params,
    eta: f64,
) -> ([f64; 3], [f64; 3], [f64; 3], [f64; 3]) {
    const N: u32 = 1 << 15;
    let records = common::compute::draw_vec4s(ctx, shader, p, 3 * N);
    let (mut sum, mut sum2) = ([0.0f64; 3], [0.0f64; 3]);
    let (mut total, mut total2) = ([0.0f64; 3], [0.0f64; 3]);
    for r in records.chunks_exact(3) {
        let flag = r[0][3];
        for c in 0..3 {
            let w = r[1][c] as f64;
            let unscaled = if flag == 1.0 {
                sum[c] += w;
                sum2[c] += w * w;
                w
            } else if flag == 2.0 && p.thin == 0 {
                w * eta * eta
            } else if flag == 2.0 {
                w
            } else {
                0.0
            };
            total[c] += unscaled;
            total2[c] += unscaled * unscaled;
        }
    }
    let n = N as f64;
    let mean = sum.map(|s| s / n);
    let se_of = |s: [f64; 3], s2: [f64; 3]| {
        [0, 1, 2].map(|c| ((s2[c] / n - (s[c] / n).powi(2)).max(0.0) / n).sqrt())
    };
    (
        mean,
        se_of(sum, sum2),
        total.map(|t| t / n),
        se_of(total, total2),
    )
}

/// The cases: each side under each film, at an angle that turns with the film (70 degrees from
/// inside is past the critical angle: everything reflects).
fn smooth_cases() -> Vec<(Side, (f32, f32, f32), f32)> {
    let mut out = Vec::new();
    for side in [Side::Entering, Side::Leaving, Side::Thin] {
        for (k, film) in FILMS.into_iter().enumerate() {
            out.push((side, film, [0.0f32, 40.0, 70.0][k]));
        }
    }
    out
}

/// The worst disagreement of smooth glass's reflected share with the model, in standard errors
/// beyond the f32 allowance, over `cases`; and whether reflection plus transmission was 1.
fn worst_smooth(shader: &Shader, cases: &[(Side, (f32, f32, f32), f32)]) -> Option<(f64, String)> {
    let gpu = common::gpu("smooth iridescent glass")?;
    let mut worst = (0.0f64, String::new());
    let mut seed = 5;
    for &(side, film, degrees) in cases {
        seed += 1;
        let p = params(MODE_SAMPLE, degrees, 0.0, side, film, seed);
        let (r, se, total, total_se) = smooth_shares(&gpu.ctx, shader, &p, side.eta() as f64);
        let want = reflectance((degrees as f64).to_radians().cos(), side, film);
        for c in 0..3 {
            assert!(
                (total[c] - 1.0).abs() < 5.0 * total_se[c] + 1e-3,
                "{side:?} {film:?} at {degrees}: reflection plus transmission {total:?}"
            );
            // Roughness 0 is GGX alpha 1e-3: its facets tilt by about that, and f32.
            let z = ((r[c] - want[c]).abs() - 1e-3).max(0.0) / se[c].max(1e-6);
            if z > worst.0 {
                worst = (z, format!("{side:?} {film:?} at {degrees} deg: reflects {r:?} +- {se:?}, the model {want:?}"));
            }
        }
    }
    gpu.assert_no_validation_messages();
    println!("worst smooth case: {:.1} se ({})", worst.0, worst.1);
    Some(worst)
}

#[test]
fn smooth_iridescent_glass_reflects_the_film_and_transmits_the_rest() {
    let Some((z, case)) = worst_smooth(&TESTS_MATERIAL_SAMPLING_COMP, &smooth_cases()) else {
        return;
    };
    assert!(z < 5.0, "{case}");
}

#[test]
fn glass_without_its_film_is_rejected() {
    let Some((z, case)) = worst_smooth(
        &TESTS_MATERIAL_SAMPLING_GLASS_NO_FILM_COMP,
        // One case: the bare glass misses the film by hundreds of standard errors.
        &smooth_cases()[..1],
    ) else {
        return;
    };
    assert!(z > 5.0, "the glass without its film passed: {case}");
}

#[test]
fn rough_iridescent_glass_samples_what_it_evaluates_and_gains_no_energy() {
    let Some(gpu) =
        common::gpu("rough_iridescent_glass_samples_what_it_evaluates_and_gains_no_energy")
    else {
        return;
    };
    let mut seed = 40;
    for side in [Side::Entering, Side::Leaving, Side::Thin] {
        for (roughness, degrees) in [(0.3f32, 45.0f32), (0.6, 0.0), (0.6, 80.0)] {
            seed += 1;
            let film = FILMS[(seed % 3) as usize];
            let p = params(MODE_SAMPLE, degrees, roughness, side, film, seed);
            let records = common::compute::draw_vec4s(
                &gpu.ctx,
                &TESTS_MATERIAL_SAMPLING_COMP,
                &p,
                3 * 20_000,
            );
            let (mut worst_pdf, mut worst_weight) = (0.0f64, 0.0f64);
            for r in records.chunks_exact(3).filter(|r| r[0][3] != 0.0) {
                let (pdf, pdf_eval) = (r[1][3] as f64, r[2][3] as f64);
                worst_pdf = worst_pdf.max((pdf - pdf_eval).abs() / pdf.max(pdf_eval));
                for (&weight, &eval) in r[1][..3].iter().zip(&r[2][..3]) {
                    let want = eval as f64 / pdf_eval;
                    worst_weight = worst_weight.max((weight as f64 - want).abs() / want.max(1e-3));
                }
            }
            let case = format!("{side:?} roughness {roughness} {film:?} at {degrees} deg");
            println!("{case}: MIS pdf {worst_pdf:.1e}, weight {worst_weight:.1e}");
            // As for plain glass (tests/glass_bsdf.rs): f32 near the critical angle.
            assert!(
                worst_pdf < 5e-3 && worst_weight < 1e-3,
                "{case}: MIS pdf {worst_pdf}, weight {worst_weight}"
            );
            let f = common::compute::draw_vec4s(
                &gpu.ctx,
                &TESTS_MATERIAL_SAMPLING_COMP,
                &Params {
                    mode: MODE_FURNACE,
                    ..p
                },
                256,
            );
            // 256 x 256 weights of at most about 1: a standard error near 3e-3.
            let albedo = f.iter().map(|r| r[1] as f64).sum::<f64>() / f.len() as f64;
            assert!(albedo <= 1.0 + 1e-2, "{case}: albedo {albedo}");
        }
    }
    gpu.assert_no_validation_messages();
}

/// The film reaches the glass in a render: a smooth thin-walled iridescent pane seen straight
/// down by an orthographic camera, under a sky of radiance 1 over a black ground, is the film's
/// reflectance at normal incidence in every pixel (what it transmits sees the ground). Without
/// the film it would be the bare glass's 0.04 grey.
#[test]
fn an_iridescent_pane_renders_the_films_reflectance() {
    use crate::common::{assert_converges_to, converges_in_channel, gpu, render, settings};
    use crate::gltf_writer::GltfWriter;
    use glam::{Mat4, Vec3};
    use serde_json::json;
    use vkrt::scene::environment::EnvironmentMap;
    use vkrt::scene::gltf::{load, LoadOptions};
    use vkrt::scene::{Camera, Environment, Projection};
    let Some(gpu) = gpu("an_iridescent_pane_renders_the_films_reflectance") else {
        return;
    };
    let (factor, film_ior, thickness) = FILMS[0];
    let mut w = GltfWriter::new();
    let material = w.add(
        "materials",
        json!({
            "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.0},
            "extensions": {
                "KHR_materials_transmission": {"transmissionFactor": 1.0},
                "KHR_materials_iridescence": {"iridescenceFactor": factor,
                    "iridescenceIor": film_ior, "iridescenceThicknessMaximum": thickness}
            }
        }),
    );
    w.use_extension("KHR_materials_transmission", false);
    w.use_extension("KHR_materials_iridescence", false);
    let corners = [
        Vec3::new(-1.0, 0.0, -1.0),
        Vec3::new(1.0, 0.0, -1.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(-1.0, 0.0, 1.0),
    ];
    let mesh = w.simple_mesh(&corners, Some(&[0, 2, 1, 0, 3, 2]), Some(material));
    let node = w.node(json!({ "mesh": mesh }));
    w.scene(&[node]);
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("pane-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("test folder");
    let path = dir.join("pane.gltf");
    w.write_embedded(&path);
    let mut scene = load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let (mw, mh) = (16u32, 8u32);
    scene.environment = Environment::Map(EnvironmentMap {
        name: "sky over black".into(),
        width: mw,
        height: mh,
        texels: (0..mw * mh)
            .map(|i| {
                if i / mw < mh / 2 {
                    Vec3::ONE
                } else {
                    Vec3::ZERO
                }
            })
            .collect(),
        rotation: 0.0,
    });
    let eye = Vec3::new(0.0, 2.0, 0.0);
    scene.camera = Camera {
        transform: Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Z).inverse(),
        projection: Projection::Orthographic { ymag: 0.5 },
    };
    let rgba = render(&gpu.ctx, &scene, settings(32, 32, 4, 7), 1024);
    gpu.assert_no_validation_messages();
    let want = reflectance(1.0, Side::Thin, FILMS[0]);
    assert_converges_to(&rgba, want, 5.0, "iridescent pane");
    let bare = fresnel(1.0, IOR);
    assert!(
        (0..3).any(|c| converges_in_channel(&rgba, c, bare, 5.0).is_err()),
        "the pane reflects as bare glass ({bare})"
    );
}

/// Khronos' IridescenceLamp (its textures reduced, tests/data/khronos/README.md) loads with both
/// films as the file gives them: the metal's, and the glass globe's over its transmission.
#[test]
fn the_iridescence_lamp_loads_with_its_films() {
    use vkrt::scene::gltf::{load, LoadOptions};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/khronos/IridescenceLamp/glTF-256/IridescenceLamp.gltf");
    let lamp = load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let film = |name: &str| {
        let m = (lamp.materials.iter())
            .find(|m| m.name == name)
            .unwrap_or_else(|| panic!("no material {name}"));
        (m.transmission, m.iridescence.expect("a film"))
    };
    let (transmission, globe) = film("IridescenceLampTransmissionIridescence");
    assert_eq!(transmission, 1.0);
    assert_eq!((globe.factor, globe.ior), (1.0, 1.67));
    assert_eq!((globe.thickness_min, globe.thickness_max), (395.0, 405.0));
    assert!(globe.thickness_texture.is_some());
    let (transmission, metal) = film("IridescenceLampIridescence");
    assert_eq!(transmission, 0.0);
    assert_eq!((metal.factor, metal.ior), (1.0, 1.8));
    assert_eq!((metal.thickness_min, metal.thickness_max), (485.0, 515.0));
}
