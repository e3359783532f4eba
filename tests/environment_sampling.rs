//! Environment-map importance sampling (lib/environment.glsl), tested for what it is for: that
//! it draws the distribution it claims, and that drawing it pays.
//!
//! - Chi-square: directions drawn by the GLSL env_sample itself (shaders_glsl/tests/
//!   env_sampling.comp, with the scene's own set 0: frame constants and alias table) are binned in
//!   the map's (u, v) and fitted against the map's pdf computed here in f64 from the texels alone
//!   (luminance x sin(theta) at each texel's centre, interpolated bilinearly as the radiance is,
//!   normalised over the sphere with the equirectangular Jacobian d(omega) = 2 pi^2 sin(theta)
//!   du dv), never from the alias table.
//!   1e6 samples, bins expected under 5 pooled, significance 0.01 Sidak-corrected over the fits
//!   that must pass (DESIGN.md). Per sample, env_pdf at the drawn direction must equal that pdf.
//!   Planted samplers the same fit must reject: weights without sin(theta) (a table built from
//!   luminance alone, run through the real GLSL sampler), the sampler of an unfiltered map (uniform
//!   within its texel: it never lands beside a black texel where the filtered map is lit), a
//!   fallback to the uniform sphere, and the rotation applied with the wrong sign.
//! - Lookup: camera rays through both backends see the map bilinearly filtered (an f64 model over
//!   each pixel), across the u seam and up to the clamped zenith; a planted nearest-texel lookup
//!   must fail the same bound.
//! - Variance: a Lambert floor under a map with a small bright sun and a dim sky, one bounce. The
//!   real path tracer (NEE with the map's sampler + MIS) must have a per-sample variance far below
//!   BSDF sampling alone, and a planted uniform-sphere env sampler must fail the same bound. All
//!   unbiased variants must agree with the closed-form irradiance; a planted wrong rotation sign
//!   (a sampler whose pdf no longer describes its samples) must fail that mean check.

use crate::common;

use crate::common::compute::dispatch_with_sets;
use crate::common::stats::{chi_square_p, sidak};
use ash::vk;
use common::{gpu, luminance_blocks, settings};
use glam::{Mat4, Vec2, Vec3};
use std::f64::consts::PI;
use std::sync::{Arc, OnceLock};
use std::time::Instant;
use vkrt::gpu::descriptors::{write_named, Descriptor, DescriptorSet};
use vkrt::gpu::memory::{upload_buffer, Buffer, Location};
use vkrt::gpu::pipeline::ComputePipeline;
use vkrt::gpu::Context;
use vkrt::render::gpu_types::GpuEnvTexel;
use vkrt::render::{Backend, SceneGpu};
use vkrt::scene::environment::EnvironmentMap;
use vkrt::scene::lights::AliasTable;
use vkrt::scene::{Camera, Environment, Instance, Material, Mesh, Primitive, Scene};
use vkrt::session::RenderSettings;
use vkrt::shaders::{
    Shader, TESTS_ENV_SAMPLING_BOX_COMP, TESTS_ENV_SAMPLING_COMP,
    TESTS_ENV_SAMPLING_ROTATION_SIGN_COMP, TESTS_ENV_SAMPLING_UNIFORM_COMP,
    TESTS_TRACE_BSDF_ONLY_RGEN, TESTS_TRACE_ENV_NEAREST_RGEN, TESTS_TRACE_ENV_ROTATION_SIGN_RGEN,
    TESTS_TRACE_UNIFORM_ENV_RGEN,
};

// ---------------------------------------------------------------------------------------------
// The chi-square fit

const N: u32 = 1_000_000;
/// Bins per texel along each axis: within a texel the sampler must follow the interpolated pdf
/// too (each bin is a quarter texel, where it is bilinear).
const SUB: usize = 2;
/// A rotation that is not a multiple of a texel's width, so a wrong sign cannot land on the grid.
const ROTATION: f32 = 1.0;
/// The fits that must pass (rotation 0 and ROTATION), for the Sidak correction.
const FITS: usize = 2;

/// Rec. 709 luminance, the weight the sampler is specified to follow.
fn luminance(c: Vec3) -> f64 {
    0.2126 * c.x as f64 + 0.7152 * c.y as f64 + 0.0722 * c.z as f64
}

/// 32x16, strongly non-uniform and without symmetry under any turn about +Y: a sky brightening
/// along u and towards the zenith, a bright 2-texel spot, a 6x4 black patch (between its texels'
/// centres the filtered map and the pdf are exactly 0, so nothing may land there; its rim is
/// black texels but filtered from the lit ones beside it, so it must be sampled) and a dim
/// coloured ground.
fn chi_square_map(rotation: f32) -> EnvironmentMap {
    let (w, h) = (32u32, 16u32);
    let mut texels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let t = if (x, y) == (9, 5) {
                Vec3::new(60.0, 50.0, 40.0)
            } else if (x, y) == (10, 5) {
                Vec3::new(20.0, 15.0, 10.0)
            } else if (19..25).contains(&x) && (2..6).contains(&y) {
                Vec3::ZERO
            } else if y >= h / 2 {
                Vec3::new(0.06, 0.05, 0.04)
            } else {
                Vec3::new(0.2, 0.3, 0.7)
                    * (0.2 + 2.0 * x as f32 / w as f32)
                    * (2.0 - y as f32 / 8.0)
            };
            texels.push(t);
        }
    }
    EnvironmentMap {
        name: "chi-square".into(),
        width: w,
        height: h,
        texels,
        rotation,
    }
}

