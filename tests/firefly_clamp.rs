//! The firefly clamp (`--clamp L`, `RenderSettings::clamp`): each accepted sample is scaled
//! so its largest component is at most L, keeping its hue, and nothing else changes.
//!
//! At one sample per pixel and one sample per dispatch, a pixel is one path's sample, and the
//! same seed draws the same path with and without the clamp. So per pixel the clamped image must
//! equal the unclamped one scaled by min(1, L / max component), in a scene where unclamped
//! samples do exceed L (the Cornell box's light and its caustic-free but bright first bounces).
//! The same comparison must reject a per-channel clamp (which bleaches colours) and no clamp.

use crate::common;

use common::{gpu, render};
use vkrt::scene::builtin;
use vkrt::session::RenderSettings;

const L: f32 = 0.4;

fn settings(clamp: Option<f32>, spp_per_dispatch: u32) -> RenderSettings {
    RenderSettings {
        clamp,
        samples_per_dispatch: spp_per_dispatch,
        ..common::settings(32, 32, 6, 21)
    }
}

/// The clamp as specified: the sample scaled so its largest component is at most L.
fn clamp_sample(c: [f32; 3]) -> [f32; 3] {
    let m = c[0].max(c[1]).max(c[2]);
    if m > L {
        c.map(|v| v * (L / m))
    } else {
        c
    }
}

/// The wrong clamp that the test must tell apart: each channel cut at L on its own.
fn clamp_channels(c: [f32; 3]) -> [f32; 3] {
    c.map(|v| v.min(L))
}

/// Pixels whose clamped value is not `expect(unclamped)` within float32 rounding.
fn mismatches(unclamped: &[f32], clamped: &[f32], expect: fn([f32; 3]) -> [f32; 3]) -> usize {
    unclamped
        .chunks_exact(4)
        .zip(clamped.chunks_exact(4))
        .filter(|(u, c)| {
            let want = expect([u[0], u[1], u[2]]);
            (0..3).any(|k| (c[k] - want[k]).abs() > 1e-5 * want[k].abs().max(1.0))
        })
        .count()
}

#[test]
fn no_clamped_sample_exceeds_the_limit_and_hue_is_kept() {
    let Some(gpu) = gpu("no_clamped_sample_exceeds_the_limit_and_hue_is_kept") else {
        return;
    };
    let scene = builtin::cornell_box();
    let unclamped = render(&gpu.ctx, &scene, settings(None, 1), 1);
    let clamped = render(&gpu.ctx, &scene, settings(Some(L), 1), 1);
    let max = |img: &[f32]| {
        img.chunks_exact(4)
            .map(|p| p[0].max(p[1]).max(p[2]))
            .fold(0.0f32, f32::max)
    };
    let above = unclamped
        .chunks_exact(4)
        .filter(|p| p[0].max(p[1]).max(p[2]) > L)
        .count();
    let coloured_above = unclamped
        .chunks_exact(4)
        .filter(|p| p[0].max(p[1]).max(p[2]) > L && p[0].min(p[1]).min(p[2]) < 0.9 * L)
        .count();
    println!(
        "unclamped: max {:.3}, {above} of {} samples above L = {L} ({coloured_above} of them coloured); clamped: max {:.4}",
        max(&unclamped),
        unclamped.len() / 4,
        max(&clamped)
    );
    // The scene must be one where the clamp has work to do, on coloured samples too.
    assert!(
        above >= 20,
        "only {above} samples exceed L: the scene tests nothing"
    );
    assert!(
        coloured_above >= 5,
        "only {coloured_above} coloured samples exceed L"
    );
    assert!(
        max(&clamped) <= L * (1.0 + 1e-6),
        "a clamped sample reaches {} > {L}",
        max(&clamped)
    );
    let wrong = mismatches(&unclamped, &clamped, clamp_sample);
    assert_eq!(
        wrong, 0,
        "{wrong} pixels are not the unclamped sample scaled to L"
    );
    // Negative controls, the same images: a per-channel clamp and no clamp both disagree.
    let per_channel = mismatches(&unclamped, &clamped, clamp_channels);
    let none = mismatches(&unclamped, &clamped, |c| c);
    println!("a per-channel clamp would differ at {per_channel} pixels, no clamp at {none}");
    assert!(per_channel >= 5, "the test cannot tell a per-channel clamp");
    assert_eq!(
        none, above,
        "no clamp must differ exactly where samples exceed L"
    );
}

#[test]
fn with_several_samples_a_dispatch_each_sample_is_clamped_not_their_sum() {
    let Some(gpu) = gpu("with_several_samples_a_dispatch_each_sample_is_clamped_not_their_sum")
    else {
        return;
    };
    // Sample k of a pixel draws the same path however the samples are batched into dispatches,
    // so 8 samples in one dispatch must give the mean of the same 8 clamped samples as 8
    // dispatches of one: a clamp applied to the dispatch's sum (or mean) would not.
    let scene = builtin::cornell_box();
    let batched = render(&gpu.ctx, &scene, settings(Some(L), 8), 8);
    let single = render(&gpu.ctx, &scene, settings(Some(L), 1), 8);
    let unclamped = render(&gpu.ctx, &scene, settings(None, 8), 8);
    let differ = |a: &[f32], b: &[f32]| {
        a.iter()
            .zip(b)
            .filter(|(x, y)| (*x - *y).abs() > 1e-5 * x.abs().max(1.0))
            .count()
    };
    let (same, control) = (differ(&batched, &single), differ(&batched, &unclamped));
    println!("8 samples a dispatch vs 1: {same} values differ; vs unclamped: {control}");
    assert_eq!(
        same, 0,
        "batching samples into one dispatch changes the clamped image"
    );
    assert!(
        control >= 20,
        "the clamp changed only {control} values: nothing was tested"
    );
}
