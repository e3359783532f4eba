//! One test for each command-line flag that only the library's tests reached before: each checks
//! what the flag does, not just the exit code. The bench tables are read as numbers and checked
//! against each other within the precision they are printed with (`common::cli::Iv`); each check
//! also runs on a copy of the real output with a planted defect, which it must reject.

use crate::common;

use common::cli::{command, stderr, stdout, table_rows, temp_dir, vkrt, Iv};

/// The loader's line for a layer it put into the instance (`VK_LOADER_DEBUG=layer`).
const LAYER_INSERTED: &str = "Insert instance layer \"VK_LAYER_KHRONOS_validation\"";

/// One row of the path tracer's bench table.
#[derive(Debug)]
struct PtRow {
    backend: String,
    /// Seconds, as far as the time column and the sample rate together pin it down.
    time: Iv,
    rays_per_sample: String,
}

/// Reads `vkrt bench`'s path-tracer table of `scene` at `w`x`h` and `spp`, and checks its numbers
/// against each other: the time against the sample rate, the ray rate against the sample rate
/// and rays per sample, the ratio line (with two backends) against the two times, and the
/// per-frame line's samples per submission.
fn check_pt_bench(text: &str, scene: &str, w: u32, h: u32, spp: u32) -> Result<Vec<PtRow>, String> {
    let samples = f64::from(w * h * spp);
    let mut rows = Vec::new();
    for r in table_rows(text, scene) {
        // | scene | backend | size | spp | time (s) | Msamples/s | Mrays/s | rays/sample |
        if r.len() != 8 || r[2] != format!("{w}x{h}") || r[3] != spp.to_string() {
            return Err(format!("row {r:?}: not {w}x{h} at {spp} spp"));
        }
        let msamples = Iv::printed(r[5])?;
        let mrays = Iv::printed(r[6])?;
        let per_sample = Iv::printed(r[7])?;
        if !(mrays.mid() > 0.0 && (1.0..=65.0).contains(&per_sample.mid())) {
            return Err(format!("row {r:?}: no rays, or not 1 to 65 rays a sample"));
        }
        let time = Iv::printed(r[4])?.meet(
            Iv::exact(samples * 1e-6).div(msamples),
            &format!("{}: time and Msamples/s", r[1]),
        )?;
        mrays.meet(
            msamples.mul(per_sample),
            &format!("{}: Mrays/s and Msamples/s x rays/sample", r[1]),
        )?;
        rows.push(PtRow {
            backend: r[1].to_string(),
            time,
            rays_per_sample: r[7].to_string(),
        });
    }
    if rows.is_empty() {
        return Err(format!("no rows for {scene}"));
    }
    let ratio_line = text.lines().find(|l| l.contains(" time ratio: "));
    match (&rows[..], ratio_line) {
        ([a, b], Some(line)) => {
            // B / A time ratio: R (B is Sx as fast)
            let head = format!("{} / {} time ratio: ", b.backend, a.backend);
            let rest = line
                .strip_prefix(&head)
                .ok_or(format!("{line:?} does not start {head:?}"))?;
            let (r, rest) = rest.split_once(" (").ok_or(format!("{line:?}"))?;
            let s = rest
                .strip_prefix(&format!("{} is ", b.backend))
                .and_then(|s| s.strip_suffix("x as fast)"))
                .ok_or(format!("{line:?}"))?;
            let (r, s) = (Iv::printed(r)?, Iv::printed(s)?);
            r.meet(b.time.div(a.time), "time ratio and the two times")?;
            s.meet(a.time.div(b.time), "'as fast' and the two times")?;
            s.meet(Iv::exact(1.0).div(r), "'as fast' and 1 / time ratio")?;
        }
        ([_], None) => {}
        (rows, line) => return Err(format!("{} rows, ratio line {line:?}", rows.len())),
    }
    // per frame (N submissions, X spp each): ...
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("per frame ("))
        .ok_or("no per-frame line")?;
    let (n, rest) = line.split_once(" submissions, ").ok_or(line.to_string())?;
    let each = rest.split_once(" spp each").ok_or(line.to_string())?.0;
    let n: f64 = n.parse().map_err(|_| line.to_string())?;
    Iv::printed(each)?.meet(
        Iv::exact(f64::from(spp) / n),
        "spp each and spp / submissions",
    )?;
    Ok(rows)
}

