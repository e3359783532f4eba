//! What the viewer shows and how: the settings that change the image (each with the script
//! name that scripts, the log and the UI share), the stats panel's numbers and the scene panel's
//! counts.

use super::script::{Value, View};
use crate::render::techniques::ao::{AoFilter, AoSettings};
use crate::render::LightSampler;

/// Settings that change the image. Each has a name (`view`, `pt.max_depth`, `ao.half_res`...)
/// that scripts, the log and the UI share.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub view: View,
    pub target_spp: u32,
    /// Stop accumulating after this many seconds too (`pt.target_time SECONDS|off`), whichever
    /// of it and `target_spp` comes first.
    pub target_seconds: Option<f32>,
    pub max_depth: u32,
    pub clamp: Option<f32>,
    /// Adaptive sampling's threshold (`pt.noise_threshold T|off`, `vkrt render
    /// --noise-threshold`): converged pixels stop taking samples.
    pub noise_threshold: Option<f32>,
    /// How next-event estimation picks its light (`pt.light_sampler bvh|power|uniform`, `vkrt
    /// render --light-sampler`).
    pub light_sampler: LightSampler,
    pub env_strength: f32,
    pub env_rotation_deg: f32,
    pub ao_radius: Option<f32>,
    pub ao_rays: u32,
    pub ao_half_res: bool,
    pub ao_interleave: bool,
    pub ao_filter: AoFilter,
    pub ao_atrous_iterations: u32,
    /// The path-traced view through SVGF (the picture; the accumulation is the same either way).
    pub svgf: bool,
    /// Screenshots of the path-traced view denoise their EXR with Open Image Denoise.
    pub screenshot_denoise: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            view: View::PathTraced,
            target_spp: 256,
            target_seconds: None,
            max_depth: 8,
            clamp: None,
            noise_threshold: None,
            light_sampler: LightSampler::default(),
            env_strength: 1.0,
            env_rotation_deg: 0.0,
            ao_radius: None,
            ao_rays: 1,
            ao_half_res: false,
            ao_interleave: false,
            ao_filter: AoFilter::Full,
            ao_atrous_iterations: 4,
            svgf: true,
            screenshot_denoise: false,
        }
    }
}

/// Names of the checkbox settings `click` toggles.
pub const TOGGLES: [&str; 4] = [
    "ao.half_res",
    "ao.interleave",
    "pt.svgf",
    "screenshot.denoise",
];

impl Settings {
    /// Sets `name` from a script's or the UI's value.
    pub fn set(&mut self, name: &str, value: &Value) -> Result<(), String> {
        let number = || match value {
            Value::Number(n) => Ok(*n),
            other => Err(format!("{name} takes a number, not {other:?}")),
        };
        let flag = || match value {
            Value::Bool(b) => Ok(*b),
            other => Err(format!("{name} takes true or false, not {other:?}")),
        };
        let count = |lo: f64, hi: f64| -> Result<u32, String> {
            let n = number()?;
            if n.fract() != 0.0 || !(lo..=hi).contains(&n) {
                return Err(format!(
                    "{name} takes a whole number in {lo}..={hi}, not {n}"
                ));
            }
            Ok(n as u32)
        };
        match name {
            "view" => match value {
                Value::Word(w) => {
                    self.view = View::from_name(w).ok_or_else(|| format!("no view {w}"))?
                }
                other => return Err(format!("view takes a name, not {other:?}")),
            },
            "pt.target_spp" => self.target_spp = count(1.0, 1e6)?,
            "pt.target_time" => {
                self.target_seconds = match value {
                    Value::Word(w) if w == "off" => None,
                    _ => {
                        let t = number()?;
                        if !(t.is_finite() && t > 0.0) {
                            return Err(format!(
                                "pt.target_time takes a positive number of seconds or off, not {t}"
                            ));
                        }
                        Some(t as f32)
                    }
                }
            }
            "pt.max_depth" => self.max_depth = count(1.0, 64.0)?,
            "pt.clamp" => self.clamp = positive_or_off(name, value)?,
            "pt.noise_threshold" => self.noise_threshold = positive_or_off(name, value)?,
            "pt.light_sampler" => {
                let samplers = [
                    LightSampler::Bvh,
                    LightSampler::Power,
                    LightSampler::Uniform,
                ];
                self.light_sampler = match value {
                    Value::Word(w) => samplers.into_iter().find(|s| s.name() == w),
                    _ => None,
                }
                .ok_or_else(|| {
                    format!("pt.light_sampler takes bvh, power or uniform, not {value:?}")
                })?;
            }
            "pt.env_strength" => {
                let s = number()?;
                if !(s.is_finite() && s >= 0.0) {
                    return Err(format!("pt.env_strength takes a number >= 0, not {s}"));
                }
                self.env_strength = s as f32;
            }
            "pt.env_rotation" => {
                let r = number()?;
                if !r.is_finite() {
                    return Err("pt.env_rotation takes degrees".into());
                }
                self.env_rotation_deg = r as f32;
            }
            "ao.radius" => {
                let r = number()?;
                self.ao_radius = if r.is_infinite() && r > 0.0 {
                    None
                } else if r > 0.0 {
                    Some(r as f32)
                } else {
                    return Err(format!("ao.radius takes a positive length or inf, not {r}"));
                }
            }
            "ao.rays" => self.ao_rays = count(1.0, 64.0)?,
            "ao.half_res" => self.ao_half_res = flag()?,
            "pt.svgf" => self.svgf = flag()?,
            "screenshot.denoise" => self.screenshot_denoise = flag()?,
            "ao.interleave" => self.ao_interleave = flag()?,
            "ao.filter" => match value {
                Value::Word(w) => self.ao_filter = w.parse()?,
                other => {
                    return Err(format!(
                        "ao.filter takes off, temporal or full, not {other:?}"
                    ))
                }
            },
            "ao.atrous_iterations" => self.ao_atrous_iterations = count(0.0, 6.0)?,
            other => return Err(format!("no setting {other}")),
        }
        Ok(())
    }