/// The map's pdf, written from its definition: each texel weighs luminance x sin(theta at its
/// centre), and the density in (u, v) is those weights interpolated between texel centres as
/// the radiance is ([`bilinear`]). In solid angle it is that over Z sin(theta), with Z = sum of
/// weights x 2 pi^2 / (W H), the integral of the per-(u, v) density over the sphere under
/// d(omega) = 2 pi^2 sin(theta) du dv (interpolation keeps the mean).
struct MapPdf {
    width: usize,
    height: usize,
    rotation: f64,
    weights: Vec<f64>,
    z: f64,
}

impl MapPdf {
    fn new(map: &EnvironmentMap) -> MapPdf {
        let (width, height) = (map.width as usize, map.height as usize);
        let mut weights = Vec::with_capacity(width * height);
        for y in 0..height {
            let sin_theta = (PI * (y as f64 + 0.5) / height as f64).sin();
            for x in 0..width {
                weights.push(luminance(map.texels[y * width + x]) * sin_theta);
            }
        }
        let z = weights.iter().sum::<f64>() * 2.0 * PI * PI / (width * height) as f64;
        MapPdf {
            width,
            height,
            rotation: map.rotation as f64,
            weights,
            z,
        }
    }

    /// The map's (u, v) of a world direction: u = 0.5 + (atan2(x, -z) + rotation) / 2 pi,
    /// v = acos(y) / pi (the module comment of src/scene/environment.rs).
    fn uv(&self, d: [f64; 3]) -> (f64, f64) {
        let u = (0.5 + (d[0].atan2(-d[2]) + self.rotation) / (2.0 * PI)).rem_euclid(1.0);
        let v = d[1].clamp(-1.0, 1.0).acos() / PI;
        (u, v)
    }

    fn texel(&self, u: f64, v: f64) -> usize {
        let x = ((u * self.width as f64) as usize).min(self.width - 1);
        let y = ((v * self.height as f64) as usize).min(self.height - 1);
        y * self.width + x
    }

    /// Solid-angle density at (u, v), at polar angle sin(theta).
    fn pdf(&self, u: f64, v: f64, sin_theta: f64) -> f64 {
        bilinear(self.width, self.height, u, v, |t| self.weights[t]) / (self.z * sin_theta)
    }

    /// The bin of SUB x SUB per texel that (u, v) falls in.
    fn bin(&self, u: f64, v: f64) -> usize {
        let (bw, bh) = (self.width * SUB, self.height * SUB);
        let x = ((u * bw as f64) as usize).min(bw - 1);
        let y = ((v * bh as f64) as usize).min(bh - 1);
        y * bw + x
    }

    /// Each bin's probability: the solid-angle pdf times the Jacobian, integrated over the bin.
    /// The sin(theta) of the Jacobian cancels the pdf's, leaving the interpolated weight x
    /// 2 pi^2 / Z over the bin. A bin is a quarter of a texel, where the interpolation is
    /// bilinear (it bends only on lines through texel centres), so its mean over the bin is its
    /// value at the bin's centre.
    fn bin_probabilities(&self) -> Vec<f64> {
        let (bw, bh) = (self.width * SUB, self.height * SUB);
        let area = 1.0 / (bw * bh) as f64;
        (0..bw * bh)
            .map(|b| {
                let u = ((b % bw) as f64 + 0.5) / bw as f64;
                let v = ((b / bw) as f64 + 0.5) / bh as f64;
                let w = bilinear(self.width, self.height, u, v, |t| self.weights[t]);
                w * 2.0 * PI * PI / self.z * area
            })
            .collect()
    }
}

/// Which sampler draws.
#[derive(Clone, Copy, Debug, PartialEq)]
enum EnvSampler {
    /// The renderer's: env_sample over the alias table the scene uploads.
    Renderer,
    /// Planted: the real GLSL sampler over a table whose weights forgot sin(theta).
    NoSinTheta,
    /// Planted: uniform within the texel it picks, as for an unfiltered map.
    Box,
    /// Planted: env_sample and env_pdf of a map fall back to the uniform sphere.
    UniformFallback,
    /// Planted: env_sample turns the map by -rotation instead of +rotation.
    RotationSign,
}

impl EnvSampler {
    fn shader(self) -> &'static Shader {
        match self {
            EnvSampler::Renderer | EnvSampler::NoSinTheta => &TESTS_ENV_SAMPLING_COMP,
            EnvSampler::Box => &TESTS_ENV_SAMPLING_BOX_COMP,
            EnvSampler::UniformFallback => &TESTS_ENV_SAMPLING_UNIFORM_COMP,
            EnvSampler::RotationSign => &TESTS_ENV_SAMPLING_ROTATION_SIGN_COMP,
        }
    }
}

