//! WORK IN PROGRESS (issue 31, not wired into the renderer): a BVH over the local lights
//! (emissive triangles, point and spot lights) after pbrt-v4's `BVHLightSampler`. Each node
//! keeps its lights' power, bounds and orientation cone; a shading point descends it choosing
//! each child by `importance`, and a light's pmf is the product of the choices along its trail
//! of child bits, so `pmf` is exactly what `sample` used. Infinite lights (directional, the
//! environment) stay outside the tree.

use glam::Vec3;

/// Bounds of a set of lights (pbrt-v4's `LightBounds`): where they are, how much they emit, and
/// in which directions. `cos_o` bounds the normals' spread around `w`, `cos_e` how far past that
/// the emission reaches (pi/2 for a Lambertian emitter).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightBounds {
    pub lo: Vec3,
    pub hi: Vec3,
    pub phi: f32,
    pub w: Vec3,
    pub cos_o: f32,
    pub cos_e: f32,
}

/// cos(max(0, a - b)) from the sines and cosines of a and b.
fn cos_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        return 1.0;
    }
    cos_a * cos_b + sin_a * sin_b
}

/// sin(max(0, a - b)).
fn sin_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        return 0.0;
    }
    sin_a * cos_b - cos_a * sin_b
}

fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

impl LightBounds {
    /// The union of two bounds; the cone is the smallest one around both (pbrt-v4's
    /// `DirectionCone Union`), widened to the whole sphere where that is simplest.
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

    /// The importance of these lights at point `p` with surface normal `n` (zero for none, as in a
    /// medium): power over clamped squared distance, times the best cosine the cone allows
    /// towards `p`, times the best cosine at the receiver.
    pub fn importance(&self, p: Vec3, n: Vec3) -> f32 {
        if self.phi <= 0.0 {
            return 0.0;
        }
        let pc = 0.5 * (self.lo + self.hi);
        let d2 = p
            .distance_squared(pc)
            .max(0.5 * (self.hi - self.lo).length());
        let wi = (p - pc).normalize_or_zero();
        let cos_w = self.w.dot(wi);
        let sin_w = safe_sqrt(1.0 - cos_w * cos_w);
        // The cone of directions the box subtends from p (everything when p is inside).
        let (cos_b, sin_b) = subtended(self.lo, self.hi, p);
        let sin_o = safe_sqrt(1.0 - self.cos_o * self.cos_o);
        let cos_x = cos_sub_clamped(sin_w, cos_w, sin_o, self.cos_o);
        let sin_x = sin_sub_clamped(sin_w, cos_w, sin_o, self.cos_o);
        let cos_p = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
        if cos_p <= self.cos_e {
            return 0.0;
        }
        let mut importance = self.phi * cos_p / d2;
        if n != Vec3::ZERO {
            let cos_i = wi.dot(n).abs();
            let sin_i = safe_sqrt(1.0 - cos_i * cos_i);
            importance *= cos_sub_clamped(sin_i, cos_i, sin_b, cos_b);
        }
        importance.max(0.0)
    }
}

/// (cos, sin) of the half-angle of the cone from `p` that bounds the box `lo..hi`.
fn subtended(lo: Vec3, hi: Vec3, p: Vec3) -> (f32, f32) {
    let centre = 0.5 * (lo + hi);
    let radius2 = (0.5 * (hi - lo)).length_squared();
    let d2 = p.distance_squared(centre);
    if d2 < radius2 {
        return (-1.0, 0.0);
    }
    let sin2 = radius2 / d2;
    (safe_sqrt(1.0 - sin2), sin2.sqrt())
}

