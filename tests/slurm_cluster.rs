//! `scripts/slurm/vkrt-slurm` on a real, one-node Slurm cluster: `scripts/slurm/local-cluster.sh`
//! brings up munged, slurmctld and slurmd under a temporary directory (torn down by a guard, also
//! when a test panics), vkrt-slurm submits the job arrays with sbatch, and the images the jobs
//! write are compared with the same renders made here without Slurm:
//!
//! - four sample ranges and their merge equal one render of all the samples (state.N exactly,
//!   RGB within float rounding), and the same comparison rejects a merge of three of the parts
//!   and a render with another seed (the negative controls: a broken merge cannot pass);
//! - frames mode renders each camera of a glTF file, each frame equal to `--camera i` here;
//! - a task warned of its time limit (SIGUSR1, what `--signal=B:USR1@LEAD` sends) and a task
//!   requeued from outside (what preemption does) both save their parts, come back and resume
//!   them (`--resume`), and the merge still equals the render that was never interrupted.
//!
//! They need root and Debian's slurmctld, slurmd, slurm-client and munge (scripts/setup.sh); without
//! them they are skipped with the reason, except under CI or VKRT_REQUIRE_GPU=1, where that fails.
//! The jobs run with VKRT_VALIDATION=1 when the validation layer is installed (any message fails
//! vkrt, so the job). `vkrt_slurm_*` tests check the scripts without a cluster.

use crate::common;
use crate::gltf_writer;

use common::cli::{stderr, temp_dir, vkrt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};
use vkrt::gpu::context::validation_layer_available;

/// How long a test waits for its jobs: they take seconds here, so this is only a hang guard.
const JOB_TIMEOUT: Duration = Duration::from_secs(300);

/// Largest relative difference of R, G, B allowed between a merge and the one render of the
/// same samples: the merge weights each part's mean by its count in float32, a different
/// order of rounding than one running mean, a few ulp per part (1e-5 is about 80 ulp). A single
/// sample more or less, or another seed, changes pixels by percents (the negative controls).
const RGB_TOLERANCE: f32 = 1e-5;

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scripts/slurm")
        .join(name)
}

const VKRT: &str = env!("CARGO_BIN_EXE_vkrt");