/// The table a planted "forgot sin(theta)" weighting would build: luminance alone.
fn table_without_sin_theta(map: &EnvironmentMap) -> Vec<GpuEnvTexel> {
    let weights: Vec<f32> = map.texels.iter().map(|&t| luminance(t) as f32).collect();
    let table = AliasTable::new(&weights).expect("the map has light");
    (0..table.len())
        .map(|i| GpuEnvTexel {
            prob: table.prob[i],
            alias: table.alias[i],
            pmf: table.pmf[i],
            pad: 0.0,
        })
        .collect()
}

/// A quad for the scene the map is uploaded with (the upload wants geometry).
fn floor(half: f32) -> Primitive {
    Primitive {
        positions: vec![
            Vec3::new(-half, 0.0, -half),
            Vec3::new(half, 0.0, -half),
            Vec3::new(half, 0.0, half),
            Vec3::new(-half, 0.0, half),
        ],
        uv0: vec![Vec2::ZERO; 4],
        // Counter-clockwise seen from +Y: it faces up.
        indices: vec![0, 3, 2, 0, 2, 1],
        material: 0,
        ..Primitive::default()
    }
}

/// A 20 m Lambert floor (specular 0) seen straight down through a 0.5 degree camera: every pixel
/// sees a point near the origin with the whole upper hemisphere of `map` above it.
fn floor_scene(map: EnvironmentMap, albedo: f32) -> Scene {
    let mut scene = Scene::new(
        "env-lit floor",
        vec![Mesh::single("floor", floor(10.0))],
        vec![Material::diffuse("floor", Vec3::splat(albedo))],
        vec![Instance {
            mesh: 0,
            transform: Mat4::IDENTITY,
        }],
        Camera::look_at(Vec3::new(0.0, 0.5, 0.0), Vec3::ZERO, 0.5f32.to_radians()),
    );
    scene.environment = Environment::Map(map);
    scene
}

/// One draw: direction, the pdf env_sample returned, env_pdf evaluated at the direction.
struct Draw {
    d: [f32; 3],
    pdf_sampled: f32,
    pdf_evaluated: f32,
}

/// Runs `N` invocations of the sampler's shader against the scene's own set 0.
fn draw(ctx: &Arc<Context>, map: &EnvironmentMap, sampler: EnvSampler, seed: u32) -> Vec<Draw> {
    let scene = SceneGpu::upload(ctx, &floor_scene(map.clone(), 0.5)).expect("upload");
    let shader = sampler.shader();
    let pipeline =
        ComputePipeline::new(ctx, shader.spirv, &shader.layout, shader.path).expect("pipeline");
    let planted_table = (sampler == EnvSampler::NoSinTheta).then(|| {
        upload_buffer(
            ctx,
            &table_without_sin_theta(map),
            vk::BufferUsageFlags::STORAGE_BUFFER,
            "planted env table",
        )
        .expect("planted table")
    });
    // The scene's own set-0 bindings as far as the shader keeps them (all but the bindless
    // textures), with the planted table in place of the scene's where there is one.
    let reflected = &pipeline.layout.reflected;
    let set0: Vec<(&str, Descriptor)> = scene
        .set0_descriptors()
        .into_iter()
        .filter(|(n, _)| reflected.binding_by_name(n).is_some())
        .map(|(n, d)| match (&planted_table, n) {
            (Some(t), "EnvDistribution") => (n, Descriptor::StorageBuffer(t.descriptor())),
            _ => (n, d),
        })
        .collect();
    assert!(
        set0.iter().any(|(n, _)| *n == "EnvDistribution")
            && set0.iter().any(|(n, _)| *n == "frame"),
        "the sampler shader must read the scene's frame constants and alias table"
    );
    let scene_set =
        DescriptorSet::new(ctx, &pipeline.layout, 0, "env sampling scene set").expect("set 0");
    write_named(
        ctx,
        &pipeline.layout,
        0,
        scene_set.raw,
        "env sampling",
        &set0,
    )
    .expect("write 0");
    let records = Buffer::new(
        ctx,
        N as u64 * 32,
        vk::BufferUsageFlags::STORAGE_BUFFER,
        Location::Readback,
        "env sampling records",
    )
    .expect("records");
    let pass_set =
        DescriptorSet::new(ctx, &pipeline.layout, 2, "env sampling records").expect("set 2");
    pass_set.write_buffer(0, &records).expect("write 2");
    let words = [N, seed, 0];
    dispatch_with_sets(
        ctx,
        &pipeline,
        &[&scene_set, &pass_set],
        bytemuck::cast_slice(&words),
        N.div_ceil(64),
    );
    let flat: Vec<[f32; 4]> = records.read(0, 2 * N as usize).expect("read");
    flat.chunks_exact(2)
        .map(|r| Draw {
            d: [r[0][0], r[0][1], r[0][2]],
            pdf_sampled: r[0][3],
            pdf_evaluated: r[1][0],
        })
        .collect()
}

