//! GPU time per render-graph pass from timestamp queries, on lavapipe with validation (sync
//! validation on: any message fails a test). For the path tracer and the AO renderer: after a
//! render, `pass_times` names every live pass of the last frame's plan (read from its DOT
//! export), in the plan's level order; every time is finite and >= 0, the passes add up to at
//! most the frame total, and the total is > 0 and no more than the wall time of the render.
//! Timing keeps working as plans change size between frames (the path tracer's batches grow,
//! which grows the query pools). `--nocapture` prints the times. A queue without timestamps is a
//! reported skip, except under VKRT_REQUIRE_GPU=1 or CI=true, where it fails.

use crate::common;
use crate::common::strict;

use common::{gpu, settings};
use std::sync::Arc;
use std::time::{Duration, Instant};
use vkrt::gpu::timestamps::TimestampClock;
use vkrt::graph::PassTimes;
use vkrt::render::techniques::ao::{AoFilter, AoSettings};
use vkrt::render::SceneGpu;
use vkrt::scene::builtin;
use vkrt::session::AoSession;
use vkrt::session::Progressive;

/// The live passes of a plan with their levels, from its DOT export (`pass_N` nodes inside
/// the `cluster_level_L` clusters; a label is "name\nkind[\nroot]").
fn live_passes(dot: &str) -> Vec<(usize, String)> {
    let parsed = common::dot::parse(dot);
    parsed
        .nodes
        .iter()
        .filter(|(id, _)| id.starts_with("pass_"))
        .filter_map(|(_, (attrs, cluster))| {
            let level = cluster.as_deref()?.strip_prefix("cluster_level_")?;
            let label = attrs.get("label")?;
            let name = label.split("\\n").next()?.to_string();
            Some((level.parse().ok()?, name))
        })
        .collect()
}

fn check(what: &str, times: &PassTimes, dot: &str, wall: Duration) {
    println!(
        "{what}: frame {}, total {:.3} ms, passes {:.3} ms, wall {:.3} ms",
        times.frame,
        times.total_ms,
        times.passes_ms(),
        wall.as_secs_f64() * 1e3
    );
    for (name, ms) in &times.passes {
        println!("  {name:<24} {ms:9.3} ms");
    }
    // Every live pass, each once, in level order (any order within a level).
    let live = live_passes(dot);
    assert!(!live.is_empty(), "{what}: no live pass in the DOT:\n{dot}");
    let level_of = |name: &str| live.iter().find(|(_, n)| n == name).map(|(l, _)| *l);
    let mut want: Vec<&str> = live.iter().map(|(_, n)| n.as_str()).collect();
    let mut got: Vec<&str> = times.passes.iter().map(|(n, _)| n.as_str()).collect();
    let levels: Vec<Option<usize>> = got.iter().map(|n| level_of(n)).collect();
    assert!(
        levels.windows(2).all(|w| w[0] <= w[1]),
        "{what}: passes not in level order: {got:?} at levels {levels:?}"
    );
    want.sort();
    got.sort();
    assert_eq!(
        got, want,
        "{what}: timed passes differ from the plan's live passes"
    );
    for (name, ms) in &times.passes {
        assert!(
            ms.is_finite() && *ms >= 0.0,
            "{what}: pass '{name}' took {ms} ms"
        );
    }
    assert!(
        times.total_ms.is_finite() && times.total_ms > 0.0,
        "{what}: total {} ms",
        times.total_ms
    );
    // Passes never overlap (each starts when all earlier work finished); 1 us of slack for the
    // rounding of tick conversion.
    assert!(
        times.passes_ms() <= times.total_ms + 1e-3,
        "{what}: passes {} ms > total {} ms",
        times.passes_ms(),
        times.total_ms
    );
    assert!(
        times.total_ms <= wall.as_secs_f64() * 1e3,
        "{what}: GPU total {} ms > wall time {:?}",
        times.total_ms,
        wall
    );
}

fn path_tracer(test: &str, size: u32, calls: &[u32]) {
    let Some(gpu) = gpu(test) else {
        return;
    };
    let supported = TimestampClock::of(&gpu.ctx).is_some();
    let scene = builtin::cornell_box();
    let gpu_scene = Arc::new(SceneGpu::upload(&gpu.ctx, &scene).expect("upload"));
    let mut t = Progressive::new(
        &gpu.ctx,
        gpu_scene,
        &scene.camera,
        settings(size, size, 4, 1),
    )
    .expect("path tracer");
    let mut last_frame = None;
    for (i, &spp) in calls.iter().enumerate() {
        let began = Instant::now();
        t.render(spp, |_| {}).expect("render");
        let wall = began.elapsed();
        let dot = t.graph_dot().expect("a plan");
        let Some(times) = t.pass_times().cloned() else {
            assert!(
                !supported,
                "{test}: the queue has timestamps but no pass times"
            );
            // Lavapipe writes timestamps, so in CI a missing clock is a broken device, not a skip.
            strict::skip_or_fail(test, "the queue writes no timestamps");
            return;
        };
        assert!(
            last_frame < Some(times.frame),
            "{test}: frame {} after {last_frame:?}",
            times.frame
        );
        last_frame = Some(times.frame);
        check(
            &format!("path tracer {size}x{size}, render {i} ({spp} spp)"),
            &times,
            &dot,
            wall,
        );
    }
}

#[test]
fn path_tracer_times_every_pass() {
    // 1 spp is one frame of one dispatch; 64 spp grows the batches (so the plans and the query
    // pools) over several frames.
    path_tracer("path_tracer_times_every_pass", 32, &[1, 64, 1]);
}

#[test]
fn path_tracer_pass_times_at_256() {
    path_tracer("path_tracer_pass_times_at_256", 256, &[4, 4]);
}

fn ao(test: &str, size: u32, filter: AoFilter, frames: &[u32]) {
    let Some(gpu) = gpu(test) else {
        return;
    };
    let supported = TimestampClock::of(&gpu.ctx).is_some();
    let scene = builtin::cornell_box();
    let gpu_scene = Arc::new(SceneGpu::upload(&gpu.ctx, &scene).expect("upload"));
    let s = AoSettings {
        width: size,
        height: size,
        filter,
        ..Default::default()
    };
    let mut ao = AoSession::new(&gpu.ctx, gpu_scene, &scene.camera, s).expect("ao renderer");
    for (i, &n) in frames.iter().enumerate() {
        let began = Instant::now();
        ao.render(n, |_| {}).expect("render");
        let wall = began.elapsed();
        let dot = ao.graph_dot().expect("a plan");
        let Some(times) = ao.pass_times().cloned() else {
            assert!(
                !supported,
                "{test}: the queue has timestamps but no pass times"
            );
            // Lavapipe writes timestamps, so in CI a missing clock is a broken device, not a skip.
            strict::skip_or_fail(test, "the queue writes no timestamps");
            return;
        };
        check(
            &format!("ao {size}x{size} {filter:?}, render {i} ({n} frames)"),
            &times,
            &dot,
            wall,
        );
    }
}

#[test]
fn ao_times_every_pass() {
    ao("ao_times_every_pass", 32, AoFilter::Off, &[1, 3]);
    ao(
        "ao_times_every_pass (full filter)",
        32,
        AoFilter::Full,
        &[3],
    );
}

#[test]
fn ao_pass_times_at_256_full_filter() {
    ao(
        "ao_pass_times_at_256_full_filter",
        256,
        AoFilter::Full,
        &[4, 4],
    );
}
