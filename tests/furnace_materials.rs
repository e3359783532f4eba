//! Rough materials in a furnace, through the real path tracer: a sphere of each material, alone
//! in a uniform environment of radiance 1, seen by an orthographic camera. A convex object sees
//! only the environment, so every pixel converges to the directional albedo of its material at
//! the pixel's view angle, which the independent f64 model (tests/support/material_f64.rs)
//! gives by quadrature; the tolerance comes from the pixels' own measured variance.
//!
//! Geometry. The orthographic camera looks down -Z with ymag 1, so the image is the square
//! [-1, 1]^2 and a ray through (x, y) meets the unit sphere where the normal's z, the cosine of
//! the view angle, is sqrt(1 - x^2 - y^2). camera.glsl jitters each sample uniformly over the
//! pixel (a box filter), so a pixel's expectation is the mean of the albedo over its square,
//! taken here by 6x6 Gauss-Legendre points. Pixels are kept only if their whole square sees the
//! sphere at most MAX_VIEW_DEGREES from the normal: silhouette pixels mix in the environment
//! itself, and towards grazing the tessellation matters (see `SPHERE_LEVELS`).

use crate::common;
use crate::material_f64;

use crate::common::stats::{gamma_q, sidak};
use glam::{Mat4, Vec3, Vec4};
use material_f64 as model;
use std::sync::{Arc, OnceLock};
use std::time::Instant;
use vkrt::render::SceneGpu;
use vkrt::scene::{builtin, Camera, Environment, Instance, Material, Mesh, Projection, Scene};
use vkrt::session::Progressive;

const SIZE: u32 = 48;
/// Independent blocks of BLOCK_SPP samples (disjoint sample indices of one render): the spread
/// of a pixel's block means is its measured variance.
const BLOCKS: u32 = 16;
const BLOCK_SPP: u32 = 4;
/// Icosphere subdivision: 81920 triangles. Vertex normals are the vertices' positions, so the
/// interpolated shading normal is exactly the radial direction of the hit point, which lies
/// inside the unit sphere by the facet's sag, at most ~1e-4 at this level. That tilts the view
/// cosine by about sin^2 / cos x 1e-4 (<= 4e-4 at 75 degrees), and the directions between the
/// shading and the facet's horizon (about 0.01 rad apart) are lost; both shift a pixel by
/// ~1e-4 or less, against per-pixel standard errors of ~1e-2 and a ring's of ~1e-3. Past 75
/// degrees both grow like 1 / cos and a pixel spans many degrees: those pixels are left out.
const SPHERE_LEVELS: u32 = 6;
const MAX_VIEW_DEGREES: f64 = 75.0;
/// Pixels are pooled into rings of equal view-angle width: a ring's summed residual over its
/// summed variance is normal to high accuracy (hundreds of pixels of 64 samples each), while a
/// defect that depends on the view angle cannot cancel between rings. Per-pixel t-scores do not
/// serve: for the roughness-0.05 conductors a pixel's samples are nearly constant but for rare
/// outliers (directions in the lobe's far tail, where the BSDF and environment strategies share
/// the MIS weight), so most pixels' 16 blocks miss them and their variance estimates range from
/// 1e-5 to 2e-2. With the exact model the sum of per-pixel t^2
/// came out twice its null mean there (26 standard deviations over), although the mean squared
/// residual equalled the mean estimated variance (3.72e-5 and 3.76e-5): the pixels are right,
/// their individual variance estimates are not.
const RINGS: usize = 5;
const ROUGHNESS: [f64; 4] = [0.05, 0.3, 0.7, 1.0];
/// Family-wise significance over every ring, channel and material.
const FAMILY_ALPHA: f64 = 0.01;

struct Kind {
    name: &'static str,
    base: [f64; 3],
    metallic: f64,
}

const KINDS: [Kind; 3] = [
    Kind {
        name: "conductor F0 1",
        base: [1.0; 3],
        metallic: 1.0,
    },
    Kind {
        name: "coloured conductor",
        base: [0.95, 0.64, 0.54],
        metallic: 1.0,
    },
    Kind {
        name: "white dielectric ior 1.5",
        base: [1.0; 3],
        metallic: 0.0,
    },
];