/// What one fit found.
#[derive(Debug)]
struct Fit {
    p: f64,
    /// Samples whose env_pdf differs from the independent pdf beyond f32 accuracy.
    pdf_mismatches: usize,
    /// Samples whose env_sample pdf is not bit-equal to env_pdf at the same direction.
    sample_pdf_differs: usize,
    /// Samples in black texels (the filter lights their rims from the texels beside them).
    rim: usize,
}

/// Relative f32 accuracy of env_pdf at a direction with cos(theta) = y: the shader's sin(theta)
/// = sqrt(1 - y y) loses about 6e-8 / sin^2(theta) relative to the rounding of y y near the
/// poles; elsewhere a few ulp of atan, acos and the f32 pmf (1e-5 covers them with margin).
fn pdf_tolerance(sin2_theta: f64) -> f64 {
    1e-5 + 2e-7 / sin2_theta
}

/// How env_pdf at one drawn direction compares with the independent pdf.
#[derive(Clone, Copy, Debug, PartialEq)]
enum PdfCheck {
    /// The pdf at the direction, within f32 accuracy; the error over the tolerance.
    Agrees(f64),
    /// Within the pdf's range over directions less than NEAR texel widths away.
    Near,
    Differs,
}

/// Texel widths within which env_pdf may have read the pdf: the shader maps the direction back
/// with f32 atan and acos, which Vulkan lets be far less exact than the rest (lavapipe's are off by
/// up to 3e-4 texel widths here, measured), and where the interpolated pdf falls steeply (towards
/// 0 beside the black patch) that is more than f32 accuracy. 1e-3 leaves a margin of 3.
const NEAR: f64 = 1e-3;

fn check_pdf(pdf: &MapPdf, d: [f64; 3], gpu_pdf: f64) -> PdfCheck {
    let (u, v) = pdf.uv(d);
    let sin2 = (1.0 - d[1] * d[1]).max(1e-30);
    let sin_theta = sin2.sqrt();
    let tolerance = pdf_tolerance(sin2);
    let want = pdf.pdf(u, v, sin_theta);
    let error = if want == 0.0 {
        // Where the filtered map is black: only an exact 0 agrees.
        if gpu_pdf == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    } else {
        (gpu_pdf - want).abs() / want / tolerance
    };
    if error <= 1.0 {
        return PdfCheck::Agrees(error);
    }
    // The interpolation is bilinear between lines through texel centres, so over a small box its
    // extremes lie on the corners of the pieces those lines cut it into: the box's corners, and
    // the lines' crossings of its edges and of each other.
    let stops = |c: f64, n: usize| {
        let d = NEAR / n as f64;
        let mut at = vec![c - d, c + d];
        let centre = ((c * n as f64 - 0.5).round() + 0.5) / n as f64;
        if (centre - c).abs() < d {
            at.push(centre);
        }
        at
    };
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for uu in stops(u, pdf.width) {
        for vv in stops(v, pdf.height) {
            let p = pdf.pdf(uu.rem_euclid(1.0), vv.clamp(0.0, 1.0), sin_theta);
            (lo, hi) = (lo.min(p), hi.max(p));
        }
    }
    if gpu_pdf >= lo * (1.0 - tolerance) && gpu_pdf <= hi * (1.0 + tolerance) {
        PdfCheck::Near
    } else {
        PdfCheck::Differs
    }
}

fn fit(ctx: &Arc<Context>, rotation: f32, sampler: EnvSampler) -> Fit {
    let started = Instant::now();
    let map = chi_square_map(rotation);
    let pdf = MapPdf::new(&map);
    let draws = draw(ctx, &map, sampler, 17 + rotation.to_bits() % 1000);
    let mut observed = vec![0u64; pdf.width * pdf.height * SUB * SUB];
    let (mut pdf_mismatches, mut sample_pdf_differs, mut near, mut worst) = (0, 0, 0, 0.0f64);
    let mut rim = 0;
    for s in &draws {
        let d = s.d.map(f64::from);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let d = d.map(|c| c / len);
        let (u, v) = pdf.uv(d);
        observed[pdf.bin(u, v)] += 1;
        rim += usize::from(pdf.weights[pdf.texel(u, v)] == 0.0);
        if s.pdf_sampled.to_bits() != s.pdf_evaluated.to_bits() {
            sample_pdf_differs += 1;
        }
        match check_pdf(&pdf, d, s.pdf_evaluated as f64) {
            PdfCheck::Agrees(e) => worst = worst.max(e),
            PdfCheck::Near => near += 1,
            PdfCheck::Differs => {
                pdf_mismatches += 1;
                if pdf_mismatches <= 3 {
                    let (u, v) = pdf.uv(d);
                    let sin_theta = (1.0 - d[1] * d[1]).sqrt();
                    println!(
                        "env_pdf {} at {d:?} (u {u}, v {v}, texel {} x {} y): model {}",
                        s.pdf_evaluated,
                        u * pdf.width as f64,
                        v * pdf.height as f64,
                        pdf.pdf(u, v, sin_theta)
                    );
                }
            }
        }
    }
    let expected: Vec<f64> = pdf
        .bin_probabilities()
        .iter()
        .map(|p| p * N as f64)
        .collect();
    let p = chi_square_p(&observed, &expected);
    let out = Fit {
        p,
        pdf_mismatches,
        sample_pdf_differs,
        rim,
    };
    println!(
        "{sampler:?}, rotation {rotation}: chi-square p = {p:.3e}, {pdf_mismatches} env_pdf mismatches, \
         {near} within {NEAR} texels, worst error {worst:.2} x the tolerance elsewhere, \
         {sample_pdf_differs} sampled pdfs != env_pdf, {rim} in black texels, {:.1} s",
        started.elapsed().as_secs_f64()
    );
    out
}

