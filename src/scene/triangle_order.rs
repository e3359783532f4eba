//! The order a primitive's triangles are handed to the BLAS build in.
//!
//! Lavapipe builds its BVH from the order it is given (scene/morton.rs), so the order decides
//! the tree it builds. Four orders, each a pure reordering of the index triples (a triangle's
//! own vertex order, its winding, is kept):
//!
//! - `Morton`: along a Morton curve of the centroids (morton.rs);
//! - `Median`: a recursive median split along the longest axis of the centroids' bounds, the
//!   halves in place (`select_nth_unstable_by`), O(n log n);
//! - `Sah`: the leaf order of a CPU BVH built by binned SAH (16 bins, leaves of at most 4
//!   triangles), depth first;
//! - `MedianSah` (the default, what every front end uses): the median split with each split's
//!   axis the one whose halves' triangle bounds have the least area. Against Morton, lavapipe's
//!   bare ray rate was 1.18x on the Cornell box, 1.49x on DamagedHelmet and 2.2x on a
//!   524k-triangle mesh, the best of the four on each (scripts/ceiling_orders.sh, 2 rounds).
//!   A split at the middle of the count suits a builder that follows its input, and the area
//!   rule picks the axis SAH would among such splits.
//!
//! The splitting orders partition one index array in place with an explicit stack, so the
//! array ends in leaf order with no tree kept.

use super::morton;
use glam::Vec3;

/// How a primitive's triangles are ordered for the BLAS build.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum TriangleOrder {
    /// Along a Morton curve of the centroids.
    Morton,
    /// A recursive median split along the longest axis of the centroids' bounds.
    Median,
    /// The leaf order of a binned-SAH BVH (16 bins, leaves of at most 4 triangles).
    Sah,
    /// A recursive split at the middle of the count, as the median order, along the axis whose
    /// halves' bounds have the least surface area: the default, the best of the four on every
    /// scene measured (scripts/ceiling_orders.sh).
    #[default]
    MedianSah,
}

/// A range no longer split by the median order.
const MEDIAN_LEAF: usize = 2;
/// The median-SAH order's axis choice: on a sample of this many triangles, in ranges larger than
/// `AXIS_SAMPLE_FROM`.
const AXIS_SAMPLE: usize = 256;
const AXIS_SAMPLE_FROM: usize = 4 * AXIS_SAMPLE;
/// The SAH build's largest leaf, and its bin count.
const SAH_LEAF: usize = 4;
const SAH_BINS: usize = 16;

/// The triangles' centroids; `None` if an index is out of range.
fn centroids(positions: &[Vec3], indices: &[u32]) -> Option<Vec<Vec3>> {
    indices
        .chunks_exact(3)
        .map(|t| {
            let p = |i: u32| positions.get(i as usize).copied();
            Some((p(t[0])? + p(t[1])? + p(t[2])?) / 3.0)
        })
        .collect()
}

/// Bounds of the finite points among `points`.
fn bounds(points: impl Iterator<Item = Vec3>) -> (Vec3, Vec3) {
    points.filter(|p| p.is_finite()).fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), c| (lo.min(c), hi.max(c)),
    )
}

/// The axis along which `lo..hi` is longest (0 for an empty or point box).
fn longest_axis(lo: Vec3, hi: Vec3) -> usize {
    let e = (hi - lo).max(Vec3::ZERO);
    if e.x >= e.y && e.x >= e.z {
        0
    } else if e.y >= e.z {
        1
    } else {
        2
    }
}

/// Splits `order` at its middle along the longest axis of its centroids' bounds, and each half
/// again, down to `MEDIAN_LEAF`: element k is the index of the k-th triangle.
fn median_order(centroids: &[Vec3]) -> Vec<u32> {
    let mut order: Vec<u32> = (0..centroids.len() as u32).collect();
    let mut stack = vec![(0usize, order.len())];
    while let Some((begin, end)) = stack.pop() {
        if end - begin <= MEDIAN_LEAF {
            continue;
        }
        let range = &mut order[begin..end];
        let (lo, hi) = bounds(range.iter().map(|&i| centroids[i as usize]));
        let axis = longest_axis(lo, hi);
        let mid = range.len() / 2;
        range.select_nth_unstable_by(mid, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
        });
        // The far half first, so the near one is split next (depth first, no matter here).
        stack.push((begin + mid, end));
        stack.push((begin, begin + mid));
    }
    order
}

