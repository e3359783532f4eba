//! The viewer's techniques: which one the shown view needs, made or brought up to date for this
//! frame's camera and settings (`prepare`), and retired when the scene or the size changes.

use super::App;
use crate::render::gpu_types::PathTraceParams;
use crate::render::techniques::ao::{Ao, AoOutput};
use crate::render::techniques::pathtrace::{PathTrace, TraceConfig};
use crate::render::techniques::svgf::{Svgf, SvgfOutput, SvgfSettings};
use crate::render::{Adaptive, SamplerKind, Vndf};
use crate::viewer::script::View;
use std::time::Instant;

impl App {
    /// Makes or updates the shown technique for this frame's camera and settings; for the path
    /// tracer, returns this frame's dispatch (none once the target is reached).
    pub(super) fn prepare(
        &mut self,
        view: View,
        moved: bool,
    ) -> anyhow::Result<Option<PathTraceParams>> {
        let camera = self.camera.to_camera();
        let (w, h) = self.size;
        if view.path_traced() {
            // Adaptive sampling is the path tracer's pipelines: a new threshold makes a new one.
            if self.settings.noise_threshold != self.applied.noise_threshold {
                if let Some(pt) = self.pt.take() {
                    self.runtime.retire(pt);
                }
                self.applied.noise_threshold = self.settings.noise_threshold;
            }
            match self.pt.as_mut() {
                Some(pt) => {
                    if moved {
                        pt.set_camera(&camera);
                        self.pt_samples = 0;
                        self.restarts += 1;
                        self.stats.resets += 1;
                    }
                    if self.settings.path_traced_differs(&self.applied) {
                        pt.restart();
                        self.pt_samples = 0;
                        self.restarts += 1;
                        self.stats.resets += 1;
                        // SVGF's history is of the old settings.
                        if let Some(svgf) = self.svgf.as_mut() {
                            svgf.reset();
                        }
                    }
                }
                None => {
                    // AOVs on: SVGF filters with them, and screenshots denoise with them.
                    // Specialized to this scene: a new scene retires it (retire_techniques), and
                    // the next frame makes one for the new scene's features.
                    let config = TraceConfig {
                        backend: self.backend,
                        features: self.scene_gpu.features,
                        aov: true,
                        adaptive: self.settings.noise_threshold.map(|threshold| Adaptive {
                            threshold,
                            min_spp: Adaptive::DEFAULT_MIN_SPP,
                        }),
                        raygen: None,
                        adaptive_fold: None,
                    };
                    let pt = PathTrace::new(&self.ctx, &config, &camera, w, h)?;
                    self.pt = Some(pt);
                    self.pt_samples = 0;
                    if let Some(svgf) = self.svgf.as_mut() {
                        svgf.reset();
                    }
                }
            }
            if self.settings.svgf_shown() {
                let svgf = match self.svgf.as_mut() {
                    Some(svgf) => {
                        if moved {
                            svgf.set_camera(&camera);
                        }
                        svgf
                    }
                    None => self.svgf.insert(Svgf::new(
                        &self.ctx,
                        &camera,
                        SvgfSettings {
                            width: w,
                            height: h,
                            ..SvgfSettings::default()
                        },
                        None,
                    )?),
                };
                svgf.set_output(match view {
                    View::SvgfVariance => SvgfOutput::Variance,
                    View::SvgfHistory => SvgfOutput::History,
                    _ => SvgfOutput::Image,
                });
            } else if let Some(svgf) = self.svgf.as_mut() {
                // A history SVGF does not keep up (another view, SVGF off) is stale: it starts
                // again from the sample of the frame it is next shown in.
                svgf.set_camera(&camera);
                svgf.reset();
            }
            self.applied.max_depth = self.settings.max_depth;
            self.applied.light_sampler = self.settings.light_sampler;
            self.applied.clamp = self.settings.clamp;
            // The time target counts from the accumulation's first sample.
            if self.pt_samples == 0 {
                self.pt_started = Instant::now();
            }
            let out_of_time = (self.settings.target_seconds).is_some_and(|t| {
                self.pt_samples > 0 && self.pt_started.elapsed().as_secs_f32() >= t
            });
            if self.pt_samples >= self.settings.target_spp || out_of_time {
                return Ok(None);
            }
            return Ok(Some(PathTraceParams {
                sample_index: self.pt_samples,
                samples_per_dispatch: 1,
                seed: self.seed(),
                max_depth: self.settings.max_depth,
                clamp_radiance: self.settings.clamp.unwrap_or(0.0),
                vndf_variant: Vndf::default().shader_value(),
                sampler_kind: SamplerKind::default().shader_value(),
                light_sampler: self.settings.light_sampler.shader_value(),
            }));
        }
        let output = match view {
            View::Ao => AoOutput::Ao,
            View::Normal => AoOutput::Normal,
            View::Depth => AoOutput::Depth,
            View::Velocity => AoOutput::Velocity,
            View::AoRaw => AoOutput::Raw,
            View::AoTemporal => AoOutput::Temporal,
            View::AoSpatial => AoOutput::Spatial,
            View::Albedo => AoOutput::Albedo,
            View::PathTraced | View::SvgfVariance | View::SvgfHistory | View::Noise => {
                unreachable!("handled above")
            }
        };
        let wanted = self.settings.ao(w, h);
        match self.ao.as_mut() {
            Some(ao) => {
                if self.settings.ao_differs(&self.applied) {
                    ao.set_settings(wanted)?;
                }
                if moved {
                    ao.set_camera(&camera)?;
                }
            }
            None => {
                self.ao = Some(Ao::new(&self.ctx, self.scene_gpu.clone(), &camera, wanted)?);
            }
        }
        if let Some(ao) = self.ao.as_mut() {
            ao.set_output(output);
        }
        Ok(None)
    }

    /// The path tracer's seed since its last restart (0 until the first).
    pub(super) fn seed(&self) -> u32 {
        self.restarts.wrapping_mul(0x9e37_79b9)
    }

    /// Drops the techniques once the frames that use their pipelines have completed.
    pub(super) fn retire_techniques(&mut self) {
        if let Some(pt) = self.pt.take() {
            self.runtime.retire(pt);
        }
        if let Some(svgf) = self.svgf.take() {
            self.runtime.retire(svgf);
        }
        if let Some(ao) = self.ao.take() {
            self.runtime.retire(ao);
        }
    }
}