/// `text` with cell `col` of the `row`-th table row of `first` changed by `f`.
fn plant(text: &str, first: &str, row: usize, col: usize, f: impl Fn(f64) -> String) -> String {
    let mut k = 0;
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            if !l.starts_with(&format!("| {first} |")) {
                return l.to_string();
            }
            k += 1;
            if k != row + 1 {
                return l.to_string();
            }
            let mut cells: Vec<String> = l
                .trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect();
            cells[col] = f(cells[col].parse().expect("a number to plant in"));
            format!("| {} |", cells.join(" | "))
        })
        .collect();
    lines.join("\n")
}

/// `text` with each line that holds `marker` changed by `f`.
fn plant_line(text: &str, marker: &str, f: impl Fn(&str) -> String) -> String {
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            if l.contains(marker) {
                f(l)
            } else {
                l.to_string()
            }
        })
        .collect();
    lines.join("\n")
}

/// With no `--backend`, bench times both backends of the device and their ratio; with one, only
/// that one. Every number agrees with the others, and the same checks reject a ray rate doubled,
/// a ratio off by half and a wrong samples-per-submission.
#[test]
fn bench_times_each_backend_and_its_numbers_agree() {
    let Some(_gpu) = common::gpu("bench_times_each_backend_and_its_numbers_agree") else {
        return;
    };
    let small = ["--width", "16", "--height", "16", "--spp", "4"];
    let out = vkrt(&[&["bench"][..], &small].concat());
    assert!(out.status.success(), "vkrt bench failed: {}", stderr(&out));
    let text = stdout(&out);
    let rows =
        check_pt_bench(&text, "cornell", 16, 16, 4).unwrap_or_else(|e| panic!("{e}:\n{text}"));
    let names: Vec<&str> = rows.iter().map(|r| r.backend.as_str()).collect();
    assert_eq!(names, ["ray query", "ray-tracing pipeline"], "{text}");
    assert!(text.contains("MiB with aliasing"), "{text}");
    // Both trace the same paths from the same seed.
    assert_eq!(rows[0].rays_per_sample, rows[1].rays_per_sample, "{text}");

    let doubled = plant(&text, "cornell", 0, 6, |v| format!("{:.3}", 2.0 * v));
    let ratio = plant_line(&text, " time ratio: ", |l| {
        let (head, rest) = l.split_once("ratio: ").unwrap();
        let (r, tail) = rest.split_once(' ').unwrap();
        format!("{head}ratio: {:.3} {tail}", 1.5 * r.parse::<f64>().unwrap())
    });
    let per_frame = plant_line(&text, "per frame (", |l| {
        l.replacen(" submissions", "0 submissions", 1)
    });
    for (defect, planted) in [
        ("Mrays/s x2", doubled),
        ("ratio x1.5", ratio),
        ("submissions x10", per_frame),
    ] {
        let verdict = check_pt_bench(&planted, "cornell", 16, 16, 4);
        println!(
            "planted {defect}: {verdict:?}",
            verdict = verdict.as_ref().map(|_| ())
        );
        assert!(
            verdict.is_err(),
            "the bench check accepts {defect}:\n{planted}"
        );
    }

    for (flag, name) in [("query", "ray query"), ("pipeline", "ray-tracing pipeline")] {
        let out = vkrt(&[&["bench", "--backend", flag][..], &small].concat());
        assert!(out.status.success(), "--backend {flag}: {}", stderr(&out));
        let text = stdout(&out);
        let rows =
            check_pt_bench(&text, "cornell", 16, 16, 4).unwrap_or_else(|e| panic!("{e}:\n{text}"));
        assert_eq!(rows.len(), 1, "--backend {flag} timed more than it: {text}");
        assert_eq!(rows[0].backend, name, "{text}");
        assert!(!text.contains("time ratio"), "{text}");
    }
}

