//! `--denoise` (src/denoise.rs, Open Image Denoise): on the Cornell box the denoised image's
//! relMSE against a reference is a clear factor below the noisy one's at the same samples, and the
//! same comparison rejects a planted wrong call (width and height swapped); the auxiliaries it
//! declares clean (cleanAux) are prefiltered, measurably closer to a high-spp render's than the
//! rendered ones (planted: the rendered ones declared clean). `vkrt render
//! --denoise` writes the denoised RGB with the noisy image as the layer `noisy` and says so in
//! `vkrt.denoiser`; so does `vkrt merge --denoise` for the merge of sample-range parts, whose
//! denoised image is closer to a higher-spp reference than the noisy merge. `vkrt bench --denoise`
//! must show the denoised image beating the noisy one at equal samples (checked on its numbers,
//! with a planted table where it does not). Built without the `denoise` feature (`.ci/run` builds
//! that too), `--denoise` exits 2 naming what is missing, before anything is rendered or merged.

mod common;

use common::cli::{temp_dir, vkrt};

#[cfg(feature = "denoise")]
mod with_oidn {
    use super::*;
    use common::cli::stderr;
    use std::path::Path;
    use std::sync::Arc;
    use vkrt::compare::metrics::Reference;
    use vkrt::render::SceneGpu;
    use vkrt::session::{Progressive, RenderSettings};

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

        let (noisy, aov) = render_with_aovs(&gpu, &scene, (W, H, 7), 4);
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

    /// A `w` x `h` render of `scene` at `spp` with its AOVs.
    fn render_with_aovs(
        gpu: &common::GpuTest,
        scene: &vkrt::scene::Scene,
        (w, h, seed): (u32, u32, u32),
        spp: u32,
    ) -> (Vec<f32>, vkrt::output::aov::AovImages) {
        let settings = RenderSettings {
            aov: true,
            ..common::settings(w, h, 32, seed)
        };
        let scene_gpu = Arc::new(SceneGpu::upload(&gpu.ctx, scene).expect("upload"));
        let mut tracer =
            Progressive::new(&gpu.ctx, scene_gpu, &scene.camera, settings).expect("path tracer");
        tracer.render(spp, |_| {}).expect("render");
        (
            tracer.read_image().expect("image"),
            tracer.read_aovs().expect("aovs"),
        )
    }

    /// Mean squared difference of two per-pixel RGB (or XYZ) images.
    fn mse(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
        let d = a
            .iter()
            .zip(b)
            .flat_map(|(a, b)| (0..3).map(|c| (a[c] - b[c]) as f64));
        d.map(|d| d * d).sum::<f64>() / (3 * a.len()) as f64
    }

