//! `vkrt view` headless (VK_EXT_headless_surface, the same swapchain and frame code as a
//! window), driven by scripts, on lavapipe with validation: any message fails the run (the
//! viewer exits non-zero). Frames are read back from the viewer's debug log:
//! `frame N: view V, S spp, ...` and `frame N: rss R MiB`.

use crate::common;
use crate::gltf_writer;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vkrt-view-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn view(args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vkrt"));
    cmd.arg("view").arg("--headless").args(args);
    cmd.env("RUST_LOG", "vkrt::viewer=debug,vkrt=warn");
    if vkrt::gpu::context::validation_layer_available() {
        cmd.env("VKRT_VALIDATION", "1");
    }
    cmd.output().expect("run vkrt view")
}

/// Runs the headless viewer at `size` for `frames` frames of `script` (written into `dir`) and
/// returns its log, which must end in success.
fn run_script(dir: &Path, script: &str, size: (u32, u32), frames: u32) -> String {
    let script = write_script(dir, script);
    let (w, h, n) = (size.0.to_string(), size.1.to_string(), frames.to_string());
    let out = view(&[
        "--width",
        &w,
        "--height",
        &h,
        "--frames",
        &n,
        "--script",
        script.to_str().unwrap(),
    ]);
    let log = stderr(&out);
    assert!(out.status.success(), "vkrt view failed:\n{log}");
    log
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// (frame, view, spp) of every frame the viewer logged.
fn frames(log: &str) -> Vec<(u64, String, u32)> {
    log.lines()
        .filter_map(|l| {
            let rest = &l[l.find("] frame ")? + 8..];
            let (n, rest) = rest.split_once(": view ")?;
            let (view, rest) = rest.split_once(", ")?;
            let spp = rest.split_once(" spp")?.0;
            Some((n.parse().ok()?, view.to_string(), spp.parse().ok()?))
        })
        .collect()
}

/// (frame, resident MiB).
fn rss(log: &str) -> Vec<(u64, f64)> {
    log.lines()
        .filter_map(|l| {
            let rest = &l[l.find("] frame ")? + 8..];
            let (n, rest) = rest.split_once(": rss ")?;
            Some((n.parse().ok()?, rest.split_once(" MiB")?.0.parse().ok()?))
        })
        .collect()
}

fn write_script(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("script.txt");
    std::fs::write(&path, text).expect("write script");
    path
}

/// 200 frames of an orbit, switching between the path tracer and AO every 20 frames (both
/// renderers exist from frame 20 on): every frame completes, validation stays silent, and the
/// resident memory at frame 199 is within 5% of frame 50 (nothing grows per frame).
#[test]
fn scripted_orbit_through_both_views_does_not_leak() {
    let Some(_gpu) = common::gpu("scripted_orbit_through_both_views_does_not_leak") else {
        return;
    };
    let dir = temp_dir("orbit");
    let mut script = String::from("0 set pt.target_spp 1000\n");
    for f in 1..200 {
        script.push_str(&format!("{f} orbit 4 0\n"));
        if f % 20 == 0 {
            let v = if (f / 20) % 2 == 1 { "ao" } else { "pt" };
            script.push_str(&format!("{f} view {v}\n"));
        }
    }
    let log = run_script(&dir, &script, (400, 120), 200);
    let frames = frames(&log);
    assert_eq!(frames.len(), 200, "frames logged: {}", frames.len());
    assert!(frames.iter().any(|f| f.1 == "ao") && frames.iter().any(|f| f.1 == "pt"));
    let rss = rss(&log);
    let at = |n: u64| {
        rss.iter()
            .find(|r| r.0 == n)
            .map(|r| r.1)
            .expect("rss line")
    };
    let (r50, r199) = (at(50), at(199));
    println!("resident memory: frame 50 {r50:.1} MiB, frame 199 {r199:.1} MiB");
    assert!(
        r199 <= r50 * 1.05,
        "resident memory grew from {r50:.1} MiB (frame 50) to {r199:.1} MiB (frame 199)"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// After a camera move the path tracer starts again from one sample.
#[test]
fn a_camera_move_restarts_the_path_tracer() {
    let Some(_gpu) = common::gpu("a_camera_move_restarts_the_path_tracer") else {
        return;
    };
    let dir = temp_dir("reset");
    let script = write_script(&dir, "20 orbit 40 0\n");
    let out = view(&[
        "--width",
        "340",
        "--height",
        "80",
        "--frames",
        "80",
        "--script",
        script.to_str().unwrap(),
    ]);
    let log = stderr(&out);
    assert!(out.status.success(), "vkrt view failed:\n{log}");
    let spp: Vec<u32> = frames(&log).iter().map(|f| f.2).collect();
    assert_eq!(spp.len(), 80);
    // Still: one sample a frame.
    assert_eq!(&spp[..20], &(1..=20).collect::<Vec<u32>>()[..], "{spp:?}");
    // The orbit's first frame restarts; while the camera eases it keeps restarting, and once
    // it has settled the samples add up again.
    assert_eq!(spp[20], 1, "{spp:?}");
    let last = *spp.last().unwrap();
    assert!(last > 10 && last < 60, "{spp:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A malformed glTF opened at run time is reported and the previous scene stays: the viewer
/// keeps rendering the Cornell box and exits normally.
#[test]
fn a_malformed_file_keeps_the_previous_scene() {
    let Some(_gpu) = common::gpu("a_malformed_file_keeps_the_previous_scene") else {
        return;
    };
    let dir = temp_dir("malformed");
    let bad = dir.join("broken.gltf");
    std::fs::write(&bad, r#"{"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": {"POSITION": 7}}]}]}"#)
        .unwrap();
    let log = open_fails_and_cornell_stays(&dir, bad.to_str().unwrap(), &[]);
    assert!(
        log.contains("cannot open") && log.contains("broken.gltf"),
        "no error for the broken file:\n{log}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs the viewer on the Cornell box for 10 frames, opening `source` at frame 4, and checks
/// that it went on with the Cornell box (every frame logged, the screenshot shows it); the log.
fn open_fails_and_cornell_stays(dir: &Path, source: &str, extra: &[&str]) -> String {
    let shot = dir.join("after.png");
    let script = write_script(dir, &format!("4 open {source}\n"));
    let mut args = vec!["--width", "400", "--height", "160", "--frames", "10"];
    args.extend(extra);
    args.extend(["--script", script.to_str().unwrap()]);
    args.extend(["--screenshot", shot.to_str().unwrap()]);
    let out = view(&args);
    let log = stderr(&out);
    assert!(out.status.success(), "vkrt view failed:\n{log}");
    assert_eq!(frames(&log).len(), 11, "frames after the failed open");
    assert_cornell_and_panels(&shot);
    log
}

/// The screenshot is what is shown: the panels on the left (light text on a dark panel) and the
/// Cornell box beside them (its red left wall and green right wall).
fn assert_cornell_and_panels(shot: &Path) {
    let img = image::open(shot).expect("screenshot").to_rgb8();
    let (w, h) = img.dimensions();
    let px = |x: u32, y: u32| img.get_pixel(x, y).0.map(|c| c as i32);
    // Panel: the text makes bright pixels, the background dark ones, in its first 200 pixels.
    let (mut bright, mut dark) = (0, 0);
    for y in 0..h {
        for x in 0..200.min(w) {
            let p = px(x, y);
            let l = p[0] + p[1] + p[2];
            bright += (l > 450) as u32;
            dark += (l < 150) as u32;
        }
    }
    assert!(
        bright > 100 && dark > 1000,
        "panel: {bright} bright, {dark} dark pixels"
    );
    // Picture: red-dominated and green-dominated pixels right of the panel.
    let (mut red, mut green) = (0, 0);
    for y in 0..h {
        for x in 280.min(w)..w {
            let p = px(x, y);
            red += (p[0] > p[1] + 30 && p[0] > p[2] + 30) as u32;
            green += (p[1] > p[0] + 30 && p[1] > p[2] + 30) as u32;
        }
    }
    assert!(
        red > 50 && green > 50,
        "picture: {red} red, {green} green pixels"
    );
}

/// The headless screenshot of the embedded scene: panels and picture.
#[test]
fn screenshot_shows_the_scene_and_the_panels() {
    let Some(_gpu) = common::gpu("screenshot_shows_the_scene_and_the_panels") else {
        return;
    };
    let dir = temp_dir("shot");
    let shot = dir.join("view.png");
    let out = view(&[
        "--width",
        "480",
        "--height",
        "200",
        "--frames",
        "4",
        "--screenshot",
        shot.to_str().unwrap(),
    ]);
    let log = stderr(&out);
    assert!(out.status.success(), "vkrt view failed:\n{log}");
    assert!(
        shot.with_extension("exr").exists(),
        "no linear EXR beside the PNG"
    );
    assert_cornell_and_panels(&shot);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bad arguments: exit 2 before any window or device.
#[test]
fn bad_view_arguments_exit_2() {
    for (args, needle) in [
        (&["--view", "sideways"][..], "--view"),
        (&["--screenshot", "x.jpg"][..], "--screenshot"),
        (&["--width", "0"][..], "--width"),
    ] {
        let out = view(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(needle), "{args:?}: {}", stderr(&out));
    }
}

/// The G-buffer debug views show what the G-buffer holds: in the albedo view (its linear EXR)
/// each Cornell material's base colour appears (RGBA8: within 1/255 and rounding), and in the
/// normal view the floor is n * 0.5 + 0.5 = (0.5, 1, 0.5).
#[test]
fn g_buffer_views_show_albedo_and_normals() {
    let Some(_gpu) = common::gpu("g_buffer_views_show_albedo_and_normals") else {
        return;
    };
    let dir = temp_dir("gbuffer");
    let scene = vkrt::scene::builtin::cornell_box();
    let count = |rgba: &[f32], want: [f32; 3], tol: f32| {
        rgba.chunks_exact(4)
            .filter(|p| (0..3).all(|k| (p[k] - want[k]).abs() <= tol))
            .count()
    };
    for (name, wants) in [
        (
            "albedo",
            scene
                .materials
                .iter()
                .filter(|m| m.name != "light")
                .map(|m| m.base_color.truncate().to_array())
                .collect::<Vec<_>>(),
        ),
        ("normal", vec![[0.5, 1.0, 0.5]]),
    ] {
        let script = write_script(&dir, &format!("0 view {name}\n"));
        let shot = dir.join(format!("{name}.png"));
        let out = view(&[
            "--width",
            "400",
            "--height",
            "160",
            "--frames",
            "2",
            "--script",
            script.to_str().unwrap(),
            "--screenshot",
            shot.to_str().unwrap(),
        ]);
        let log = stderr(&out);
        assert!(out.status.success(), "vkrt view failed:\n{log}");
        let (_, _, rgba, _) =
            vkrt::output::read_exr(&shot.with_extension("exr")).expect("the view's EXR");
        for want in wants {
            let n = count(&rgba, want, 0.006);
            assert!(n > 100, "{name} view: {n} pixels of {want:?}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The viewer lights a file by the same rule as `vkrt render`, and says so the same way: Suzanne
/// has no light at all, so it gets the uniform environment of 1 and the warning; the built-in
/// Cornell box has its own light and gets neither.
#[test]
fn the_viewer_warns_when_it_adds_the_default_environment() {
    let Some(_gpu) = common::gpu("the_viewer_warns_when_it_adds_the_default_environment") else {
        return;
    };
    let suzanne = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/models/Suzanne/Suzanne.gltf"
    );
    let warning = "lighting it with a uniform environment of radiance 1";
    let out = view(&[
        "--width", "200", "--height", "100", "--frames", "2", suzanne,
    ]);
    let log = stderr(&out);
    assert!(out.status.success(), "vkrt view failed:\n{log}");
    assert!(
        log.contains(warning),
        "no default-environment warning:\n{log}"
    );
    let out = view(&["--width", "200", "--height", "100", "--frames", "2"]);
    let log = stderr(&out);
    assert!(out.status.success(), "vkrt view failed:\n{log}");
    assert!(
        !log.contains(warning),
        "a warning for the lit Cornell box:\n{log}"
    );
}

/// The path-traced view's SVGF: its debug views (variance, history length) and SVGF on and off
/// run through a script under validation, and a screenshot with `screenshot.denoise` on saves an
/// EXR denoised by Open Image Denoise, with the noisy image and the guides as layers.
#[cfg(feature = "denoise")]
#[test]
fn svgf_views_and_a_denoised_screenshot() {
    let Some(_gpu) = common::gpu("svgf_views_and_a_denoised_screenshot") else {
        return;
    };
    let dir = temp_dir("svgf");
    let script = write_script(
        &dir,
        "0 view pt-variance\n2 view pt-history\n4 orbit 20 0\n5 view pt\n6 set pt.svgf false\n\
         7 set pt.svgf true\n8 set screenshot.denoise true\n",
    );
    let shot = dir.join("svgf.png");
    let out = view(&[
        "--width",
        "360",
        "--height",
        "120",
        "--frames",
        "10",
        "--script",
        script.to_str().unwrap(),
        "--screenshot",
        shot.to_str().unwrap(),
    ]);
    let log = stderr(&out);
    assert!(out.status.success(), "vkrt view failed:\n{log}");
    for view in ["pt-variance", "pt-history", "pt"] {
        assert!(log.contains(&format!("setting view = {view}")), "{log}");
    }
    let file = vkrt::output::read_exr_channels(&shot.with_extension("exr")).expect("the EXR");
    for name in ["R", "noisy.R", "albedo.R", "normal.X"] {
        assert!(
            file.channels.contains_key(name),
            "no channel {name}: {:?}",
            file.channels.keys()
        );
    }
    assert!(file
        .attributes
        .get("vkrt.denoiser")
        .is_some_and(|d| d.contains("Open Image Denoise")));
    assert!(file.channels["R"].iter().all(|v| v.is_finite()));
    let _ = std::fs::remove_dir_all(&dir);
}

/// (frame, CPU wall time of its step in ms): the driver's `frame N: rss ..., step S ms`.
fn steps(log: &str) -> Vec<(u64, f64)> {
    log.lines()
        .filter_map(|l| {
            let rest = &l[l.find("] frame ")? + 8..];
            let (n, rest) = rest.split_once(": rss ")?;
            let step = rest.split_once(", step ")?.1.split_once(" ms")?.0;
            Some((n.parse().ok()?, step.parse().ok()?))
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Where a time target stopped the accumulation, in the run's own frame times: the restart
/// frame `from`, the frame `k` that first added no sample, and the steps' sum from `from` up
/// to k's check and up to the check before (the viewer measures from the dispatch of the first
/// sample, and headless frames follow each other at once, so elapsed = the steps' sum).
fn time_target_stop(log: &str, from: u64) -> (u64, f64, f64) {
    let spp: std::collections::BTreeMap<u64, u32> =
        frames(log).into_iter().map(|f| (f.0, f.2)).collect();
    let step: std::collections::BTreeMap<u64, f64> = steps(log).into_iter().collect();
    assert_eq!(
        spp[&from], 1,
        "the accumulation did not restart at frame {from}: {spp:?}"
    );
    let k = (from + 1..)
        .take_while(|n| spp.contains_key(n))
        .find(|n| spp[n] == spp[&(n - 1)])
        .unwrap_or_else(|| panic!("the accumulation never stopped: {spp:?}"));
    let sum = |to: u64| -> f64 { (from..to).map(|n| step[&n]).sum::<f64>() / 1e3 };
    (k, sum(k), sum(k - 1))
}

/// The path tracer's target can be a time: the accumulation stops once it has run that long,
/// short of the target spp; with the time target off it goes on, one sample a frame. No verdict
/// from the clock: the target is 30 frames of the untimed run, and the timed run must stop within
/// two of its own frames of the target as its frame times add up. Planted: the same stop judged
/// against half and twice the target (a target read in the wrong unit) is rejected.
#[test]
fn a_time_target_stops_the_accumulation() {
    let Some(_gpu) = common::gpu("a_time_target_stops_the_accumulation") else {
        return;
    };
    let dir = temp_dir("time-target");
    let run = |script: &str, frames: &str| -> String {
        let script = write_script(&dir, script);
        let out = view(&[
            "--width",
            "340",
            "--height",
            "80",
            "--frames",
            frames,
            "--script",
            script.to_str().unwrap(),
        ]);
        let log = stderr(&out);
        assert!(out.status.success(), "vkrt view failed:\n{log}");
        log
    };
    let untimed = run(
        "0 set pt.target_spp 100000\n0 set pt.target_time off\n",
        "100",
    );
    let spp: Vec<u32> = frames(&untimed).iter().map(|f| f.2).collect();
    assert_eq!(spp, (1..=100).collect::<Vec<u32>>(), "{spp:?}");
    // After the first frames (pipelines, the first uploads).
    let frame = median(
        steps(&untimed)
            .iter()
            .filter(|s| s.0 >= 10)
            .map(|s| s.1)
            .collect(),
    ) / 1e3;
    let target = 30.0 * frame;
    // The max-depth change at frame 10 restarts the accumulation, after the first frames.
    let timed = run(
        &format!(
            "0 set pt.target_spp 100000\n0 set pt.target_time {target:.4}\n10 set pt.max_depth 7\n"
        ),
        "160",
    );
    let spp: Vec<u32> = frames(&timed).iter().map(|f| f.2).collect();
    assert_eq!(spp.len(), 160);
    let (k, at, before) = time_target_stop(&timed, 10);
    // Two of the run's own accumulating frames (the frames after the stop are cheaper).
    let accumulating = steps(&timed).into_iter().filter(|s| (10..k).contains(&s.0));
    let slack = 2.0 * median(accumulating.map(|s| s.1 / 1e3).collect());
    println!(
        "target {target:.3} s (30 frames of {:.1} ms): stopped at frame {k}, {at:.3} s of frames after the restart ({before:.3} s the frame before); slack {slack:.3} s",
        frame * 1e3
    );
    let judge = |target: f64| at >= target - slack && before <= target + slack;
    assert!(
        judge(target),
        "stopped at {at:.3} s (the frame before: {before:.3} s) for a target of {target:.3} s"
    );
    assert!(
        spp[k as usize..].iter().all(|&s| s == spp[k as usize]) && spp[k as usize] > 1,
        "the accumulation went on: {spp:?}"
    );
    assert!(
        k + 10 < 160,
        "the stop at frame {k} leaves too few frames to see it hold"
    );
    for planted in [0.5 * target, 2.0 * target] {
        assert!(
            !judge(planted),
            "the stop also fits a target of {planted:.3} s"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A quad with one 4096 x 4096 base colour texture: 64 MiB of RGBA8 on the device, more than the
/// memory-limit test's 40 MiB, while its PNG (a smooth pattern) is a few hundred KiB.
fn big_texture_scene(dir: &Path) -> PathBuf {
    use glam::{Vec2, Vec3};
    const SIDE: u32 = 4096;
    let mut pixels = Vec::with_capacity((SIDE * SIDE * 4) as usize);
    for y in 0..SIDE {
        for x in 0..SIDE {
            pixels.extend_from_slice(&[(x >> 4) as u8, (y >> 4) as u8, 128, 255]);
        }
    }
    let mut w = gltf_writer::GltfWriter::new();
    let image = w.png_image(SIDE, SIDE, &pixels);
    let sampler = w.sampler(
        gltf_writer::LINEAR,
        gltf_writer::LINEAR,
        gltf_writer::REPEAT,
        gltf_writer::REPEAT,
    );
    let texture = w.texture(image, sampler);
    let material = w.add(
        "materials",
        serde_json::json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": texture } } }),
    );
    let p = [
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(-1.0, 1.0, 0.0),
    ];
    let uv = [
        Vec2::new(0.0, 1.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(1.0, 0.0),
        Vec2::ZERO,
    ];
    let mesh = w.quad_mesh(p, Vec3::Z, uv, None, material);
    let node = w.node(serde_json::json!({ "mesh": mesh }));
    w.scene(&[node]);
    let path = dir.join("big texture.gltf");
    w.write_embedded(&path);
    path
}

/// Under `--memory-limit`, opening a scene that does not fit reports the allocation that failed
/// and the device's budget, and the viewer keeps rendering the scene it had.
#[test]
fn a_scene_too_big_for_the_memory_limit_keeps_the_previous_one() {
    let Some(_gpu) = common::gpu("a_scene_too_big_for_the_memory_limit_keeps_the_previous_one")
    else {
        return;
    };
    let dir = temp_dir("memory-limit");
    let big = big_texture_scene(&dir);
    let log = open_fails_and_cornell_stays(&dir, big.to_str().unwrap(), &["--memory-limit", "40M"]);
    assert!(
        log.contains("cannot open") && log.contains("out of device memory allocating"),
        "no out-of-memory error for a 64 MiB texture under a 40 MiB limit:\n{log}"
    );
    assert!(log.contains("--memory-limit 40.0 MiB"), "{log}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The viewer's `host traffic per frame (median bytes): read R, written W`, over its frames
/// after the first few.
fn host_traffic(log: &str) -> (f64, f64) {
    let key = "host traffic per frame (median bytes): read ";
    let line = log
        .lines()
        .find(|l| l.contains(key))
        .unwrap_or_else(|| panic!("no host traffic line:\n{log}"));
    let rest = &line[line.find(key).unwrap() + key.len()..];
    let (read, written) = rest.split_once(", written ").expect("written");
    (
        read.trim().parse().expect("read"),
        written.trim().parse().expect("written"),
    )
}

/// In the steady state a frame moves at most a few KiB between host and device: the uniform
/// rings' camera and settings and the counters (hundreds of bytes), never an image. 4 KiB is
/// far below the smallest image here (340x80 RGBA8 is 106 KiB; the linear image 425 KiB), so
/// any per-frame readback or re-upload of one fails. Both renderers, the camera moving (so the
/// uniforms change) and still. Planted: the same run with a screenshot every frame (a readback
/// of the shown image and the linear one) must fail the same bound.
#[test]
fn steady_state_host_traffic_is_a_few_kib_per_frame() {
    let Some(_gpu) = common::gpu("steady_state_host_traffic_is_a_few_kib_per_frame") else {
        return;
    };
    const BOUND: f64 = 4096.0;
    let dir = temp_dir("host-traffic");
    let shot = dir.join("every frame.png");
    let run = |every_frame: &str| -> (f64, f64) {
        let mut script = String::from("0 set pt.target_spp 1000\n");
        for f in 1..40 {
            if f == 20 {
                script.push_str("20 view ao\n");
            }
            if f % 2 == 0 {
                script.push_str(&format!("{f} orbit 4 0\n"));
            }
            script.push_str(&every_frame.replace("{f}", &f.to_string()));
        }
        host_traffic(&run_script(&dir, &script, (340, 80), 40))
    };
    let (read, written) = run("");
    println!("host traffic per frame: read {read} B, written {written} B");
    assert!(
        read <= BOUND && written <= BOUND,
        "read {read} B, written {written} B a frame"
    );
    let planted = run(&format!("{{f}} screenshot {}\n", shot.display()));
    println!(
        "with a screenshot every frame: read {} B, written {} B",
        planted.0, planted.1
    );
    assert!(
        planted.0 > BOUND || planted.1 > BOUND,
        "a readback every frame stays within the bound: {planted:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `pt.noise_threshold` turns adaptive sampling on in the viewer: with a threshold every pixel
/// meets at once, each stops after the minimum samples and the frames then trace no rays; with
/// it off the same frames go on tracing.
#[test]
fn the_viewer_samples_adaptively_and_converged_pixels_stop() {
    let Some(_gpu) = common::gpu("the_viewer_samples_adaptively_and_converged_pixels_stop") else {
        return;
    };
    let dir = temp_dir("viewer_adaptive");
    let late_rays = |script: &str| -> Vec<u64> {
        let log = run_script(&dir, script, (48, 32), 60);
        let rays: Vec<(u64, u64)> = (log.lines())
            .filter_map(|l| {
                let rest = &l[l.find("] path-traced frame ")? + 20..];
                let (n, rest) = rest.split_once(": ")?;
                Some((n.parse().ok()?, rest.split_once(" rays")?.0.parse().ok()?))
            })
            .collect();
        assert!(rays.len() > 40, "too few path-traced frames logged:\n{log}");
        rays.iter().filter(|(n, _)| *n >= 45).map(|r| r.1).collect()
    };
    let adaptive = late_rays("0 set pt.noise_threshold 10\n");
    assert!(
        !adaptive.is_empty() && adaptive.iter().all(|&r| r == 0),
        "converged frames still trace: {adaptive:?}"
    );
    let uniform = late_rays("0 set pt.max_depth 8\n");
    assert!(
        uniform.iter().all(|&r| r > 0),
        "without adaptive sampling the late frames traced nothing: {uniform:?}"
    );
}