/// Reads `vkrt bench --mode ao`'s table and checks it: the four tracing configurations in order,
/// each with the rays a frame its AO size gives, the frames asked, a ray rate equal to rays over
/// frame time, and the frame time over full resolution's.
fn check_ao_bench(text: &str, w: u32, h: u32, frames: u32, filter: &str) -> Result<(), String> {
    // | scene | size | filter | tracing | rays/frame | frames | ms/frame | Mrays/s | vs full res |
    let rows = table_rows(text, "cornell");
    let configs = [
        ("full resolution", 1, 1),
        ("half resolution", 2, 1),
        ("interleaved", 1, 4),
        ("half resolution + interleaved", 2, 4),
    ];
    if rows.len() != configs.len() {
        return Err(format!("{} rows", rows.len()));
    }
    let full = Iv::printed(rows[0][6])?;
    for (r, (tracing, scale, share)) in rows.iter().zip(configs) {
        let rays = w.div_ceil(scale) * h.div_ceil(scale) / share;
        let want = [
            format!("{w}x{h}"),
            filter.into(),
            tracing.into(),
            rays.to_string(),
            frames.to_string(),
        ];
        if r.len() != 9 || r[1..6] != want {
            return Err(format!("row {r:?}: expected {want:?}"));
        }
        let ms = Iv::printed(r[6])?;
        if ms.mid() <= 0.0 {
            return Err(format!("row {r:?}: no frame time"));
        }
        Iv::printed(r[7])?.meet(
            Iv::exact(f64::from(rays) * 1e-3).div(ms),
            &format!("{tracing}: Mrays/s and rays / frame time"),
        )?;
        Iv::printed(r[8])?.meet(ms.div(full), &format!("{tracing}: vs full res"))?;
    }
    Ok(())
}

/// `bench --mode ao` times the AO frame in its four tracing configurations with the filter asked
/// for; the checks reject half resolution tracing a full frame of rays, and a doubled ray rate.
#[test]
fn bench_mode_ao_times_the_four_tracing_configurations() {
    let Some(_gpu) = common::gpu("bench_mode_ao_times_the_four_tracing_configurations") else {
        return;
    };
    let out = vkrt(&[
        "bench",
        "--mode",
        "ao",
        "--ao-filter",
        "temporal",
        "--width",
        "16",
        "--height",
        "16",
        "--spp",
        "8",
    ]);
    assert!(
        out.status.success(),
        "vkrt bench --mode ao failed: {}",
        stderr(&out)
    );
    let text = stdout(&out);
    check_ao_bench(&text, 16, 16, 8, "temporal").unwrap_or_else(|e| panic!("{e}:\n{text}"));
    let full_rays = plant(&text, "cornell", 1, 4, |_| "256".into());
    let doubled = plant(&text, "cornell", 2, 7, |v| format!("{:.3}", 2.0 * v));
    for (defect, planted) in [
        ("half resolution at full rays", full_rays),
        ("Mrays/s x2", doubled),
    ] {
        let verdict = check_ao_bench(&planted, 16, 16, 8, "temporal");
        println!("planted {defect}: {verdict:?}");
        assert!(
            verdict.is_err(),
            "the AO bench check accepts {defect}:\n{planted}"
        );
    }
}

/// The bench's `TLAS: N instances in ORDER order, D between consecutive instance centres on
/// average` line: D, after checking it names `order`.
fn tlas_spread(text: &str, order: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.starts_with("TLAS: "))
        .unwrap_or_else(|| panic!("no TLAS line:\n{text}"));
    assert!(
        line.contains(&format!(" instances in {order} order, ")),
        "{line}"
    );
    let after = line.split(" order, ").nth(1).expect("spread");
    after
        .split(' ')
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no number in {line}"))
}

