//! `vkrt test MANIFEST`: renders each case of the manifest (test_manifest.rs) with its variance
//! layer and compares it with its reference by `vkrt::compare`, writing the report folder
//! (test_report.rs). Exit 0 when every case is the same, 1 when one differs, 2 for a manifest
//! or a case that cannot be run. `--update` renders the references instead (4x the samples
//! unless the case says, from an independent seed) and writes them, each with its own variance
//! and samples; nothing is rewritten otherwise.

use super::args::{SceneArgs, TestArgs};
use super::compare::Different;
use super::test_manifest::{self, Case};
use super::test_report::{self, Outcome};
use super::{check_image, check_validation, context, load_scene, resolve_backend, upload, usage};
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;
use vkrt::compare::{compare, Estimate, Options};
use vkrt::gpu::Context;
use vkrt::output::{write_exr_layers, ExrLayer, ImageMeta};
use vkrt::render::Backend;
use vkrt::session::{Progressive, RenderSettings};

/// Added to a case's seed for its reference, so that the test render is independent of it (the
/// same seed and samples would give the same image, and every comparison would pass).
const REFERENCE_SEED: u32 = 0x9e37_79b9;

/// Renders `spp` samples of `case` from `seed`.
fn render(
    ctx: &Arc<Context>,
    backend: Backend,
    case: &Case,
    seed: u32,
    spp: u32,
    name: &str,
) -> anyhow::Result<(Estimate, String)> {
    let args = SceneArgs {
        scene: Some(case.scene.clone()),
        camera: case.camera.clone(),
        env: case.env.clone(),
        env_rotate: 0.0,
        variant: case.variant.clone(),
        time: case.time,
        allow_outside_paths: false,
    };
    check_image(case.width, case.height, spp)?;
    let scene = load_scene(&args, case.width as f32 / case.height as f32, true)?;
    let settings = RenderSettings {
        width: case.width,
        height: case.height,
        max_depth: case.max_depth,
        seed,
        aov: true,
        backend,
        ..Default::default()
    };
    let mut tracer = Progressive::new(ctx, upload(ctx, &scene)?, &scene.camera, settings)?;
    let stats = tracer.render(spp, |_| {})?;
    if stats.invalid_samples > 0 {
        log::warn!(
            "{}: {} NaN/Inf samples discarded",
            case.name,
            stats.invalid_samples
        );
    }
    Ok((tracer.read_estimate(name)?, scene.name))
}

/// Writes `e` as `vkrt render --aov variance` would: RGB, the variance layer and `state.N`.
fn write_estimate(path: &Path, e: &Estimate, meta: &ImageMeta) -> anyhow::Result<()> {
    let split = |f: &dyn Fn(usize) -> [f64; 3]| -> Vec<(String, Vec<f32>)> {
        ["R", "G", "B"]
            .iter()
            .enumerate()
            .map(|(c, n)| {
                (
                    n.to_string(),
                    (0..e.pixels()).map(|i| f(i)[c] as f32).collect(),
                )
            })
            .collect()
    };
    let variance = e.variance.as_ref().expect("a render's variance");
    let samples = e.samples.as_ref().expect("a render's samples");
    let layers = [
        ExrLayer {
            name: "variance".into(),
            channels: split(&|i| variance[i]),
            about: "variance of the beauty's per-pixel mean, per channel; inf below 2 samples"
                .into(),
        },
        ExrLayer {
            name: "state".into(),
            channels: vec![("N".into(), samples.iter().map(|&n| n as f32).collect())],
            about: "samples accepted per pixel".into(),
        },
    ];
    write_exr_layers(path, e.width, e.height, &e.rgba(), &layers, meta)?;
    Ok(())
}

fn meta(case: &Case, scene: String, seed: u32, spp: u32, role: &str) -> ImageMeta {
    ImageMeta {
        sampler: "sobol".into(),
        spp,
        seed,
        scene,
        max_depth: case.max_depth,
        denoiser: String::new(),
        attributes: vec![("vkrt.testRole".into(), role.into())],
    }
}

pub fn run(args: TestArgs) -> anyhow::Result<()> {
    let manifest = test_manifest::read(&args.manifest, args.update).map_err(usage)?;
    let ctx = context(&args.device)?;
    let backend = resolve_backend(&ctx, args.backend)?;
    let n = manifest.cases.len();
    if args.update {
        for (i, case) in manifest.cases.iter().enumerate() {
            let (seed, spp) = (case.seed.wrapping_add(REFERENCE_SEED), case.update_spp());
            eprintln!(
                "vkrt test: [{}/{n}] {}: rendering the reference, {spp} spp",
                i + 1,
                case.name
            );
            let t = Instant::now();
            let (e, scene) = render(&ctx, backend, case, seed, spp, &case.name)?;
            if let Some(dir) = case.reference.parent() {
                std::fs::create_dir_all(dir)?;
            }
            write_estimate(
                &case.reference,
                &e,
                &meta(case, scene, seed, spp, "reference"),
            )?;
            eprintln!(
                "vkrt test: [{}/{n}] {}: wrote {} in {:.1} s",
                i + 1,
                case.name,
                case.reference.display(),
                t.elapsed().as_secs_f64()
            );
        }
        return check_validation(&ctx);
    }
    let report = &args.report;
    std::fs::create_dir_all(report).map_err(|e| usage(format!("{}: {e}", report.display())))?;
    let mut outcomes = Vec::with_capacity(n);
    for (i, case) in manifest.cases.iter().enumerate() {
        eprintln!(
            "vkrt test: [{}/{n}] {}: rendering {} spp at {}x{}",
            i + 1,
            case.name,
            case.spp,
            case.width,
            case.height
        );
        let t = Instant::now();
        let result = (|| -> anyhow::Result<_> {
            let reference = Estimate::read(&case.reference)?;
            let (test, scene) = render(&ctx, backend, case, case.seed, case.spp, &case.name)?;
            let exr = report.join(format!("{}.exr", case.name));
            write_estimate(&exr, &test, &meta(case, scene, case.seed, case.spp, "test"))?;
            let test = Estimate { path: exr, ..test };
            let options = Options {
                alpha: case.alpha,
                block: case.block,
                reference_spp: case
                    .reference_spp
                    .filter(|_| reference.variance.is_none())
                    .map(f64::from),
            };
            let c = compare(test, reference, &options)?;
            test_report::write_strip(&report.join(format!("{}.png", case.name)), &c)
                .map_err(anyhow::Error::msg)?;
            Ok(c)
        })();
        let outcome = Outcome {
            name: case.name.clone(),
            seconds: t.elapsed().as_secs_f64(),
            result: result.map_err(|e| format!("{e:#}")),
        };
        eprintln!(
            "vkrt test: [{}/{n}] {}: {} ({:.1} s)",
            i + 1,
            case.name,
            outcome.headline(),
            outcome.seconds
        );
        outcomes.push(outcome);
    }
    let write = |name: &str, text: String| {
        let path = report.join(name);
        std::fs::write(&path, text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
    };
    write(
        "summary.md",
        test_report::summary(&manifest.path, &outcomes),
    )?;
    write("junit.xml", test_report::junit(&manifest.path, &outcomes))?;
    check_validation(&ctx)?;
    let passed = outcomes.iter().filter(|o| o.passed()).count();
    println!(
        "vkrt test: {passed} of {n} cases passed; report in {}",
        report.display()
    );
    if outcomes.iter().any(|o| o.result.is_err()) {
        return Err(usage("a case could not be run (see the report)"));
    }
    match passed == n {
        true => Ok(()),
        false => Err(Different.into()),
    }
}