fn text(o: &Output) -> String {
    format!(
        "status {}\n--- stdout\n{}--- stderr\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn on_path(program: &str) -> bool {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain([PathBuf::from("/usr/sbin"), PathBuf::from("/sbin")])
        .any(|d| d.join(program).is_file())
}

/// What this machine lacks to run a Slurm cluster, if anything.
fn missing_for_slurm() -> Vec<String> {
    let mut missing = Vec::new();
    let uid = Command::new("id").arg("-u").output();
    match uid {
        Ok(o) if String::from_utf8_lossy(&o.stdout).trim() == "0" => {}
        _ => missing.push("not running as root (the one-node cluster runs slurmd as root)".into()),
    }
    for p in [
        "munged",
        "slurmctld",
        "slurmd",
        "sbatch",
        "squeue",
        "sinfo",
        "scontrol",
        "scancel",
    ] {
        if !on_path(p) {
            missing.push(format!("{p} not installed"));
        }
    }
    missing
}

/// Whether the test can run: Slurm installed and run as root, and a ray-tracing device. A
/// missing piece is a printed skip, or a failure under CI / VKRT_REQUIRE_GPU=1.
fn can_run(test: &str) -> bool {
    let missing = missing_for_slurm();
    if !missing.is_empty() {
        let why = missing.join("; ");
        common::strict::skip_or_fail(
            test,
            &format!(
                "{why} (run as root after `bash scripts/setup.sh`, which installs slurmctld slurmd \
                 slurm-client munge)"
            ),
        );
        return false;
    }
    // The jobs render on this machine's device: skip or fail by the rule of every GPU test.
    common::gpu(test).is_some()
}

/// A one-node cluster under `dir`; dropping it runs `local-cluster.sh down` (also on panic).
struct Cluster {
    dir: PathBuf,
}

impl Cluster {
    fn up(dir: PathBuf) -> Cluster {
        // The guard exists before `up` runs: whatever `up` leaves behind, `down` removes.
        let cluster = Cluster { dir };
        let t = Instant::now();
        let out = Command::new("bash")
            .arg(script("local-cluster.sh"))
            .arg("up")
            .arg(&cluster.dir)
            .output()
            .expect("run local-cluster.sh");
        assert!(
            out.status.success(),
            "local-cluster.sh up failed:\n{}",
            text(&out)
        );
        println!(
            "cluster up in {:.1} s: {}",
            t.elapsed().as_secs_f64(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
        cluster
    }

    /// `program` talking to this cluster, with none of the caller's own Slurm variables (a test
    /// run inside a Slurm job would otherwise hand sbatch its job's settings).
    fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut cmd = Command::new(program);
        for (k, _) in std::env::vars_os() {
            let k = k.to_string_lossy();
            if [
                "SLURM_", "SBATCH_", "SALLOC_", "SRUN_", "SQUEUE_", "SINFO_", "SCANCEL_",
            ]
            .iter()
            .any(|p| k.starts_with(p))
            {
                cmd.env_remove(&*k);
            }
        }
        cmd.env("SLURM_CONF", self.dir.join("etc/slurm.conf"));
        if validation_layer_available() {
            cmd.env("VKRT_VALIDATION", "1");
        }
        cmd
    }

    fn run(&self, program: &str, args: &[&str]) -> Output {
        self.command(program)
            .args(args)
            .output()
            .unwrap_or_else(|e| panic!("run {program}: {e}"))
    }

    /// vkrt-slurm with `args`; returns its `key=value` lines.
    fn submit(&self, args: &[&str]) -> Vec<(String, String)> {
        let out = self
            .command("bash")
            .arg(script("vkrt-slurm"))
            .args(args)
            .output()
            .expect("run vkrt-slurm");
        assert!(out.status.success(), "vkrt-slurm failed:\n{}", text(&out));
        print!("{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| l.split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    /// The jobs' (array tasks') id, state and reason, from squeue (which keeps finished jobs for
    /// MinJobAge, 300 s).
    fn jobs(&self, ids: &[&str]) -> Vec<JobRow> {
        let out = self.run(
            "squeue",
            &["-h", "-t", "all", "-j", &ids.join(","), "-o", "%i|%T|%r"],
        );
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| {
                let mut f = l.split('|');
                Some(JobRow {
                    id: f.next()?.trim().to_string(),
                    state: f.next()?.trim().to_string(),
                    reason: f.next()?.trim().to_string(),
                })
            })
            .collect()
    }

    /// Polls until `done` says the jobs finished well, a job failed, or JOB_TIMEOUT; `each` sees
    /// every poll (to act on a state). Err carries everything needed to see why.
    fn wait(
        &self,
        ids: &[&str],
        out: &Path,
        done: impl Fn(&[JobRow]) -> bool,
        mut each: impl FnMut(&[JobRow]),
    ) -> Result<Duration, String> {
        let t = Instant::now();
        loop {
            let rows = self.jobs(ids);
            each(&rows);
            let bad = rows.iter().find(|r| {
                [
                    "FAILED",
                    "CANCELLED",
                    "TIMEOUT",
                    "NODE_FAIL",
                    "OUT_OF_MEMORY",
                    "BOOT_FAIL",
                    "DEADLINE",
                ]
                .contains(&r.state.as_str())
                    || r.reason == "DependencyNeverSatisfied"
            });
            if let Some(r) = bad {
                return Err(format!(
                    "job {} is {} ({})\n{}",
                    r.id,
                    r.state,
                    r.reason,
                    self.report(ids, out)
                ));
            }
            if done(&rows) {
                return Ok(t.elapsed());
            }
            if t.elapsed() > JOB_TIMEOUT {
                return Err(format!(
                    "jobs not done after {} s: {rows:?}\n{}",
                    JOB_TIMEOUT.as_secs(),
                    self.report(ids, out)
                ));
            }
            std::thread::sleep(Duration::from_millis(250));
        }
    }

    /// squeue, the jobs' records, their logs and the daemons' logs.
    fn report(&self, ids: &[&str], out: &Path) -> String {
        let mut r = String::new();
        r += &text(&self.run("squeue", &["-t", "all"]));
        for id in ids {
            r += &text(&self.run("scontrol", &["show", "job", id]));
        }
        let mut logs: Vec<PathBuf> = std::fs::read_dir(out.join("logs"))
            .map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).collect())
            .unwrap_or_default();
        logs.sort();
        for f in logs {
            r += &format!(
                "===== {}\n{}\n",
                f.display(),
                std::fs::read_to_string(&f).unwrap_or_default()
            );
        }
        for f in ["slurmctld.log", "slurmd.log", "munged.log"] {
            let body = std::fs::read_to_string(self.dir.join("log").join(f)).unwrap_or_default();
            let lines: Vec<&str> = body.lines().collect();
            let tail = &lines[lines.len().saturating_sub(60)..];
            r += &format!("===== {f} (last 60 lines)\n{}\n", tail.join("\n"));
        }
        r
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        match Command::new("bash")
            .arg(script("local-cluster.sh"))
            .arg("down")
            .arg(&self.dir)
            .output()
        {
            Ok(o) if o.status.success() => {}
            Ok(o) => eprintln!("local-cluster.sh down failed:\n{}", text(&o)),
            Err(e) => eprintln!("cannot run local-cluster.sh down: {e}"),
        }
    }
}

#[derive(Debug)]
struct JobRow {
    id: String,
    state: String,
    reason: String,
}

fn value<'a>(kv: &'a [(String, String)], key: &str) -> &'a str {
    kv.iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
        .unwrap_or_else(|| panic!("vkrt-slurm printed no {key}=: {kv:?}"))
}