/// `--instance-order` picks the TLAS build's order. The order changes no ray, so both orders
/// must agree on the ray count; which order was built shows in the bench's TLAS line (the mean
/// distance between consecutive instances), and in speed (lavapipe builds in input order, and
/// the 100,000 scattered instances trace far slower unsorted), which is printed, not judged.
#[test]
fn bench_instance_order_changes_no_ray() {
    let Some(_gpu) = common::gpu("bench_instance_order_changes_no_ray") else {
        return;
    };
    let mut rows = Vec::new();
    let mut spreads = Vec::new();
    for order in ["morton", "input"] {
        let out = vkrt(&[
            "bench",
            "instances",
            "--backend",
            "query",
            "--instance-order",
            order,
            "--width",
            "16",
            "--height",
            "16",
            "--spp",
            "2",
        ]);
        assert!(
            out.status.success(),
            "--instance-order {order}: {}",
            stderr(&out)
        );
        let text = stdout(&out);
        spreads.push(tlas_spread(&text, order));
        let mut r = check_pt_bench(&text, "instances", 16, 16, 2)
            .unwrap_or_else(|e| panic!("{e}:\n{text}"));
        assert_eq!(r.len(), 1, "{text}");
        rows.push(r.remove(0));
    }
    println!(
        "instances, 16x16 x 2 spp: morton {:.3} s, input {:.3} s ({:.1}x)",
        rows[0].time.mid(),
        rows[1].time.mid(),
        rows[1].time.mid() / rows[0].time.mid()
    );
    assert_eq!(rows[0].rays_per_sample, rows[1].rays_per_sample, "{rows:?}");
    // The flag's deterministic effect: the build order's locality. The 10^5 instances are
    // scattered in scene order, so consecutive ones are far apart; along the Morton curve they
    // are neighbours.
    println!(
        "mean distance between consecutive TLAS instances: morton {:.4}, input {:.4}",
        spreads[0], spreads[1]
    );
    assert!(
        spreads[1] > 20.0 * spreads[0] && spreads[0] > 0.0,
        "input order's spread {} is not far above morton's {}",
        spreads[1],
        spreads[0]
    );
    let bad = vkrt(&["bench", "--instance-order", "random"]);
    assert_eq!(bad.status.code(), Some(2), "{}", stderr(&bad));
    assert!(stderr(&bad).contains("random"), "{}", stderr(&bad));
}

/// Luminance (R = G = B for AO) of an EXR.
fn ao_exr(path: &std::path::Path) -> Vec<f64> {
    let (_, _, rgba, _) = vkrt::output::read_exr(path).expect("read exr");
    rgba.chunks_exact(4).map(|p| f64::from(p[0])).collect()
}

/// RMS over 4x4 blocks of the error of each block's mean against the reference's.
fn block_rmse(image: &[f64], reference: &[f64], size: usize) -> f64 {
    let mut sum = 0.0;
    for by in 0..size / 4 {
        for bx in 0..size / 4 {
            let mut e = 0.0;
            for y in 0..4 {
                for x in 0..4 {
                    let i = (by * 4 + y) * size + bx * 4 + x;
                    e += image[i] - reference[i];
                }
            }
            sum += (e / 16.0).powi(2);
        }
    }
    (sum / ((size / 4) * (size / 4)) as f64).sqrt()
}

/// Whether `image`'s mean is the reference's within 4 standard errors of its own noise (the
/// spread of its difference from the reference, pixels taken as independent: blue noise's
/// negatively correlated pixels only make its mean closer).
fn mean_within_noise(image: &[f64], reference: &[f64]) -> Result<String, String> {
    let d: Vec<f64> = image.iter().zip(reference).map(|(a, b)| a - b).collect();
    let (mean, var) = common::mean_var(&d);
    let se = (var / d.len() as f64).sqrt();
    let report = format!("mean difference {mean:+.4}, standard error {se:.4}");
    if mean.abs() < 4.0 * se {
        Ok(report)
    } else {
        Err(report)
    }
}

