//! Morton (Z-order) sorting: a mesh's triangles by centroid, and a TLAS's instances by the
//! centre of their world bounds.
//!
//! Lavapipe's BVH builder keeps the order it is given, for triangles in a BLAS and for
//! instances in a TLAS, so a badly ordered input traces hundreds of times slower there. Sorting
//! along a space-filling curve puts neighbours next to each other. Instances are built in this
//! order; triangles in scene/triangle_order.rs's default, whose trees trace faster.

use glam::Vec3;

/// Bits per axis: three of them fill 63 bits of a u64.
const BITS: u32 = 21;
const MAX_CELL: u32 = (1 << BITS) - 1;

/// Spreads the low 21 bits of `v` so that bit k lands on bit 3k.
fn spread_bits(v: u32) -> u64 {
    let mut x = u64::from(v & MAX_CELL);
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Interleaves three 21-bit cell coordinates, x in the lowest bit of each triple.
fn interleave(x: u32, y: u32, z: u32) -> u64 {
    spread_bits(x) | (spread_bits(y) << 1) | (spread_bits(z) << 2)
}

/// Maps [0, 1] onto the 2^21 cells of an axis; out-of-range and NaN inputs clamp to the ends
/// (the float-to-int cast saturates and sends NaN to 0) rather than wrapping into other cells.
fn quantise(t: f32) -> u32 {
    ((t * (1u32 << BITS) as f32) as u32).min(MAX_CELL)
}

/// The 63-bit Morton code of a point in the unit cube, 21 bits per axis.
pub fn morton_code(p: Vec3) -> u64 {
    interleave(quantise(p.x), quantise(p.y), quantise(p.z))
}

/// The bounding box of the finite points among `points`, as the map onto the unit cube that
/// Morton codes are taken in (`morton_order` quantises in it).
struct UnitCube {
    lo: Vec3,
    inv: Vec3,
}

impl UnitCube {
    fn around(points: impl Iterator<Item = Vec3>) -> UnitCube {
        let (lo, hi) = points.filter(|p| p.is_finite()).fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), c| (lo.min(c), hi.max(c)),
        );
        let extent = hi - lo;
        // A flat axis (a planar mesh) has zero extent: map it to cell 0 instead of dividing by
        // zero.
        let inv = Vec3::select(extent.cmpgt(Vec3::ZERO), extent.recip(), Vec3::ZERO);
        UnitCube { lo, inv }
    }

    fn code(&self, p: Vec3) -> u64 {
        morton_code((p - self.lo) * self.inv)
    }
}

/// The order that sorts `points` by Morton code, quantised to their bounding box: element k is
/// the index of the k-th point along the curve. The sort is stable, so points in the same cell
/// keep their relative order and the result is deterministic. Non-finite coordinates clamp to
/// the ends of their axis.
pub fn morton_order(points: &[Vec3]) -> Vec<usize> {
    let cube = UnitCube::around(points.iter().copied());
    let mut order: Vec<(u64, usize)> = points
        .iter()
        .enumerate()
        .map(|(i, &c)| (cube.code(c), i))
        .collect();
    order.sort_by_key(|&(code, _)| code);
    order.into_iter().map(|(_, i)| i).collect()
}

#[cfg(test)]
pub(in crate::scene) mod tests {
    use super::*;
    use crate::scene::triangle_order::{self, TriangleOrder};

    fn sort_triangles(positions: &[Vec3], indices: &mut [u32]) {
        triangle_order::sort_triangles(positions, indices, TriangleOrder::Morton);
    }

    /// Centroid code of each triangle, quantised the same way `sort_triangles` does.
    fn codes(positions: &[Vec3], indices: &[u32]) -> Vec<u64> {
        let c: Vec<Vec3> = indices
            .chunks_exact(3)
            .map(|t| {
                (positions[t[0] as usize] + positions[t[1] as usize] + positions[t[2] as usize])
                    / 3.0
            })
            .collect();
        let lo = c.iter().fold(Vec3::splat(f32::INFINITY), |a, &b| a.min(b));
        let hi = c
            .iter()
            .fold(Vec3::splat(f32::NEG_INFINITY), |a, &b| a.max(b));
        let e = hi - lo;
        let inv = Vec3::select(e.cmpgt(Vec3::ZERO), e.recip(), Vec3::ZERO);
        c.iter().map(|&p| morton_code((p - lo) * inv)).collect()
    }

    /// The triangles as a sorted list of index triples (an order-free view, for the orders' tests).
    pub(in crate::scene) fn sorted_triples(indices: &[u32]) -> Vec<[u32; 3]> {
        let mut t: Vec<[u32; 3]> = indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        t.sort();
        t
    }