/// Renders here (validation on when installed) and asserts it worked.
fn render_here(args: &[&str]) {
    let out = vkrt(args);
    assert!(
        out.status.success(),
        "vkrt {args:?} failed:\n{}",
        stderr(&out)
    );
}

/// Ok when `got` holds the same samples as `want`: same size, `state.N` equal in every pixel,
/// and R, G, B within RGB_TOLERANCE (relative, absolute below 1); Err says where it differs.
fn same_samples(got: &Path, want: &Path) -> Result<String, String> {
    let read =
        |p: &Path| vkrt::output::read_exr_channels(p).map_err(|e| format!("{}: {e}", p.display()));
    let (a, b) = (read(got)?, read(want)?);
    if (a.width, a.height) != (b.width, b.height) {
        return Err(format!(
            "size {}x{} against {}x{}",
            a.width, a.height, b.width, b.height
        ));
    }
    let channel = |img: &vkrt::output::ExrChannels, name: &str, path: &Path| {
        img.channels
            .get(name)
            .cloned()
            .ok_or_else(|| format!("{} has no channel {name}", path.display()))
    };
    let (na, nb) = (channel(&a, "state.N", got)?, channel(&b, "state.N", want)?);
    let differ = na.iter().zip(&nb).filter(|(x, y)| x != y).count();
    if differ > 0 {
        let i = na.iter().zip(&nb).position(|(x, y)| x != y).unwrap();
        return Err(format!(
            "state.N differs in {differ} of {} pixels (first: pixel {i}, {} against {})",
            na.len(),
            na[i],
            nb[i]
        ));
    }
    let mut worst = 0.0f32;
    for c in ["R", "G", "B"] {
        let (ca, cb) = (channel(&a, c, got)?, channel(&b, c, want)?);
        for (i, (x, y)) in ca.iter().zip(&cb).enumerate() {
            let d = (x - y).abs();
            // NaN fails too.
            if d.is_nan() || d > RGB_TOLERANCE * y.abs().max(1.0) {
                return Err(format!(
                    "{c} differs at pixel {i}: {x} against {y} (|diff| {d:.3e} > {:.1e} x max(1, |b|))",
                    RGB_TOLERANCE
                ));
            }
            worst = worst.max(d / y.abs().max(1.0));
        }
    }
    Ok(format!(
        "{}x{}: state.N equal in every pixel (N = {}..{}), RGB worst relative difference {worst:.2e}",
        a.width,
        a.height,
        na.iter().cloned().fold(f32::INFINITY, f32::min),
        na.iter().cloned().fold(0.0, f32::max)
    ))
}

fn attribute(path: &Path, key: &str) -> String {
    let img = vkrt::output::read_exr_channels(path).expect("read exr");
    img.attributes
        .get(key)
        .cloned()
        .unwrap_or_else(|| panic!("{} has no {key}", path.display()))
}

