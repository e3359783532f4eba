//! glTF files rendered on the device: the real models give finite, lit images (written to
//! target/test-output/ for looking at), and a glTF export of the built-in Cornell box renders to
//! the same image as the built-in one.

mod common;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use common::{gpu, render, settings};
use std::path::{Path, PathBuf};
use vkrt::scene::gltf::{load, LoadOptions};
use vkrt::scene::{builtin, Environment};

fn asset(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/assets")
        .join(rel)
}

fn output_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-output");
    std::fs::create_dir_all(&dir).expect("test output directory");
    dir
}

#[test]
fn real_models_render_finite_lit_images() {
    let Some(gpu) = gpu("real_models_render_finite_lit_images") else {
        return;
    };
    for (file, name) in [
        ("DamagedHelmet/DamagedHelmet.gltf", "helmet"),
        ("DamagedHelmet/DamagedHelmet.glb", "helmet_glb"),
        ("Suzanne/Suzanne.gltf", "suzanne"),
    ] {
        let mut scene = load(
            &asset(file),
            &LoadOptions {
                camera: None,
                aspect: 1.0,
            },
        )
        .unwrap_or_else(|e| panic!("{file}: {e}"));
        // What `vkrt render` does for a file without punctual lights.
        scene.environment = Environment::Uniform(glam::Vec3::ONE);
        let (w, h) = (64u32, 64u32);
        let rgba = render(&gpu.ctx, &scene, settings(w, h, 8, 1), 8);
        assert!(
            rgba.iter().all(|v| v.is_finite()),
            "{file}: non-finite pixels"
        );
        // The model covers the middle of the framed view: it must be neither empty (pure
        // background 1) nor black.
        let centre = &rgba[4 * ((h / 2 * w + w / 2) as usize)..][..3];
        let luminance = 0.2126 * centre[0] + 0.7152 * centre[1] + 0.0722 * centre[2];
        assert!(
            luminance > 0.005 && (centre.iter().any(|&c| (c - 1.0).abs() > 1e-3)),
            "{file}: centre pixel {centre:?} is black or background"
        );
        let out = output_dir().join(format!("{name}.png"));
        vkrt::output::write_png(&out, w, h, &rgba).expect("png");
        println!("{file}: wrote {}", out.display());
    }
}

#[test]
fn gltf_cornell_box_renders_like_the_built_in_one() {
    let Some(gpu) = gpu("gltf_cornell_box_renders_like_the_built_in_one") else {
        return;
    };
    let dir = output_dir();
    let path = dir.join("cornell_export.gltf");
    let original = builtin::cornell_box();
    gltf_writer::export_scene(&original).write_embedded(&path);
    let loaded = load(
        &path,
        &LoadOptions {
            camera: None,
            aspect: 1.0,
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