/// `median_order` with each split's axis chosen by the surface area of the halves' triangle
/// bounds (equal counts, so that is SAH's cost) instead of the centroids' longest extent. A
/// range larger than `AXIS_SAMPLE_FROM` chooses its axis on an evenly strided sample of
/// `AXIS_SAMPLE` of its triangles and then splits once; smaller ones try all three axes. On 1M
/// triangles that takes 1.75-2.5x the median order's time (0.66-0.90 s here), and the sample
/// did not change the ceiling measurably (DamagedHelmet, a 524k-triangle mesh).
fn median_sah_order(prims: &[Prim]) -> Vec<u32> {
    let mut order: Vec<u32> = (0..prims.len() as u32).collect();
    let mut stack = vec![(0usize, order.len())];
    let split = |v: &mut [u32], axis: usize| {
        let mid = v.len() / 2;
        v.select_nth_unstable_by(mid, |&a, &b| {
            prims[a as usize].centre[axis].total_cmp(&prims[b as usize].centre[axis])
        });
    };
    let span = |v: &[u32]| prim_bounds(prims, v);
    // The axis whose median split leaves the least area (the last axis tried stays split).
    let best_axis = |v: &mut [u32]| {
        let mid = v.len() / 2;
        let mut best = (f32::INFINITY, 0usize);
        for axis in 0..3 {
            split(v, axis);
            let (llo, lhi) = span(&v[..mid]);
            let (rlo, rhi) = span(&v[mid..]);
            let cost = half_area(llo, lhi) + half_area(rlo, rhi);
            if cost < best.0 {
                best = (cost, axis);
            }
        }
        best.1
    };
    while let Some((begin, end)) = stack.pop() {
        let n = end - begin;
        if n <= MEDIAN_LEAF {
            continue;
        }
        let range = &mut order[begin..end];
        if n > AXIS_SAMPLE_FROM {
            let mut sample: Vec<u32> = range.iter().step_by(n / AXIS_SAMPLE).copied().collect();
            let axis = best_axis(&mut sample);
            split(range, axis);
        } else {
            let axis = best_axis(range);
            if axis != 2 {
                split(range, axis);
            }
        }
        stack.push((begin + n / 2, end));
        stack.push((begin, begin + n / 2));
    }
    order
}

/// A triangle's bounds and their centre.
#[derive(Clone, Copy)]
struct Prim {
    lo: Vec3,
    hi: Vec3,
    centre: Vec3,
}

/// The bounds of the triangles `ids` of `prims`.
fn prim_bounds(prims: &[Prim], ids: &[u32]) -> (Vec3, Vec3) {
    ids.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &i| (lo.min(prims[i as usize].lo), hi.max(prims[i as usize].hi)),
    )
}