fn fit_significance() -> f64 {
    sidak(0.01, FITS)
}

#[test]
fn env_sample_follows_the_maps_pdf() {
    let Some(gpu) = gpu("env_sample_follows_the_maps_pdf") else {
        return;
    };
    // The uploaded alias table is not the reference, but it must reproduce the reference pmf
    // (f32 normalisation: 1e-5 relative).
    let map = chi_square_map(0.0);
    let pdf = MapPdf::new(&map);
    let total: f64 = pdf.weights.iter().sum();
    let table = map.distribution().expect("table");
    for (i, (&got, &w)) in table.pmf.iter().zip(&pdf.weights).enumerate() {
        let want = w / total;
        assert!(
            (got as f64 - want).abs() <= 1e-5 * want + 1e-12,
            "texel {i}: table pmf {got} vs {want}"
        );
    }
    let level = fit_significance();
    for rotation in [0.0, ROTATION] {
        let f = fit(&gpu.ctx, rotation, EnvSampler::Renderer);
        assert!(
            f.p >= level,
            "rotation {rotation}: env_sample does not follow the map's pdf (p = {:.3e} < {level:.3e})",
            f.p
        );
        assert_eq!(
            f.pdf_mismatches, 0,
            "rotation {rotation}: env_pdf differs from the map's pdf"
        );
        assert_eq!(
            f.sample_pdf_differs, 0,
            "rotation {rotation}: env_sample's pdf is not env_pdf"
        );
        // The black patch's rim gets about 0.8% of the draws: the sampler reaches wherever the
        // filtered map is lit (the chi-square says in the right proportion).
        assert!(
            f.rim > 1000,
            "rotation {rotation}: {} draws in black texels",
            f.rim
        );
    }
}

#[test]
fn a_sampler_without_sin_theta_is_rejected() {
    let Some(gpu) = gpu("a_sampler_without_sin_theta_is_rejected") else {
        return;
    };
    let f = fit(&gpu.ctx, 0.0, EnvSampler::NoSinTheta);
    assert!(
        f.p < fit_significance(),
        "p = {:.3e}: a table without sin(theta) passed",
        f.p
    );
    // Its env_pdf follows its own table, so the per-sample check sees it too.
    assert!(f.pdf_mismatches > (N / 2) as usize, "{f:?}");
}

#[test]
fn a_sampler_of_the_unfiltered_map_is_rejected() {
    let Some(gpu) = gpu("a_sampler_of_the_unfiltered_map_is_rejected") else {
        return;
    };
    let f = fit(&gpu.ctx, 0.0, EnvSampler::Box);
    assert!(
        f.p < fit_significance(),
        "p = {:.3e}: the unfiltered map's sampler passed",
        f.p
    );
    assert_eq!(f.rim, 0, "{f:?}");
}

#[test]
fn a_sampler_falling_back_to_uniform_is_rejected() {
    let Some(gpu) = gpu("a_sampler_falling_back_to_uniform_is_rejected") else {
        return;
    };
    let f = fit(&gpu.ctx, 0.0, EnvSampler::UniformFallback);
    assert!(
        f.p < fit_significance(),
        "p = {:.3e}: a uniform sampler passed",
        f.p
    );
    assert!(f.pdf_mismatches > (N / 2) as usize, "{f:?}");
}

#[test]
fn a_sampler_rotating_the_wrong_way_is_rejected() {
    let Some(gpu) = gpu("a_sampler_rotating_the_wrong_way_is_rejected") else {
        return;
    };
    // env_pdf reads the map the right way round, so only the distribution of the draws shows it.
    let f = fit(&gpu.ctx, ROTATION, EnvSampler::RotationSign);
    assert!(
        f.p < fit_significance(),
        "p = {:.3e}: a wrong rotation sign passed",
        f.p
    );
}

// ---------------------------------------------------------------------------------------------
// The variance test