fn model_material(kind: &Kind, roughness: f64) -> model::Material {
    model::Material {
        base: kind.base,
        metallic: kind.metallic,
        specular_color: [1.0; 3],
        specular: 1.0,
        roughness,
        ior: 1.5,
    }
}

fn sphere_scene(kind: &Kind, roughness: f64) -> Scene {
    let [r, g, b] = kind.base.map(|c| c as f32);
    let material = Material {
        name: kind.name.into(),
        base_color: Vec4::new(r, g, b, 1.0),
        metallic: kind.metallic as f32,
        roughness: roughness as f32,
        specular: 1.0,
        specular_color: Vec3::ONE,
        ior: 1.5,
        ..Material::default()
    };
    let camera = Camera {
        transform: Mat4::from_translation(Vec3::new(0.0, 0.0, 3.0)),
        projection: Projection::Orthographic { ymag: 1.0 },
    };
    let mut scene = Scene::new(
        "sphere furnace",
        vec![Mesh::single("sphere", builtin::sphere(SPHERE_LEVELS, 0))],
        vec![material],
        vec![Instance {
            mesh: 0,
            transform: Mat4::IDENTITY,
        }],
        camera,
    );
    scene.environment = Environment::Uniform(Vec3::ONE);
    scene
}

// ---------------------------------------------------------------------------------------------
// Rendering

/// Per pixel: the mean of all samples and the variance of that mean, per channel.
struct PixelEstimates {
    mean: Vec<[f64; 3]>,
    var_of_mean: Vec<[f64; 3]>,
}

/// BLOCKS blocks from one path tracer: the running mean after block k and after block k - 1
/// give block k's own mean (as in tests/backends.rs).
fn render_blocks(ctx: &Arc<vkrt::gpu::Context>, scene: &Scene, seed: u32) -> PixelEstimates {
    // Depth 1: the bounce off the sphere and the escape to the environment, all there is.
    let settings = common::settings(SIZE, SIZE, 1, seed);
    let gpu_scene = Arc::new(SceneGpu::upload(ctx, scene).expect("upload"));
    let mut t = Progressive::new(ctx, gpu_scene, &scene.camera, settings).expect("path tracer");
    let pixels = (SIZE * SIZE) as usize;
    let mut blocks: Vec<Vec<[f64; 3]>> = Vec::new();
    let mut previous: Option<Vec<f32>> = None;
    let mut last = Vec::new();
    for k in 1..=BLOCKS {
        let stats = t.render(BLOCK_SPP, |_| {}).expect("render");
        assert_eq!(stats.invalid_samples, 0, "NaN/Inf samples");
        let now = t.read_image().expect("readback");
        let (n, m) = (f64::from(k * BLOCK_SPP), f64::from((k - 1) * BLOCK_SPP));
        let block = (0..pixels)
            .map(|p| {
                [0, 1, 2].map(|c| {
                    let before = previous.as_ref().map_or(0.0, |v| v[4 * p + c] as f64);
                    (n * now[4 * p + c] as f64 - m * before) / f64::from(BLOCK_SPP)
                })
            })
            .collect();
        blocks.push(block);
        last = now.clone();
        previous = Some(now);
    }
    let b = f64::from(BLOCKS);
    let mut out = PixelEstimates {
        mean: Vec::with_capacity(pixels),
        var_of_mean: Vec::with_capacity(pixels),
    };
    for p in 0..pixels {
        // The final image is the mean of all samples; the blocks give its variance.
        out.mean.push([0, 1, 2].map(|c| last[4 * p + c] as f64));
        out.var_of_mean.push([0, 1, 2].map(|c| {
            let mean = blocks.iter().map(|bl| bl[p][c]).sum::<f64>() / b;
            let s2 = blocks
                .iter()
                .map(|bl| (bl[p][c] - mean).powi(2))
                .sum::<f64>()
                / (b - 1.0);
            s2 / b
        }));
    }
    out
}

struct Render {
    kind: usize,
    roughness: f64,
    pixels: PixelEstimates,
}

