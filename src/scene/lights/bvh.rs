//! A BVH over the local lights (emissive triangles, point and spot lights) after pbrt-v4's
//! `BVHLightSampler`: each node keeps its lights' power, bounds and orientation cone, and the
//! path tracer (shaders_glsl/lib/light_bvh.glsl) descends it from a shading point, choosing each
//! child in proportion to its importance there. A light's selection probability is the product
//! of the choices along its trail of child bits, so the pmf that MIS evaluates at a light a BSDF
//! ray hit is exactly what sampling used. Infinite lights (directional, the environment) stay
//! outside the tree (lib/lights.glsl picks among them by power).
//!
//! This module builds the tree only; the importance lives in GLSL, and its f64 model in
//! tests/support/light_bvh_f64.rs.

use glam::Vec3;

use super::triangles::LightTriangle;
use crate::scene::{PunctualKind, PunctualLight};

/// Bounds of a set of lights (pbrt-v4's `LightBounds`): where they are, how much they emit, and
/// in which directions. `cos_o` bounds the emitters' normals' spread around `w`; `cos_e` how far
/// past that spread the emission reaches (pi/2 for a Lambertian emitter).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightBounds {
    pub lo: Vec3,
    pub hi: Vec3,
    pub phi: f32,
    pub w: Vec3,
    pub cos_o: f32,
    pub cos_e: f32,
}

impl LightBounds {
    /// What nothing emits: the union's identity.
    pub const NONE: LightBounds = LightBounds {
        lo: Vec3::ZERO,
        hi: Vec3::ZERO,
        phi: 0.0,
        w: Vec3::Z,
        cos_o: 1.0,
        cos_e: 1.0,
    };

    /// A one-sided Lambertian triangle: its normal alone, emitting up to pi/2 past it.
    pub fn triangle(t: &LightTriangle) -> LightBounds {
        LightBounds {
            lo: t.p0.min(t.p1).min(t.p2),
            hi: t.p0.max(t.p1).max(t.p2),
            phi: t.power(),
            w: t.normal(),
            cos_o: 1.0,
            cos_e: 0.0,
        }
    }

    /// A point or spot light of luminous intensity `i` (None for a directional light). As in
    /// pbrt-v4 a spot's power counts the whole sphere: its cone (full intensity inside the inner
    /// angle, falling off to the outer) is the orientation bound's to express, not the power's.
    pub fn punctual(l: &PunctualLight, i: f32) -> Option<LightBounds> {
        let phi = 4.0 * std::f32::consts::PI * i;
        let (w, cos_o, cos_e) = match l.kind {
            PunctualKind::Point => (Vec3::Z, -1.0, 0.0),
            PunctualKind::Spot {
                inner_cone,
                outer_cone,
            } => (
                l.direction.normalize_or_zero(),
                inner_cone.cos(),
                (outer_cone - inner_cone).max(0.0).cos(),
            ),
            PunctualKind::Directional => return None,
        };
        Some(LightBounds {
            lo: l.position,
            hi: l.position,
            phi,
            w,
            cos_o,
            cos_e,
        })
    }

    /// The union of two bounds; the cone is the smallest one around both (pbrt-v4's
    /// `DirectionCone Union`).
    pub fn union(&self, o: &LightBounds) -> LightBounds {
        if self.phi <= 0.0 {
            return *o;
        }
        if o.phi <= 0.0 {
            return *self;
        }
        let (w, cos_o) = cone_union(self.w, self.cos_o, o.w, o.cos_o);
        LightBounds {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
            phi: self.phi + o.phi,
            w,
            cos_o,
            cos_e: self.cos_e.min(o.cos_e),
        }
    }

    pub fn centre(&self) -> Vec3 {
        0.5 * (self.lo + self.hi)
    }
}