/// The smallest cone around two cones (axis, cosine of half-angle).
fn cone_union(wa: Vec3, cos_a: f32, wb: Vec3, cos_b: f32) -> (Vec3, f32) {
    let theta_a = cos_a.clamp(-1.0, 1.0).acos();
    let theta_b = cos_b.clamp(-1.0, 1.0).acos();
    let theta_d = wa.dot(wb).clamp(-1.0, 1.0).acos();
    if (theta_d + theta_b).min(std::f32::consts::PI) <= theta_a {
        return (wa, cos_a);
    }
    if (theta_d + theta_a).min(std::f32::consts::PI) <= theta_b {
        return (wb, cos_b);
    }
    let theta_o = 0.5 * (theta_a + theta_d + theta_b);
    if theta_o >= std::f32::consts::PI {
        return (wa, -1.0);
    }
    // Rotate wa towards wb by theta_o - theta_a.
    let theta_r = theta_o - theta_a;
    let axis = wa.cross(wb);
    if axis.length_squared() < 1e-12 {
        return (wa, -1.0);
    }
    let w = glam::Quat::from_axis_angle(axis.normalize(), theta_r) * wa;
    (w.normalize(), theta_o.cos())
}

/// One node: an interior node's children, or a leaf's light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightNode {
    Interior {
        bounds: LightBounds,
        children: [u32; 2],
    },
    Leaf {
        bounds: LightBounds,
        light: u32,
    },
}

impl LightNode {
    pub fn bounds(&self) -> &LightBounds {
        match self {
            LightNode::Interior { bounds, .. } | LightNode::Leaf { bounds, .. } => bounds,
        }
    }
}

/// The tree over a list of lights' bounds; `trails[i]` is light i's path from the root, bit k
/// set where step k goes to the second child, and `depths[i]` its length.
#[derive(Clone, Debug, Default)]
pub struct LightBvh {
    pub nodes: Vec<LightNode>,
    pub trails: Vec<u32>,
    pub depths: Vec<u32>,
}

/// Deepest trail a u32 holds.
const MAX_DEPTH: u32 = 32;

impl LightBvh {
    /// Builds the tree: each range split at the middle of its count along the longest axis of
    /// its lights' centres (a balanced tree, so no trail is deeper than log2(n) + 1). Lights of
    /// zero power are left out; their pmf is 0.
    pub fn build(lights: &[LightBounds]) -> LightBvh {
        let mut bvh = LightBvh {
            nodes: Vec::new(),
            trails: vec![0; lights.len()],
            depths: vec![0; lights.len()],
        };
        let mut order: Vec<u32> = (0..lights.len() as u32)
            .filter(|&i| lights[i as usize].phi > 0.0)
            .collect();
        if !order.is_empty() {
            bvh.build_range(lights, &mut order, 0, 0);
        }
        bvh
    }