/// The 12 renders, once per test binary: the test and its planted controls judge the same images.
fn renders(ctx: &Arc<vkrt::gpu::Context>) -> &'static [Render] {
    static RENDERS: OnceLock<Vec<Render>> = OnceLock::new();
    RENDERS.get_or_init(|| {
        let start = Instant::now();
        let mut out = Vec::new();
        for (k, kind) in KINDS.iter().enumerate() {
            for (i, &roughness) in ROUGHNESS.iter().enumerate() {
                let seed = 1300 + 10 * k as u32 + i as u32;
                let pixels = render_blocks(ctx, &sphere_scene(kind, roughness), seed);
                out.push(Render {
                    kind: k,
                    roughness,
                    pixels,
                });
            }
        }
        println!(
            "{} renders of {SIZE}x{SIZE} at {} spp: {:.1} s",
            out.len(),
            BLOCKS * BLOCK_SPP,
            start.elapsed().as_secs_f64()
        );
        out
    })
}

// ---------------------------------------------------------------------------------------------
// Expectation

/// The image-plane square of pixel (column i, row j): rows go down from y = 1.
fn pixel_square(i: u32, j: u32) -> (f64, f64, f64, f64) {
    let w = 2.0 / f64::from(SIZE);
    let x0 = -1.0 + w * f64::from(i);
    let y1 = 1.0 - w * f64::from(j);
    (x0, x0 + w, y1 - w, y1)
}

/// The ring of a kept pixel, or None for a pixel whose square reaches past MAX_VIEW_DEGREES.
fn ring(i: u32, j: u32) -> Option<usize> {
    let (x0, x1, y0, y1) = pixel_square(i, j);
    let r_max = MAX_VIEW_DEGREES.to_radians().sin();
    // The farthest point of a square from the centre is a corner.
    let corner = x0.abs().max(x1.abs()).hypot(y0.abs().max(y1.abs()));
    if corner > r_max {
        return None;
    }
    let r = (0.5 * (x0 + x1)).hypot(0.5 * (y0 + y1));
    let theta = r.asin().to_degrees();
    Some(((theta / MAX_VIEW_DEGREES * RINGS as f64) as usize).min(RINGS - 1))
}

/// The lowest view cosine any kept pixel reaches, with room for the interpolation stencil.
const TABLE_COS_MIN: f64 = 0.24;
const TABLE_NODES: usize = 97;

/// The directional albedo's GGX parts on uniform nodes in cos(view), cubic between nodes.
struct LobeTable {
    nodes: Vec<model::LobeAlbedo>,
}

impl LobeTable {
    fn new(roughness: f64, variant: model::Variant) -> LobeTable {
        let nodes = (0..TABLE_NODES)
            .map(|k| model::lobe_albedo(Self::node_cos(k), model::alpha(roughness), variant))
            .collect();
        LobeTable { nodes }
    }

    fn step() -> f64 {
        (1.0 - TABLE_COS_MIN) / (TABLE_NODES - 1) as f64
    }

    fn node_cos(k: usize) -> f64 {
        TABLE_COS_MIN + Self::step() * k as f64
    }

    /// Four-point Lagrange interpolation (error ~ step^4 |f''''| / 24, below 1e-7 here; the CPU
    /// test checks it against direct quadrature).
    fn at(&self, cos: f64) -> model::LobeAlbedo {
        let t = (cos - TABLE_COS_MIN) / Self::step();
        let k = (t.floor() as isize - 1).clamp(0, TABLE_NODES as isize - 4) as usize;
        let mut out = model::LobeAlbedo {
            e1: 0.0,
            schlick: 0.0,
        };
        for a in 0..4 {
            let mut w = 1.0;
            for b in 0..4 {
                if a != b {
                    w *= (t - (k + b) as f64) / (a as f64 - b as f64);
                }
            }
            out.e1 += w * self.nodes[k + a].e1;
            out.schlick += w * self.nodes[k + a].schlick;
        }
        out
    }
}

