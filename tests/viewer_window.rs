//! `vkrt view` in a real X11 window under Xvfb, on lavapipe with validation: the panels are
//! drawn and the scene is visible; xdotool clicks a checkbox and drags a slider and the viewer
//! logs the new values (and the next screenshot shows the checkbox changed); the window goes
//! through several sizes, 1x1 among them, and the viewer keeps rendering; Ctrl+Q ends it with
//! exit 0 (which needs a silent validation layer). Needs Xvfb, xdotool and ImageMagick's
//! `import` (scripts/setup.sh installs them); without them the test is skipped, except in CI.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

fn have(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

struct Killed(Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn x(display: &str, tool: &str, args: &[&str]) -> String {
    let out = Command::new(tool)
        .args(args)
        .env("DISPLAY", display)
        .output()
        .unwrap_or_else(|e| panic!("{tool}: {e}"));
    assert!(
        out.status.success(),
        "{tool} {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn wait_for(log: &Mutex<String>, what: &str, timeout: Duration, test: impl Fn(&str) -> bool) {
    let start = Instant::now();
    while start.elapsed() < timeout {
        if test(&log.lock().unwrap()) {
            return;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    panic!(
        "timed out waiting for {what}; log:\n{}",
        log.lock().unwrap()
    );
}

/// The rectangle the viewer logged for a widget: `ui: NAME at X,Y size WxH`.
fn widget(log: &str, name: &str) -> [i32; 4] {
    let key = format!("ui: {name} at ");
    let line = log
        .lines()
        .rev()
        .find(|l| l.contains(&key))
        .unwrap_or_else(|| panic!("no layout line for {name}"));
    let rest = &line[line.find(&key).unwrap() + key.len()..];
    let (pos, size) = rest.split_once(" size ").unwrap();
    let (x, y) = pos.split_once(',').unwrap();
    let (w, h) = size.trim().split_once('x').unwrap();
    [x, y, w, h].map(|v| v.trim().parse::<f32>().unwrap() as i32)
}

fn region_differs(a: &Path, b: &Path, r: [i32; 4]) -> usize {
    let (a, b) = (
        image::open(a).unwrap().to_rgb8(),
        image::open(b).unwrap().to_rgb8(),
    );
    let mut differ = 0;
    for y in r[1]..r[1] + r[3] {
        for x in r[0]..r[0] + r[3].min(r[2]) {
            if a.get_pixel(x as u32, y as u32) != b.get_pixel(x as u32, y as u32) {
                differ += 1;
            }
        }
    }
    differ
}

#[test]
fn window_under_xvfb_clicks_drags_and_resizes() {
    let Some(_gpu) = common::gpu("window_under_xvfb_clicks_drags_and_resizes") else {
        return;
    };
    let tools = ["Xvfb", "xdotool", "import"];
    if let Some(missing) = tools.iter().find(|t| !have(t)) {
        assert!(
            !vkrt::gpu::context::env_flag("CI"),
            "CI needs {missing} (scripts/setup.sh installs it)"
        );
        println!("SKIP window_under_xvfb_clicks_drags_and_resizes: no {missing}");
        return;
    }
    let n = 90 + std::process::id() % 100;
    let display = format!(":{n}");
    let dir: PathBuf = std::env::temp_dir().join(format!("vkrt-view-xvfb-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let _xvfb = Killed(
        Command::new("Xvfb")
            .args([
                display.as_str(),
                "-screen",
                "0",
                "1024x768x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start Xvfb"),
    );
    let socket = format!("/tmp/.X11-unix/X{n}");
    let start = Instant::now();
    while !Path::new(&socket).exists() && start.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(100));
    }

    // Two samples, then the path tracer rests: frames cost little more than the UI.
    let script = dir.join("script.txt");
    std::fs::write(&script, "0 set pt.target_spp 2\n").unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vkrt"));
    cmd.args([
        "view", "cornell", "--width", "800", "--height", "480", "--script",
    ])
    .arg(&script)
    .env("DISPLAY", &display)
    .env("WINIT_X11_SCALE_FACTOR", "1")
    .env_remove("WAYLAND_DISPLAY")
    .env("RUST_LOG", "vkrt=info,vkrt::viewer::app=debug")
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    if vkrt::gpu::context::validation_layer_available() {
        cmd.env("VKRT_VALIDATION", "1");
    }
    let mut viewer = Killed(cmd.spawn().expect("start vkrt view"));
    let log = Arc::new(Mutex::new(String::new()));
    let stderr = viewer.0.stderr.take().unwrap();
    let sink = log.clone();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let mut l = sink.lock().unwrap();
            l.push_str(&line);
            l.push('\n');
        }
    });
    let long = Duration::from_secs(180);
    wait_for(&log, "the panels' layout", long, |l| {
        l.contains("ui: ao.half_res at")
    });
    wait_for(&log, "two path-traced samples", long, |l| {
        l.contains(", 2 spp,")
    });
    let window = x(
        &display,
        "xdotool",
        &["search", "--sync", "--name", "vkrt - cornell"],
    );
    let window = window
        .lines()
        .next()
        .expect("the viewer's window")
        .to_string();

    // The picture: the scene and the panels.
    let before = dir.join("before.png");
    x(
        &display,
        "import",
        &["-window", "root", before.to_str().unwrap()],
    );
    let img = image::open(&before).unwrap().to_rgb8();
    let red = (300..800)
        .flat_map(|x| (0..480).map(move |y| (x, y)))
        .filter(|&(x, y)| {
            let p = img.get_pixel(x, y).0.map(i32::from);
            p[0] > p[1] + 30 && p[0] > p[2] + 30
        })
        .count();
    assert!(
        red > 200,
        "the Cornell box's red wall is not on screen ({red} pixels)"
    );
    // The panels: light text on the dark panel left of the picture.
    let (mut text, mut panel) = (0, 0);
    for y in 0..480 {
        for x in 0..260 {
            let p = img.get_pixel(x, y).0.map(i32::from);
            let l = p[0] + p[1] + p[2];
            text += (l > 450) as u32;
            panel += (l < 150) as u32;
        }
    }
    assert!(
        text > 300 && panel > 20000,
        "panels: {text} text, {panel} panel pixels"
    );

    // Click the checkbox.
    let snapshot = log.lock().unwrap().clone();
    let cb = widget(&snapshot, "ao.half_res");
    let (cx, cy) = (cb[0] + cb[3] / 2, cb[1] + cb[3] / 2);
    x(
        &display,
        "xdotool",
        &["mousemove", "--sync", &cx.to_string(), &cy.to_string()],
    );
    x(&display, "xdotool", &["click", "1"]);
    wait_for(&log, "the checkbox's new state", long, |l| {
        l.contains("setting ao.half_res = true")
    });

    // Drag the max-depth slider from its left end to the right.
    let sl = widget(&snapshot, "pt.max_depth");
    let sy = (sl[1] + sl[3] / 2).to_string();
    x(
        &display,
        "xdotool",
        &["mousemove", "--sync", &(sl[0] + 4).to_string(), &sy],
    );
    x(&display, "xdotool", &["mousedown", "1"]);
    for step in 1..=8 {
        let px = (sl[0] + 4 + step * 10).to_string();
        x(&display, "xdotool", &["mousemove", "--sync", &px, &sy]);
        std::thread::sleep(Duration::from_millis(50));
    }
    x(&display, "xdotool", &["mouseup", "1"]);
    wait_for(&log, "the slider's new value", long, |l| {
        l.contains("setting pt.max_depth = ")
    });
    std::thread::sleep(Duration::from_millis(500));
    let after = dir.join("after.png");
    x(
        &display,
        "import",
        &["-window", "root", after.to_str().unwrap()],
    );
    let changed = region_differs(&before, &after, cb);
    assert!(
        changed > 10,
        "the checkbox looks the same ({changed} pixels differ)"
    );

    // Sizes, a 1x1 one among them; frames go on after the last.
    for (w, h) in [(400, 300), (1, 1), (640, 360), (900, 600)] {
        x(
            &display,
            "xdotool",
            &["windowsize", &window, &w.to_string(), &h.to_string()],
        );
        let want = format!("window resized to {w}x{h}");
        wait_for(&log, &want, long, |l| l.contains(&want));
        std::thread::sleep(Duration::from_millis(300));
    }
    let frames_now = log.lock().unwrap().matches("] frame ").count();
    wait_for(&log, "frames after the resizes", long, |l| {
        l.matches("] frame ").count() > frames_now + 3
    });

    // Ctrl+Q: the viewer checks validation and exits.
    x(&display, "xdotool", &["windowfocus", "--sync", &window]);
    x(&display, "xdotool", &["key", "--window", &window, "ctrl+q"]);
    let start = Instant::now();
    let status = loop {
        if let Some(s) = viewer.0.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the viewer did not quit; log:\n{}",
            log.lock().unwrap()
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    std::thread::sleep(Duration::from_millis(200));
    let log = log.lock().unwrap().clone();
    assert!(status.success(), "vkrt view exited with {status}:\n{log}");
    assert!(!log.contains("ERROR"), "errors in the log:\n{log}");
    let _ = std::fs::remove_dir_all(&dir);
}
