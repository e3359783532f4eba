//! `vkrt bench`: samples/s and rays/s of each path-tracing backend on one scene, or the AO
//! pipeline's frame time in its tracing configurations, as Markdown tables.

use super::args::{BenchArgs, ModeArg};
use super::report::{frame_summary, mega_rate};
use super::{
    check_image, check_validation, context, load_scene, resolve_backend, upload, upload_with, usage,
};
use clap::ValueEnum as _;
use std::sync::Arc;
use std::time::Instant;
use vkrt::gpu::Context;
use vkrt::render::techniques::ao::AoSettings;
use vkrt::render::Backend;
use vkrt::scene::triangle_order::TriangleOrder;
use vkrt::scene::Scene;
use vkrt::session::raw_rays::RawRayBench;
use vkrt::session::AoSession;
use vkrt::session::{Progressive, RenderSettings};

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    check_image(args.width, args.height, args.spp)?;
    if args.samples_per_dispatch == 0 {
        return Err(usage("--samples-per-dispatch must be at least 1"));
    }
    let mut scene = load_scene(
        &args.scene,
        args.width as f32 / args.height as f32,
        args.mode == ModeArg::Pt,
    )?;
    apply_triangle_order(&mut scene, args.triangle_order);
    let scene = scene;
    if args.denoise {
        if args.mode == ModeArg::Ao {
            return Err(usage(
                "--denoise: the denoiser is for the path tracer, not --mode ao",
            ));
        }
        vkrt::denoise::available().map_err(|e| usage(format!("--denoise: {e}")))?;
    }
    let ctx = context(&args.device)?;
    if args.mode == ModeArg::Ao {
        return bench_ao(&args, &ctx, &scene);
    }
    let backends = match args.backend {
        Some(b) => vec![resolve_backend(&ctx, b)?],
        None => [Backend::Query, Backend::Pipeline]
            .into_iter()
            .filter(|b| b.resolve(&ctx).is_ok())
            .collect(),
    };
    let scene_gpu = upload_with(&ctx, &scene, args.instance_order, args.triangle_order)?;
    if args.samplers {
        super::bench_samplers::run(&args, &ctx, &scene, &scene_gpu)?;
        return check_validation(&ctx);
    }
    if args.denoise {
        super::bench_denoise::run(&args, &ctx, &scene, &scene_gpu)?;
        return check_validation(&ctx);
    }
    if args.light_samplers {
        super::bench_lights::run(&args, &ctx, &scene, &scene_gpu)?;
        return check_validation(&ctx);
    }
    let pixels = args.width as f64 * args.height as f64;
    println!("device: {} ({})", ctx.report.name, ctx.report.driver);
    if scene.instances.len() > 1 {
        let order = args.instance_order;
        println!(
            "TLAS: {} instances in {} order, {:.4} between consecutive instance centres on average",
            scene.instances.len(),
            order
                .to_possible_value()
                .map_or("?".into(), |v| v.get_name().to_owned()),
            vkrt::render::tlas_order_spread(&scene, order)
        );
    }
    println!("| scene | backend | size | spp | time (s) | Msamples/s | Mrays/s | rays/sample |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut times = Vec::new();
    let mut last_report = None;
    for backend in backends {
        let settings = RenderSettings {
            backend,
            width: args.width,
            height: args.height,
            samples_per_dispatch: args.samples_per_dispatch,
            light_sampler: args.light_sampler,
            ..Default::default()
        };
        let mut tracer = Progressive::new(&ctx, scene_gpu.clone(), &scene.camera, settings)?;
        tracer.render(2, |_| {})?;
        let start = Instant::now();
        let stats = tracer.render(args.spp, |_| {})?;
        let secs = start.elapsed().as_secs_f64();
        println!(
            "| {} | {} | {}x{} | {} | {:.2} | {:.3} | {:.3} | {:.2} |",
            scene.name,
            backend.name(),
            args.width,
            args.height,
            args.spp,
            secs,
            mega_rate(pixels * args.spp as f64, secs),
            mega_rate(stats.rays as f64, secs),
            stats.rays as f64 / (pixels * args.spp as f64)
        );
        times.push((backend, secs));
        last_report = Some((stats, tracer.last_frame_report()));
    }
    if let [(a, ta), (b, tb)] = times[..] {
        println!(
            "{} / {} time ratio: {:.3} ({} is {:.2}x as fast)",
            b.name(),
            a.name(),
            tb / ta,
            b.name(),
            ta / tb
        );
    }
    if let Some((stats, report)) = last_report {
        println!(
            "per frame ({} submissions, {:.1} spp each): {}",
            stats.submissions,
            args.spp as f64 / stats.submissions.max(1) as f64,
            frame_summary(&report)
        );
    }
    if args.raw_rays {
        bench_raw_rays(&args, &ctx, &scene, &scene_gpu, &times)?;
    }
    check_validation(&ctx)
}

