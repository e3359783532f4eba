//! The viewer soak (issue 19): `vkrt view --headless` under validation runs a scripted session of
//! cycles. Each cycle orbits, goes through every view, resizes, opens scenes (tests/data's Beacon,
//! the glass scene, the Cornell box), tries a broken and a missing file (both refused, the scene
//! kept), and takes a screenshot. Every cycle ends in the same state (the Cornell box, just
//! reopened, path traced at the first size), so the memory at each cycle's last frame is
//! compared across cycles, and the frame times of each cycle's first segment (the Cornell box
//! path traced while orbiting) are compared too. Cycle 0 warms up and is not judged.
//!
//! - `soak_cycles_hold_memory_and_frame_time` runs 3 cycles in the normal suite, with a looser
//!   frame-time bound (`SUITE_RUN`) than the long run's.
//! - `viewer_soak` is ignored: it runs for `VKRT_SOAK_SECONDS` (1800) of wall time, prints
//!   start, middle and end, and writes every cycle to `VKRT_SOAK_OUT` (a CSV) when set:
//!   `CI=true VKRT_VALIDATION=1 cargo test --test suite -- --ignored --nocapture --exact
//!   viewer_soak::viewer_soak`.
//!
//! `VKRT_SOAK_KEEP=1` keeps the run's directory (the script, the viewer's log, the screenshot).
//! Any validation message fails the viewer's run, so a clean exit is the validation check.

use crate::common;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Frames in one cycle of the session.
const CYCLE: u64 = 240;
/// The phases (frames within a cycle) whose step times are compared: the Cornell box path
/// traced while the camera orbits.
const STEADY: std::ops::Range<u64> = 5..40;
/// The most frames a second the seconds-bound script is made long enough for; the run fails if
/// the viewer was faster and used the script up.
/// The two window sizes. The side panel takes 270 pixels of the width; lavapipe path traces
/// the rest at about 30 ms a frame.
const SMALL: (u32, u32) = (400, 120);
const LARGE: (u32, u32) = (480, 160);
const MAX_FPS: f64 = 200.0;