/// The smallest cone around two cones (axis, cosine of the half-angle); the whole sphere is
/// cos -1.
fn cone_union(wa: Vec3, cos_a: f32, wb: Vec3, cos_b: f32) -> (Vec3, f32) {
    use std::f32::consts::PI;
    let theta_a = cos_a.clamp(-1.0, 1.0).acos();
    let theta_b = cos_b.clamp(-1.0, 1.0).acos();
    let theta_d = wa.dot(wb).clamp(-1.0, 1.0).acos();
    if (theta_d + theta_b).min(PI) <= theta_a {
        return (wa, cos_a);
    }
    if (theta_d + theta_a).min(PI) <= theta_b {
        return (wb, cos_b);
    }
    let theta_o = 0.5 * (theta_a + theta_d + theta_b);
    if theta_o >= PI {
        return (wa, -1.0);
    }
    // Turn wa towards wb until the cone's edge reaches a's far edge.
    let axis = wa.cross(wb);
    if axis.length_squared() == 0.0 {
        return (wa, -1.0);
    }
    let w = glam::Quat::from_axis_angle(axis.normalize(), theta_o - theta_a) * wa;
    (w.normalize(), theta_o.cos())
}

/// Set in `LightNode::child` of a leaf, over its light's index.
pub const LEAF: u32 = 1 << 31;

/// One node: its lights' bounds, and for an interior node its first child (the second is the
/// next node), for a leaf `LEAF | light`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightNode {
    pub bounds: LightBounds,
    pub child: u32,
    /// An interior node whose children are two lights that touch and emit in one cone (a
    /// quad's two triangles): the descent splits it by power alone. Their importances differ
    /// only by how far each part of one flat emitter is, which matters only close to it, and
    /// skipping that arithmetic is what keeps a scene lit by one quad (the Cornell box) as fast
    /// as power sampling. Lights apart, or nodes of several, keep their importance.
    pub by_power: bool,
}

/// The tree over a list of lights' bounds. `nodes[0]` is the root; without lights it is a leaf
/// of no power. `trails[i]` is light i's path from the root: bit k set where step k goes to the
/// second child (0 for a light left out of the tree, whose pmf is 0).
#[derive(Clone, Debug)]
pub struct LightBvh {
    pub nodes: Vec<LightNode>,
    pub trails: Vec<u64>,
}

/// Deepest a trail may go (a u64 holds it; the GPU keeps it as two u32 words).
pub const MAX_DEPTH: u32 = 64;

/// Buckets per axis of the binned split search (pbrt-v4's 12).
const BUCKETS: usize = 12;

impl LightBvh {
    /// Builds the tree top-down, one light per leaf, splitting each range where pbrt-v4's
    /// surface area orientation heuristic is least over 12 buckets of its lights' centres on
    /// each axis (`split_cost`), and at the middle of the count where no bucket boundary splits
    /// it or where the heuristic's tree could grow deeper than a trail holds. Each level costs
    /// O(n) (binning and partitioning), so the build is O(n log n) in time for the trees the
    /// heuristic makes, and O(n) in memory (2n - 1 nodes). Lights of zero power are left out.
    pub fn build(lights: &[LightBounds]) -> LightBvh {
        assert!(
            lights.len() < LEAF as usize,
            "a light index must leave the leaf bit free"
        );
        let mut bvh = LightBvh {
            nodes: vec![LightNode {
                bounds: LightBounds::NONE,
                child: LEAF,
                by_power: false,
            }],
            trails: vec![0; lights.len()],
        };
        let mut order: Vec<u32> = (0..lights.len() as u32)
            .filter(|&i| lights[i as usize].phi > 0.0)
            .collect();
        if !order.is_empty() {
            bvh.nodes.reserve(2 * order.len() - 2);
            let centres: Vec<Vec3> = lights.iter().map(LightBounds::centre).collect();
            bvh.build_range(lights, &centres, &mut order, 0, 0, 0);
        }
        bvh
    }