/// A pixel's expected value: the material's albedo averaged over the pixel's square.
fn pixel_expectation(
    m: &model::Material,
    table: &LobeTable,
    i: u32,
    j: u32,
    variant: model::Variant,
) -> [f64; 3] {
    const X: [f64; 6] = [
        -0.932_469_514_203_152,
        -0.661_209_386_466_265,
        -0.238_619_186_083_197,
        0.238_619_186_083_197,
        0.661_209_386_466_265,
        0.932_469_514_203_152,
    ];
    const W: [f64; 6] = [
        0.171_324_492_379_170,
        0.360_761_573_048_139,
        0.467_913_934_572_691,
        0.467_913_934_572_691,
        0.360_761_573_048_139,
        0.171_324_492_379_170,
    ];
    let (x0, x1, y0, y1) = pixel_square(i, j);
    let mut sum = [0.0; 3];
    for (xa, wa) in X.iter().zip(W) {
        for (ya, wb) in X.iter().zip(W) {
            let x = 0.5 * (x0 + x1) + 0.5 * (x1 - x0) * xa;
            let y = 0.5 * (y0 + y1) + 0.5 * (y1 - y0) * ya;
            let cos = (1.0 - x * x - y * y).sqrt();
            let e = model::directional_albedo(m, table.at(cos), cos, variant);
            for c in 0..3 {
                sum[c] += 0.25 * wa * wb * e[c];
            }
        }
    }
    sum
}

/// What a pixel is expected to be: the model, or a planted wrong expectation.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Expectation {
    Model(model::Variant),
    /// The model's albedo times a factor.
    Scaled(f64),
}

// ---------------------------------------------------------------------------------------------
// Verdict

struct RingResult {
    kind: usize,
    roughness: f64,
    ring: usize,
    channel: usize,
    pixels: usize,
    mean_residual: f64,
    z: f64,
    p: f64,
}

struct Verdict {
    rings: Vec<RingResult>,
    level: f64,
}

impl Verdict {
    fn rejected(&self) -> Vec<&RingResult> {
        self.rings.iter().filter(|r| r.p < self.level).collect()
    }

    fn print(&self, what: &str) {
        let rejected = self.rejected();
        let worst = self.rings.iter().map(|r| r.z.abs()).fold(0.0, f64::max);
        let chi2: f64 = self.rings.iter().map(|r| r.z * r.z).sum();
        println!(
            "{what}: {} of {} rings rejected at the Sidak level {:.2e} (|z| > {:.2}); largest |z| {worst:.2}; \
             sum of z^2 {chi2:.1} over {} rings",
            rejected.len(),
            self.rings.len(),
            self.level,
            z_for(self.level),
            self.rings.len()
        );
        for (k, kind) in KINDS.iter().enumerate() {
            for &roughness in &ROUGHNESS {
                let zs: Vec<String> = self
                    .rings
                    .iter()
                    .filter(|r| r.kind == k && r.roughness == roughness)
                    .map(|r| format!("{:+.1}", r.z))
                    .collect();
                println!(
                    "  {:26} roughness {roughness:4}: z by ring (RGB) {}",
                    kind.name,
                    zs.join(" ")
                );
            }
        }
        for r in rejected.iter().take(8) {
            println!(
                "  {} roughness {} ring {} (view {:.0}-{:.0} deg) channel {}: {} pixels, mean residual {:+.2e}, z {:+.1}",
                KINDS[r.kind].name,
                r.roughness,
                r.ring,
                r.ring as f64 * MAX_VIEW_DEGREES / RINGS as f64,
                (r.ring + 1) as f64 * MAX_VIEW_DEGREES / RINGS as f64,
                r.channel,
                r.pixels,
                r.mean_residual,
                r.z
            );
        }
    }
}

/// Two-sided normal p-value of z.
fn p_two_sided(z: f64) -> f64 {
    gamma_q(0.5, 0.5 * z * z)
}