fn data(rel: &str) -> String {
    format!("{}/tests/data/{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// The session's script, `cycles` cycles long; `small` and `large` are the two window sizes.
fn script(cycles: u64, dir: &Path, small: (u32, u32), large: (u32, u32)) -> String {
    let mut lines: Vec<(u64, String)> = Vec::new();
    let shot = dir.join("soak.png");
    let mut line = |f: u64, action: &str| lines.push((f, action.to_owned()));
    for c in 0..cycles {
        let b = c * CYCLE;
        line(b, "view pt");
        line(b, "set pt.target_spp 64");
        for f in (1..40).step_by(2) {
            line(b + f, "orbit 6 0");
        }
        line(b + 40, "view ao");
        for f in (41..60).step_by(2) {
            line(b + f, "orbit 0 4");
        }
        let views = [
            "normal",
            "depth",
            "velocity",
            "albedo",
            "ao-raw",
            "ao-temporal",
            "ao-spatial",
        ];
        for (i, v) in views.iter().enumerate() {
            line(b + 60 + 4 * i as u64, &format!("view {v}"));
        }
        line(b + 88, "view pt");
        line(b + 90, &format!("resize {} {}", large.0, large.1));
        line(
            b + 95,
            &format!("open {}", data("models/Beacon/Beacon.glb")),
        );
        for f in (96..125).step_by(2) {
            line(b + f, "orbit 4 1");
        }
        line(b + 110, "dolly 2");
        line(b + 120, "dolly -2");
        // Refused at its header (a JPEG claiming 16385 rows), then a file that is not there.
        line(
            b + 130,
            &format!("open {}", data("fuzz/jpeg_height_16385.gltf")),
        );
        line(
            b + 131,
            &format!("open {}", dir.join("missing.gltf").display()),
        );
        line(b + 135, "view ao");
        for f in (136..155).step_by(2) {
            line(b + f, "orbit -5 0");
        }
        line(b + 155, "view pt");
        line(b + 156, &format!("resize {} {}", small.0, small.1));
        line(b + 160, &format!("open {}", data("glass/glass.gltf")));
        for f in (161..185).step_by(2) {
            line(b + f, "orbit 3 0");
        }
        line(b + 190, &format!("screenshot {}", shot.display()));
        line(b + 200, "open cornell");
    }
    // Frame times may not go backwards; the sort is stable, so one frame's events keep their order.
    lines.sort_by_key(|l| l.0);
    lines.iter().fold(String::new(), |mut s, (f, action)| {
        writeln!(s, "{f} {action}").unwrap();
        s
    })
}

/// One frame's line from the viewer: `frame N: rss R MiB, device D MiB, step S ms`.
#[derive(Clone, Copy, Debug)]
struct FrameSample {
    frame: u64,
    rss: f64,
    device: f64,
    step_ms: f64,
}

fn parse_frames(log: &str) -> Vec<FrameSample> {
    log.lines()
        .filter_map(|l| {
            let rest = &l[l.find("] frame ")? + 8..];
            let (n, rest) = rest.split_once(": rss ")?;
            let (rss, rest) = rest.split_once(" MiB, device ")?;
            let (device, rest) = rest.split_once(" MiB, step ")?;
            let step = rest.split_once(" ms")?.0;
            Some(FrameSample {
                frame: n.parse().ok()?,
                rss: rss.parse().ok()?,
                device: device.parse().ok()?,
                step_ms: step.parse().ok()?,
            })
        })
        .collect()
}

/// One complete cycle: memory at its last frame, the median step time of its steady segment,
/// and its wall time (every step, uploads included).
#[derive(Clone, Copy, Debug)]
struct CycleSample {
    cycle: u64,
    rss: f64,
    device: f64,
    steady_ms: f64,
    seconds: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn cycles(frames: &[FrameSample]) -> Vec<CycleSample> {
    let Some(last) = frames.last() else {
        return Vec::new();
    };
    let complete = (last.frame + 1) / CYCLE;
    (0..complete)
        .filter_map(|c| {
            let of = |p: &FrameSample| p.frame / CYCLE == c;
            let in_cycle: Vec<&FrameSample> = frames.iter().filter(|p| of(p)).collect();
            let end = in_cycle.iter().find(|p| p.frame % CYCLE == CYCLE - 1)?;
            let steady: Vec<f64> = in_cycle
                .iter()
                .filter(|p| STEADY.contains(&(p.frame % CYCLE)))
                .map(|p| p.step_ms)
                .collect();
            if steady.is_empty() {
                return None;
            }
            Some(CycleSample {
                cycle: c,
                rss: end.rss,
                device: end.device,
                steady_ms: median(steady),
                seconds: in_cycle.iter().map(|p| p.step_ms).sum::<f64>() / 1e3,
            })
        })
        .collect()
}

/// Start, middle and end: medians over windows of a tenth of the judged cycles (at least one).
fn windows(judged: &[CycleSample]) -> [(String, CycleSample); 3] {
    let n = judged.len();
    let w = (n / 10).max(1);
    let mid = (n / 2).saturating_sub(w / 2).min(n - w);
    let window = |from: usize| {
        let part = &judged[from..from + w];
        let m = |f: fn(&CycleSample) -> f64| median(part.iter().map(f).collect());
        let name = if w == 1 {
            format!("cycle {}", part[0].cycle)
        } else {
            format!("cycles {}-{}", part[0].cycle, part[w - 1].cycle)
        };
        (
            name,
            CycleSample {
                cycle: part[0].cycle,
                rss: m(|c| c.rss),
                device: m(|c| c.device),
                steady_ms: m(|c| c.steady_ms),
                seconds: m(|c| c.seconds),
            },
        )
    };
    [window(0), window(mid), window(n - w)]
}

/// How far a window's steady frame time may rise above the start's before it counts as drift:
/// `factor` times the start's plus 1 ms.
#[derive(Clone, Copy, Debug)]
struct FrameTimeBound {
    factor: f64,
}

/// The half-hour run's bound: over 60 cycles the windows are medians of six, steady enough
/// that a 50% rise is drift.
const LONG_RUN: FrameTimeBound = FrameTimeBound { factor: 1.5 };
/// The suite's three cycles: the windows are single cycles, and on a loaded 2-core machine one
/// cycle's median moved 1.9x from the next (28 to 52 ms). A rise of 3x still catches what a
/// leak of work per frame does over a cycle: a frame that redoes every earlier frame's work.
const SUITE_RUN: FrameTimeBound = FrameTimeBound { factor: 3.0 };

/// What must hold over the judged cycles; each failure is one line.
fn judge(judged: &[CycleSample], frame_time: FrameTimeBound) -> Vec<String> {
    let mut failures = Vec::new();
    let first = judged[0];
    let rss_bound = first.rss + (0.1 * first.rss).max(32.0);
    for c in judged {
        if (c.device - first.device).abs() > 1.0 {
            failures.push(format!(
                "cycle {}: device memory {:.1} MiB, cycle {} had {:.1} MiB",
                c.cycle, c.device, first.cycle, first.device
            ));
        }
        if c.rss > rss_bound {
            failures.push(format!(
                "cycle {}: resident memory {:.1} MiB, over the bound {:.1} MiB (cycle {}: {:.1} \
                 MiB)",
                c.cycle, c.rss, rss_bound, first.cycle, first.rss
            ));
        }
    }
    let [(_, start), (_, middle), (_, end)] = windows(judged);
    for (name, w) in [("middle", middle), ("end", end)] {
        // A frame time may vary with the machine's load, not drift upwards.
        if w.steady_ms > frame_time.factor * start.steady_ms + 1.0 {
            failures.push(format!(
                "the {name}'s steady frames take {:.2} ms, the start's {:.2} ms (bound {:?})",
                w.steady_ms, start.steady_ms, frame_time
            ));
        }
    }
    failures
}

fn table(judged: &[CycleSample]) -> String {
    let mut t = String::from(
        "| window | resident MiB | device MiB | steady step ms (median) | cycle s |\n\
         |---|---:|---:|---:|---:|\n",
    );
    for (name, w) in windows(judged) {
        writeln!(
            t,
            "| {name} | {:.1} | {:.1} | {:.2} | {:.2} |",
            w.rss, w.device, w.steady_ms, w.seconds
        )
        .unwrap();
    }
    t
}

struct Soak {
    frames: Vec<FrameSample>,
    cycles: Vec<CycleSample>,
    script_frames: u64,
    wall_s: f64,
}

/// Runs the session: `cycles` cycles, or as many as `seconds` of wall time hold.
fn soak(name: &str, cycles_asked: Option<u64>, seconds: Option<f64>) -> Soak {
    let dir = common::cli::temp_dir(name);
    let script_cycles = match (cycles_asked, seconds) {
        (Some(n), _) => n,
        (None, Some(s)) => (s * MAX_FPS / CYCLE as f64).ceil() as u64 + 1,
        (None, None) => unreachable!("a soak is bounded by cycles or seconds"),
    };
    let script_path = dir.join("soak.txt");
    std::fs::write(&script_path, script(script_cycles, &dir, SMALL, LARGE))
        .expect("write the script");
    let log_path = dir.join("soak.log");
    let log_file = std::fs::File::create(&log_path).expect("create the log");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vkrt"));
    let (w, h) = (SMALL.0.to_string(), SMALL.1.to_string());
    cmd.args([
        "view",
        "cornell",
        "--headless",
        "--width",
        &w,
        "--height",
        &h,
    ])
    .arg("--script")
    .arg(&script_path)
    .env("RUST_LOG", "vkrt::viewer=debug,vkrt=warn")
    .stderr(log_file);
    if let Some(n) = cycles_asked {
        cmd.args(["--frames", &(n * CYCLE).to_string()]);
    }
    if let Some(s) = seconds {
        cmd.args(["--seconds", &s.to_string()]);
    }
    if vkrt::gpu::context::validation_layer_available() {
        cmd.env("VKRT_VALIDATION", "1");
    }
    let started = std::time::Instant::now();
    let status = cmd.status().expect("run vkrt view");
    let wall_s = started.elapsed().as_secs_f64();
    let log = std::fs::read_to_string(&log_path).expect("read the log");
    let tail: String = log
        .lines()
        .filter(|l| !l.contains("DEBUG"))
        .collect::<Vec<_>>()
        .join("\n");
    assert!(status.success(), "vkrt view failed ({status}):\n{tail}");
    assert!(
        log.matches("cannot open").count() as u64 >= 2 * cycles_asked.unwrap_or(1).min(2),
        "the broken and missing files were not refused:\n{tail}"
    );
    assert!(
        dir.join("soak.png").exists(),
        "no screenshot was taken:\n{tail}"
    );
    let frames = parse_frames(&log);
    let cycles = cycles(&frames);
    if std::env::var_os("VKRT_SOAK_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    Soak {
        frames,
        cycles,
        script_frames: script_cycles * CYCLE,
        wall_s,
    }
}

fn report(soak: &Soak) -> &[CycleSample] {
    let judged = &soak.cycles[1..];
    for c in &soak.cycles {
        println!(
            "cycle {}: rss {:.1} MiB, device {:.1} MiB, steady step {:.2} ms, {:.2} s",
            c.cycle, c.rss, c.device, c.steady_ms, c.seconds
        );
    }
    println!(
        "{} frames, {} complete cycles ({} judged) in {:.0} s\n{}",
        soak.frames.len(),
        soak.cycles.len(),
        judged.len(),
        soak.wall_s,
        table(judged)
    );
    judged
}

/// Three cycles: scene switches, refused files, resizes and views leave the device memory
/// exactly where it was, and host memory and frame times within their bounds.
#[test]
fn soak_cycles_hold_memory_and_frame_time() {
    let Some(_gpu) = common::gpu("soak_cycles_hold_memory_and_frame_time") else {
        return;
    };
    let soak = soak("cycles", Some(3), None);
    assert_eq!(soak.frames.len() as u64, 3 * CYCLE, "frames logged");
    assert_eq!(soak.cycles.len(), 3, "complete cycles: {:?}", soak.cycles);
    let judged = report(&soak);
    let failures = judge(judged, SUITE_RUN);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The half-hour soak: `VKRT_SOAK_SECONDS` (default 1800) of wall time.
#[test]
#[ignore = "long: VKRT_SOAK_SECONDS of wall time (default 1800)"]
fn viewer_soak() {
    let Some(_gpu) = common::gpu("viewer_soak") else {
        return;
    };
    let seconds: f64 = std::env::var("VKRT_SOAK_SECONDS")
        .ok()
        .map(|s| s.parse().expect("VKRT_SOAK_SECONDS is a number of seconds"))
        .unwrap_or(1800.0);
    let soak = soak("long", None, Some(seconds));
    let last = soak.frames.last().map_or(0, |f| f.frame);
    assert!(
        last + 1 < soak.script_frames,
        "the viewer used up the script ({} frames) before {seconds} s: raise MAX_FPS",
        soak.script_frames
    );
    assert!(soak.cycles.len() >= 3, "only {} cycles", soak.cycles.len());
    let judged = report(&soak);
    if let Some(out) = std::env::var_os("VKRT_SOAK_OUT").map(PathBuf::from) {
        let mut csv = String::from("cycle,rss_mib,device_mib,steady_step_ms,cycle_s\n");
        for c in &soak.cycles {
            writeln!(
                csv,
                "{},{:.1},{:.1},{:.3},{:.3}",
                c.cycle, c.rss, c.device, c.steady_ms, c.seconds
            )
            .unwrap();
        }
        std::fs::write(&out, csv).expect("write VKRT_SOAK_OUT");
    }
    let failures = judge(judged, LONG_RUN);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[cfg(test)]
mod judging {
    use super::*;

    fn sample(cycle: u64, rss: f64, device: f64, steady_ms: f64) -> CycleSample {
        CycleSample {
            cycle,
            rss,
            device,
            steady_ms,
            seconds: 10.0,
        }
    }

    #[test]
    fn steady_cycles_pass_and_each_kind_of_drift_fails() {
        let steady: Vec<CycleSample> = (1..=20).map(|c| sample(c, 400.0, 60.0, 5.0)).collect();
        assert!(judge(&steady, LONG_RUN).is_empty());
        let mut device = steady.clone();
        device[15].device += 2.0;
        assert_eq!(
            judge(&device, LONG_RUN).len(),
            1,
            "{:?}",
            judge(&device, LONG_RUN)
        );
        let rss: Vec<CycleSample> = (1..=20)
            .map(|c| sample(c, 400.0 + 3.0 * c as f64, 60.0, 5.0))
            .collect();
        assert!(!judge(&rss, LONG_RUN).is_empty());
        // The long run's bound sees a drift from 5.5 to 15 ms; the suite's looser one does not.
        let slow: Vec<CycleSample> = (1..=20)
            .map(|c| sample(c, 400.0, 60.0, 5.0 + 0.5 * c as f64))
            .collect();
        assert!(!judge(&slow, LONG_RUN).is_empty());
        assert!(judge(&slow, SUITE_RUN).is_empty());
        // The suite's three cycles (two judged): load noise of 1.9x passes, a 3.5x rise fails.
        let noisy = [sample(1, 400.0, 6.0, 28.0), sample(2, 400.0, 6.0, 52.0)];
        assert!(judge(&noisy, SUITE_RUN).is_empty());
        let drift = [sample(1, 400.0, 6.0, 28.0), sample(2, 400.0, 6.0, 100.0)];
        assert!(!judge(&drift, SUITE_RUN).is_empty());
    }

    #[test]
    fn frames_fall_into_complete_cycles() {
        let log: String = (0..2 * CYCLE + 7)
            .map(|f| {
                format!(
                    "[t DEBUG vkrt::viewer::driver] frame {f}: rss {}.0 MiB, device 3.5 MiB, step \
                     2.00 ms\n",
                    100 + f / CYCLE
                )
            })
            .collect();
        let frames = parse_frames(&log);
        assert_eq!(frames.len() as u64, 2 * CYCLE + 7);
        let c = cycles(&frames);
        assert_eq!(c.len(), 2);
        assert_eq!((c[1].rss, c[1].device, c[1].steady_ms), (101.0, 3.5, 2.0));
    }
}
