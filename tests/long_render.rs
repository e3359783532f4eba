//! Long renders (issue 18): a signal saves the samples done, a second exits at once; a time
//! limit stops within one batch; `--resume` equals the render never stopped, bit for bit, and
//! refuses files of another render naming the field; parts of sample ranges merge into the
//! single render of their range (within f32 rounding), and bad sets of parts are refused.
//! Everything runs the `vkrt` binary on lavapipe with validation on.

use crate::common;
use crate::gltf_writer;

use common::cli::{stderr, temp_dir, vkrt};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use vkrt::output::{read_exr_channels, ExrChannels};

const SIZE: [&str; 4] = ["--width", "24", "--height", "24"];

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Starts `vkrt render ARGS` with the test hold `VKRT_TEST_HOLD=hold` (src/cli/render_pt.rs)
/// and returns once it is held after its first submission with samples (so it is partway
/// whatever the device's speed), with stdout's further lines as they come.
fn start_held(args: &[&str], hold: &str) -> (Child, std::sync::mpsc::Receiver<String>) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vkrt"));
    cmd.arg("render").args(args).env("VKRT_TEST_HOLD", hold);
    if vkrt::gpu::context::validation_layer_available() {
        cmd.env("VKRT_VALIDATION", "1");
    }
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn vkrt");
    let mut lines = BufReader::new(child.stdout.take().expect("stdout")).lines();
    let first = lines.next().and_then(Result::ok).unwrap_or_default();
    assert!(
        first.starts_with("vkrt: rendering samples"),
        "vkrt did not start rendering: {first:?}"
    );
    let held = lines.next().and_then(Result::ok).unwrap_or_default();
    assert!(
        held.contains("test hold:") && held.contains("waiting for a signal"),
        "vkrt was not held after its first samples: {held:?}"
    );
    let (send, receive) = std::sync::mpsc::channel();
    // Drains stdout to its end even once no one listens: a closed pipe would fail vkrt's prints.
    std::thread::spawn(move || {
        for l in lines.map_while(Result::ok) {
            let _ = send.send(l);
        }
    });
    (child, receive)
}

/// `start_held`, with the rest of stdout collected by a thread.
fn start_held_collected(args: &[&str]) -> (Child, std::thread::JoinHandle<String>) {
    let (child, lines) = start_held(args, "samples");
    let rest = std::thread::spawn(move || lines.iter().map(|l| l + "\n").collect());
    (child, rest)
}

/// Sends `signal` to the child itself (no `kill` program, no spawn between the decision and the
/// signal).
fn kill(child: &Child, signal: libc::c_int) {
    let pid = libc::pid_t::try_from(child.id()).expect("pid");
    // SAFETY: kill(2) takes plain integers; the pid is our own unreaped child.
    let r = unsafe { libc::kill(pid, signal) };
    assert_eq!(
        r,
        0,
        "kill({pid}, {signal}): {}",
        std::io::Error::last_os_error()
    );
}

fn read(path: &Path) -> ExrChannels {
    read_exr_channels(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn attr<'a>(e: &'a ExrChannels, key: &str) -> &'a str {
    e.attributes
        .get(key)
        .map(String::as_str)
        .unwrap_or_else(|| panic!("no attribute {key}"))
}

fn spp(e: &ExrChannels) -> u32 {
    attr(e, "vkrt.spp").parse().expect("vkrt.spp")
}

/// The file is a valid partial render: 0 < done < asked, every pixel's state holds at most the
/// samples done, and the beauty is finite and not black.
fn assert_partial(e: &ExrChannels, asked: u32) -> u32 {
    let done = spp(e);
    assert!(done > 0 && done < asked, "done {done} of {asked}");
    assert_eq!(attr(e, "vkrt.samplesAsked"), asked.to_string());
    assert_eq!(attr(e, "vkrt.sampleRanges"), format!("0..{done}"));
    let n = &e.channels["state.N"];
    assert!(
        n.iter()
            .all(|&k| k <= done as f32 && k >= done as f32 - 2.0),
        "state.N vs {done}"
    );
    let r = &e.channels["R"];
    assert!(r.iter().all(|v| v.is_finite()) && r.iter().any(|&v| v > 0.0));
    done
}