    fn build_range(
        &mut self,
        lights: &[LightBounds],
        range: &mut [u32],
        trail: u32,
        depth: u32,
    ) -> u32 {
        let index = self.nodes.len() as u32;
        if range.len() == 1 || depth + 1 >= MAX_DEPTH {
            // A range that reaches MAX_DEPTH (only with more than 2^31 lights) would need a
            // wider trail; the balanced split never gets there.
            let light = range[0];
            self.nodes.push(LightNode::Leaf {
                bounds: lights[light as usize],
                light,
            });
            self.trails[light as usize] = trail;
            self.depths[light as usize] = depth;
            return index;
        }
        let centre = |i: u32| 0.5 * (lights[i as usize].lo + lights[i as usize].hi);
        let (lo, hi) = range.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &i| (lo.min(centre(i)), hi.max(centre(i))),
        );
        let e = hi - lo;
        let axis = if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        };
        let mid = range.len() / 2;
        range.select_nth_unstable_by(mid, |&a, &b| centre(a)[axis].total_cmp(&centre(b)[axis]));
        self.nodes.push(LightNode::Leaf {
            bounds: lights[range[0] as usize],
            light: 0,
        }); // placeholder
        let (left, right) = range.split_at_mut(mid);
        let a = self.build_range(lights, left, trail, depth + 1);
        let b = self.build_range(lights, right, trail | (1 << depth), depth + 1);
        let bounds = self.nodes[a as usize]
            .bounds()
            .union(self.nodes[b as usize].bounds());
        self.nodes[index as usize] = LightNode::Interior {
            bounds,
            children: [a, b],
        };
        index
    }

    /// Picks a light for point `p` (normal `n`) with `u` in [0, 1): its index and the probability
    /// of having picked it, or None when no light matters there.
    pub fn sample(&self, p: Vec3, n: Vec3, mut u: f32) -> Option<(u32, f32)> {
        let mut node = 0usize;
        let mut pmf = 1.0f32;
        loop {
            match self.nodes.get(node)? {
                LightNode::Leaf { light, bounds } => {
                    return (bounds.importance(p, n) > 0.0).then_some((*light, pmf));
                }
                LightNode::Interior { children, .. } => {
                    let ia = self.nodes[children[0] as usize].bounds().importance(p, n);
                    let ib = self.nodes[children[1] as usize].bounds().importance(p, n);
                    if !(ia + ib > 0.0) {
                        return None;
                    }
                    let pa = ia / (ia + ib);
                    if u < pa {
                        u = (u / pa).min(1.0 - f32::EPSILON);
                        pmf *= pa;
                        node = children[0] as usize;
                    } else {
                        u = ((u - pa) / (1.0 - pa)).min(1.0 - f32::EPSILON);
                        pmf *= 1.0 - pa;
                        node = children[1] as usize;
                    }
                }
            }
        }
    }

    /// The probability that `sample` picks `light` at `p` (normal `n`), from its trail.
    pub fn pmf(&self, p: Vec3, n: Vec3, light: u32) -> f32 {
        let Some(&trail) = self.trails.get(light as usize) else {
            return 0.0;
        };
        let mut node = 0usize;
        let mut pmf = 1.0f32;
        let mut depth = 0;
        loop {
            match self.nodes.get(node) {
                None => return 0.0,
                Some(LightNode::Leaf { light: l, bounds }) => {
                    return if *l == light && bounds.importance(p, n) > 0.0 {
                        pmf
                    } else {
                        0.0
                    };
                }
                Some(LightNode::Interior { children, .. }) => {
                    let ia = self.nodes[children[0] as usize].bounds().importance(p, n);
                    let ib = self.nodes[children[1] as usize].bounds().importance(p, n);
                    if !(ia + ib > 0.0) {
                        return 0.0;
                    }
                    let second = trail >> depth & 1 == 1;
                    pmf *= if second { ib } else { ia } / (ia + ib);
                    node = children[usize::from(second)] as usize;
                    depth += 1;
                }
            }
        }
    }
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

    /// A grid of small one-sided quads facing down (Lambertian emitters), of varied power.
    fn lights(n: usize, s: &mut u64) -> Vec<LightBounds> {
        (0..n)
            .map(|_| {
                let c = Vec3::new(lcg(s) * 10.0, 3.0 + lcg(s), lcg(s) * 10.0);
                LightBounds {
                    lo: c - Vec3::splat(0.05),
                    hi: c + Vec3::splat(0.05),
                    phi: 0.1 + lcg(s) * 5.0,
                    w: Vec3::NEG_Y,
                    cos_o: 1.0,
                    cos_e: 0.0,
                }
            })
            .collect()
    }

    #[test]
    fn the_pmf_sums_to_one_and_is_what_sample_used() {
        let mut s = 7;
        let l = lights(200, &mut s);
        let bvh = LightBvh::build(&l);
        for _ in 0..20 {
            let p = Vec3::new(lcg(&mut s) * 10.0, 0.0, lcg(&mut s) * 10.0);
            let n = Vec3::Y;
            let total: f64 = (0..l.len() as u32)
                .map(|i| f64::from(bvh.pmf(p, n, i)))
                .sum();
            assert!((total - 1.0).abs() < 1e-4, "sum {total}");
            for _ in 0..50 {
                let (light, pmf) = bvh.sample(p, n, lcg(&mut s)).expect("a light");
                let again = bvh.pmf(p, n, light);
                assert!((pmf - again).abs() <= 1e-5 * pmf, "{pmf} vs {again}");
            }
        }
    }

    #[test]
    fn a_light_facing_away_is_never_picked() {
        let mut s = 3;
        let mut l = lights(16, &mut s);
        l[5].w = Vec3::Y; // faces up, away from the floor
        let bvh = LightBvh::build(&l);
        let p = 0.5 * (l[5].lo + l[5].hi) - Vec3::new(0.0, 3.0, 0.0);
        assert_eq!(bvh.pmf(p, Vec3::Y, 5), 0.0);
    }
}
