//! The path tracer gives the same image, bit for bit, as the code before the render graph
//! (issue 5): tests/data/*.exr were rendered by the pre-graph path tracer (main at dacf937, one
//! in-place running-mean dispatch per sample) on lavapipe, and every later version must match
//! them exactly.
//!
//! Bit-exactness holds only for one Mesa, LLVM and CPU (lavapipe compiles the shaders with the
//! host's LLVM for the host's CPU features), so tests/data/golden_driver.json records what the
//! goldens were made on, and the bit-exact comparison is made only where that is what runs.
//! Anywhere else the test fails naming each field that differs (recorded vs running), with this
//! run's relMSE and FLIP against the golden and the verdict of a statistical tolerance check
//! (`same_expectation`): the new driver's image must be an estimate of the same expectation.
//! `VKRT_WRITE_REFERENCE=1` writes candidates (the EXRs and the driver record) to a directory
//! under target/tmp, never over tests/data, prints the same comparison, and fails; a person
//! reviews and copies them (tests/data/README.md is the policy). Any value but exactly `1` is an
//! error (tests/support/golden.rs).

use crate::common;
use crate::golden;

use common::{gpu, settings};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use vkrt::gpu::Context;
use vkrt::output::{read_exr, write_exr, ImageMeta};
use vkrt::render::SceneGpu;
use vkrt::scene::{builtin, Scene};
use vkrt::session::Progressive;

const SIZE: u32 = 32;
const SPP: u32 = 8;
const DEPTH: u32 = 8;
const SEED: u32 = 7;

const WRITE: &str = "VKRT_WRITE_REFERENCE";
const RECORD: &str = "golden_driver.json";

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn file_name(scene: &str) -> String {
    format!("{scene}_{SIZE}x{SIZE}_{SPP}spp_seed{SEED}.exr")
}

/// Where a rewriting run puts its candidates: never tests/data, and one directory per process.
fn candidates() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("golden-candidates-{}", std::process::id()))
}

/// What lavapipe's arithmetic depends on.
#[derive(Clone, Debug, PartialEq, Eq)]
struct DriverRecord {
    /// From VkPhysicalDeviceDriverProperties' driverInfo ("Mesa 25.0.7 (LLVM 15.0.6)").
    mesa: String,
    llvm: String,
    /// driverName and driverInfo as vkrt reports them (`DeviceReport::driver`).
    driver: String,
    /// The device name: on lavapipe it carries the vector width ("256 bits").
    device: String,
    /// /proc/cpuinfo's model name: Mesa hands LLVM the host CPU as its target CPU.
    cpu_model: String,
    /// The CPU features Mesa turns on in LLVM (lp_bld_misc.cpp's MAttrs), those present.
    cpu_features: String,
}

/// The order mismatches are reported in (most telling first).
const FIELDS: [&str; 6] = [
    "mesa",
    "llvm",
    "driver",
    "device",
    "cpu_model",
    "cpu_features",
];

/// /proc/cpuinfo names (x86) of the features llvmpipe passes to LLVM as +/- attributes; any one
/// of them changes the instructions its shaders compile to (FMA contraction, vector widths).
const X86_CODEGEN_FEATURES: &str = "sse2 pni ssse3 sse4_1 sse4_2 popcnt avx f16c fma fma4 xop avx2 \
                                     avx512f avx512dq avx512ifma avx512cd avx512bw avx512vl avx512vbmi";

/// The token after `key` in `text` ("Mesa 25.0.7 (LLVM ..." gives "25.0.7" for "Mesa "), or "?".
fn version_after(text: &str, key: &str) -> String {
    text.find(key)
        .map(|at| &text[at + key.len()..])
        .and_then(|rest| rest.split([' ', ')', ',']).next())
        .filter(|v| !v.is_empty())
        .unwrap_or("?")
        .to_string()
}

