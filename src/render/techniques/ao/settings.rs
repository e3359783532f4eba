//! What an AO render is asked for, and the per-frame schedules (jitter, interleaving, noise)
//! that the shaders mirror.

use std::fmt;
use std::str::FromStr;

/// Which reuse stages run after the rays. Also the command line's `--ao-filter off|temporal|full`
/// (the names of `Display` and `FromStr`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum AoFilter {
    /// The running mean of every sample of a still camera: unbiased, converges to the true AO.
    #[default]
    Off,
    /// Reprojected history (mean and count per pixel): stable under camera motion.
    Temporal,
    /// Temporal, then spatial reuse over 5x5 and the edge-aware A-Trous blur: the real-time image.
    Full,
}

impl FromStr for AoFilter {
    type Err = String;
    fn from_str(s: &str) -> Result<AoFilter, String> {
        match s {
            "off" => Ok(AoFilter::Off),
            "temporal" => Ok(AoFilter::Temporal),
            "full" => Ok(AoFilter::Full),
            other => Err(format!(
                "unknown AO filter `{other}` (expected off, temporal or full)"
            )),
        }
    }
}

impl fmt::Display for AoFilter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            AoFilter::Off => "off",
            AoFilter::Temporal => "temporal",
            AoFilter::Full => "full",
        })
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct AoSettings {
    pub width: u32,
    pub height: u32,
    /// AO ray length in metres; `None` is unlimited (a miss is unoccluded).
    pub radius: Option<f32>,
    /// Rays per traced pixel per frame.
    pub rays: u32,
    pub seed: u32,
    /// Trace and filter at half the G-buffer's resolution (each axis), then upsample.
    pub half_res: bool,
    /// Trace one pixel of each 2x2 block per frame, rotating.
    pub interleave: bool,
    pub filter: AoFilter,
    /// Blue-noise ray directions (white noise, independent per pixel, when off).
    pub blue_noise: bool,
    /// History count factor when the depth changed between frames (the seed design's 0.75).
    pub history_fade: f32,
    /// History sample count cap; the count is stored as count / 255.
    pub max_history: u32,
    /// Spatial reuse fades out as a pixel's history reaches this many samples.
    pub spatial_full_count: f32,
    /// The A-Trous radius is full below this many samples and shrinks as 1 / count above.
    pub atrous_full_count: f32,
    /// A-Trous iterations (taps 1, 2, 4, ... pixels apart).
    pub atrous_iterations: u32,
}

impl Default for AoSettings {
    fn default() -> Self {
        Self {
            width: 512,
            height: 512,
            radius: None,
            rays: 1,
            seed: 0,
            half_res: false,
            interleave: false,
            filter: AoFilter::Off,
            blue_noise: true,
            history_fade: 0.75,
            max_history: 255,
            spatial_full_count: 32.0,
            atrous_full_count: 16.0,
            atrous_iterations: 4,
        }
    }
}

impl AoSettings {
    /// G-buffer pixels per AO pixel along each axis.
    pub fn trace_scale(&self) -> u32 {
        if self.half_res {
            2
        } else {
            1
        }
    }

    /// The AO passes' resolution.
    pub fn ao_size(&self) -> (u32, u32) {
        let s = self.trace_scale();
        (self.width.div_ceil(s), self.height.div_ceil(s))
    }

    pub fn check(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 || self.rays == 0 {
            return Err(format!(
                "AO render size {}x{} with {} rays a pixel",
                self.width, self.height, self.rays
            ));
        }
        if let Some(r) = self.radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(format!("AO radius {r} (expected a positive length or inf)"));
            }
        }
        if !(0.0..=1.0).contains(&self.history_fade) || self.max_history == 0 {
            return Err(format!(
                "AO history fade {} (expected 0..1) with cap {}",
                self.history_fade, self.max_history
            ));
        }
        if self.max_history > 255 {
            return Err(format!(
                "AO history cap {} (the count is stored in 8 bits' range: at most 255)",
                self.max_history
            ));
        }
        Ok(())
    }
}

/// The sub-pixel position of G-buffer sample `k`: the (2, 3) Halton sequence, so any run of
/// samples covers the pixel evenly and the mean is box-filtered.
pub fn jitter(k: u32) -> [f32; 2] {
    [radical_inverse(k + 1, 2), radical_inverse(k + 1, 3)]
}

fn radical_inverse(mut i: u32, base: u32) -> f32 {
    let (mut f, mut r) = (1.0f64, 0.0f64);
    while i > 0 {
        f /= base as f64;
        r += f * (i % base) as f64;
        i /= base;
    }
    r as f32
}