const ALBEDO: f32 = 0.8;
const BLOCKS: u32 = 16;
const SPP: u32 = 32;
const PIXELS: u32 = 32;
/// 4.5 standard errors for the means: a false failure about once in 150,000 checks.
const Z: f64 = 4.5;
/// Light sampling must cut the per-sample variance of BSDF sampling alone below this fraction.
/// Cosine sampling finds the sun with probability Omega cos(theta) / pi = 0.6% per sample, so its
/// variance is about albedo^2 L_sun^2 x 0.006; the map's sampler picks the sun's texel two thirds
/// of the time, and a uniform-sphere sampler only Omega / 4 pi = 0.24% of the time, which MIS can
/// barely add to what cosine sampling already finds. Measured on lavapipe (seed 23, 16 x 32 spp,
/// 32x32 pixels): the renderer 0.0033, the planted uniform sphere 0.81. The bound sits at their
/// geometric mean (0.052): 15x above the one, 16x below the other, where the ratio's own
/// sampling error is a few percent (the baseline sees about 3,000 sun hits).
const VARIANCE_RATIO_BOUND: f64 = 0.05;

/// 32x16: a dim sky (blue, brightening along u), a dim ground and a one-texel sun 39 degrees
/// above the horizon that gives about three quarters of the floor's irradiance from 0.24% of the
/// sphere (0.03 sr).
fn sun_map(rotation: f32) -> EnvironmentMap {
    let (w, h) = (32u32, 16u32);
    let mut texels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            texels.push(if (x, y) == (20, 4) {
                Vec3::new(220.0, 200.0, 170.0)
            } else if y >= h / 2 {
                Vec3::splat(0.05)
            } else {
                Vec3::new(0.3, 0.45, 0.8) * (0.5 + x as f32 / w as f32)
            });
        }
    }
    EnvironmentMap {
        name: "sun".into(),
        width: w,
        height: h,
        texels,
        rotation,
    }
}

/// Luminance leaving a Lambert floor of `albedo` (facing +Y) under `map`, filtered as the shader
/// reads it: albedo / pi x the integral over the upper hemisphere of L cos(theta) d(omega), with
/// d(omega) = 2 pi^2 sin(theta) du dv. Over a whole turn in u the filtered map's mean at v is the
/// blend of its two nearest rows' means (each row's interpolation repeats), so only v needs
/// quadrature: midpoint, 1024 steps a row (the blend bends only at row centres, on step edges).
/// A turn about +Y changes nothing.
fn floor_luminance(map: &EnvironmentMap, albedo: f64) -> f64 {
    let (w, h) = (map.width as usize, map.height as usize);
    let rows: Vec<f64> = (0..h)
        .map(|y| {
            (0..w)
                .map(|x| luminance(map.texels[y * w + x]))
                .sum::<f64>()
                / w as f64
        })
        .collect();
    const STEPS: usize = 1024;
    let dv = 1.0 / (h * STEPS) as f64;
    let mut e = 0.0;
    for k in 0..h * STEPS / 2 {
        let v = (k as f64 + 0.5) * dv;
        let p = v * h as f64 - 0.5;
        let (y0, a) = (p.floor(), p - p.floor());
        let row = |y: f64| rows[y.clamp(0.0, h as f64 - 1.0) as usize];
        let l = (1.0 - a) * row(y0) + a * row(y0 + 1.0);
        let theta = PI * v;
        e += l * theta.cos() * 2.0 * PI * PI * theta.sin() * dv;
    }
    albedo / PI * e
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Integrator {
    /// The renderer's pipeline backend: NEE over the map's sampler + MIS.
    Renderer,
    /// BSDF sampling alone (tests/trace_bsdf_only.rgen).
    BsdfOnly,
    /// Planted: NEE with the map sampled as the uniform sphere.
    UniformEnv,
    /// Planted: NEE whose sampler turns the map the wrong way.
    RotationSign,
}

impl Integrator {
    fn raygen(self) -> Option<&'static Shader> {
        match self {
            Integrator::Renderer => None,
            Integrator::BsdfOnly => Some(&TESTS_TRACE_BSDF_ONLY_RGEN),
            Integrator::UniformEnv => Some(&TESTS_TRACE_UNIFORM_ENV_RGEN),
            Integrator::RotationSign => Some(&TESTS_TRACE_ENV_ROTATION_SIGN_RGEN),
        }
    }
}

/// What BLOCKS x PIXELS^2 independent block means of SPP samples say about one integrator.
#[derive(Debug)]
struct Estimate {
    mean: f64,
    /// Standard error of `mean`.
    se: f64,
    /// Per-sample variance of a pixel's luminance: each pixel's variance over its blocks,
    /// averaged over pixels, times SPP.
    variance: f64,
}

