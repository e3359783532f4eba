//! `vkrt view` in a real X11 window under Xvfb, on lavapipe with validation: the panels are
//! drawn and the scene is visible; xdotool clicks a checkbox and drags a slider and the viewer
//! logs the new values (and the next screenshot shows the checkbox changed); the window goes
//! through several sizes, 1x1 among them, and the viewer keeps rendering; Ctrl+Q ends it with
//! exit 0 (which needs a silent validation layer). Needs Xvfb, xdotool and ImageMagick's
//! `import` (scripts/setup.sh installs them); without them the test is skipped, except under
//! VKRT_REQUIRE_GPU=1 or CI=true, where it fails. Nothing here can hang: Xvfb picks a free display
//! itself and must answer within a deadline, and every X tool call (xdotool's `--sync` waits
//! among them) is killed at its own deadline.

use crate::common;
use common::strict;

use std::io::{BufRead, BufReader, Read};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

/// How long Xvfb may take to come up, and any one X tool call (a `--sync` wait for a window or
/// the pointer included) may run: each is well under a second here, so this only bounds a hang.
const X_DEADLINE: Duration = Duration::from_secs(30);

struct Killed(Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Runs `cmd` to completion, or kills it at `deadline` and fails naming `what`.
fn output_within(cmd: &mut Command, what: &str, deadline: Duration) -> Output {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    // Drained on threads so a chatty tool cannot block on a full pipe while we wait.
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let stdout = drain(Box::new(child.stdout.take().unwrap()));
    let stderr = drain(Box::new(child.stderr.take().unwrap()));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap_or_else(|e| panic!("{what}: {e}")) {
            break status;
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            let err = stderr.join().unwrap_or_default();
            panic!(
                "{what}: timed out after {deadline:?} (killed); stderr: {}",
                String::from_utf8_lossy(&err)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: stdout.join().unwrap_or_default(),
        stderr: stderr.join().unwrap_or_default(),
    }
}

fn x(display: &str, tool: &str, args: &[&str]) -> String {
    let what = format!("{tool} {args:?}");
    let out = output_within(
        Command::new(tool).args(args).env("DISPLAY", display),
        &what,
        X_DEADLINE,
    );
    assert!(
        out.status.success(),
        "{what}: {}; stderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `child`'s exit status, or "still running" when it has none within `wait`.
fn exit_status_within(child: &mut Child, wait: Duration) -> String {
    let start = Instant::now();
    while start.elapsed() < wait {
        if let Ok(Some(status)) = child.try_wait() {
            return status.to_string();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    "nothing yet (still running)".into()
}

/// A running Xvfb on a display it chose, known to accept connections.
struct Xvfb {
    display: String,
    server: Killed,
}

impl Drop for Xvfb {
    /// SIGTERM first, so the server removes its lock file and socket (a SIGKILL leaves them);
    /// `Killed` still kills it if it lingers.
    fn drop(&mut self) {
        // The signal goes to the child itself: no `kill` program (procps) is needed.
        if let Ok(pid) = libc::pid_t::try_from(self.server.0.id()) {
            // SAFETY: kill(2) takes plain integers; the pid is our own unreaped child.
            if unsafe { libc::kill(pid, libc::SIGTERM) } == 0 {
                let _ = exit_status_within(&mut self.server.0, Duration::from_secs(3));
            }
        }
    }
}

/// Starts Xvfb with `-displayfd`, so the server itself takes the first display with no lock
/// file or socket (no clash with another test run or a desktop) and reports it when it is ready
/// to connect. Then proves it: the process is alive, its socket accepts a connection, and
/// `xdpyinfo` completes an X handshake (without xdpyinfo, a `strict` skip of the handshake: a
/// failure where nothing may be skipped). Any failure shows the server's stderr.
fn start_xvfb(dir: &Path) -> Xvfb {
    let log = dir.join("xvfb.stderr");
    let stderr = std::fs::File::create(&log).expect("Xvfb's log file");
    let mut child = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1024x768x24",
            "-nolisten",
            "tcp",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(stderr)
        .spawn()
        .expect("start Xvfb");
    let stdout = child.stdout.take().unwrap();
    let mut server = Killed(child);
    let fail = |why: String| -> ! {
        panic!(
            "Xvfb did not start: {why}; its stderr:\n{}",
            std::fs::read_to_string(&log).unwrap_or_default()
        )
    };
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = send.send(line);
    });
    let line = receive
        .recv_timeout(X_DEADLINE)
        .unwrap_or_else(|_| fail(format!("no display number within {X_DEADLINE:?}")));
    if line.is_empty() {
        // Its stdout closed without a number: it is exiting, so its status says why.
        let status = exit_status_within(&mut server.0, Duration::from_secs(5));
        fail(format!("it closed its display fd and exited with {status}"));
    }
    let n: u32 = line
        .trim()
        .parse()
        .unwrap_or_else(|_| fail(format!("it reported the display {line:?}")));
    if let Some(status) = server.0.try_wait().expect("Xvfb's status") {
        fail(format!("it exited with {status}"));
    }
    let socket = format!("/tmp/.X11-unix/X{n}");
    if let Err(e) = UnixStream::connect(&socket) {
        fail(format!("{socket} refuses connections: {e}"));
    }
    let display = format!(":{n}");
    if !strict::have("xdpyinfo") {
        strict::skip_or_fail(
            "window_under_xvfb_clicks_drags_and_resizes",
            "no xdpyinfo (x11-utils) to check the X handshake",
        );
    } else {
        let out = output_within(
            Command::new("xdpyinfo").env("DISPLAY", &display),
            "xdpyinfo",
            X_DEADLINE,
        );
        if !out.status.success() {
            fail(format!(
                "xdpyinfo on {display}: {}: {}",
                out.status,
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    Xvfb { display, server }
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
    if let Some(missing) = tools.iter().find(|t| !strict::have(t)) {
        strict::skip_or_fail(
            "window_under_xvfb_clicks_drags_and_resizes",
            &format!("no {missing}"),
        );
        return;
    }
    let dir: PathBuf = std::env::temp_dir().join(format!("vkrt-view-xvfb-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let xvfb = start_xvfb(&dir);
    let display = xvfb.display.clone();
    println!("Xvfb on {display}");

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
    // The checkbox's new state is on screen once frames after the click's have been presented:
    // a few more than the frames in flight.
    let clicked_at = {
        let l = log.lock().unwrap();
        l[..l.find("setting ao.half_res = true").unwrap()]
            .matches("] frame ")
            .count()
    };
    wait_for(&log, "frames after the click", long, |l| {
        l.matches("] frame ").count() > clicked_at + 4
    });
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