/// The jitter sample a frame uses. Interleaving traces each pixel every fourth frame; stepping
/// the Halton index every frame would give a pixel every fourth base-2 point, which all lie in
/// one quarter of the pixel. Holding it for four frames gives each pixel the whole sequence.
pub fn jitter_index(frame: u32, interleave: bool) -> u32 {
    if interleave {
        frame / 4
    } else {
        frame
    }
}

/// The pixel of each 2x2 block traced in `frame` (mirrors `ao_interleave_offset` in
/// ao_view.glsl): the two diagonals first, so two consecutive frames cover a block evenly.
pub fn interleave_offset(frame: u32) -> [u32; 2] {
    const ORDER: [[u32; 2]; 4] = [[0, 0], [1, 1], [1, 0], [0, 1]];
    ORDER[(frame & 3) as usize]
}

/// Per-frame blue-noise transform shared by all pixels: a toroidal shift of the tile and a
/// Cranley-Patterson rotation. The rotation is uniform and independent per frame, which is what
/// makes every pixel's sample uniform (and the AO estimate unbiased) in every frame.
pub fn noise_schedule(seed: u32, frame: u32, tile: u32) -> ([u32; 2], [f32; 2]) {
    let mut state = ((seed as u64) << 32 | frame as u64) ^ 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        // splitmix64
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let unit = |v: u64| (v >> 40) as f32 / (1u64 << 24) as f32;
    let (a, b, c, d) = (next(), next(), next(), next());
    (
        [(a % tile as u64) as u32, (b % tile as u64) as u32],
        [unit(c), unit(d)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jitter_is_inside_the_pixel_and_stratified() {
        let n = 64;
        let mut cells = [0u32; 16];
        for k in 0..n {
            let [x, y] = jitter(k);
            assert!(
                (0.0..1.0).contains(&x) && (0.0..1.0).contains(&y),
                "{k}: {x} {y}"
            );
            cells[(x * 4.0) as usize * 4 + (y * 4.0) as usize] += 1;
        }
        // Halton (2, 3): 64 points put 4 in each of 4 x 4 cells, give or take one.
        assert!(cells.iter().all(|&c| (3..=5).contains(&c)), "{cells:?}");
    }

    #[test]
    fn an_interleaved_pixel_sees_the_whole_jitter_sequence() {
        // The frames that trace block pixel (1, 0): every fourth. Their jitters must still
        // spread over both halves of the pixel in x (stride-4 base-2 points would not).
        let frames: Vec<u32> = (0..64)
            .filter(|&f| interleave_offset(f) == [1, 0])
            .collect();
        assert_eq!(frames.len(), 16);
        let left = frames
            .iter()
            .filter(|&&f| jitter(jitter_index(f, true))[0] < 0.5)
            .count();
        assert_eq!(left, 8, "{frames:?}");
        let naive = frames.iter().filter(|&&f| jitter(f)[0] < 0.5).count();
        assert!(
            naive == 0 || naive == 16,
            "the naive schedule is the biased one: {naive}"
        );
    }

    #[test]
    fn interleaving_visits_every_pixel_of_a_block_in_four_frames() {
        for start in 0..4 {
            let mut seen: Vec<[u32; 2]> = (start..start + 4).map(interleave_offset).collect();
            seen.sort();
            assert_eq!(seen, vec![[0, 0], [0, 1], [1, 0], [1, 1]]);
        }
    }

    #[test]
    fn noise_rotation_is_uniform_over_frames() {
        // Chi-square of the per-frame rotation over 16 bins: it must be uniform for the
        // per-frame AO estimate to be unbiased.
        let n = 16_000u32;
        let mut bins = [[0u32; 16]; 2];
        for f in 0..n {
            let (offset, shift) = noise_schedule(7, f, 64);
            assert!(offset[0] < 64 && offset[1] < 64);
            for d in 0..2 {
                assert!((0.0..1.0).contains(&shift[d]));
                bins[d][(shift[d] * 16.0) as usize] += 1;
            }
        }
        let expected = n as f64 / 16.0;
        for b in bins {
            let chi2: f64 = b
                .iter()
                .map(|&c| (c as f64 - expected).powi(2) / expected)
                .sum();
            // 15 degrees of freedom: p = 0.001 at 37.7.
            assert!(chi2 < 37.7, "chi2 {chi2} {b:?}");
        }
    }

    #[test]
    fn filters_parse_and_bad_settings_are_named() {
        assert_eq!("full".parse::<AoFilter>(), Ok(AoFilter::Full));
        assert!("blur".parse::<AoFilter>().unwrap_err().contains("blur"));
        let s = AoSettings {
            max_history: 300,
            ..Default::default()
        };
        assert!(s.check().unwrap_err().contains("300"));
        let s = AoSettings {
            width: 5,
            height: 3,
            half_res: true,
            ..Default::default()
        };
        assert_eq!(s.ao_size(), (3, 2));
    }
}
