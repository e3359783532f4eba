//! Pictures of a comparison, as 8-bit RGBA: where the two images differ.
//!
//! - **z**: each block's worst channel, z = d / se as the verdict computed it, on a diverging
//!   scale: white at 0, reaching full red (test brighter) or blue (test darker) at the
//!   family's critical |z|, so every saturated block is one the verdict rejected. The whole
//!   image's own test shows as the frame's colour: a one-pixel border.
//! - **flip**: FLIP per pixel through FLIP's magma map (black 0, light yellow 1).

use super::metrics::flip_map;
use super::power::criticals;
use super::Comparison;

/// Which picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum HeatmapKind {
    Z,
    Flip,
}

/// The picture of `c`, `c.test.width` x `c.test.height` RGBA8 rows.
pub fn heatmap(c: &Comparison, kind: HeatmapKind) -> Vec<u8> {
    match kind {
        HeatmapKind::Z => z_map(c),
        HeatmapKind::Flip => {
            let (w, h) = (c.test.width, c.test.height);
            let map = flip_map(&c.reference.rgba(), &c.test.rgba(), w, h);
            let rgb = map.apply_color_lut(&nv_flip::magma_lut()).to_vec();
            rgb.chunks_exact(3)
                .flat_map(|p| [p[0], p[1], p[2], 255])
                .collect()
        }
    }
}

/// The diverging colour of z / limit: white to red for positive, to blue for negative.
fn diverging(t: f64) -> [u8; 4] {
    let a = t.abs().min(1.0);
    let fade = (255.0 * (1.0 - a)).round() as u8;
    match t >= 0.0 {
        true => [255, fade, fade, 255],
        false => [fade, fade, 255, 255],
    }
}

fn z_map(c: &Comparison) -> Vec<u8> {
    let v = &c.verdict;
    let (w, h) = (c.test.width as usize, c.test.height as usize);
    let mut out = vec![[230u8, 230, 230, 255]; w * h];
    let limits = criticals(&v.tests, v.level);
    // The worst channel of each region (the tests come three channels to a region).
    let mut worst: Vec<(&super::BlockTest, f64)> = Vec::new();
    for (t, limit) in v.tests.iter().zip(&limits) {
        let s = t.z / limit;
        match worst.last_mut() {
            Some((last, ls)) if last.region == t.region && last.whole == t.whole => {
                if s.abs() > ls.abs() {
                    *last = t;
                    *ls = s;
                }
            }
            _ => worst.push((t, s)),
        }
    }
    for (t, s) in &worst {
        let r = t.region;
        let colour = diverging(*s);
        for y in r.y as usize..(r.y + r.h) as usize {
            for x in r.x as usize..(r.x + r.w) as usize {
                let edge = x == 0 || y == 0 || x + 1 == w || y + 1 == h;
                if t.whole == edge {
                    out[y * w + x] = colour;
                }
            }
        }
    }
    out.into_iter().flatten().collect()
}