/// `--triangle-order`: reorders the scene's triangles (sorted at load in the default order; the
/// upload keeps the one applied here); prints the time it took and how local the order is.
fn apply_triangle_order(scene: &mut Scene, order: TriangleOrder) {
    use vkrt::scene::triangle_order;
    let triangles: usize = (scene.meshes.iter())
        .flat_map(|m| &m.primitives)
        .map(|p| p.indices.len() / 3)
        .sum();
    let start = Instant::now();
    scene.sort_triangles(order);
    let secs = start.elapsed().as_secs_f64();
    let (mut steps, mut pairs) = (0.0, 0usize);
    for p in scene.meshes.iter().flat_map(|m| &m.primitives) {
        let n = (p.indices.len() / 3).saturating_sub(1);
        steps += triangle_order::mean_step(&p.positions, &p.indices) * n as f64;
        pairs += n;
    }
    println!(
        "triangle order: {} over {triangles} triangles, computed in {:.1} ms, {:.5} between consecutive centroids on average",
        order
            .to_possible_value()
            .map_or("?".into(), |v| v.get_name().to_owned()),
        secs * 1e3,
        steps / pairs.max(1) as f64
    );
}

/// `--raw-rays`: per backend, the path tracer's trace pass against the bare replay of its own
/// rays, both timed on the device in the same frames (render/techniques/pathtrace/raw_rays.rs).
fn bench_raw_rays(
    args: &BenchArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    scene_gpu: &Arc<vkrt::render::SceneGpu>,
    backends: &[(Backend, f64)],
) -> anyhow::Result<()> {
    println!();
    let per_frame = args.samples_per_dispatch;
    let frames = args.spp.div_ceil(per_frame);
    println!("traversal ceiling: the path tracer's rays traced again bare, {frames} frames of {per_frame} spp (device time per pass)");
    println!("| scene | backend | size | path tracer Mrays/s | bare Mrays/s | path / bare | rays replayed | bare hits |");
    println!("|---|---|---|---|---|---|---|---|");
    for &(backend, _) in backends {
        let settings = RenderSettings {
            backend,
            width: args.width,
            height: args.height,
            samples_per_dispatch: per_frame,
            light_sampler: args.light_sampler,
            ..Default::default()
        };
        let mut bench = RawRayBench::new(ctx, scene_gpu.clone(), &scene.camera, settings)?;
        let r = bench.measure(frames)?;
        println!(
            "| {} | {} | {}x{} | {:.3} | {:.3} | {:.3} | {:.4} | {:.3} |",
            scene.name,
            backend.name(),
            args.width,
            args.height,
            r.path_rate() * 1e-6,
            r.raw_rate() * 1e-6,
            r.ratio(),
            r.kept(),
            r.raw_hits as f64 / r.raw_rays.max(1) as f64
        );
    }
    Ok(())
}

/// `vkrt bench --mode ao`: the real-time AO frame (G-buffer, rays, filters, resolve; no
/// readback) timed over `--spp` frames after 4 warm-up frames, in four tracing configurations.
fn bench_ao(args: &BenchArgs, ctx: &Arc<Context>, scene: &Scene) -> anyhow::Result<()> {
    let scene_gpu = upload(ctx, scene)?;
    let filter = args.ao_filter;
    println!("device: {} ({})", ctx.report.name, ctx.report.driver);
    println!(
        "| scene | size | filter | tracing | rays/frame | frames | ms/frame | Mrays/s | vs full res |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut full_ms = None;
    for (half_res, interleave) in [(false, false), (true, false), (false, true), (true, true)] {
        let settings = AoSettings {
            width: args.width,
            height: args.height,
            filter,
            half_res,
            interleave,
            ..AoSettings::default()
        };
        let (aw, ah) = settings.ao_size();
        let rays = aw as f64 * ah as f64 / if interleave { 4.0 } else { 1.0 };
        let mut ao = AoSession::new(ctx, scene_gpu.clone(), &scene.camera, settings)?;
        ao.render(4, |_| {})?;
        let start = Instant::now();
        ao.render(args.spp, |_| {})?;
        let secs = start.elapsed().as_secs_f64();
        let ms = secs * 1e3 / args.spp as f64;
        let base = *full_ms.get_or_insert(ms);
        println!(
            "| {} | {}x{} | {} | {} | {:.0} | {} | {:.1} | {:.3} | {:.3} |",
            scene.name,
            args.width,
            args.height,
            filter,
            match (half_res, interleave) {
                (false, false) => "full resolution",
                (true, false) => "half resolution",
                (false, true) => "interleaved",
                (true, true) => "half resolution + interleaved",
            },
            rays,
            args.spp,
            ms,
            mega_rate(rays * args.spp as f64, secs),
            ms / base
        );
    }
    check_validation(ctx)
}
