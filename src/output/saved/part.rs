//! A path-traced EXR read back as a part of a render: its record (which samples of which
//! render it holds) and its state (what to resume or merge from). `vkrt render --resume` and
//! `vkrt merge` read their inputs here; everything wrong with a file is an error naming it.

use super::record::{RecordError, RenderRecord};
use super::state::RenderState;
use crate::output::aov::Aov;
use crate::output::{self, OutputError};
use std::path::{Path, PathBuf};

#[derive(Debug)]
pub struct Part {
    pub path: PathBuf,
    pub record: RenderRecord,
    pub state: RenderState,
    /// `vkrt.scene`: the scene's name as rendered.
    pub scene: String,
    /// The AOV layers the file has, in `Aov` order.
    pub aovs: Vec<Aov>,
}

#[derive(Debug, thiserror::Error)]
pub enum PartError {
    #[error(transparent)]
    Read(#[from] OutputError),
    #[error("{}: not a part of a vkrt render: {source}", .path.display())]
    Record {
        path: PathBuf,
        #[source]
        source: RecordError,
    },
    #[error("{}: its state cannot be read: {message}", .path.display())]
    State { path: PathBuf, message: String },
}

impl PartError {
    /// True when the file was read but is not a usable part (wrong kind of file, not a broken one).
    pub fn is_content(&self) -> bool {
        !matches!(self, PartError::Read(_))
    }
}

pub fn read_part(path: &Path) -> Result<Part, PartError> {
    let file = output::read_exr_channels(path)?;
    let record = RenderRecord::from_attributes(file.width, file.height, &file.attributes).map_err(
        |source| PartError::Record {
            path: path.to_owned(),
            source,
        },
    )?;
    // A denoised image keeps the running mean as the layer `noisy`.
    let rgb = match file.attributes.contains_key("vkrt.denoiser") {
        true => "noisy.",
        false => "",
    };
    let state = RenderState::from_channels(file.width, file.height, &file.channels, rgb).map_err(
        |message| PartError::State {
            path: path.to_owned(),
            message,
        },
    )?;
    let done = state
        .accumulation
        .chunks_exact(4)
        .map(|p| p[3])
        .fold(0.0f32, f32::max);
    if done > record.samples_done() as f32 {
        return Err(PartError::State {
            path: path.to_owned(),
            message: format!(
                "a pixel holds {done} samples, more than the {} the file says it has",
                record.samples_done()
            ),
        });
    }
    let aovs = all_aovs()
        .into_iter()
        .filter(|&a| {
            a.channel_names()
                .iter()
                .all(|n| file.channels.contains_key(n))
        })
        .collect();
    Ok(Part {
        path: path.to_owned(),
        record,
        state,
        scene: file
            .attributes
            .get("vkrt.scene")
            .cloned()
            .unwrap_or_default(),
        aovs,
    })
}

fn all_aovs() -> Vec<Aov> {
    use clap::ValueEnum;
    Aov::value_variants().to_vec()
}
