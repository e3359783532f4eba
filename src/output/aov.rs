//! AOVs, the auxiliary images `vkrt render --aov` writes beside the beauty and a denoiser is
//! guided by. Data flow:
//!
//! ```text
//! trace_aov (per dispatch: sums over its samples) -> accumulate_aov (running means, and the
//! sum of squared deviations by Chan's pairwise update) -> read back (`Progressive::read_aovs`)
//! -> AovImages::from_state -> EXR layers
//! ```
//!
//! What each holds is in shaders_glsl/lib/path_aov.glsl; every AOV averages the same jittered
//! camera samples as the beauty, so they share its box pixel filter.

use crate::output::ExrLayer;

/// One AOV, as `--aov` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, clap::ValueEnum)]
pub enum Aov {
    /// Reflectance of the first vertex that is not a mirror, through the mirrors before it.
    Albedo,
    /// World-space shading normal there, facing the camera ray.
    Normal,
    /// Distance from the camera plane along the view axis to the camera ray's hit.
    Depth,
    /// World-space position of the camera ray's hit.
    Position,
    /// Per-channel variance of the beauty's per-pixel mean.
    Variance,
}

impl Aov {
    /// The channels of its EXR layer (`AovImages::layer`).
    pub fn channel_names(self) -> Vec<String> {
        AovImages::default().layer(self).channel_names()
    }

    pub fn name(self) -> &'static str {
        match self {
            Aov::Albedo => "albedo",
            Aov::Normal => "normal",
            Aov::Depth => "depth",
            Aov::Position => "position",
            Aov::Variance => "variance",
        }
    }
}

/// The AOV images as read back, each RGBA f32 per pixel (rows top to bottom): the beauty's
/// accumulation (mean, samples) and `pathtrace::AOV_IMAGES` in order.
pub struct AovState<'a> {
    pub accumulation: &'a [f32],
    pub albedo_depth: &'a [f32],
    pub normal_hits: &'a [f32],
    pub position: &'a [f32],
    pub moments: &'a [f32],
}

/// The finished AOVs, one value per pixel.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AovImages {
    pub albedo: Vec<[f32; 3]>,
    pub normal: Vec<[f32; 3]>,
    /// Infinite where no camera ray hit anything.
    pub depth: Vec<f32>,
    /// Zero where no camera ray hit anything.
    pub position: Vec<[f32; 3]>,
    /// Infinite below two samples, where the variance is unknown.
    pub variance: Vec<[f32; 3]>,
}

impl AovImages {
    pub fn from_state(s: &AovState<'_>) -> AovImages {
        let texels = |image: &'_ [f32]| -> Vec<[f32; 4]> {
            image
                .chunks_exact(4)
                .map(|p| [p[0], p[1], p[2], p[3]])
                .collect()
        };
        let rgb = |p: [f32; 4]| [p[0], p[1], p[2]];
        let (acc, ad, nh, pos, m2) = (
            texels(s.accumulation),
            texels(s.albedo_depth),
            texels(s.normal_hits),
            texels(s.position),
            texels(s.moments),
        );
        let hit = |i: usize| nh[i][3] > 0.0;
        AovImages {
            albedo: ad.iter().map(|&p| rgb(p)).collect(),
            normal: nh.iter().map(|&p| rgb(p)).collect(),
            depth: (0..ad.len())
                .map(|i| if hit(i) { ad[i][3] } else { f32::INFINITY })
                .collect(),
            position: (0..pos.len())
                .map(|i| if hit(i) { rgb(pos[i]) } else { [0.0; 3] })
                .collect(),
            variance: acc
                .iter()
                .zip(&m2)
                .map(|(a, m)| {
                    let n = a[3] as f64;
                    match n >= 2.0 {
                        // The sample variance M2 / (n - 1), divided by n for the mean's.
                        true => rgb(*m).map(|v| (v as f64 / ((n - 1.0) * n)) as f32),
                        false => [f32::INFINITY; 3],
                    }
                })
                .collect(),
        }
    }

    /// `aov` as an EXR layer, under the channel names compositors look for: `albedo.RGB`,
    /// `normal.XYZ`, `position.XYZ`, `variance.RGB`, and OpenEXR's standard depth channel `Z`.
    pub fn layer(&self, aov: Aov) -> ExrLayer {
        let split = |v: &[[f32; 3]], names: [&str; 3]| -> Vec<(String, Vec<f32>)> {
            (0..3)
                .map(|c| (names[c].to_string(), v.iter().map(|p| p[c]).collect()))
                .collect()
        };
        let (name, channels, about) = match aov {
            Aov::Albedo => (
                "albedo",
                split(&self.albedo, ["R", "G", "B"]),
                "reflectance of the first hit that is not a mirror, times the mirrors' before it",
            ),
            Aov::Normal => (
                "normal",
                split(&self.normal, ["X", "Y", "Z"]),
                "world-space shading normal of the first hit that is not a mirror, facing the ray; mean over the pixel's samples",
            ),
            Aov::Depth => (
                "",
                vec![("Z".to_string(), self.depth.clone())],
                "depth: distance from the camera plane along the view axis to the camera ray's hit, mean over the samples that hit; inf where none did",
            ),
            Aov::Position => (
                "position",
                split(&self.position, ["X", "Y", "Z"]),
                "world-space position of the camera ray's hit, mean over the samples that hit; 0 where none did",
            ),
            Aov::Variance => (
                "variance",
                split(&self.variance, ["R", "G", "B"]),
                "variance of the beauty's per-pixel mean, per channel; inf below 2 samples",
            ),
        };
        ExrLayer {
            name: name.to_string(),
            channels,
            about: about.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variance_is_the_sample_variance_over_n_and_misses_have_no_depth() {
        // Two pixels: 4 samples with M2 = 12 (variance of the mean 12 / 3 / 4 = 1), and one sample.
        let accumulation = [0.5, 0.5, 0.5, 4.0, 1.0, 1.0, 1.0, 1.0];
        let albedo_depth = [0.2, 0.3, 0.4, 7.0, 0.0, 0.0, 0.0, 0.0];
        let normal_hits = [0.0, 1.0, 0.0, 4.0, 0.0, 0.0, 0.0, 0.0];
        let position = [1.0, 2.0, 3.0, 0.0, 9.0, 9.0, 9.0, 0.0];
        let moments = [12.0, 24.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let a = AovImages::from_state(&AovState {
            accumulation: &accumulation,
            albedo_depth: &albedo_depth,
            normal_hits: &normal_hits,
            position: &position,
            moments: &moments,
        });
        assert_eq!(a.variance[0], [1.0, 2.0, 0.0]);
        assert_eq!(a.variance[1], [f32::INFINITY; 3]);
        assert_eq!(a.depth, vec![7.0, f32::INFINITY]);
        assert_eq!(a.position, vec![[1.0, 2.0, 3.0], [0.0; 3]]);
        assert_eq!(a.albedo[0], [0.2, 0.3, 0.4]);
        let depth = a.layer(Aov::Depth);
        assert_eq!(depth.channel_names(), vec!["Z"]);
        assert_eq!(
            a.layer(Aov::Normal).channel_names(),
            vec!["normal.X", "normal.Y", "normal.Z"]
        );
    }
}
