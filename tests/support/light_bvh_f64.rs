//! An f64 model of light selection, written from pbrt-v4 (`LightBounds::Importance`,
//! `BVHLightSampler::PMF`, 4th edition section 12.6.3) and Cycles' two distance bounds rather
//! than from the GLSL: the
//! probability that each light sampler picks each light at a shading point, over the light
//! set the upload builds (`vkrt::scene::lights::LightSet`: its tree, trails and power weights).
//! tests/light_bvh.rs fits the GLSL's choices against it.

use vkrt::scene::lights::bvh::{LightNode, LEAF};
use vkrt::scene::lights::LightSet;

pub type V = [f64; 3];

fn v(a: glam::Vec3) -> V {
    [a.x as f64, a.y as f64, a.z as f64]
}

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The angle of a cosine, clamped to [0, pi].
fn angle(c: f64) -> f64 {
    c.clamp(-1.0, 1.0).acos()
}

/// The importance of node `node` at point p with normal n, bounded by its nearest and its
/// farthest point (lib/light_bvh.glsl says why), from angles rather than the GLSL's sine-cosine
/// identities: phi / d^2 x cos(max(0, theta_w - theta_o - theta_b)), zero past theta_e,
/// x cos(max(0, theta_i - theta_b)), for d the distance to the box and to its farthest corner.
pub fn importance(node: &LightNode, p: V, n: V) -> [f64; 2] {
    let b = &node.bounds;
    let phi = b.phi as f64;
    if phi <= 0.0 {
        return [0.0; 2];
    }
    let (lo, hi) = (v(b.lo), v(b.hi));
    let pc = [
        0.5 * (lo[0] + hi[0]),
        0.5 * (lo[1] + hi[1]),
        0.5 * (lo[2] + hi[2]),
    ];
    let d = sub(p, pc);
    let dist2 = dot(d, d);
    let diagonal = sub(hi, lo);
    let (mut near2, mut far2) = (0.0, 0.0);
    for k in 0..3 {
        let near = (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0);
        let far = (p[k] - lo[k]).abs().max((p[k] - hi[k]).abs());
        near2 += near * near;
        far2 += far * far;
    }
    let wi = if dist2 > 0.0 {
        let l = dist2.sqrt();
        [d[0] / l, d[1] / l, d[2] / l]
    } else {
        [0.0; 3]
    };
    // The half-angle the box's bounding sphere subtends from p (pi from inside it).
    let r2 = 0.25 * dot(diagonal, diagonal);
    let theta_b = if dist2 > r2 {
        (r2 / dist2).sqrt().asin()
    } else {
        std::f64::consts::PI
    };
    let theta_w = angle(dot(v(b.w), wi));
    let theta_o = angle(b.cos_o as f64);
    let theta_p = (theta_w - theta_o - theta_b).max(0.0);
    if theta_p.cos() <= b.cos_e as f64 {
        return [0.0; 2];
    }
    let theta_i = angle(dot(wi, n).abs());
    let angular = phi * theta_p.cos() * (theta_i - theta_b).max(0.0).cos();
    [angular / near2.max(1e-12), angular / far2.max(1e-12)]
}

/// The share of the first child: the mean of its shares by either bound.
fn first_share(a: [f64; 2], b: [f64; 2]) -> f64 {
    0.5 * (a[0] / (a[0] + b[0]) + a[1] / (a[1] + b[1]))
}

/// The probability that the tree's descent reaches each light at (p, n): one entry per light
/// of the table (0 for lights outside the tree).
pub fn tree_pmfs(set: &LightSet, p: V, n: V) -> Vec<f64> {
    let mut out = vec![0.0; set.len()];
    let nodes = &set.bvh.nodes;
    if nodes[0].child & LEAF != 0 {
        if importance(&nodes[0], p, n)[0] > 0.0 {
            out[(nodes[0].child & !LEAF) as usize] = 1.0;
        }
        return out;
    }
    let mut stack = vec![(0usize, 1.0f64)];
    while let Some((parent, prob)) = stack.pop() {
        let first = nodes[parent].child as usize;
        let ia = importance(&nodes[first], p, n);
        let ib = importance(&nodes[first + 1], p, n);
        // Children of one cone, or of which neither reaches p, by power (lib/light_bvh.glsl's
        // light_children_share).
        let a = if !nodes[parent].by_power && ia[0] + ib[0] > 0.0 {
            first_share(ia, ib)
        } else {
            let (pa, pb) = (
                nodes[first].bounds.phi as f64,
                nodes[first + 1].bounds.phi as f64,
            );
            pa / (pa + pb)
        };
        for (k, share) in [(0, a), (1, 1.0 - a)] {
            let node = &nodes[first + k];
            let q = prob * share;
            if q <= 0.0 {
                continue;
            }
            if node.child & LEAF != 0 {
                out[(node.child & !LEAF) as usize] = q;
            } else {
                stack.push((first + k, q));
            }
        }
    }
    out
}

/// Which sampler, as lib/lights.glsl numbers them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    Bvh,
    Power,
    Uniform,
}

/// Each light's probability of being picked at (p, n) under `mode`.
pub fn pmfs(set: &LightSet, mode: Mode, p: V, n: V) -> Vec<f64> {
    let count = set.len();
    match mode {
        Mode::Uniform => vec![1.0 / count as f64; count],
        Mode::Power => power(set),
        Mode::Bvh => {
            let power = power(set);
            let first = set.infinite_first as usize;
            let tree_share: f64 = power[..first].iter().sum();
            let mut out = tree_pmfs(set, p, n);
            for (i, q) in out.iter_mut().enumerate() {
                *q = if i < first { *q * tree_share } else { power[i] };
            }
            out
        }
    }
}

/// The power sampler's pmf, from the weights the alias table was built on.
fn power(set: &LightSet) -> Vec<f64> {
    let table = set.table.as_ref().expect("the scene emits");
    table.pmf.iter().map(|&p| p as f64).collect()
}
