//! `--denoise` (src/denoise.rs, Open Image Denoise): on the Cornell box the denoised image's
//! relMSE against a reference is a clear factor below the noisy one's at the same samples, and the
//! same comparison rejects a planted wrong call (width and height swapped). `vkrt render
//! --denoise` writes the denoised RGB with the noisy image as the layer `noisy` and says so in
//! `vkrt.denoiser`. Built without the `denoise` feature (`.ci/run` builds that too), `--denoise`
//! exits 2 naming what is missing, before anything is rendered.

mod common;

use common::cli::{temp_dir, vkrt};

#[cfg(feature = "denoise")]
mod with_oidn {
    use super::*;
    use std::sync::Arc;
    use vkrt::image_error::Reference;
    use vkrt::render::{PathTracer, PathTracerSettings, SceneGpu};

    const W: u32 = 48;
    const H: u32 = 32;

    #[test]
    fn the_denoised_cornell_box_is_closer_to_the_reference_than_the_noisy_one() {
        let Some(gpu) =
            common::gpu("the_denoised_cornell_box_is_closer_to_the_reference_than_the_noisy_one")
        else {
            return;
        };
        let scene = vkrt::scene::builtin::cornell_box();
        // The reference: two independent 512-spp halves (their own noise is taken away).
        let halves: Vec<Vec<f32>> = [101, 202]
            .iter()
            .map(|&seed| common::render(&gpu.ctx, &scene, common::settings(W, H, 32, seed), 512))
            .collect();
        let reference = Reference::from_halves(&halves[0], &halves[1]);

        let settings = PathTracerSettings {
            aov: true,
            ..common::settings(W, H, 32, 7)
        };
        let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, &scene).expect("upload"));
        let mut tracer =
            PathTracer::new(&gpu.ctx, scene_gpu, &scene.camera, settings).expect("path tracer");
        tracer.render(4, |_| {}).expect("render");
        let noisy = tracer.read_image().expect("image");
        let aov = tracer.read_aovs().expect("aovs");
        let denoise = |w: u32, h: u32| vkrt::denoise::denoise(w, h, &noisy, &aov).expect("denoise");
        let clean = denoise(W, H);

        let e_noisy = reference.relmse_against(&noisy);
        let e_clean = reference.relmse_against(&clean);
        println!(
            "relMSE at 4 spp: noisy {e_noisy:.4e}, denoised {e_clean:.4e} ({:.1}x lower); \
             the reference's own {:.2e}",
            e_noisy / e_clean,
            reference.own_relmse()
        );
        assert!(
            e_clean * 3.0 < e_noisy,
            "denoising lowered relMSE only from {e_noisy:.4e} to {e_clean:.4e}"
        );
        // Planted: the image handed over as H x W. The same criterion must reject it.
        let e_swapped = reference.relmse_against(&denoise(H, W));
        println!("planted (H x W): {e_swapped:.4e}");
        assert!(
            e_swapped * 3.0 >= e_noisy,
            "a transposed call passed ({e_swapped:.4e} against noisy {e_noisy:.4e})"
        );
    }

    #[test]
    fn render_denoise_keeps_the_noisy_image_as_a_layer_and_names_the_denoiser() {
        let Some(_gpu) =
            common::gpu("render_denoise_keeps_the_noisy_image_as_a_layer_and_names_the_denoiser")
        else {
            return;
        };
        let dir = temp_dir("cli");
        let exr = dir.join("denoised.exr");
        let png = dir.join("denoised.png");
        let out = vkrt(&[
            "render",
            "--width",
            "32",
            "--height",
            "24",
            "--spp",
            "4",
            "--denoise",
            "--aov",
            "albedo",
            "-o",
            exr.to_str().unwrap(),
            "-o",
            png.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "vkrt render --denoise failed: {err}");
        assert!(String::from_utf8_lossy(&out.stdout).contains("denoised in"));
        let file = vkrt::output::read_exr_channels(&exr).expect("read the EXR");
        for name in ["R", "G", "B", "noisy.R", "noisy.G", "noisy.B", "albedo.R"] {
            assert!(file.channels.contains_key(name), "no channel {name}");
        }
        assert!(
            file.attributes
                .get("vkrt.denoiser")
                .is_some_and(|d| d.contains("Open Image Denoise")),
            "vkrt.denoiser: {:?}",
            file.attributes.get("vkrt.denoiser")
        );
        assert!(file.attributes.contains_key("vkrt.layer.noisy"));
        let changed = file.channels["R"]
            .iter()
            .zip(&file.channels["noisy.R"])
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            changed > 32 * 24 / 2,
            "only {changed} pixels changed by denoising"
        );
        assert!(file.channels["R"].iter().all(|v| v.is_finite()));
        assert!(png.exists());
    }

    #[test]
    fn bench_denoise_reports_noisy_and_denoised_errors_and_the_matching_spp() {
        let Some(_gpu) =
            common::gpu("bench_denoise_reports_noisy_and_denoised_errors_and_the_matching_spp")
        else {
            return;
        };
        let out = vkrt(&[
            "bench",
            "--denoise",
            "--width",
            "16",
            "--height",
            "16",
            "--reference-spp",
            "64",
        ]);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "vkrt bench --denoise failed: {text}");
        // | scene | size | spp | render (s) | relMSE noisy | FLIP noisy | relMSE OIDN | FLIP OIDN
        // | denoise (s) |, then
        // | scene | size | SVGF | frames | relMSE accumulated | FLIP accumulated | relMSE SVGF
        // | FLIP SVGF | ms a frame |
        let rows: Vec<Vec<&str>> = text
            .lines()
            .filter(|l| l.starts_with("| cornell |"))
            .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
            .collect();
        let (oidn, svgf): (Vec<_>, Vec<_>) = rows.iter().partition(|r| r[2].parse::<u32>().is_ok());
        let spp: Vec<&str> = oidn.iter().map(|r| r[2]).collect();
        assert_eq!(spp, ["4", "16", "64", "256"], "{text}");
        let number = |v: &str| v.parse::<f64>().is_ok_and(f64::is_finite);
        for r in &oidn {
            assert!(number(r[4]) && number(r[5]), "{r:?}");
            let flip: f64 = r[5].parse().unwrap();
            assert!((0.0..=1.0).contains(&flip), "{r:?}");
            let denoised = r[2] != "256";
            for c in 6..9 {
                assert_eq!(number(r[c]), denoised, "{r:?}");
            }
        }
        let kinds: Vec<(&str, &str)> = svgf.iter().map(|r| (r[2], r[3])).collect();
        assert_eq!(
            kinds,
            [
                ("still", "1"),
                ("still", "4"),
                ("still", "16"),
                ("still", "64"),
                ("orbit, 1 deg a frame", "16")
            ],
            "{text}"
        );
        for r in &svgf {
            assert!((4..9).all(|c| number(r[c])), "{r:?}");
        }
        assert!(
            text.contains("the noisy image reaches the denoised 16-spp relMSE"),
            "{text}"
        );
    }
}

#[test]
fn denoise_with_the_ao_mode_exits_2() {
    let dir = temp_dir("ao");
    let exr = dir.join("x.exr");
    let out = vkrt(&[
        "render",
        "--mode",
        "ao",
        "--denoise",
        "-o",
        exr.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--denoise"), "{err}");
    assert!(!exr.exists());
}

/// Only in a build without the feature (`cargo test --no-default-features --test denoise`).
#[cfg(not(feature = "denoise"))]
#[test]
fn without_oidn_denoise_exits_2_naming_what_is_missing() {
    let dir = temp_dir("missing");
    let exr = dir.join("x.exr");
    let out = vkrt(&[
        "render",
        "--spp",
        "1",
        "--denoise",
        "-o",
        exr.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("Open Image Denoise") && err.contains("`denoise`"),
        "the message does not name what is missing: {err}"
    );
    assert!(!exr.exists(), "a file was written");
}
