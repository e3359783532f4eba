//! Analytic scenes with closed-form answers: the furnace and a plane under a square light.

use crate::common;

use common::{assert_converges_to, gpu, render, settings};
use vkrt::scene::builtin;

/// 4.5 standard errors: a false failure about once in 150,000 checks per channel.
const Z: f64 = 4.5;

fn furnace_expected(le: f64, r: f64, depth: u32) -> f64 {
    le * (1.0 - r.powi(depth as i32 + 1)) / (1.0 - r)
}

#[test]
fn furnace_converges_to_the_truncated_series() {
    let Some(gpu) = gpu("furnace_converges_to_the_truncated_series") else {
        return;
    };
    // (emission, albedo, depth): depth 0 is emission alone, so it must be exact; the others
    // exercise NEE + MIS, many bounces and Russian roulette.
    for (le, r, depth, spp) in [
        (1.0f32, 0.5f32, 0u32, 4u32),
        (1.0, 0.5, 3, 64),
        (0.5, 0.8, 16, 64),
    ] {
        let scene = builtin::furnace_sphere(le, r);
        let rgba = render(&gpu.ctx, &scene, settings(32, 32, depth, 7), spp);
        let want = furnace_expected(le as f64, r as f64, depth);
        assert_converges_to(
            &rgba,
            [want; 3],
            Z,
            &format!("furnace Le={le} r={r} depth={depth}"),
        );
    }
}

#[test]
fn plane_under_a_square_light_matches_the_closed_form() {
    let Some(gpu) = gpu("plane_under_a_square_light_matches_the_closed_form") else {
        return;
    };
    // A small light (NEE does the work) and a large one (BSDF sampling finds it often): MIS must
    // combine both without bias.
    for (half, height, radiance, albedo) in
        [(0.05f32, 1.0f32, 50.0f32, 0.8f32), (2.0, 1.0, 2.0, 0.5)]
    {
        let scene = builtin::lit_plane(half, height, radiance, albedo, true);
        let rgba = render(&gpu.ctx, &scene, settings(32, 32, 4, 3), 64);
        let e = builtin::square_light_irradiance(half, height, radiance) as f64;
        let want = albedo as f64 / std::f64::consts::PI * e;
        assert_converges_to(
            &rgba,
            [want; 3],
            Z,
            &format!("lit plane half={half} h={height}"),
        );
    }
}

#[test]
fn emitters_are_one_sided() {
    let Some(gpu) = gpu("emitters_are_one_sided") else {
        return;
    };
    // The same light turned to face away from the plane lights nothing, by either strategy.
    let scene = builtin::lit_plane(0.5, 1.0, 10.0, 0.8, false);
    let rgba = render(&gpu.ctx, &scene, settings(16, 16, 4, 3), 16);
    let max = rgba
        .chunks_exact(4)
        .flat_map(|p| p[..3].iter().copied())
        .fold(0.0f32, f32::max);
    assert_eq!(max, 0.0, "a back-facing emitter lit the plane");
    // And facing it, it does.
    let scene = builtin::lit_plane(0.5, 1.0, 10.0, 0.8, true);
    let rgba = render(&gpu.ctx, &scene, settings(16, 16, 4, 3), 4);
    assert!(rgba.chunks_exact(4).all(|p| p[0] > 0.0));
}

#[test]
fn vertex_colours_multiply_the_albedo() {
    let Some(gpu) = gpu("vertex_colours_multiply_the_albedo") else {
        return;
    };
    // The furnace with a white base and COLOR_0 = c on every vertex: albedo c per channel, so
    // each channel converges to its own series (the emission is not tinted). c is what the GPU
    // sees: 16-bit unorm.
    let c = [0.9f32, 0.5, 0.2];
    let mut scene = builtin::furnace_sphere(1.0, 1.0);
    let prim = &mut scene.meshes[0].primitives[0];
    prim.colors = vec![glam::Vec4::new(c[0], c[1], c[2], 1.0); prim.positions.len()];
    let depth = 8;
    let rgba = render(&gpu.ctx, &scene, settings(32, 32, depth, 3), 64);
    let want = c.map(|x| {
        let q = (x as f64 * 65535.0).round() / 65535.0;
        furnace_expected(1.0, q, depth)
    });
    assert_converges_to(&rgba, want, Z, "furnace with vertex colours");
}