fn half_area(lo: Vec3, hi: Vec3) -> f32 {
    let e = (hi - lo).max(Vec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

/// The leaf order of a binned-SAH BVH over `prims`: each node bins its triangles' centres into
/// `SAH_BINS` along each axis and splits where count-weighted surface area is least; a node
/// that SAH would not split (or cannot: all centres in one bin) but holds more than `SAH_LEAF`
/// triangles is split at its median along its longest axis.
fn sah_order(prims: &[Prim]) -> Vec<u32> {
    let mut order: Vec<u32> = (0..prims.len() as u32).collect();
    let mut stack = vec![(0usize, order.len())];
    while let Some((begin, end)) = stack.pop() {
        let n = end - begin;
        if n <= SAH_LEAF {
            continue;
        }
        let range = &mut order[begin..end];
        let (clo, chi) = bounds(range.iter().map(|&i| prims[i as usize].centre));
        let (nlo, nhi) = prim_bounds(prims, range);
        let node_area = half_area(nlo, nhi);
        // (cost, axis, first bin on the right)
        let mut best: Option<(f32, usize, usize)> = None;
        let extent = chi - clo;
        for axis in 0..3 {
            // Also skips NaN (no finite centre).
            if extent[axis].is_nan() || extent[axis] <= 0.0 {
                continue;
            }
            let scale = SAH_BINS as f32 / extent[axis];
            let bin_of = |c: Vec3| (((c[axis] - clo[axis]) * scale) as usize).min(SAH_BINS - 1);
            let mut count = [0usize; SAH_BINS];
            let mut blo = [Vec3::splat(f32::INFINITY); SAH_BINS];
            let mut bhi = [Vec3::splat(f32::NEG_INFINITY); SAH_BINS];
            for &i in range.iter() {
                let p = &prims[i as usize];
                let b = bin_of(p.centre);
                count[b] += 1;
                blo[b] = blo[b].min(p.lo);
                bhi[b] = bhi[b].max(p.hi);
            }
            // Right-to-left sweep of area x count for each split, then left to right.
            let mut right = [0f32; SAH_BINS];
            let (mut lo, mut hi, mut c) =
                (Vec3::splat(f32::INFINITY), Vec3::splat(-f32::INFINITY), 0);
            for b in (1..SAH_BINS).rev() {
                lo = lo.min(blo[b]);
                hi = hi.max(bhi[b]);
                c += count[b];
                right[b] = half_area(lo, hi) * c as f32;
            }
            let (mut lo, mut hi, mut c) =
                (Vec3::splat(f32::INFINITY), Vec3::splat(-f32::INFINITY), 0);
            for b in 1..SAH_BINS {
                lo = lo.min(blo[b - 1]);
                hi = hi.max(bhi[b - 1]);
                c += count[b - 1];
                if c == 0 || c == n {
                    continue;
                }
                // Traversal cost 1 against one intersection per triangle.
                let cost = 1.0
                    + (half_area(lo, hi) * c as f32 + right[b]) / node_area.max(f32::MIN_POSITIVE);
                if best.is_none_or(|(bc, _, _)| cost < bc) {
                    best = Some((cost, axis, b));
                }
            }
        }
        let mid = match best {
            // More than SAH_LEAF triangles: split even where a leaf would cost less.
            Some((_, axis, split)) => {
                let scale = SAH_BINS as f32 / extent[axis];
                let left = |i: &u32| {
                    let c = prims[*i as usize].centre[axis];
                    (((c - clo[axis]) * scale) as usize).min(SAH_BINS - 1) < split
                };
                match partition_in_place(range, left) {
                    // Binning and partition agree, so this is not reached; a split that
                    // moved nothing would never end.
                    0 => n / 2,
                    m if m == n => n / 2,
                    m => m,
                }
            }
            _ => {
                // Every centre in one point (or non-finite): split by count.
                let axis = longest_axis(clo, chi);
                let mid = n / 2;
                range.select_nth_unstable_by(mid, |&a, &b| {
                    prims[a as usize].centre[axis].total_cmp(&prims[b as usize].centre[axis])
                });
                mid
            }
        };
        stack.push((begin + mid, end));
        stack.push((begin, begin + mid));
    }
    order
}

/// Moves the elements for which `left` holds to the front; returns how many there are.
fn partition_in_place(v: &mut [u32], left: impl Fn(&u32) -> bool) -> usize {
    let mut i = 0;
    for j in 0..v.len() {
        if left(&v[j]) {
            v.swap(i, j);
            i += 1;
        }
    }
    i
}

/// The order of the triangles of `indices` under `order`: element k is the index of the k-th
/// triangle. `None` if an index is out of range (the upload's validation reports it).
pub fn triangle_order(
    positions: &[Vec3],
    indices: &[u32],
    order: TriangleOrder,
) -> Option<Vec<u32>> {
    let prims = || -> Option<Vec<Prim>> {
        (indices.chunks_exact(3))
            .map(|t| {
                let p = |i: u32| positions.get(i as usize).copied();
                let [a, b, c] = [p(t[0])?, p(t[1])?, p(t[2])?];
                let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
                Some(Prim {
                    lo,
                    hi,
                    centre: (lo + hi) * 0.5,
                })
            })
            .collect()
    };
    Some(match order {
        TriangleOrder::Morton => morton::morton_order(&centroids(positions, indices)?)
            .into_iter()
            .map(|i| i as u32)
            .collect(),
        TriangleOrder::Median => median_order(&centroids(positions, indices)?),
        TriangleOrder::Sah => sah_order(&prims()?),
        TriangleOrder::MedianSah => median_sah_order(&prims()?),
    })
}

/// Reorders the triangles (index triples, each kept intact so winding is preserved) into
/// `order`. A mesh with an index out of range is left as it is, for validation to report.
pub fn sort_triangles(positions: &[Vec3], indices: &mut [u32], order: TriangleOrder) {
    let triangles = indices.len() / 3;
    if triangles < 2 {
        return;
    }
    let Some(perm) = triangle_order(positions, &indices[..3 * triangles], order) else {
        return;
    };
    let original = indices[..3 * triangles].to_vec();
    for (dst, &src) in perm.iter().enumerate() {
        let src = src as usize;
        indices[3 * dst..3 * dst + 3].copy_from_slice(&original[3 * src..3 * src + 3]);
    }
}

/// The mean distance between consecutive triangles' centroids (0 for fewer than two): how
/// local an order is.
pub fn mean_step(positions: &[Vec3], indices: &[u32]) -> f64 {
    let Some(c) = centroids(positions, indices) else {
        return f64::NAN;
    };
    let n = c.len().saturating_sub(1);
    if n == 0 {
        return 0.0;
    }
    c.windows(2)
        .map(|w| f64::from(w[0].distance(w[1])))
        .sum::<f64>()
        / n as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::morton::tests::sorted_triples;

    const ORDERS: [TriangleOrder; 4] = [
        TriangleOrder::Morton,
        TriangleOrder::Median,
        TriangleOrder::Sah,
        TriangleOrder::MedianSah,
    ];

    fn lcg(state: &mut u64) -> u64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        *state >> 33
    }

    /// An n x n grid of quads in the xz plane, two triangles each, with a bump in y so the
    /// mesh is not flat; triangles shuffled.
    fn shuffled_grid(n: u32, seed: u64) -> (Vec<Vec3>, Vec<u32>) {
        let positions: Vec<Vec3> = (0..=n)
            .flat_map(|z| {
                (0..=n).map(move |x| {
                    let (fx, fz) = (x as f32 / n as f32, z as f32 / n as f32);
                    Vec3::new(fx, 0.2 * (fx * 6.0).sin() * (fz * 5.0).cos(), fz)
                })
            })
            .collect();
        let mut tris: Vec<[u32; 3]> = Vec::new();
        for z in 0..n {
            for x in 0..n {
                let i = z * (n + 1) + x;
                tris.push([i, i + n + 1, i + 1]);
                tris.push([i + 1, i + n + 1, i + n + 2]);
            }
        }
        let mut s = seed;
        for k in (1..tris.len()).rev() {
            let j = (lcg(&mut s) % (k as u64 + 1)) as usize;
            tris.swap(k, j);
        }
        (positions, tris.into_iter().flatten().collect())
    }

    #[test]
    fn each_order_is_a_permutation_keeping_windings() {
        let (positions, shuffled) = shuffled_grid(40, 7);
        let before = sorted_triples(&shuffled);
        for order in ORDERS {
            let perm = triangle_order(&positions, &shuffled, order).expect("indices in range");
            let mut seen = perm.clone();
            seen.sort_unstable();
            assert_eq!(
                seen,
                (0..perm.len() as u32).collect::<Vec<_>>(),
                "{order:?}"
            );
            let mut indices = shuffled.clone();
            sort_triangles(&positions, &mut indices, order);
            // Exact triples, not sorted within a triple: the winding is kept.
            assert_eq!(sorted_triples(&indices), before, "{order:?}");
            assert_ne!(indices, shuffled, "{order:?} reordered nothing");
        }
    }

    #[test]
    fn each_order_is_local() {
        let (positions, shuffled) = shuffled_grid(64, 11);
        let base = mean_step(&positions, &shuffled);
        for order in ORDERS {
            let mut indices = shuffled.clone();
            sort_triangles(&positions, &mut indices, order);
            let step = mean_step(&positions, &indices);
            // Shuffled steps are about a third of the grid; ordered ones a few cells (1/64).
            assert!(
                step < base / 10.0,
                "{order:?}: {step} against shuffled {base}"
            );
        }
    }

    #[test]
    fn degenerate_input_is_safe() {
        // All centroids equal, a single triangle, none, and an index out of range.
        let positions = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        for order in ORDERS {
            let mut same: Vec<u32> = [0, 1, 2, 1, 2, 0, 2, 0, 1].repeat(5);
            let before = sorted_triples(&same);
            sort_triangles(&positions, &mut same, order);
            assert_eq!(sorted_triples(&same), before);
            let mut one = vec![2, 0, 1];
            sort_triangles(&positions, &mut one, order);
            assert_eq!(one, [2, 0, 1]);
            let mut none: Vec<u32> = Vec::new();
            sort_triangles(&positions, &mut none, order);
            let mut bad = vec![0, 1, 2, 3, 9, 1];
            sort_triangles(&positions, &mut bad, order);
            assert_eq!(bad, [0, 1, 2, 3, 9, 1]);
            assert!(triangle_order(&positions, &bad, order).is_none());
        }
    }
    /// Long thin triangles whose centroids spread further along x (1.4) than along y (1.0),
    /// but which overlap along x: the longest-axis median splits x, the area rule splits y,
    /// whose halves are 10x smaller. The first half must be one row (one value of y).
    #[test]
    fn median_sah_splits_where_the_halves_are_smallest() {
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for k in [3u32, 6, 0, 5, 2, 7, 4, 1] {
            let (a, y) = (0.2 * k as f32, (k % 2) as f32);
            let base = positions.len() as u32;
            positions.extend([
                Vec3::new(a, y, 0.0),
                Vec3::new(a + 10.0, y, 0.0),
                Vec3::new(a + 10.0, y + 0.1, 0.0),
            ]);
            indices.extend([base, base + 1, base + 2]);
        }
        let first_half_rows = |order: TriangleOrder| {
            let mut i = indices.clone();
            sort_triangles(&positions, &mut i, order);
            let rows: std::collections::BTreeSet<u32> = i[..12]
                .iter()
                .map(|&v| positions[v as usize].y as u32)
                .collect();
            rows.len()
        };
        assert_eq!(first_half_rows(TriangleOrder::MedianSah), 1);
        // The longest-axis median splits along x, mixing the rows (so the scene tells them apart).
        assert_eq!(first_half_rows(TriangleOrder::Median), 2);
    }

    /// Not a timed test: prints each order's time on 1M shuffled triangles and a linear-log
    /// extrapolation to 16M. `cargo test --release --lib triangle_order -- --ignored --nocapture`.
    #[test]
    #[ignore = "a timing printout for scripts/ceiling_orders.sh, not a check"]
    fn print_order_times_at_1m() {
        let (positions, shuffled) = shuffled_grid(708, 3); // 2 x 708^2 = 1.0M triangles
        let n = shuffled.len() / 3;
        for order in ORDERS {
            let mut indices = shuffled.clone();
            let start = std::time::Instant::now();
            sort_triangles(&positions, &mut indices, order);
            let secs = start.elapsed().as_secs_f64();
            let scale = 16.0 * (16e6f64).ln() / (n as f64).ln();
            println!(
                "triangle order {order:?}: {n} triangles in {:.3} s; 16M extrapolated (n log n) {:.1} s",
                secs,
                secs * scale
            );
        }
    }
}