    /// A small deterministic generator so the test needs no rand crate.
    fn lcg(state: &mut u64) -> f32 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 40) as f32 / (1u64 << 24) as f32
    }

    #[test]
    fn known_codes() {
        assert_eq!(interleave(1, 0, 0), 1);
        assert_eq!(interleave(0, 1, 0), 2);
        assert_eq!(interleave(0, 0, 1), 4);
        assert_eq!(interleave(3, 0, 0), 0b1001);
        assert_eq!(interleave(1, 1, 1), 7);
        assert_eq!(interleave(MAX_CELL, MAX_CELL, MAX_CELL), (1u64 << 63) - 1);
        assert_eq!(morton_code(Vec3::ZERO), 0);
        // 1.0 lands in the last cell, so x alone sets every third bit.
        assert_eq!(morton_code(Vec3::X), 0x1249_2492_4924_9249);
        assert_eq!(morton_code(Vec3::Y), 0x1249_2492_4924_9249 << 1);
        assert_eq!(morton_code(Vec3::Z), 0x1249_2492_4924_9249 << 2);
        assert_eq!(morton_code(Vec3::ONE), (1u64 << 63) - 1);
        // Just past the first cell boundary on each axis.
        let cell = 1.5 / (1u32 << BITS) as f32;
        assert_eq!(morton_code(Vec3::new(cell, 0.0, 0.0)), 1);
        assert_eq!(morton_code(Vec3::new(0.0, cell, 0.0)), 2);
        assert_eq!(morton_code(Vec3::new(0.0, 0.0, cell)), 4);
        // Out of range clamps instead of wrapping.
        assert_eq!(morton_code(Vec3::splat(-1.0)), 0);
        assert_eq!(morton_code(Vec3::splat(7.0)), (1u64 << 63) - 1);
    }

    #[test]
    fn sorted_codes_are_monotone_and_triangles_preserved() {
        let mut s = 0x1234_5678u64;
        let positions: Vec<Vec3> = (0..600)
            .map(|_| Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 10.0)
            .collect();
        let mut indices: Vec<u32> = (0..3 * 500)
            .map(|_| (lcg(&mut s) * 600.0) as u32 % 600)
            .collect();
        let before = sorted_triples(&indices);
        assert!(
            codes(&positions, &indices).windows(2).any(|w| w[0] > w[1]),
            "the input should start unsorted"
        );

        sort_triangles(&positions, &mut indices);
        assert!(codes(&positions, &indices).windows(2).all(|w| w[0] <= w[1]));
        // Comparing exact triples (not sorted within a triple) also checks winding is kept.
        assert_eq!(sorted_triples(&indices), before);
        // Sorting again changes nothing (the sort is stable).
        let again = {
            let mut i = indices.clone();
            sort_triangles(&positions, &mut i);
            i
        };
        assert_eq!(again, indices);
    }

    #[test]
    fn flat_mesh_sorts_on_the_remaining_axes() {
        // A grid in the y = 2 plane: the y extent is zero and must not produce NaN codes.
        let n = 8;
        let positions: Vec<Vec3> = (0..=n)
            .flat_map(|z| (0..=n).map(move |x| Vec3::new(x as f32, 2.0, z as f32)))
            .collect();
        let mut indices = Vec::new();
        for z in (0..n).rev() {
            for x in (0..n).rev() {
                let i = z * (n + 1) + x;
                indices.extend_from_slice(&[i, i + n + 1, i + 1, i + 1, i + n + 1, i + n + 2]);
            }
        }
        let before = sorted_triples(&indices);
        sort_triangles(&positions, &mut indices);
        let c = codes(&positions, &indices);
        assert!(c.windows(2).all(|w| w[0] <= w[1]));
        assert!(
            c.iter().all(|&code| code & 0x2492_4924_9249_2492 == 0),
            "flat y axis must stay in cell 0"
        );
        assert_eq!(sorted_triples(&indices), before);
    }

    #[test]
    fn empty_and_single_triangle() {
        let mut none: Vec<u32> = Vec::new();
        sort_triangles(&[], &mut none);
        assert!(none.is_empty());

        let positions = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let mut one = vec![2, 0, 1];
        sort_triangles(&positions, &mut one);
        assert_eq!(one, [2, 0, 1]);
    }

    #[test]
    fn points_are_ordered_along_the_curve() {
        let mut s = 0x9e37_79b9u64;
        let points: Vec<Vec3> = (0..300)
            .map(|_| Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 50.0 - 7.0)
            .collect();
        let order = morton_order(&points);
        let mut seen = order.clone();
        seen.sort();
        assert_eq!(seen, (0..300).collect::<Vec<_>>(), "a permutation");
        let lo = points
            .iter()
            .fold(Vec3::splat(f32::INFINITY), |a, &b| a.min(b));
        let hi = points
            .iter()
            .fold(Vec3::splat(-f32::INFINITY), |a, &b| a.max(b));
        let codes: Vec<u64> = order
            .iter()
            .map(|&i| morton_code((points[i] - lo) / (hi - lo)))
            .collect();
        assert!(codes.windows(2).all(|w| w[0] <= w[1]));
        // A non-finite point neither panics nor moves the others' box.
        let mut with_nan = points.clone();
        with_nan.push(Vec3::NAN);
        let order_nan = morton_order(&with_nan);
        assert_eq!(order_nan.len(), 301);
        assert_eq!(
            order_nan
                .iter()
                .filter(|&&i| i != 300)
                .copied()
                .collect::<Vec<_>>(),
            order
        );
    }

    #[test]
    fn equal_codes_keep_their_order() {
        // Every triangle has the same centroid: a stable sort leaves them as they were.
        let positions = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let mut indices = vec![0, 1, 2, 1, 2, 0, 2, 0, 1];
        sort_triangles(&positions, &mut indices);
        assert_eq!(indices, [0, 1, 2, 1, 2, 0, 2, 0, 1]);
    }
}