/// BLOCKS independent blocks of SPP samples per pixel (common::luminance_blocks) from one
/// integrator, summarised.
fn estimate(ctx: &Arc<Context>, scene: &Scene, integrator: Integrator) -> Estimate {
    let started = Instant::now();
    let s = RenderSettings {
        backend: Backend::Pipeline,
        raygen_override: integrator.raygen(),
        ..settings(PIXELS, PIXELS, 1, 23)
    };
    let pixels = (PIXELS * PIXELS) as usize;
    let blocks = luminance_blocks(ctx, scene, s, BLOCKS, SPP);
    let b = BLOCKS as f64;
    let mut grand = 0.0;
    let mut block_variance = 0.0;
    for p in 0..pixels {
        let mean = blocks.iter().map(|r| r[p]).sum::<f64>() / b;
        block_variance += blocks.iter().map(|r| (r[p] - mean).powi(2)).sum::<f64>() / (b - 1.0);
        grand += mean;
    }
    grand /= pixels as f64;
    block_variance /= pixels as f64;
    let e = Estimate {
        mean: grand,
        se: (block_variance / (b * pixels as f64)).sqrt(),
        variance: block_variance * SPP as f64,
    };
    println!(
        "{integrator:?}: mean {:.5} (se {:.1e}), per-sample variance {:.4}, {:.1} s to build and render",
        e.mean,
        e.se,
        e.variance,
        started.elapsed().as_secs_f64()
    );
    e
}

/// The per-sample variance of `integrator` over that of BSDF sampling alone, on the sun-lit floor
/// with the map turned by `rotation`; asserts both means match the closed form.
fn variance_ratio(ctx: &Arc<Context>, integrator: Integrator, rotation: f32) -> f64 {
    let scene = floor_scene(sun_map(rotation), ALBEDO);
    let want = floor_luminance(&sun_map(rotation), ALBEDO as f64);
    // The baseline is the same for every test that compares with it (same scene and seed), and a
    // ray-tracing pipeline costs lavapipe tens of seconds to compile cold: measure it once.
    static BSDF_ONLY: OnceLock<Estimate> = OnceLock::new();
    let bsdf = BSDF_ONLY.get_or_init(|| estimate(ctx, &scene, Integrator::BsdfOnly));
    let light = estimate(ctx, &scene, integrator);
    for (what, e) in [("BSDF sampling", bsdf), ("light sampling", &light)] {
        let z = (e.mean - want) / e.se;
        println!(
            "{what}: mean {:.5} vs closed form {want:.5}: z = {z:.2}",
            e.mean
        );
        assert!(
            z.abs() <= Z,
            "{what} ({integrator:?}) is biased: z = {z:.2}"
        );
    }
    let ratio = light.variance / bsdf.variance;
    println!(
        "{integrator:?}: variance ratio to BSDF sampling {ratio:.4} (bound {VARIANCE_RATIO_BOUND})"
    );
    ratio
}

#[test]
fn light_sampling_beats_bsdf_sampling() {
    let Some(gpu) = gpu("light_sampling_beats_bsdf_sampling") else {
        return;
    };
    let ratio = variance_ratio(&gpu.ctx, Integrator::Renderer, ROTATION);
    assert!(
        ratio < VARIANCE_RATIO_BOUND,
        "light sampling's variance is {ratio:.3} of BSDF sampling's, bound {VARIANCE_RATIO_BOUND}"
    );
}

#[test]
fn a_uniform_env_sampler_fails_the_variance_bound() {
    let Some(gpu) = gpu("a_uniform_env_sampler_fails_the_variance_bound") else {
        return;
    };
    // Unbiased (the means are asserted inside), so only the variance can tell.
    let ratio = variance_ratio(&gpu.ctx, Integrator::UniformEnv, ROTATION);
    assert!(
        ratio >= VARIANCE_RATIO_BOUND,
        "a uniform-sphere env sampler passed the variance bound: ratio {ratio:.3}"
    );
}

#[test]
fn a_sampler_rotating_the_wrong_way_fails_the_mean_check() {
    let Some(gpu) = gpu("a_sampler_rotating_the_wrong_way_fails_the_mean_check") else {
        return;
    };
    let map = sun_map(ROTATION);
    let want = floor_luminance(&map, ALBEDO as f64);
    let e = estimate(
        &gpu.ctx,
        &floor_scene(map, ALBEDO),
        Integrator::RotationSign,
    );
    let z = (e.mean - want) / e.se;
    println!(
        "wrong rotation sign: mean {:.5} vs closed form {want:.5}: z = {z:.2}",
        e.mean
    );
    assert!(
        z.abs() > Z,
        "a sampler turning the map the wrong way passed the mean check (z = {z:.2})"
    );
}

// ---------------------------------------------------------------------------------------------
// The lookup

/// A W x H grid of values (`value(y * W + x)`) at (u, v), in f64 from the definition of the
/// filter: bilinear between the four nearest texel centres (at ((x + 1/2) / W, (y + 1/2) / H)),
/// repeating in u and clamped in v.
fn bilinear(w: usize, h: usize, u: f64, v: f64, value: impl Fn(usize) -> f64) -> f64 {
    let (px, py) = (u * w as f64 - 0.5, v * h as f64 - 0.5);
    let (x0, y0) = (px.floor(), py.floor());
    let (ax, ay) = (px - x0, py - y0);
    let at = |x: f64, y: f64| {
        let x = x.rem_euclid(w as f64) as usize;
        let y = y.clamp(0.0, h as f64 - 1.0) as usize;
        value(y * w + x)
    };
    (1.0 - ay) * ((1.0 - ax) * at(x0, y0) + ax * at(x0 + 1.0, y0))
        + ay * ((1.0 - ax) * at(x0, y0 + 1.0) + ax * at(x0 + 1.0, y0 + 1.0))
}