/// `--ao-white-noise` swaps blue-noise ray directions for white noise: the image changes, its mean
/// does not (beyond noise), and the 4x4 block means of one frame lose the blue noise's
/// stratification (their error against a converged reference grows). The same checks reject a
/// 10% darker image, and two white-noise frames of different seeds.
#[test]
fn render_ao_white_noise_keeps_the_mean_and_loses_the_stratification() {
    let Some(_gpu) =
        common::gpu("render_ao_white_noise_keeps_the_mean_and_loses_the_stratification")
    else {
        return;
    };
    let dir = temp_dir("ao-white-noise");
    let render = |name: &str, extra: &[&str]| {
        let exr = dir.join(format!("{name}.exr"));
        let png = dir.join(format!("{name}.png"));
        let mut args = vec![
            "render", "cornell", "--mode", "ao", "--width", "128", "--height", "128",
        ];
        args.extend(extra);
        args.extend(["-o", exr.to_str().unwrap(), "-o", png.to_str().unwrap()]);
        let out = vkrt(&args);
        assert!(out.status.success(), "{extra:?}: {}", stderr(&out));
        ao_exr(&exr)
    };
    let reference = render("reference", &["--spp", "16", "--ao-rays", "16"]);
    let blue = render("blue", &["--spp", "1", "--seed", "5"]);
    let white = render("white", &["--spp", "1", "--seed", "5", "--ao-white-noise"]);
    let white_other = render(
        "white-6",
        &["--spp", "1", "--seed", "6", "--ao-white-noise"],
    );
    assert_ne!(blue, white, "--ao-white-noise changed nothing");

    for (name, image) in [("blue", &blue), ("white", &white)] {
        let verdict = mean_within_noise(image, &reference);
        println!("{name}: {verdict:?}");
        assert!(verdict.is_ok(), "{name}: {verdict:?}");
    }
    let darker: Vec<f64> = white.iter().map(|v| 0.9 * v).collect();
    let verdict = mean_within_noise(&darker, &reference);
    println!("planted 10% darker white: {verdict:?}");
    assert!(
        verdict.is_err(),
        "the mean check accepts a 10% darker image: {verdict:?}"
    );

    let [b, w, w6] = [&blue, &white, &white_other].map(|i| block_rmse(i, &reference, 128));
    println!("4x4 block-mean RMSE of one frame: blue {b:.4}, white {w:.4} (ratio {:.3}); white seed 6 {w6:.4} (ratio {:.3})", b / w, w6 / w);
    // Measured on lavapipe at 128x128: blue / white 0.70 to 0.75 over seeds 1 to 4, white / white
    // about 1; each ratio of two RMSEs over 1024 blocks is good to about 3%.
    assert!(
        b < 0.85 * w,
        "blue {b:.4} vs white {w:.4}: --ao-white-noise made no difference"
    );
    assert!(
        w6 >= 0.85 * w,
        "planted: two white-noise frames pass as blue vs white ({w6:.4} vs {w:.4})"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--device N` renders on device N (from `vkrt info`) and one past the last is exit 3 naming the
/// count; `--validation` alone (no VKRT_VALIDATION) puts the Khronos layer into the instance, as
/// the loader reports, and without it the loader does not.
#[test]
fn device_and_validation_flags() {
    let name = "device_and_validation_flags";
    let Some(_gpu) = common::gpu(name) else {
        return;
    };
    if !vkrt::gpu::context::validation_layer_available() {
        common::strict::skip_or_fail(name, "VK_LAYER_KHRONOS_validation is not installed");
        return;
    }
    let info = stdout(&vkrt(&["info"]));
    // [0] llvmpipe (LLVM 15.0.6, 256 bits) (CPU, Vulkan 1.4.305), then its capability lines.
    let devices: Vec<(usize, String, bool)> = info
        .split("\n[")
        .filter_map(|block| {
            let block = block.strip_prefix('[').unwrap_or(block);
            let (index, rest) = block.split_once("] ")?;
            let header = rest.lines().next()?;
            let device = header.rsplit_once(" (")?.0.to_string();
            Some((index.parse().ok()?, device, rest.contains("ray query: yes")))
        })
        .collect();
    assert!(
        devices.iter().any(|d| d.2),
        "no ray-query device in: {info}"
    );
    let dir = temp_dir("device");
    let png = dir.join("x.png");
    let run = |args: &[&str]| {
        let mut cmd = command(args);
        cmd.env_remove("VKRT_VALIDATION")
            .env("RUST_LOG", "vkrt::gpu::context=info")
            .env("VK_LOADER_DEBUG", "layer");
        cmd.output().expect("run vkrt")
    };
    let tiny = [
        "render",
        "--width",
        "8",
        "--height",
        "8",
        "--spp",
        "1",
        "-o",
        png.to_str().unwrap(),
    ];
    for (index, device, _) in devices.iter().filter(|d| d.2) {
        let i = index.to_string();
        let out = run(&[&tiny[..], &["--device", &i, "--validation"]].concat());
        let err = stderr(&out);
        assert!(out.status.success(), "--device {i}: {err}");
        assert!(
            err.contains(&format!("using [{i}] {device} (")),
            "--device {i} is not {device}: {err}"
        );
        assert!(
            err.contains(LAYER_INSERTED),
            "--validation did not load the layer: {err}"
        );
        assert!(png.exists());
    }
    std::fs::remove_file(&png).unwrap();
    let count = devices.len().to_string();
    for past in [count.as_str(), "99"] {
        let out = run(&[&tiny[..], &["--device", past]].concat());
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(3), "--device {past}: {err}");
        assert!(
            err.contains(&format!(
                "--device {past}: there are only {count} Vulkan devices"
            )),
            "{err}"
        );
        assert!(
            !err.contains(LAYER_INSERTED),
            "the layer was loaded without --validation: {err}"
        );
        assert!(!png.exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `view --present MODE` builds its swapchain with MODE when the surface offers it, and otherwise
/// with FIFO and a warning naming MODE; it runs the frames asked. Mesa's headless surface (every
/// Mesa driver, lavapipe included) offers FIFO and MAILBOX, not IMMEDIATE.
#[test]
fn view_present_modes_are_used_or_fall_back_to_fifo_saying_so() {
    let name = "view_present_modes_are_used_or_fall_back_to_fifo_saying_so";
    let Some(_gpu) = common::gpu(name) else {
        return;
    };
    let mesa = stdout(&vkrt(&["info"])).contains("Mesa");
    for (flag, mode, vk) in [
        ("fifo", "Fifo", "FIFO"),
        ("mailbox", "Mailbox", "MAILBOX"),
        ("immediate", "Immediate", "IMMEDIATE"),
    ] {
        let mut cmd = command(&[
            "view",
            "--headless",
            "--width",
            "64",
            "--height",
            "48",
            "--frames",
            "3",
            "--present",
            flag,
        ]);
        cmd.env(
            "RUST_LOG",
            "vkrt::gpu::swapchain=info,vkrt::viewer::headless=info",
        );
        let out = cmd.output().expect("run vkrt view");
        let err = stderr(&out);
        assert!(out.status.success(), "--present {flag}: {err}");
        assert!(
            err.contains("headless: 3 frames"),
            "--present {flag}: {err}"
        );
        let used: Vec<&str> = err
            .lines()
            .filter_map(|l| l.split_once("] swapchain 64x48 "))
            .filter_map(|(_, rest)| rest.split(' ').nth(1))
            .map(|m| m.trim_end_matches(','))
            .collect();
        let fell_back = err.contains(&format!(
            "present mode {mode} is not offered by the surface: using FIFO"
        ));
        println!("--present {flag}: swapchain {used:?}, fell back: {fell_back}");
        let expected = if fell_back { "FIFO" } else { vk };
        assert!(
            !used.is_empty() && used.iter().all(|&u| u == expected),
            "--present {flag}: {err}"
        );
        assert!(
            flag != "fifo" || !fell_back,
            "FIFO is always offered: {err}"
        );
        if mesa {
            assert_eq!(
                fell_back,
                flag == "immediate",
                "Mesa's headless surface: {err}"
            );
        }
    }
}
