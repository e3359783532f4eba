//! `vkrt bench --samplers`: the error each sampler leaves at 16, 64 and 256 spp, against a
//! high-spp reference of the same scene, and what that is worth in time (efficiency,
//! 1 / (time x relMSE)).

use super::args::BenchArgs;
use std::sync::Arc;
use std::time::{Duration, Instant};
use vkrt::compare::metrics::{efficiency, Reference};
use vkrt::gpu::Context;
use vkrt::render::{SamplerKind, SceneGpu};
use vkrt::scene::Scene;
use vkrt::session::{Progressive, RenderSettings};

/// The sample counts the error is read at.
pub const CHECKPOINTS: [u32; 3] = [16, 64, 256];

/// What `args` renders with `sampler` and `seed`.
pub fn settings(args: &BenchArgs, sampler: SamplerKind, seed: u32) -> RenderSettings {
    RenderSettings {
        width: args.width,
        height: args.height,
        sampler,
        seed,
        light_sampler: args.light_sampler,
        max_depth: args.max_depth,
        backend: args.backend.unwrap_or_default(),
        ..Default::default()
    }
}

/// The `--reference-spp` reference: two independent halves with seeds of their own (independent
/// of the measured renders' seed 0), whose own noise `Reference` takes away.
pub fn reference(
    args: &BenchArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    scene_gpu: &Arc<SceneGpu>,
) -> anyhow::Result<Reference> {
    if args.reference_spp < 2 {
        anyhow::bail!("--reference-spp must be at least 2 (two independent halves)");
    }
    let half = args.reference_spp / 2;
    let mut halves = Vec::new();
    for seed in [0x5eed_0001, 0x5eed_0002] {
        let mut t = Progressive::new(
            ctx,
            scene_gpu.clone(),
            &scene.camera,
            settings(args, SamplerKind::Independent, seed),
        )?;
        t.render(half, |_| {})?;
        halves.push(t.read_image()?);
    }
    let reference = Reference::from_halves(&halves[0], &halves[1]);
    println!(
        "reference: {} spp (independent, two halves), own relMSE {:.3e} (taken away below)",
        2 * half,
        reference.own_relmse()
    );
    Ok(reference)
}

pub fn run(
    args: &BenchArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    scene_gpu: &Arc<SceneGpu>,
) -> anyhow::Result<()> {
    let reference = reference(args, ctx, scene, scene_gpu)?;
    println!("| scene | size | sampler | spp | time (s) | relMSE | efficiency / independent |");
    println!("|---|---|---|---|---|---|---|");
    let mut independent = Vec::new();
    for sampler in [SamplerKind::Independent, SamplerKind::Sobol] {
        let mut t = Progressive::new(
            ctx,
            scene_gpu.clone(),
            &scene.camera,
            settings(args, sampler, 0),
        )?;
        let mut time = Duration::ZERO;
        let mut done = 0;
        for (i, &spp) in CHECKPOINTS.iter().enumerate() {
            let start = Instant::now();
            t.render(spp - done, |_| {})?;
            time += start.elapsed();
            done = spp;
            let image = t.read_image()?;
            let relmse = reference.relmse_against(&image);
            let e = efficiency(time.as_secs_f64(), relmse);
            if sampler == SamplerKind::Independent {
                independent.push(e);
            }
            println!(
                "| {} | {}x{} | {} | {} | {:.2} | {:.4e} | {:.3} |",
                scene.name,
                args.width,
                args.height,
                sampler.name(),
                spp,
                time.as_secs_f64(),
                relmse,
                e / independent[i]
            );
        }
    }
    Ok(())
}