/// The |z| whose two-sided p-value is `p` (bisection; for messages).
fn z_for(p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 40.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if p_two_sided(mid) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Per ring and channel of each render: z = sum of (pixel - expected) over the ring's pixels,
/// over the square root of the sum of the pixels' measured variances of their means.
fn judge(renders: &[Render], expectation: Expectation) -> Verdict {
    let variant = match expectation {
        Expectation::Model(v) => v,
        Expectation::Scaled(_) => model::Variant::Exact,
    };
    let scale = match expectation {
        Expectation::Scaled(s) => s,
        Expectation::Model(_) => 1.0,
    };
    let mut tables = Vec::new();
    for &r in &ROUGHNESS {
        tables.push(LobeTable::new(r, variant));
    }
    let mut rings = Vec::new();
    for render in renders {
        let ri = ROUGHNESS
            .iter()
            .position(|&r| r == render.roughness)
            .expect("roughness");
        let m = model_material(&KINDS[render.kind], render.roughness);
        // [ring][channel] = (sum of residuals, sum of variances, pixels)
        let mut acc = vec![[(0.0, 0.0, 0usize); 3]; RINGS];

        for j in 0..SIZE {
            for i in 0..SIZE {
                let Some(k) = ring(i, j) else {
                    continue;
                };
                let want = pixel_expectation(&m, &tables[ri], i, j, variant);
                let p = (j * SIZE + i) as usize;
                for c in 0..3 {
                    let var = render.pixels.var_of_mean[p][c];
                    assert!(
                        var > 0.0,
                        "pixel ({i}, {j}) channel {c} has no measured variance"
                    );
                    let a = &mut acc[k][c];
                    a.0 += render.pixels.mean[p][c] - scale * want[c];

                    a.1 += var;
                    a.2 += 1;
                }
            }
        }
        for (k, per_channel) in acc.iter().enumerate() {
            for (c, &(residual, var, n)) in per_channel.iter().enumerate() {
                let z = residual / var.sqrt();
                rings.push(RingResult {
                    kind: render.kind,
                    roughness: render.roughness,
                    ring: k,
                    channel: c,
                    pixels: n,
                    mean_residual: residual / n as f64,
                    z,
                    p: p_two_sided(z),
                });
            }
        }
    }
    let level = sidak(FAMILY_ALPHA, rings.len());
    Verdict { rings, level }
}

fn gpu_verdict(test: &str, expectation: Expectation) -> Option<Verdict> {
    let gpu = common::gpu(test)?;
    let renders = renders(&gpu.ctx);
    let verdict = judge(renders, expectation);
    verdict.print(&format!("{expectation:?}"));
    Some(verdict)
}

#[test]
fn rough_spheres_in_a_furnace_match_the_model_albedo() {
    let Some(v) = gpu_verdict(
        "rough_spheres_in_a_furnace_match_the_model_albedo",
        Expectation::Model(model::Variant::Exact),
    ) else {
        return;
    };
    assert!(
        v.rejected().is_empty(),
        "{} rings differ from the model's albedo",
        v.rejected().len()
    );
}

#[test]
fn sphere_furnace_rejects_an_albedo_scaled_by_0_98() {
    let Some(v) = gpu_verdict(
        "sphere_furnace_rejects_an_albedo_scaled_by_0_98",
        Expectation::Scaled(0.98),
    ) else {
        return;
    };
    assert!(
        !v.rejected().is_empty(),
        "the furnace accepts an expectation 2% low"
    );
}

#[test]
fn sphere_furnace_rejects_a_model_with_g1_not_g2() {
    let Some(v) = gpu_verdict(
        "sphere_furnace_rejects_a_model_with_g1_not_g2",
        Expectation::Model(model::Variant::G1NotG2),
    ) else {
        return;
    };
    assert!(
        !v.rejected().is_empty(),
        "the furnace accepts the model with G1 in place of G2"
    );
}

// ---------------------------------------------------------------------------------------------
// The model's quadrature (CPU)

#[test]
fn model_albedo_matches_closed_forms() {
    // alpha 1, normal incidence, F = 1: D = 1/pi, G2 = 2 cos_i / (1 + cos_i) with
    // cos_i = cos(2 theta_h) > 0 for theta_h < 45 deg; the integral of 2 cos(2t) tan(t) over
    // [0, pi/4] is 1 - ln 2.
    let e = model::lobe_albedo(1.0, 1.0, model::Variant::Exact);
    let want = 1.0 - 2f64.ln();
    println!("alpha 1, normal: e1 {:.9}, closed form {want:.9}", e.e1);
    assert!((e.e1 - want).abs() < 1e-6, "e1 = {}, want {want}", e.e1);
    // Masking alone at normal incidence is G1 = 1: e1 is the visible solid angle's share, 1/2.
    let g1 = model::lobe_albedo(1.0, 1.0, model::Variant::G1NotG2);
    assert!((g1.e1 - 0.5).abs() < 1e-6, "G1 e1 = {}", g1.e1);
    // A near-mirror lobe reflects G2 of the mirror pair and Schlick at the view angle.
    for cos in [0.3, 0.6, 0.9] {
        let a = model::ALPHA_MIN;
        let e = model::lobe_albedo(cos, a, model::Variant::Exact);
        let (g2, w) = (model::smith_g2(cos, cos, a), (1.0 - cos).powi(5));
        println!(
            "alpha 1e-3, cos {cos}: e1 {:.6} (G2 {g2:.6}), schlick {:.6} ((1-cos)^5 {w:.6})",
            e.e1, e.schlick
        );
        assert!((e.e1 - g2).abs() < 1e-4 && (e.schlick - w).abs() < 1e-4);
    }
}

#[test]
fn model_albedo_is_the_integral_of_eval_and_converged() {
    // The half-vector quadrature against a plain product rule over wi of eval_cos itself (which
    // owns the Jacobian and the mixing), for materials whose lobes are wide enough for it.
    let materials = [
        model_material(&KINDS[1], 0.7),
        model_material(&KINDS[2], 0.5),
        model::Material {
            base: [0.3, 0.6, 0.9],
            metallic: 0.4,
            specular_color: [2.0, 1.0, 0.5],
            specular: 0.7,
            roughness: 0.8,
            ior: 2.2,
        },
    ];
    for m in &materials {
        for cos in [0.25, 0.6, 1.0] {
            let lobe = model::lobe_albedo(cos, model::alpha(m.roughness), model::Variant::Exact);
            let want = model::directional_albedo(m, lobe, cos, model::Variant::Exact);
            let wo = [(1.0 - cos * cos).sqrt(), 0.0, cos];
            let (nt, np) = (600, 600);
            let mut got = [0.0; 3];
            for a in 0..nt {
                let t = (a as f64 + 0.5) / nt as f64 * std::f64::consts::FRAC_PI_2;
                for b in 0..np {
                    let p = (b as f64 + 0.5) / np as f64 * std::f64::consts::TAU;
                    let wi = [t.sin() * p.cos(), t.sin() * p.sin(), t.cos()];
                    let f = model::eval_cos(m, wo, wi, model::Variant::Exact);
                    let d = t.sin() * std::f64::consts::FRAC_PI_2 / nt as f64
                        * std::f64::consts::TAU
                        / np as f64;
                    for c in 0..3 {
                        got[c] += f[c] * d;
                    }
                }
            }
            println!(
                "roughness {} cos {cos}: quadrature {want:.6?}, product rule over wi {got:.6?}",
                m.roughness
            );
            for c in 0..3 {
                // The midpoint rule errs ~1e-5 on these smooth lobes.
                assert!((got[c] - want[c]).abs() < 1e-4, "{got:?} vs {want:?}");
            }
        }
    }
    // Doubling the panels in both variables moves nothing by more than 1e-8, at the extremes
    // of roughness and view the furnaces use (89 degrees included).
    let mut worst = 0.0f64;
    for r in [0.0, 0.05, 0.1, 0.3, 1.0] {
        for cos in [1.0, 0.5, 0.26, 0.0175] {
            for v in [model::Variant::Exact, model::Variant::G1NotG2] {
                let a = model::lobe_albedo(cos, model::alpha(r), v);
                let b = model::lobe_albedo_refined(cos, model::alpha(r), v, 2);
                worst = worst
                    .max((a.e1 - b.e1).abs())
                    .max((a.schlick - b.schlick).abs());
            }
        }
    }
    println!("largest change with twice the panels: {worst:.2e}");
    assert!(worst < 1e-8, "quadrature not converged: {worst:.2e}");
}

#[test]
fn albedo_table_interpolates_to_quadrature_accuracy() {
    let mut worst = 0.0f64;
    for &r in &ROUGHNESS {
        let table = LobeTable::new(r, model::Variant::Exact);
        for k in 0..20 {
            let cos = TABLE_COS_MIN + 0.013 + 0.0371 * k as f64;
            if cos > 1.0 {
                break;
            }
            let direct = model::lobe_albedo(cos, model::alpha(r), model::Variant::Exact);
            let t = table.at(cos);
            worst = worst
                .max((t.e1 - direct.e1).abs())
                .max((t.schlick - direct.schlick).abs());
        }
    }
    println!("largest interpolation error: {worst:.2e}");
    assert!(worst < 1e-6, "table interpolation errs by {worst:.2e}");
}