    fn build_range(
        &mut self,
        lights: &[LightBounds],
        centres: &[Vec3],
        range: &mut [u32],
        slot: usize,
        trail: u64,
        depth: u32,
    ) -> LightBounds {
        if let [light] = *range {
            let bounds = lights[light as usize];
            self.nodes[slot] = LightNode {
                bounds,
                child: LEAF | light,
                by_power: false,
            };
            self.trails[light as usize] = trail;
            return bounds;
        }
        // Room for a balanced tree below this node keeps every trail within MAX_DEPTH bits.
        let balanced_depth = usize::BITS - (range.len() - 1).leading_zeros();
        let mid = match depth + balanced_depth + 1 < MAX_DEPTH {
            true => split(lights, centres, range),
            false => None,
        }
        .unwrap_or_else(|| {
            let mid = range.len() / 2;
            let axis = centre_bounds(centres, range).1.max_position();
            range.select_nth_unstable_by(mid, |&a, &b| {
                centres[a as usize][axis].total_cmp(&centres[b as usize][axis])
            });
            mid
        });
        let first = self.nodes.len();
        self.nodes.extend([self.nodes[0]; 2]);
        let (left, right) = range.split_at_mut(mid);
        let a = self.build_range(lights, centres, left, first, trail, depth + 1);
        let b = self.build_range(
            lights,
            centres,
            right,
            first + 1,
            trail | (1 << depth),
            depth + 1,
        );
        let bounds = a.union(&b);
        // One cone up to rounding (a quad's two triangles' normals differ in their last bits),
        // two leaves, and boxes that touch.
        let leaves = range.len() == 2;
        let touch = a.lo.cmple(b.hi + 1e-6).all() && b.lo.cmple(a.hi + 1e-6).all();
        let same_cone = a.w.dot(b.w) >= 1.0 - 1e-6
            && (a.cos_o - b.cos_o).abs() <= 1e-6
            && (a.cos_e - b.cos_e).abs() <= 1e-6;
        self.nodes[slot] = LightNode {
            bounds,
            child: first as u32,
            by_power: leaves && touch && same_cone,
        };
        bounds
    }
}

/// The low corner and the extent of the lights' centres.
fn centre_bounds(centres: &[Vec3], range: &[u32]) -> (Vec3, Vec3) {
    let (lo, hi) = range.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &i| (lo.min(centres[i as usize]), hi.max(centres[i as usize])),
    );
    (lo, hi - lo)
}

/// pbrt-v4's `EvaluateCost`: power x the orientation cone's measure x the box's surface area,
/// times how much longer the node's longest side is than the split axis (`kr`), which favours
/// cutting long boxes across.
fn split_cost(b: &LightBounds, kr: f32) -> f32 {
    use std::f32::consts::PI;
    if b.phi <= 0.0 {
        return 0.0;
    }
    let theta_o = b.cos_o.clamp(-1.0, 1.0).acos();
    let theta_e = b.cos_e.clamp(-1.0, 1.0).acos();
    let theta_w = (theta_o + theta_e).min(PI);
    let sin_o = (1.0 - b.cos_o * b.cos_o).max(0.0).sqrt();
    let m_omega = 2.0 * PI * (1.0 - b.cos_o)
        + PI / 2.0
            * (2.0 * theta_w * sin_o - (theta_o - 2.0 * theta_w).cos() - 2.0 * theta_o * sin_o
                + b.cos_o);
    let d = b.hi - b.lo;
    let area = 2.0 * (d.x * d.y + d.y * d.z + d.z * d.x);
    b.phi * m_omega * kr * area
}