impl DriverRecord {
    fn from_parts(device: &str, driver: &str, cpuinfo: &str) -> DriverRecord {
        let field = |key: &str| {
            cpuinfo.lines().find_map(|l| {
                let (k, v) = l.split_once(':')?;
                (k.trim() == key).then(|| v.trim().to_string())
            })
        };
        let cpu_model = field("model name")
            .or_else(|| {
                Some(format!(
                    "{} {}",
                    field("CPU implementer")?,
                    field("CPU part")?
                ))
            })
            .unwrap_or_else(|| "?".into());
        let cpu_features = match field("flags") {
            Some(flags) => {
                let have: Vec<&str> = flags.split_whitespace().collect();
                (X86_CODEGEN_FEATURES.split_whitespace())
                    .filter(|f| have.contains(f))
                    .collect::<Vec<_>>()
                    .join(" ")
            }
            // Not x86 (aarch64 lists "Features"): every feature counts.
            None => field("Features").unwrap_or_else(|| "?".into()),
        };
        DriverRecord {
            mesa: version_after(driver, "Mesa "),
            llvm: version_after(driver, "LLVM "),
            driver: driver.into(),
            device: device.into(),
            cpu_model,
            cpu_features,
        }
    }

    fn running(ctx: &Context) -> DriverRecord {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        DriverRecord::from_parts(&ctx.report.name, &ctx.report.driver, &cpuinfo)
    }

    fn get(&self, field: &str) -> &str {
        match field {
            "mesa" => &self.mesa,
            "llvm" => &self.llvm,
            "driver" => &self.driver,
            "device" => &self.device,
            "cpu_model" => &self.cpu_model,
            "cpu_features" => &self.cpu_features,
            _ => unreachable!("{field}"),
        }
    }

    fn to_json(&self) -> String {
        let mut map = serde_json::Map::new();
        for f in FIELDS {
            map.insert(f.into(), Value::String(self.get(f).into()));
        }
        serde_json::to_string_pretty(&Value::Object(map)).expect("json") + "\n"
    }

    fn from_json(text: &str) -> Result<DriverRecord, String> {
        let v: Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
        let f = |name: &str| {
            v.get(name)
                .and_then(Value::as_str)
                .map(str::to_string)
                .ok_or_else(|| format!("no string field {name:?}"))
        };
        Ok(DriverRecord {
            mesa: f("mesa")?,
            llvm: f("llvm")?,
            driver: f("driver")?,
            device: f("device")?,
            cpu_model: f("cpu_model")?,
            cpu_features: f("cpu_features")?,
        })
    }