/// The reference is a real picture: the comparisons are not of black images.
fn assert_lit(path: &Path) {
    let img = vkrt::output::read_exr_channels(path).expect("read exr");
    let r = &img.channels["R"];
    let mean = r.iter().map(|v| f64::from(*v)).sum::<f64>() / r.len() as f64;
    assert!(
        mean > 0.01,
        "{} is nearly black (mean R {mean})",
        path.display()
    );
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

const SIZE: [&str; 6] = ["--width", "48", "--height", "48", "--seed", "3"];

#[test]
fn an_array_of_four_sample_ranges_merges_to_the_one_render() {
    let test = "an_array_of_four_sample_ranges_merges_to_the_one_render";
    if !can_run(test) {
        return;
    }
    let t0 = Instant::now();
    let tmp = temp_dir("array");
    let cluster = Cluster::up(tmp.join("cluster"));
    // A space in the output directory: everything the scripts write must be quoted.
    let out = tmp.join("out dir");
    let mut args = vec![
        "--tasks",
        "4",
        "--spp",
        "32",
        "--out",
        s(&out),
        "--vkrt",
        VKRT,
        "--",
        "cornell",
    ];
    args.extend(SIZE);
    let ids = cluster.submit(&args);
    let (render, merge) = (value(&ids, "render_job"), value(&ids, "merge_job"));
    let took = cluster
        .wait(
            &[render, merge],
            &out,
            |rows| rows.iter().any(|r| r.id == merge && r.state == "COMPLETED"),
            |_| {},
        )
        .unwrap_or_else(|e| panic!("{e}"));
    println!(
        "4 render tasks and the merge done in {:.1} s",
        took.as_secs_f64()
    );
    let report = || cluster.report(&[render, merge], &out);

    for (k, (a, b)) in [(0, 8), (8, 16), (16, 24), (24, 32)].iter().enumerate() {
        let part = out.join(format!("parts/part-{k:03}.exr"));
        assert!(part.is_file(), "no {}\n{}", part.display(), report());
        assert_eq!(attribute(&part, "vkrt.sampleStart"), a.to_string());
        assert_eq!(attribute(&part, "vkrt.sampleEnd"), b.to_string());
        assert_eq!(attribute(&part, "vkrt.spp"), (b - a).to_string());
    }
    let merged = out.join("render.exr");
    assert!(
        std::fs::metadata(out.join("render.png")).is_ok_and(|m| m.len() > 0),
        "no render.png\n{}",
        report()
    );
    assert_eq!(attribute(&merged, "vkrt.spp"), "32");

    let reference = tmp.join("reference.exr");
    let mut r = vec![
        "render",
        "cornell",
        "--samples",
        "0..32",
        "-o",
        s(&reference),
    ];
    r.extend(SIZE);
    render_here(&r);
    assert_lit(&reference);
    match same_samples(&merged, &reference) {
        Ok(m) => println!("merge of the 4 Slurm tasks against one render of 0..32: {m}"),
        Err(e) => panic!(
            "the merge differs from one render of 0..32: {e}\n{}",
            report()
        ),
    }

    // Negative controls, at the same size and samples: a merge that lost a part (0..8 and
    // 16..32: 24 samples, which vkrt merge accepts with a warning about the gap) and a render
    // with another seed (the same counts, other pixels) must both be told apart.
    let three = tmp.join("three.exr");
    let parts: Vec<PathBuf> = [0, 2, 3]
        .iter()
        .map(|k| out.join(format!("parts/part-{k:03}.exr")))
        .collect();
    let o = vkrt(&[
        "merge",
        s(&parts[0]),
        s(&parts[1]),
        s(&parts[2]),
        "-o",
        s(&three),
    ]);
    assert!(o.status.success(), "vkrt merge of 3 parts: {}", stderr(&o));
    match same_samples(&three, &reference) {
        Ok(m) => panic!("the comparison accepts a merge of 3 of the 4 parts: {m}"),
        Err(e) => println!("negative control, 3 of 4 parts: rejected ({e})"),
    }
    let other_seed = tmp.join("seed4.exr");
    render_here(&[
        "render",
        "cornell",
        "--samples",
        "0..32",
        "--width",
        "48",
        "--height",
        "48",
        "--seed",
        "4",
        "-o",
        s(&other_seed),
    ]);
    match same_samples(&merged, &other_seed) {
        Ok(m) => panic!("the comparison accepts a render with another seed: {m}"),
        Err(e) => println!("negative control, seed 4: rejected ({e})"),
    }
    drop(cluster);
    println!("{test}: {:.1} s in all", t0.elapsed().as_secs_f64());
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn frames_mode_renders_each_camera_of_the_file() {
    let test = "frames_mode_renders_each_camera_of_the_file";
    if !can_run(test) {
        return;
    }
    let tmp = temp_dir("frames");
    // The Cornell box as glTF with a second camera turned a little: two frames that differ.
    let scene_box = vkrt::scene::builtin::cornell_box();
    let mut w = gltf_writer::export_scene(&scene_box);
    let camera = w.root["cameras"][0].clone();
    let c = w.add("cameras", camera);
    w.root["cameras"][c]["name"] = serde_json::json!("turned");
    let turned = scene_box.camera.transform * glam::Mat4::from_rotation_y(0.2);
    let n = w.node(serde_json::json!({ "camera": c, "matrix": gltf_writer::matrix(&turned) }));
    w.root["scenes"][0]["nodes"]
        .as_array_mut()
        .expect("scene nodes")
        .push(serde_json::json!(n));
    let scene = tmp.join("two cameras.glb");
    w.write_glb(&scene);

    let listed = vkrt(&["cameras", s(&scene)]);
    assert!(listed.status.success(), "vkrt cameras: {}", stderr(&listed));
    assert_eq!(
        String::from_utf8_lossy(&listed.stdout).lines().count(),
        2,
        "vkrt cameras lists two cameras"
    );

    let cluster = Cluster::up(tmp.join("cluster"));
    let out = tmp.join("out");
    let size = ["--width", "32", "--height", "24", "--seed", "1"];
    let mut args = vec![
        "--frames",
        "--spp",
        "4",
        "--out",
        s(&out),
        "--vkrt",
        VKRT,
        "--",
        s(&scene),
    ];
    args.extend(size);
    let ids = cluster.submit(&args);
    let frames = value(&ids, "frames_job");
    let took = cluster
        .wait(
            &[frames],
            &out,
            |rows| rows.len() == 2 && rows.iter().all(|r| r.state == "COMPLETED"),
            |_| {},
        )
        .unwrap_or_else(|e| panic!("{e}"));
    println!("2 frames done in {:.1} s", took.as_secs_f64());

    let mut references = Vec::new();
    for i in 0..2 {
        let frame = out.join(format!("frames/frame-{i:04}.exr"));
        assert!(
            std::fs::metadata(frame.with_extension("png")).is_ok_and(|m| m.len() > 0),
            "no PNG of frame {i}\n{}",
            cluster.report(&[frames], &out)
        );
        let reference = tmp.join(format!("camera{i}.exr"));
        let camera = i.to_string();
        let mut r = vec![
            "render",
            s(&scene),
            "--camera",
            &camera,
            "--samples",
            "0..4",
            "-o",
            s(&reference),
        ];
        r.extend(size);
        render_here(&r);
        assert_lit(&reference);
        match same_samples(&frame, &reference) {
            Ok(m) => println!("frame {i} against --camera {i} here: {m}"),
            Err(e) => panic!("frame {i} differs from --camera {i}: {e}"),
        }
        references.push(reference);
    }
    // Negative control: the two cameras' frames are told apart (each task got its own camera).
    let frame0 = out.join("frames/frame-0000.exr");
    match same_samples(&frame0, &references[1]) {
        Ok(m) => panic!("frame 0 passes as camera 1: {m}"),
        Err(e) => println!("negative control, frame 0 against camera 1: rejected ({e})"),
    }
    drop(cluster);
    let _ = std::fs::remove_dir_all(&tmp);
}

/// The number of samples vkrt said it resumed from (`... which holds K`) in a task's log.
fn resumed_from(log: &str) -> Option<u32> {
    let at = log.find("which holds ")? + "which holds ".len();
    let digits: String = log[at..].chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok()
}

#[test]
fn preempted_and_timed_out_tasks_resume_their_parts() {
    let test = "preempted_and_timed_out_tasks_resume_their_parts";
    if !can_run(test) {
        return;
    }
    let t0 = Instant::now();
    let tmp = temp_dir("resume");
    let cluster = Cluster::up(tmp.join("cluster"));
    let out = tmp.join("out");
    // Two tasks long enough to be stopped in the middle on any machine: 6 s of samples each
    // at the speed measured here now (vkrt's "64 spp in T s"; the tasks share the machine, the
    // probe may have shared it with the other tests), at least 256.
    let probe = tmp.join("probe.exr");
    let mut r = vec!["render", "cornell", "--samples", "0..64", "-o", s(&probe)];
    r.extend(SIZE);
    let o = vkrt(&r);
    assert!(o.status.success(), "vkrt render: {}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout).into_owned() + &stderr(&o);
    let secs: f64 = said
        .split("64 spp in ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no '64 spp in T s' in vkrt's output: {said}"));
    let per_task = ((64.0 / secs.max(1e-3) * 6.0) as u32).clamp(256, 1 << 20);
    let spp_total = (2 * per_task).to_string();
    println!("64 spp took {secs} s here: two tasks of {per_task} samples");
    let mut args = vec![
        "--tasks",
        "2",
        "--spp",
        &spp_total,
        "--out",
        s(&out),
        "--vkrt",
        VKRT,
        "--",
        "cornell",
    ];
    args.extend(SIZE);
    let ids = cluster.submit(&args);
    let (render, merge) = (value(&ids, "render_job"), value(&ids, "merge_job"));
    let log = |k: u32| {
        std::fs::read_to_string(out.join(format!("logs/render-{render}_{k}.out")))
            .unwrap_or_default()
    };

    // 2.5 s after each vkrt says it is rendering (its first line; loading is well under that),
    // stop it: task 0 as Slurm warns of a time limit (SIGUSR1 to the batch shell alone), task 1
    // as preemption does (scontrol requeue: SIGTERM to every process of the job). One at a
    // time, as each starts, so a one-CPU node (tasks in turn) works too.
    let t = Instant::now();
    let mut seen: [Option<Instant>; 2] = [None, None];
    let mut stopped = [false, false];
    while !stopped.iter().all(|s| *s) {
        for k in 0..2 {
            if seen[k].is_none() && log(k as u32).contains("vkrt: rendering") {
                seen[k] = Some(Instant::now());
            }
            if stopped[k] || seen[k].is_none_or(|at| at.elapsed() <= Duration::from_millis(2500)) {
                continue;
            }
            let task = format!("{render}_{k}");
            let o = if k == 0 {
                cluster.run("scancel", &["--batch", "--signal=USR1", &task])
            } else {
                cluster.run("scontrol", &["requeue", &task])
            };
            assert!(o.status.success(), "stopping task {k}: {}", text(&o));
            stopped[k] = true;
        }
        assert!(
            t.elapsed() < JOB_TIMEOUT,
            "the tasks did not start (rendering seen: {seen:?})\n{}",
            cluster.report(&[render, merge], &out)
        );
        std::thread::sleep(Duration::from_millis(50));
    }

    // Slurm holds a requeued job about two minutes (its BeginTime): slurmd has revoked the
    // credentials of the run that ended, with a one-second granularity, and a relaunch within
    // that second is killed ("Job credential revoked"). Let it start a few seconds after.
    let mut pending_since: Vec<(String, Instant)> = Vec::new();
    let mut released: Vec<String> = Vec::new();
    let took = cluster
        .wait(
            &[render, merge],
            &out,
            |rows| rows.iter().any(|r| r.id == merge && r.state == "COMPLETED"),
            |rows| {
                for r in rows {
                    if r.state != "PENDING" || r.reason != "BeginTime" || r.id == merge {
                        continue;
                    }
                    let since = match pending_since.iter().find(|(id, _)| *id == r.id) {
                        Some((_, t)) => *t,
                        None => {
                            pending_since.push((r.id.clone(), Instant::now()));
                            continue;
                        }
                    };
                    if since.elapsed() > Duration::from_secs(4) && !released.contains(&r.id) {
                        cluster.run(
                            "scontrol",
                            &["update", &format!("jobid={}", r.id), "StartTime=now"],
                        );
                        released.push(r.id.clone());
                    }
                }
            },
        )
        .unwrap_or_else(|e| panic!("{e}"));
    println!(
        "interrupted, requeued, resumed and merged in {:.1} s (released {released:?})",
        took.as_secs_f64()
    );
    let report = || cluster.report(&[render, merge], &out);

    let (log0, log1) = (log(0), log(1));
    for (k, l, how) in [
        (0, &log0, "time limit near: asking vkrt to save"),
        (1, &log1, "SIGTERM from Slurm"),
    ] {
        assert!(l.contains(how), "task {k} log lacks '{how}'\n{}", report());
        assert!(
            l.contains("vkrt exited 143"),
            "task {k}: vkrt did not exit 143 (saved after a signal); was the render over before \
             it was stopped?\n{}",
            report()
        );
        assert!(
            l.contains("restart 1"),
            "task {k} never ran again\n{}",
            report()
        );
        let held = resumed_from(l).unwrap_or_else(|| {
            panic!(
                "task {k}'s second run did not resume its part\n{}",
                report()
            )
        });
        assert!(
            held > 0 && held < per_task,
            "task {k} resumed from {held} of {per_task} samples: not stopped in the middle\n{}",
            report()
        );
        println!("task {k}: stopped ('{how}'), saved {held} of {per_task} samples, resumed");
    }
    assert!(
        log0.contains("requeueing"),
        "task 0 did not requeue itself\n{}",
        report()
    );

    let reference = tmp.join("reference.exr");
    let range = format!("0..{spp_total}");
    let mut r = vec![
        "render",
        "cornell",
        "--samples",
        &range,
        "-o",
        s(&reference),
    ];
    r.extend(SIZE);
    render_here(&r);
    assert_lit(&reference);
    match same_samples(&out.join("render.exr"), &reference) {
        Ok(m) => println!("interrupted and resumed merge against one render of {range}: {m}"),
        Err(e) => panic!(
            "the resumed merge differs from one render: {e}\n{}",
            report()
        ),
    }
    drop(cluster);
    println!("{test}: {:.1} s in all", t0.elapsed().as_secs_f64());
    let _ = std::fs::remove_dir_all(&tmp);
}

/// A stand-in vkrt that prints its arguments, one a line, and writes nothing.
fn fake_vkrt(dir: &Path) -> PathBuf {
    let path = dir.join("fake vkrt");
    std::fs::write(
        &path,
        "#!/bin/sh\nfor a in \"$@\"; do printf '%s\\n' \"$a\"; done\n",
    )
    .unwrap();
    let status = Command::new("chmod").arg("+x").arg(&path).status().unwrap();
    assert!(status.success());
    path
}

fn vkrt_slurm(args: &[&str]) -> Output {
    Command::new("bash")
        .arg(script("vkrt-slurm"))
        .args(args)
        .output()
        .expect("run vkrt-slurm")
}

#[test]
fn vkrt_slurm_splits_the_samples_and_quotes_the_paths() {
    // No cluster: --dry-run writes the batch scripts, and running a task's script by hand (as
    // Slurm would, with SLURM_ARRAY_TASK_ID) shows the exact vkrt command it runs.
    let tmp = temp_dir("dry-run");
    let fake = fake_vkrt(&tmp);
    let out = tmp.join("out dir");
    let scene = tmp.join("a scene.gltf");
    std::fs::write(&scene, "{}").unwrap();
    let o = vkrt_slurm(&[
        "--tasks",
        "3",
        "--spp",
        "10",
        "--out",
        s(&out),
        "--vkrt",
        s(&fake),
        "--dry-run",
        "--",
        s(&scene),
        "--env",
        "sky map.exr",
    ]);
    assert!(o.status.success(), "dry run: {}", text(&o));
    let printed = String::from_utf8_lossy(&o.stdout);
    assert_eq!(printed.lines().count(), 2, "two sbatch commands: {printed}");
    assert!(
        printed.lines().all(|l| l.starts_with("sbatch ")),
        "{printed}"
    );
    let script = out.join("slurm/render.sbatch");
    let body = std::fs::read_to_string(&script).expect("render.sbatch");
    assert!(body.contains("#SBATCH --array=0-2"), "{body}");
    assert!(body.contains("#SBATCH --requeue"), "{body}");

    let mut ranges = Vec::new();
    for k in 0..3 {
        let run = Command::new("bash")
            .arg(&script)
            .env("SLURM_ARRAY_TASK_ID", k.to_string())
            .env("SLURM_JOB_ID", "1")
            .output()
            .unwrap();
        assert!(run.status.success(), "task {k}: {}", text(&run));
        let stdout = String::from_utf8_lossy(&run.stdout);
        let argv: Vec<&str> = stdout
            .lines()
            .filter(|l| !l.starts_with('[') && !l.starts_with("+ "))
            .collect();
        let part = out.join(format!("parts/part-{k:03}.exr"));
        let at = argv
            .iter()
            .position(|a| *a == "--samples")
            .expect("--samples");
        ranges.push(argv[at + 1].to_string());
        assert_eq!(argv[0], "render", "{argv:?}");
        assert_eq!(
            argv[1],
            s(&scene),
            "the scene path, space included: {argv:?}"
        );
        assert_eq!(&argv[2..4], ["--env", "sky map.exr"], "{argv:?}");
        assert_eq!(&argv[at + 2..], ["-o", s(&part)], "{argv:?}");
    }
    assert_eq!(
        ranges,
        ["0..3", "3..6", "6..10"],
        "contiguous, nearly equal, none empty"
    );

    // A part already there (an interrupted task) is resumed.
    let part = out.join("parts/part-001.exr");
    std::fs::write(&part, "partial").unwrap();
    let run = Command::new("bash")
        .arg(&script)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains(&format!("--resume\n{}\n", s(&part))),
        "no --resume of the existing part: {stdout}"
    );

    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).unwrap();
    let check = Command::new("bash")
        .arg("-n")
        .arg(out.join("slurm/merge.sbatch"))
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "merge.sbatch: {}\n{merge}",
        text(&check)
    );
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn vkrt_slurm_frames_an_animation_one_task_a_frame() {
    // --frames A..B --fps F: task i renders frame A + i at its time, to frame-NNNN by the
    // frame's own number; a frame already there is resumed.
    let tmp = temp_dir("animation");
    let fake = fake_vkrt(&tmp);
    let out = tmp.join("out");
    let scene = tmp.join("walk.gltf");
    std::fs::write(&scene, "{}").unwrap();
    let o = vkrt_slurm(&[
        "--frames",
        "10..13",
        "--fps",
        "24",
        "--spp",
        "16",
        "--out",
        s(&out),
        "--vkrt",
        s(&fake),
        "--dry-run",
        "--",
        s(&scene),
        "--camera",
        "side",
    ]);
    assert!(o.status.success(), "dry run: {}", text(&o));
    let script = out.join("slurm/frames.sbatch");
    let body = std::fs::read_to_string(&script).expect("frames.sbatch");
    assert!(body.contains("#SBATCH --array=0-2"), "{body}");
    for (k, time) in [(0, "0.416666667"), (2, "0.5")] {
        let run = Command::new("bash")
            .arg(&script)
            .env("SLURM_ARRAY_TASK_ID", k.to_string())
            .env("SLURM_JOB_ID", "1")
            .output()
            .unwrap();
        assert!(run.status.success(), "task {k}: {}", text(&run));
        let stdout = String::from_utf8_lossy(&run.stdout);
        let frame = out.join(format!("frames/frame-{:04}", 10 + k));
        let want = format!(
            "render\n{}\n--camera\nside\n--time\n{time}\n--samples\n0..16\n-o\n{}.exr\n-o\n{}.png\n",
            s(&scene),
            s(&frame),
            s(&frame)
        );
        assert!(stdout.contains(&want), "task {k}: {stdout}");
    }
    for (args, says) in [
        (vec!["--frames", "3..3", "--fps", "24"], "less than"),
        (vec!["--frames", "0..3"], "needs --fps"),
        (vec!["--frames", "0..3", "--fps", "0"], "positive"),
        (vec!["--tasks", "2", "--fps", "24"], "--fps is for"),
    ] {
        let mut all = args.clone();
        all.extend([
            "--spp",
            "4",
            "--out",
            s(&out),
            "--vkrt",
            s(&fake),
            "--dry-run",
            "--",
            s(&scene),
        ]);
        let o = vkrt_slurm(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(says),
            "{args:?}: {}",
            text(&o)
        );
    }
    let mut all = vec![
        "--frames",
        "0..2",
        "--fps",
        "24",
        "--spp",
        "4",
        "--out",
        s(&out),
    ];
    all.extend(["--vkrt", s(&fake), "--dry-run", "--", s(&scene)]);
    for after in [["--time", "1"], ["--camera", "all"], ["--fps", "3"]] {
        let mut args = all.clone();
        args.extend(after);
        let o = vkrt_slurm(&args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{after:?} after '--': {}",
            text(&o)
        );
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn vkrt_slurm_refuses_what_it_cannot_do() {
    let tmp = temp_dir("refuse");
    let fake = fake_vkrt(&tmp);
    let out = tmp.join("out");
    let base = ["--out", s(&out), "--vkrt", s(&fake), "--dry-run"];
    let cases: [(&[&str], &str); 8] = [
        (
            &["--tasks", "40", "--spp", "32", "--", "cornell"],
            "more than",
        ),
        (
            &["--tasks", "0", "--spp", "32", "--", "cornell"],
            "positive",
        ),
        (
            &[
                "--tasks", "2", "--spp", "32", "--", "cornell", "-o", "x.exr",
            ],
            "sets",
        ),
        (
            &[
                "--tasks",
                "2",
                "--spp",
                "32",
                "--",
                "cornell",
                "--samples",
                "0..4",
            ],
            "sets",
        ),
        (
            &["--tasks", "2", "--spp", "32", "--", "cornell", "--spp", "4"],
            "--spp",
        ),
        (
            &["--tasks", "2", "--spp", "32", "--", "no such.gltf"],
            "not found",
        ),
        (
            &["--tasks", "2", "--frames", "--spp", "32", "--", "cornell"],
            "not both",
        ),
        (
            &[
                "--tasks",
                "2",
                "--spp",
                "32",
                "--",
                "cornell",
                "--time-limit",
                "60",
            ],
            "--time",
        ),
    ];
    for (args, says) in cases {
        let mut all: Vec<&str> = base.to_vec();
        all.extend(args);
        let o = vkrt_slurm(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?} should be refused: {}",
            text(&o)
        );
        assert!(
            err.contains(says),
            "{args:?}: message lacks '{says}': {err}"
        );
    }
    let help = vkrt_slurm(&["--help"]);
    assert!(help.status.success() && String::from_utf8_lossy(&help.stdout).contains("--tasks K"));
    let _ = std::fs::remove_dir_all(&tmp);
}