/// Partitions `range` at the bucket boundary of least `split_cost` over the three axes, and
/// returns where the second part starts; None where no boundary separates the centres.
fn split(lights: &[LightBounds], centres: &[Vec3], range: &mut [u32]) -> Option<usize> {
    let (lo, extent) = centre_bounds(centres, range);
    // The node's box alone (its cone is not needed here, and a fold of cone unions over the
    // range would cost as much as one axis's binning).
    let (node_lo, node_hi) = range.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &i| (lo.min(lights[i as usize].lo), hi.max(lights[i as usize].hi)),
    );
    let diagonal = node_hi - node_lo;
    let bucket = |i: u32, axis: usize| -> usize {
        let t = (centres[i as usize][axis] - lo[axis]) / extent[axis];
        ((t * BUCKETS as f32) as usize).min(BUCKETS - 1)
    };
    let mut best: Option<(f32, usize, usize)> = None;
    for axis in 0..3 {
        // Centres that coincide along this axis (or a NaN extent) give no boundary to cut at.
        if extent[axis].is_nan() || extent[axis] <= 0.0 {
            continue;
        }
        let mut buckets = [LightBounds::NONE; BUCKETS];
        for &i in range.iter() {
            let b = &mut buckets[bucket(i, axis)];
            *b = b.union(&lights[i as usize]);
        }
        let kr = if diagonal[axis] > 0.0 {
            diagonal.max_element() / diagonal[axis]
        } else {
            1.0
        };
        // below[k] bounds buckets 0..=k; the sweep from the top pairs it with k+1..
        let mut below = [LightBounds::NONE; BUCKETS];
        let mut acc = LightBounds::NONE;
        for k in 0..BUCKETS {
            acc = acc.union(&buckets[k]);
            below[k] = acc;
        }
        let mut above = LightBounds::NONE;
        for k in (0..BUCKETS - 1).rev() {
            above = above.union(&buckets[k + 1]);
            if below[k].phi <= 0.0 || above.phi <= 0.0 {
                continue;
            }
            let cost = split_cost(&below[k], kr) + split_cost(&above, kr);
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, k));
            }
        }
    }
    let (_, axis, k) = best?;
    let mut mid = 0;
    for j in 0..range.len() {
        if bucket(range[j], axis) <= k {
            range.swap(j, mid);
            mid += 1;
        }
    }
    (mid > 0 && mid < range.len()).then_some(mid)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(s: &mut u64) -> f32 {
        *s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*s >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Small boxes of varied power and orientation, a few of no power.
    fn lights(n: usize, s: &mut u64) -> Vec<LightBounds> {
        (0..n)
            .map(|i| {
                let c = Vec3::new(lcg(s) * 10.0, 3.0 + lcg(s), lcg(s) * 10.0);
                let w = Vec3::new(lcg(s) - 0.5, -1.0, lcg(s) - 0.5).normalize();
                LightBounds {
                    lo: c - Vec3::splat(0.05),
                    hi: c + Vec3::splat(0.05),
                    phi: if i % 17 == 3 { 0.0 } else { 0.1 + lcg(s) * 5.0 },
                    w,
                    cos_o: 0.9 + 0.1 * lcg(s),
                    cos_e: lcg(s) * 0.5,
                }
            })
            .collect()
    }

    /// The angle between two unit vectors, robust near 0.
    fn angle(a: Vec3, b: Vec3) -> f32 {
        2.0 * ((a - b).length() * 0.5).clamp(0.0, 1.0).asin()
    }

    /// Every node bounds its children: box, power, the cone (with f32 slack) and cos_e.
    fn check_node(bvh: &LightBvh, lights: &[LightBounds], i: usize, trail: u64, depth: u32) {
        let node = bvh.nodes[i];
        assert!(depth < MAX_DEPTH);
        if node.child & LEAF != 0 {
            let light = (node.child & !LEAF) as usize;
            assert_eq!(node.bounds, lights[light]);
            assert_eq!(bvh.trails[light], trail, "light {light}'s trail");
            return;
        }
        let c = node.child as usize;
        let mut phi = 0.0;
        for k in 0..2 {
            let b = bvh.nodes[c + k].bounds;
            phi += b.phi;
            assert!(node.bounds.lo.cmple(b.lo).all() && node.bounds.hi.cmpge(b.hi).all());
            assert!(node.bounds.cos_e <= b.cos_e);
            if node.bounds.cos_o > -1.0 {
                let theta_o = node.bounds.cos_o.acos();
                let theta = angle(node.bounds.w, b.w) + b.cos_o.clamp(-1.0, 1.0).acos();
                assert!(
                    theta <= theta_o + 1e-4,
                    "node {i}: cone {theta_o} misses a child's {theta}"
                );
            }
            check_node(bvh, lights, c + k, trail | ((k as u64) << depth), depth + 1);
        }
        assert!((phi - node.bounds.phi).abs() <= 1e-5 * phi);
    }

    #[test]
    fn nodes_bound_their_children_and_trails_lead_to_their_leaves() {
        let mut s = 7;
        for n in [1, 2, 3, 200, 1000] {
            let l = lights(n, &mut s);
            let bvh = LightBvh::build(&l);
            let live = l.iter().filter(|b| b.phi > 0.0).count();
            assert_eq!(bvh.nodes.len(), (2 * live).max(2) - 1, "{n} lights");
            check_node(&bvh, &l, 0, 0, 0);
            let leaves = bvh.nodes.iter().filter(|n| n.child & LEAF != 0).count();
            assert_eq!(leaves, live.max(1));
        }
    }

    #[test]
    fn a_tree_the_heuristic_would_make_deep_keeps_its_trails_within_64_bits() {
        // Each light twice as far out as the last: the cheapest split peels one light off.
        let l: Vec<LightBounds> = (0..300)
            .map(|i| {
                let c = Vec3::new(1.3f32.powi(i), 0.0, 0.0);
                LightBounds {
                    lo: c,
                    hi: c,
                    phi: 1.0,
                    w: Vec3::Z,
                    cos_o: -1.0,
                    cos_e: 0.0,
                }
            })
            .collect();
        let bvh = LightBvh::build(&l);
        check_node(&bvh, &l, 0, 0, 0);
        // Past 32 levels (the GPU's second trail word is used) and stopped short of 64.
        let deepest = bvh.trails.iter().map(|t| 64 - t.leading_zeros()).max();
        assert!(
            deepest.is_some_and(|d| d > 32 && d <= MAX_DEPTH),
            "{deepest:?}"
        );
    }

    #[test]
    fn only_two_touching_lights_of_one_cone_split_by_power() {
        let panel = |x: f32| LightBounds {
            lo: Vec3::new(x, 2.0, 0.0),
            hi: Vec3::new(x + 1.0, 2.0, 1.0),
            phi: 1.0,
            w: Vec3::NEG_Y,
            cos_o: 1.0,
            cos_e: 0.0,
        };
        // A quad's two halves touch: by power.
        let bvh = LightBvh::build(&[panel(0.0), panel(1.0)]);
        assert!(bvh.nodes[0].by_power);
        // A row of ceiling panels apart, all facing down: importance at every node.
        let row: Vec<LightBounds> = (0..8).map(|i| panel(3.0 * i as f32)).collect();
        let bvh = LightBvh::build(&row);
        assert!(bvh.nodes.iter().all(|n| !n.by_power));
        // Point lights (one "cone": the whole sphere), apart: importance too.
        let points: Vec<LightBounds> = (0..4)
            .map(|i| LightBounds {
                lo: Vec3::splat(i as f32),
                hi: Vec3::splat(i as f32),
                w: Vec3::Z,
                cos_o: -1.0,
                ..panel(0.0)
            })
            .collect();
        assert!(LightBvh::build(&points).nodes.iter().all(|n| !n.by_power));
    }

    #[test]
    fn no_lights_make_one_leaf_of_no_power() {
        let bvh = LightBvh::build(&[LightBounds::NONE; 3]);
        assert_eq!(bvh.nodes.len(), 1);
        assert_eq!(bvh.nodes[0].bounds.phi, 0.0);
        assert_eq!(bvh.trails, [0; 3]);
    }

    #[test]
    fn cone_union_contains_both_and_is_tight_for_opposites() {
        let (w, c) = cone_union(Vec3::Y, 1.0, Vec3::X, 1.0);
        assert!((c - std::f32::consts::FRAC_PI_4.cos()).abs() < 1e-6);
        assert!(w.abs_diff_eq(Vec3::new(1.0, 1.0, 0.0).normalize(), 1e-6));
        let (_, c) = cone_union(Vec3::Y, 1.0, Vec3::NEG_Y, 1.0);
        assert_eq!(c, -1.0);
        let (w, c) = cone_union(Vec3::Y, 0.5, Vec3::Y, 0.9);
        assert_eq!((w, c), (Vec3::Y, 0.5));
    }
}
