//! The viewer's screenshots: the technique's linear image (and the AOVs' state, to denoise it)
//! that the presenter's screenshot pass copies, saved as EXR as `vkrt render` saves its images.

use super::App;
use crate::output::aov::{Aov, AovImages, AovState};
use crate::render::runtime::{HostKey, Readback};
use crate::render::techniques::pathtrace::AOV_IMAGES;
use crate::render::SamplerKind;
use std::path::Path;

/// The host buffer a screenshot frame copies the linear image into.
pub(super) const LINEAR: HostKey<f32> = HostKey::new("screenshot linear");

/// What a screenshot frame copied of the technique: its linear image, the AOVs' state when the
/// screenshot is denoised, and the samples per pixel behind it.
#[derive(Clone, Copy, Debug)]
pub(super) struct LinearRead {
    pub(super) linear: Readback<f32>,
    pub(super) aovs: Option<[Readback<f32>; 4]>,
    pub(super) spp: u32,
}

impl App {
    /// EXR of the linear image the last screenshot frame read back (the path tracer's
    /// accumulation, or the AO's resolved image). With `screenshot.denoise` on, the path tracer's
    /// is denoised with Open Image Denoise, as `vkrt render --denoise` does: the noisy image, the
    /// albedo and the normal it was guided by are layers beside it.
    pub fn save_linear(&mut self, path: &Path) -> anyhow::Result<()> {
        let (w, h) = self.size;
        let Some(read) = self.linear else {
            anyhow::bail!("nothing has been rendered yet");
        };
        let spp = read.spp;
        let mut rgba: Vec<f32> = self.runtime.read(&read.linear)?;
        let path_traced = self.settings.view.path_traced();
        let mut layers = Vec::new();
        let mut denoiser = String::new();
        if let (true, Some(aovs)) = (path_traced && self.settings.screenshot_denoise, read.aovs) {
            let mut state = Vec::with_capacity(AOV_IMAGES.len());
            for aov in &aovs {
                state.push(self.runtime.read(aov)?);
            }
            let images = AovImages::from_state(&AovState {
                accumulation: &rgba,
                albedo_depth: &state[0],
                normal_hits: &state[1],
                position: &state[2],
                moments: &state[3],
            });
            rgba = crate::session::job::denoised(w, h, rgba, &images, &mut layers)?;
            layers.push(images.layer(Aov::Albedo));
            layers.push(images.layer(Aov::Normal));
            denoiser = crate::denoise::DENOISER.into();
        }
        // The path tracer's alpha is its sample count, the AO's the support: the output is
        // opaque.
        for p in rgba.chunks_exact_mut(4) {
            p[3] = 1.0;
        }
        let meta = crate::output::ImageMeta {
            sampler: match path_traced {
                true => SamplerKind::default().name().into(),
                false => String::new(),
            },
            spp,
            seed: if path_traced { self.seed() } else { 0 },
            scene: self.info.name.clone(),
            max_depth: self.settings.max_depth,
            denoiser,
            attributes: match path_traced {
                true => vec![(
                    "vkrt.lightSampler".into(),
                    self.settings.light_sampler.name().into(),
                )],
                false => Vec::new(),
            },
        };
        crate::output::write_exr_layers(path, w, h, &rgba, &layers, &meta)?;
        Ok(())
    }
}