    fn committed() -> DriverRecord {
        let path = data().join(RECORD);
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (the goldens' driver record)", path.display()));
        DriverRecord::from_json(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }
}

/// Ok when the goldens were made on what runs now; otherwise why bit-exactness cannot hold here
/// (each field that differs) and how to review new goldens.
fn driver_check(recorded: &DriverRecord, running: &DriverRecord) -> Result<(), String> {
    let differ: Vec<String> = FIELDS
        .iter()
        .filter(|f| recorded.get(f) != running.get(f))
        .map(|f| {
            format!(
                "  {f}: recorded {:?}, running {:?}",
                recorded.get(f),
                running.get(f)
            )
        })
        .collect();
    if differ.is_empty() {
        return Ok(());
    }
    Err(format!(
        "the goldens were made on another driver or CPU (tests/data/{RECORD}), so they cannot \
         match bit for bit here:\n{}\n\
         Review new goldens (tests/data/README.md): `{WRITE}=1 cargo test --test suite -- reference_image::` \
         writes candidates under target/tmp/golden-candidates-PID/ (never over tests/data) and \
         prints each one's relMSE, FLIP and tolerance verdict against the committed golden; \
         copy them into tests/data only if every verdict passes and the images look right.",
        differ.join("\n")
    ))
}

/// Independent 8-spp estimates (per pixel and channel, f64) rendered after the golden's
/// samples: they measure the noise of an image like the golden (32 keep the variance of an 8x8
/// tile's sum within about 10% even where a few fireflies dominate it).
const BLOCKS: u32 = 32;
/// The family of mean tests: 4x4 tiles of 8x8 pixels and the whole image, each per channel.
const TILE: usize = 8;
/// The tolerance check's family-wise false-alarm rate, shared out over its mean tests (Sidak).
const ALPHA: f64 = 1e-3;
/// The difference a value may have beyond its noise in the spread measure, relative to it: a
/// driver's rounding where the image has no noise (an emitter seen directly, the furnace's
/// constant pixels). The mean tests allow `vkrt::compare::verdict::ROUNDING`.
const ROUNDING: f64 = 1e-3;
/// The median relative difference from the golden over the median between two independent
/// blocks. Independent noise of the golden's size gives 1 (measured 0.9-1.1), a new driver's
/// image, which shares the golden's random numbers, less; noise of 1.5x the golden's standard
/// deviation sqrt((1.5^2 + 1) / 2) = 1.27, of twice it 1.58. The median, not relMSE: at 8 spp a
/// few fireflies make relMSE vary 3x between independent images of these scenes.
const SPREAD_RATIO: f64 = 1.25;

struct Tolerance {
    /// The mean tests' verdict.
    same: bool,
    /// The largest |z| of a mean test, where, and the |z| the family allows.
    worst_z: f64,
    worst_at: String,
    z_max: f64,
    /// Median |image - golden| and median |block - block| (over independent pairs), each
    /// relative to sqrt(mean^2 + 0.01).
    spread: f64,
    null_spread: f64,
    /// relMSE of the image against the golden (shown, not judged).
    relmse: f64,
}

impl Tolerance {
    fn passed(&self) -> bool {
        self.same && (self.spread == 0.0 || self.spread <= SPREAD_RATIO * self.null_spread)
    }

    fn summary(&self) -> String {
        format!(
            "{}: worst mean |z| {:.2} ({}, limit {:.2}); median difference {:.2}x that of two \
             independent images (limit {SPREAD_RATIO}); relMSE {:.3e}",
            if self.passed() { "PASS" } else { "FAIL" },
            self.worst_z,
            self.worst_at,
            self.z_max,
            self.spread / self.null_spread,
            self.relmse
        )
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Whether `image` (linear RGBA) estimates what `golden` estimates: a driver change that is only
/// rounding does, a change in what is computed does not. The mean tests are `vkrt compare`'s
/// (`vkrt::compare::verdict`): each 8x8 tile's and the whole image's mean of each channel must
/// agree within their noise, with each image's per-value variance that of an 8-spp image, which
/// `blocks` measure (its 31 degrees of freedom per value make the normal exact enough). Equality
/// holds for independent noise, and a new driver's image shares the golden's random numbers, so
/// it is only more alike. And the typical per-value difference must be no larger than between
/// two independent images, which catches more noise and changes in detail finer than a tile.
fn same_expectation(golden: &[f32], image: &[f32], blocks: &[Vec<f64>]) -> Tolerance {
    use vkrt::compare::{verdict::verdict, Estimate, Options};
    let b = blocks.len() as f64;
    let mean: Vec<f64> = (0..golden.len())
        .map(|i| blocks.iter().map(|x| x[i]).sum::<f64>() / b)
        .collect();
    // Per value: the variance of one 8-spp image.
    let var: Vec<f64> = (0..golden.len())
        .map(|i| blocks.iter().map(|x| (x[i] - mean[i]).powi(2)).sum::<f64>() / (b - 1.0))
        .collect();
    let with_noise = |name: &str, rgba: &[f32]| Estimate {
        variance: Some((var.chunks_exact(4)).map(|v| [v[0], v[1], v[2]]).collect()),
        ..Estimate::from_rgba(name, SIZE, SIZE, rgba)
    };
    let options = Options {
        alpha: ALPHA,
        block: TILE as u32,
        reference_spp: None,
    };
    let v = verdict(
        &with_noise("image", image),
        &with_noise("golden", golden),
        &options,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let worst = v.worst(1)[0];
    let rgb: Vec<usize> = (0..golden.len()).filter(|i| i % 4 != 3).collect();
    let w = |i: usize| 1.0 / (mean[i].powi(2) + vkrt::compare::metrics::EPSILON).sqrt();
    // Less the rounding allowance, so that where the image has no noise rounding counts as none.
    let diff = |x: f64, y: f64, i: usize| {
        ((x - y).abs() - ROUNDING * x.abs().max(y.abs())).max(0.0) * w(i)
    };
    let spread = median(
        (rgb.iter())
            .map(|&i| diff(image[i] as f64, golden[i] as f64, i))
            .collect(),
    );
    let null_spread = median(
        (blocks.chunks_exact(2))
            .flat_map(|p| rgb.iter().map(|&i| diff(p[0][i], p[1][i], i)))
            .collect(),
    );
    let relmse = (rgb.iter())
        .map(|&i| {
            let g = golden[i] as f64;
            (image[i] as f64 - g).powi(2) / (g * g + vkrt::compare::metrics::EPSILON)
        })
        .sum::<f64>()
        / rgb.len() as f64;
    Tolerance {
        same: v.same(),
        worst_z: worst.z.abs(),
        worst_at: worst.describe(),
        z_max: vkrt::compare::stats::student_t_critical(v.level, f64::INFINITY),
        spread,
        null_spread,
        relmse,
    }
}

/// One golden's render: the image, and a way to measure its noise.
struct Run {
    rgba: Vec<f32>,
    tracer: Progressive,
    /// The running mean so far and its sample count.
    last: Vec<f64>,
    done: u32,
}

impl Run {
    fn new(gpu: &Arc<Context>, scene: &Scene, samples_per_dispatch: u32) -> Run {
        let scene_gpu = Arc::new(SceneGpu::upload(gpu, scene).expect("upload"));
        let mut s = settings(SIZE, SIZE, DEPTH, SEED);
        s.samples_per_dispatch = samples_per_dispatch;
        // The references were rendered with independent numbers; that sampler stays bit-exact.
        s.sampler = vkrt::render::SamplerKind::Independent;
        let mut tracer = Progressive::new(gpu, scene_gpu, &scene.camera, s).expect("tracer");
        tracer.render(SPP, |_| {}).expect("render");
        let rgba = tracer.read_image().expect("read");
        let counts = tracer.read_sample_counts().expect("counts");
        assert!(
            counts.iter().all(|&c| c == SPP as f32),
            "every pixel accepted {SPP} samples"
        );
        let last = rgba.iter().map(|&v| v as f64).collect();
        Run {
            rgba,
            tracer,
            last,
            done: SPP,
        }
    }

    /// `BLOCKS` more images of `SPP` samples each, independent of the golden's and of earlier
    /// blocks (they continue its sample sequence): a block's mean from the running means after
    /// it and before it.
    fn blocks(&mut self) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        for _ in 0..BLOCKS {
            self.tracer.render(SPP, |_| {}).expect("render");
            let now: Vec<f64> = (self.tracer.read_image().expect("read").iter())
                .map(|&v| v as f64)
                .collect();
            let (n, m) = (f64::from(self.done + SPP), f64::from(self.done));
            out.push(
                now.iter()
                    .zip(&self.last)
                    .map(|(a, b)| (n * a - m * b) / f64::from(SPP))
                    .collect(),
            );
            (self.last, self.done) = (now, self.done + SPP);
        }
        out
    }
}

/// How `rgba` compares with the golden at `path`: bit-identical or how many values differ, its
/// relMSE and FLIP, and the tolerance verdict.
fn comparison(path: &Path, rgba: &[f32], run: &mut Run) -> (bool, String) {
    let Ok((w, h, golden, _)) = read_exr(path) else {
        return (
            false,
            format!("{}: no golden to compare with", path.display()),
        );
    };
    assert_eq!((w, h), (SIZE, SIZE), "{}", path.display());
    let differ = (golden.iter().zip(rgba))
        .filter(|(a, b)| a.to_bits() != b.to_bits())
        .count();
    if differ == 0 {
        return (true, format!("{}: bit-identical", path.display()));
    }
    let t = same_expectation(&golden, rgba, &run.blocks());
    let flip = vkrt::compare::metrics::flip(&golden, rgba, SIZE, SIZE);
    let text = format!(
        "{}: {differ} of {} values differ; FLIP {flip:.4}; tolerance {}",
        path.display(),
        golden.len(),
        t.summary()
    );
    (t.passed(), text)
}

/// Compares `run`, `scene` rendered as its golden was made, given the driver record `recorded`.
fn verdict(
    ctx: &Arc<Context>,
    scene: &Scene,
    run: &mut Run,
    recorded: impl FnOnce() -> DriverRecord,
) -> Result<(), String> {
    let mode = golden::mode(WRITE);
    let rgba = run.rgba.clone();
    let path = data().join(file_name(&scene.name));
    let running = DriverRecord::running(ctx);
    if mode == golden::Mode::Rewrite {
        let dir = candidates();
        std::fs::create_dir_all(&dir).expect("candidate directory");
        let meta = ImageMeta {
            sampler: "independent".into(),
            spp: SPP,
            seed: SEED,
            scene: scene.name.clone(),
            max_depth: DEPTH,
            denoiser: String::new(),
            attributes: Vec::new(),
        };
        let candidate = dir.join(file_name(&scene.name));
        write_exr(&candidate, SIZE, SIZE, &rgba, &meta).expect("write candidate");
        // Every test writes the same record: through a file of its own, renamed into place.
        let tmp = dir.join(format!("{RECORD}.{}", scene.name));
        std::fs::write(&tmp, running.to_json()).expect("write the driver record");
        std::fs::rename(&tmp, dir.join(RECORD)).expect("rename the driver record");
        let (passed, text) = comparison(&path, &rgba, run);
        let advice = match (text.ends_with("bit-identical"), passed) {
            (true, _) => "pixels unchanged: copy only the driver record",
            (false, true) => "within tolerance: look at the images, then copy them",
            (false, false) => "OUTSIDE TOLERANCE: this is not rounding; do not copy",
        };
        golden::candidates_written(WRITE, &candidate, &format!("{text}; {advice}"));
    }
    // Read only now: a rewriting run needs no record (it makes the first one).
    if let Err(why) = driver_check(&recorded(), &running) {
        let (_, text) = comparison(&path, &rgba, run);
        return Err(format!("{why}\nThis run against the golden: {text}"));
    }
    let (w, h, want, _) = read_exr(&path).map_err(|e| e.to_string())?;
    assert_eq!((w, h), (SIZE, SIZE));
    let differing: Vec<usize> = (0..want.len())
        .filter(|&i| want[i].to_bits() != rgba[i].to_bits())
        .collect();
    if let Some(&first) = differing.first() {
        let (_, text) = comparison(&path, &rgba, run);
        return Err(format!(
            "{} of {} values differ from {} (first at float {first}: {} vs {}), on the driver and \
             CPU the goldens were made on, so vkrt's arithmetic changed. {text}",
            differing.len(),
            want.len(),
            path.display(),
            rgba[first],
            want[first]
        ));
    }
    Ok(())
}

fn check(test: &str, scene: Scene, samples_per_dispatch: u32) {
    golden::mode(WRITE);
    let Some(gpu) = gpu(test) else {
        return;
    };
    let mut run = Run::new(&gpu.ctx, &scene, samples_per_dispatch);
    if let Err(e) = verdict(&gpu.ctx, &scene, &mut run, DriverRecord::committed) {
        panic!("{test}: {e}");
    }
}

#[test]
fn cornell_box_matches_the_pre_graph_reference() {
    check(
        "cornell_box_matches_the_pre_graph_reference",
        builtin::cornell_box(),
        1,
    );
}

/// The analytic white furnace (a closed emitting sphere), glTF-free.
#[test]
fn furnace_matches_the_pre_graph_reference() {
    check(
        "furnace_matches_the_pre_graph_reference",
        builtin::by_name("furnace").expect("built-in furnace"),
        1,
    );
}

/// Several samples per dispatch fold into the running mean together: the accumulate pass must
/// do that arithmetic exactly as the old in-place shader did.
#[test]
fn cornell_box_with_three_samples_per_dispatch_matches_its_reference() {
    let mut scene = builtin::cornell_box();
    scene.name = "cornell_spd3".into();
    check(
        "cornell_box_with_three_samples_per_dispatch_matches_its_reference",
        scene,
        3,
    );
}

const LAVAPIPE: &str = "llvmpipe Mesa 25.0.7 (LLVM 15.0.6)";
const CPUINFO: &str = "processor\t: 0\nmodel name\t: AMD EPYC\nflags\t\t: fpu sse2 avx fma avx2 \
                       avx512f sha_ni\n";

#[test]
fn the_driver_record_reads_mesa_llvm_and_the_codegen_features() {
    let r = DriverRecord::from_parts("llvmpipe (LLVM 15.0.6, 256 bits)", LAVAPIPE, CPUINFO);
    assert_eq!((r.mesa.as_str(), r.llvm.as_str()), ("25.0.7", "15.0.6"));
    assert_eq!(r.cpu_model, "AMD EPYC");
    // sha_ni and fpu do not change what LLVM generates for a shader.
    assert_eq!(r.cpu_features, "sse2 avx fma avx2 avx512f");
    assert_eq!(DriverRecord::from_json(&r.to_json()), Ok(r.clone()));
    assert_eq!(driver_check(&r, &r), Ok(()));
    let committed = DriverRecord::committed();
    assert_eq!(driver_check(&committed, &committed.clone()), Ok(()));
}

/// Planted: records that differ in one field each (a Mesa update, an LLVM update, a CPU without
/// AVX-512, another model) must fail, naming that field with both values, and say how to review.
#[test]
fn a_recorded_driver_that_differs_fails_naming_the_field() {
    let running = DriverRecord::committed();
    let plant = |field: &str, value: &str| {
        let mut r = running.clone();
        match field {
            "mesa" => r.mesa = value.into(),
            "llvm" => r.llvm = value.into(),
            "cpu_model" => r.cpu_model = value.into(),
            "cpu_features" => r.cpu_features = value.into(),
            _ => unreachable!(),
        }
        r
    };
    for (field, value) in [
        ("mesa", "24.2.8"),
        ("llvm", "19.1.7"),
        ("cpu_model", "Intel(R) Xeon(R) Platinum 8375C"),
        ("cpu_features", "sse2 avx fma avx2"),
    ] {
        let e = driver_check(&plant(field, value), &running).expect_err(field);
        let line = format!(
            "{field}: recorded {value:?}, running {:?}",
            running.get(field)
        );
        assert!(e.contains(&line), "{field}: {e}");
        assert!(e.contains(&format!("{WRITE}=1")), "{e}");
        for other in FIELDS.iter().filter(|f| **f != field) {
            assert!(
                !e.contains(&format!("  {other}: ")),
                "{field} named {other}: {e}"
            );
        }
    }
}

/// The whole verdict under a planted record (Mesa 24.2.8): fails naming Mesa, with this run's
/// comparison. And the tolerance check, at the golden's 8 spp on the Cornell box, passes what a
/// new driver can honestly give: this run, the golden with every value 2^-16 of itself larger
/// (rounding), and an image of independent samples (the most a new driver's image can differ by
/// chance); and rejects planted regressions: 10% of the light lost, red and blue swapped, the
/// image upside down, noise of twice the standard deviation. (The furnace, once: independent
/// samples pass at |z| 3.44 and median ratio 1.01; it is left out here, its depth-8 paths in a
/// closed sphere make the blocks cost 10 s.)
#[test]
fn the_tolerance_check_passes_fresh_noise_and_rejects_planted_regressions() {
    let test = "the_tolerance_check_passes_fresh_noise_and_rejects_planted_regressions";
    let Some(gpu) = gpu(test) else {
        return;
    };
    let scene = builtin::cornell_box();
    let mut run = Run::new(&gpu.ctx, &scene, 1);
    // (A rewriting run would write candidates here instead; the rewriting tests fail it anyway.)
    if golden::mode(WRITE) == golden::Mode::Check {
        let mut planted = DriverRecord::committed();
        planted.mesa = "24.2.8".into();
        let e = verdict(&gpu.ctx, &scene, &mut run, || planted).expect_err("planted Mesa");
        assert!(e.contains("mesa: recorded \"24.2.8\""), "{e}");
        assert!(e.contains("This run against the golden"), "{e}");
    }

    let (_, _, golden, _) = read_exr(&data().join(file_name(&scene.name))).expect("golden");
    let mut blocks = run.blocks();
    // Two blocks are images judged; the others measure the noise.
    let (a, b) = (blocks.remove(0), blocks.remove(0));
    let fresh: Vec<f32> = a.iter().map(|&x| x as f32).collect();
    let n = SIZE as usize;
    // The root of 2k^2 + 2k - 3 = 0.
    const K: f64 = 0.822_875_655_532_295;
    let cases: Vec<(&str, Vec<f32>, bool)> = vec![
        ("this run", run.rgba.clone(), true),
        (
            "rounding",
            golden.iter().map(|v| v * (1.0 + 1.0 / 65536.0)).collect(),
            true,
        ),
        ("independent samples", fresh.clone(), true),
        ("10% darker", fresh.iter().map(|v| 0.9 * v).collect(), false),
        (
            "red and blue swapped",
            (fresh.chunks_exact(4))
                .flat_map(|p| [p[2], p[1], p[0], p[3]])
                .collect(),
            false,
        ),
        (
            "upside down",
            (0..n * n)
                .flat_map(|p| {
                    let q = (n - 1 - p / n) * n + p % n;
                    fresh[4 * q..4 * q + 4].to_vec()
                })
                .collect(),
            false,
        ),
        (
            // Unbiased, but var((1 + k) a - k b) = ((1 + k)^2 + k^2) var(a) = 4 var(a).
            "twice the noise",
            (a.iter().zip(&b))
                .map(|(x, y)| (x + K * (x - y)) as f32)
                .collect(),
            false,
        ),
    ];
    let mut wrong = Vec::new();
    for (name, image, pass) in &cases {
        let t = same_expectation(&golden, image, &blocks);
        println!("{name}: {}", t.summary());
        if t.passed() != *pass {
            wrong.push(format!("{name}: {}", t.summary()));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