    /// `denoise` gives the beauty filter auxiliaries declared clean (cleanAux), so they must
    /// be: on the glass scene at 4 spp, whose AOVs are noisy (through smooth glass each sample
    /// keeps the albedo and normal of whichever of reflection and refraction it took), the
    /// prefiltered albedo and normal must each be 1.5x closer (MSE) to a 256-spp render's than
    /// the rendered ones. Measured 2.2x (albedo) and 3.0x (normal); on the Cornell box, whose
    /// AOVs are noisy only at edges, 1.7x and 2.2x. Planted: the rendered auxiliaries declared
    /// clean, which the same judge must reject; and `denoise` must be the prefiltered call, not
    /// that one (on the Cornell box the two images differ too little for a relMSE test at this
    /// size to tell apart).
    #[test]
    fn denoise_prefilters_the_auxiliaries_it_declares_clean() {
        let Some(gpu) = common::gpu("denoise_prefilters_the_auxiliaries_it_declares_clean") else {
            return;
        };
        use vkrt::denoise::{denoise_guided, prefilter, Auxiliaries};
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/glass/glass.gltf");
        let options = vkrt::scene::load::SceneOptions::new(Some(path), 4.0 / 3.0);
        let scene = vkrt::scene::load::load(&options).expect("glass.gltf").scene;
        let (w, h) = (64, 48);
        let truth = Auxiliaries::noisy(&render_with_aovs(&gpu, &scene, (w, h, 101), 256).1);
        let (noisy, aov) = render_with_aovs(&gpu, &scene, (w, h, 7), 4);
        let rendered = Auxiliaries::noisy(&aov);
        let judge = |aux: &Auxiliaries| -> Result<(), String> {
            for (what, given, raw, want) in [
                ("albedo", &aux.albedo, &rendered.albedo, &truth.albedo),
                ("normal", &aux.normal, &rendered.normal, &truth.normal),
            ] {
                let (before, after) = (mse(raw, want), mse(given, want));
                println!("{what}: MSE {before:.3e} as rendered, {after:.3e} given as clean");
                if after * 1.5 > before {
                    return Err(format!("{what} only {:.2}x closer", before / after));
                }
            }
            Ok(())
        };
        let clean = prefilter(w, h, &aov).expect("prefilter");
        judge(&clean).unwrap();
        let denoised = vkrt::denoise::denoise(w, h, &noisy, &aov).expect("denoise");
        let prefiltered = denoise_guided(w, h, &noisy, &clean, true).expect("denoise");
        assert!(
            denoised == prefiltered,
            "denoise is not the prefiltered call"
        );
        let planted = denoise_guided(w, h, &noisy, &rendered, true).expect("denoise");
        let e = judge(&rendered).expect_err("the noisy auxiliaries passed as clean");
        println!("planted (noisy auxiliaries declared clean): {e}");
        assert!(
            planted != denoised,
            "the planted call gives denoise's image"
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
            "32",
            "--height",
            "32",
            "--reference-spp",
            "128",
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
        if let Err(e) = denoised_beats_noisy(&text) {
            panic!("{e}\n{text}");
        }
        // Planted: the same table with each denoised row's errors swapped with the noisy ones'.
        let swapped = swap_noisy_and_denoised(&text);
        let e = denoised_beats_noisy(&swapped).expect_err("a table where noisy wins passed");
        println!("planted (columns swapped): {e}");
    }

    /// scripts/denoise_quality.sh's scoring, of the renders it leaves in $VKRT_DENOISE_QUALITY:
    /// for each scene and spp, the noisy image's denoise with the AOVs as rendered and no
    /// cleanAux (before) and as `vkrt render --denoise` wrote it (after; checked to be
    /// `vkrt::denoise::denoise` of the same inputs, bit for bit), against the reference halves.
    #[test]
    #[ignore = "run by scripts/denoise_quality.sh, which renders its inputs"]
    fn denoise_quality_table() {
        let var = |n: &str| std::env::var(n).unwrap_or_else(|_| panic!("{n} is not set"));
        let dir = std::path::PathBuf::from(var("VKRT_DENOISE_QUALITY"));
        let read = |n: &str| {
            let path = dir.join(format!("{n}.exr"));
            vkrt::output::read_exr_channels(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"))
        };
        println!("| scene | spp | FLIP before | FLIP after | relMSE before | relMSE after |");
        println!("|---|---|---|---|---|---|");
        for scene in var("VKRT_DENOISE_QUALITY_SCENES").split_whitespace() {
            let [a, b] = [
                read(&format!("{scene}_ref_a")),
                read(&format!("{scene}_ref_b")),
            ];
            let reference = Reference::from_halves(&rgba_of(&a, ""), &rgba_of(&b, ""));
            let (w, h) = (a.width, a.height);
            for spp in var("VKRT_DENOISE_QUALITY_SPPS").split_whitespace() {
                let file = read(&format!("{scene}_{spp}"));
                let path = dir.join(format!("{scene}_{spp}.exr"));
                let part = vkrt::output::saved::part::read_part(&path).expect("render state");
                let aov = part.state.aov_images().expect("AOV state");
                let noisy = rgba_of(&file, "noisy.");
                let after = rgba_of(&file, "");
                let again = vkrt::denoise::denoise(w, h, &noisy, &aov).expect("denoise");
                assert!(
                    again == after,
                    "{scene} {spp}: not what vkrt render --denoise wrote"
                );
                let aux = vkrt::denoise::Auxiliaries::noisy(&aov);
                let before =
                    vkrt::denoise::denoise_guided(w, h, &noisy, &aux, false).expect("denoise");
                let flip =
                    |i: &[f32]| vkrt::compare::metrics::flip(&reference.mean_rgba(), i, w, h);
                let e = |i: &[f32]| reference.relmse_against(i);
                println!(
                    "| {scene} | {spp} | {:.4} | {:.4} | {:.4e} | {:.4e} |",
                    flip(&before),
                    flip(&after),
                    e(&before),
                    e(&after)
                );
            }
            println!(
                "| {scene} | reference's own relMSE | | | {:.2e} | |",
                reference.own_relmse()
            );
        }
    }

    /// The parts' render: two sample ranges of one render, with the AOVs the denoiser needs.
    const PART: [&str; 6] = ["--width", "32", "--height", "24", "--aov", "albedo,normal"];

    fn rgba_of(file: &vkrt::output::ExrChannels, layer: &str) -> Vec<f32> {
        let c = |n: &str| &file.channels[&format!("{layer}{n}")];
        (0..c("R").len())
            .flat_map(|i| [c("R")[i], c("G")[i], c("B")[i], 1.0])
            .collect()
    }

    #[test]
    fn merge_denoise_denoises_the_merged_parts_and_keeps_the_noisy_merge() {
        let Some(_gpu) =
            common::gpu("merge_denoise_denoises_the_merged_parts_and_keeps_the_noisy_merge")
        else {
            return;
        };
        let dir = temp_dir("merge");
        let path = |n: &str| dir.join(n).to_str().unwrap().to_string();
        let render = |extra: &[&str], out: &str| {
            let mut args = vec!["render"];
            args.extend(PART);
            args.extend(extra);
            args.extend(["-o", out]);
            let o = vkrt(&args);
            assert!(o.status.success(), "vkrt {args:?}: {}", stderr(&o));
        };
        let (a, b) = (path("a.exr"), path("b.exr"));
        render(&["--seed", "3", "--samples", "0..4"], &a);
        render(&["--seed", "3", "--samples", "4..8"], &b);
        // The reference: two independent 128-spp halves (another sampler's numbers, so none of
        // the parts' samples), whose own noise Reference takes away.
        let halves: Vec<Vec<f32>> = ["101", "102"]
            .iter()
            .map(|seed| {
                let out = path(&format!("reference-{seed}.exr"));
                render(
                    &["--sampler", "independent", "--spp", "128", "--seed", seed],
                    &out,
                );
                let file = vkrt::output::read_exr_channels(Path::new(&out)).expect("reference");
                rgba_of(&file, "")
            })
            .collect();
        let reference = Reference::from_halves(&halves[0], &halves[1]);
        let merge = |extra: &[&str], out: &str| {
            let mut args = vec!["merge", a.as_str(), b.as_str()];
            args.extend(extra);
            args.extend(["-o", out]);
            let o = vkrt(&args);
            assert!(o.status.success(), "vkrt {args:?}: {}", stderr(&o));
        };
        let (plain, denoised) = (path("plain.exr"), path("denoised.exr"));
        merge(&[], &plain);
        merge(&["--denoise"], &denoised);
        let plain = vkrt::output::read_exr_channels(Path::new(&plain)).expect("plain merge");
        let file = vkrt::output::read_exr_channels(Path::new(&denoised)).expect("denoised merge");
        for name in [
            "R", "G", "B", "noisy.R", "noisy.G", "noisy.B", "albedo.R", "normal.X",
        ] {
            assert!(file.channels.contains_key(name), "no channel {name}");
        }
        assert!(
            (file.attributes.get("vkrt.denoiser")).is_some_and(|d| d == vkrt::denoise::DENOISER),
            "vkrt.denoiser: {:?}",
            file.attributes.get("vkrt.denoiser")
        );
        assert!(file.attributes.contains_key("vkrt.layer.noisy"));
        assert_eq!(
            file.attributes.get("vkrt.spp").map(String::as_str),
            Some("8")
        );
        // The noisy layer is the merge of all 8 samples, as the plain merge writes it.
        let noisy = rgba_of(&file, "noisy.");
        assert!(
            noisy == rgba_of(&plain, ""),
            "the noisy layer is not the plain merge"
        );
        let clean = rgba_of(&file, "");
        assert!(clean.iter().all(|v| v.is_finite()));

        // 8 spp of the Cornell box at 32x24: measured 3.4x lower (in-process at 4 spp, 48x32:
        // 4.7x). 2x leaves room for other drivers' noise and the reference's own (taken away only
        // on average), and is far from what the planted defects below give (1x, 0.7x).
        let judge = |image: &[f32]| {
            reference.relmse_against(image) * 2.0 < reference.relmse_against(&noisy)
        };
        let (e_noisy, e_clean) = (
            reference.relmse_against(&noisy),
            reference.relmse_against(&clean),
        );
        println!(
            "merge --denoise, 8 spp: relMSE noisy {e_noisy:.4e}, denoised {e_clean:.4e} ({:.1}x)",
            e_noisy / e_clean
        );
        assert!(
            judge(&clean),
            "denoising the merge lowered relMSE only from {e_noisy:.4e} to {e_clean:.4e}"
        );
        // Planted: RGB left noisy, and the merged state denoised as H x W; both must fail.
        let part =
            vkrt::output::saved::part::read_part(Path::new(&denoised)).expect("the merged state");
        let aov = part.state.aov_images().expect("AOV state");
        let transposed = vkrt::denoise::denoise(24, 32, &noisy, &aov).expect("denoise");
        println!(
            "planted (H x W): relMSE {:.4e}",
            reference.relmse_against(&transposed)
        );
        assert!(!judge(&noisy), "the noisy image passed as denoised");
        assert!(!judge(&transposed), "a transposed denoise passed");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// From `vkrt bench --denoise`'s first table (| scene | size | spp | render (s) | relMSE noisy |
/// FLIP noisy | relMSE OIDN | FLIP OIDN | denoise (s) |): each denoised row's spp and its
/// (relMSE, FLIP) noisy and denoised.
fn denoise_rows(text: &str) -> Vec<(u32, [f64; 2], [f64; 2])> {
    let cells = |l: &str| -> Vec<String> {
        (l.trim().trim_matches('|').split('|'))
            .map(|c| c.trim().to_string())
            .collect()
    };
    (text.lines().map(cells))
        .filter(|r| r.len() == 9)
        .filter_map(|r| {
            let n = |c: usize| r[c].parse::<f64>().ok();
            Some((r[2].parse().ok()?, [n(4)?, n(5)?], [n(6)?, n(7)?]))
        })
        .collect()
}

/// Err naming the first row where the denoised image does not clearly beat the noisy one. On
/// the bench test's 32x32 Cornell box (reference 2 x 64 spp) OIDN cuts relMSE 7.1x at 4 spp,
/// 3.4x at 16 and 2.3x at 64 (at 16x16 it loses: the image is too small for its filter), so:
/// half the noisy relMSE at 4 and 16 spp, below it at 64. FLIP is judged at 4 spp only (0.117
/// against 0.149): it does not take away the reference's own noise, which from 16 spp on is most
/// of what it sees, in the denoised image (smoother than the reference) more than the noisy one.
fn denoised_beats_noisy(text: &str) -> Result<(), String> {
    let rows = denoise_rows(text);
    let spp: Vec<u32> = rows.iter().map(|r| r.0).collect();
    if spp != [4, 16, 64] {
        return Err(format!("denoised rows at spp {spp:?}, not [4, 16, 64]"));
    }
    for (spp, [noisy, noisy_flip], [clean, clean_flip]) in rows {
        let ok = match spp {
            4 => 2.0 * clean <= noisy && clean_flip < noisy_flip,
            16 => 2.0 * clean <= noisy,
            _ => clean < noisy,
        };
        if !ok {
            return Err(format!(
                "at {spp} spp the denoised image (relMSE {clean:.4e}, FLIP {clean_flip:.4}) does \
                 not beat the noisy one (relMSE {noisy:.4e}, FLIP {noisy_flip:.4})"
            ));
        }
    }
    Ok(())
}

/// The table with each denoised row's noisy and denoised errors swapped.
fn swap_noisy_and_denoised(text: &str) -> String {
    (text.lines())
        .map(|l| {
            let mut c: Vec<&str> = l.split('|').collect();
            // "| a | b |" splits into ["", " a ", " b ", ""]: cells 1..=9.
            if c.len() == 11 && c[7].trim().parse::<f64>().is_ok() {
                c.swap(5, 7);
                c.swap(6, 8);
            }
            c.join("|") + "\n"
        })
        .collect()
}

const BENCH_TABLE: &str = "\
| scene | size | spp | render (s) | relMSE noisy | FLIP noisy | relMSE OIDN | FLIP OIDN | denoise (s) |
|---|---|---|---|---|---|---|---|---|
| cornell | 32x32 | 4 | 0.14 | 8.9517e-2 | 0.1488 | 1.2680e-2 | 0.1165 | 0.051 |
| cornell | 32x32 | 16 | 0.32 | 1.6117e-2 | 0.0790 | 4.7312e-3 | 0.0792 | 0.020 |
| cornell | 32x32 | 64 | 1.03 | 2.6166e-3 | 0.0548 | 1.1340e-3 | 0.0563 | 0.009 |
| cornell | 32x32 | 256 | 3.75 | 3.5499e-4 | 0.0440 | - | - | - |
";

/// The judge of the bench's numbers on a table of the bench's form (numbers from a real run):
/// it passes, and rejects it planted with noisy and denoised swapped, with the 16-spp denoise at
/// 0.6x the noisy relMSE (OIDN doing too little), with a worse FLIP at 4 spp, and with a row
/// missing.
#[test]
fn the_bench_judge_rejects_a_table_where_denoising_does_not_win() {
    assert_eq!(denoised_beats_noisy(BENCH_TABLE), Ok(()));
    let e = denoised_beats_noisy(&swap_noisy_and_denoised(BENCH_TABLE)).expect_err("swapped");
    assert!(e.contains("at 4 spp"), "{e}");
    for (planted, at) in [
        ("4.7312e-3 | 0.0792", "at 16 spp"),
        ("1.2680e-2 | 0.1165", "at 4 spp"),
    ] {
        let with = |s: &str| BENCH_TABLE.replace(planted, s);
        let bad = match at {
            "at 16 spp" => with("9.6700e-3 | 0.0792"),
            _ => with("1.2680e-2 | 0.1490"),
        };
        let e = denoised_beats_noisy(&bad).expect_err(planted);
        assert!(e.contains(at), "{e}");
    }
    let missing = BENCH_TABLE.replace("| 64 | 1.03 |", "| 65 | 1.03 |");
    assert!(denoised_beats_noisy(&missing).is_err());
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

/// Only in a build without the feature: `merge --denoise` exits 2 naming what is missing, and
/// writes nothing; the same parts merge without it.
#[cfg(not(feature = "denoise"))]
#[test]
fn without_oidn_merge_denoise_exits_2_naming_what_is_missing() {
    let Some(_gpu) = common::gpu("without_oidn_merge_denoise_exits_2_naming_what_is_missing")
    else {
        return;
    };
    let dir = temp_dir("merge-missing");
    let (part, out) = (dir.join("part.exr"), dir.join("merged.exr"));
    let (part, out) = (part.to_str().unwrap(), out.to_str().unwrap());
    let o = vkrt(&[
        "render",
        "--width",
        "8",
        "--height",
        "8",
        "--samples",
        "0..2",
        "--aov",
        "albedo,normal",
        "-o",
        part,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = vkrt(&["merge", part, "--denoise", "-o", out]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--denoise")
            && err.contains("Open Image Denoise")
            && err.contains("`denoise`"),
        "the message does not name what is missing: {err}"
    );
    assert!(!std::path::Path::new(out).exists(), "a file was written");
    let o = vkrt(&["merge", part, "-o", out]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
