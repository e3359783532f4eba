//! A render as a job: what identifies it (so a saved part can be resumed or merged), the check
//! that a saved part belongs to it, and saving its state with the record, the AOV layers asked
//! for and the denoise. Shared by `vkrt render`, the viewer's screenshots and the tests; the
//! saved format itself is output/saved/ (the record, the state, a part read back).

use crate::output::aov::{Aov, AovImages};
use crate::output::saved::part::Part;
use crate::output::saved::record::{ranges_text, RenderIdentity, RenderRecord};
use crate::output::saved::state::RenderState;
use crate::output::{self, ExrLayer, ImageMeta, OutputFormat};
use std::ops::Range;
use std::path::PathBuf;
use std::time::Instant;

/// One image to render: a camera's sample range and where it is saved.
pub struct RenderJob {
    pub identity: RenderIdentity,
    pub scene_name: String,
    pub samples_per_dispatch: u32,
    /// The backend's name, as the record says it.
    pub backend: String,
    pub outputs: Vec<(PathBuf, OutputFormat)>,
    /// The AOV layers the EXR gets.
    pub aovs: Vec<Aov>,
    /// The sample indices the finished image holds.
    pub asked: Range<u32>,
}

/// Why a saved part cannot go on as this job: a message naming the file and the field.
#[derive(Debug)]
pub struct ResumeMismatch(pub String);

impl std::fmt::Display for ResumeMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ResumeMismatch {}

impl RenderJob {
    /// `part` must be of this render: the same identity, dispatch size and start, holding one
    /// prefix of the range, with AOV state if AOVs (or the denoise, `needs_aovs`) are asked for.
    pub fn check_resume(&self, part: &Part, needs_aovs: bool) -> Result<(), ResumeMismatch> {
        let file = part.path.display();
        let differs = |field: &str, theirs: String, ours: String| {
            ResumeMismatch(format!(
                "--resume {file}: {field} is {theirs} in the file but {ours} here; resume with the settings it was made with"
            ))
        };
        if let Some(m) = part.record.identity.mismatch(&self.identity) {
            return Err(differs(m.field, m.ours, m.theirs));
        }
        if self.identity.adaptive != "off" && part.state.adaptive.is_none() {
            return Err(ResumeMismatch(format!(
                "--resume {file}: vkrt.adaptive is {}, but the file holds no adaptive state (state.adaptive*): a merged file cannot be resumed",
                self.identity.adaptive
            )));
        }
        let r = &part.record;
        let asked = &self.asked;
        if r.samples_per_dispatch != self.samples_per_dispatch {
            return Err(differs(
                "vkrt.samplesPerDispatch",
                r.samples_per_dispatch.to_string(),
                self.samples_per_dispatch.to_string(),
            ));
        }
        if r.asked.start != asked.start {
            return Err(differs(
                "vkrt.sampleStart",
                r.asked.start.to_string(),
                asked.start.to_string(),
            ));
        }
        let end = asked.start + r.samples_done();
        if r.done.len() > 1 || r.done.first().is_some_and(|d| d.start != asked.start) {
            return Err(ResumeMismatch(format!(
                "--resume {file}: vkrt.sampleRanges is {}, not one range from {}: combine such files with vkrt merge",
                ranges_text(&r.done),
                asked.start
            )));
        }
        if end > asked.end {
            return Err(ResumeMismatch(format!(
                "--resume {file}: it holds samples up to {end}, beyond the {}..{} asked for",
                asked.start, asked.end
            )));
        }
        if needs_aovs && part.state.aovs.is_none() {
            return Err(ResumeMismatch(format!(
                "--resume {file}: state has no AOVs, so --aov and --denoise cannot go on from it"
            )));
        }
        Ok(())
    }

    /// Writes every output of `state`, which holds samples `asked.start..asked.start + done`:
    /// the EXR with the AOVs asked for, the record and the state; the PNG from `picture` (the
    /// GPU's) or tonemapped here. With `denoise` the beauty is denoised. Returns the record and
    /// the files written.
    pub fn save(
        &self,
        state: &RenderState,
        done: u32,
        picture: Option<Vec<u8>>,
        denoise: bool,
    ) -> anyhow::Result<(RenderRecord, String)> {
        let asked = self.asked.clone();
        let record = RenderRecord {
            identity: self.identity.clone(),
            samples_per_dispatch: self.samples_per_dispatch,
            backend: self.backend.clone(),
            asked: asked.clone(),
            done: std::iter::once(asked.start..asked.start + done).collect(),
        };
        let (width, height) = (state.width, state.height);
        let images = state.aov_images();
        let mut layers: Vec<ExrLayer> = match &images {
            Some(images) => self.aovs.iter().map(|&a| images.layer(a)).collect(),
            None => Vec::new(),
        };
        let mut rgba = state.beauty();
        let mut picture = picture;
        let mut denoiser = String::new();
        if let (true, Some(images)) = (denoise, &images) {
            let t = Instant::now();
            rgba = denoised(width, height, rgba, images, &mut layers)?;
            println!(
                "vkrt: denoised in {:.2} s ({})",
                t.elapsed().as_secs_f64(),
                crate::denoise::DENOISER
            );
            picture = None;
            denoiser = crate::denoise::DENOISER.into();
        }
        layers.push(state.layer());
        let id = &self.identity;
        let meta = ImageMeta {
            sampler: id.sampler.clone(),
            spp: done,
            seed: id.seed,
            scene: self.scene_name.clone(),
            max_depth: id.max_depth,
            denoiser,
            attributes: record.attributes(),
        };
        for (path, format) in &self.outputs {
            match format {
                OutputFormat::Exr => {
                    output::write_exr_layers(path, width, height, &rgba, &layers, &meta)?
                }
                OutputFormat::Png => {
                    let png = picture.get_or_insert_with(|| output::tonemap_to_rgba8(&rgba));
                    output::write_png_rgba8(path, width, height, png)?
                }
            }
        }
        Ok((record, output::paths_text(&self.outputs)))
    }
}

/// `rgba` denoised with Open Image Denoise, guided by `images`' albedo and normal; the noisy
/// image becomes a layer of `layers`. What `vkrt render --denoise` and the viewer's denoised
/// screenshot both do.
pub fn denoised(
    width: u32,
    height: u32,
    rgba: Vec<f32>,
    images: &AovImages,
    layers: &mut Vec<ExrLayer>,
) -> anyhow::Result<Vec<f32>> {
    let clean = crate::denoise::denoise(width, height, &rgba, images)?;
    layers.push(crate::denoise::noisy_layer(&rgba));
    Ok(clean)
}