    pub fn toggle(&mut self, name: &str) -> Result<(), String> {
        match name {
            "ao.half_res" => self.ao_half_res = !self.ao_half_res,
            "ao.interleave" => self.ao_interleave = !self.ao_interleave,
            "pt.svgf" => self.svgf = !self.svgf,
            "screenshot.denoise" => self.screenshot_denoise = !self.screenshot_denoise,
            other => return Err(format!("{other} is not a checkbox (those are {TOGGLES:?})")),
        }
        Ok(())
    }

    pub(super) fn ao(&self, width: u32, height: u32) -> AoSettings {
        AoSettings {
            width,
            height,
            radius: self.ao_radius,
            rays: self.ao_rays,
            half_res: self.ao_half_res,
            interleave: self.ao_interleave,
            filter: self.ao_filter,
            atrous_iterations: self.ao_atrous_iterations,
            ..AoSettings::default()
        }
    }

    /// Whether the path tracer's image depends on a difference between `self` and `other`.
    pub(super) fn path_traced_differs(&self, other: &Settings) -> bool {
        (self.max_depth, self.clamp, self.light_sampler)
            != (other.max_depth, other.clamp, other.light_sampler)
    }

    /// Whether SVGF filters this frame's picture.
    pub(super) fn svgf_shown(&self) -> bool {
        match self.view {
            View::SvgfVariance | View::SvgfHistory => true,
            View::PathTraced => self.svgf,
            _ => false,
        }
    }

    pub(super) fn environment_differs(&self, other: &Settings) -> bool {
        (self.env_strength, self.env_rotation_deg) != (other.env_strength, other.env_rotation_deg)
    }

    pub(super) fn ao_differs(&self, other: &Settings) -> bool {
        self.ao(1, 1) != other.ao(1, 1)
    }
}

/// What the stats panel shows; times are smoothed over about half a second.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub frame: u64,
    pub frame_ms: f64,
    /// CPU time of the last frame's declaration, recording and submission (techniques and
    /// presentation).
    pub render_ms: f64,
    /// CPU time of the last frame's presentation part (acquire, record, submit, present), not
    /// smoothed.
    pub present_ms: f64,
    /// CPU time of the UI (layout and tessellation), measured by the front end.
    pub ui_ms: f64,
    pub spp: u32,
    pub samples_per_second: f64,
    pub rays_per_second: f64,
    pub gpu_memory_mib: f64,
    pub resets: u64,
    /// GPU time per graph pass of the shown renderer's newest measured frame, and its total.
    pub pass_times: Vec<(String, f64)>,
    pub gpu_frame_ms: f64,
}

/// Counts for the scene panel.
#[derive(Clone, Debug, Default)]
pub struct SceneInfo {
    pub name: String,
    pub source: String,
    pub meshes: usize,
    pub instances: usize,
    pub triangles: usize,
    pub materials: usize,
    pub textures: usize,
    pub lights: usize,
    pub cameras: Vec<String>,
    /// The file's extensionsUsed, each with whether vkrt reads it.
    pub extensions: Vec<(String, bool)>,
}

/// A setting that is a positive number or `off`.
fn positive_or_off(name: &str, value: &Value) -> Result<Option<f32>, String> {
    match value {
        Value::Word(w) if w == "off" => Ok(None),
        Value::Number(n) if n.is_finite() && *n > 0.0 => Ok(Some(*n as f32)),
        Value::Number(n) => Err(format!("{name} takes a positive number or off, not {n}")),
        other => Err(format!("{name} takes a number, not {other:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_time_target_takes_seconds_or_off() {
        let mut s = Settings::default();
        assert_eq!(s.target_seconds, None);
        s.set("pt.target_time", &Value::Number(2.5))
            .expect("seconds");
        assert_eq!(s.target_seconds, Some(2.5));
        s.set("pt.target_time", &Value::Word("off".into()))
            .expect("off");
        assert_eq!(s.target_seconds, None);
        for bad in [
            Value::Number(0.0),
            Value::Number(-1.0),
            Value::Number(f64::INFINITY),
        ] {
            let e = s.set("pt.target_time", &bad).unwrap_err();
            assert!(e.contains("pt.target_time"), "{e}");
        }
    }

    #[test]
    fn the_light_sampler_is_named_and_restarts_the_accumulation() {
        let mut s = Settings::default();
        assert_eq!(s.light_sampler, LightSampler::Bvh);
        let before = s.clone();
        s.set("pt.light_sampler", &Value::Word("power".into()))
            .expect("power");
        assert_eq!(s.light_sampler, LightSampler::Power);
        assert!(s.path_traced_differs(&before));
        let e = s
            .set("pt.light_sampler", &Value::Word("alias".into()))
            .unwrap_err();
        assert!(e.contains("bvh, power or uniform"), "{e}");
    }
}