#[test]
fn a_signal_saves_the_samples_done_and_exits_130_or_143() {
    let Some(_gpu) = common::gpu("a_signal_saves_the_samples_done_and_exits_130_or_143") else {
        return;
    };
    let dir = temp_dir("signal");
    for (signal, name, status) in [(libc::SIGINT, "INT", 130), (libc::SIGTERM, "TERM", 143)] {
        let exr = dir.join(format!("{name}.exr"));
        let png = dir.join(format!("{name}.png"));
        let mut args = SIZE.to_vec();
        args.extend(["--spp", "100000", "-o", s(&exr), "-o", s(&png)]);
        let (child, stdout) = start_held_collected(&args);
        kill(&child, signal);
        let out = child.wait_with_output().expect("wait");
        let stdout = stdout.join().expect("stdout");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(status),
            "SIG{name}: {stdout}\n{err}"
        );
        let e = read(&exr);
        let done = assert_partial(&e, 100000);
        assert!(
            err.contains(&format!(
                "interrupted by SIG{name}: saved {done} of 100000 samples per pixel"
            )),
            "{err}"
        );
        assert!(image::open(&png).is_ok(), "the PNG is written too");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_second_signal_exits_at_once_and_leaves_the_output_untouched() {
    let Some(_gpu) = common::gpu("a_second_signal_exits_at_once_and_leaves_the_output_untouched")
    else {
        return;
    };
    let dir = temp_dir("second-signal");
    let exr = dir.join("out.exr");
    std::fs::write(&exr, b"an earlier output").expect("write");
    let mut args = SIZE.to_vec();
    args.extend(["--spp", "100000", "-o", s(&exr)]);
    // The first signal asks for a save, which the hold keeps from starting; once vkrt says it
    // heard the first (two signals sent at once would arrive as one) and that the save waits,
    // the second ends the run before it.
    let (child, lines) = start_held(&args, "samples,save");
    kill(&child, libc::SIGINT);
    let (mut heard, mut waits) = (false, false);
    for l in lines.iter() {
        heard |= l.contains("SIGINT: finishing the submissions in flight");
        waits |= l.contains("test hold: saving waits for a second signal");
        if heard && waits {
            break;
        }
    }
    assert!(heard, "vkrt did not say it heard SIGINT");
    assert!(waits, "vkrt did not hold its save");
    kill(&child, libc::SIGINT);
    let out = child.wait_with_output().expect("wait");
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    assert_eq!(std::fs::read(&exr).expect("read"), b"an earlier output");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `time limit of L s reached at T s (longest submission B s)`.
fn time_limit_line(stdout: &str) -> (f64, f64, f64) {
    let line = stdout
        .lines()
        .find(|l| l.contains("time limit of"))
        .unwrap_or_else(|| panic!("no time-limit line in {stdout}"));
    let number = |after: &str| -> f64 {
        let rest = &line[line.find(after).expect(after) + after.len()..];
        rest.split(' ').next().unwrap().parse().expect("number")
    };
    (
        number("time limit of "),
        number("reached at "),
        number("longest submission "),
    )
}

/// The limit counts from vkrt's start (as a batch system counts), and the verdict is in the
/// times vkrt reports itself: it stopped within one submission of the limit, and used the time.
/// Far more samples are asked for than any device renders in the limit. A start-up slower than
/// the limit (validation and shader compilation on loaded cores) is its own correct outcome,
/// "no sample fits": vkrt must then say it ran past the limit before the first sample, and the
/// render is tried again with a limit past that start-up.
#[test]
fn a_time_limit_stops_within_one_batch_and_writes_a_valid_image() {
    let Some(_gpu) = common::gpu("a_time_limit_stops_within_one_batch_and_writes_a_valid_image")
    else {
        return;
    };
    let dir = temp_dir("time-limit");
    let exr = dir.join("out.exr");
    let asked = 1_000_000_000u32;
    let mut limit = 3.0f64;
    let stdout = loop {
        let limit_text = format!("{limit}");
        let mut args = vec!["render"];
        args.extend(SIZE);
        args.extend([
            "--spp",
            "1000000000",
            "--time-limit",
            &limit_text,
            "-o",
            s(&exr),
        ]);
        let out = vkrt(&args);
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        if out.status.success() {
            break stdout;
        }
        let err = stderr(&out);
        let key = "no sample fits (vkrt had run ";
        let ran: f64 = err
            .find(key)
            .and_then(|i| err[i + key.len()..].split(' ').next()?.parse().ok())
            .unwrap_or_else(|| panic!("{stdout}\n{err}"));
        println!("--time-limit {limit}: start-up took {ran:.3} s; again with more");
        assert!(
            ran >= limit,
            "no sample fitted, yet vkrt had run only {ran} s: {err}"
        );
        assert!(limit < 30.0, "start-up keeps outgrowing the limit: {err}");
        assert!(!exr.exists(), "nothing is written");
        limit = (2.0 * ran).ceil();
    };
    let (reported, at, batch) = time_limit_line(&stdout);
    assert_eq!(reported, limit);
    println!("stopped at {at:.3} s of {limit} s; longest submission {batch:.3} s");
    assert!(
        at <= limit + batch,
        "stopped at {at} s, more than one batch ({batch} s) late"
    );
    assert!(
        at >= limit - 2.0 * batch,
        "stopped at {at} s: the time was not used"
    );
    assert_partial(&read(&exr), asked);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every channel of `a` equals `b`'s bit for bit.
fn assert_identical(a: &ExrChannels, b: &ExrChannels) {
    assert_eq!((a.width, a.height), (b.width, b.height));
    assert_eq!(
        a.channels.keys().collect::<Vec<_>>(),
        b.channels.keys().collect::<Vec<_>>()
    );
    for (name, values) in &a.channels {
        let other = &b.channels[name];
        let differ = values
            .iter()
            .zip(other)
            .filter(|(x, y)| x.to_bits() != y.to_bits())
            .count();
        assert_eq!(differ, 0, "channel {name}: {differ} values differ");
    }
}

#[test]
fn a_resumed_render_equals_the_render_never_stopped_bit_for_bit() {
    let Some(_gpu) = common::gpu("a_resumed_render_equals_the_render_never_stopped_bit_for_bit")
    else {
        return;
    };
    let dir = temp_dir("resume");
    let (part, full) = (dir.join("part.exr"), dir.join("full.exr"));
    // AOVs (their state resumes too) and 3 samples a dispatch (the stop is at a dispatch).
    let common_args = [
        "--width",
        "32",
        "--height",
        "32",
        "--spp",
        "100",
        "--aov",
        "albedo,depth,variance",
        "--samples-per-dispatch",
        "3",
        "--seed",
        "5",
    ];
    let run = |extra: &[&str]| {
        let mut args = vec!["render"];
        args.extend(common_args);
        args.extend(extra);
        let out = vkrt(&args);
        assert!(out.status.success(), "vkrt {args:?}: {}", stderr(&out));
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    // Stopped partway on any device: held after its first samples, then SIGTERM.
    let mut args = common_args.to_vec();
    args.extend(["-o", s(&part)]);
    let (child, _) = start_held(&args, "samples");
    kill(&child, libc::SIGTERM);
    let out = child.wait_with_output().expect("wait");
    assert_eq!(out.status.code(), Some(143), "{}", stderr(&out));
    let partial = read(&part);
    let done = assert_partial(&partial, 100);
    // In place: the output is the file resumed from.
    let resumed = run(&["--resume", s(&part), "-o", s(&part)]);
    assert!(
        resumed.contains(&format!("rendering samples {done}..100")),
        "{resumed}"
    );
    run(&["-o", s(&full)]);
    let (a, b) = (read(&part), read(&full));
    assert_eq!(spp(&a), 100);
    assert_identical(&a, &b);
    // Not vacuous: the partial image differs from the finished one.
    let differ = (partial.channels["R"].iter().zip(&b.channels["R"]))
        .filter(|(x, y)| x != y)
        .count();
    assert!(
        differ > 500,
        "only {differ} of 1024 pixels changed after the partial"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_refuses_a_file_of_another_render_naming_the_field() {
    let Some(_gpu) = common::gpu("resume_refuses_a_file_of_another_render_naming_the_field") else {
        return;
    };
    let dir = temp_dir("resume-mismatch");
    let part = dir.join("part.exr");
    let mut args = vec!["render"];
    args.extend(SIZE);
    args.extend(["--spp", "2", "-o", s(&part)]);
    let out = vkrt(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let resume = |extra: &[&str], field: &str| {
        let out_file = dir.join("out.exr");
        let mut args = vec!["render", "--resume", s(&part), "-o", s(&out_file)];
        if !extra.contains(&"--samples") {
            args.extend(["--spp", "4"]);
        }
        if !extra.contains(&"--width") {
            args.extend(SIZE);
        }
        args.extend(extra);
        let out = vkrt(&args);
        let err = stderr(&out);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{extra:?} must be refused: {err}"
        );
        assert!(
            err.contains(field),
            "{extra:?}: the message must name {field}: {err}"
        );
        assert!(!out_file.exists(), "{extra:?}: nothing is written");
    };
    resume(&["--seed", "1"], "vkrt.seed");
    resume(&["--sampler", "independent"], "vkrt.sampler");
    resume(&["--max-depth", "3"], "vkrt.maxDepth");
    resume(&["--clamp", "5"], "vkrt.clamp");
    resume(&["--vndf", "heitz"], "vkrt.vndf");
    resume(&["--samples-per-dispatch", "2"], "vkrt.samplesPerDispatch");
    resume(&["--width", "16", "--height", "24"], "size");
    resume(&["furnace"], "vkrt.sceneHash");
    resume(&["--env", "0.5"], "vkrt.sceneHash");
    resume(&["--samples", "1..4"], "vkrt.sampleStart");
    resume(&["--aov", "albedo"], "no AOVs");
    // A file that is not a render part: an AO image has no render record.
    let ao = dir.join("ao.exr");
    let mut args = vec!["render", "--mode", "ao"];
    args.extend(SIZE);
    args.extend(["--spp", "1", "-o", s(&ao)]);
    assert!(vkrt(&args).status.success());
    let mut args = vec!["render", "--resume", s(&ao), "-o"];
    let out_file = dir.join("out2.exr");
    args.push(s(&out_file));
    args.extend(SIZE);
    let out = vkrt(&args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("ao.exr") && err.contains("missing"), "{err}");
    // A file that is not there is an error naming it (exit 1).
    let mut args = vec!["render", "--resume", "/nonexistent/part.exr"];
    args.extend(SIZE);
    let out = vkrt(&args);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("/nonexistent/part.exr"),
        "{}",
        stderr(&out)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Renders `range` of the merge tests' render to `path`.
fn render_range(range: &str, path: &Path, extra: &[&str]) {
    let mut args = vec!["render"];
    args.extend(SIZE);
    args.extend(["--aov", "albedo,normal,depth,variance", "--samples", range]);
    if !extra.contains(&"--seed") {
        args.extend(["--seed", "2"]);
    }
    args.extend(extra);
    args.extend(["-o", s(path)]);
    let out = vkrt(&args);
    assert!(out.status.success(), "vkrt {args:?}: {}", stderr(&out));
}

fn merge(parts: &[&PathBuf], out: &Path) -> std::process::Output {
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(|p| s(p)));
    args.extend(["-o", s(out)]);
    vkrt(&args)
}

/// How far `a` is from `b`: the worst relative difference over the beauty and AOV channels
/// (variance relative to its own size), or None when the sample counts differ.
fn merge_error(a: &ExrChannels, b: &ExrChannels) -> Option<f64> {
    if a.channels["state.N"] != b.channels["state.N"] {
        return None;
    }
    let mut worst = 0.0f64;
    for name in ["R", "G", "B", "albedo.R", "normal.X", "Z", "variance.G"] {
        for (x, y) in a.channels[name].iter().zip(&b.channels[name]) {
            let (x, y) = (*x as f64, *y as f64);
            if x.is_infinite() && x == y {
                continue;
            }
            worst = worst.max((x - y).abs() / y.abs().max(1e-3));
        }
    }
    Some(worst)
}

/// f32 rounding of a running mean over up to 24 folds, and of the variance's sums.
const MERGE_TOLERANCE: f64 = 2e-5;

#[test]
fn merged_parts_equal_the_single_render_of_their_range() {
    let Some(_gpu) = common::gpu("merged_parts_equal_the_single_render_of_their_range") else {
        return;
    };
    let dir = temp_dir("merge");
    let single = dir.join("single.exr");
    render_range("0..24", &single, &[]);
    let reference = read(&single);
    let part = |r: &str| {
        let p = dir.join(format!("part-{}.exr", r.replace("..", "-")));
        render_range(r, &p, &[]);
        p
    };
    let two = [part("0..10"), part("10..24")];
    let four = [part("0..6"), part("6..12"), part("12..18"), part("18..24")];
    for (name, parts) in [
        ("2 parts", two.iter().collect::<Vec<_>>()),
        ("4 parts", four.iter().collect()),
    ] {
        let out = dir.join(format!("merged-{}.exr", parts.len()));
        let o = merge(&parts, &out);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let merged = read(&out);
        assert_eq!(spp(&merged), 24);
        assert_eq!(attr(&merged, "vkrt.sampleRanges"), "0..24");
        let e = merge_error(&merged, &reference).expect("the same sample counts");
        println!("{name}: worst relative difference from the single render {e:.2e}");
        assert!(e <= MERGE_TOLERANCE, "{name}: {e}");
        for layer in ["albedo", "normal", "variance", "state"] {
            assert!(
                merged
                    .attributes
                    .contains_key(&format!("vkrt.layer.{layer}")),
                "{layer}"
            );
        }
    }
    // Planted: three of the four parts miss samples 18..24 (the counts differ), and weighting
    // the parts equally instead of by their samples (a naive average of 0..6 and 6..24) is
    // far outside the tolerance.
    let three = dir.join("three.exr");
    let o = merge(&four[..3].iter().collect::<Vec<_>>(), &three);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(merge_error(&read(&three), &reference), None);
    let (p, q) = (dir.join("p.exr"), dir.join("q.exr"));
    render_range("0..6", &p, &[]);
    render_range("6..24", &q, &[]);
    let (p, q) = (read(&p), read(&q));
    let mut naive = reference.channels.clone();
    for c in ["R", "G", "B"] {
        naive.insert(
            c.into(),
            p.channels[c]
                .iter()
                .zip(&q.channels[c])
                .map(|(a, b)| 0.5 * (a + b))
                .collect(),
        );
    }
    let naive = ExrChannels {
        channels: naive,
        ..read(&single)
    };
    let e = merge_error(&naive, &reference).expect("counts");
    assert!(
        e > 100.0 * MERGE_TOLERANCE,
        "the equal-weight merge is only {e} off"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn merge_refuses_overlaps_mismatches_and_files_without_a_record() {
    let Some(_gpu) = common::gpu("merge_refuses_overlaps_mismatches_and_files_without_a_record")
    else {
        return;
    };
    let dir = temp_dir("merge-bad");
    let a = dir.join("a.exr");
    let b = dir.join("b.exr");
    let c = dir.join("c.exr");
    let d = dir.join("d.exr");
    let e = dir.join("e.exr");
    render_range("0..4", &a, &[]);
    render_range("2..6", &b, &[]);
    render_range("4..8", &c, &["--seed", "3"]);
    render_range("8..12", &d, &[]);
    let out = dir.join("out.exr");
    let refused = |parts: &[&PathBuf], needles: &[&str]| {
        let o = merge(parts, &out);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{parts:?}: {err}");
        for n in needles {
            assert!(
                err.contains(n),
                "{parts:?}: the message must say {n}: {err}"
            );
        }
        assert!(!out.exists());
    };
    refused(
        &[&a, &b],
        &["a.exr holds samples 0..4", "b.exr holds 2..6", "overlap"],
    );
    refused(&[&a, &c], &["c.exr", "vkrt.seed is 3", "a.exr it is 2"]);
    refused(&[&a, &a], &["given twice"]);
    // A file with no render record: an EXR written by another program (here the library's plain
    // writer, as the viewer's screenshots are).
    let plain = dir.join("plain.exr");
    let meta = vkrt::output::ImageMeta::default();
    vkrt::output::write_exr(&plain, 24, 24, &vec![0.5; 24 * 24 * 4], &meta).expect("write");
    refused(
        &[&a, &plain],
        &["plain.exr", "not a part of a vkrt render", "missing"],
    );
    // A gap is a warning, and the merge is of the samples there are.
    let o = merge(&[&a, &d], &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("4..8 missing"), "{}", stderr(&o));
    let merged = read(&out);
    assert_eq!(spp(&merged), 8);
    assert_eq!(attr(&merged, "vkrt.sampleRanges"), "0..4,8..12");
    // Parts with and without AOV state cannot be merged.
    let mut args = vec!["render"];
    args.extend(SIZE);
    args.extend(["--seed", "2", "--samples", "12..14", "-o", s(&e)]);
    assert!(vkrt(&args).status.success());
    let _ = std::fs::remove_file(&out);
    refused(&[&a, &e], &["AOV state"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Cornell box as a glTF file with two cameras, the second moved 0.3 m to the right.
fn two_camera_cornell(dir: &Path) -> PathBuf {
    let mut w = gltf_writer::export_scene(&vkrt::scene::builtin::cornell_box());
    let camera = w.root["cameras"][0].clone();
    let c = w.add("cameras", camera);
    w.root["cameras"][c]["name"] = serde_json::json!("right");
    let mut node = w.root["nodes"].as_array().unwrap().last().unwrap().clone();
    node["camera"] = serde_json::json!(c);
    node["matrix"][12] = serde_json::json!(node["matrix"][12].as_f64().unwrap() + 0.3);
    let n = w.node(node);
    w.root["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!(n));
    let path = dir.join("two cameras.gltf");
    w.write_embedded(&path);
    path
}

#[test]
fn camera_all_renders_each_camera_to_its_own_numbered_files() {
    let Some(_gpu) = common::gpu("camera_all_renders_each_camera_to_its_own_numbered_files") else {
        return;
    };
    let dir = temp_dir("cameras");
    let scene = two_camera_cornell(&dir);
    let out = vkrt(&["cameras", s(&scene)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "0\tcornell camera\n1\tright\n"
    );

    let mut args = vec!["render", s(&scene), "--camera", "all", "--spp", "3"];
    args.extend(SIZE);
    let frames = dir.join("frames").join("f.exr");
    args.extend(["-o", s(&frames)]);
    let out = vkrt(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let one = dir.join("one.exr");
    let mut args = vec!["render", s(&scene), "--camera", "1", "--spp", "3"];
    args.extend(SIZE);
    args.extend(["-o", s(&one)]);
    assert!(vkrt(&args).status.success());
    let (f0, f1) = (
        read(&dir.join("frames/f.0000.exr")),
        read(&dir.join("frames/f.0001.exr")),
    );
    assert!(!dir.join("frames/f.0002.exr").exists());
    assert_identical(&f1, &read(&one));
    assert_ne!(
        f0.channels["R"], f1.channels["R"],
        "the cameras see different images"
    );
    assert_ne!(
        attr(&f0, "vkrt.sceneHash"),
        attr(&f1, "vkrt.sceneHash"),
        "the camera is part of the render"
    );

    // A file without cameras has nothing for --camera all.
    let mut args = vec!["render", "--camera", "all"];
    args.extend(SIZE);
    let out = vkrt(&args);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let out = vkrt(&["cameras", "/nonexistent.gltf"]);
    assert_ne!(out.status.code(), Some(0));
    assert!(
        stderr(&out).contains("/nonexistent.gltf"),
        "{}",
        stderr(&out)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A denoised image keeps its running mean as the layer `noisy`, and that is what a resume goes
/// on from: resuming a denoised 4-spp render to 8 equals the 8-spp render in the noisy image and
/// the state, bit for bit (resuming from the denoised RGB would not).
#[cfg(feature = "denoise")]
#[test]
fn a_denoised_render_resumes_from_its_noisy_layer() {
    let Some(_gpu) = common::gpu("a_denoised_render_resumes_from_its_noisy_layer") else {
        return;
    };
    let dir = temp_dir("resume-denoised");
    let (a, b, c) = (dir.join("a.exr"), dir.join("b.exr"), dir.join("c.exr"));
    let run = |extra: &[&str]| {
        let mut args = vec!["render", "--denoise"];
        args.extend(SIZE);
        args.extend(extra);
        let out = vkrt(&args);
        assert!(out.status.success(), "vkrt {args:?}: {}", stderr(&out));
    };
    run(&["--spp", "4", "-o", s(&a)]);
    run(&["--spp", "8", "--resume", s(&a), "-o", s(&b)]);
    run(&["--spp", "8", "-o", s(&c)]);
    let (b, c) = (read(&b), read(&c));
    assert!(b.attributes.contains_key("vkrt.denoiser"));
    for (name, values) in &c.channels {
        if name.starts_with("noisy.") || name.starts_with("state.") {
            let same = values
                .iter()
                .zip(&b.channels[name])
                .all(|(x, y)| x.to_bits() == y.to_bits());
            assert!(same, "channel {name} differs");
        }
    }
    assert_ne!(
        b.channels["R"], b.channels["noisy.R"],
        "RGB is the denoised image"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A device lost mid-render (injected: waiting for frame 8 fails with VK_ERROR_DEVICE_LOST)
/// is exit 1 with a message, and the last checkpoint is saved in the partial format: resuming
/// it gives the render that never failed, bit for bit. The loss is deterministic on any device:
/// a checkpoint interval of 1 ns makes every frame that may take one a checkpoint (one in flight
/// at a time), so the first frame with samples is one, long before frame 8; and batches at
/// most double per frame, so fewer than 64 of the 100 samples can be done by then.
#[test]
fn a_lost_device_saves_the_last_checkpoint_which_resumes_exactly() {
    let Some(_gpu) = common::gpu("a_lost_device_saves_the_last_checkpoint_which_resumes_exactly")
    else {
        return;
    };
    let dir = temp_dir("device-lost");
    let (part, full) = (dir.join("part.exr"), dir.join("full.exr"));
    let base = [
        "render",
        "--width",
        "32",
        "--height",
        "32",
        "--spp",
        "100",
        "--aov",
        "albedo",
        "--checkpoint",
        "1e-9",
    ];
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vkrt"));
    cmd.args(base)
        .args(["-o", s(&part)])
        .env("VKRT_INJECT_DEVICE_LOST", "8");
    if vkrt::gpu::context::validation_layer_available() {
        cmd.env("VKRT_VALIDATION", "1");
    }
    let out = cmd.output().expect("run vkrt");
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("device has been lost"), "{err}");
    let e = read(&part);
    let done = assert_partial(&e, 100);
    assert!(
        err.contains(&format!(
            "saved its last checkpoint, {done} of 100 samples per pixel"
        )),
        "{err}"
    );
    let mut args = base.to_vec();
    args.extend(["--resume", s(&part), "-o", s(&part)]);
    let o = vkrt(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut args = base.to_vec();
    args.extend(["-o", s(&full)]);
    let o = vkrt(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_identical(&read(&part), &read(&full));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Submissions stay near `target_submission` (adaptive batching: a batch doubles only after a
/// frame shorter than half the target, and halves after one longer than twice it), so a driver's
/// watchdog (2 s on Windows, more on Linux) never fires on one. Judged in this run's own units:
/// the largest submission's samples times the run's time per sample (its wall time over its
/// samples, so a loaded machine slows both alike), over the target. The target and the sample
/// count come from a speed measured first: 40 ms, or 256 samples' time on a device so fast that
/// the batch cap (4096 dispatches) would bound submissions below the check; and 64 targets'
/// worth of samples, room for batches to grow to their bound and well past it. Planted: a target
/// of 10 s, at the same sample count, lets batches grow far beyond the bound.
#[test]
fn submissions_stay_within_the_bound_of_their_target() {
    let Some(gpu) = common::gpu("submissions_stay_within_the_bound_of_their_target") else {
        return;
    };
    let scene = vkrt::scene::builtin::cornell_box();
    let scene_gpu =
        std::sync::Arc::new(vkrt::render::SceneGpu::upload(&gpu.ctx, &scene).expect("upload"));
    let tracer = |target: Duration| {
        let settings = vkrt::session::RenderSettings {
            target_submission: target,
            ..common::settings(32, 32, 8, 0)
        };
        let mut t =
            vkrt::session::Progressive::new(&gpu.ctx, scene_gpu.clone(), &scene.camera, settings)
                .expect("path tracer");
        // The first frame builds pipelines' caches; the bound is for the render after it.
        t.render(1, |_| {}).expect("render");
        t
    };
    let mut t = tracer(Duration::from_millis(40));
    let start = Instant::now();
    t.render(8, |_| {}).expect("render");
    let measured = start.elapsed() / 8;
    let target = Duration::from_millis(40).min(measured * 256);
    let samples = ((64.0 * target.as_secs_f64() / measured.as_secs_f64()).ceil() as u32).max(64);
    // (largest submission's samples x this run's time per sample) / target.
    let judge = |target_submission: Duration| {
        let mut t = tracer(target_submission);
        let (mut largest, mut last) = (0, 0);
        let start = Instant::now();
        let stats = t
            .render(samples, |done| {
                largest = largest.max(done - last);
                last = done;
            })
            .expect("render");
        let per_sample = start.elapsed().as_secs_f64() / samples as f64;
        let ratio = largest as f64 * per_sample / target.as_secs_f64();
        println!(
            "target {target_submission:?}: {samples} samples in {} submissions, the largest {largest} \
             samples = {ratio:.2} targets at {:.3} ms a sample (longest {:?})",
            stats.submissions,
            per_sample * 1e3,
            t.longest_submission()
        );
        ratio
    };
    // A batch may grow to 4 times one that took under half the target (it doubles at each
    // completion, and the frame after it is already in flight): 2 targets at a steady speed;
    // 3 times that for the speed varying within the run (tests share the cores). Seen here:
    // about 2.3 bounded, about 26 planted.
    const BOUND: f64 = 6.0;
    let bounded = judge(target);
    assert!(
        bounded <= BOUND,
        "a submission took {bounded:.2} x the target {target:?}"
    );
    let unbounded = judge(Duration::from_secs(10));
    assert!(
        unbounded > BOUND,
        "the planted target did not grow batches: {unbounded:.2} x {target:?}"
    );
}