/// The map's filtered radiance at (u, v).
fn bilinear_f64(map: &EnvironmentMap, u: f64, v: f64) -> [f64; 3] {
    let (w, h) = (map.width as usize, map.height as usize);
    [0, 1, 2].map(|c| bilinear(w, h, u, v, |t| map.texels[t][c] as f64))
}

/// 8x4 texels of unrelated colours in [0, 1]: every edge between texels is a step.
fn patchwork_map(rotation: f32) -> EnvironmentMap {
    let mut state = 0x5eed_u64;
    let mut rng = || common::lcg(&mut state);
    let texels = (0..32).map(|_| Vec3::new(rng(), rng(), rng())).collect();
    EnvironmentMap {
        name: "patchwork".into(),
        width: 8,
        height: 4,
        texels,
        rotation,
    }
}

const SKY_PIXELS: u32 = 24;
const SKY_SPP: u32 = 64;

/// The largest difference, over pixels and channels, between what camera rays saw of the
/// patchwork sky (through the seam at u = 0 and up to the zenith, where v clamps) and the mean of
/// the f64 bilinear map over each pixel (8x8 points), with the tolerance for that pixel.
fn sky_error(ctx: &Arc<Context>, backend: Backend, raygen: Option<&'static Shader>) -> f64 {
    let map = patchwork_map(0.3);
    let mut scene = floor_scene(map.clone(), 0.5);
    // Looking towards +Z (the map's seam) 50 degrees up with an 80-degree field: the floor is
    // out of sight and the top rows of the image reach the zenith.
    let up = 50f64.to_radians().tan() as f32;
    scene.camera = Camera::look_at(
        Vec3::new(0.0, 0.5, 0.0),
        Vec3::new(0.0, 0.5 + up, 1.0),
        80f32.to_radians(),
    );
    let s = RenderSettings {
        backend,
        raygen_override: raygen,
        ..settings(SKY_PIXELS, SKY_PIXELS, 1, 5)
    };
    let rgba = common::render(ctx, &scene, s, SKY_SPP);
    let r = scene.camera.transform;
    let t = (40f64.to_radians()).tan();
    let n = SKY_PIXELS as f64;
    let rotation = map.rotation as f64;
    const SUB: usize = 8;
    let mut worst = 0.0f64;
    for j in 0..SKY_PIXELS as usize {
        for i in 0..SKY_PIXELS as usize {
            let mut want = [0.0; 3];
            for (sy, sx) in (0..SUB * SUB).map(|k| (k / SUB, k % SUB)) {
                let ndc_x = (i as f64 + (sx as f64 + 0.5) / SUB as f64) / n * 2.0 - 1.0;
                let ndc_y = (j as f64 + (sy as f64 + 0.5) / SUB as f64) / n * 2.0 - 1.0;
                let local = Vec3::new((ndc_x * t) as f32, (-ndc_y * t) as f32, -1.0);
                let d = r.transform_vector3(local).normalize().as_dvec3();
                let u = (0.5 + (d.x.atan2(-d.z) + rotation) / (2.0 * PI)).rem_euclid(1.0);
                let v = d.y.clamp(-1.0, 1.0).acos() / PI;
                let l = bilinear_f64(&map, u, v);
                for c in 0..3 {
                    want[c] += l[c] / (SUB * SUB) as f64;
                }
            }
            let p = (j * SKY_PIXELS as usize + i) * 4;
            for c in 0..3 {
                worst = worst.max((rgba[p + c] as f64 - want[c]).abs());
            }
        }
    }
    println!(
        "{backend:?}, planted {}: worst pixel error {worst:.4}",
        raygen.is_some()
    );
    worst
}

/// Within a pixel the map varies by a few percent of its range (a pixel spans 3.3 degrees, a
/// texel 45); 64 jittered samples average it to well under 1%. A nearest-texel lookup is off by
/// up to a texel's whole step (about 0.5 here).
const SKY_TOLERANCE: f64 = 0.02;

#[test]
fn camera_rays_see_the_map_filtered_bilinearly() {
    let Some(gpu) = gpu("camera_rays_see_the_map_filtered_bilinearly") else {
        return;
    };
    for backend in [Backend::Query, Backend::Pipeline] {
        let e = sky_error(&gpu.ctx, backend, None);
        assert!(e < SKY_TOLERANCE, "{backend:?}: the sky is off by {e:.4}");
    }
}

#[test]
fn a_nearest_texel_lookup_is_rejected() {
    let Some(gpu) = gpu("a_nearest_texel_lookup_is_rejected") else {
        return;
    };
    let e = sky_error(
        &gpu.ctx,
        Backend::Pipeline,
        Some(&TESTS_TRACE_ENV_NEAREST_RGEN),
    );
    assert!(
        e >= SKY_TOLERANCE,
        "a nearest-texel sky passed: off by {e:.4}"
    );
}
