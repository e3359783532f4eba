//! `vkrt view` headless (VK_EXT_headless_surface, the same swapchain and frame code as a
//! window), driven by scripts, on lavapipe with validation: any message fails the run (the
//! viewer exits non-zero). Frames are read back from the viewer's debug log:
//! `frame N: view V, S spp, ...` and `frame N: rss R MiB`.

mod common;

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
    let script = write_script(&dir, &script);
    let out = view(&[
        "--width",
        "400",
        "--height",
        "120",
        "--frames",
        "200",
        "--script",
        script.to_str().unwrap(),
    ]);
    let log = stderr(&out);
    assert!(out.status.success(), "vkrt view failed:\n{log}");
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
        "/../shared/assets/Suzanne/Suzanne.gltf"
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

/// The path tracer's target can be a time: the accumulation stops once it has run that long,
/// short of the target spp; with the time target off it goes on, one sample a frame.
#[test]
fn a_time_target_stops_the_accumulation() {
    let Some(_gpu) = common::gpu("a_time_target_stops_the_accumulation") else {
        return;
    };
    let dir = temp_dir("time-target");
    let run = |target: &str| -> Vec<u32> {
        let script = write_script(
            &dir,
            &format!("0 set pt.target_spp 100000\n0 set pt.target_time {target}\n"),
        );
        let out = view(&[
            "--width",
            "340",
            "--height",
            "80",
            "--frames",
            "200",
            "--script",
            script.to_str().unwrap(),
        ]);
        let log = stderr(&out);
        assert!(out.status.success(), "vkrt view failed:\n{log}");
        frames(&log).iter().map(|f| f.2).collect()
    };
    // Frames take about 30 ms here with validation, so 0.5 s is a few dozen samples.
    let timed = run("0.5");
    assert_eq!(timed.len(), 200);
    let last = *timed.last().unwrap();
    assert!(last > 0 && last < 150, "{timed:?}");
    assert!(
        timed[150..].iter().all(|&s| s == last),
        "the accumulation went on: {timed:?}"
    );
    let untimed = run("off");
    assert_eq!(untimed.last(), Some(&200), "{untimed:?}");
    let _ = std::fs::remove_dir_all(&dir);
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
    let helmet = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/assets/DamagedHelmet/DamagedHelmet.gltf"
    );
    let log = open_fails_and_cornell_stays(&dir, helmet, &["--memory-limit", "40M"]);
    assert!(
        log.contains("cannot open") && log.contains("out of device memory allocating"),
        "no out-of-memory error for the helmet:\n{log}"
    );
    assert!(log.contains("--memory-limit 40.0 MiB"), "{log}");
    let _ = std::fs::remove_dir_all(&dir);
}
