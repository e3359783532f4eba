//! `vkrt bench --light-samplers`: the error each light sampler (bvh, power, uniform) leaves at
//! `--spp` samples and at the time `power` took for them, against one high-spp reference of the
//! same scene, rendered with `--light-sampler` (bvh by default, power for a reference that owes
//! nothing to the tree); and each sampler's time per sample against
//! power's, measured with the samplers taking turns dispatch by dispatch.

use super::args::BenchArgs;
use super::bench_samplers::{reference, settings};
use std::sync::Arc;
use std::time::{Duration, Instant};
use vkrt::compare::metrics::{efficiency, flip};
use vkrt::gpu::Context;
use vkrt::render::{LightSampler, SamplerKind, SceneGpu};
use vkrt::scene::Scene;
use vkrt::session::{Progressive, RenderSettings};

const SAMPLERS: [LightSampler; 3] = [
    LightSampler::Power,
    LightSampler::Bvh,
    LightSampler::Uniform,
];

fn measured(args: &BenchArgs, light_sampler: LightSampler) -> RenderSettings {
    RenderSettings {
        light_sampler,
        ..settings(args, SamplerKind::default(), 0)
    }
}

pub fn run(
    args: &BenchArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    scene_gpu: &Arc<SceneGpu>,
) -> anyhow::Result<()> {
    let reference = reference(args, ctx, scene, scene_gpu)?;
    let mean = reference.mean_rgba();
    let (w, h) = (args.width, args.height);
    let new = |light_sampler| {
        Progressive::new(
            ctx,
            scene_gpu.clone(),
            &scene.camera,
            measured(args, light_sampler),
        )
    };
    println!(
        "| scene | light sampler | budget | spp | time (s) | relMSE | FLIP | efficiency / power |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let row = |sampler: LightSampler,
               budget: &str,
               spp: u32,
               time: Duration,
               image: &[f32],
               base: f64| {
        let relmse = reference.relmse_against(image);
        let e = efficiency(time.as_secs_f64(), relmse);
        println!(
            "| {} | {} | {budget} | {spp} | {:.2} | {:.4e} | {:.4} | {:.3} |",
            scene.name,
            sampler.name(),
            time.as_secs_f64(),
            relmse,
            flip(&mean, image, w, h),
            e / if base > 0.0 { base } else { e },
        );
        e
    };
    // The samplers take turns, one dispatch each, so that whatever else the machine does slows
    // them alike (timings here vary 2x between runs; only ratios within one run mean anything).
    let mut tracers = SAMPLERS
        .iter()
        .map(|&s| new(s))
        .collect::<Result<Vec<_>, _>>()?;
    let mut times = [Duration::ZERO; 3];
    for _ in 0..args.spp {
        for (t, time) in tracers.iter_mut().zip(&mut times) {
            let start = Instant::now();
            t.render(1, |_| {})?;
            *time += start.elapsed();
        }
    }
    let mut power_efficiency = 0.0;
    for ((sampler, t), &time) in SAMPLERS.iter().zip(&mut tracers).zip(&times) {
        let e = row(
            *sampler,
            "equal spp",
            args.spp,
            time,
            &t.read_image()?,
            power_efficiency,
        );
        if *sampler == LightSampler::Power {
            power_efficiency = e;
        }
    }
    println!(
        "time per sample / power's: bvh {:.3}, uniform {:.3}",
        times[1].as_secs_f64() / times[0].as_secs_f64(),
        times[2].as_secs_f64() / times[0].as_secs_f64()
    );
    // Equal time: fresh renders take turns until each has spent power's time above.
    let budget = times[0];
    let mut tracers = SAMPLERS
        .iter()
        .map(|&s| new(s))
        .collect::<Result<Vec<_>, _>>()?;
    let mut times = [Duration::ZERO; 3];
    let mut spp = [0u32; 3];
    while times.iter().any(|&t| t < budget) {
        for ((t, time), n) in tracers.iter_mut().zip(&mut times).zip(&mut spp) {
            if *time < budget {
                let start = Instant::now();
                t.render(1, |_| {})?;
                *time += start.elapsed();
                *n += 1;
            }
        }
    }
    for (((sampler, t), &time), &n) in SAMPLERS.iter().zip(&mut tracers).zip(&times).zip(&spp) {
        row(
            *sampler,
            "equal time",
            n,
            time,
            &t.read_image()?,
            power_efficiency,
        );
    }
    Ok(())
}
